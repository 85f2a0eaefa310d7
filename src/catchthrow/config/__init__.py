"""Typed scenario configuration, loaded from YAML, validated before use.

The dataclass defaults ARE the `default` scenario. Named scenarios shipped in
`catchthrow/config/scenarios.yaml` override them; a user's
`--scenario_file` / `--scenario_name` / `--scenario_text` layer on top (file →
named scenario → inline text), as in Drake's hardware_sim and MIT
manipulation's `LoadScenario`.

World frame: the robot base is at the origin (on the floor, or on top of a
pedestal of height `robot.base_height_m`, in which case the base is at
z = base_height_m). The launcher stands on the +x side, `launcher.distance_m`
from the base, and fires back towards the robot.
"""


import copy
import dataclasses as dc
import math
import typing
from importlib import resources
from pathlib import Path

import numpy as np
import yaml
from pydrake.common.yaml import yaml_dump_typed, yaml_load_typed

from catchthrow.physics import STANDARD_GRAVITY_MPS2


class ScenarioError(ValueError):
    """A bad scenario: the message is one line naming the key and the allowed range."""


@dc.dataclass
class Robot:
    """The arm and where it stands.

    Args:
        base_height_m: height of the robot base above the floor (0: on the
            floor; > 0: on a pedestal of that height).
    """

    base_height_m: float = 0.0


@dc.dataclass
class Launcher:
    """The ball launcher; per-trial launch values are drawn from the ranges.

    Args:
        distance_m: horizontal distance from robot base to muzzle.
        muzzle_height_m: muzzle height above the floor.
        speed_mps_range: [min, max] launch speed.
        elevation_deg_range: [min, max] launch elevation above horizontal.
        azimuth_deg_range: [min, max] horizontal deviation from the line
            muzzle → robot base (positive: towards +y). The default passes
            the ball about 0.5 m beside the base, where the arm can move with
            it by turning joint 1 (a ball aimed at the base would have to be
            followed radially, which the iiwa does slowly).
    """

    distance_m: float = 3.8
    muzzle_height_m: float = 1.0
    speed_mps_range: list[float] = dc.field(default_factory=lambda: [6.0, 6.6])
    elevation_deg_range: list[float] = dc.field(default_factory=lambda: [21.0, 26.0])
    azimuth_deg_range: list[float] = dc.field(default_factory=lambda: [6.0, 12.0])


@dc.dataclass
class Target:
    """Where the ball must land.

    Args:
        reference: "muzzle" (the paper's §5: distance measured from the
            launcher's muzzle) or "base" (measured from the robot base).
        distance_m: horizontal distance from the reference point.
        angle_from_line_deg: bearing off the muzzle–base line (0: on it).
        height_m: height of the target plane above the floor.
        tolerance_m: success radius (the paper's 41 mm).
    """

    reference: str = "muzzle"
    distance_m: float = 2.5
    angle_from_line_deg: float = 0.0
    height_m: float = 0.0
    tolerance_m: float = 0.041


@dc.dataclass
class Ball:
    """Tennis ball. Args: radius_m, mass_kg, restitution."""

    radius_m: float = 0.035
    mass_kg: float = 0.058
    restitution: float = 0.75


@dc.dataclass
class Gripper:
    """Schunk WSG 50.

    Args:
        open_width_m: finger opening while waiting for the ball (≤ 0.110).
        closed_width_m: finger opening when closed on the ball (paper: 56 mm).
        release_ramp_s: first-order-hold opening ramp Δt_g at t_r.
        finger_speed_mps: closing speed of each finger.
        grip_force_n: force each finger presses on the ball (WSG 50: 80 N).
        friction_coefficient: finger–ball friction (rubber on felt).
            In `kinematic` fidelity the held ball slips when carrying it
            needs more than 2 μ F_grip: m ‖a_ball − g‖ > 2 μ F_grip.
    """

    open_width_m: float = 0.110
    closed_width_m: float = 0.056
    release_ramp_s: float = 0.010
    finger_speed_mps: float = 0.42
    grip_force_n: float = 80.0
    friction_coefficient: float = 0.8


