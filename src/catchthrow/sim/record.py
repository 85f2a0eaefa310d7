"""The trial record of SPEC §5: one frozen, typed value, one JSON layout.

`TrialRecord.to_json_dict()` is the only place the JSON of a trial is laid
out (the `trials.jsonl` line and `record.json`). Both kinds of record are
made by `trial_record`, so they cannot drift apart:

- `simulated_record`: a trial that ran (sim/trial.py), from the planner's FSM,
  the monitor's outcome and the trace;
- `error_record`: a trial that raised or whose worker died (runner), every
  measured field empty and `failure.reason = "sim_error"`.

No Drake here: what needs the plant (γ, the torque audit) and the perception
systems is measured by sim/trial.py and handed in.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from catchthrow.aerodynamics import BallAerodynamics, landing_with_aerodynamics
from catchthrow.config import Scenario
from catchthrow.config.launcher import Launch, draw_launch
from catchthrow.planning import ballistics
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.fsm import Mode
from catchthrow.robot import kinematics
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS
from catchthrow.sim import trace as trace_metrics

if TYPE_CHECKING:  # types only: the monitor imports Drake, this module does not need it
    from catchthrow.planning.fsm import FsmState
    from catchthrow.sim.monitor import MonitorOutcome

# Version of the JSON layout below; bump it when a key changes meaning or shape.
SCHEMA_VERSION = 1

Vector = tuple[float, ...]


def _vector(x) -> Vector | None:
    return None if x is None else tuple(np.asarray(x, dtype=float).tolist())


def _list(v: Vector | None) -> list[float] | None:
    return None if v is None else list(v)


@dataclass(frozen=True)
class FsmEntry:
    """One transition of the planner's FSM log."""

    state: str  # Mode name
    t_s: float

    def to_json_dict(self) -> dict:
        return {"state": self.state, "t_s": self.t_s}


@dataclass(frozen=True)
class FailureRecord:
    reason: FailureReason
    message: str

    def to_json_dict(self) -> dict:
        return {"reason": FailureReason(self.reason).value, "message": self.message}


@dataclass(frozen=True)
class ReleaseRecord:
    """The release as planned (q_r, q̇_r, p_r, v_0 = J_v(q_r) q̇_r of eq. 10)
    and the ball velocity the simulation actually set at t_r."""

    t_r_s: float
    q_r: Vector
    qd_r: Vector
    p_r_m: Vector
    v0_planned_mps: Vector
    ball_velocity_mps: Vector
    # The released ball's spin: recorded when the flight has the Magnus force (flight.magnus), which it steers.
    ball_angular_velocity_radps: Vector | None = None

    def to_json_dict(self) -> dict:
        out = {
            "t_r_s": self.t_r_s,
            "q_r": _list(self.q_r),
            "qd_r": _list(self.qd_r),
            "p_r_m": _list(self.p_r_m),
            "v0_planned_mps": _list(self.v0_planned_mps),
            "ball_velocity_mps": _list(self.ball_velocity_mps),
        }
        if self.ball_angular_velocity_radps is not None:
            out["ball_angular_velocity_radps"] = _list(self.ball_angular_velocity_radps)
        return out


@dataclass(frozen=True)
class LandingRecord:
    """Ball centre when it first reaches the target plane (centre at z_target + r)."""

    point_m: Vector
    t_s: float

    def to_json_dict(self) -> dict:
        return {"point_m": _list(self.point_m), "t_s": self.t_s}


@dataclass(frozen=True)
class PhaseRecord:
    name: str
    t_start_s: float
    t_end_s: float

    @property
    def duration_s(self) -> float:
        return self.t_end_s - self.t_start_s

    def to_json_dict(self) -> dict:
        return {"name": self.name, "t_start_s": self.t_start_s, "t_end_s": self.t_end_s}


@dataclass(frozen=True)
class PerceptionRecord:
    """What perception saw and when (camera mode), and how far off the
    intercept it gave was. Only a simulated trial has it."""

    frames_seen: int | None = None
    frames_detected: int | None = None
    t_first_detection_s: float | None = None
    t_usable_prediction_s: float | None = None
    intercept_prediction_error_m: float | None = None
    frame_wall_ms_p50: float | None = None
    catch_approach_tilt_deg: float | None = None
    catch_motion: str | None = None  # "hermite" or "time_optimal" (planning.catch)

    def to_json_dict(self) -> dict:
        return {
            "perception_frames_seen": self.frames_seen,
            "perception_frames_detected": self.frames_detected,
            "perception_t_first_detection_s": self.t_first_detection_s,
            "perception_t_usable_prediction_s": self.t_usable_prediction_s,
            "intercept_prediction_error_m": self.intercept_prediction_error_m,
            "perception_frame_wall_ms_p50": self.frame_wall_ms_p50,
            "catch_approach_tilt_deg": self.catch_approach_tilt_deg,
            "catch_motion": self.catch_motion,
        }


