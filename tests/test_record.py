"""The typed trial record (records/, its assembly in sim/record.py) and the trace readers (sim/trace.py), without a simulation."""

import dataclasses
import json

import numpy as np
import pytest

from catchthrow.config.launcher import draw_launch
from catchthrow.planning.failure import FailureReason
from catchthrow.planning.fsm import FAILURE_REASONS, FsmState, Mode
from catchthrow.planning.hermite import CubicHermiteTrajectory
from catchthrow.planning.throw import ThrowPlan
from catchthrow.records import FailureRecord, PerceptionRecord
from catchthrow.records.trial_record import SCHEMA_VERSION
from catchthrow.sim import record as record_module
from catchthrow.sim.classify import classify_outcome
from catchthrow.sim.monitor import EndReason, LandingEvent, MissedGraspEvent, MonitorOutcome, ReleaseEvent, SlipEvent
from catchthrow.sim.record import error_record, simulated_record
from catchthrow.sim.trace import TRACE_FIELDS, ee_acceleration_mps2, peak_ee_acceleration_mps2, trace_column

# The keys (and their order) of a simulated trial's JSON line before the
# typed record (a baseline trials.jsonl line), and of an error record.
SIMULATED_KEYS = [
    "seed", "scenario", "planner", "order", "mode", "perception", "launch", "fsm", "caught", "t_c_s", "q_c", "qd_c",
    "transition_latency_s", "release", "landing", "target_m", "landing_error_m", "success", "failure", "phases",
    "phase_durations_s", "cycle_time_s", "c1_joint_velocity_jump", "peak_ee_accel_mps2", "gamma",
    "max_joint_speed_ratio", "max_torque_ratio", "peak_grip_force_n", "trace_path", "perception_frames_seen",
    "perception_frames_detected", "perception_t_first_detection_s", "perception_t_usable_prediction_s",
    "intercept_prediction_error_m", "perception_frame_wall_ms_p50", "catch_approach_tilt_deg", "catch_motion", "wall_time_s",
]
RELEASE_KEYS = ["t_r_s", "q_r", "qd_r", "p_r_m", "v0_planned_mps", "ball_velocity_mps"]


def _sim_error_record_before(scenario, seed, message, wall_time_s=None) -> dict:
    """runner.experiment.sim_error_record as it was before the typed record (verbatim layout)."""
    return {
        "seed": int(seed),
        "scenario": scenario.name,
        "planner": scenario.throw.planner,
        "order": scenario.throw.order,
        "mode": scenario.simulation.fidelity,
        "perception": scenario.perception.mode,
        "launch": draw_launch(scenario, seed).to_dict(),
        "fsm": [],
        "caught": False,
        "t_c_s": None,
        "q_c": None,
        "qd_c": None,
        "transition_latency_s": None,
        "release": None,
        "landing": None,
        "target_m": scenario.target_position_m().tolist(),
        "landing_error_m": None,
        "success": False,
        "failure": {"reason": "sim_error", "message": message},
        "phases": [],
        "phase_durations_s": {},
        "cycle_time_s": None,
        "c1_joint_velocity_jump": None,
        "peak_ee_accel_mps2": None,
        "gamma": None,
        "max_joint_speed_ratio": None,
        "max_torque_ratio": None,
        "trace_path": None,
        "wall_time_s": wall_time_s,
    }


def test_the_error_record_is_the_old_sim_error_record_plus_schema_version(scenario):
    for wall in (None, 2.5):
        rec = error_record(scenario, 300, "RuntimeError: boom", wall_time_s=wall)
        before = _sim_error_record_before(scenario, 300, "RuntimeError: boom", wall)
        assert rec == {"schema_version": SCHEMA_VERSION, **before}
        assert list(rec) == ["schema_version", *before]  # same line layout
        assert json.loads(json.dumps(rec)) == rec  # plain JSON types only
        assert type(rec["failure"]["reason"]) is str


def test_the_error_record_of_a_scenario_that_cannot_draw_its_launch_has_no_launch(scenario, monkeypatch):
    def broken(*_):
        raise ValueError("no launcher")

    monkeypatch.setattr(record_module, "draw_launch", broken)
    rec = error_record(scenario, 7, "worker died")
    assert rec["launch"] is None and rec["failure"] == {"reason": "sim_error", "message": "worker died"}