@dc.dataclass
class Catch:
    """Grasp selection and the catch motion.

    Args:
        epsilon_c_m: grasp confirmation distance ε_c (eq. 1).
        ee_velocity_fraction: gripper velocity at the intercept as a fraction
            of the ball velocity (moving with the ball, q̇_c ≠ 0).
        min_lead_s: shortest time between planning and intercept.
        replan_period_s: how often the grasp selector re-plans while the
            prediction changes.
        commit_before_intercept_s: no re-planning within this time of the
            intercept (the catch motion is then frozen).
        speed_fraction_max: largest fraction of rated joint speed a catch
            motion may use.
        intercept_samples: candidate intercept times examined per plan.
        selector_seed: seed of the grasp selector (paper: 300).
        ready_shoulder_distance_m: the arm waits with the ball point where
            the nominal ball path first comes this close to the shoulder.
        ramp_fraction: shape of the catch motion to the intercept: 0 is one
            cubic Hermite segment (speed peaks at 1.5x the mean); a in
            (0, 0.5] is a trapezoidal velocity profile with ramps of a·T at
            each end (peak 1/(1 - a) of the mean, see
            `planning.catch.catch_motion`).
        approach_tilts_deg: palm tilts (deg) from facing the oncoming ball
            squarely that the selector tries at each intercept, in the plane
            of the approach axis and the shoulder-to-ball line (positive
            folds the elbow). [0] is the squarely facing palm only.

    The last three were chosen with `benchmarks/catch_design_sweep.py` on 60
    launches disjoint from the trial and design seeds (20000–20059), counting
    first plans that catch / that catch with a throwable `uct` catch state,
    planned at 0.031 s (ground truth) and 0.125 s (camera):

        tilts [0], distance 0.7, ramp 0 (before)   49/35   42/34
        tilts [-10, 0, 10]                         52/50   49/47
        tilts [-20, -10, 0, 10, 20]                58/55   55/55
          + ramp 0.2 / 0.25                        59/51 58/50 / 58/48 57/48
          + distance 0.6 / 0.8 / 0.9               45/35 37/30 / 59/55 59/55 / 60/55 60/55
        distance 0.8, tilts ±30 in 10° steps       60/54   60/56
        distance 0.8, tilts [-20, 0, 20]           59/55   59/55  (chosen: as good, half the planning time)

    The trapezoid reaches more intercepts but fewer that the fixed release
    suits, so it stays off; the tilt is what lets one release state serve
    most catches (it is the only freedom that changes the elbow angle at a
    given ball point).
    """

    epsilon_c_m: float = 0.05
    ee_velocity_fraction: float = 0.1
    min_lead_s: float = 0.15
    replan_period_s: float = 0.025
    commit_before_intercept_s: float = 0.15
    speed_fraction_max: float = 0.95
    intercept_samples: int = 24
    selector_seed: int = 300
    ready_shoulder_distance_m: float = 0.8
    ramp_fraction: float = 0.0
    approach_tilts_deg: list[float] = dc.field(default_factory=lambda: [-20.0, 0.0, 20.0])


@dc.dataclass
class Throw:
    """The throw segment of eqs. (3)–(9).

    Args:
        planner: "uct" (the paper) or "sequential" (the simulated baseline).
        order: "cubic" (C¹, the paper) or "quintic" (C²).
        release_offset_s: t_r - t_c (paper: 0.45 s).
        final_offset_s: t_f - t_c (paper: 0.60 s).
        release_speed_fraction_max: the offline release state may use at most
            this fraction of rated joint speed (the design minimises the
            throw's peak, which is never below the release speed; a lower
            cap forces a longer path to q_r and a higher peak).
        sequential_rest_s: the baseline's rest between stop and throw.
    """

    planner: str = "uct"
    order: str = "cubic"
    release_offset_s: float = 0.45
    final_offset_s: float = 0.60
    release_speed_fraction_max: float = 0.95
    sequential_rest_s: float = 0.300


