"""One seeded catch-to-throw trial: build the diagram, simulate, record.

The diagram is built once per process and scenario and run for trial after
trial: its context is reset to the defaults and made the trial's
(`CatchThrowDiagram.start_trial`), which gives the records and traces a
diagram built for the trial gives (`scripts/dev/compare_records.py`), without
the build and, with the camera, part of a new renderer's slower first
frame (docs/performance.md).

`run_trial(scenario, seed)` returns a `TrialResult` with the SPEC §5 record
(a `catchthrow.records.TrialRecord`, and its JSON object) and the trace (numpy arrays at
the simulation rate). The record is laid out in sim/record.py; here is what
needs Drake to measure: the simulation itself, γ and the torque audit on the
control plant, and the perception systems' state.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass

import numpy as np
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from catchthrow.config import Scenario, dump_scenario, scenario_from_yaml
from catchthrow.config.launcher import Launch, draw_launch
from catchthrow.flight import ballistics
from catchthrow.flight.aerodynamics import BallAerodynamics, position_with_aerodynamics
from catchthrow.planning.design import load_design
from catchthrow.planning.fsm import FsmState
from catchthrow.planning.throw import ThrowPlan
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.planning.throw_planner import ThrowPlanner
from catchthrow.records import PerceptionRecord, TrialRecord
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.robot.limits import TORQUE_LIMIT_NM
from catchthrow.sim.diagram import CatchThrowDiagram, build_diagram
from catchthrow.sim.monitor import SimulationMonitor
from catchthrow.sim.record import simulated_record
from catchthrow.sim.trace import sample_index

__all__ = ["TrialResult", "monitored_record", "perception_metrics", "run_trial", "throw_dynamics"]


@dataclass
class TrialResult:
    """One trial: its typed record and its trace (numpy arrays at the simulation rate)."""

    trial: TrialRecord
    trace: dict

    @functools.cached_property
    def record(self) -> dict:
        """The record as its JSON object (what `trials.jsonl` and `record.json` hold)."""
        return self.trial.to_json_dict()


@functools.lru_cache(maxsize=8)
def _control_plant_for(scenario_yaml: str):
    plant = make_control_plant(scenario_from_yaml(scenario_yaml), holding_ball=True)
    return plant, plant.CreateDefaultContext()


# This process's designs, diagrams and simulators, by scenario (its YAML),
# the most recently used last; a few, since each holds a renderer with the camera.
_BUILT: dict[str, tuple[ThrowDesign, CatchThrowDiagram, Simulator]] = {}
_BUILT_MAX = 2


def _simulator_for(
    scenario: Scenario, seed: int, meshcat, throw_planner
) -> tuple[ThrowDesign, CatchThrowDiagram, Simulator]:
    """The design, diagram and simulator for trial `seed`: this process's
    for the scenario, its context reset to the defaults (time 0) and set to
    the seed; loaded and built first if there is none. With `meshcat` or a
    throw planner of the caller's, built for the trial."""
    if meshcat is not None or throw_planner is not None:
        design = load_design(scenario)
        handles = build_diagram(scenario, design, seed, meshcat=meshcat, throw_planner=throw_planner)
        return design, handles, Simulator(handles.diagram)
    key = dump_scenario(scenario)
    built = _BUILT.pop(key, None)
    if built is None:
        design = load_design(scenario)
        handles = build_diagram(scenario, design, seed)
        built = (design, handles, Simulator(handles.diagram))
    _BUILT[key] = built
    while len(_BUILT) > _BUILT_MAX:
        _BUILT.pop(next(iter(_BUILT)))
    _, handles, simulator = built
    root = simulator.get_mutable_context()
    handles.reset_to_defaults(root)
    root.SetTime(0.0)
    handles.start_trial(root, seed)
    return built


