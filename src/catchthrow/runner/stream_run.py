"""A stream (sim/stream.py) into an ordinary run directory: scenario.yaml
(resolved), stream.json (the stream's settings), trials.jsonl (one record
per ball, in launch order), traces/, and stream_summary.json (what the
stream achieved: `stream_summary`)."""

from __future__ import annotations

import dataclasses as dc
import json

import numpy as np

from catchthrow.config import Scenario
from catchthrow.files import atomic_write
from catchthrow.runner.jsonl import record_line
from catchthrow.runner.rundir import RunDir, RunDirError

STREAM_FILE = "stream.json"
STREAM_SUMMARY_FILE = "stream_summary.json"


def stream_summary(records, interval_s: float, launch_times_s) -> dict:
    """Per stream: balls, on target, the success rate, and the rate on
    target in balls per minute over the stream's span (from the first
    launch to the last launch plus one interval: the rate the launcher
    sets, so that a stream of all successes scores 60 / Δ)."""
    n = len(records)
    on_target = sum(1 for r in records if r.success)
    caught = sum(1 for r in records if r.caught)
    span_s = (launch_times_s[-1] - launch_times_s[0]) + interval_s if n else float("nan")
    cycles = [r.cycle_time_s for r in records if r.cycle_time_s is not None]
    errors = [r.landing_error_m for r in records if r.landing_error_m is not None]
    reasons: dict[str, int] = {}
    for r in records:
        if r.failure_reason is not None:
            reasons[r.failure_reason] = reasons.get(r.failure_reason, 0) + 1
    return {
        "balls": n,
        "interval_s": float(interval_s),
        "caught": caught,
        "on_target": on_target,
        "success_rate": on_target / n if n else float("nan"),
        "launched_per_min": 60.0 * n / span_s if n else float("nan"),
        "on_target_per_min": 60.0 * on_target / span_s if n else float("nan"),
        "landing_error_median_m": float(np.median(errors)) if errors else None,
        "cycle_time_median_s": float(np.median(cycles)) if cycles else None,
        "failures": dict(sorted(reasons.items())),
    }


def run_stream_into(scenario: Scenario, settings, out_dir, *, progress=None) -> tuple[RunDir, dict]:
    """The stream into `out_dir` (a new run directory); (the run, its summary).
    Nothing is written before the settings and the scenario are checked."""
    from catchthrow.sim.stream import check_scenario, run_stream

    settings.validate()
    check_scenario(scenario)
    run = RunDir(out_dir)
    if run.has_records():
        raise RunDirError(f"{run.trials_path} exists: a stream starts from its first ball (use another --out)")
    run.create()
    run.prepare_scenario(scenario)
    atomic_write(run.file(STREAM_FILE), json.dumps(dc.asdict(settings), indent=1) + "\n")
    result = run_stream(scenario, settings, progress=progress)
    appender = run.appender()
    try:
        for ball in result.results:
            record = dc.replace(ball.trial, trace_path=run.save_trace(ball.trial.seed, ball.trace))
            appender.append(record_line(record.to_json_dict()))
    finally:
        appender.close()
    summary = stream_summary([b.trial for b in result.results], settings.interval_s, result.launch_times_s)
    summary.update(
        planner=scenario.throw.planner, return_motion=settings.return_motion, perception=scenario.perception.mode,
        fidelity=scenario.simulation.fidelity, sort_apart_m=settings.sort_apart_m, learn=settings.learn, wall_time_s=result.wall_time_s,
    )
    atomic_write(run.file(STREAM_SUMMARY_FILE), json.dumps(summary, indent=1) + "\n")
    return run, summary
