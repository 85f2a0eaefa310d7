"""Why a simulated trial failed, from what it measured: the failure
classification (SPEC §5, paper Table 5, and the dynamic fidelity's physical
causes). Measurement lives in the monitor and the trace; judgement here.
Pure: no Drake."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from catchthrow.config import Scenario
from catchthrow.planning.failure import FailureReason
from catchthrow.records.trial_record import FailureRecord

if TYPE_CHECKING:  # types only: the monitor imports Drake
    from catchthrow.sim.monitor import MonitorOutcome


def slip_failure(outcome: MonitorOutcome) -> FailureRecord | None:
    """`grasp_slip` when the monitor found the grip too weak for the ride
    (m ‖a − g‖ > 2 μ F_grip; the only place slip is decided)."""
    slip = outcome.slip
    if slip is None:
        return None
    return FailureRecord(
        FailureReason.GRASP_SLIP,
        f"the ball slipped from the grip before release at t = {slip.t_s:.3f} s: the ride needed "
        f"m‖a − g‖ = {slip.force_n:.2f} N > 2μF_grip = {slip.capacity_n:.2f} N",
    )


def missed_grasp_failure(outcome: MonitorOutcome) -> FailureRecord | None:
    """`missed_grasp` when the planner confirmed from what perception published
    but the monitor found the true ball not within ε_c of the hand at t_c
    (eq. 1 on the truth; the only place this is decided)."""
    missed = outcome.missed_grasp
    if missed is None:
        return None
    return FailureRecord(
        FailureReason.MISSED_GRASP,
        f"the planner confirmed the grasp at t_c = {missed.t_c_s:.3f} s from the estimate, but the true ball was "
        f"{missed.distance_m * 1000:.1f} mm from the grasp point (ε_c = {missed.epsilon_c_m * 1000:.0f} mm): "
        f"nothing caught",
    )


def contact_failure(
    fsm_failure: FailureRecord | None, contact, landing_error_m: float | None, scenario: Scenario,
    max_joint_speed_ratio: float | None = None, *, fastest_joint_at: tuple[int, float] | None = None,
    t_failed_s: float | None = None,
) -> FailureRecord | None:
    """Dynamic fidelity: the physical cause of a failed trial, from what the
    contact simulation measured (each with its measured quantity), or the
    FSM's own failure refined by it, or None when no physical cause applies.

    A catch the FSM gave up on: `bounce_out` when the ball touched the hand
    (it left before the grasp held), `workspace_boundary` when it never did.
    A caught ball dropped before release: `drop`. A throw whose torque
    demand saturated between t_c and t_r and that then missed, or drove a
    joint past its rated speed: `torque_saturated` (the cause). A simulated
    joint above its rated speed anywhere in the trace
    (`max_joint_speed_ratio` > 1; at `fastest_joint_at` = (joint index, t)):
    `joint_speed_exceeded`, landed or not (the iiwa's safety controller would
    have stopped the arm). A trial that missed the target after the catch:
    `grasp_slip` (the ball moved in the hand by more than
    `gripper.slip_threshold_m`), `release_disturbed`; none of them:
    `landing_error` (decided by the caller). Before all of them, in a
    stream: `ball_collision` when another ball hit this one before whatever
    then failed (before the FSM's failure at `t_failed_s`, if it failed).
    """
    if contact is None:
        return fsm_failure
    too_fast = max_joint_speed_ratio is not None and max_joint_speed_ratio > 1.0
    missed = landing_error_m is None or landing_error_m > scenario.target.tolerance_m
    hit_s = getattr(contact, "ball_collision_t_s", None)  # a stream's (ContactMeasurements has it; a test's may not)
    failed = fsm_failure is not None or contact.drop_t_s is not None or too_fast or missed
    if hit_s is not None and failed and (fsm_failure is None or t_failed_s is None or hit_s <= t_failed_s + 1e-9):
        then = "" if fsm_failure is None else f"; then: {fsm_failure.message}"
        return FailureRecord(FailureReason.BALL_COLLISION, f"another ball hit this one at t = {hit_s:.3f} s{then}")
    if fsm_failure is not None:
        if fsm_failure.reason in (FailureReason.BOUNCE_OUT, FailureReason.WORKSPACE_BOUNDARY):
            if contact.touched_hand:
                return FailureRecord(
                    FailureReason.BOUNCE_OUT,
                    f"the ball touched the hand (peak contact force {contact.peak_contact_force_n:.0f} N) "
                    f"but left before the grasp held ({fsm_failure.message})",
                )
            if fsm_failure.reason == FailureReason.BOUNCE_OUT:
                return FailureRecord(FailureReason.WORKSPACE_BOUNDARY, f"the ball never touched the hand ({fsm_failure.message})")
        return fsm_failure
    if contact.drop_t_s is not None:
        return FailureRecord(
            FailureReason.DROP, f"the held ball fell out of the hand at t = {contact.drop_t_s:.3f} s, before release"
        )
    where = "" if fastest_joint_at is None else f" (joint {fastest_joint_at[0] + 1} at t = {fastest_joint_at[1]:.3f} s)"
    if contact.torque_saturation_in_throw_s > 0 and (too_fast or missed):
        # The cause of what followed: the arm could not follow the throw (it lagged, then caught up too fast).
        worst = int(np.argmax(contact.peak_torque_demand_ratio))
        then = f"; a joint then reached {max_joint_speed_ratio:.3f} of its rated speed{where}" if too_fast else ""
        return FailureRecord(
            FailureReason.TORQUE_SATURATED,
            f"the throw asked joint {worst + 1} for {contact.peak_torque_demand_ratio[worst]:.2f}x its rated torque; "
            f"saturated for {contact.torque_saturation_in_throw_s * 1000:.0f} ms between t_c and t_r{then}",
        )
    if too_fast:
        # Whatever the landing: the real arm's safety controller would have stopped it there.
        return FailureRecord(
            FailureReason.JOINT_SPEED_EXCEEDED,
            f"a simulated joint reached {max_joint_speed_ratio:.3f} of its rated speed{where}; "
            "the iiwa's safety controller stops the arm above 1",
        )
    if not missed:
        return None
    slip_m = contact.ball_slip_in_hand_m
    if slip_m is not None and slip_m > scenario.gripper.slip_threshold_m:
        return FailureRecord(
            FailureReason.GRASP_SLIP,
            f"the ball moved {slip_m * 1000:.1f} mm in the hand during the throw "
            f"(> {scenario.gripper.slip_threshold_m * 1000:.0f} mm)",
        )
    if contact.disturbed_t_s is not None:
        return FailureRecord(
            FailureReason.RELEASE_DISTURBED,
            f"the hand touched the ball again at t = {contact.disturbed_t_s:.3f} s, after letting it go",
        )
    return None


def classify_outcome(
    fsm_failure: FailureRecord | None,
    error: str | None,
    landing_error_m: float | None,
    *,
    tolerance_m: float,
    max_time_s: float,
    slip: FailureRecord | None = None,
    missed_grasp: FailureRecord | None = None,
) -> FailureRecord | None:
    """The trial's failure (SPEC §5) from what it measured, or None.

    A simulator exception outranks everything; then a missed grasp (the true
    ball was not in the hand at t_c: nothing was caught, so a throw the FSM
    rejected at t_c is not the reason); then the FSM's own failure; then a
    grasp slip the monitor measured; a trial that neither failed nor landed
    ran out of time (`sim_error`); a landing farther than the tolerance is
    `landing_error`.
    """
    if error is not None:
        return FailureRecord(FailureReason.SIM_ERROR, error)
    if missed_grasp is not None:
        return missed_grasp
    if fsm_failure is not None:
        return fsm_failure
    if slip is not None:
        return slip
    if landing_error_m is None:
        return FailureRecord(FailureReason.SIM_ERROR, f"no terminal state by max_time_s = {max_time_s} s")
    if landing_error_m > tolerance_m:
        return FailureRecord(
            FailureReason.LANDING_ERROR,
            f"landed {landing_error_m * 1000:.1f} mm from the target (tolerance {tolerance_m * 1000:.0f} mm)",
        )
    return None
