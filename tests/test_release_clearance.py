"""The release clearance check (planning/release_clearance.py) on throws made
by hand: a ball released along the fingers' closing axis meets a finger, one
released out of the opening does not, and the wrist turn that clears the
first leaves its release point and velocity, and so its landing, alone."""

from __future__ import annotations

import numpy as np
import pytest

from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.release_clearance import CLEARANCE_MARGIN_M, ball_clearance_m, turn_for_clearance
from catchthrow.planning.throw import ThrowPlan
from catchthrow.robot import kinematics
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS

BASE_M = np.zeros(3)
BALL_RADIUS_M = 0.035
OPEN_WIDTH_M = 0.110
OPEN_AFTER_S = 0.0065  # the fingers fully open Δt_g after they start opening, 3.5 ms before t_r
Q_R = np.array([0.4, 0.6, -0.2, -1.3, 0.3, 0.9, 0.1])
T_C_S, T_R_S, T_END_S = 0.0, 0.45, 0.60


def _throw(direction_G, speed_mps=1.5) -> ThrowPlan:
    """A throw that releases the ball at `speed_mps` along `direction_G` (in the gripper frame at q_r)."""
    R = kinematics.gripper_pose(Q_R)[:3, :3]
    J = kinematics.translational_jacobian(Q_R)
    v = speed_mps * R @ (np.asarray(direction_G, float) / np.linalg.norm(direction_G))
    qd_r = J.T @ np.linalg.solve(J @ J.T, v)
    q_c = Q_R - qd_r * (T_R_S - T_C_S) / 2
    q_f = Q_R + qd_r * (T_END_S - T_R_S) / 2
    traj = CubicHermiteTrajectory([T_C_S, T_R_S, T_END_S], [q_c, Q_R, q_f], [np.zeros(7), qd_r, np.zeros(7)])
    return ThrowPlan(traj, T_C_S, T_R_S, Q_R, qd_r, np.zeros(7), [("THROW", T_C_S, T_R_S)])


def _check(throw):
    return ball_clearance_m(throw, BASE_M, BALL_RADIUS_M, OPEN_WIDTH_M, OPEN_AFTER_S)


def test_a_ball_thrown_along_the_closing_axis_meets_a_finger_and_one_out_of_the_opening_does_not():
    sideways = _check(_throw([1.0, 0.0, 0.0]))
    assert not sideways.clear and sideways.gap_m < 0 and sideways.shape == "right_finger"
    assert T_R_S < sideways.t_s < T_END_S
    other_way = _check(_throw([-1.0, 0.0, 0.0]))
    assert not other_way.clear and other_way.shape == "left_finger"
    out_of_the_opening = _check(_throw([0.0, 1.0, 0.0]))
    assert out_of_the_opening.clear and out_of_the_opening.gap_m >= CLEARANCE_MARGIN_M


def test_a_wider_opening_lets_a_slightly_sideways_ball_pass():
    throw = _throw([0.25, 1.0, 0.0])
    assert ball_clearance_m(throw, BASE_M, BALL_RADIUS_M, 0.110, OPEN_AFTER_S).gap_m > ball_clearance_m(
        throw, BASE_M, BALL_RADIUS_M, 0.080, OPEN_AFTER_S
    ).gap_m


def test_the_wrist_turn_clears_a_blocked_release_and_leaves_its_flight_alone():
    blocked = _throw([1.0, 0.0, 0.0])
    turned, check, turn_rad = turn_for_clearance(
        blocked, T_C_S + 0.03, BASE_M, BALL_RADIUS_M, OPEN_WIDTH_M, OPEN_AFTER_S, VELOCITY_LIMIT_RADPS
    )
    assert turned is not None and check.clear and turn_rad != 0.0
    assert turned.trajectory.within_limits(np.full(7, np.inf), VELOCITY_LIMIT_RADPS)
    q_a, qd_a = blocked.trajectory.state(T_R_S)
    q_b, qd_b = turned.trajectory.state(T_R_S)
    np.testing.assert_allclose(q_b[:6], q_a[:6], atol=1e-12)  # only the wrist moved
    assert q_b[6] - q_a[6] == pytest.approx(turn_rad)
    # p_GB lies on joint 7's axis: the same release point and velocity, so the same landing.
    np.testing.assert_allclose(kinematics.point_position(q_b), kinematics.point_position(q_a), atol=1e-12)
    np.testing.assert_allclose(kinematics.point_velocity(q_b, qd_b), kinematics.point_velocity(q_a, qd_a), atol=1e-9)
    np.testing.assert_allclose(turned.trajectory.state(T_C_S + 0.02)[0], blocked.trajectory.state(T_C_S + 0.02)[0])


