"""The trial record of SPEC §5: one frozen, typed value and one JSON layout,
written and read back.

`TrialRecord.to_json_dict()` is the only place the JSON of a trial is laid
out (the `trials.jsonl` line and `record.json`); `TrialRecord.from_json`
reads one back, checking every field's type and naming the first one that
is wrong (`RecordError`, one line). `from_json(to_json_dict())` gives the
same record, so `to_json_dict` of a record read back is the line it was read
from. Keys a record carries beside the schema (a coverage cell, the oracle's
answer) are kept as `extras`.

Pure: what the record says is measured elsewhere (sim/) and read here.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from catchthrow.config.launcher import Launch
from catchthrow.planning.failure import FailureReason

# Version of the JSON layout below; bump it when a key changes meaning or shape.
SCHEMA_VERSION = 2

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
    # Each surface the ball touched ("finger_pad", "palm", "floor", "arm") → its rebound off it in this
    # plant, measured at the plant's step (robot/ball_contact.surface_restitutions; None: not measured).
    ball_restitution_by_surface: dict
    touched_hand: bool
    release_disturbed_t_s: float | None  # first contact after the ball was let go
    hold_offset_mm: Vector | None = None  # the held ball's centre − p_GB in the gripper frame, just before t_r
    hold_offset_sensed_mm: Vector | None = None  # the same, as the finger pads sensed it for the trim
    release_trim: str | None = None  # "applied", or why the release was not trimmed (None: not tried)
    release_trim_radps: float | None = None  # max_j |Δq̇_r,j| of the trim
    release_trims: int | None = None  # how many trims were applied (the ball moved in the hand: trimmed again)
    contact_relative_speed_mps: float | None = None  # ‖v_ball − v_hand‖ the step before the ball first touched the hand
    release_clearance_mm: float | None = None  # the planned gap between the released ball and the gripper's shapes
    release_turn_deg: float | None = None  # the wrist turn that made the release clear (planning.release_clearance)
    ball_collision_t_s: float | None = None  # a stream's: when another ball first hit this one (written when it did)

    def to_json_dict(self) -> dict:
        return {
            "peak_contact_force_n": self.peak_contact_force_n,
            "ball_slip_in_hand_mm": self.ball_slip_in_hand_mm,
            "release_velocity_error_mps": self.release_velocity_error_mps,
            "tracking_error_at_release_rad": self.tracking_error_at_release_rad,
            "peak_torque_demand_ratio": _list(self.peak_torque_demand_ratio),
            "torque_saturation_s": self.torque_saturation_s,
            "ball_restitution_by_surface": dict(self.ball_restitution_by_surface),
            "touched_hand": self.touched_hand,
            "release_disturbed_t_s": self.release_disturbed_t_s,
            "hold_offset_mm": _list(self.hold_offset_mm),
            "hold_offset_sensed_mm": _list(self.hold_offset_sensed_mm),
            "release_trim": self.release_trim,
            "release_trim_radps": self.release_trim_radps,
            "release_trims": self.release_trims,
            "contact_relative_speed_mps": self.contact_relative_speed_mps,
            "release_clearance_mm": self.release_clearance_mm,
            "release_turn_deg": self.release_turn_deg,
            **({} if self.ball_collision_t_s is None else {"ball_collision_t_s": self.ball_collision_t_s}),
        }


@dataclass(frozen=True)
class TrialRecord:
    """One trial (SPEC §5). Built by `catchthrow.sim.record`; written with `to_json_dict`, read with `from_json`."""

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
    # Keys beside the schema, kept as they were read (e.g. a coverage cell and the oracle's answer).
    extras: dict = field(default_factory=dict)

    @classmethod
    def from_json(cls, obj) -> TrialRecord:
        """The record of one JSON object (a `trials.jsonl` line, parsed), or
        RecordError naming the first field that is missing or of the wrong type."""
        return _from_json(obj)

    @property
    def failure_reason(self) -> str | None:
        """The failure's reason as its plain string, or None for a success."""
        return None if self.failure is None else FailureReason(self.failure.reason).value

    @property
    def t_r_s(self) -> float | None:
        """The release time, or None when the ball was never released."""
        return None if self.release is None else self.release.t_r_s

    @property
    def t_landing_s(self) -> float | None:
        """When the ball reached the target plane, or None when it never landed."""
        return None if self.landing is None else self.landing.t_s

    @property
    def phase_durations_s(self) -> dict[str, float]:
        return {p.name: p.duration_s for p in self.phases}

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
        out.update(self.extras)
        return out




