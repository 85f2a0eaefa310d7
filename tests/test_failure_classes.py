"""Each physical failure class of the dynamic fidelity, in a trial that
builds its own situation: the class comes out, with the quantity that was
measured for it. Seed 300 with ground-truth perception succeeds as shipped
(tests/test_dynamic_trial.py); each case changes one thing."""

from __future__ import annotations

import numpy as np
import pytest

from catchthrow.config import load_scenario
from catchthrow.planning import fsm as fsm_steps
from catchthrow.sim import diagram, monitor, trial

DYNAMIC_GT = "{simulation: {fidelity: dynamic}, perception: {mode: ground_truth}%s}"
SEED = 300


@pytest.fixture()
def fresh_diagrams(monkeypatch):
    """Every trial builds its diagram (a patched constant must reach the station and the systems)."""
    monkeypatch.setattr(trial, "_BUILT", {})


def _run(extra: str = ""):
    return trial.run_trial(load_scenario(scenario_text=DYNAMIC_GT % extra), SEED).record


@pytest.mark.slow
def test_the_papers_trigger_from_an_open_hand_bounces_the_ball_out(fresh_diagrams):
    """The fingers wait 110 mm open and start closing when the predicted ball
    is within ε_c of the grasp point (eq. 1): the 6 m/s ball is off the palm
    before they reach it."""
    rec = _run(", gripper: {close_trigger: proximity, preclose_width_m: 0.110}")
    assert rec["failure"]["reason"] == "bounce_out" and not rec["caught"]
    assert rec["touched_hand"] and rec["peak_contact_force_n"] > 50.0
    assert f"{rec['peak_contact_force_n']:.0f} N" in rec["failure"]["message"]


@pytest.mark.slow
def test_a_2_n_grip_drops_the_ball_before_release(fresh_diagrams):
    rec = _run(", gripper: {grip_force_n: 2.0}")
    assert rec["failure"]["reason"] == "drop" and not rec["caught"] and rec["release"] is None
    t_drop = float(rec["failure"]["message"].split("t = ")[1].split(" s")[0])
    assert rec["t_c_s"] < t_drop and rec["ball_slip_in_hand_mm"] > 35.0  # more than the ball's radius


@pytest.mark.slow
def test_fingers_that_close_again_after_release_disturb_the_ball(fresh_diagrams, monkeypatch):
    opening = fsm_steps.gripper_width_m

    def close_again(fsm, t, settings):
        if fsm.throw is not None and t > fsm.throw.t_release_s + 0.012:
            return settings.closed_width_m
        return opening(fsm, t, settings)

    monkeypatch.setattr(fsm_steps, "gripper_width_m", close_again)
    rec = _run()
    assert rec["failure"]["reason"] == "release_disturbed" and rec["caught"]
    assert rec["release"]["t_r_s"] < rec["release_disturbed_t_s"] < rec["release"]["t_r_s"] + 0.05
    assert f"t = {rec['release_disturbed_t_s']:.3f} s" in rec["failure"]["message"]


@pytest.mark.slow
def test_torque_limits_scaled_down_saturate_the_throw(fresh_diagrams, monkeypatch):
    """At 36 % of rated torque the throw's demand (about 0.5 of rated as
    shipped) saturates; the arm lags and then overshoots."""
    limit = monitor.TORQUE_LIMIT_NM * 0.36
    monkeypatch.setattr(diagram, "TORQUE_LIMIT_NM", limit)
    monkeypatch.setattr(monitor, "TORQUE_LIMIT_NM", limit)
    # The audit (read from the diagram's per-step log) against the command evaluated at each of the
    # monitor's calls, in the context it is called with: the same numbers, exactly.
    seen, monitors = [], []
    call = monitor.SimulationMonitor.__call__

    def evaluating(self, root_context):
        port = self._h.torque_command
        tau = port.Eval(port.get_system().GetMyContextFromRoot(root_context))
        fsm, t = self._fsm_of(root_context), root_context.get_time()
        in_throw = fsm.throw is not None and fsm.t_c_s is not None and fsm.t_c_s <= t <= fsm.throw.t_release_s
        seen.append((t, np.abs(tau) / limit, in_throw))
        monitors[:] = [self]
        return call(self, root_context)

    monkeypatch.setattr(monitor.SimulationMonitor, "__call__", evaluating)
    rec = _run()
    assert rec["failure"]["reason"] == "torque_saturated" and rec["caught"]
    assert rec["torque_saturation_s"] > 0.01 and max(rec["peak_torque_demand_ratio"]) > 1.0
    assert "saturated for" in rec["failure"]["message"]
    times = np.array([t for t, _, _ in seen])
    ratios = np.array([r for _, r, _ in seen])
    in_throw = np.array([w for _, _, w in seen])
    over, steps = np.any(ratios > 1.0, axis=1), np.diff(times, prepend=times[0])
    contact = monitors[0].outcome().contact
    np.testing.assert_array_equal(contact.peak_torque_demand_ratio, ratios.max(axis=0))
    assert contact.torque_saturation_s == pytest.approx(float(np.sum(steps[over])), abs=1e-12)
    assert contact.torque_saturation_in_throw_s == pytest.approx(float(np.sum(steps[over & in_throw])), abs=1e-12)
    assert 0.0 < contact.torque_saturation_in_throw_s <= contact.torque_saturation_s


@pytest.mark.slow
def test_a_slippery_ball_slips_in_the_hand(fresh_diagrams, monkeypatch):
    """Ball μ 0.1 (pads 1.0: 0.18 combined): the throw's acceleration moves it in the hand."""
    from catchthrow.robot.models import ball

    monkeypatch.setattr(ball, "FRICTION_COEFFICIENT", 0.1)
    rec = _run()
    assert rec["failure"]["reason"] == "grasp_slip" and rec["caught"]
    assert rec["ball_slip_in_hand_mm"] > 5.0 and rec["landing_error_m"] > 0.041
