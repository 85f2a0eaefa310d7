"""`catchthrow station`: the simulated hardware behind the real drivers' LCM
interface, and the trials it runs.

The diagram: the dynamic fidelity's plant (sim/diagram.py's station: SAP
point contact at 0.5 ms), and in front of it what the lab's hardware is:
- the iiwa: IIWA_COMMAND → the driver's 5 ms command latch
  (hardware/iiwa_command_latch.py) → Drake's `SimIiwaDriver` in position-
  and-torque mode (its own inverse dynamics PD, with the scenario's
  `controller.kp` as the in-process trial's and Drake's critical damping;
  the commanded torque added; its torque limiter) → the plant; the
  driver's outputs → `IiwaStatusSender` → IIWA_STATUS every 5 ms;
- the WSG 50: SCHUNK_WSG_COMMAND → the 20 Hz driver loop
  (hardware/wsg_driver.py) → the finger PD (systems/gripper_controller.py)
  → the plant; SCHUNK_WSG_STATUS at each loop tick;
- the ball: the launcher (the launch of the trial's seed, written into the
  plant at launch as the in-process trial does at t = 0) and the
  motion-capture stream (hardware/mocap_stream.py).

`HardwareStation.run(seeds, run_dir)` runs one launch per seed. Before each
it waits until the controller says it is ready and the arm is at rest at
the ready posture; then it launches and simulates until the ball lands,
the controller's FSM fails, the controller's commands stop (the driver
holds position; `controller_lost`) or `simulation.max_time_s`. The trial is
measured as an in-process one is (sim/monitor.py, on the controller's FSM
as it arrives on CATCHTHROW_FSM) and written to an ordinary run directory,
with what the real robot would have done beside it in `hil.jsonl`.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np
from drake import lcmt_iiwa_command, lcmt_iiwa_status, lcmt_schunk_wsg_command, lcmt_scope
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import IiwaDriver, IiwaStatusSender, SimIiwaDriver
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.lcm import LcmInterfaceSystem, LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import Demultiplexer, Gain, LogVectorOutput

from catchthrow.config import Scenario
from catchthrow.config.launcher import draw_launch
from catchthrow.hardware import bus
from catchthrow.hardware.iiwa_command_latch import IiwaCommandLatch
from catchthrow.hardware.mocap_stream import MocapStream
from catchthrow.hardware.wsg_driver import WsgDriver
from catchthrow.planning.design import load_design
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.fsm import FsmState
from catchthrow.records import FailureRecord
from catchthrow.reporting.hardware import HIL_FILE, HIL_SUMMARY_FILE  # noqa: E402  (what the report reads)
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.runner.jsonl import record_line
from catchthrow.runner.rundir import RunDir, atomic_write
from catchthrow.sim.diagram import finger_gains
from catchthrow.sim.monitor import SimulationMonitor
from catchthrow.sim.trial import monitored_record
from catchthrow.systems.gripper_controller import GripperController
from catchthrow.systems.station import add_station

# Where the ball waits between trials: on the floor behind the robot.
PARKED_BALL_M = np.array([-1.0, 1.5, 0.0])
# The arm is at the ready posture when within these of it.
READY_POSITION_TOL_RAD = 2e-3
READY_SPEED_TOL_RADPS = 1e-2
# How long the trial goes on after the commands stopped (the held position, recorded).
HOLD_AFTER_LOSS_S = 0.3


class StationError(RuntimeError):
    """The station cannot go on (one line)."""


@dataclass
class StationSettings:
    lcm_url: str = bus.DEFAULT_URL
    realtime_rate: float = 1.0  # 0: as fast as the machine goes
    iiwa_period_s: float = bus.IIWA_PERIOD_S
    wsg_period_s: float = bus.WSG_PERIOD_S
    command_timeout_s: float = 0.05  # ten driver periods without a new command: hold position
    ready_timeout_s: float = 30.0  # wall time to wait for the controller before a launch
    idle_step_s: float = 0.02  # simulated time between checks while waiting


@dataclass
class StationHandles:
    """What the simulation monitor reads (sim/monitor.py)."""

    diagram: object
    station: object
    torque_log: object  # the driver's commanded torque at every step's end (the monitor's torque audit)
    planner: object = None
    predictor: object = None


@dataclass
class _ControllerView:
    """What the station last heard from the controller."""

    fsm: FsmState = field(default_factory=FsmState)
    fsm_seed: int | None = None
    status: tuple = ()
    status_wall_s: float | None = None
    stats: dict = field(default_factory=dict)


class HardwareStation:
    def __init__(self, scenario: Scenario, settings: StationSettings | None = None):
        if scenario.simulation.fidelity != "dynamic":
            raise StationError("simulation.fidelity: the station simulates the hardware (allowed: dynamic)")
        if scenario.perception.mode != "mocap":
            raise StationError("perception.mode: the station streams motion capture (allowed: mocap)")
        self.scenario = scenario
        self.settings = settings or StationSettings()
        self.design = load_design(scenario)
        self.lcm = DrakeLcm(bus.check_local(self.settings.lcm_url))
        self._view = _ControllerView()
        self._build()
        self.lcm.Subscribe(bus.FSM, self._on_fsm)
        self.lcm.Subscribe(bus.CONTROLLER, self._on_controller)
        self.lcm.Subscribe(bus.CONTROLLER + "_STATS", self._on_stats)

    # --- the diagram ----------------------------------------------------------
    def _build(self) -> None:
        s, cfg = self.scenario, self.settings
        builder = DiagramBuilder()
        station = add_station(builder, s)
        plant = station.plant
        builder.AddSystem(LcmInterfaceSystem(self.lcm))
        self._controller_plant = make_control_plant(s)  # outlives the driver, which keeps a reference

        command = builder.AddNamedSystem(
            "iiwa_command_subscriber", LcmSubscriberSystem.Make(bus.IIWA_COMMAND, lcmt_iiwa_command, self.lcm)
        )
        lower, upper = plant.GetPositionLowerLimits()[:7], plant.GetPositionUpperLimits()[:7]
        self.latch = builder.AddNamedSystem(
            "iiwa_command_latch",
            IiwaCommandLatch(period_s=cfg.iiwa_period_s, timeout_s=cfg.command_timeout_s, lower_rad=lower, upper_rad=upper),
        )
        builder.Connect(command.get_output_port(), self.latch.GetInputPort("command"))
        state = builder.AddNamedSystem("iiwa_state_split", Demultiplexer([7, 7]))
        builder.Connect(plant.get_state_output_port(station.iiwa), state.get_input_port())
        builder.Connect(state.get_output_port(0), self.latch.GetInputPort("position_measured"))
        self.driver = builder.AddNamedSystem(
            "iiwa_driver",
            SimIiwaDriver(
                IiwaDriver(control_mode="position_and_torque", lcm_status_period=cfg.iiwa_period_s,
                           desired_kp_gains=np.full(7, s.controller.kp)),
                self._controller_plant,
            ),
        )
        builder.Connect(plant.get_state_output_port(station.iiwa), self.driver.GetInputPort("state"))
        builder.Connect(
            plant.get_generalized_contact_forces_output_port(station.iiwa),
            self.driver.GetInputPort("generalized_contact_forces"),
        )
        builder.Connect(self.latch.GetOutputPort("position"), self.driver.GetInputPort("position"))
        builder.Connect(self.latch.GetOutputPort("torque"), self.driver.GetInputPort("torque"))
        builder.Connect(self.driver.GetOutputPort("actuation"), plant.get_actuation_input_port(station.iiwa))
        sender = builder.AddNamedSystem("iiwa_status_sender", IiwaStatusSender(7))
        for name in ("position_commanded", "position_measured", "velocity_estimated", "torque_commanded",
                     "torque_measured", "torque_external"):
            builder.Connect(self.driver.GetOutputPort(name), sender.GetInputPort(name))
        publisher = builder.AddNamedSystem(
            "iiwa_status_publisher",
            LcmPublisherSystem.Make(bus.IIWA_STATUS, lcmt_iiwa_status, self.lcm, publish_period=cfg.iiwa_period_s,
                                    use_cpp_serializer=True),
        )
        builder.Connect(sender.get_output_port(), publisher.get_input_port())
        # The monitor audits the torque the driver commands, after its limiter:
        # a joint at its limit reads a hair above 1 (the demand beyond the
        # limit is not visible here, as on the real robot).
        audit = builder.AddNamedSystem("torque_audit", Gain(1.0 + 1e-9, 7))
        builder.Connect(self.driver.GetOutputPort("torque_commanded"), audit.get_input_port())
        torque_log = LogVectorOutput(audit.get_output_port(), builder)

        g = s.gripper
        wsg_command = builder.AddNamedSystem(
            "wsg_command_subscriber", LcmSubscriberSystem.Make(bus.WSG_COMMAND, lcmt_schunk_wsg_command, self.lcm)
        )
        self.wsg_driver = builder.AddNamedSystem(
            "wsg_driver",
            WsgDriver(lcm=self.lcm, period_s=cfg.wsg_period_s, width_rate_mps=2 * g.finger_speed_mps,
                      initial_width_m=g.preclose_width_m),
        )
        gripper = builder.AddNamedSystem(
            "gripper_controller", GripperController(force_limit_n=g.grip_force_n, **finger_gains(s))
        )
        builder.Connect(wsg_command.get_output_port(), self.wsg_driver.GetInputPort("command"))
        builder.Connect(plant.get_state_output_port(station.wsg), self.wsg_driver.GetInputPort("wsg_state"))
        builder.Connect(plant.get_state_output_port(station.wsg), gripper.GetInputPort("wsg_state"))
        builder.Connect(self.wsg_driver.GetOutputPort("desired_width"), gripper.GetInputPort("desired_width"))
        builder.Connect(gripper.GetOutputPort("wsg_force"), plant.get_actuation_input_port(station.wsg))
        builder.Connect(gripper.GetOutputPort("wsg_force"), self.wsg_driver.GetInputPort("wsg_force"))

        self.mocap = builder.AddNamedSystem(
            "mocap_stream",
            MocapStream(lcm=self.lcm, perception_cfg=s.perception, random_seed=s.random_seed,
                        step_s=s.simulation.plant_time_step_s),
        )
        builder.Connect(plant.get_state_output_port(station.ball), self.mocap.GetInputPort("ball_state"))
        diagram = builder.Build()
        diagram.set_name("hardware_station")
        self.handles = StationHandles(
            diagram=diagram, station=station, torque_log=torque_log
        )
        self.station = station
        self.simulator = Simulator(diagram)
        ResetIntegratorFromFlags(self.simulator, "runge_kutta2", s.simulation.time_step_s)
        self.simulator.set_target_realtime_rate(self.settings.realtime_rate)
        root = self.simulator.get_mutable_context()
        ctx = plant.GetMyMutableContextFromRoot(root)
        plant.SetPositions(ctx, station.iiwa, self.design.q_ready_rad)
        plant.SetVelocities(ctx, station.iiwa, np.zeros(7))
        half = g.preclose_width_m / 2
        plant.SetPositions(ctx, station.wsg, [half, half])
        self._park_ball()
        self.simulator.Initialize()

    # --- LCM --------------------------------------------------------------------
    def _on_fsm(self, data: bytes) -> None:
        seed, fsm = bus.decode_fsm(data)
        if seed == self._view.fsm_seed:
            self._view.fsm = fsm

    def _on_controller(self, data: bytes) -> None:
        msg = lcmt_scope.decode(data)
        self._view.status = tuple(msg.value)
        self._view.status_wall_s = time.monotonic()

    def _on_stats(self, data: bytes) -> None:
        stats = json.loads(data)
        self._view.stats[int(stats["seed"])] = stats

    # --- the trials -------------------------------------------------------------
    def _plant_context(self):
        return self.station.plant.GetMyMutableContextFromRoot(self.simulator.get_mutable_context())

    def _park_ball(self) -> None:
        plant, ctx = self.station.plant, self._plant_context()
        p = PARKED_BALL_M + [0.0, 0.0, self.scenario.ball.radius_m]
        plant.SetFreeBodyPose(ctx, self.station.ball_body, RigidTransform(p))
        plant.SetFreeBodySpatialVelocity(ctx, self.station.ball_body, SpatialVelocity(np.zeros(3), np.zeros(3)))

    def _arm_ready(self) -> bool:
        plant, ctx = self.station.plant, self._plant_context()
        q = plant.GetPositions(ctx, self.station.iiwa)
        v = plant.GetVelocities(ctx, self.station.iiwa)
        return bool(
            np.max(np.abs(q - self.design.q_ready_rad)) < READY_POSITION_TOL_RAD
            and np.max(np.abs(v)) < READY_SPEED_TOL_RADPS
        )

    def _controller_ready(self) -> bool:
        st = self._view.status
        return len(st) >= 3 and st[2] == 1.0

    def _advance(self, dt_s: float):
        t = self.simulator.get_context().get_time()
        return self.simulator.AdvanceTo(t + dt_s)

    def _wait_until_ready(self) -> None:
        wall0 = time.monotonic()
        while not (self._controller_ready() and self._arm_ready()):
            if time.monotonic() - wall0 > self.settings.ready_timeout_s:
                heard = "never heard from" if self._view.status_wall_s is None else "no ready signal from"
                raise StationError(f"{heard} the controller within {self.settings.ready_timeout_s:g} s")
            self._advance(self.settings.idle_step_s)

    def run(self, seeds, run: RunDir, *, progress=None) -> dict:
        """One launch per seed into `run` (created and prepared by the caller); returns the summary."""
        appender = run.appender()
        hil_lines = []
        wall0, sim0 = time.monotonic(), self.simulator.get_context().get_time()
        try:
            for seed in seeds:
                self._wait_until_ready()
                record, trace, hil = self._trial(int(seed))
                if trace is not None:
                    record["trace_path"] = run.save_trace(int(seed), trace)
                appender.append(record_line(record))
                hil_lines.append(hil)
                atomic_write(run.file(HIL_FILE), "".join(json.dumps(h) + "\n" for h in hil_lines))
                if progress is not None:
                    progress(record, hil)
                if hil["controller_lost"] and not self._controller_alive():
                    break  # nothing commands the arm any more (a controller that stalled and came back goes on)
        finally:
            appender.close()
        wall = time.monotonic() - wall0
        simulated = self.simulator.get_context().get_time() - sim0
        summary = {
            "trials": len(hil_lines),
            "realtime_rate_target": self.settings.realtime_rate,
            "realtime_rate_achieved": simulated / wall if wall > 0 else math.nan,
            "simulated_s": simulated,
            "wall_s": wall,
            "controller_lost": any(h["controller_lost"] for h in hil_lines),
        }
        atomic_write(run.file(HIL_SUMMARY_FILE), json.dumps(summary, indent=1) + "\n")
        return summary

    def _trial(self, seed: int):
        s = self.scenario
        wall0 = time.perf_counter()
        sim = self.simulator
        t_now = sim.get_context().get_time()
        t_launch = max(t_now, math.ceil(t_now * 1e3 - 1e-6) / 1e3)  # on a millisecond
        if t_launch > t_now:
            sim.AdvanceTo(t_launch)
        launch = draw_launch(s, seed)
        self.station.launch_ball(self._plant_context(), launch, s.flight.spin_radps)
        view = self._view
        view.fsm, view.fsm_seed = FsmState(), seed
        self.mocap.start(seed, t_launch)
        monitor = SimulationMonitor(sim, self.handles, s, fsm_of=lambda root: view.fsm, t0_s=t_launch)
        driver_ctx = self.driver.GetMyContextFromRoot(sim.get_context())
        tau_ext_port = self.driver.GetOutputPort("torque_external")
        peak_ext = np.zeros(7)

        def watch(root):
            nonlocal peak_ext
            status = monitor(root)
            peak_ext = np.maximum(peak_ext, np.abs(tau_ext_port.Eval(driver_ctx)))
            return status

        sim.set_monitor(watch)
        latch_ctx = self.latch.GetMyContextFromRoot(sim.get_context())
        error = None
        lost_at = None
        try:
            end = t_launch + s.simulation.max_time_s
            while sim.get_context().get_time() < end - 1e-9:
                status = sim.AdvanceTo(min(end, sim.get_context().get_time() + 0.05))
                if status.reason() == status.ReturnReason.kReachedTerminationCondition:
                    break
                latch = self.latch.latch_state(latch_ctx)
                if latch.lost and latch.t_lost_s is not None and latch.t_lost_s >= t_launch:
                    lost_at = latch.t_lost_s
                    self._advance(HOLD_AFTER_LOSS_S)  # the driver holds position: recorded
                    break
        except Exception as e:  # recorded, never raised past the trial
            error = f"{type(e).__name__}: {e}"
        sim.clear_monitor()
        t_end = sim.get_context().get_time()
        self.mocap.end(t_end)
        fsm = view.fsm
        record, trace = monitored_record(s, seed, launch, fsm, monitor, self.handles, sim.get_context(), error=error)
        t_r_s = None if record.release is None else record.release.t_r_s
        if lost_at is not None:
            record = dataclasses.replace(
                record, success=False,
                failure=FailureRecord(
                    FailureReason.CONTROLLER_LOST,
                    f"no command from the controller for {self.settings.command_timeout_s:g} s at t = "
                    f"{lost_at - t_launch:.3f} s of the trial; the driver held position",
                ),
            )
        record = dataclasses.replace(record, wall_time_s=time.perf_counter() - wall0)
        latch = self.latch.latch_state(latch_ctx)
        trips = peak_ext > bus.EXTERNAL_TORQUE_TRIP_NM
        hil = {
            "seed": seed,
            "t_launch_s": t_launch,
            "external_torque_peak_nm": [float(x) for x in peak_ext],
            "external_torque_trip_nm": [float(x) for x in bus.EXTERNAL_TORQUE_TRIP_NM],
            "would_abort": bool(trips.any()),
            "tripped_joints": [int(j) + 1 for j in np.flatnonzero(trips)],
            "controller_lost": lost_at is not None,
            "t_controller_lost_s": None if lost_at is None else float(lost_at - t_launch),
            "early_first_command": bool(latch.early_first_command),
            # The release the controller planned and the one the physics made (trial time).
            "t_release_planned_s": None if fsm.throw is None else float(fsm.throw.t_release_s),
            "t_release_s": t_r_s,
            "simulated_s": float(t_end - t_launch),
            "wall_s": float(time.perf_counter() - wall0),
        }
        self._wait_for_stats(seed)
        hil["controller"] = view.stats.get(seed)
        self._park_ball()
        return record.to_json_dict(), trace, hil

    def _controller_alive(self, within_s: float = 1.5) -> bool:
        """Whether the controller's heartbeat is still coming (waiting up to `within_s` of wall time)."""
        wall0 = time.monotonic()
        while time.monotonic() - wall0 < within_s:
            if self._view.status_wall_s is not None and time.monotonic() - self._view.status_wall_s < 0.5:
                return True
            self._advance(self.settings.idle_step_s)
        return False

    def _wait_for_stats(self, seed: int) -> None:
        """Let the controller report the trial's compute (it does once it hears the trial ended)."""
        wall0 = time.monotonic()
        while seed not in self._view.stats and time.monotonic() - wall0 < 2.0:
            if self._view.status_wall_s is None or time.monotonic() - self._view.status_wall_s > 1.0:
                return  # no controller to report
            self._advance(self.settings.idle_step_s)
