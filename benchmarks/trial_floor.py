"""The floor under a trial: the same physics and renders in Drake alone.

Usage:
    python benchmarks/trial_floor.py [--seeds 300 301 302 303] [--scenario_name default]
                                     [--cases dynamic_camera dynamic_ground_truth kinematic_camera kinematic_ground_truth]

For each case (fidelity × perception) it runs the trials as one trial worker
does (`sim.trial.run_trial`, the diagram built once and reused; one warm-up
trial first), and then, for each recorded trial, its floor: Drake alone
doing the work the trial cannot avoid, in the same process.

The floor's diagram has the trial's station (the same MultibodyPlant, step,
contact model and scene graph, `systems.station.add_station`) and, with the
camera, the same camera scene, RgbdSensor and point-cloud conversion
(`systems.camera`). The arm is driven by Drake's C++ systems replaying the
recorded motion: a `TrajectorySource` of the traced joint state (a cubic
Hermite through the traced q and q̇, with its derivative as the desired
acceleration) into the trial's inverse dynamics controller (dynamic: both
of them, and a `PortSwitch` that hands the arm the one holding the ball
from t_c to release, its selector fixed between two `AdvanceTo`s), the
same `Saturation` at the rated torque; the fingers by the trial's C++
gripper PD towards the traced opening. The camera's point cloud is
evaluated at the trial's frame times (the first `frames_seen` frames, on the
step after each exposure, as the tracker reads them). No Python runs inside
a step; the floor ends at the trace's last time.

Prints one line per case: `CASE: trial X s, floor Y s, ratio Z` (medians
over the seeds), then the simulated time and each seed's pair.
"""

from __future__ import annotations

import argparse
import dataclasses as dc
import math
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import DiagramBuilder, InputPortIndex
from pydrake.systems.primitives import Demultiplexer, PortSwitch, Saturation, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from catchthrow.config import load_scenario
from catchthrow.config.launcher import draw_launch
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.robot.limits import TORQUE_LIMIT_NM
from catchthrow.sim.diagram import finger_gains
from catchthrow.sim.trial import run_trial
from catchthrow.systems.camera import add_camera
from catchthrow.systems.camera_scene import add_camera_scene
from catchthrow.systems.gripper_controller import GripperController
from catchthrow.systems.station import add_station

CASES = {
    "dynamic_camera": ("dynamic", "camera"),
    "dynamic_ground_truth": ("dynamic", "ground_truth"),
    "kinematic_camera": ("kinematic", "camera"),
    "kinematic_ground_truth": ("kinematic", "ground_truth"),
}
N = 7


def case_scenario(name: str, fidelity: str, perception: str):
    text = f"simulation: {{fidelity: {fidelity}}}\nperception: {{mode: {perception}}}"
    return load_scenario(scenario_name=name, scenario_text=text)