@dc.dataclass
class Perception:
    """How the ball is seen.

    Args:
        mode: "camera" (render → point cloud → detection → ballistic
            estimate; the paper's) or "ground_truth" (the true ball state,
            `delay_s` late; for fast sweeps).
        delay_s: ground_truth only: latency of the delivered state.
        camera_position_m, camera_look_at_m: the RGB-D camera's pose (world;
            beside the flight path, seeing launcher and catch zone).
        width_px, height_px, fov_y_deg: the camera (800×600 as the paper).
        frame_rate_hz: frames per second rendered and processed.
        processing_delay_s: time from a frame's exposure to its measurement
            reaching the estimator (segmentation, fit, transport).
        depth_noise_std_m: Gaussian noise on each point's depth along its ray.
        min_detections: frames with the ball before any prediction.
        usable_position_std_m: a prediction is published once its predicted
            position 0.3 s ahead is this certain (RMS σ over x, y, z).
    """

    mode: str = "camera"
    delay_s: float = 0.030
    camera_position_m: list[float] = dc.field(default_factory=lambda: [1.7, -3.0, 1.5])
    camera_look_at_m: list[float] = dc.field(default_factory=lambda: [1.7, 0.4, 0.9])
    width_px: int = 800
    height_px: int = 600
    fov_y_deg: float = 55.0
    frame_rate_hz: float = 30.0
    processing_delay_s: float = 0.015
    depth_noise_std_m: float = 0.003
    min_detections: int = 4
    usable_position_std_m: float = 0.02


@dc.dataclass
class Controller:
    """Inverse dynamics controller gains (paper §4A)."""

    kp: float = 300.0
    ki: float = 1.0
    kd: float = 20.0


@dc.dataclass
class Simulation:
    """Args: fidelity ("kinematic"), time_step_s (integration and trace rate), max_time_s."""

    fidelity: str = "kinematic"
    time_step_s: float = 0.001
    max_time_s: float = 4.0


@dc.dataclass
class Scenario:
    """A whole world and experiment setting. Args: see each section."""

    name: str = "default"
    random_seed: int = 300
    robot: Robot = dc.field(default_factory=Robot)
    launcher: Launcher = dc.field(default_factory=Launcher)
    target: Target = dc.field(default_factory=Target)
    ball: Ball = dc.field(default_factory=Ball)
    gripper: Gripper = dc.field(default_factory=Gripper)
    catch: Catch = dc.field(default_factory=Catch)
    throw: Throw = dc.field(default_factory=Throw)
    perception: Perception = dc.field(default_factory=Perception)
    controller: Controller = dc.field(default_factory=Controller)
    simulation: Simulation = dc.field(default_factory=Simulation)

    # --- Derived geometry (world frame, robot base at the origin). ---
    def base_position_m(self) -> np.ndarray:
        return np.array([0.0, 0.0, self.robot.base_height_m])

    def muzzle_position_m(self) -> np.ndarray:
        return np.array([self.launcher.distance_m, 0.0, self.launcher.muzzle_height_m])

    def target_position_m(self) -> np.ndarray:
        """Target centre on its plane (world frame)."""
        a = math.radians(self.target.angle_from_line_deg)
        d = self.target.distance_m
        if self.target.reference == "muzzle":
            # From the muzzle towards the base, turned by the angle.
            x = self.launcher.distance_m - d * math.cos(a)
            y = d * math.sin(a)
        else:
            # From the base towards the muzzle, turned by the angle.
            x = d * math.cos(a)
            y = d * math.sin(a)
        return np.array([x, y, self.target.height_m])


    def landing_aim_m(self) -> np.ndarray:
        """Where the ball centre is when it lands on the target (SPEC §5):
        the target centre raised by the ball radius."""
        return self.target_position_m() + np.array([0.0, 0.0, self.ball.radius_m])


SCENARIOS_FILE = "scenarios.yaml"


def _shipped_scenarios_text() -> str:
    return resources.files("catchthrow.config").joinpath(SCENARIOS_FILE).read_text()


def shipped_scenario_names() -> list[str]:
    return list(yaml.safe_load(_shipped_scenarios_text()).keys())


# ---------------------------------------------------------------------------
# Strict key/type checking, so that every mistake is one clear line.


def _type_name(tp) -> str:
    origin = typing.get_origin(tp)
    if origin is list:
        return f"list of {_type_name(typing.get_args(tp)[0])}"
    return getattr(tp, "__name__", str(tp))


