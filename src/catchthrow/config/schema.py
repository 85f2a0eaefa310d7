"""The scenario schema: typed dataclasses whose defaults ARE the `default`
scenario, each field declared once with the range it may take.

A field's declaration (`bounded`, `interval`, `one_of`, `vector3`, `angles`)
is its default and its allowed values together; `catchthrow.config.validation`
checks every field from these declarations, so no field can be missed, and adds
the checks that relate two fields.

World frame: the robot base is at the origin (on the floor, or on top of a
pedestal of height `robot.base_height_m`, in which case the base is at
z = base_height_m). The launcher stands on the +x side, `launcher.distance_m`
from the base, and fires back towards the robot.
"""


import dataclasses as dc
import math

import numpy as np

MAX_SEED = 2**31 - 1  # seeds are 32-bit signed non-negative (numpy and Drake accept them)

# The throw planners (`throw.planner`); the Level 3 ones choose the release at t_c from a release library.
PLANNERS = ("uct", "uct_library", "uct_online", "sequential")
LEVEL3_PLANNERS = ("uct_library", "uct_online")


@dc.dataclass(frozen=True)
class Allowed:
    """What one field may be: numbers in [low, high] (either end open), one of
    `choices`, a [min, max] pair inside [low, high], a 3-vector, or a list of
    at most `max_count` angles within ±`high` degrees."""

    kind: str  # "number", "choice", "interval", "vector3", "angles"
    low: float | None = None
    high: float | None = None
    unit: str = ""
    low_open: bool = False
    choices: tuple = ()
    max_count: int = 0

    def describe(self) -> str:
        u = f" {self.unit}" if self.unit else ""
        if self.kind == "choice" and all(isinstance(c, bool) for c in self.choices):
            return "true or false"
        if self.kind == "choice":
            return " or ".join(repr(c) for c in self.choices) if len(self.choices) <= 2 else ", ".join(
                repr(c) for c in self.choices
            )
        if self.kind == "interval":
            return f"[min, max] with min ≤ max in [{self.low}, {self.high}]{u}"
        if self.kind == "vector3":
            return f"3 finite numbers ({self.unit})"
        if self.kind == "optional_vector3":
            return f"[] or 3 finite numbers ({self.unit})"
        if self.kind == "angles":
            return f"1 to {self.max_count} angles, each within ±{self.high:g} deg"
        if self.low_open:
            return f"{self.low:g} < value ≤ {self.high:g}{u}"
        return f"{self.low:g} to {self.high:g}{u}"


def _declared(default, allowed: Allowed):
    if isinstance(default, list):
        return dc.field(default_factory=lambda: list(default), metadata={"allowed": allowed})
    return dc.field(default=default, metadata={"allowed": allowed})


def bounded(default, low, high, unit: str = "", *, low_open: bool = False):
    """A number in [low, high] (or (low, high] with `low_open`)."""
    return _declared(default, Allowed("number", low, high, unit, low_open))


def interval(default: list, low, high, unit: str = ""):
    """A [min, max] pair with low ≤ min ≤ max ≤ high."""
    return _declared(default, Allowed("interval", low, high, unit))


def one_of(default: str, *others: str):
    return _declared(default, Allowed("choice", choices=(default, *others)))


def switch(default: bool):
    """true or false."""
    return _declared(default, Allowed("choice", choices=(default, not default)))


def vector3(default: list, unit: str):
    return _declared(default, Allowed("vector3", unit=unit))


def optional_vector3(unit: str):  # [] (not given) or 3 finite numbers
    return _declared([], Allowed("optional_vector3", unit=unit))


def angles(default: list, *, max_count: int, limit_deg: float):
    return _declared(default, Allowed("angles", -limit_deg, limit_deg, "deg", max_count=max_count))


def allowed_values(section_type, name: str) -> Allowed | None:
    """The declared range of `section_type.name`, or None (nested section, free text)."""
    for f in dc.fields(section_type):
        if f.name == name:
            return f.metadata.get("allowed")
    raise KeyError(name)