class RecordError(ValueError):
    """A record read back that is not a trial record (one line: "field: what")."""


class _Reader:
    """One JSON object's fields, read by type; a problem names the field."""

    def __init__(self, obj, where: str = "record"):
        if not isinstance(obj, dict):
            raise RecordError(f"{where}: expected a JSON object, got {type(obj).__name__}")
        self.obj = obj
        self._where = "" if where == "record" else f"{where}."

    def value(self, key: str, types: tuple, *, nullable: bool = False, required: bool = True):
        name = self._where + key
        if key not in self.obj:
            if required:
                raise RecordError(f"{name}: missing")
            return None
        v = self.obj[key]
        if v is None:
            if nullable or not required:
                return None
            raise RecordError(f"{name}: null is not allowed")
        if (isinstance(v, bool) and bool not in types) or not isinstance(v, types):
            allowed = " or ".join(t.__name__ for t in types) + (" or null" if nullable else "")
            raise RecordError(f"{name}: {v!r} is not a {allowed}")
        return v

    def number(self, key: str, **kw) -> float | None:
        return self.value(key, (int, float), nullable=True, **kw)

    def text(self, key: str, **kw) -> str | None:
        return self.value(key, (str,), **kw)

    def flag(self, key: str, **kw) -> bool | None:
        return self.value(key, (bool,), **kw)

    def vector(self, key: str, *, nullable: bool = True, required: bool = True) -> Vector | None:
        v = self.value(key, (list,), nullable=nullable, required=required)
        if v is None:
            return None
        if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise RecordError(f"{self._where}{key}: {v!r} is not a list of numbers")
        return _vector(v)

    def child(self, key: str, *, nullable: bool = True) -> _Reader | None:
        v = self.value(key, (dict,), nullable=nullable)
        return None if v is None else _Reader(v, self._where + key)

    def items(self, key: str) -> list[_Reader]:
        return [_Reader(x, f"{self._where}{key}[{i}]") for i, x in enumerate(self.value(key, (list,)))]


def _failure_from(r: _Reader | None) -> FailureRecord | None:
    if r is None:
        return None
    reason = r.text("reason")
    if reason not in {x.value for x in FailureReason}:
        raise RecordError(f"failure.reason: {reason!r} is not a failure reason")
    return FailureRecord(FailureReason(reason), r.text("message"))


def _release_from(r: _Reader | None) -> ReleaseRecord | None:
    if r is None:
        return None
    return ReleaseRecord(
        t_r_s=r.number("t_r_s"), q_r=r.vector("q_r"), qd_r=r.vector("qd_r"), p_r_m=r.vector("p_r_m"),
        v0_planned_mps=r.vector("v0_planned_mps"), ball_velocity_mps=r.vector("ball_velocity_mps"),
        ball_angular_velocity_radps=r.vector("ball_angular_velocity_radps", required=False),
    )


def _launch_from(r: _Reader | None) -> Launch | None:
    if r is None:
        return None
    return Launch(
        position_m=np.asarray(r.vector("position_m", nullable=False)),
        velocity_mps=np.asarray(r.vector("velocity_mps", nullable=False)),
        speed_mps=r.number("speed_mps"), elevation_deg=r.number("elevation_deg"), azimuth_deg=r.number("azimuth_deg"),
    )


_CONTACT_KEYS = tuple(ContactRecord.__dataclass_fields__)
_PERCEPTION_KEYS = {  # JSON key → PerceptionRecord field
    "perception_frames_seen": "frames_seen", "perception_frames_detected": "frames_detected",
    "perception_t_first_detection_s": "t_first_detection_s",
    "perception_t_usable_prediction_s": "t_usable_prediction_s",
    "intercept_prediction_error_m": "intercept_prediction_error_m", "perception_frame_wall_ms_p50": "frame_wall_ms_p50",
    "catch_approach_tilt_deg": "catch_approach_tilt_deg", "catch_motion": "catch_motion",
}
_CONTACT_VECTORS = ("peak_torque_demand_ratio", "hold_offset_mm", "hold_offset_sensed_mm")
_CONTACT_TEXT = ("release_trim",)
_CONTACT_FLAGS = ("touched_hand",)
_CONTACT_MAPS = ("ball_restitution_by_surface",)


