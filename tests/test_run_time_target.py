"""A target given at run time (`target.throw_to_m`, `--target_m`): no design made for it, the
design's releases re-aimed, the trial judged there."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from catchthrow.config import load_scenario, with_overrides
from catchthrow.planning.design import design_key, load_design
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.release import release_state
from catchthrow.planning.retarget import retarget_release
from catchthrow.planning.run_time_target import design_for_scenario
from catchthrow.planning.target_library import load_target_library
from catchthrow.planning.throw import ThrowPlan
from catchthrow.planning.throw_planner import ScenarioThrowPlanner, ThrowPlanner
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS


@pytest.fixture(scope="module")
def online():
    scenario = load_scenario(scenario_name="default", scenario_text="throw: {planner: uct_online}")
    return scenario, load_design(scenario)


def _at(scenario, target_m):
    return with_overrides(scenario, target={"throw_to_m": list(target_m)})


def test_turning_joint_1_turns_the_landing_exactly(online):
    """Bearing is free: the same throw turned by joint 1 lands on the turned target, with the same joint speeds."""
    scenario, design = online
    entry = design.library.entries[0]
    base, aim = scenario.base_position_m(), scenario.design_landing_aim_m()
    a = math.radians(25.0)
    turned = np.array([aim[0] * math.cos(a) - aim[1] * math.sin(a), aim[0] * math.sin(a) + aim[1] * math.cos(a), aim[2]])
    q_r, qd_r = retarget_release(entry.q_r_rad, entry.qd_r_radps, base_m=base, design_aim_m=aim, aim_m=turned)
    assert q_r[0] == pytest.approx(entry.q_r_rad[0] + a, abs=1e-12)
    assert np.allclose(qd_r, entry.qd_r_radps, atol=1e-9)
    assert release_state(q_r, qd_r, base, turned).landing_error_m < 1e-6


@pytest.mark.parametrize("target_m", [(1.126, 0.65, 0.0), (1.6, -0.3, 0.0), (1.2, 0.3, 0.4)])
def test_every_release_of_a_re_aimed_design_lands_on_the_new_target(online, target_m):
    """Bearing (30°), distance (1.63 m) and a raised plane (0.4 m): every release state the planners
    may pick lands there by eq. (11), within rated speed, and the design for it was not recomputed."""
    scenario, design = online
    moved_scenario = _at(scenario, target_m)
    moved = design_for_scenario(design, moved_scenario)
    aim = moved_scenario.landing_aim_m()
    assert moved.library is not None and len(moved.library) > 0
    for e in moved.library.entries:
        assert release_state(e.q_r_rad, e.qd_r_radps, moved_scenario.base_position_m(), aim).landing_error_m < 1e-6
        assert np.max(np.abs(e.qd_r_radps) / VELOCITY_LIMIT_RADPS) <= 1.0
    fixed = moved.fixed_release.release
    assert release_state(fixed.q_r_rad, fixed.qd_r_radps, moved_scenario.base_position_m(), aim).landing_error_m < 1e-6
    assert design_key(moved_scenario) == design_key(scenario)  # the same design: none made for the target


def test_a_farther_target_is_thrown_with_the_shipped_target_library(online):
    """1.7 m is beyond what the design's own releases reach once re-aimed (they are within a few
    per cent of rated speed for 1.3 m): the target library's entries make the throw."""
    scenario, design = online
    assert load_target_library(scenario) is not None, "no target library shipped for the default setup"
    far = _at(scenario, (1.7, 0.0, 0.0))
    from catchthrow.planning.retarget import retarget_design

    own_only = retarget_design(design, base_m=far.base_position_m(), design_aim_m=far.design_landing_aim_m(),
                               aim_m=far.landing_aim_m())
    assert own_only.library is None or len(own_only.library) == 0
    planner = ScenarioThrowPlanner(far, design)
    thrown = [isinstance(planner.plan(0.0, np.asarray(q), np.asarray(qd), np.zeros(7)), ThrowPlan)
              for q, qd in design.catch_states[:8]]
    # Measured: 5 of these 8 (the throw oracle finds a throw from all 8: docs/throw-coverage.md).
    assert sum(thrown) >= 4, thrown