@dataclass(frozen=True)
class ContactRecord:
    """Dynamic fidelity: what contact physics did (kinematic records have none of these keys)."""

    peak_contact_force_n: float
    ball_slip_in_hand_mm: float | None  # max motion of the ball in the gripper frame, t_c → t_r
    release_velocity_error_mps: float | None  # ‖ball velocity when let go − J_v(q_r) q̇_r‖ (eq. 10 as planned)
    tracking_error_at_release_rad: float | None  # max_j |q_j(t_r) − q_r,j|
    peak_torque_demand_ratio: Vector  # (7,) max |τ_cmd,j| / τ_max,j, before the saturation
    torque_saturation_s: float  # time some joint's demand exceeded its rated torque (then cut to it)
    ball_restitution_simulated: float | None  # the ball's rebound in this plant (calibrated to its step)
    touched_hand: bool
    release_disturbed_t_s: float | None  # first contact after the ball was let go
    hold_offset_mm: Vector | None = None  # the held ball's centre − p_GB in the gripper frame, just before t_r
    hold_offset_sensed_mm: Vector | None = None  # the same, as the finger pads sensed it for the trim
    release_trim: str | None = None  # "applied", or why the release was not trimmed (None: not tried)
    release_trim_radps: float | None = None  # max_j |Δq̇_r,j| of the trim
    release_trims: int | None = None  # how many trims were applied (the ball moved in the hand: trimmed again)

    def to_json_dict(self) -> dict:
        return {
            "peak_contact_force_n": self.peak_contact_force_n,
            "ball_slip_in_hand_mm": self.ball_slip_in_hand_mm,
            "release_velocity_error_mps": self.release_velocity_error_mps,
            "tracking_error_at_release_rad": self.tracking_error_at_release_rad,
            "peak_torque_demand_ratio": _list(self.peak_torque_demand_ratio),
            "torque_saturation_s": self.torque_saturation_s,
            "ball_restitution_simulated": self.ball_restitution_simulated,
            "touched_hand": self.touched_hand,
            "release_disturbed_t_s": self.release_disturbed_t_s,
            "hold_offset_mm": _list(self.hold_offset_mm),
            "hold_offset_sensed_mm": _list(self.hold_offset_sensed_mm),
            "release_trim": self.release_trim,
            "release_trim_radps": self.release_trim_radps,
            "release_trims": self.release_trims,
        }


