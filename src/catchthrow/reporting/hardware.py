"""The report's "Hardware in the loop" section, for a run `catchthrow hil` or
`catchthrow station` made: what the real robot would have done, from the
station's `hil.jsonl` and `hil_summary.json` (nothing is recomputed)."""

from __future__ import annotations

import json

import numpy as np

from catchthrow.runner.rundir import RunDir

HIL_FILE = "hil.jsonl"
HIL_SUMMARY_FILE = "hil_summary.json"


def hardware_section(run: RunDir) -> list[str]:
    path = run.file(HIL_FILE)
    if not path.exists():
        return []
    rows = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    if not rows:
        return []
    summary = json.loads(run.file(HIL_SUMMARY_FILE).read_text()) if run.file(HIL_SUMMARY_FILE).exists() else {}
    n = len(rows)
    aborts = [r for r in rows if r["would_abort"]]
    peak = np.max(np.array([r["external_torque_peak_nm"] for r in rows]), axis=0)
    trip = np.array(rows[0]["external_torque_trip_nm"])
    stats = [r["controller"] for r in rows if r.get("controller")]
    lines = [
        "## Hardware in the loop",
        "",
        "The station (simulated iiwa behind Drake's `SimIiwaDriver`, WSG 50 driver, launcher, motion capture) and "
        "the controller ran as two processes on an LCM bus (docs/hardware.md).",
        "",
        f"- Station real-time rate: {summary.get('realtime_rate_achieved', float('nan')):.2f} achieved "
        f"(target {summary.get('realtime_rate_target', float('nan')):g}).",
        f"- External torque against the iiwa driver's trip levels: the real driver would have aborted in "
        f"{len(aborts)} of {n} trials"
        + (f" (joints {sorted({j for r in aborts for j in r['tripped_joints']})})" if aborts else "") + ".",
        "- Peak external torque by joint over the run (Nm): "
        + ", ".join(f"{p:.1f}/{t:.0f}" for p, t in zip(peak, trip, strict=True)) + " (peak/trip).",
        f"- Controller lost mid-trial: {sum(r['controller_lost'] for r in rows)} of {n}.",
    ]
    if stats:
        p99 = [s["tick_compute_ms_p99"] for s in stats if s["tick_compute_ms_p99"] is not None]
        p50 = [s["tick_compute_ms_p50"] for s in stats if s["tick_compute_ms_p50"] is not None]
        lines += [
            f"- Controller compute per 5 ms tick: median of the trials' p50 {np.median(p50):.2f} ms, "
            f"worst trial's p99 {max(p99):.2f} ms; deadline misses {sum(s['deadline_misses'] for s in stats)} "
            f"in {sum(s['ticks'] for s in stats)} ticks.",
            f"- Catch plans: {sum(s['catch_plans'] for s in stats)} used, {sum(s['late_catch_plans'] for s in stats)} "
            "came back too late to use.",
        ]
    return lines + [""]
