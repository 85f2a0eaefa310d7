"""The failure classification (sim/classify.py), branch by branch, from
hand-made measurements: each class, in its order of precedence, with the
measured quantity in its message."""

from __future__ import annotations

import dataclasses as dc

import numpy as np
import pytest

from catchthrow.config import load_scenario
from catchthrow.planning.failure import FailureReason as R
from catchthrow.records import FailureRecord
from catchthrow.sim.classify import classify_outcome, contact_failure, missed_grasp_failure, slip_failure
from catchthrow.sim.monitor import ContactMeasurements, MissedGraspEvent, MonitorOutcome, SlipEvent

SCENARIO = load_scenario(scenario_text="simulation: {fidelity: dynamic}")
TOL = SCENARIO.target.tolerance_m

CLEAN = ContactMeasurements(
    touched_hand=True, peak_contact_force_n=60.0, ball_slip_in_hand_m=0.001, drop_t_s=None, disturbed_t_s=None,
    tracking_error_at_release_rad=0.004, peak_torque_demand_ratio=np.full(7, 0.5), torque_saturation_s=0.0,
    torque_saturation_in_throw_s=0.0, restitution_by_surface={"finger_pad": 0.68}, hold_point_at_release_m=None,
    contact_relative_speed_mps=6.0,
)


def _reason(contact, landing_error_m=0.1, speed=0.9, fsm_failure=None):
    f = contact_failure(fsm_failure, contact, landing_error_m, SCENARIO, speed, fastest_joint_at=(5, 1.0))
    return None if f is None else (f.reason, f.message)


def test_a_clean_catch_that_lands_has_no_physical_cause_and_one_that_misses_is_left_to_landing_error():
    assert _reason(CLEAN, landing_error_m=0.01) is None
    assert _reason(CLEAN, landing_error_m=0.2) is None  # the caller makes it landing_error
    assert contact_failure(None, None, 0.2, SCENARIO) is None  # kinematic: no contact measurements


def test_a_catch_the_fsm_gave_up_on_is_bounce_out_if_the_ball_touched_the_hand_else_workspace_boundary():
    gave_up = FailureRecord(R.BOUNCE_OUT, "the fingers closed on nothing")
    reason, message = _reason(CLEAN, fsm_failure=gave_up)
    assert reason == R.BOUNCE_OUT and "60 N" in message
    reason, message = _reason(dc.replace(CLEAN, touched_hand=False), fsm_failure=gave_up)
    assert reason == R.WORKSPACE_BOUNDARY and "never touched" in message
    passed = FailureRecord(R.WORKSPACE_BOUNDARY, "the ball passed the gripper")
    assert _reason(CLEAN, fsm_failure=passed)[0] == R.BOUNCE_OUT
    other = FailureRecord(R.CONFIG_MISMATCH, "gap")
    assert _reason(CLEAN, fsm_failure=other) == (R.CONFIG_MISMATCH, "gap")  # the FSM's own, unchanged


def test_a_ball_another_ball_hit_fails_as_ball_collision_before_any_other_cause():
    hit = dc.replace(CLEAN, ball_collision_t_s=0.45, touched_hand=False)
    gave_up = FailureRecord(R.BOUNCE_OUT, "the fingers closed on nothing")
    assert contact_failure(gave_up, hit, None, SCENARIO, 0.9, t_failed_s=0.6).reason == R.BALL_COLLISION
    f = contact_failure(None, dc.replace(hit, touched_hand=True), 0.6, SCENARIO, 0.9)  # hit, landed 0.6 m off
    assert f.reason == R.BALL_COLLISION and "t = 0.450 s" in f.message
    # hit after the FSM had already failed: not the cause; hit and still on target: no failure
    assert contact_failure(gave_up, hit, None, SCENARIO, 0.9, t_failed_s=0.4).reason == R.WORKSPACE_BOUNDARY
    assert contact_failure(None, dc.replace(hit, touched_hand=True), 0.01, SCENARIO, 0.9) is None


def test_the_physical_classes_in_their_order():
    dropped = dc.replace(CLEAN, drop_t_s=0.63)
    assert _reason(dropped) == (R.DROP, "the held ball fell out of the hand at t = 0.630 s, before release")
    saturated = dc.replace(CLEAN, torque_saturation_s=0.05, torque_saturation_in_throw_s=0.05,
                           peak_torque_demand_ratio=np.array([0.5, 2.0, 0.5, 0.5, 0.5, 0.5, 0.5]))
    reason, message = _reason(saturated)
    assert reason == R.TORQUE_SATURATED and "joint 2 for 2.00x" in message and "50 ms" in message
    reason, message = _reason(saturated, landing_error_m=0.01, speed=1.2)  # landed, but too fast: the cause
    assert reason == R.TORQUE_SATURATED and "1.200 of its rated speed" in message
    assert _reason(saturated, landing_error_m=0.01) is None  # saturated briefly, landed, within speed
    reason, message = _reason(CLEAN, landing_error_m=0.01, speed=1.01)
    assert reason == R.JOINT_SPEED_EXCEEDED and "1.010" in message and "joint 6 at t = 1.000 s" in message
    slipped = dc.replace(CLEAN, ball_slip_in_hand_m=0.007)
    assert _reason(slipped) == (R.GRASP_SLIP, "the ball moved 7.0 mm in the hand during the throw (> 5 mm)")
    assert _reason(slipped, landing_error_m=0.01) is None  # a slip that still landed is no failure
    disturbed = dc.replace(CLEAN, disturbed_t_s=1.106)
    assert _reason(disturbed) == (R.RELEASE_DISTURBED, "the hand touched the ball again at t = 1.106 s, after letting it go")
    assert _reason(dc.replace(disturbed, ball_slip_in_hand_m=0.007))[0] == R.GRASP_SLIP  # slip first


def test_the_outcome_ranks_an_error_then_a_missed_grasp_then_the_fsm_then_slip_then_the_landing():
    kw = {"tolerance_m": TOL, "max_time_s": 4.0}
    fsm = FailureRecord(R.CONFIG_MISMATCH, "gap")
    slip = FailureRecord(R.GRASP_SLIP, "slipped")
    missed = FailureRecord(R.MISSED_GRASP, "empty")
    assert classify_outcome(fsm, "RuntimeError: x", 0.0, **kw).reason == R.SIM_ERROR
    assert classify_outcome(fsm, None, None, missed_grasp=missed, slip=slip, **kw) is missed
    assert classify_outcome(fsm, None, None, slip=slip, **kw) is fsm
    assert classify_outcome(None, None, None, slip=slip, **kw) is slip
    timeout = classify_outcome(None, None, None, **kw)
    assert timeout.reason == R.SIM_ERROR and "max_time_s = 4.0" in timeout.message
    miss = classify_outcome(None, None, 0.0525, **kw)
    assert miss.reason == R.LANDING_ERROR and "52.5 mm" in miss.message
    assert classify_outcome(None, None, TOL, **kw) is None


@pytest.mark.parametrize("make, reason", [
    (lambda: slip_failure(MonitorOutcome(None, None, SlipEvent(0.61, 5.25, 3.0), 5.25, None)), R.GRASP_SLIP),
    (lambda: missed_grasp_failure(MonitorOutcome(None, None, None, 0.0, None,
                                                 missed_grasp=MissedGraspEvent(0.5, 0.06, 0.05))), R.MISSED_GRASP),
])
def test_the_monitors_events_become_their_classes(make, reason):
    assert make().reason == reason
