"""The hardware seam's parts, one by one (hardware/): what the drivers do
with commands, the gripper's timing, the bus's address, the motion-capture
stream's numbers. The two processes together are tests/test_hil.py's."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from drake import lcmt_iiwa_command, lcmt_schunk_wsg_command
from pydrake.common.value import AbstractValue
from pydrake.lcm import DrakeLcm

from catchthrow.config import load_scenario
from catchthrow.hardware import bus
from catchthrow.hardware.controller import HardwareController
from catchthrow.hardware.iiwa_command_latch import IiwaCommandLatch
from catchthrow.hardware.motions import return_move, wsg_target_m
from catchthrow.hardware.release_rig import release_delay_s
from catchthrow.hardware.wsg_driver import WsgDriver
from catchthrow.perception import ball_track, mocap
from catchthrow.planning import fsm as fsm_steps
from catchthrow.planning.fsm import FsmSettings, FsmState, Mode

LOWER, UPPER = -np.full(7, 2.0), np.full(7, 2.0)


def _latch_context(period_s=0.005, timeout_s=0.02):
    latch = IiwaCommandLatch(period_s=period_s, timeout_s=timeout_s, lower_rad=LOWER, upper_rad=UPPER)
    ctx = latch.CreateDefaultContext()
    latch.GetInputPort("position_measured").FixValue(ctx, np.full(7, 0.1))
    return latch, ctx


def _command(utime, q, tau=None):
    msg = lcmt_iiwa_command()
    msg.utime, msg.num_joints, msg.joint_position = utime, 7, list(q)
    msg.num_torques, msg.joint_torque = 7, list(np.zeros(7) if tau is None else tau)
    return msg


def _tick(system, ctx, t):
    """The system's periodic update at time t, applied to its context."""
    ctx.SetTime(t)
    system._tick(ctx, ctx.get_mutable_state())  # noqa: SLF001


def test_the_latch_holds_the_newest_command_and_clamps_it_inside_the_limits():
    latch, ctx = _latch_context()
    port = latch.GetInputPort("command")
    port.FixValue(ctx, AbstractValue.Make(lcmt_iiwa_command()))  # nothing received yet
    _tick(latch, ctx, 0.0)  # before any command: the position it measured
    assert np.allclose(latch.GetOutputPort("position").Eval(ctx), 0.1)
    port.FixValue(ctx, AbstractValue.Make(_command(10, np.full(7, 3.0), np.full(7, 1.5))))
    _tick(latch, ctx, 0.005)
    assert np.allclose(latch.GetOutputPort("position").Eval(ctx), 2.0 - np.deg2rad(1.0))  # 1° inside the limit
    assert np.allclose(latch.GetOutputPort("torque").Eval(ctx), 1.5)
    port.FixValue(ctx, AbstractValue.Make(_command(5, np.zeros(7))))  # older than the one held: ignored
    _tick(latch, ctx, 0.010)
    assert np.allclose(latch.GetOutputPort("position").Eval(ctx), 2.0 - np.deg2rad(1.0))
    assert latch.latch_state(ctx).early_first_command  # its first command came within 0.25 s of its first tick


def test_the_latch_holds_position_without_torque_when_the_commands_stop():
    latch, ctx = _latch_context(timeout_s=0.02)
    port = latch.GetInputPort("command")
    port.FixValue(ctx, AbstractValue.Make(_command(1, np.full(7, 0.5), np.full(7, 2.0))))
    _tick(latch, ctx, 0.0)
    for k in range(1, 4):  # within the timeout: still the command
        _tick(latch, ctx, 0.005 * k)
    assert not latch.latch_state(ctx).lost
    for k in range(4, 7):
        _tick(latch, ctx, 0.005 * k)
    s = latch.latch_state(ctx)
    assert s.lost and s.t_lost_s == pytest.approx(0.025)
    assert np.allclose(latch.GetOutputPort("position").Eval(ctx), 0.5)  # the last commanded position, held
    assert np.allclose(latch.GetOutputPort("torque").Eval(ctx), 0.0)
    port.FixValue(ctx, AbstractValue.Make(_command(2, np.full(7, 0.4))))
    _tick(latch, ctx, 0.035)
    assert not latch.latch_state(ctx).lost and latch.latch_state(ctx).t_lost_s == pytest.approx(0.025)


def test_the_wsg_takes_a_command_at_its_next_tick_and_moves_at_its_speed():
    lcm = DrakeLcm("memq://")
    driver = WsgDriver(lcm=lcm, period_s=0.05, width_rate_mps=0.84, initial_width_m=0.08)
    ctx = driver.CreateDefaultContext()
    driver.GetInputPort("wsg_state").FixValue(ctx, np.zeros(4))
    driver.GetInputPort("wsg_force").FixValue(ctx, np.zeros(2))
    msg = lcmt_schunk_wsg_command()
    msg.utime, msg.target_position_mm, msg.force = 1, 56.0, 80.0
    driver.GetInputPort("command").FixValue(ctx, AbstractValue.Make(msg))
    width = driver.GetOutputPort("desired_width")
    _tick(driver, ctx, 0.0)
    ctx.SetTime(0.01)
    assert width.Eval(ctx)[0] == pytest.approx(0.08 - 0.84 * 0.01)  # moving since the tick at 0, at its speed
    ctx.SetTime(0.05)
    assert width.Eval(ctx)[0] == pytest.approx(0.056)  # there, and stays
    msg2 = lcmt_schunk_wsg_command()
    msg2.utime, msg2.target_position_mm, msg2.force = 2, 110.0, 80.0
    driver.GetInputPort("command").FixValue(ctx, AbstractValue.Make(msg2))
    ctx.SetTime(0.07)  # arrived between ticks: nothing until the next one
    assert width.Eval(ctx)[0] == pytest.approx(0.056)
    _tick(driver, ctx, 0.10)
    ctx.SetTime(0.11)
    assert width.Eval(ctx)[0] == pytest.approx(0.056 + 0.84 * 0.01)