@dataclass(frozen=True)
class TrialRecord:
    """One trial (SPEC §5). Build it with `trial_record`; write it with `to_json_dict`."""

    # What was run (from the scenario and the seed).
    seed: int
    scenario: str
    planner: str
    order: str
    mode: str
    perception: str
    target_m: Vector
    launch: Launch | None
    # What happened (the defaults: nothing was measured).
    failure: FailureRecord | None = None
    fsm: tuple[FsmEntry, ...] = ()
    caught: bool = False
    t_c_s: float | None = None
    q_c: Vector | None = None
    qd_c: Vector | None = None
    transition_latency_s: float | None = None
    # throw.state_delay_s / state_noise: max_j |q_c,j − q_j(t_c)| and |q̇_c,j − q̇_j(t_c)| between the state the
    # throw was planned from (q_c, qd_c above) and the plant's true state (recorded only with a delay or noise).
    t_c_state_error_rad: float | None = None
    t_c_state_error_radps: float | None = None
    release: ReleaseRecord | None = None
    landing: LandingRecord | None = None
    landing_error_m: float | None = None
    success: bool = False
    phases: tuple[PhaseRecord, ...] = ()
    cycle_time_s: float | None = None  # PRE_GRASP entry → release
    c1_joint_velocity_jump: float | None = None  # rad/s, max_j |q̇_j(t_c⁺) − q̇_j(t_c⁻)| on the trace
    peak_ee_accel_mps2: float | None = None
    gamma: float | None = None
    max_joint_speed_ratio: float | None = None
    max_torque_ratio: float | None = None
    # Only a simulated trial measures these; an error record has no such keys.
    peak_grip_force_n: float | None = None
    contact_metrics: ContactRecord | None = None  # dynamic fidelity only
    perception_metrics: PerceptionRecord | None = None
    trace_path: str | None = None
    wall_time_s: float | None = None

    def to_json_dict(self) -> dict:
        """The SPEC §5 JSON object (plain lists, floats, strings, None)."""
        out = {
            "schema_version": SCHEMA_VERSION,
            "seed": self.seed,
            "scenario": self.scenario,
            "planner": self.planner,
            "order": self.order,
            "mode": self.mode,
            "perception": self.perception,
            "launch": None if self.launch is None else self.launch.to_dict(),
            "fsm": [e.to_json_dict() for e in self.fsm],
            "caught": self.caught,
            "t_c_s": self.t_c_s,
            "q_c": _list(self.q_c),
            "qd_c": _list(self.qd_c),
            "transition_latency_s": self.transition_latency_s,
            **(
                {}
                if self.t_c_state_error_rad is None
                else {"t_c_state_error_rad": self.t_c_state_error_rad, "t_c_state_error_radps": self.t_c_state_error_radps}
            ),
            "release": None if self.release is None else self.release.to_json_dict(),
            "landing": None if self.landing is None else self.landing.to_json_dict(),
            "target_m": _list(self.target_m),
            "landing_error_m": self.landing_error_m,
            "success": self.success,
            "failure": None if self.failure is None else self.failure.to_json_dict(),
            "phases": [p.to_json_dict() for p in self.phases],
            "phase_durations_s": {p.name: p.duration_s for p in self.phases},
            "cycle_time_s": self.cycle_time_s,
            "c1_joint_velocity_jump": self.c1_joint_velocity_jump,
            "peak_ee_accel_mps2": self.peak_ee_accel_mps2,
            "gamma": self.gamma,
            "max_joint_speed_ratio": self.max_joint_speed_ratio,
            "max_torque_ratio": self.max_torque_ratio,
        }
        if self.peak_grip_force_n is not None:
            out["peak_grip_force_n"] = self.peak_grip_force_n
        if self.contact_metrics is not None:
            out.update(self.contact_metrics.to_json_dict())
        out["trace_path"] = self.trace_path
        if self.perception_metrics is not None:
            out.update(self.perception_metrics.to_json_dict())
        out["wall_time_s"] = self.wall_time_s
        return out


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
) -> FailureRecord | None:
    """Dynamic fidelity: the physical cause of a failed trial, from what the
    contact simulation measured (each with its measured quantity), or the
    FSM's own failure refined by it, or None when no physical cause applies.

    A catch the FSM gave up on: `bounce_out` when the ball touched the hand
    (it left before the grasp held), `workspace_boundary` when it never did.
    A caught ball dropped before release: `drop`. A simulated joint above
    its rated speed anywhere in the trace (`max_joint_speed_ratio` > 1; at
    `fastest_joint_at` = (joint index, t)): `joint_speed_exceeded`, landed or
    not (the iiwa's safety controller would have stopped the arm). A trial
    that missed the target after the catch: `grasp_slip` (the ball moved in
    the hand by more than `gripper.slip_threshold_m`), `release_disturbed`,
    `torque_saturated`; none of them: `landing_error` (decided by the caller).
    """
    if contact is None:
        return fsm_failure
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
    if max_joint_speed_ratio is not None and max_joint_speed_ratio > 1.0:
        # Whatever the landing: the real arm's safety controller would have stopped it there.
        where = "" if fastest_joint_at is None else f" (joint {fastest_joint_at[0] + 1} at t = {fastest_joint_at[1]:.3f} s)"
        return FailureRecord(
            FailureReason.JOINT_SPEED_EXCEEDED,
            f"a simulated joint reached {max_joint_speed_ratio:.3f} of its rated speed{where}; "
            "the iiwa's safety controller stops the arm above 1",
        )
    if landing_error_m is not None and landing_error_m <= scenario.target.tolerance_m:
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
    if contact.torque_saturation_in_throw_s > 0:
        worst = int(np.argmax(contact.peak_torque_demand_ratio))
        return FailureRecord(
            FailureReason.TORQUE_SATURATED,
            f"the throw asked joint {worst + 1} for {contact.peak_torque_demand_ratio[worst]:.2f}x its rated torque; "
            f"saturated for {contact.torque_saturation_in_throw_s * 1000:.0f} ms between t_c and t_r",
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


def _hold_and_trim(contact, fsm: FsmState) -> dict:
    """The hold point (measured on the plant, and as the pads sensed it) and the release trim."""
    out = {}
    if contact.hold_point_at_release_m is not None:
        out["hold_offset_mm"] = _vector((contact.hold_point_at_release_m - kinematics.P_GB_M) * 1e3)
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
        fsm_failure = contact_failure(
            fsm_failure, contact, landing_error_m, scenario, max_joint_speed_ratio, fastest_joint_at=fastest
        )
    failure = classify_outcome(
        fsm_failure, error, landing_error_m,
        tolerance_m=scenario.target.tolerance_m, max_time_s=scenario.simulation.max_time_s, slip=slip,
        missed_grasp=missed_grasp,
    )
    cycle_time_s = None
    if release is not None and fsm.t_detect_s is not None:
        cycle_time_s = release.t_r_s - fsm.t_detect_s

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
            ball_restitution_simulated=contact.restitution_simulated,
            touched_hand=contact.touched_hand,
            release_disturbed_t_s=contact.disturbed_t_s,
            **_hold_and_trim(contact, fsm),
        ),
        perception_metrics=perception,
        trace_path="trace.npz",
        wall_time_s=wall_time_s,
    )