def test_a_clear_release_is_kept_as_it_is_and_a_hopeless_one_is_refused():
    clear = _throw([0.0, 1.0, 0.0])
    kept, check, turn = turn_for_clearance(clear, 0.03, BASE_M, BALL_RADIUS_M, OPEN_WIDTH_M, OPEN_AFTER_S, VELOCITY_LIMIT_RADPS)
    assert kept is clear and check.clear and turn == 0.0
    # No time left to turn: refused, with the first check.
    blocked = _throw([1.0, 0.0, 0.0])
    refused, check, turn = turn_for_clearance(
        blocked, T_R_S, BASE_M, BALL_RADIUS_M, OPEN_WIDTH_M, OPEN_AFTER_S, VELOCITY_LIMIT_RADPS
    )
    assert refused is None and not check.clear and turn == 0.0
    # Joint 7 held to a crawl: no turn is fast enough.
    slow = VELOCITY_LIMIT_RADPS.copy()
    slow[6] = 0.05
    refused, _, _ = turn_for_clearance(blocked, 0.03, BASE_M, BALL_RADIUS_M, OPEN_WIDTH_M, OPEN_AFTER_S, slow)
    assert refused is None


def test_the_fsm_throws_the_planners_fallback_when_no_turn_clears_and_refuses_without_one():
    """The FSM's check once after t_c (planning/fsm.py): a blocked throw no
    wrist turn clears (joint 7 held to a crawl) is replaced by the throw
    planner's fallback when that one clears, and refused `release_blocked`
    when the planner has none."""
    import dataclasses as dc

    from catchthrow.config import load_scenario
    from catchthrow.planning import fsm as fsm_steps
    from catchthrow.planning.failure import FailureReason
    from catchthrow.planning.throw_planner import ThrowPlanner

    slow = VELOCITY_LIMIT_RADPS.copy()
    slow[6] = 0.05
    settings = dc.replace(fsm_steps.FsmSettings.of_scenario(load_scenario(), Q_R), base_m=BASE_M,
                          ball_radius_m=BALL_RADIUS_M, open_width_m=OPEN_WIDTH_M, throw_velocity_limit_radps=slow)
    blocked, clear = _throw([1.0, 0.0, 0.0]), _throw([0.0, 1.0, 0.0])
    state = fsm_steps.FsmState(mode=fsm_steps.Mode.GRASP_SUCCESS, t_c_s=T_C_S, q_c=Q_R, qd_c=np.zeros(7), throw=blocked)

    class Planner(ThrowPlanner):
        def __init__(self, other):
            self.other, self.asked = other, []

        def plan(self, t_c_s, q_c, qd_c, qdd_c):
            raise AssertionError("not asked here")

        def fallback(self, t_s, q, qd, qdd):
            self.asked.append((t_s, q.copy(), qd.copy()))
            return self.other

    with_one = Planner(clear)
    after = fsm_steps._clear_release(state, 0.03, settings, with_one)
    assert after.mode == fsm_steps.Mode.GRASP_SUCCESS and after.throw is clear and after.release_clearance.clear
    (t_s, q, qd), = with_one.asked  # asked once, from the reference's own state then (C¹)
    assert t_s == 0.03
    np.testing.assert_allclose(q, blocked.trajectory.state(0.03)[0])
    np.testing.assert_allclose(qd, blocked.trajectory.state(0.03)[1])
    for planner in (Planner(None), Planner(blocked)):
        refused = fsm_steps._clear_release(state, 0.03, settings, planner)
        assert refused.mode == fsm_steps.Mode.FAILED and refused.failure == FailureReason.RELEASE_BLOCKED
