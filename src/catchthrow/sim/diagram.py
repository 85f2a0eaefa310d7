"""Wires the catch-to-throw diagram (paper §4A): station, ball trajectory
predictor, grasp selector, motion planner (FSM), inverse dynamics controller
(kp = 300, ki = 1, kd = 20) with the reference acceleration fed forward
(computed torque; without it the PD's ζ ≈ 0.58 overshoots the planned joint
speed by ~10 %), gripper controller. The simulation monitor is a
simulator callback (sim/monitor.py), as in the paper.

With `perception.mode: camera` the RGB-D camera → point cloud → ball tracker
chain (systems/camera.py, systems/ball_tracker.py) is the predictor; with
`mocap` a motion-capture stream of the ball's centre (systems/mocap_tracker.py);
with `ground_truth` the true ball state is delivered `delay_s` late. The plant's
ball state feeds the ground-truth predictor and nothing else: the grasp
selector and the planner see the ball only through the published prediction
(the monitor, the trace and the metrics read the truth, outside the diagram).
With `flight.drag` or `flight.magnus` the air's force on the ball
(systems/ball_aerodynamics.py) goes into the plant's applied-force input.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import SceneGraph
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder, OutputPort
from pydrake.systems.primitives import Demultiplexer, DiscreteTimeDelay, LogVectorOutput, Saturation, VectorLogSink

from catchthrow.config import Scenario
from catchthrow.flight.aerodynamics import BallAerodynamics
from catchthrow.planning.catch import CONTACT_TILT_PENALTY_PER_RAD
from catchthrow.planning.fsm import DYNAMIC_CONFIRMATION_DELAY_S
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.planning.throw_planner import ScenarioThrowPlanner, ThrowPlanner
from catchthrow.robot import kinematics, models
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.robot.limits import TORQUE_LIMIT_NM
from catchthrow.systems.ball_aerodynamics import BallAerodynamicForce
from catchthrow.systems.ball_predictor import GroundTruthBallPredictor
from catchthrow.systems.ball_slot import BallSlotSelector
from catchthrow.systems.ball_tracker import CameraBallTracker
from catchthrow.systems.camera import Camera, add_camera
from catchthrow.systems.camera_scene import add_camera_scene
from catchthrow.systems.grasp_selector import GraspSelector
from catchthrow.systems.gripper_controller import GripperController
from catchthrow.systems.mocap_tracker import MocapBallTracker
from catchthrow.systems.payload_switch import PayloadSwitch
from catchthrow.systems.planner import REFERENCE_SIZES, MotionPlanner
from catchthrow.systems.station import Station, add_station
from catchthrow.systems.tactile_sensor import FingerTactileSensor


@dataclass
class CatchThrowDiagram:
    diagram: Diagram
    station: Station
    predictor: GroundTruthBallPredictor | CameraBallTracker | MocapBallTracker
    selector: GraspSelector
    planner: MotionPlanner
    controller: InverseDynamicsController
    camera: Camera | None = None
    # The arm's torque command before the torque limit (dynamic: the payload switch's output).
    torque_command: OutputPort | None = None
    # Dynamic: that command at every step's end (the monitor's torque audit reads it).
    torque_log: VectorLogSink | None = None
    # The systems that draw from the trial's seed (each has a `trial_seed` parameter).
    seeded: tuple = ()
    # A stream's: which ball perception reports (systems/ball_slot.py; None with one ball).
    ball_slot: BallSlotSelector | None = None

    def reset_to_defaults(self, root_context) -> None:
        """Every system's state and parameters in `root_context` back to its
        defaults, except the scene graphs'. A scene graph's one parameter is
        its geometry state, which the trials never change (poses are
        recomputed from the plant at each query); resetting it copies the
        model's, and with the camera that clones the renderer, whose first
        frame is then slower. The same as `diagram.SetDefaultContext` for
        everything a trial reads (`tests/test_diagram_reuse.py`)."""
        for system in self.diagram.GetSystems():
            if not isinstance(system, SceneGraph):
                system.SetDefaultContext(system.GetMyMutableContextFromRoot(root_context))

    def start_trial(self, root_context, seed: int) -> None:
        """Make `root_context` (at the diagram's defaults) trial `seed`'s:
        the seed of every seeded system. The diagram is built once and run
        for trial after trial (sim/trial.py)."""
        for system in self.seeded:
            system.trial_seed.set(system.GetMyMutableContextFromRoot(root_context), seed)


def finger_gains(scenario: Scenario) -> dict:
    """The finger PD. Kinematic: the paper's soft PD (the ball rides without
    contact). Dynamic: `gripper.finger_stiffness_npm` / `finger_damping_nspm`,
    by default stiff enough that the fingers follow the planner's
    closing ramp within a millimetre and squeeze the ball hard once closed on
    it (measured: about 49 N per finger at rest with a 56 mm command — the
    soft ball gives way, so the 80 N limit is reached only in transients;
    friction then carries ~87 N against the ~2 N a throw needs), damped
    (ζ ≈ 0.6 for a 50 g finger), and fast enough to clear the ball in the
    10 ms release ramp."""
    if scenario.simulation.fidelity == "dynamic":
        g = scenario.gripper
        return {"kp_npm": g.finger_stiffness_npm, "kd_nspm": g.finger_damping_nspm}
    return {}


def add_live_view(builder: DiagramBuilder, station: Station, meshcat) -> None:
    """Draw the trial live in `meshcat` (a pydrake Meshcat): the illustration
    geometry, and the contact forces (Drake's ContactVisualizer: every
    ball–finger, ball–palm and ball–floor force as an arrow)."""
    from pydrake.geometry import MeshcatVisualizer
    from pydrake.multibody.meshcat import ContactVisualizer

    MeshcatVisualizer.AddToBuilder(builder, station.scene_graph, meshcat)
    ContactVisualizer.AddToBuilder(builder, station.plant, meshcat)


def build_diagram(
    scenario: Scenario, design: ThrowDesign, trial_seed: int, *, meshcat=None, throw_planner: ThrowPlanner | None = None,
    ball_slots: int = 1,
) -> CatchThrowDiagram:
    """The whole diagram for trials of `scenario` with its offline throw
    `design` (`planning.design.load_design`); `trial_seed` seeds the grasp
    selector and the perception noise (the default of their `trial_seed`
    parameters: `CatchThrowDiagram.start_trial` sets another trial's). The
    throw at t_c is the scenario's planner's, or `throw_planner`'s.
    `ball_slots` > 1: a stream's plant with that many balls; ground truth
    and mocap report the one `ball_slot` selects, the camera's tracker tells
    them apart itself."""
    if throw_planner is None:
        throw_planner = ScenarioThrowPlanner(scenario, design)
    air = BallAerodynamics.of_scenario(scenario)
    builder = DiagramBuilder()
    station = add_station(builder, scenario, balls=ball_slots)
    plant = station.plant
    dt = scenario.simulation.time_step_s
    ball_slot = None
    ball_state = plant.get_state_output_port(station.ball)
    if ball_slots > 1 and scenario.perception.mode != "camera":
        ball_slot = builder.AddNamedSystem("ball_slot", BallSlotSelector(ball_slots))
        for i, instance in enumerate(station.balls):
            builder.Connect(plant.get_state_output_port(instance), ball_slot.GetInputPort(f"ball_state_{i}"))
        ball_state = ball_slot.GetOutputPort("ball_state")
    if air.active:
        bodies = [b.index() for b in station.ball_bodies]
        aero = builder.AddNamedSystem(
            "ball_aerodynamics",
            BallAerodynamicForce(model=air, ball_body_index=bodies[0] if len(bodies) == 1 else tuple(bodies)),
        )
        for i, instance in enumerate(station.balls):
            port = aero.GetInputPort("ball_state" if i == 0 else f"ball_state_{i}")
            builder.Connect(plant.get_state_output_port(instance), port)
        builder.Connect(aero.GetOutputPort("spatial_forces"), plant.get_applied_spatial_force_input_port())
    predictor_drag_per_m = air.predictor_drag_per_m(scenario.perception.model_drag)

    P = scenario.perception
    camera = None
    if P.mode == "camera":
        # The camera renders its own scene graph's copy of the station's
        # perception geometry, posed only when it renders (systems/camera_scene.py).
        camera = add_camera(builder, add_camera_scene(builder, station), P)
        predictor = builder.AddNamedSystem(
            "ball_trajectory_predictor",
            CameraBallTracker(
                perception_cfg=P,
                ball_radius_m=scenario.ball.radius_m,
                step_s=dt,
                camera_position_m=P.camera_position_m,
                seed=(scenario.random_seed, trial_seed),
                drag_per_m=predictor_drag_per_m,
                stream=ball_slots > 1,
                base_m=scenario.base_position_m(),
                landing_z_m=float(scenario.landing_aim_m()[2]),
                restitution=scenario.ball.restitution,
            ),
        )
        builder.Connect(camera.to_point_cloud.point_cloud_output_port(), predictor.GetInputPort("point_cloud"))
        if ball_slots > 1:
            builder.Connect(plant.get_state_output_port(station.iiwa), predictor.GetInputPort("iiwa_state"))
    elif P.mode == "mocap":
        predictor = builder.AddNamedSystem(
            "ball_trajectory_predictor",
            MocapBallTracker(
                perception_cfg=P, step_s=dt, seed=(scenario.random_seed, trial_seed), drag_per_m=predictor_drag_per_m
            ),
        )
        builder.Connect(ball_state, predictor.GetInputPort("ball_state"))
    else:
        predictor = builder.AddNamedSystem(
            "ball_trajectory_predictor", GroundTruthBallPredictor(delay_s=P.delay_s, period_s=dt, drag_per_m=predictor_drag_per_m)
        )
        builder.Connect(ball_state, predictor.GetInputPort("ball_state"))

    selector = builder.AddNamedSystem(
        "grasp_selector",
        GraspSelector(
            catch=scenario.catch,
            base_m=scenario.base_position_m(),
            q_ready_rad=design.q_ready_rad,
            trial_seed=trial_seed,
            throw_speed_ratio=throw_planner.speed_ratio(),
            confirmation_delay_s=DYNAMIC_CONFIRMATION_DELAY_S if scenario.simulation.fidelity == "dynamic" else 0.0,
            step_s=dt,
            retry_after_no_catch=P.mode in ("camera", "mocap"),
            # The dynamic fidelity's controller tracks the reference and can
            # overshoot it: its rescue keeps the Hermite catches' margin.
            rescue_speed_fraction_max=(
                min(scenario.catch.rescue_speed_fraction_max, scenario.catch.speed_fraction_max)
                if scenario.simulation.fidelity == "dynamic" else None
            ),
            # Under contact a tilted palm holds the ball at the finger tips.
            tilt_penalty_per_rad=CONTACT_TILT_PENALTY_PER_RAD if scenario.simulation.fidelity == "dynamic" else None,
        ),
    )
    builder.Connect(predictor.GetOutputPort("prediction"), selector.GetInputPort("prediction"))
    seeded = [selector]
    if P.mode in ("camera", "mocap"):
        seeded.append(predictor)

    planner = builder.AddNamedSystem(
        "motion_planner",
        MotionPlanner(scenario=scenario, throw_planner=throw_planner, q_ready_rad=design.q_ready_rad, trial_seed=trial_seed),
    )
    seeded.append(planner)
    if scenario.throw.state_delay_s > 0:
        # The joint state the throw is planned from, late (paper §7 (i)): a
        # C++ delay line sampling the (dynamic fidelity's discrete) plant at
        # its own step, so that the state is exactly `state_delay_s` old
        # (sampled at the 1 ms control step it would be half a plant step older).
        h = scenario.simulation.plant_time_step_s
        late = builder.AddNamedSystem(
            "iiwa_state_delay",
            DiscreteTimeDelay(h, round(scenario.throw.state_delay_s / h), 2 * kinematics.NUM_JOINTS),
        )
        builder.Connect(plant.get_state_output_port(station.iiwa), late.get_input_port())
        builder.Connect(late.get_output_port(), planner.GetInputPort("iiwa_state_delayed"))
    builder.Connect(predictor.GetOutputPort("prediction"), planner.GetInputPort("prediction"))
    builder.Connect(selector.GetOutputPort("catch_plan"), planner.GetInputPort("catch_plan"))
    builder.Connect(plant.get_state_output_port(station.iiwa), planner.GetInputPort("iiwa_state"))
    # The fingers' measured joint state: what the hand senses (the dynamic grasp confirmation).
    builder.Connect(plant.get_state_output_port(station.wsg), planner.GetInputPort("wsg_state"))
    if P.mode in ("camera", "mocap"):
        builder.Connect(planner.GetOutputPort("fsm"), predictor.GetInputPort("fsm"))
    if scenario.simulation.fidelity == "dynamic":
        # Where the finger pads feel the held ball: the release trim's input.
        tactile = builder.AddNamedSystem(
            "finger_tactile_sensor",
            FingerTactileSensor(
                ball_body_index=tuple(b.index() for b in station.ball_bodies),
                finger_body_indices=[plant.GetBodyByName(name, station.wsg).index() for name in models.WSG_FINGER_LINKS],
                base_m=scenario.base_position_m(),
                noise_std_m=scenario.gripper.tactile_noise_std_m,
                step_s=dt,
                seed=(scenario.random_seed, trial_seed),
            ),
        )
        builder.Connect(plant.get_contact_results_output_port(), tactile.GetInputPort("contact_results"))
        builder.Connect(plant.get_state_output_port(station.iiwa), tactile.GetInputPort("iiwa_state"))
        builder.Connect(tactile.GetOutputPort("ball_in_hand"), planner.GetInputPort("ball_in_hand"))
        seeded.append(tactile)

    # The planner's reference in one Python evaluation, split in C++.
    reference = builder.AddNamedSystem("reference_split", Demultiplexer(list(REFERENCE_SIZES)))
    builder.Connect(planner.GetOutputPort("reference"), reference.get_input_port())
    desired_state, desired_acceleration, desired_width = (reference.get_output_port(i) for i in range(3))

    c = scenario.controller
    n = kinematics.NUM_JOINTS
    controller = builder.AddNamedSystem(
        "inverse_dynamics_controller",
        InverseDynamicsController(
            make_control_plant(scenario), np.full(n, c.kp), np.full(n, c.ki), np.full(n, c.kd), True
        ),
    )
    builder.Connect(plant.get_state_output_port(station.iiwa), controller.get_input_port_estimated_state())
    builder.Connect(desired_state, controller.get_input_port_desired_state())
    builder.Connect(desired_acceleration, controller.get_input_port_desired_acceleration())
    torque_command = controller.get_output_port_control()
    if scenario.simulation.fidelity == "dynamic":
        # From t_c to release the arm carries the ball: a second controller
        # whose model holds it (systems/payload_switch.py says why).
        holding = builder.AddNamedSystem(
            "inverse_dynamics_controller_holding",
            InverseDynamicsController(
                make_control_plant(scenario, holding_ball=True), np.full(n, c.kp), np.full(n, c.ki), np.full(n, c.kd),
                True,
            ),
        )
        builder.Connect(plant.get_state_output_port(station.iiwa), holding.get_input_port_estimated_state())
        builder.Connect(desired_state, holding.get_input_port_desired_state())
        builder.Connect(desired_acceleration, holding.get_input_port_desired_acceleration())
        switch = builder.AddNamedSystem("payload_switch", PayloadSwitch(n))
        builder.Connect(controller.get_output_port_control(), switch.GetInputPort("free"))
        builder.Connect(holding.get_output_port_control(), switch.GetInputPort("holding"))
        builder.Connect(planner.GetOutputPort("fsm"), switch.GetInputPort("fsm"))
        torque_command = switch.GetOutputPort("torque")
    torque_log = None
    if scenario.simulation.fidelity == "dynamic":
        torque_log = LogVectorOutput(torque_command, builder)  # per step, in C++
        torque_log.set_name("torque_command_log")
    torque_limit = builder.AddNamedSystem("torque_limit", Saturation(-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM))
    builder.Connect(torque_command, torque_limit.get_input_port())
    builder.Connect(torque_limit.get_output_port(), plant.get_actuation_input_port(station.iiwa))

    gripper = builder.AddNamedSystem(
        "gripper_controller", GripperController(force_limit_n=scenario.gripper.grip_force_n, **finger_gains(scenario))
    )
    builder.Connect(desired_width, gripper.GetInputPort("desired_width"))
    builder.Connect(plant.get_state_output_port(station.wsg), gripper.GetInputPort("wsg_state"))
    builder.Connect(gripper.GetOutputPort("wsg_force"), plant.get_actuation_input_port(station.wsg))

    if meshcat is not None:
        add_live_view(builder, station, meshcat)
    diagram = builder.Build()
    diagram.set_name("catch_to_throw")
    return CatchThrowDiagram(
        diagram, station, predictor, selector, planner, controller, camera, torque_command, torque_log, tuple(seeded),
        ball_slot,
    )