# --------------------------------------------------------------------------
# Checking a record read back (what `catchthrow report` accepts).

_NUMBER = (int, float)
_RECORD_FIELDS = {
    # key: (allowed types, may be None)
    "seed": ((int,), False), "scenario": ((str,), False), "planner": ((str,), False), "order": ((str,), False),
    "mode": ((str,), False), "perception": ((str,), False), "caught": ((bool,), False),
    "success": ((bool,), False), "failure": ((dict,), True), "fsm": ((list,), False),
    "target_m": ((list,), False), "landing_error_m": (_NUMBER, True), "cycle_time_s": (_NUMBER, True),
    "t_c_s": (_NUMBER, True), "transition_latency_s": (_NUMBER, True), "gamma": (_NUMBER, True),
    "release": ((dict,), True), "landing": ((dict,), True), "phases": ((list,), False),
    "max_joint_speed_ratio": (_NUMBER, True),
}


def record_problem(record) -> str | None:
    """Why a record read back is not a trial record ("field: what"), or None.
    Every record (simulated or `sim_error`) has these fields and types."""
    if not isinstance(record, dict):
        return f"record: expected a JSON object, got {type(record).__name__}"
    for key, (types, nullable) in _RECORD_FIELDS.items():
        if key not in record:
            return f"{key}: missing"
        value = record[key]
        if value is None and nullable:
            continue
        if isinstance(value, bool) and bool not in types:
            ok = False
        else:
            ok = isinstance(value, types)
        if not ok:
            allowed = " or ".join(t.__name__ for t in types) + (" or null" if nullable else "")
            return f"{key}: {value!r} is not a {allowed}"
    if record["seed"] < 0:
        return f"seed: {record['seed']} is out of range (allowed: ≥ 0)"
    failure = record["failure"]
    if failure is not None:
        if failure.get("reason") not in {r.value for r in FailureReason}:
            return f"failure.reason: {failure.get('reason')!r} is not a failure reason"
    if record["success"] and failure is not None:
        return "success: true with a failure recorded"
    if record["success"] and not record["caught"]:
        return "success: true for a ball not caught"
    return None


def landing_from_release(record: dict, z_plane_m: float, scenario: Scenario | None = None) -> np.ndarray | None:
    """Eq. (11) re-integrated from the recorded release state; with the
    scenario's `flight` drag or Magnus on, its flight model integrated
    independently of the simulator (catchthrow/aerodynamics.py), from the
    recorded release state and spin (None: it never comes down through the
    plane). The one check of every reported landing: the trial's tests and
    the report's residual line."""
    rel = record["release"]
    air = None if scenario is None else BallAerodynamics.of_scenario(scenario)
    if air is not None and air.active:
        spin = rel.get("ball_angular_velocity_radps") or [0.0, 0.0, 0.0]
        hit = landing_with_aerodynamics(air, rel["p_r_m"], rel["ball_velocity_mps"], spin, z_plane_m)
        return None if hit is None else hit[0]
    point, _ = ballistics.landing(rel["p_r_m"], rel["ball_velocity_mps"], z_plane_m)
    return point