def run_trial(
    scenario: Scenario, seed: int, *, meshcat=None, launch: Launch | None = None,
    throw_planner: ThrowPlanner | None = None,
) -> TrialResult:
    """One trial. With `meshcat` (a pydrake Meshcat) it is drawn there live,
    contact forces included, at no faster than real time. `launch`: this
    launch instead of the seed's draw from the scenario's launcher (a
    coverage cell); the seed still drives every other random number.
    `throw_planner`: the throw at t_c from this planner instead of the
    scenario's (planning/throw_planner.py)."""
    wall_start = time.perf_counter()
    launch = draw_launch(scenario, seed) if launch is None else launch
    design, handles, simulator = _simulator_for(scenario, seed, meshcat, throw_planner)
    station = handles.station
    plant = station.plant

    simulator.set_target_realtime_rate(0.0 if meshcat is None else 1.0)
    root = simulator.get_mutable_context()
    ctx = plant.GetMyMutableContextFromRoot(root)
    plant.SetPositions(ctx, station.iiwa, design.q_ready_rad)
    plant.SetVelocities(ctx, station.iiwa, np.zeros(7))
    g = scenario.gripper
    half = (g.preclose_width_m if scenario.simulation.fidelity == "dynamic" else g.open_width_m) / 2
    plant.SetPositions(ctx, station.wsg, [half, half])
    station.launch_ball(ctx, launch, scenario.flight.spin_radps)

    # RK2 integrates the free ball exactly (constant acceleration), so the
    # simulated flight IS eq. (11); with flight.drag or magnus it is second
    # order (its landing within a micrometre of DOP853's, tested); the arm
    # under inverse dynamics control is smooth at 1 ms.
    ResetIntegratorFromFlags(simulator, "runge_kutta2", scenario.simulation.time_step_s)
    monitor = SimulationMonitor(simulator, handles, scenario)
    simulator.set_monitor(monitor)
    error = None
    try:
        simulator.Initialize()
        simulator.AdvanceTo(scenario.simulation.max_time_s)
    except Exception as e:  # recorded, never raised past the trial
        error = f"{type(e).__name__}: {e}"
        _BUILT.pop(dump_scenario(scenario), None)  # the next trial builds its own
    fsm = handles.planner.fsm(handles.planner.GetMyContextFromRoot(root))
    record, trace = monitored_record(scenario, seed, launch, fsm, monitor, handles, root, error=error)
    record = dataclasses.replace(record, wall_time_s=time.perf_counter() - wall_start)
    return TrialResult(trial=record, trace=trace)


def monitored_record(
    scenario: Scenario, seed: int, launch: Launch, fsm: FsmState, monitor: SimulationMonitor, handles, root_context,
    *, error: str | None, perception: PerceptionRecord | None = None, arm_window_s: tuple[float, float] | None = None,
) -> tuple[TrialRecord, dict]:
    """(the record, the trace) of a trial `monitor` watched to its end, with
    the planner's final `fsm`: γ and the torque audit on the control plant,
    and what perception saw (`perception_metrics`, unless given). The
    in-process trial's, the hardware station's and a stream's ball's.
    `arm_window_s` (a stream's ball, on the monitor's clock): the arm's
    metrics (speeds, accelerations, γ, the torque audit) from the trace
    within it alone, the time the controller was on this ball; the trace
    returned is the whole of the ball's."""
    trace = monitor.trace()
    trace["base_height_m"] = np.array(scenario.robot.base_height_m)
    arm_trace = trace
    if arm_window_s is not None:
        monitor.arm_window_s = arm_window_s
        t = trace["t_s"]
        rows = (t >= arm_window_s[0] - 1e-9) & (t <= arm_window_s[1] + 1e-9)
        arm_trace = {k: (v[rows] if np.ndim(v) and len(v) == len(t) else v) for k, v in trace.items()}
    outcome = monitor.outcome()
    t_r_s = None if outcome.release is None else outcome.release.t_s
    gamma, max_torque_ratio = (None, None) if fsm.throw is None else throw_dynamics(scenario, fsm.throw, arm_trace, t_r_s)
    record = simulated_record(
        scenario, seed, launch, fsm, outcome, arm_trace,
        error=error, gamma=gamma, max_torque_ratio=max_torque_ratio,
        perception=perception if perception is not None else perception_metrics(scenario, handles, root_context, fsm, launch),
    )
    return record, trace