def _check_tree(schema, data, path: str) -> None:
    if not isinstance(data, dict):
        raise ScenarioError(f"{path or 'scenario'}: expected a mapping, got {data!r}")
    hints = typing.get_type_hints(schema)
    names = [f.name for f in dc.fields(schema)]
    for key, value in data.items():
        full = f"{path}.{key}" if path else str(key)
        if key not in names:
            raise ScenarioError(f"{full}: unknown key (allowed keys here: {', '.join(names)})")
        tp = hints[key]
        if dc.is_dataclass(tp):
            _check_tree(tp, value, full)
        elif typing.get_origin(tp) is list:
            (item,) = typing.get_args(tp)
            if not isinstance(value, list) or not all(_is_instance(v, item) for v in value):
                raise ScenarioError(f"{full}: {value!r} is not a {_type_name(tp)}")
        elif not _is_instance(value, tp):
            raise ScenarioError(f"{full}: {value!r} is not a {_type_name(tp)}")


def _is_instance(value, tp) -> bool:
    if tp is float:
        return isinstance(value, (int, float)) and not isinstance(value, bool)
    if tp is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, tp)


def _apply(scenario: Scenario, text: str, where: str) -> Scenario:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as e:
        first = str(e).splitlines()[0]
        raise ScenarioError(f"{where}: not valid YAML ({first})") from None
    if data is None:
        return scenario
    _check_tree(Scenario, data, "")
    return yaml_load_typed(schema=Scenario, data=yaml.safe_dump(data), defaults=scenario)


def load_scenario(
    *,
    scenario_file: str | Path | None = None,
    scenario_name: str | None = None,
    scenario_text: str | None = None,
    validate_reach: bool = True,
) -> Scenario:
    """Layer file → named scenario → inline text on the defaults, then validate.

    Without a file, names refer to the shipped scenarios. Raises
    ScenarioError with one line naming the offending key.
    """
    if scenario_file is not None:
        path = Path(scenario_file)
        if not path.is_file():
            raise ScenarioError(f"--scenario_file: {path} does not exist")
        file_text = path.read_text()
    else:
        file_text = _shipped_scenarios_text()
    try:
        named = yaml.safe_load(file_text) or {}
    except yaml.YAMLError as e:
        raise ScenarioError(f"--scenario_file: not valid YAML ({str(e).splitlines()[0]})") from None
    if not isinstance(named, dict):
        raise ScenarioError("--scenario_file: expected a mapping of scenario names")
    scenario = Scenario()
    name = scenario_name or ("default" if scenario_file is None else None)
    if name is not None:
        if name not in named:
            raise ScenarioError(
                f"--scenario_name: {name!r} is not a scenario (choose from: {', '.join(named)})"
            )
        body = named[name] or {}
        body = dict(body)
        body.setdefault("name", name)
        scenario = _apply(scenario, yaml.safe_dump(body), f"scenario {name!r}")
    if scenario_text:
        scenario = _apply(scenario, scenario_text, "--scenario_text")
    validate(scenario, check_reach=validate_reach)
    return scenario


def dump_scenario(scenario: Scenario) -> str:
    return yaml_dump_typed(scenario)


def scenario_from_yaml(text: str) -> Scenario:
    """Reload a resolved scenario as written next to results."""
    return _apply(Scenario(), text, "scenario")


def with_overrides(scenario: Scenario, **section_fields) -> Scenario:
    """Copy with fields replaced, e.g. with_overrides(s, throw={"planner": "sequential"})."""
    out = copy.deepcopy(scenario)
    for section, fields in section_fields.items():
        if isinstance(fields, dict):
            target = getattr(out, section)
            for k, v in fields.items():
                setattr(target, k, v)
        else:
            setattr(out, section, fields)
    return out


# ---------------------------------------------------------------------------
# Range validation: one line, the key, the value and the allowed range.


def _require(ok: bool, key: str, value, allowed: str) -> None:
    if not ok:
        raise ScenarioError(f"{key}: {value!r} is out of range (allowed: {allowed})")


def _check_range_pair(key: str, pair, low: float, high: float, unit: str) -> None:
    _require(len(pair) == 2, key, pair, f"[min, max] with min ≤ max in [{low}, {high}] {unit}")
    _require(
        low <= pair[0] <= pair[1] <= high, key, pair, f"[min, max] with min ≤ max in [{low}, {high}] {unit}"
    )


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