def _contact_from(r: _Reader) -> ContactRecord | None:
    if "peak_contact_force_n" not in r.obj:
        return None
    values = {}
    for key in _CONTACT_KEYS:
        required = key in ("peak_contact_force_n", "touched_hand", "torque_saturation_s", "peak_torque_demand_ratio")
        if key in _CONTACT_VECTORS:
            values[key] = r.vector(key, required=required)
        elif key in _CONTACT_TEXT:
            values[key] = r.text(key, nullable=True, required=False)
        elif key in _CONTACT_FLAGS:
            values[key] = r.flag(key)
        elif key in _CONTACT_MAPS:
            value = r.value(key, (dict,), required=False)  # absent from records of schema 1
            values[key] = {} if value is None else dict(value)
        else:
            values[key] = r.number(key, required=required)
    return ContactRecord(**values)


def _perception_from(r: _Reader) -> PerceptionRecord | None:
    if "perception_t_usable_prediction_s" not in r.obj:
        return None
    values = {}
    for key, name in _PERCEPTION_KEYS.items():
        values[name] = r.text(key, nullable=True) if key == "catch_motion" else r.number(key)
    return PerceptionRecord(**values)


# Every key the layout of `to_json_dict` writes; any other is kept in `extras`.
_LAYOUT_KEYS = frozenset(
    {
        "schema_version", "seed", "scenario", "planner", "order", "mode", "perception", "launch", "fsm", "caught",
        "t_c_s", "q_c", "qd_c", "transition_latency_s", "t_c_state_error_rad", "t_c_state_error_radps", "release",
        "landing", "target_m", "landing_error_m", "success", "failure", "phases", "phase_durations_s",
        "cycle_time_s", "c1_joint_velocity_jump", "peak_ee_accel_mps2", "gamma", "max_joint_speed_ratio",
        "max_torque_ratio", "peak_grip_force_n", "trace_path", "wall_time_s", *_CONTACT_KEYS, *_PERCEPTION_KEYS,
    }
)


def _from_json(obj) -> TrialRecord:
    """The fields in the layout's order, so that the first problem named is the first in the line."""
    r = _Reader(obj)
    seed = r.value("seed", (int,))
    if seed < 0:
        raise RecordError(f"seed: {seed} is out of range (allowed: ≥ 0)")
    values = dict(
        seed=seed, scenario=r.text("scenario"), planner=r.text("planner"), order=r.text("order"),
        mode=r.text("mode"), perception=r.text("perception"), launch=_launch_from(r.child("launch")),
        fsm=tuple(FsmEntry(e.text("state"), e.number("t_s")) for e in r.items("fsm")),
        caught=r.flag("caught"), t_c_s=r.number("t_c_s"), q_c=r.vector("q_c"), qd_c=r.vector("qd_c"),
        transition_latency_s=r.number("transition_latency_s"),
        t_c_state_error_rad=r.number("t_c_state_error_rad", required=False),
    )
    values["t_c_state_error_radps"] = r.number(
        "t_c_state_error_radps", required=values["t_c_state_error_rad"] is not None
    )
    landing = r.child("landing")
    values.update(
        release=_release_from(r.child("release")),
        landing=None if landing is None else LandingRecord(landing.vector("point_m"), landing.number("t_s")),
        target_m=r.vector("target_m", nullable=False),
        landing_error_m=r.number("landing_error_m"), success=r.flag("success"),
        failure=_failure_from(r.child("failure")),
        phases=tuple(PhaseRecord(p.text("name"), p.number("t_start_s"), p.number("t_end_s")) for p in r.items("phases")),
        cycle_time_s=r.number("cycle_time_s"),
        c1_joint_velocity_jump=r.number("c1_joint_velocity_jump", required=False),
        peak_ee_accel_mps2=r.number("peak_ee_accel_mps2", required=False),
        gamma=r.number("gamma"), max_joint_speed_ratio=r.number("max_joint_speed_ratio"),
        max_torque_ratio=r.number("max_torque_ratio", required=False),
        peak_grip_force_n=r.number("peak_grip_force_n", required=False),
        contact_metrics=_contact_from(r),
        trace_path=r.text("trace_path", nullable=True, required=False),
        perception_metrics=_perception_from(r),
        wall_time_s=r.number("wall_time_s", required=False),
        extras={k: v for k, v in obj.items() if k not in _LAYOUT_KEYS},
    )
    record = TrialRecord(**values)
    if record.success and record.failure is not None:
        raise RecordError("success: true with a failure recorded")
    if record.success and not record.caught:
        raise RecordError("success: true for a ball not caught")
    return record