def test_the_rig_measures_the_in_process_release_lead_and_a_longer_one_at_the_wsgs_speed(scenario):
    g = scenario.gripper
    fast = release_delay_s(scenario, (g.open_width_m - g.closed_width_m) / g.release_ramp_s)
    slow = release_delay_s(scenario, 2 * g.finger_speed_mps)
    # The FSM's lead was chosen on calibration trials with its own fast ramp: the rig, made of the
    # station's parts and nothing tuned, finds it within a millisecond and a half.
    assert abs(fast - fsm_steps.RELEASE_LEAD_S) <= 0.0015
    # At the WSG's own speed the fingers reach the squeezed ball's surface later.
    assert slow > fast + 0.005


def test_the_wsg_target_leads_the_release_by_the_given_time_and_closes_from_t_close(scenario, design):
    settings = FsmSettings.of_scenario(scenario, design.q_ready_rad)

    class Throw:
        t_release_s = 1.0

    waiting = FsmState(mode=Mode.PRE_GRASP)  # the FSM will start closing at 0.6 (its closing time for the plan)
    assert wsg_target_m(waiting, 0.59, settings, 0.02, t_close_planned_s=0.6) == pytest.approx(settings.preclose_width_m)
    assert wsg_target_m(waiting, 0.61, settings, 0.02, t_close_planned_s=0.6) == pytest.approx(settings.closed_width_m)
    closing = FsmState(mode=Mode.PRE_GRASP, t_close_s=0.6)  # it has started
    assert wsg_target_m(closing, 0.605, settings, 0.02) == pytest.approx(settings.closed_width_m)
    throwing = FsmState(mode=Mode.THROW, t_c_s=0.62, throw=Throw())
    assert wsg_target_m(throwing, 0.979, settings, 0.02) == pytest.approx(settings.closed_width_m)
    assert wsg_target_m(throwing, 0.981, settings, 0.02) == pytest.approx(settings.open_width_m)


def test_the_move_back_to_ready_is_smooth_and_ends_at_rest():
    q0, qd0, q1 = np.full(7, 0.3), np.full(7, 0.5), np.zeros(7)
    move = return_move(2.0, q0, qd0, q1)
    q, qd, _ = move.at(2.0)
    assert np.allclose(q, q0) and np.allclose(qd, qd0)
    q, qd, qdd = move.at(2.0 + move.duration_s)
    assert np.allclose(q, q1) and np.allclose(qd, 0.0, atol=1e-12) and np.allclose(qdd, 0.0, atol=1e-9)


def test_the_bus_never_leaves_the_machine():
    assert bus.check_local(bus.DEFAULT_URL) == bus.DEFAULT_URL
    for _ in range(20):
        url = bus.private_url()
        assert url.startswith("udpm://") and url.endswith("?ttl=0")
    for bad in ("udpm://239.255.76.67:7667?ttl=1", "udpm://239.255.76.67:7667", "tcpq://127.0.0.1:7000"):
        with pytest.raises(ValueError, match="leave this machine"):
            bus.check_local(bad)
    proc = subprocess.run(
        [sys.executable, "-m", "catchthrow", "station", "--out", "/tmp/never", "--lcm_url",
         "udpm://239.255.76.67:7667?ttl=1"], capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 2
    assert len(proc.stderr.strip().splitlines()) == 1 and "--lcm_url" in proc.stderr and "ttl=0" in proc.stderr


def test_the_mocap_tracker_and_the_station_stream_draw_the_same_frames():
    truth = np.array([1.0, 2.0, 3.0])
    a = mocap.measured_centre_m(truth, 0.001, 42, 300, 7)
    b = mocap.measured_centre_m(truth, 0.001, 42, 300, 7)
    c = mocap.measured_centre_m(truth, 0.001, 42, 300, 8)
    assert np.array_equal(a, b) and not np.array_equal(a, c)
    assert 0 < np.linalg.norm(a - truth) < 0.01


def test_a_mocap_track_predicts_the_flight_it_measured():
    p0, v0 = np.array([3.0, 0.0, 1.1]), np.array([-6.0, 0.3, 2.4])
    track = ball_track.Track()
    from catchthrow.flight import ballistics

    for k in range(40):
        t = k / 250
        p = mocap.measured_centre_m(ballistics.position_at(p0, v0, t), 0.001, 1, 2, k)
        track = ball_track.deliver(track, [(t, p, 0.001)], t + 0.005, min_detections=4, usable_position_std_m=0.02)
    assert track.prediction is not None and track.t_first_prediction_s < 0.05
    assert np.linalg.norm(track.prediction.position(0.6) - ballistics.position_at(p0, v0, 0.6)) < 0.02


@pytest.mark.slow
def test_an_in_process_mocap_trial_catches_and_throws():
    from catchthrow.sim.trial import run_trial

    s = load_scenario(scenario_text="{perception: {mode: mocap}, throw: {planner: uct_online}}")
    record = run_trial(s, 301).record
    assert record["caught"] and record["success"], record.get("failure")
    assert record["perception_frames_seen"] > 50


def test_the_controller_refuses_an_unknown_gripper_schedule(scenario):
    with pytest.raises(ValueError, match="wsg_schedule"):
        HardwareController(scenario, wsg_schedule="sometimes")
