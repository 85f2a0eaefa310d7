"""Range validation of a whole scenario: one line naming the key, the value
and the allowed range.

Every field is checked from its own declaration in `schema.py` (so a new
field cannot be forgotten here); the checks below `_cross_field_checks` are
the ones that relate two fields or a field to the robot's reach.
"""

import dataclasses as dc
import math

import numpy as np

from catchthrow.config.errors import ScenarioError
from catchthrow.config.schema import Allowed, Scenario
from catchthrow.flight.gravity import STANDARD_GRAVITY_MPS2


def _require(ok: bool, key: str, value, allowed: str) -> None:
    if not ok:
        raise ScenarioError(f"{key}: {value!r} is out of range (allowed: {allowed})")


def _is_number(x) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _within(value, allowed: Allowed) -> bool:
    if allowed.kind == "choice":
        return value in allowed.choices
    if allowed.kind == "number":
        low_ok = value > allowed.low if allowed.low_open else value >= allowed.low
        return _is_number(value) and math.isfinite(value) and low_ok and value <= allowed.high
    if allowed.kind == "interval":
        return (
            isinstance(value, list) and len(value) == 2 and all(_is_number(x) for x in value)
            and allowed.low <= value[0] <= value[1] <= allowed.high
        )
    if allowed.kind == "vector3":
        return isinstance(value, list) and len(value) == 3 and all(_is_number(x) and math.isfinite(x) for x in value)
    if allowed.kind == "optional_vector3":
        return isinstance(value, list) and (
            not value or (len(value) == 3 and all(_is_number(x) and math.isfinite(x) for x in value))
        )
    if allowed.kind == "angles":
        return (
            isinstance(value, list) and 1 <= len(value) <= allowed.max_count
            and all(_is_number(x) and abs(float(x)) <= allowed.high for x in value)
        )
    raise ValueError(f"unknown kind {allowed.kind!r}")


def _check_declared(obj, path: str) -> None:
    for f in dc.fields(obj):
        value = getattr(obj, f.name)
        key = f"{path}.{f.name}" if path else f.name
        if dc.is_dataclass(value):
            _check_declared(value, key)
            continue
        allowed = f.metadata.get("allowed")
        if allowed is not None:
            _require(_within(value, allowed), key, value, allowed.describe())


# Upper bound on any iiwa 14 throw: a ball leaving the gripper at 4.5 m/s (above
# the 3.9–4.3 m/s measured at rated joint speed, SPEC §9), at the best angle,
# from 1.5 m above the base, released 1.2 m out from the base.
_MAX_BALL_SPEED_MPS = 4.5
_MAX_RELEASE_ABOVE_BASE_M = 1.5
_MAX_RELEASE_REACH_M = 1.2


def max_throw_range_m(release_height_above_target_m: float) -> float:
    """Horizontal reach (from the base) no release state can exceed."""
    v, g = _MAX_BALL_SPEED_MPS, STANDARD_GRAVITY_MPS2
    h = max(release_height_above_target_m, 0.0)
    return _MAX_RELEASE_REACH_M + v / g * math.sqrt(v * v + 2 * g * h)


def _value(s: Scenario, key: str):
    obj = s
    for part in key.split("."):
        obj = getattr(obj, part)
    return obj


def _relation(ok: bool, s: Scenario, *blames: tuple[str, str]) -> None:
    """A check between fields: when it fails, name the first of `blames`
    ((key, allowed)) whose value differs from the default scenario's (the
    one the user changed), else the first."""
    if ok:
        return
    default = Scenario()
    key, allowed = next(((k, a) for k, a in blames if _value(s, k) != _value(default, k)), blames[0])
    _require(False, key, _value(s, key), allowed)