def perception_metrics(
    scenario: Scenario, handles, root_context, fsm: FsmState, launch: Launch, *, t_launch_s: float = 0.0
) -> PerceptionRecord:
    """What perception saw and when, and how far off the intercept it gave was.

    `intercept_prediction_error_m`: the intercept point of the catch plan in
    force at t_c against the true ball position at the planned intercept time
    (eq. 11 from the launch, at `t_launch_s` in the simulator's clock: the
    ball flies free until it is caught).
    """
    out = {"t_usable_prediction_s": fsm.t_detect_s}
    plan = fsm.catch_plan
    if plan is not None:
        out["catch_approach_tilt_deg"] = float(plan.approach_tilt_deg)
        out["catch_motion"] = plan.motion
        air = BallAerodynamics.of_scenario(scenario)
        if air.active:  # the air's flight, integrated independently of the simulator
            true_p = position_with_aerodynamics(
                air, launch.position_m, launch.velocity_mps, scenario.flight.spin_radps, plan.t_intercept_s - t_launch_s
            )
        else:
            true_p = ballistics.position_at(launch.position_m, launch.velocity_mps, plan.t_intercept_s - t_launch_s)
        out["intercept_prediction_error_m"] = float(np.linalg.norm(np.asarray(plan.p_intercept_m) - true_p))
    predictor = handles.predictor
    if predictor is None:  # the hardware station's trial: the controller's tracker is in another process
        pass
    elif scenario.perception.mode == "camera":
        ts = predictor.tracker_state(predictor.GetMyContextFromRoot(root_context))
        out.update(
            frames_seen=ts.frames_seen,
            frames_detected=ts.frames_detected,
            t_first_detection_s=ts.t_first_detection_s,
            t_usable_prediction_s=ts.t_first_prediction_s,
            frame_wall_ms_p50=float(np.median(ts.frame_wall_s) * 1e3) if ts.frame_wall_s else None,
        )
    elif scenario.perception.mode == "mocap":
        ts = predictor.tracker_state(predictor.GetMyContextFromRoot(root_context))
        out.update(
            frames_seen=ts.frames_seen,
            frames_detected=ts.frames_seen,
            t_first_detection_s=ts.t_first_detection_s,
            t_usable_prediction_s=ts.t_first_prediction_s,
        )
    return PerceptionRecord(**out)


def throw_dynamics(scenario: Scenario, throw: ThrowPlan, trace: dict, t_r_s: float | None) -> tuple[float | None, float]:
    """(γ, max torque ratio): γ from the simulated joints (the trace), the
    torque audit of the planned throw, both on the control plant (holding the ball).

    γ = <q̇_s, q̇_r>_M / <q̇_r, q̇_r>_M with M = M(q_r) (SPEC §5): q̇_s the
    traced joint velocity where the throw segment starts (t_c for uct; after
    the sequential planner's rest), q̇_r and q_r the traced ones at the
    release (`t_r_s`, as the monitor measured it); None without a release."""
    traj = throw.trajectory
    plant, ctx = _control_plant_for(dump_scenario(scenario))
    gamma = None
    i_s, i_r = sample_index(trace["t_s"], throw.t_start_s), sample_index(trace["t_s"], t_r_s)
    if i_s is not None and i_r is not None:
        q, qd = trace["q_rad"], trace["qd_radps"]
        plant.SetPositions(ctx, q[i_r])
        M = plant.CalcMassMatrix(ctx)
        qd_s, qd_r = qd[i_s], qd[i_r]
        gamma = float(qd_s @ M @ qd_r / (qd_r @ M @ qd_r))
    # Torque audit of the planned throw: τ = M q̈ + C q̇ + g over the segment.
    ts = np.linspace(traj.start_time_s, traj.end_time_s, 121)
    Q, QD, QDD = traj.position(ts), traj.velocity(ts), traj.acceleration(ts)
    peak = 0.0
    forces = MultibodyForces(plant)
    for qi, qdi, qddi in zip(Q, QD, QDD, strict=True):
        plant.SetPositions(ctx, qi)
        plant.SetVelocities(ctx, qdi)
        plant.CalcForceElementsContribution(ctx, forces)
        tau = plant.CalcInverseDynamics(ctx, qddi, forces)
        peak = max(peak, float(np.max(np.abs(tau) / TORQUE_LIMIT_NM)))
    return gamma, peak