def validate(s: Scenario, *, check_reach: bool = True) -> None:
    """Raise ScenarioError for the first bad value."""
    _require(isinstance(s.random_seed, int) and s.random_seed >= 0, "random_seed", s.random_seed, "integer ≥ 0")
    _require(0.0 <= s.robot.base_height_m <= 2.0, "robot.base_height_m", s.robot.base_height_m, "0 to 2.0 m")
    L = s.launcher
    _require(1.5 <= L.distance_m <= 10.0, "launcher.distance_m", L.distance_m, "1.5 to 10 m")
    _require(0.2 <= L.muzzle_height_m <= 3.0, "launcher.muzzle_height_m", L.muzzle_height_m, "0.2 to 3.0 m")
    _check_range_pair("launcher.speed_mps_range", L.speed_mps_range, 0.5, 30.0, "m/s")
    _check_range_pair("launcher.elevation_deg_range", L.elevation_deg_range, -30.0, 80.0, "deg")
    _check_range_pair("launcher.azimuth_deg_range", L.azimuth_deg_range, -45.0, 45.0, "deg")
    T = s.target
    _require(T.reference in ("muzzle", "base"), "target.reference", T.reference, "'muzzle' or 'base'")
    _require(0.0 < T.distance_m <= 20.0, "target.distance_m", T.distance_m, "0 < d ≤ 20 m")
    _require(-180.0 <= T.angle_from_line_deg <= 180.0, "target.angle_from_line_deg", T.angle_from_line_deg, "-180 to 180 deg")
    _require(0.0 <= T.height_m <= 2.0, "target.height_m", T.height_m, "0 to 2.0 m")
    _require(0.0 < T.tolerance_m <= 1.0, "target.tolerance_m", T.tolerance_m, "0 < tol ≤ 1 m")
    B = s.ball
    _require(0.01 <= B.radius_m <= 0.1, "ball.radius_m", B.radius_m, "0.01 to 0.1 m")
    _require(0.001 <= B.mass_kg <= 1.0, "ball.mass_kg", B.mass_kg, "0.001 to 1 kg")
    _require(0.0 <= B.restitution <= 1.0, "ball.restitution", B.restitution, "0 to 1")
    G = s.gripper
    _require(0.0 < G.open_width_m <= 0.110, "gripper.open_width_m", G.open_width_m, "0 < w ≤ 0.110 m (WSG 50 stroke)")
    _require(0.0 <= G.closed_width_m < G.open_width_m, "gripper.closed_width_m", G.closed_width_m, f"0 ≤ w < open_width_m ({G.open_width_m})")
    _require(0.0 < G.release_ramp_s <= 0.2, "gripper.release_ramp_s", G.release_ramp_s, "0 < Δt_g ≤ 0.2 s")
    _require(0.0 < G.finger_speed_mps <= 1.0, "gripper.finger_speed_mps", G.finger_speed_mps, "0 < v ≤ 1 m/s")
    _require(0.0 < G.grip_force_n <= 80.0, "gripper.grip_force_n", G.grip_force_n, "0 < F ≤ 80 N (WSG 50)")
    _require(0.0 < G.friction_coefficient <= 2.0, "gripper.friction_coefficient", G.friction_coefficient, "0 < μ ≤ 2")
    C = s.catch
    _require(0.0 < C.epsilon_c_m <= 0.2, "catch.epsilon_c_m", C.epsilon_c_m, "0 < ε_c ≤ 0.2 m")
    _require(0.0 <= C.ee_velocity_fraction <= 1.0, "catch.ee_velocity_fraction", C.ee_velocity_fraction, "0 to 1")
    _require(
        0.3 <= C.ready_shoulder_distance_m <= 1.05, "catch.ready_shoulder_distance_m", C.ready_shoulder_distance_m,
        "0.3 to 1.05 m (inside the reach)",
    )
    _require(0.0 < C.min_lead_s <= 2.0, "catch.min_lead_s", C.min_lead_s, "0 < t ≤ 2 s")
    _require(0.001 <= C.replan_period_s <= 1.0, "catch.replan_period_s", C.replan_period_s, "0.001 to 1 s")
    _require(0.0 <= C.commit_before_intercept_s <= 1.0, "catch.commit_before_intercept_s", C.commit_before_intercept_s, "0 to 1 s")
    _require(0.0 < C.speed_fraction_max <= 1.0, "catch.speed_fraction_max", C.speed_fraction_max, "0 < f ≤ 1")
    _require(2 <= C.intercept_samples <= 500, "catch.intercept_samples", C.intercept_samples, "2 to 500")
    _require(0.0 <= C.ramp_fraction <= 0.5, "catch.ramp_fraction", C.ramp_fraction, "0 to 0.5")
    tilts = C.approach_tilts_deg
    _require(
        isinstance(tilts, list) and 1 <= len(tilts) <= 9 and all(abs(float(x)) <= 45.0 for x in tilts),
        "catch.approach_tilts_deg", C.approach_tilts_deg, "1 to 9 angles, each within ±45 deg",
    )
    Th = s.throw
    _require(Th.planner in ("uct", "sequential"), "throw.planner", Th.planner, "'uct' or 'sequential'")
    _require(Th.order in ("cubic", "quintic"), "throw.order", Th.order, "'cubic' or 'quintic'")
    _require(0.05 <= Th.release_offset_s <= 3.0, "throw.release_offset_s", Th.release_offset_s, "0.05 to 3 s")
    _require(
        Th.release_offset_s < Th.final_offset_s <= Th.release_offset_s + 3.0,
        "throw.final_offset_s", Th.final_offset_s, f"release_offset_s ({Th.release_offset_s}) < t ≤ release_offset_s + 3 s",
    )
    _require(0.0 < Th.release_speed_fraction_max <= 1.0, "throw.release_speed_fraction_max", Th.release_speed_fraction_max, "0 < f ≤ 1")
    _require(0.0 <= Th.sequential_rest_s <= 5.0, "throw.sequential_rest_s", Th.sequential_rest_s, "0 to 5 s")
    P = s.perception
    _require(P.mode in ("camera", "ground_truth"), "perception.mode", P.mode, "'camera' or 'ground_truth'")
    _require(0.0 <= P.delay_s <= 0.5, "perception.delay_s", P.delay_s, "0 to 0.5 s")
    for key in ("camera_position_m", "camera_look_at_m"):
        v = getattr(P, key)
        _require(len(v) == 3 and all(math.isfinite(x) for x in v), f"perception.{key}", v, "3 finite numbers (m)")
    _require(
        math.dist(P.camera_position_m, P.camera_look_at_m) > 0.1, "perception.camera_look_at_m", P.camera_look_at_m,
        "at least 0.1 m from camera_position_m",
    )
    _require(16 <= P.width_px <= 4096, "perception.width_px", P.width_px, "16 to 4096")
    _require(16 <= P.height_px <= 4096, "perception.height_px", P.height_px, "16 to 4096")
    _require(5.0 <= P.fov_y_deg <= 150.0, "perception.fov_y_deg", P.fov_y_deg, "5 to 150°")
    _require(1.0 <= P.frame_rate_hz <= 500.0, "perception.frame_rate_hz", P.frame_rate_hz, "1 to 500 Hz")
    _require(0.0 <= P.processing_delay_s <= 0.5, "perception.processing_delay_s", P.processing_delay_s, "0 to 0.5 s")
    _require(0.0 <= P.depth_noise_std_m <= 0.1, "perception.depth_noise_std_m", P.depth_noise_std_m, "0 to 0.1 m")
    _require(2 <= P.min_detections <= 100, "perception.min_detections", P.min_detections, "2 to 100")
    _require(
        0.0 < P.usable_position_std_m <= 1.0, "perception.usable_position_std_m", P.usable_position_std_m, "0 < σ ≤ 1 m"
    )
    K = s.controller
    for key in ("kp", "ki", "kd"):
        _require(0.0 <= getattr(K, key) <= 1e5, f"controller.{key}", getattr(K, key), "0 to 1e5")
    S = s.simulation
    _require(S.fidelity in ("kinematic",), "simulation.fidelity", S.fidelity, "'kinematic'")
    _require(1e-4 <= S.time_step_s <= 0.005, "simulation.time_step_s", S.time_step_s, "1e-4 to 5e-3 s")
    _require(0.5 <= S.max_time_s <= 30.0, "simulation.max_time_s", S.max_time_s, "0.5 to 30 s")
    if check_reach:
        target = s.target_position_m()
        horizontal = float(np.hypot(target[0], target[1]))
        limit = max_throw_range_m(s.robot.base_height_m + _MAX_RELEASE_ABOVE_BASE_M - T.height_m)
        _require(
            horizontal <= limit,
            "target.distance_m", T.distance_m,
            f"a target within {limit:.2f} m of the robot base (this one is {horizontal:.2f} m away,"
            " beyond any iiwa 14 throw)",
        )
