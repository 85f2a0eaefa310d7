"""The trial record's assembly: what a trial measured, into the typed
record of catchthrow.records. Both kinds of record are made by
`trial_record`, so they cannot drift apart:

- `simulated_record`: a trial that ran (sim/trial.py), from the planner's FSM,
  the monitor's outcome and the trace;
- `error_record`: a trial that raised or whose worker died (runner), every
  measured field empty and `failure.reason = "sim_error"`.

No Drake here: what needs the plant (γ, the torque audit) and the perception
systems is measured by sim/trial.py and handed in.
"""

from __future__ import annotations

import contextlib
from typing import TYPE_CHECKING

import numpy as np

from catchthrow.config import Scenario
from catchthrow.config.launcher import Launch, draw_launch
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.fsm import Mode
from catchthrow.records.trial_record import (
    ContactRecord,
    FailureRecord,
    FsmEntry,
    LandingRecord,
    PerceptionRecord,
    PhaseRecord,
    ReleaseRecord,
    TrialRecord,
    Vector,
)
from catchthrow.robot import kinematics
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS
from catchthrow.sim import trace as trace_metrics
from catchthrow.sim.classify import classify_outcome, contact_failure, missed_grasp_failure, slip_failure

if TYPE_CHECKING:  # types only: the monitor imports Drake, this module does not need it
    from catchthrow.planning.fsm import FsmState
    from catchthrow.sim.monitor import MonitorOutcome

__all__ = ["PerceptionRecord", "error_record", "simulated_record", "trial_record"]


def _vector(x) -> Vector | None:
    return None if x is None else tuple(np.asarray(x, dtype=float).tolist())


def trial_record(scenario: Scenario, seed: int, launch: Launch | None, **measured) -> TrialRecord:
    """The one constructor of a record: what was run from the scenario, what happened as given."""
    return TrialRecord(
        seed=int(seed),
        scenario=scenario.name,
        planner=scenario.throw.planner,
        order=scenario.throw.order,
        mode=scenario.simulation.fidelity,
        perception=scenario.perception.mode,
        target_m=_vector(scenario.target_position_m()),
        launch=launch,
        **measured,
    )


def error_record(scenario: Scenario, seed: int, message: str, wall_time_s: float | None = None) -> dict:
    """The JSON record of a trial that raised or whose worker died: SPEC §5
    fields, nothing measured, `failure.reason = "sim_error"` with `message`."""
    launch = None
    with contextlib.suppress(Exception):  # a scenario that cannot even draw its launch still gets a record
        launch = draw_launch(scenario, seed)
    rec = trial_record(
        scenario, seed, launch, failure=FailureRecord(FailureReason.SIM_ERROR, message), wall_time_s=wall_time_s
    )
    return rec.to_json_dict()


# --------------------------------------------------------------------------
# A simulated trial.


def _phases(scenario: Scenario, fsm: FsmState, landing: LandingRecord | None) -> tuple[PhaseRecord, ...]:
    """PRE_GRASP from detection to t_c, the throw plan's phases, then release and free flight."""
    out = []

    def add(name, a, b):
        if a is not None and b is not None and b >= a:
            out.append(PhaseRecord(name, float(a), float(b)))

    t_end = landing.t_s if landing else None
    if fsm.t_c_s is not None:
        add("PRE_GRASP", fsm.t_detect_s, fsm.t_c_s)
    throw = fsm.throw
    if throw is not None:
        for name, a, b in throw.phases:
            add(name, a, b)
        t_r = throw.t_release_s
        ramp = scenario.gripper.release_ramp_s
        if fsm.mode in (Mode.RELEASE, Mode.POST_RELEASE) or landing:
            add("RELEASE", t_r, t_r + ramp)
            add("POST_RELEASE", t_r + ramp, t_end)
    return tuple(out)


def _cycle_time_s(fsm: FsmState) -> float | None:
    """PRE_GRASP entry → RELEASE entry, from the FSM's own events (SPEC §5)."""
    events = dict(fsm.log)
    if "PRE_GRASP" not in events or "RELEASE" not in events:
        return None
    return events["RELEASE"] - events["PRE_GRASP"]


def _hold_and_trim(contact, fsm: FsmState) -> dict:
    """The hold point (measured on the plant, and as the pads sensed it) and the release trim."""
    out = {}
    if contact.hold_point_at_release_m is not None:
        out["hold_offset_mm"] = _vector((contact.hold_point_at_release_m - kinematics.P_GB_M) * 1e3)
    if fsm.release_clearance is not None:
        out["release_clearance_mm"] = float(fsm.release_clearance.gap_m * 1e3)
        out["release_turn_deg"] = float(np.degrees(fsm.release_turn_rad))
    trim = fsm.release_trim
    if trim is not None:
        out["release_trim"] = trim.reason
        out["release_trim_radps"] = float(np.max(np.abs(trim.delta_qd_radps)))
        out["release_trims"] = int(fsm.release_trims)
        if trim.p_G_ball_m is not None:
            out["hold_offset_sensed_mm"] = _vector((trim.p_G_ball_m - kinematics.P_GB_M) * 1e3)
    return out


