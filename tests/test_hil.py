"""The planner as a controller, against the simulated station, through two
real processes on an LCM bus of their own (udpm on this machine, ttl=0):
`catchthrow hil`, a controller killed mid-throw, and the command itself
killed. The parts are tests/test_hardware_parts.py's."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
import warnings
from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_scope
from pydrake.lcm import DrakeLcm

from catchthrow.config import load_scenario
from catchthrow.hardware import bus
from catchthrow.hardware.controller import MODES
from catchthrow.hardware.hil import run_hil
from catchthrow.planning.fsm import Mode
from catchthrow.runner.rundir import RunDir

# Slow, and one after another on one worker: each runs three processes of its own.
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("hil")]

# A station five times slower than real time (the controller's clock is the
# status messages': it runs the same), with a WSG that takes a command every
# millisecond rather than at the real driver's 20 Hz (docs/hardware.md
# measures both): these tests are about the seam, not the gripper's rate.
FAST_GRIPPER = ["--realtime_rate", "0.2", "--wsg_period_s", "0.001"]


def _descendants(pid: int) -> set[int]:
    out, todo = set(), [pid]
    while todo:
        p = todo.pop()
        try:
            children = Path(f"/proc/{p}/task/{p}/children").read_text().split()
        except OSError:
            continue
        for c in map(int, children):
            if c not in out:
                out.add(c)
                todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split(")")[-1].split()[0]
    except OSError:
        return False
    return state != "Z"


# A plan that costs this much of the flight (s, simulated) leaves no intercept within rated speed.
PLAN_FLIGHT_SHARE_S = 0.05


def _wait_gone(pids, timeout_s: float = 10.0) -> set[int]:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        left = {p for p in pids if _alive(p)}
        if not left:
            return set()
        time.sleep(0.1)
    return {p for p in pids if _alive(p)}


def test_a_short_hil_run_goes_through_two_processes_over_udpm(tmp_path):
    # A quarter of real time: the uct_online planner keeps up with the 5 ms tick with two busy
    # processes beside it (measured: both seeds caught and on target, achieved rate 0.24).
    rate = 0.25
    out = tmp_path / "hil"
    proc = subprocess.run(
        [sys.executable, "-m", "catchthrow", "hil", "--trials", "2", "--seed", "301", "--out", str(out),
         "--planner", "uct_online", "--realtime_rate", str(rate), "--wsg_period_s", "0.001"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr[-2000:] + (out / "station.log").read_text()[-2000:]
    settings = json.loads((out / "hil.json").read_text())
    assert settings["lcm_url"].startswith("udpm://") and settings["lcm_url"].endswith("?ttl=0")
    run = RunDir(out)
    records = run.trial_records()
    assert [r.seed for r in records] == [301, 302]
    hil = [json.loads(line) for line in (out / "hil.jsonl").read_text().splitlines()]
    moved = []
    for record, h in zip(records, hil, strict=True):
        assert record.failure is None or record.failure.reason.value not in ("sim_error", "controller_lost")
        assert record.perception_metrics.t_usable_prediction_s is not None  # the controller saw the mocap stream
        c = h["controller"]
        # It answered every status of the trial (a 5 ms tick each), however early the trial ended.
        assert c is not None and c["ticks"] >= 0.9 * h["simulated_s"] / bus.IIWA_PERIOD_S
        assert len(h["external_torque_peak_nm"]) == 7 and isinstance(h["would_abort"], bool)
        trace = run.load_trace(record)  # the station's own trace
        moved.append(float(np.max(np.abs(trace["q_rad"] - trace["q_rad"][0]))))
    # The controller drove the arm to the ball, and caught it through the seam (in-process both land).
    # How often it does here depends on the load beside the test (docs/hardware.md measures it): a
    # request costs the flight its wall time at the station's rate. On an idle or a two-process-busy
    # machine the median request takes one status period (19.8 ms of wall, 5 ms simulated: most
    # re-plans change nothing) and a trial's first plan 0.2-0.26 s; beside a full suite the median
    # has been 0.8-2 s, 0.2-0.5 s of a 0.5 s flight, and then no intercept is left within rated
    # speed. A trial may miss only when the controller says so: a catch plan it had to drop as late,
    # or requests that slow.
    late = [h["controller"]["late_catch_plans"] for h in hil]
    # No answer in the trial (None) is not taken as starved: then the arm must have moved.
    plan_sim_s = [(h["controller"]["catch_plan_wall_ms_p50"] or 0.0) / 1e3 * rate for h in hil]
    starved = all(s > PLAN_FLIGHT_SHARE_S for s in plan_sim_s)
    assert max(moved) > 0.2 or starved, (moved, plan_sim_s)
    assert any(r.caught for r in records) or all(late) or starved, ([r.failure for r in records], late, plan_sim_s)
    if starved:
        assert all(r.failure is not None and r.failure.reason.value == "perception_latency" for r in records)
        cpu_ms = [(h["controller"]["catch_plan_cpu_ms_p50"], h["controller"]["catch_plan_cpu_ms_max"]) for h in hil]
        warnings.warn(f"the HIL catch planner was starved ({plan_sim_s} s of flight a plan, {cpu_ms} ms of its CPU, p50 and max): "
                      "no catch asked for", stacklevel=2)
    summary = json.loads((out / "hil_summary.json").read_text())
    assert 0.0 < summary["realtime_rate_achieved"] <= 1.2 * rate
    report = subprocess.run([sys.executable, "-m", "catchthrow", "report", str(out)], capture_output=True, text=True,
                            timeout=300)
    assert report.returncode == 0, report.stderr[-2000:]
    assert "hardware" in (out / "report.md").read_text().lower()


def test_a_controller_killed_mid_throw_leaves_the_arm_held_and_the_trial_failed(tmp_path):
    scenario = load_scenario(scenario_text="{perception: {mode: mocap}, throw: {planner: uct_online}}")
    url = bus.private_url()
    seen: dict = {}

    def kill_in_throw(controller: subprocess.Popen) -> None:
        lcm = DrakeLcm(url)

        def on_status(data: bytes) -> None:
            msg = lcmt_scope.decode(data)
            if "killed" not in seen and int(msg.value[1]) == MODES.index(Mode.THROW):
                seen["seed"] = int(msg.value[0])
                seen["children"] = _descendants(controller.pid)  # its catch planner
                os.kill(controller.pid, signal.SIGKILL)
                seen["killed"] = controller.pid

        lcm.Subscribe(bus.CONTROLLER, on_status)

        def listen():
            while "killed" not in seen and controller.poll() is None:
                lcm.HandleSubscriptions(50)

        threading.Thread(target=listen, daemon=True).start()

    summary = run_hil(scenario, trials=3, seed=301, out_dir=tmp_path / "hil", realtime_rate=0.2, wsg_period_s=0.001,
                      lcm_url=url, on_controller_started=kill_in_throw)
    assert "killed" in seen, "no trial reached THROW"
    assert summary["controller_lost"]
    run = RunDir(tmp_path / "hil")
    record = run.trial_records()[-1]
    assert record.seed == seen["seed"]
    assert not record.success and record.failure.reason.value == "controller_lost"
    h = [json.loads(line) for line in (tmp_path / "hil" / "hil.jsonl").read_text().splitlines()][-1]
    assert h["controller_lost"] and h["t_controller_lost_s"] > record.t_c_s
    # The driver held the arm where its last command left it: at rest there.
    trace = run.load_trace(record)
    t, q, qd = trace["t_s"], trace["q_rad"], trace["qd_radps"]
    lost = int(np.searchsorted(t, h["t_controller_lost_s"]))
    assert np.max(np.abs(qd[-20:])) < 0.1
    assert np.max(np.abs(q[-1] - q[lost])) < 0.3
    assert not _wait_gone(seen["children"] | {seen["killed"]}), "a process outlived the run"


def test_sigkill_of_the_hil_command_leaves_no_process(tmp_path):
    out = tmp_path / "hil"
    hil = subprocess.Popen(
        [sys.executable, "-m", "catchthrow", "hil", "--trials", "20", "--seed", "300", "--out", str(out),
         *FAST_GRIPPER], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 300
    family: set[int] = set()
    while time.monotonic() < deadline:  # until the station, the controller and its planner are all up
        family |= _descendants(hil.pid)
        if len(family) >= 3 and (out / "controller.log").exists() and "listening" in (out / "controller.log").read_text():
            break
        time.sleep(0.2)
    time.sleep(2.0)  # the station into its first launch
    assert len(family) >= 3, family
    hil.send_signal(signal.SIGKILL)
    hil.wait()
    assert not _wait_gone(family), "a process outlived the SIGKILLed command"