def test_a_trial_with_its_target_on_the_command_line_lands_there(tmp_path):
    """`catchthrow trial --target_m`: physics (dynamic), the target 30° off the line, no design computed
    (the cache the run may write to stays empty of designs)."""
    cache = tmp_path / "cache"
    cache.mkdir()
    out = tmp_path / "trial"
    target = [1.126, 0.65, 0.0]
    done = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "trial", "--seed", "301", "--planner", "uct_online",
         "--scenario_text", "perception: {mode: ground_truth}", "--target_m", ",".join(map(str, target)),
         "--out", str(out)],
        capture_output=True, text=True, timeout=600, env={**os.environ, "CATCHTHROW_CACHE": str(cache)},
    )
    assert done.returncode == 0, done.stderr[-2000:]
    record = json.loads((out / "record.json").read_text())
    assert record["target_m"] == target
    assert record["success"], record.get("failure")
    assert record["landing_error_m"] < 0.041
    assert not [p.name for p in cache.iterdir() if p.name.startswith(("throw_design", "release_library"))]


def test_a_bad_target_is_one_line_and_exit_2(tmp_path):
    for bad, key in (("1,2", "--target_m"), ("9,0,0", "--target_m"), ("1,0,5", "--target_m")):
        done = subprocess.run(
            [sys.executable, "-m", "catchthrow.cli", "trial", "--target_m", bad, "--out", str(tmp_path / "t")],
            capture_output=True, text=True, timeout=120,
        )
        assert done.returncode == 2, (bad, done.stderr)
        assert len(done.stderr.strip().splitlines()) == 1 and key in done.stderr, done.stderr
        assert not (tmp_path / "t").exists()


def test_a_committed_catch_prepares_its_release_and_the_next_replaces_it(online):
    """On the 0.4 m table, 14° off the line, no re-aimed library release suits these catch states
    (config_mismatch for all 8 without preparation; the oracle throws from all 8). Prepared for the
    planned catch state, the planner throws; each preparation replaces the last, so a reused diagram's
    next trial never sees it; the hardware controller's planner (prepares=False) does not prepare."""
    scenario, design = online
    table = _at(scenario, (1.2, 0.3, 0.4))
    states = [(np.asarray(q), np.asarray(qd)) for q, qd in design.catch_states[:4]]
    unprepared = ScenarioThrowPlanner(table, design, prepares=False)
    assert not any(isinstance(unprepared.plan(0.0, q, qd, np.zeros(7)), ThrowPlan) for q, qd in states)
    planner = ScenarioThrowPlanner(table, design)
    base = len(planner.design.library)
    thrown = 0
    for q, qd in states:
        planner.prepare(q, qd)
        assert len(planner.design.library) == base + 1
        thrown += isinstance(planner.plan(0.0, q, qd, np.zeros(7)), ThrowPlan)
    assert thrown >= 3
    # At the design target a catch its library covers needs no preparation: nothing changes.
    plain = ScenarioThrowPlanner(scenario, design)
    plain.prepare(*states[0])
    assert plain.design is design


def test_the_fsm_prepares_once_per_catch_its_lead_before_the_intercept():
    from catchthrow.planning import fsm as fsm_mod
    from catchthrow.planning.catch import CatchPlan

    calls = []

    class Recording(ThrowPlanner):
        def plan(self, *a):
            raise AssertionError("not confirmed in this test")

        def prepare(self, q_i, qd_i):
            calls.append(np.asarray(q_i).copy())

    scenario = load_scenario(scenario_name="default", scenario_text="simulation: {fidelity: kinematic}")
    settings = fsm_mod.FsmSettings.of_scenario(scenario, np.zeros(7))
    plan = CatchPlan(t_plan_s=0.1, t_intercept_s=0.5, q_intercept_rad=np.ones(7), qd_intercept_radps=np.zeros(7),
                     p_intercept_m=np.array([5.0, 5.0, 5.0]), trajectory=None, peak_speed_ratio=0.5)

    class Seen:
        def catch_plan(self):
            return plan

        def arm_state(self):
            return np.zeros(7), np.zeros(7)

        def prediction(self):
            return None

    state = fsm_mod.FsmState(mode=fsm_mod.Mode.PRE_GRASP)
    lead = 0.5 - fsm_mod.PREPARE_LEAD_S
    for t in (lead - 0.02, lead - 0.01):
        state = fsm_mod.step(state, t, Seen(), settings, Recording())
    assert not calls
    for t in (lead, lead + 0.01, 0.44):
        state = fsm_mod.step(state, t, Seen(), settings, Recording())
    assert len(calls) == 1 and state.prepared_for_plan_s == 0.1