@dc.dataclass
class Robot:
    """The arm and where it stands.

    Args:
        base_height_m: height of the robot base above the floor (0: on the
            floor; > 0: on a pedestal of that height).
    """

    base_height_m: float = bounded(0.0, 0.0, 2.0, "m")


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

    distance_m: float = bounded(3.8, 1.5, 10.0, "m")
    muzzle_height_m: float = bounded(1.0, 0.2, 3.0, "m")
    speed_mps_range: list[float] = interval([6.0, 6.6], 0.5, 30.0, "m/s")
    elevation_deg_range: list[float] = interval([21.0, 26.0], -30.0, 80.0, "deg")
    azimuth_deg_range: list[float] = interval([6.0, 12.0], -45.0, 45.0, "deg")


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
        throw_to_m: a target given at run time, [x, y, z] (its centre, world frame), thrown
            to by re-aiming the design made for the target above (planning/retarget.py); [] none.
    """

    reference: str = one_of("muzzle", "base")
    distance_m: float = bounded(2.5, 0.0, 20.0, "m", low_open=True)
    angle_from_line_deg: float = bounded(0.0, -180.0, 180.0, "deg")
    height_m: float = bounded(0.0, 0.0, 2.0, "m")
    tolerance_m: float = bounded(0.041, 0.0, 1.0, "m", low_open=True)
    throw_to_m: list[float] = optional_vector3("m")


@dc.dataclass
class Ball:
    """Tennis ball. Args: radius_m, mass_kg, restitution."""

    radius_m: float = bounded(0.035, 0.01, 0.1, "m")
    mass_kg: float = bounded(0.058, 0.001, 1.0, "kg")
    restitution: float = bounded(0.75, 0.0, 1.0)


@dc.dataclass
class Flight:
    """The air the ball flies through (paper §7 (ii); catchthrow/flight/aerodynamics.py
    gives the model and the sources of its numbers). Off by default: the
    paper's flight is eq. (11), gravity alone.

    Args:
        drag: quadratic drag −½ ρ C_d A |v| v on the ball body in the
            simulation, from launch to landing. The throw is still aimed by
            eq. (11) and the predictor flies its estimate by eq. (11) unless
            `perception.model_drag`, so the landing error is what the drag
            does to a drag-free plan.
        drag_coefficient: C_d (a tennis ball: about 0.55).
        air_density_kgpm3: ρ (air at 20 °C: 1.2).
        magnus: the Magnus force of a spinning ball, ½ ρ C_L A |v|² along
            ω × v (C_L from Stepanek's fit). The released ball spins as the
            hand did at t_r.
        spin_radps: the launch spin ω (world frame, rad/s; a tennis
            launcher's wheels give up to a few hundred). Needs `magnus`.
    """

    drag: bool = switch(False)
    drag_coefficient: float = bounded(0.55, 0.0, 2.0, low_open=True)
    air_density_kgpm3: float = bounded(1.2, 0.0, 2.0, "kg/m³", low_open=True)
    magnus: bool = switch(False)
    spin_radps: list[float] = vector3([0.0, 0.0, 0.0], "rad/s")


@dc.dataclass
class Gripper:
    """Schunk WSG 50.

    Args:
        open_width_m: finger opening while waiting for the ball (≤ 0.110).
        closed_width_m: finger opening when closed on the ball (paper: 56 mm).
        release_ramp_s: first-order-hold opening ramp Δt_g at t_r.
        finger_speed_mps: closing speed of each finger.
        grip_force_n: force each finger presses on the ball (WSG 50: 80 N).
        friction_coefficient: `kinematic` fidelity: finger–ball friction
            (rubber on felt): the held ball slips when carrying it needs more
            than 2 μ F_grip: m ‖a_ball − g‖ > 2 μ F_grip. (In `dynamic` the
            contact model's own friction acts: ball μ 0.8, finger pads 1.0,
            palm 0.5; model files.)
        preclose_width_m: `dynamic` fidelity: the finger opening while the
            ball arrives, just above its diameter, so that closing on it
            takes milliseconds (a 6 m/s ball bounces out of a wide-open
            hand before 110 mm fingers can close; see docs/fidelity.md).
        slip_threshold_m: `dynamic` fidelity: the held ball moving this far
            relative to the fingers between t_c and t_r is `grasp_slip`.
        tactile_noise_std_m: `dynamic` fidelity: noise (per axis) of each
            finger pad's tactile reading of where the ball presses it
            (systems/tactile_sensor.py).
        finger_stiffness_npm, finger_damping_nspm: `dynamic` fidelity: the
            fingers' PD per finger (the gripper's compliance, paper §7
            (iii)): how closely they follow the closing ramp and how hard
            they squeeze the soft ball, within `grip_force_n`.
        close_trigger: `dynamic` fidelity: when the fingers start closing:
            "timed" from the prediction, so that they reach the ball's
            surface as it passes the finger tips; "proximity", the paper's
            trigger: when the predicted ball comes within ε_c of the grasp
            point (eq. 1).
    """

    open_width_m: float = bounded(0.110, 0.0, 0.110, "m (WSG 50 stroke)", low_open=True)
    closed_width_m: float = bounded(0.056, 0.0, 0.110, "m")
    release_ramp_s: float = bounded(0.010, 0.0, 0.2, "s", low_open=True)
    finger_speed_mps: float = bounded(0.42, 0.0, 1.0, "m/s", low_open=True)
    grip_force_n: float = bounded(80.0, 0.0, 80.0, "N (WSG 50)", low_open=True)
    friction_coefficient: float = bounded(0.8, 0.0, 2.0, low_open=True)
    preclose_width_m: float = bounded(0.080, 0.0, 0.110, "m", low_open=True)
    slip_threshold_m: float = bounded(0.005, 0.0, 0.1, "m", low_open=True)
    tactile_noise_std_m: float = bounded(0.001, 0.0, 0.02, "m")
    finger_stiffness_npm: float = bounded(2.0e4, 0.0, 1.0e6, "N/m", low_open=True)
    finger_damping_nspm: float = bounded(40.0, 0.0, 1.0e4, "N·s/m")
    close_trigger: str = one_of("timed", "proximity")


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
        rescue_speed_fraction_max: the same for the time-optimal rescue, the
            catch at the edge of reach tried only when no motion within
            speed_fraction_max catches (its catch state and its motion).
            Default: rated speed less 0.1 % (float rounding), the arm's
            data-sheet limit, as the catchability oracle uses it. The
            dynamic fidelity keeps speed_fraction_max for it (its
            controller tracks the reference and can overshoot it).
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

    epsilon_c_m: float = bounded(0.05, 0.0, 0.2, "m", low_open=True)
    ee_velocity_fraction: float = bounded(0.1, 0.0, 1.0)
    min_lead_s: float = bounded(0.15, 0.0, 2.0, "s", low_open=True)
    replan_period_s: float = bounded(0.025, 0.001, 1.0, "s")
    commit_before_intercept_s: float = bounded(0.15, 0.0, 1.0, "s")
    speed_fraction_max: float = bounded(0.95, 0.0, 1.0, low_open=True)
    rescue_speed_fraction_max: float = bounded(0.999, 0.0, 1.0, low_open=True)
    intercept_samples: int = bounded(24, 2, 500)
    selector_seed: int = bounded(300, 0, MAX_SEED)
    ready_shoulder_distance_m: float = bounded(0.8, 0.3, 1.05, "m (inside the reach)")
    ramp_fraction: float = bounded(0.0, 0.0, 0.5)
    approach_tilts_deg: list[float] = angles([-20.0, 0.0, 20.0], max_count=9, limit_deg=45.0)


@dc.dataclass
class Throw:
    """The throw segment of eqs. (3)–(9).

    Args:
        planner: "uct" (the paper: one fixed release state), "uct_library"
            (the release state-indexed by the catch state, paper §7),
            "uct_online" (the release optimised at t_c, Level 3) or
            "sequential" (the simulated baseline).
        order: "cubic" (C¹, the paper), "quintic" (C²) or "ruckig"
            (time-optimal, jerk-limited; t_r - t_c is what it needs).
        release_offset_s: t_r - t_c (paper: 0.45 s) of `uct` and
            `sequential`; the library's entries choose their own.
        final_offset_s: t_f - t_c (paper: 0.60 s); t_f - t_r is the tail to
            rest for every planner.
        release_speed_fraction_max: the offline release state may use at most
            this fraction of rated joint speed (the design minimises the
            throw's peak, which is never below the release speed; a lower
            cap forces a longer path to q_r and a higher peak).
        sequential_rest_s: the baseline's rest between stop and throw.
        release_trim: `dynamic` fidelity: "tactile" corrects the release
            joint velocity for where the finger pads sense the ball
            (planning/release_trim.py); "none" releases as planned for p_GB
            (eq. 10).
        state_delay_s: `dynamic` fidelity: the joint state (q_c, q̇_c) the
            throw is planned from at t_c was measured this long before t_c
            (paper §7 (i)); the plant's true state has moved on, and the
            controller meets the throw's reference from where the arm really
            is. A whole number of `simulation.plant_time_step_s`.
        state_noise_position_std_rad, state_noise_velocity_std_radps:
            `dynamic` fidelity: Gaussian noise (per joint) on that measured
            state, from the trial's seed.
    """

    planner: str = one_of(*PLANNERS)
    order: str = one_of("cubic", "quintic", "ruckig")
    release_offset_s: float = bounded(0.45, 0.05, 3.0, "s")
    final_offset_s: float = bounded(0.60, 0.05, 6.0, "s")
    release_speed_fraction_max: float = bounded(0.95, 0.0, 1.0, low_open=True)
    sequential_rest_s: float = bounded(0.300, 0.0, 5.0, "s")
    release_trim: str = one_of("tactile", "none")
    state_delay_s: float = bounded(0.0, 0.0, 0.2, "s")
    state_noise_position_std_rad: float = bounded(0.0, 0.0, 0.1, "rad")
    state_noise_velocity_std_radps: float = bounded(0.0, 0.0, 1.0, "rad/s")


@dc.dataclass
class Perception:
    """How the ball is seen.

    Args:
        mode: "camera" (render → point cloud → detection → ballistic
            estimate; the paper's), "ground_truth" (the true ball state,
            `delay_s` late; for fast sweeps) or "mocap" (a motion-capture
            stream of the ball's centre → ballistic estimate: what a lab
            with a tracker feeds the hardware controller, and what
            `catchthrow hil` runs).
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
        model_drag: the predictor knows the ball's drag (`flight.drag`'s
            model): it fits and flies its estimate under gravity and drag
            rather than by eq. (11). It knows nothing of spin.
        mocap_rate_hz, mocap_latency_s, mocap_noise_std_m: mocap only: the
            frame rate, the time from a frame's exposure to its arrival at
            the estimator, and the Gaussian noise on each axis of the
            measured centre (chosen as the order of an optical tracker with
            markers on the ball: a few hundred Hz, a few ms, about 1 mm).
    """

    mode: str = one_of("camera", "ground_truth", "mocap")
    delay_s: float = bounded(0.030, 0.0, 0.5, "s")
    camera_position_m: list[float] = vector3([1.7, -3.0, 1.5], "m")
    camera_look_at_m: list[float] = vector3([1.7, 0.4, 0.9], "m")
    width_px: int = bounded(800, 16, 4096, "px")
    height_px: int = bounded(600, 16, 4096, "px")
    fov_y_deg: float = bounded(55.0, 5.0, 150.0, "deg")
    frame_rate_hz: float = bounded(30.0, 1.0, 500.0, "Hz")
    processing_delay_s: float = bounded(0.015, 0.0, 0.5, "s")
    depth_noise_std_m: float = bounded(0.003, 0.0, 0.1, "m")
    min_detections: int = bounded(4, 2, 100)
    usable_position_std_m: float = bounded(0.02, 0.0, 1.0, "m", low_open=True)
    model_drag: bool = switch(False)
    mocap_rate_hz: float = bounded(250.0, 10.0, 2000.0, "Hz")
    mocap_latency_s: float = bounded(0.005, 0.0, 0.5, "s")
    mocap_noise_std_m: float = bounded(0.001, 0.0, 0.05, "m")


@dc.dataclass
class Controller:
    """Inverse dynamics controller gains (paper §4A)."""

    kp: float = bounded(300.0, 0.0, 1e5)
    ki: float = bounded(1.0, 0.0, 1e5)
    kd: float = bounded(20.0, 0.0, 1e5)


@dc.dataclass
class Simulation:
    """How the trial is simulated.

    Args:
        fidelity: "dynamic" (the default: nothing is written after launch;
            the arm is torque-driven by the inverse dynamics controller
            within the torque limits, the ball is caught, held and released
            by contact, and flies and lands in the plant) or "kinematic"
            (the paper's idealisation: from t_c the monitor writes the
            planned arm state, the ball rides with the gripper and its
            release velocity is set by eq. 10, so its landing error, release
            velocity error and slip are what the plan says, by construction).
        time_step_s: the control and trace period (planner, controllers'
            reference, monitor); in `kinematic` also the integration step.
        plant_time_step_s: `dynamic` only: the discrete plant's step (SAP
            solver). Contact needs it short: the ball's rebound from the palm
            is 0.60 / 0.73 / 0.84 at 1 / 0.5 / 0.25 ms from the implicit
            step's own damping alone (measured; the real ball: 0.75).
        max_time_s: the trial ends here at the latest.
    """

    fidelity: str = one_of("dynamic", "kinematic")
    time_step_s: float = bounded(0.001, 1e-4, 0.005, "s")
    plant_time_step_s: float = bounded(0.0005, 1e-5, 0.002, "s")
    max_time_s: float = bounded(4.0, 0.5, 30.0, "s")


@dc.dataclass
class Scenario:
    """A whole world and experiment setting. Args: see each section."""

    name: str = "default"
    random_seed: int = bounded(300, 0, MAX_SEED)
    robot: Robot = dc.field(default_factory=Robot)
    launcher: Launcher = dc.field(default_factory=Launcher)
    target: Target = dc.field(default_factory=Target)
    ball: Ball = dc.field(default_factory=Ball)
    flight: Flight = dc.field(default_factory=Flight)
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
        """The centre of the target the trial throws to (world frame): the
        run-time target `target.throw_to_m` when given, else the design's."""
        if self.target.throw_to_m:
            return np.array(self.target.throw_to_m, dtype=float)
        return self.design_target_position_m()

    def design_target_position_m(self) -> np.ndarray:
        """The centre of the target the offline design is made for (world frame): from
        the muzzle towards the base, or from the base towards the muzzle, turned by the angle."""
        a, d = math.radians(self.target.angle_from_line_deg), self.target.distance_m
        x = self.launcher.distance_m - d * math.cos(a) if self.target.reference == "muzzle" else d * math.cos(a)
        return np.array([x, d * math.sin(a), self.target.height_m])

    def landing_aim_m(self) -> np.ndarray:
        """Where the ball centre is when it lands on the target (SPEC §5):
        the target centre raised by the ball radius."""
        return self.target_position_m() + np.array([0.0, 0.0, self.ball.radius_m])

    def design_landing_aim_m(self) -> np.ndarray:
        """`landing_aim_m` of the design's target."""
        return self.design_target_position_m() + np.array([0.0, 0.0, self.ball.radius_m])
