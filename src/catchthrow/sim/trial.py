"""One seeded catch-to-throw trial: build the diagram, simulate, record.

`run_trial(scenario, seed)` returns a `TrialResult` with the SPEC §5 record
(a JSON-able dict) and the trace (numpy arrays at the simulation rate).
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.tree import MultibodyForces
from pydrake.systems.analysis import ResetIntegratorFromFlags, Simulator

from catchthrow.config import Scenario, dump_scenario, scenario_from_yaml
from catchthrow.config.launcher import draw_launch
from catchthrow.planning import ballistics
from catchthrow.planning.design import load_design
from catchthrow.planning.fsm import Mode
from catchthrow.robot import kinematics
from catchthrow.robot.control_plant import make_control_plant
from catchthrow.robot.limits import TORQUE_LIMIT_NM, VELOCITY_LIMIT_RADPS
from catchthrow.sim.diagram import build_diagram
from catchthrow.sim.monitor import SimulationMonitor


@dataclass
class TrialResult:
    record: dict
    trace: dict


@functools.lru_cache(maxsize=8)
def _control_plant_for(scenario_yaml: str):
    plant = make_control_plant(scenario_from_yaml(scenario_yaml), holding_ball=True)
    return plant, plant.CreateDefaultContext()


def _tolist(x):
    return None if x is None else np.asarray(x, dtype=float).tolist()


def run_trial(scenario: Scenario, seed: int) -> TrialResult:
    wall_start = time.perf_counter()
    design = load_design(scenario)
    launch = draw_launch(scenario, seed)
    handles = build_diagram(scenario, design, seed)
    diagram, station = handles.diagram, handles.station
    plant = station.plant

    simulator = Simulator(diagram)
    simulator.set_target_realtime_rate(0.0)
    root = simulator.get_mutable_context()
    ctx = plant.GetMyMutableContextFromRoot(root)
    plant.SetPositions(ctx, station.iiwa, design.q_ready_rad)
    plant.SetVelocities(ctx, station.iiwa, np.zeros(7))
    half = scenario.gripper.open_width_m / 2
    plant.SetPositions(ctx, station.wsg, [half, half])
    plant.SetFreeBodyPose(ctx, station.ball_body, RigidTransform(launch.position_m))
    plant.SetFreeBodySpatialVelocity(ctx, station.ball_body, SpatialVelocity(np.zeros(3), launch.velocity_mps))

    # RK2 integrates the free ball exactly (constant acceleration), so the
    # simulated flight IS eq. (11); the arm under inverse dynamics control is
    # smooth at 1 ms.
    ResetIntegratorFromFlags(simulator, "runge_kutta2", scenario.simulation.time_step_s)
    monitor = SimulationMonitor(simulator, handles, scenario)
    simulator.set_monitor(monitor)
    error = None
    try:
        simulator.Initialize()
        simulator.AdvanceTo(scenario.simulation.max_time_s)
    except Exception as e:  # recorded, never raised past the trial
        error = f"{type(e).__name__}: {e}"
    fsm = handles.planner.fsm(handles.planner.GetMyContextFromRoot(root))
    trace = monitor.trace()
    trace["base_height_m"] = np.array(scenario.robot.base_height_m)
    record = build_record(scenario, seed, launch, design, fsm, monitor, trace, error)
    record.update(perception_metrics(scenario, handles, root, fsm, launch))
    record["wall_time_s"] = time.perf_counter() - wall_start
    return TrialResult(record=record, trace=trace)


def build_record(scenario, seed, launch, design, fsm, monitor, trace, error) -> dict:
    target = scenario.target_position_m()
    caught = fsm.t_c_s is not None and fsm.failure not in ("grasp_slip",)
    throw = fsm.throw
    failure = None
    if fsm.failure is not None:
        failure = {"reason": fsm.failure, "message": fsm.failure_message}
    release = None
    landing = None
    landing_error = None
    if throw is not None and monitor.release_ball_velocity_mps is not None:
        q_r = throw.trajectory.position(throw.t_release_s)
        qd_r = throw.trajectory.velocity(throw.t_release_s)
        p_r = kinematics.point_position(q_r) + scenario.base_position_m()
        release = {
            "t_r_s": float(monitor.release_time_s),
            "q_r": _tolist(q_r),
            "qd_r": _tolist(qd_r),
            "p_r_m": _tolist(p_r),
            "v0_planned_mps": _tolist(kinematics.point_velocity(q_r, qd_r)),
            "ball_velocity_mps": _tolist(monitor.release_ball_velocity_mps),
        }
    if monitor.landing is not None:
        point, t_land = monitor.landing
        landing = {"point_m": _tolist(point), "t_s": float(t_land)}
        landing_error = float(np.hypot(*(np.asarray(point)[:2] - target[:2])))
    failure = classify_outcome(
        failure, error, landing_error, tolerance_m=scenario.target.tolerance_m, max_time_s=scenario.simulation.max_time_s
    )
    success = failure is None and caught

    phases = _phases(scenario, fsm, landing)
    durations = {p["name"]: p["t_end_s"] - p["t_start_s"] for p in phases}
    cycle = None
    if release is not None and fsm.t_detect_s is not None:
        cycle = release["t_r_s"] - fsm.t_detect_s

    metrics = _metrics(scenario, fsm, trace)
    return {
        "seed": int(seed),
        "scenario": scenario.name,
        "planner": scenario.throw.planner,
        "order": scenario.throw.order,
        "mode": scenario.simulation.fidelity,
        "perception": scenario.perception.mode,
        "launch": launch.to_dict(),
        "fsm": [{"state": s, "t_s": t} for s, t in fsm.log],
        "caught": bool(caught),
        "t_c_s": fsm.t_c_s,
        "q_c": _tolist(fsm.q_c),
        "qd_c": _tolist(fsm.qd_c),
        "transition_latency_s": fsm.transition_latency_s,
        "release": release,
        "landing": landing,
        "target_m": _tolist(target),
        "landing_error_m": landing_error,
        "success": bool(success),
        "failure": failure,
        "phases": phases,
        "phase_durations_s": durations,
        "cycle_time_s": cycle,
        **metrics,
        "peak_grip_force_n": float(monitor.peak_grip_force_n),
        "trace_path": "trace.npz",
    }


def perception_metrics(scenario, handles, root_context, fsm, launch) -> dict:
    """What perception saw and when, and how far off the intercept it gave was.

    `intercept_prediction_error_m`: the intercept point of the catch plan in
    force at t_c against the true ball position at the planned intercept time
    (eq. 11 from the launch: the ball flies free until it is caught).
    """
    out = {
        "perception_frames_seen": None,
        "perception_frames_detected": None,
        "perception_t_first_detection_s": None,
        "perception_t_usable_prediction_s": fsm.t_detect_s,
        "intercept_prediction_error_m": None,
        "perception_frame_wall_ms_p50": None,
        "catch_approach_tilt_deg": None,
    }
    plan = fsm.catch_plan
    if plan is not None:
        out["catch_approach_tilt_deg"] = float(plan.approach_tilt_deg)
        true_p = ballistics.position_at(launch.position_m, launch.velocity_mps, plan.t_intercept_s)
        out["intercept_prediction_error_m"] = float(np.linalg.norm(np.asarray(plan.p_intercept_m) - true_p))
    predictor = handles.predictor
    if scenario.perception.mode == "camera":
        ts = predictor.tracker_state(predictor.GetMyContextFromRoot(root_context))
        out.update(
            perception_frames_seen=ts.frames_seen,
            perception_frames_detected=ts.frames_detected,
            perception_t_first_detection_s=ts.t_first_detection_s,
            perception_t_usable_prediction_s=ts.t_first_prediction_s,
            perception_frame_wall_ms_p50=float(np.median(ts.frame_wall_s) * 1e3) if ts.frame_wall_s else None,
        )
    return out


def classify_outcome(fsm_failure, error, landing_error_m, *, tolerance_m, max_time_s) -> dict | None:
    """The trial's failure (SPEC §5) from what it measured, or None.

    A simulator exception outranks everything; then the FSM's own failure;
    a trial that neither failed nor landed ran out of time (`sim_error`);
    a landing farther than the tolerance is `landing_error`.
    """
    if error is not None:
        return {"reason": "sim_error", "message": error}
    if fsm_failure is not None:
        return fsm_failure
    if landing_error_m is None:
        return {"reason": "sim_error", "message": f"no terminal state by max_time_s = {max_time_s} s"}
    if landing_error_m > tolerance_m:
        return {
            "reason": "landing_error",
            "message": f"landed {landing_error_m * 1000:.1f} mm from the target (tolerance {tolerance_m * 1000:.0f} mm)",
        }
    return None


def _phases(scenario, fsm, landing) -> list[dict]:
    out = []

    def add(name, a, b):
        if a is not None and b is not None and b >= a:
            out.append({"name": name, "t_start_s": float(a), "t_end_s": float(b)})

    t_end = landing["t_s"] if landing else None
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
    return out


def _metrics(scenario, fsm, trace) -> dict:
    t, qd = trace["t_s"], trace["qd_radps"]
    out = {
        "c1_joint_velocity_jump": None,
        "peak_ee_accel_mps2": None,
        "gamma": None,
        "max_joint_speed_ratio": float(np.max(np.abs(qd) / VELOCITY_LIMIT_RADPS)) if len(t) else None,
        "max_torque_ratio": None,
    }
    throw = fsm.throw
    if throw is None:
        return out
    traj = throw.trajectory
    # C¹ at t_c: velocity of the throw at t_c⁺ against the measured q̇(t_c⁻).
    out["c1_joint_velocity_jump"] = float(np.max(np.abs(traj.velocity(fsm.t_c_s) - fsm.qd_c)))
    # EE acceleration over the written throw (finite differences of the trace).
    ee_v, dt = trace["ee_v_mps"], np.diff(t)
    window = (t[1:] > fsm.t_c_s) & (t[1:] <= traj.end_time_s + 1e-9)
    if np.any(window):
        a = np.linalg.norm(np.diff(ee_v, axis=0) / dt[:, None], axis=1)
        out["peak_ee_accel_mps2"] = float(np.max(a[window]))
    plant, ctx = _control_plant_for(dump_scenario(scenario))
    # γ = <q̇_s, q̇_r>_M / <q̇_r, q̇_r>_M with M = M(q_r)  (SPEC §5)
    q_r, qd_r = traj.position(throw.t_release_s), traj.velocity(throw.t_release_s)
    plant.SetPositions(ctx, q_r)
    M = plant.CalcMassMatrix(ctx)
    qd_s = np.asarray(throw.qd_start_radps)
    out["gamma"] = float(qd_s @ M @ qd_r / (qd_r @ M @ qd_r))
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
    out["max_torque_ratio"] = peak
    return out


def landing_from_release(record: dict, z_plane_m: float) -> np.ndarray:
    """Eq. (11) re-integrated from the recorded release state."""
    rel = record["release"]
    point, _ = ballistics.landing(rel["p_r_m"], rel["ball_velocity_mps"], z_plane_m)
    return point