def test_failure_reasons_are_the_seven_of_the_spec_missed_grasp_and_the_physical_ones_as_plain_strings():
    assert [r.value for r in FailureReason] == [
        "perception_latency", "workspace_boundary", "config_mismatch", "joint_velocity_limit", "grasp_slip",
        "bounce_out", "drop", "release_disturbed", "release_blocked", "torque_saturated", "joint_speed_exceeded", "missed_grasp",
        "landing_error", "sim_error", "ball_collision", "controller_lost",
    ]
    assert FAILURE_REASONS == tuple(FailureReason)
    assert FailureReason.GRASP_SLIP == "grasp_slip" and f"{FailureReason.GRASP_SLIP}" == "grasp_slip"
    assert json.dumps({"r": FailureReason.SIM_ERROR}) == '{"r": "sim_error"}'
    with pytest.raises(ValueError):
        FsmState().fail(0.0, "dropped", "not a reason")


# --- a simulated record from hand-made inputs ------------------------------

T_C_S, T_R_S, T_END_S = 0.5, 0.9, 1.2


def _throw_fsm(mode=Mode.POST_RELEASE) -> FsmState:
    q_c, qd_c = np.full(7, 0.1), np.full(7, 0.5)
    q_r, qd_r = np.full(7, 0.4), np.full(7, 1.0)
    traj = CubicHermiteTrajectory([T_C_S, T_R_S, T_END_S], [q_c, q_r, q_r + 0.15], [qd_c, qd_r, np.zeros(7)])
    throw = ThrowPlan(
        trajectory=traj, t_start_s=T_C_S, t_release_s=T_R_S, q_r_rad=q_r, qd_r_radps=qd_r, qd_start_radps=qd_c,
        phases=[("THROW", T_C_S, T_R_S)],
    )
    log = (("PRE_GRASP", 0.03), ("GRASP_SUCCESS", T_C_S), ("THROW", T_C_S))
    if mode == Mode.POST_RELEASE:
        log += (("RELEASE", T_R_S), ("POST_RELEASE", T_R_S + 0.01))
    return FsmState(
        mode=mode, log=log, t_detect_s=0.03, t_c_s=T_C_S, q_c=q_c, qd_c=qd_c, transition_latency_s=4e-4, throw=throw,
    )


def _trace(fsm: FsmState) -> dict:
    t = np.round(np.arange(0.0, 1.3, 1e-3), 12)
    traj = fsm.throw.trajectory
    qd = np.array([traj.velocity(x) if x >= T_C_S else fsm.qd_c for x in t])
    ee_v = np.stack([np.sin(t), 2 * t, np.ones_like(t)], axis=1)
    return {"t_s": t, "qd_radps": qd, "ee_v_mps": ee_v}


def _simulated(scenario, fsm, outcome):
    return simulated_record(
        scenario, 300, draw_launch(scenario, 300), fsm, outcome, _trace(fsm), error=None, gamma=0.25,
        max_torque_ratio=0.3, perception=PerceptionRecord(t_usable_prediction_s=0.03), wall_time_s=1.0,
    )


