"""`catchthrow hil`: the station and the controller, each its own process, on
an LCM bus of their own (udpm, a random port, ttl=0), for N launches.

The run directory is an ordinary one (`catchthrow report` reads it), with
`hil.jsonl` (per trial: the external torques against the driver's trip
levels, the controller's compute and plans) and `hil_summary.json` (the
station's achieved real-time rate) beside it.

No process outlives the command: both children (and the controller's
planner) are killed by the kernel when their parent dies, whatever kills it
(PR_SET_PDEATHSIG), and on any other exit the command ends them itself.
"""

from __future__ import annotations

import contextlib
import functools
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from catchthrow.config import Scenario
from catchthrow.hardware import bus
from catchthrow.runner.pool import die_with_parent
from catchthrow.runner.rundir import RunDir, atomic_write

HIL_SETTINGS_FILE = "hil.json"


def spawn(argv: list[str], log_path: Path) -> subprocess.Popen:
    """`python -m catchthrow ARGV` in a child that the kernel kills with this process."""
    log = open(log_path, "ab")  # noqa: SIM115  (kept open for the child's lifetime)
    # One BLAS thread each: three processes share the cores, and OpenBLAS's idle threads spin.
    env = dict(os.environ, PYTHONUNBUFFERED="1", OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    return subprocess.Popen(
        [sys.executable, "-m", "catchthrow", *argv], stdout=log, stderr=subprocess.STDOUT, env=env,
        preexec_fn=functools.partial(die_with_parent, watch=False),
    )


def end(process: subprocess.Popen | None, timeout_s: float = 5.0) -> None:
    if process is None or process.poll() is not None:
        return
    with contextlib.suppress(ProcessLookupError):
        process.send_signal(signal.SIGTERM)
    try:
        process.wait(timeout_s)
    except subprocess.TimeoutExpired:
        with contextlib.suppress(ProcessLookupError):
            process.kill()
        process.wait()


def run_hil(
    scenario: Scenario, *, trials: int, seed: int, out_dir, realtime_rate: float = 1.0, wsg_schedule: str = "nearest",
    wsg_period_s: float = bus.WSG_PERIOD_S, lcm_url: str | None = None, on_controller_started=None,
) -> dict:
    """Run `trials` launches from `seed` through two processes; returns the station's summary."""
    run = RunDir(out_dir).create()
    run.prepare_scenario(scenario)
    url = bus.check_local(lcm_url or bus.private_url())
    settings = {
        "lcm_url": url, "trials": trials, "seed": seed, "realtime_rate": realtime_rate,
        "wsg_schedule": wsg_schedule, "wsg_period_s": wsg_period_s,
    }
    atomic_write(run.file(HIL_SETTINGS_FILE), json.dumps(settings, indent=1) + "\n")
    scenario_path = str(run.scenario_path)
    station = controller = None
    try:
        controller = spawn(
            ["controller", "--resolved_scenario", scenario_path, "--lcm_url", url, "--wsg_schedule", wsg_schedule],
            run.file("controller.log"),
        )
        if on_controller_started is not None:
            on_controller_started(controller)
        station = spawn(
            ["station", "--resolved_scenario", scenario_path, "--lcm_url", url, "--trials", str(trials),
             "--seed", str(seed), "--out", os.fspath(run), "--realtime_rate", str(realtime_rate),
             "--wsg_period_s", str(wsg_period_s)],
            run.file("station.log"),
        )
        # A controller that dies is the station's to see (its commands stop: controller_lost).
        while station.poll() is None:
            time.sleep(0.1)
    finally:
        end(station)
        end(controller)
    summary = run.file("hil_summary.json")
    if not summary.exists():  # the station stopped before its summary: say why, in its last line
        tail = run.file("station.log").read_text(errors="replace").strip().splitlines()[-1:]
        raise RuntimeError(f"the station stopped with exit code {station.returncode}: {' '.join(tail)}")
    return json.loads(summary.read_text())