def simulated_record(
    scenario: Scenario,
    seed: int,
    launch: Launch,
    fsm: FsmState,
    outcome: MonitorOutcome,
    trace: dict,
    *,
    error: str | None,
    gamma: float | None,
    max_torque_ratio: float | None,
    perception: PerceptionRecord,
    wall_time_s: float | None = None,
) -> TrialRecord:
    """The record of a trial that ran: the planner's FSM (its own log), the
    monitor's outcome (release, landing, slip), the trace's metrics, and what
    sim/trial.py measured on the plant (γ, torque ratio) and from perception."""
    target = np.asarray(scenario.target_position_m(), dtype=float)
    slip = slip_failure(outcome)
    missed_grasp = missed_grasp_failure(outcome)
    fsm_failure = None if fsm.failure is None else FailureRecord(fsm.failure, fsm.failure_message)
    # A slipped ball was confirmed (eq. 1) but not held to release, a missed
    # one confirmed from a wrong estimate but never in the hand: not caught.
    contact = outcome.contact
    caught = fsm.t_c_s is not None and slip is None and missed_grasp is None
    if contact is not None:
        caught = caught and contact.drop_t_s is None
    throw = fsm.throw
    release = None
    release_velocity_error = None
    if throw is not None and outcome.release is not None:
        q_r = throw.trajectory.position(throw.t_release_s)
        qd_r = throw.trajectory.velocity(throw.t_release_s)
        # eq. (10) at the point the release was planned for (p_GB, or the sensed hold point once trimmed)
        v0_planned = kinematics.point_velocity(q_r, qd_r, throw.p_G_ball_m)
        p_r = outcome.release.ball_position_m
        if p_r is None:  # kinematic: the ball is let go at p_GB of q_r
            p_r = kinematics.point_position(q_r) + scenario.base_position_m()
        release = ReleaseRecord(
            t_r_s=float(outcome.release.t_s),
            q_r=_vector(q_r),
            qd_r=_vector(qd_r),
            p_r_m=_vector(p_r),
            v0_planned_mps=_vector(v0_planned),
            ball_velocity_mps=_vector(outcome.release.ball_velocity_mps),
            ball_angular_velocity_radps=(
                _vector(outcome.release.ball_angular_velocity_radps)
                if scenario.flight.magnus and outcome.release.ball_angular_velocity_radps is not None else None
            ),
        )
        release_velocity_error = float(np.linalg.norm(np.asarray(outcome.release.ball_velocity_mps) - v0_planned))
    landing = None
    landing_error_m = None
    if outcome.landing is not None:
        point = np.asarray(outcome.landing.point_m)
        landing = LandingRecord(point_m=_vector(point), t_s=float(outcome.landing.t_s))
        landing_error_m = float(np.hypot(*(point[:2] - target[:2])))
    t, qd = trace["t_s"], trace["qd_radps"]
    max_joint_speed_ratio = fastest = None
    if len(t):
        ratios = np.abs(qd) / VELOCITY_LIMIT_RADPS
        i, j = np.unravel_index(int(np.argmax(ratios)), ratios.shape)
        max_joint_speed_ratio = float(ratios[i, j])
        fastest = (int(j), float(t[i]))
    if contact is not None and error is None:
        t_failed_s = fsm.log[-1][1] if fsm.log and fsm.log[-1][0] == "FAILED" else None
        fsm_failure = contact_failure(
            fsm_failure, contact, landing_error_m, scenario, max_joint_speed_ratio, fastest_joint_at=fastest,
            t_failed_s=t_failed_s,
        )
    failure = classify_outcome(
        fsm_failure, error, landing_error_m,
        tolerance_m=scenario.target.tolerance_m, max_time_s=scenario.simulation.max_time_s, slip=slip,
        missed_grasp=missed_grasp,
    )
    cycle_time_s = _cycle_time_s(fsm) if release is not None else None

    c1 = peak_accel = None
    if throw is not None:
        c1 = trace_metrics.c1_joint_velocity_jump_radps(t, qd, fsm.t_c_s)
        # Figure 8's peak: over the written throw, after t_c.
        peak_accel = trace_metrics.peak_ee_acceleration_mps2(trace, fsm.t_c_s, throw.trajectory.end_time_s)
    return trial_record(
        scenario, seed, launch,
        failure=failure,
        fsm=tuple(FsmEntry(s, t_s) for s, t_s in fsm.log),
        caught=bool(caught),
        t_c_s=fsm.t_c_s,
        q_c=_vector(fsm.q_c),
        qd_c=_vector(fsm.qd_c),
        transition_latency_s=fsm.transition_latency_s,
        t_c_state_error_rad=fsm.t_c_state_error_rad,
        t_c_state_error_radps=fsm.t_c_state_error_radps,
        release=release,
        landing=landing,
        landing_error_m=landing_error_m,
        success=bool(failure is None and caught),
        phases=_phases(scenario, fsm, landing),
        cycle_time_s=cycle_time_s,
        c1_joint_velocity_jump=c1,
        peak_ee_accel_mps2=peak_accel,
        gamma=gamma,
        max_joint_speed_ratio=max_joint_speed_ratio,
        max_torque_ratio=max_torque_ratio,
        peak_grip_force_n=float(outcome.peak_grip_force_n),
        contact_metrics=None if contact is None else ContactRecord(
            peak_contact_force_n=contact.peak_contact_force_n,
            ball_slip_in_hand_mm=None if contact.ball_slip_in_hand_m is None else contact.ball_slip_in_hand_m * 1e3,
            release_velocity_error_mps=release_velocity_error,
            tracking_error_at_release_rad=contact.tracking_error_at_release_rad,
            peak_torque_demand_ratio=_vector(contact.peak_torque_demand_ratio),
            torque_saturation_s=contact.torque_saturation_s,
            ball_restitution_by_surface=contact.restitution_by_surface,
            contact_relative_speed_mps=contact.contact_relative_speed_mps,
            ball_collision_t_s=contact.ball_collision_t_s,
            touched_hand=contact.touched_hand,
            release_disturbed_t_s=contact.disturbed_t_s,
            **_hold_and_trim(contact, fsm),
        ),
        perception_metrics=perception,
        trace_path="trace.npz",
        wall_time_s=wall_time_s,
    )