@dc.dataclass
class Floor:
    """The floor diagram for one scenario, rebuilt sources per trial."""

    scenario: object

    def run(self, record, trace: dict) -> float:
        """Wall time of one trial's floor (build excluded)."""
        s = self.scenario
        dynamic = s.simulation.fidelity == "dynamic"
        t, q, qd = trace["t_s"], trace["q_rad"], trace["qd_radps"]
        keep = np.concatenate(([True], np.diff(t) > 1e-9))
        t, q, qd = t[keep], q[keep], qd[keep]
        width = trace["wsg_width_m"][keep]
        motion = PiecewisePolynomial.CubicHermite(t, q.T, qd.T)

        builder = DiagramBuilder()
        station = add_station(builder, s)
        plant = station.plant
        source = builder.AddSystem(TrajectorySource(motion, output_derivative_order=2))
        split = builder.AddSystem(Demultiplexer([2 * N, N]))
        builder.Connect(source.get_output_port(), split.get_input_port())
        c = s.controller
        gains = (np.full(N, c.kp), np.full(N, c.ki), np.full(N, c.kd))

        def controller(holding: bool):
            idc = builder.AddSystem(InverseDynamicsController(make_control_plant(s, holding_ball=holding), *gains, True))
            builder.Connect(plant.get_state_output_port(station.iiwa), idc.get_input_port_estimated_state())
            builder.Connect(split.get_output_port(0), idc.get_input_port_desired_state())
            builder.Connect(split.get_output_port(1), idc.get_input_port_desired_acceleration())
            return idc.get_output_port_control()

        torque = controller(False)
        switch = None
        if dynamic:
            switch = builder.AddSystem(PortSwitch(N))
            builder.Connect(torque, switch.DeclareInputPort("free"))
            builder.Connect(controller(True), switch.DeclareInputPort("holding"))
            torque = switch.get_output_port()
        limit = builder.AddSystem(Saturation(-TORQUE_LIMIT_NM, TORQUE_LIMIT_NM))
        builder.Connect(torque, limit.get_input_port())
        builder.Connect(limit.get_output_port(), plant.get_actuation_input_port(station.iiwa))

        fingers = builder.AddSystem(
            TrajectorySource(PiecewisePolynomial.FirstOrderHold(t, width[None, :]))
        )
        gripper = builder.AddSystem(GripperController(force_limit_n=s.gripper.grip_force_n, **finger_gains(s)))
        builder.Connect(fingers.get_output_port(), gripper.GetInputPort("desired_width"))
        builder.Connect(plant.get_state_output_port(station.wsg), gripper.GetInputPort("wsg_state"))
        builder.Connect(gripper.GetOutputPort("wsg_force"), plant.get_actuation_input_port(station.wsg))
        camera = None
        if s.perception.mode == "camera":
            camera = add_camera(builder, add_camera_scene(builder, station), s.perception)
        diagram = builder.Build()
        simulator = Simulator(diagram)
        root = simulator.get_mutable_context()
        ctx = plant.GetMyMutableContextFromRoot(root)
        plant.SetPositions(ctx, station.iiwa, q[0])
        plant.SetVelocities(ctx, station.iiwa, qd[0])
        plant.SetPositions(ctx, station.wsg, [width[0] / 2, width[0] / 2])
        launch = draw_launch(s, record.seed)
        plant.SetFreeBodyPose(ctx, station.ball_body, RigidTransform(launch.position_m))
        plant.SetFreeBodySpatialVelocity(
            ctx, station.ball_body, SpatialVelocity(np.array(s.flight.spin_radps, float), launch.velocity_mps)
        )
        dt = s.simulation.time_step_s
        ResetIntegratorFromFlags(simulator, "runge_kutta2", dt)
        frames = []
        if camera is not None:
            n = int(record.perception_metrics.frames_seen or 0)
            period = 1.0 / s.perception.frame_rate_hz
            frames = [math.ceil(round(k * period / dt, 9)) * dt for k in range(n)]
        cloud = None if camera is None else camera.to_point_cloud.point_cloud_output_port()
        cloud_ctx = None if camera is None else camera.to_point_cloud.GetMyContextFromRoot(root)

        # The stops: each frame's render, and (dynamic) the payload switch's
        # input fixed to the holding model from t_c to release.
        stops = [(t_frame, "frame") for t_frame in frames]
        if switch is not None:
            switch_ctx = switch.GetMyMutableContextFromRoot(root)
            select = switch.get_port_selector_input_port()
            select.FixValue(switch_ctx, InputPortIndex(1))
            if record.t_c_s is not None:
                stops.append((record.t_c_s, 2))
                if record.t_r_s is not None:
                    stops.append((record.t_r_s, 1))
        stops.sort(key=lambda stop: stop[0])

        start = time.perf_counter()
        simulator.Initialize()
        for t_stop, what in stops:
            if t_stop > root.get_time():
                simulator.AdvanceTo(t_stop)
            if what == "frame":
                cloud.Eval(cloud_ctx)
            else:
                select.FixValue(switch_ctx, InputPortIndex(what))
        simulator.AdvanceTo(float(t[-1]))
        return time.perf_counter() - start


def measure(case: str, scenario_name: str, seeds: list[int]):
    fidelity, perception = CASES[case]
    scenario = case_scenario(scenario_name, fidelity, perception)
    run_trial(scenario, seeds[0] - 1)  # warm-up: the design, the diagram, the renderer
    floor = Floor(scenario)
    trial_s, floor_s, sim_s = [], [], []
    for seed in seeds:
        start = time.perf_counter()
        result = run_trial(scenario, seed)
        trial_s.append(time.perf_counter() - start)
        record = result.trial
        if seed == seeds[0]:
            floor.run(record, result.trace)  # warm-up: the floor's renderer's first frames
        floor_s.append(floor.run(record, result.trace))
        sim_s.append(float(result.trace["t_s"][-1]))
    return np.array(trial_s), np.array(floor_s), np.array(sim_s)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, nargs="+", default=[300, 301, 302, 303])
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    args = ap.parse_args(argv)
    rows = []
    for case in args.cases:
        trial_s, floor_s, sim_s = measure(case, args.scenario_name, args.seeds)
        rows.append((case, trial_s, floor_s, sim_s))
        trial, floor = float(np.median(trial_s)), float(np.median(floor_s))
        print(f"{case}: trial {trial:.2f} s, floor {floor:.2f} s, ratio {trial / floor:.2f}", flush=True)
    print()
    for case, trial_s, floor_s, sim_s in rows:
        pairs = ", ".join(f"{seed}: {a:.2f}/{b:.2f}" for seed, a, b in zip(args.seeds, trial_s, floor_s, strict=True))
        print(f"  {case}: simulated {np.median(sim_s):.2f} s (median); trial/floor per seed {pairs}")


if __name__ == "__main__":
    main()
