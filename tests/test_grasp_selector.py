"""The grasp selector's re-planning and commit (systems/grasp_selector.py).

The selector re-plans every `replan_period_s` when the prediction moves the
planned intercept by REPLAN_SHIFT_M or more, from the arm state its current
plan has at that instant, and freezes the plan `commit_before_intercept_s`
before the intercept. Each test fixes the `prediction` input, advances the
system's own clock and reads `catch_plan` / the selector state.
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from catchthrow.config import with_overrides
from catchthrow.config.launcher import nominal_launch
from catchthrow.planning.catch import CatchPlan, NoCatch, plan_catch_for, ready_posture
from catchthrow.planning.prediction import BallPrediction
from catchthrow.systems.grasp_selector import REPLAN_SHIFT_M, GraspSelector

SEED = 300


@pytest.fixture(scope="module")
def nominal(scenario):
    launch = nominal_launch(scenario)
    return BallPrediction(0.0, np.asarray(launch.position_m, float), np.asarray(launch.velocity_mps, float))


@pytest.fixture(scope="module")
def q_ready(scenario, nominal):
    # As the design derives it (planning/design.py), without computing a whole throw design.
    return ready_posture(nominal, scenario.base_position_m(), scenario.catch.ready_shoulder_distance_m)


def _selector(scenario, q_ready, **kwargs):
    sel = GraspSelector(
        catch=scenario.catch, base_m=scenario.base_position_m(), q_ready_rad=q_ready, trial_seed=SEED, **kwargs
    )
    sim = Simulator(sel)
    return sel, sim, sim.get_mutable_context()


def _moved(prediction: BallPrediction, dp_m) -> BallPrediction:
    return BallPrediction(prediction.t0_s, prediction.p0_m + np.asarray(dp_m, float), prediction.v0_mps)


def _plan(sel, ctx):
    return sel.GetOutputPort("catch_plan").Eval(ctx)


def test_no_plan_before_a_prediction_then_one_at_the_first_update(scenario, q_ready, nominal):
    sel, sim, ctx = _selector(scenario, q_ready)
    sel.GetInputPort("prediction").FixValue(ctx, None)
    sim.AdvanceTo(2.5 * scenario.catch.replan_period_s)
    assert _plan(sel, ctx) is None and sel.selector_state(ctx).calls == 0
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(3.5 * scenario.catch.replan_period_s)
    plan = _plan(sel, ctx)
    assert isinstance(plan, CatchPlan)
    assert plan.t_plan_s == pytest.approx(3 * scenario.catch.replan_period_s)
    assert sel.selector_state(ctx).calls == 1


def test_with_a_step_the_first_plan_is_made_at_the_first_prediction_not_the_next_tick(scenario, q_ready, nominal):
    period = scenario.catch.replan_period_s
    sel, sim, ctx = _selector(scenario, q_ready, step_s=0.001)
    sel.GetInputPort("prediction").FixValue(ctx, None)
    sim.AdvanceTo(2.2 * period)
    assert _plan(sel, ctx) is None
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(2.2 * period + 0.0015)
    plan = _plan(sel, ctx)
    assert isinstance(plan, CatchPlan)
    assert plan.t_plan_s == pytest.approx(2.2 * period + 0.001, abs=1e-9)  # the next step, not 3 × period
    assert sel.selector_state(ctx).calls == 1
    # Then only on the re-plan ticks (the prediction is unchanged: no re-plan).
    sim.AdvanceTo(4.5 * period)
    assert _plan(sel, ctx) is plan and sel.selector_state(ctx).calls == 1


def _over_the_robot(scenario, nominal) -> BallPrediction:
    """The nominal path 2 m higher: it passes over the arm, never in reach."""
    return _moved(nominal, [0.0, 0.0, 2.0])


def test_a_no_catch_is_final_at_once_without_retries(scenario, q_ready, nominal):
    sel, sim, ctx = _selector(scenario, q_ready)
    sel.GetInputPort("prediction").FixValue(ctx, _over_the_robot(scenario, nominal))
    sim.AdvanceTo(0.001)
    plan = _plan(sel, ctx)
    assert isinstance(plan, NoCatch) and plan.reason.value == "workspace_boundary"
    sim.AdvanceTo(4 * scenario.catch.replan_period_s + 0.001)
    assert _plan(sel, ctx) is plan and sel.selector_state(ctx).calls == 1


def test_with_retries_a_no_catch_waits_for_the_next_frames_until_the_ball_has_passed(scenario, q_ready, nominal):
    period = scenario.catch.replan_period_s
    sel, sim, ctx = _selector(scenario, q_ready, retry_after_no_catch=True)
    over = _over_the_robot(scenario, nominal)
    sel.GetInputPort("prediction").FixValue(ctx, over)
    sim.AdvanceTo(0.001)
    assert _plan(sel, ctx) is None  # no plan yet: the arm holds its posture
    assert isinstance(sel.selector_state(ctx).pending, NoCatch)
    # The same path on the next ticks: not planned again.
    sim.AdvanceTo(3 * period + 0.001)
    assert _plan(sel, ctx) is None and sel.selector_state(ctx).calls == 1
    # A newer frame moves the path (still out of reach): planned again.
    sel.GetInputPort("prediction").FixValue(ctx, _moved(over, [0.0, 0.0, 0.05]))
    sim.AdvanceTo(4 * period + 0.001)
    assert _plan(sel, ctx) is None and sel.selector_state(ctx).calls == 2
    # A later frame shows the true path: caught.
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(5 * period + 0.001)
    assert isinstance(_plan(sel, ctx), CatchPlan) and sel.selector_state(ctx).calls == 3
    # A path that stays out of reach: final once the ball is past its
    # closest approach to the shoulder (about 0.6 s into the flight).
    sel, sim, ctx = _selector(scenario, q_ready, retry_after_no_catch=True)
    sel.GetInputPort("prediction").FixValue(ctx, over)
    sim.AdvanceTo(0.3)
    assert _plan(sel, ctx) is None
    sim.AdvanceTo(1.2)
    final = _plan(sel, ctx)
    assert isinstance(final, NoCatch) and final.reason.value == "workspace_boundary"
    assert sel.selector_state(ctx).calls == 1


def test_a_moved_prediction_is_replanned_after_the_period_from_the_planned_arm_state(scenario, q_ready, nominal):
    period = scenario.catch.replan_period_s
    sel, sim, ctx = _selector(scenario, q_ready)
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(0.001)
    first = _plan(sel, ctx)
    assert isinstance(first, CatchPlan) and first.t_plan_s == 0.0
    np.testing.assert_allclose(first.p_intercept_m, nominal.position(first.t_intercept_s), atol=1e-9)
    # The ball turns out 30 mm further along +y: the intercept moves by that much.
    moved = _moved(nominal, [0.0, 0.03, 0.0])
    assert np.linalg.norm(moved.position(first.t_intercept_s) - first.p_intercept_m) > REPLAN_SHIFT_M
    sel.GetInputPort("prediction").FixValue(ctx, moved)
    # Not before the next re-planning instant.
    sim.AdvanceTo(period - 0.001)
    assert _plan(sel, ctx) is first and sel.selector_state(ctx).calls == 1
    sim.AdvanceTo(period + 0.001)
    second = _plan(sel, ctx)
    assert isinstance(second, CatchPlan) and second is not first
    assert sel.selector_state(ctx).calls == 2
    assert second.t_plan_s == pytest.approx(period)
    # On the new prediction, not the old one.
    np.testing.assert_allclose(second.p_intercept_m, moved.position(second.t_intercept_s), atol=1e-9)
    assert np.linalg.norm(second.p_intercept_m - nominal.position(second.t_intercept_s)) > 0.02
    # From where the old plan had the arm at that instant: the reference stays C¹.
    np.testing.assert_allclose(second.trajectory.position(period), first.trajectory.position(period), atol=1e-9)
    np.testing.assert_allclose(second.trajectory.velocity(period), first.trajectory.velocity(period), atol=1e-9)


def test_a_prediction_change_under_the_replan_shift_keeps_the_plan(scenario, q_ready, nominal):
    period = scenario.catch.replan_period_s
    sel, sim, ctx = _selector(scenario, q_ready)
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(0.001)
    first = _plan(sel, ctx)
    assert isinstance(first, CatchPlan)
    nudged = _moved(nominal, [0.0, 0.6 * REPLAN_SHIFT_M, 0.0])
    sel.GetInputPort("prediction").FixValue(ctx, nudged)
    sim.AdvanceTo(3 * period + 0.001)  # three re-planning instants
    assert _plan(sel, ctx) is first and sel.selector_state(ctx).calls == 1
    # Just over the threshold: re-planned at the next instant.
    sel.GetInputPort("prediction").FixValue(ctx, _moved(nominal, [0.0, 1.6 * REPLAN_SHIFT_M, 0.0]))
    sim.AdvanceTo(4 * period + 0.001)
    assert _plan(sel, ctx) is not first and sel.selector_state(ctx).calls == 2


def test_the_plan_is_frozen_within_the_commit_time_of_the_intercept(scenario, q_ready, nominal):
    # A 0.2 s window (default 0.15 s): its first instant is one at which a new
    # catch motion could still be found, so only the commit keeps the plan
    # (later, re-planning fails and the selector keeps the plan anyway).
    scenario = with_overrides(scenario, catch={"commit_before_intercept_s": 0.2})
    c = scenario.catch
    period = c.replan_period_s
    sel, sim, ctx = _selector(scenario, q_ready)
    sel.GetInputPort("prediction").FixValue(ctx, nominal)
    sim.AdvanceTo(0.001)
    plan = _plan(sel, ctx)
    assert isinstance(plan, CatchPlan)
    # The first re-planning instant inside the commit window, and the one before it.
    t_commit = plan.t_intercept_s - c.commit_before_intercept_s
    k = int(np.ceil(t_commit / period - 1e-9))
    t_first_frozen = k * period
    assert t_first_frozen - period < t_commit <= t_first_frozen
    sim.AdvanceTo(t_first_frozen - 0.001)  # the unchanged prediction kept the plan so far
    assert _plan(sel, ctx) is plan and sel.selector_state(ctx).calls == 1
    # Now the ball turns out 30 mm off: outside the commit window this would re-plan...
    moved = _moved(nominal, [0.0, 0.03, 0.0])
    assert np.linalg.norm(moved.position(plan.t_intercept_s) - plan.p_intercept_m) > REPLAN_SHIFT_M
    would_be = plan_catch_for(
        c,
        moved,
        t_now_s=t_first_frozen,
        q_now_rad=plan.trajectory.position(t_first_frozen),
        qd_now_radps=plan.trajectory.velocity(t_first_frozen),
        base_m=scenario.base_position_m(),
        rng=np.random.default_rng([c.selector_seed, SEED, 1]),
        q_ready_rad=q_ready,
    )
    assert isinstance(would_be, CatchPlan)  # ...and a plan would be found (the premise)
    assert np.linalg.norm(would_be.p_intercept_m - plan.p_intercept_m) > REPLAN_SHIFT_M
    # ...but inside it the catch motion is frozen, through the intercept.
    sel.GetInputPort("prediction").FixValue(ctx, moved)
    for t in (t_first_frozen + 0.001, t_first_frozen + period + 0.001, plan.t_intercept_s + 0.001):
        sim.AdvanceTo(t)
        assert _plan(sel, ctx) is plan, t
        assert sel.selector_state(ctx).calls == 1