def test_a_simulated_record_has_the_layout_of_before_and_its_values(scenario):
    fsm = _throw_fsm()
    target = scenario.target_position_m()
    landing_point = target + np.array([0.003, -0.004, 0.035])
    outcome = MonitorOutcome(
        release=ReleaseEvent(t_s=T_R_S, ball_velocity_mps=np.array([1.0, -1.0, 2.0])),
        landing=LandingEvent(point_m=landing_point, t_s=1.6),
        slip=None, peak_grip_force_n=3.4, end_reason=EndReason.LANDED,
    )
    rec = _simulated(scenario, fsm, outcome)
    with pytest.raises(dataclasses.FrozenInstanceError):
        rec.success = False
    js = rec.to_json_dict()
    assert list(js) == ["schema_version", *SIMULATED_KEYS]
    assert js["schema_version"] == SCHEMA_VERSION
    assert json.loads(json.dumps(js)) == js
    assert list(js["release"]) == RELEASE_KEYS and list(js["landing"]) == ["point_m", "t_s"]
    assert js["fsm"] == [{"state": s, "t_s": t} for s, t in fsm.log]  # the planner's own log
    assert js["caught"] and js["success"] and js["failure"] is None
    assert js["landing_error_m"] == pytest.approx(0.005)
    assert js["release"]["t_r_s"] == T_R_S and js["release"]["ball_velocity_mps"] == [1.0, -1.0, 2.0]
    np.testing.assert_allclose(js["release"]["q_r"], fsm.throw.trajectory.position(T_R_S))
    assert js["cycle_time_s"] == pytest.approx(T_R_S - 0.03)
    assert [p["name"] for p in js["phases"]] == ["PRE_GRASP", "THROW", "RELEASE", "POST_RELEASE"]
    assert js["phase_durations_s"]["THROW"] == pytest.approx(T_R_S - T_C_S)
    assert js["phases"][-1]["t_end_s"] == 1.6
    assert js["gamma"] == 0.25 and js["max_torque_ratio"] == 0.3 and js["peak_grip_force_n"] == 3.4
    assert js["perception_t_usable_prediction_s"] == 0.03 and js["perception_frames_seen"] is None
    assert js["trace_path"] == "trace.npz" and js["wall_time_s"] == 1.0
    assert js["c1_joint_velocity_jump"] < 1e-3  # the hand-made trace is C¹ at t_c
    # ee_v = (sin t, 2t, 1): |a| = sqrt(cos² t + 4), largest at the first step after t_c.
    assert js["peak_ee_accel_mps2"] == pytest.approx(np.hypot(np.cos(T_C_S), 2.0), rel=1e-3)


def test_a_slip_measured_by_the_monitor_is_grasp_slip_with_force_and_capacity(scenario):
    fsm = _throw_fsm(mode=Mode.THROW)
    slip = SlipEvent(t_s=0.61, force_n=5.25, capacity_n=3.0)
    outcome = MonitorOutcome(release=None, landing=None, slip=slip, peak_grip_force_n=5.25,
                             end_reason=EndReason.SLIPPED)
    js = _simulated(scenario, fsm, outcome).to_json_dict()
    assert js["failure"]["reason"] == "grasp_slip"
    assert "5.25 N" in js["failure"]["message"] and "3.00 N" in js["failure"]["message"]
    assert "t = 0.610 s" in js["failure"]["message"]
    assert not js["caught"] and not js["success"] and js["release"] is None and js["landing"] is None
    assert [f["state"] for f in js["fsm"]] == ["PRE_GRASP", "GRASP_SUCCESS", "THROW"]  # nothing fabricated


def test_a_grasp_the_monitor_found_empty_is_missed_grasp_and_not_caught(scenario):
    """The planner confirmed from the estimate (its log says so), the monitor
    found the true ball 51.5 mm from the grasp point: nothing caught."""
    fsm = _throw_fsm(mode=Mode.THROW)
    missed = MissedGraspEvent(t_c_s=T_C_S, distance_m=0.0515, epsilon_c_m=0.05)
    outcome = MonitorOutcome(release=None, landing=None, slip=None, peak_grip_force_n=0.0,
                             end_reason=EndReason.MISSED_GRASP, missed_grasp=missed)
    js = _simulated(scenario, fsm, outcome).to_json_dict()
    assert js["failure"]["reason"] == "missed_grasp"
    message = js["failure"]["message"]
    assert "t_c = 0.500 s" in message and "51.5 mm from the grasp point" in message and "ε_c = 50 mm" in message
    assert not js["caught"] and not js["success"] and js["release"] is None and js["landing"] is None
    assert js["t_c_s"] == T_C_S  # when the planner confirmed
    assert [f["state"] for f in js["fsm"]] == ["PRE_GRASP", "GRASP_SUCCESS", "THROW"]  # nothing fabricated


def test_outcome_classification_ranks_error_then_missed_grasp_then_fsm_then_slip():
    kw = {"tolerance_m": 0.041, "max_time_s": 4.0}
    fsm_fail = FailureRecord(FailureReason.CONFIG_MISMATCH, "gap")
    slip = FailureRecord(FailureReason.GRASP_SLIP, "slipped")
    missed = FailureRecord(FailureReason.MISSED_GRASP, "empty hand")
    assert classify_outcome(None, None, None, slip=slip, **kw) is slip
    assert classify_outcome(fsm_fail, None, None, slip=slip, **kw) is fsm_fail
    assert classify_outcome(None, "RuntimeError: x", None, slip=slip, **kw).reason == FailureReason.SIM_ERROR
    # Nothing was in the hand: a throw the FSM rejected at t_c is not why the trial failed.
    assert classify_outcome(fsm_fail, None, None, slip=slip, missed_grasp=missed, **kw) is missed
    assert classify_outcome(None, "RuntimeError: x", None, missed_grasp=missed, **kw).reason == FailureReason.SIM_ERROR