def test_the_fsm_prepares_again_for_a_new_catch_plan_and_under_contact_for_the_confirmed_state():
    """A re-plan moves the catch: the throw planner prepares for the plan in
    force. Under contact the throw starts when the fingers' stall confirms the
    grasp, DYNAMIC_CONFIRMATION_DELAY_S after the intercept on the
    follow-through: that is the state prepared for."""
    from catchthrow.planning import fsm as fsm_mod
    from catchthrow.planning.catch import CatchPlan

    calls = []

    class Recording(ThrowPlanner):
        def plan(self, *a):
            raise AssertionError("not confirmed in this test")

        def prepare(self, q_i, qd_i):
            calls.append((np.asarray(q_i).copy(), np.asarray(qd_i).copy()))

    # A catch motion through the intercept at 0.5 s and on past it.
    motion = CubicHermiteTrajectory([0.0, 0.5, 0.7], [np.zeros(7), np.ones(7), 1.2 * np.ones(7)],
                                    [np.zeros(7), np.ones(7), np.zeros(7)])
    plans = [CatchPlan(t_plan_s=t_plan, t_intercept_s=0.5, q_intercept_rad=np.ones(7), qd_intercept_radps=np.ones(7),
                       p_intercept_m=np.array([5.0, 5.0, 5.0]), trajectory=motion, peak_speed_ratio=0.5)
             for t_plan in (0.05, 0.2)]
    now = {"plan": plans[0]}

    class Seen:
        def catch_plan(self):
            return now["plan"]

        def arm_state(self):
            return np.zeros(7), np.zeros(7)

        def prediction(self):
            return None

    scenario = load_scenario(scenario_name="default", scenario_text="simulation: {fidelity: dynamic}")
    settings = fsm_mod.FsmSettings.of_scenario(scenario, np.zeros(7))
    state = fsm_mod.FsmState(mode=fsm_mod.Mode.PRE_GRASP)
    state = fsm_mod.step(state, 0.15, Seen(), settings, Recording())
    state = fsm_mod.step(state, 0.16, Seen(), settings, Recording())
    now["plan"] = plans[1]
    state = fsm_mod.step(state, 0.21, Seen(), settings, Recording())
    assert len(calls) == 2 and state.prepared_for_plan_s == 0.2
    t_c = 0.5 + fsm_mod.DYNAMIC_CONFIRMATION_DELAY_S
    np.testing.assert_allclose(calls[-1][0], motion.position(t_c))
    np.testing.assert_allclose(calls[-1][1], motion.velocity(t_c))
    assert not np.allclose(calls[-1][0], plans[1].q_intercept_rad)


def test_at_its_own_target_the_planner_prepares_only_for_a_catch_its_library_does_not_cover(online):
    """A catch its library covers leaves the library as designed; one none of
    its nearest entries suits (the design's first catch state turned 0.5 rad
    at joint 1) gets a release of its own, which the throw at t_c uses."""
    from catchthrow.planning import online_release

    scenario, design = online
    planner = ScenarioThrowPlanner(scenario, design)
    q, qd = (np.asarray(x, float) for x in design.catch_states[0])
    planner.prepare(q, qd)
    assert planner.design.library.entries == design.library.entries
    far = q + 0.5 * np.eye(7)[0]
    assert online_release.library_choice(design.library, "cubic", far, qd, np.zeros(7)) is None
    assert not isinstance(ScenarioThrowPlanner(scenario, design).plan(0.0, far, qd, np.zeros(7)), ThrowPlan)
    planner.prepare(far, qd)
    assert len(planner.design.library) == len(design.library) + 1
    assert isinstance(planner.plan(0.0, far, qd, np.zeros(7)), ThrowPlan)
    planner.prepare(q, qd)  # the next catch: the last one's release is gone
    assert planner.design.library.entries == design.library.entries