def _cross_field_checks(s: Scenario, check_reach: bool) -> None:
    G = s.gripper
    d = 2 * s.ball.radius_m
    _relation(
        G.closed_width_m < G.open_width_m, s,
        ("gripper.open_width_m", f"wider than closed_width_m ({G.closed_width_m} m)"),
        ("gripper.closed_width_m", f"0 ≤ w < open_width_m ({G.open_width_m} m)"),
    )
    _relation(
        d < G.open_width_m, s,
        ("ball.radius_m", f"a ball that fits the open gripper: 2 r < open_width_m ({G.open_width_m} m)"),
        ("gripper.open_width_m", f"wider than the ball ({d:.3f} m)"),
    )
    _relation(
        G.closed_width_m < d, s,
        ("gripper.closed_width_m", f"narrower than the ball ({d:.3f} m), so that the closed fingers hold it"),
        ("ball.radius_m", f"a ball the closed fingers hold: 2 r > closed_width_m ({G.closed_width_m} m)"),
    )
    if s.simulation.fidelity == "kinematic":
        # The paper's soft finger PD carries no ball there: the settings of the contact grip would change nothing.
        for key in ("finger_stiffness_npm", "finger_damping_nspm"):
            default = getattr(Scenario().gripper, key)
            _require(
                getattr(G, key) == default, f"gripper.{key}", getattr(G, key),
                f"{default:g} with simulation.fidelity kinematic (the fingers hold the ball by contact only in "
                "simulation: {fidelity: dynamic})",
            )
    if s.simulation.fidelity == "dynamic":
        # The contact model's friction acts there (the model files): a changed value would change nothing.
        default_mu = Scenario().gripper.friction_coefficient
        _require(
            G.friction_coefficient == default_mu, "gripper.friction_coefficient", G.friction_coefficient,
            f"{default_mu} with simulation.fidelity dynamic (there the contact model's friction acts: ball μ 0.8, "
            "finger pads 1.0, palm 0.5; vary gripper.grip_force_n for slip)",
        )
        _relation(
            d < G.preclose_width_m <= G.open_width_m, s,
            ("gripper.preclose_width_m", f"between the ball's diameter ({d:.3f} m) and open_width_m ({G.open_width_m} m)"),
            ("ball.radius_m", f"a ball narrower than preclose_width_m ({G.preclose_width_m} m)"),
            ("gripper.open_width_m", f"at least preclose_width_m ({G.preclose_width_m} m)"),
        )
        _require(
            s.simulation.plant_time_step_s <= s.simulation.time_step_s, "simulation.plant_time_step_s",
            s.simulation.plant_time_step_s, f"at most time_step_s ({s.simulation.time_step_s} s)",
        )
    Th = s.throw
    _require(
        Th.release_offset_s < Th.final_offset_s <= Th.release_offset_s + 3.0,
        "throw.final_offset_s", Th.final_offset_s,
        f"release_offset_s ({Th.release_offset_s}) < t ≤ release_offset_s + 3 s",
    )
    _require(
        not (Th.planner == "sequential" and Th.order == "ruckig"), "throw.order", Th.order,
        "cubic or quintic with planner sequential (ruckig serves the uct planners)",
    )
    kinematic = s.simulation.fidelity == "kinematic"
    for key, value in (
        ("throw.state_delay_s", Th.state_delay_s),
        ("throw.state_noise_position_std_rad", Th.state_noise_position_std_rad),
        ("throw.state_noise_velocity_std_radps", Th.state_noise_velocity_std_radps),
    ):
        # The kinematic fidelity writes the planned state into the plant from
        # t_c: a throw planned from a late or noisy state would move the arm
        # there in one step.
        _require(
            not (kinematic and value > 0), key, value,
            "0 with simulation.fidelity kinematic (a late or noisy t_c state needs the torque-driven arm: "
            "simulation: {fidelity: dynamic})",
        )
    steps = Th.state_delay_s / s.simulation.plant_time_step_s
    _require(
        abs(steps - round(steps)) < 1e-6, "throw.state_delay_s", Th.state_delay_s,
        f"a whole number of simulation.plant_time_step_s ({s.simulation.plant_time_step_s} s)",
    )
    if Th.state_delay_s > 0:
        ratio = s.simulation.time_step_s / s.simulation.plant_time_step_s
        _require(
            abs(ratio - round(ratio)) < 1e-6, "simulation.plant_time_step_s", s.simulation.plant_time_step_s,
            f"a whole fraction of time_step_s ({s.simulation.time_step_s} s) with throw.state_delay_s (the delayed "
            "state is sampled at the plant's steps, the planner reads it at the control steps)",
        )
    F = s.flight
    _require(
        F.magnus or not any(F.spin_radps), "flight.spin_radps", F.spin_radps,
        "[0, 0, 0] unless flight.magnus is true (without the Magnus force a spin does not change the flight)",
    )
    default_flight = Scenario().flight
    _require(
        F.drag or F.drag_coefficient == default_flight.drag_coefficient, "flight.drag_coefficient",
        F.drag_coefficient, f"{default_flight.drag_coefficient} unless flight.drag is true (it is the drag's)",
    )
    _require(
        F.drag or F.magnus or F.air_density_kgpm3 == default_flight.air_density_kgpm3, "flight.air_density_kgpm3",
        F.air_density_kgpm3, f"{default_flight.air_density_kgpm3} unless flight.drag or flight.magnus is true",
    )
    P = s.perception
    _require(
        not (P.model_drag and not F.drag), "perception.model_drag", P.model_drag,
        "false unless flight.drag is true (there is no drag to know about)",
    )
    _require(
        math.dist(P.camera_position_m, P.camera_look_at_m) > 0.1, "perception.camera_look_at_m", P.camera_look_at_m,
        "at least 0.1 m from camera_position_m",
    )
    if check_reach:
        T = s.target
        for key, value, target in (
            ("target.distance_m", T.distance_m, s.design_target_position_m()),
            ("target.throw_to_m", T.throw_to_m, s.target_position_m() if T.throw_to_m else None),
        ):
            if target is None:
                continue
            horizontal = float(np.hypot(target[0], target[1]))
            limit = max_throw_range_m(s.robot.base_height_m + _MAX_RELEASE_ABOVE_BASE_M - float(target[2]))
            _require(
                horizontal <= limit, key, value,
                f"a target within {limit:.2f} m of the robot base (this one is {horizontal:.2f} m away,"
                " beyond any iiwa 14 throw)",
            )
    throw_to = s.target.throw_to_m
    _require(
        not throw_to or 0.0 <= throw_to[2] <= 2.0, "target.throw_to_m", throw_to,
        "a target plane 0 to 2 m above the floor (z, the third value)",
    )


def validate(s: Scenario, *, check_reach: bool = True) -> None:
    """Raise ScenarioError for the first bad value: each field against its
    declared range, then the checks that relate fields (and, with
    `check_reach`, the target against the iiwa's largest possible throw)."""
    _check_declared(s, "")
    _cross_field_checks(s, check_reach)