# --- trace readers -----------------------------------------------------------


def test_trace_fields_are_the_spec_columns():
    for key in ("t_s", "q_rad", "qd_radps", "ee_p_m", "ee_v_mps", "ball_p_m", "ball_v_mps"):
        assert key in TRACE_FIELDS


def test_the_trace_column_reader_reads_what_exists_and_never_raises(tmp_path):
    trace = {"t_s": [0.0, 1.0], "ee_v_mps": np.zeros((2, 3)), "base_height_m": np.array(0.4), "empty": [],
             "text": "abc", "none": None}
    np.testing.assert_array_equal(trace_column(trace, "t_s"), [0.0, 1.0])
    assert trace_column(trace, "ee_v_mps", 3).shape == (2, 3)
    assert trace_column(trace, "ee_v_mps", 7) is None  # wrong width
    base = trace_column(trace, "base_height_m")
    assert base.shape == (1,) and base[0] == 0.4  # a scalar becomes (1,)
    for key in ("missing", "empty", "text", "none"):
        assert trace_column(trace, key) is None, key
    assert trace_column(None, "t_s") is None
    np.savez(tmp_path / "trace.npz", **{k: v for k, v in trace.items() if k in ("t_s", "ee_v_mps")})
    with np.load(tmp_path / "trace.npz") as npz:
        assert trace_column(npz, "ee_v_mps", 3).shape == (2, 3)
        assert trace_column(npz, "q_rad", 7) is None


def test_peak_ee_acceleration_is_the_one_the_plots_draw():
    from catchthrow.reporting.plots import ee_acceleration

    t = np.arange(0.0, 1.0, 1e-3)
    a_true = np.where(t < 0.5, 2.0, 5.0)  # a step in |a| at 0.5 s (v along x)
    v = np.zeros((len(t), 3))
    v[1:, 0] = np.cumsum(a_true[1:] * np.diff(t))
    trace = {"t_s": t, "ee_v_mps": v}
    tt, a = ee_acceleration_mps2(trace)
    np.testing.assert_allclose(tt, t[1:])
    np.testing.assert_allclose(a, a_true[1:])
    assert peak_ee_acceleration_mps2(trace, 0.0, 0.4) == pytest.approx(2.0)
    assert peak_ee_acceleration_mps2(trace, 0.0, 0.9) == pytest.approx(5.0)
    assert peak_ee_acceleration_mps2(trace, 2.0, 3.0) is None
    pt, pa = ee_acceleration(trace)
    np.testing.assert_array_equal(pt, tt)
    np.testing.assert_array_equal(pa, a)
    # Repeated stamps are dropped, not divided by zero.
    dup = {"t_s": np.r_[t[:3], t[2:]], "ee_v_mps": np.r_[v[:3], v[2:]]}
    np.testing.assert_allclose(ee_acceleration_mps2(dup)[1], a)
    assert ee_acceleration_mps2({"t_s": [0.0], "ee_v_mps": np.zeros((1, 3))}) == (None, None)


# --- read back --------------------------------------------------------------


