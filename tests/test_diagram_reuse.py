"""A process builds one diagram per scenario and runs trial after trial on
it (sim/trial.py): a trial on the reused diagram gives the record and the
trace a diagram built for it gives, in either fidelity, with the camera's
seeded depth noise and the selector's seed moved along."""

from __future__ import annotations

import json

import numpy as np
import pytest

from catchthrow.config import load_scenario
from catchthrow.sim import trial as trial_module

WALL_CLOCK = ("wall_time_s", "transition_latency_s", "perception_frame_wall_ms_p50")


def _measured(record: dict) -> str:
    return json.dumps({k: v for k, v in record.items() if k not in WALL_CLOCK}, sort_keys=True, default=str)


@pytest.mark.parametrize(
    "scenario_text, seeds",
    # The default fidelity is the dynamic one: the camera and ground truth there, and the camera state-written.
    # 307 ends with the plant's last contact results holding the ball in the fingers: trial 308's
    # contact measurements must not see them.
    [("perception: {mode: camera}", (307, 308)), ("perception: {mode: ground_truth}", (307, 308)),
     ("simulation: {fidelity: kinematic}", (301, 302))],
)
def test_a_trial_on_the_reused_diagram_is_the_trial_on_a_new_one(scenario_text, seeds):
    scenario = load_scenario(scenario_name="default", scenario_text=scenario_text)
    trial_module._BUILT.clear()
    first = trial_module.run_trial(scenario, seeds[0])
    assert len(trial_module._BUILT) == 1
    reused = trial_module.run_trial(scenario, seeds[1])  # after the first, on its diagram
    trial_module._BUILT.clear()
    fresh = trial_module.run_trial(scenario, seeds[1])
    assert _measured(reused.record) == _measured(fresh.record)
    assert reused.trace.keys() == fresh.trace.keys()
    for key in fresh.trace:
        np.testing.assert_array_equal(reused.trace[key], fresh.trace[key], err_msg=key)
    # The seed moved on: trial 301 is another trial.
    assert _measured(first.record) != _measured(reused.record)