def test_a_record_read_back_is_the_record_written_and_writes_the_same_line(scenario):
    from catchthrow.records import ContactRecord, RecordError, TrialRecord

    fsm = _throw_fsm()
    outcome = MonitorOutcome(
        release=ReleaseEvent(t_s=T_R_S, ball_velocity_mps=np.array([1.0, -1.0, 2.0])),
        landing=LandingEvent(point_m=scenario.target_position_m() + [0.003, -0.004, 0.035], t_s=1.6),
        slip=None, peak_grip_force_n=3.4, end_reason=EndReason.LANDED,
    )
    kinematic = _simulated(scenario, fsm, outcome)
    contact = ContactRecord(
        peak_contact_force_n=41.0, ball_slip_in_hand_mm=0.3, release_velocity_error_mps=0.02,
        tracking_error_at_release_rad=0.004, peak_torque_demand_ratio=(0.5,) * 7, torque_saturation_s=0.0,
        ball_restitution_by_surface={"finger_pad": 0.68, "palm": 0.73}, touched_hand=True, release_disturbed_t_s=None,
        hold_offset_mm=(1.0, 9.0, -0.5), release_trim="applied", release_trim_radps=0.01, release_trims=1,
    )
    dynamic = dataclasses.replace(kinematic, mode="dynamic", contact_metrics=contact, extras={"coverage_cell": [1, 2]})
    error = TrialRecord.from_json(error_record(scenario, 301, "RuntimeError: boom"))
    for rec in (kinematic, dynamic, error):
        line = json.loads(json.dumps(rec.to_json_dict()))  # as trials.jsonl holds it
        back = TrialRecord.from_json(line)
        assert back.to_json_dict() == line and list(back.to_json_dict()) == list(line)
        assert back.seed == rec.seed and back.failure_reason == rec.failure_reason
    assert TrialRecord.from_json(json.loads(json.dumps(dynamic.to_json_dict()))).contact_metrics == contact
    line = kinematic.to_json_dict()
    for broken, problem in (
        ({**line, "seed": -1}, "seed: -1 is out of range"),
        ({k: v for k, v in line.items() if k != "scenario"}, "scenario: missing"),
        ({**line, "caught": "yes"}, "caught: 'yes' is not a bool"),
        ({**line, "failure": {"reason": "dropped", "message": "x"}}, "failure.reason: 'dropped' is not a failure reason"),
        ({**line, "release": {**line["release"], "q_r": ["a"] * 7}}, "release.q_r:"),
        ({**line, "failure": {"reason": "landing_error", "message": "x"}}, "success: true with a failure recorded"),
    ):
        with pytest.raises(RecordError, match=problem):
            TrialRecord.from_json(broken)


def test_the_trajectory_metrics_follow_the_simulated_trace_and_the_fsm_not_the_plan(scenario):
    """A trace that departs from the plan (a velocity step at t_c, joints
    faster than planned, another EE velocity) and an FSM that entered
    RELEASE 2 ms after the plan's t_r: every metric is the measured one."""
    from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS

    fsm = _throw_fsm()
    log = tuple((m, T_R_S + 0.002 if m == "RELEASE" else t) for m, t in fsm.log)
    fsm = dataclasses.replace(fsm, log=log)
    trace = _trace(fsm)
    t = trace["t_s"]
    after = t > T_C_S + 1e-9
    trace["qd_radps"] = np.where(after[:, None], trace["qd_radps"] * 1.2 + 0.3, trace["qd_radps"])  # a step at t_c
    trace["ee_v_mps"] = np.stack([3.0 * t**2, np.zeros_like(t), np.ones_like(t)], axis=1)  # |a| = 6 t
    outcome = MonitorOutcome(
        release=ReleaseEvent(t_s=T_R_S, ball_velocity_mps=np.array([1.0, -1.0, 2.0])),
        landing=LandingEvent(point_m=scenario.target_position_m() + [0.0, 0.0, 0.035], t_s=1.6),
        slip=None, peak_grip_force_n=1.0, end_reason=EndReason.LANDED,
    )
    rec = simulated_record(
        scenario, 300, draw_launch(scenario, 300), fsm, outcome, trace, error=None, gamma=0.25,
        max_torque_ratio=0.3, perception=PerceptionRecord(t_usable_prediction_s=0.03),
    )
    planned_peak = fsm.throw.trajectory.peak_speed_ratio(VELOCITY_LIMIT_RADPS)
    measured_peak = float(np.max(np.abs(trace["qd_radps"]) / VELOCITY_LIMIT_RADPS))
    assert rec.max_joint_speed_ratio == pytest.approx(measured_peak) and measured_peak > planned_peak + 0.1
    assert rec.c1_joint_velocity_jump == pytest.approx(0.5 * 0.2 + 0.3, abs=0.02)  # q̇_c = 0.5: 1.2·0.5 + 0.3 − 0.5
    assert rec.peak_ee_accel_mps2 == pytest.approx(6.0 * T_END_S, rel=1e-2)  # the trace's, up to the throw's end
    assert rec.cycle_time_s == pytest.approx(T_R_S + 0.002 - 0.03)  # PRE_GRASP → RELEASE, as the FSM entered them
