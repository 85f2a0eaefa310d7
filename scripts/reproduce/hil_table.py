"""docs/hardware.md's tables from run directories: in-process runs (`catchthrow experiment`) and
hardware-in-the-loop runs (`catchthrow hil`), one row each, on the seeds they share.

    python scripts/reproduce/hil_table.py RUN_DIR [RUN_DIR ...]

A `hil` run adds: the station's achieved real-time rate, the controller's compute per 5 ms tick
(p50 over all ticks is not kept: the median of the trials' p50s, and the largest p99), deadline
misses over all ticks, catch plans that came back too late, and the trials in which the real
iiwa driver would have aborted on external torque.
"""

from __future__ import annotations

import collections
import json
import sys
from pathlib import Path

import numpy as np

from catchthrow.runner.rundir import RunDir


def row(path: Path) -> dict:
    run = RunDir(path)
    records = run.trial_records()
    out = {"run": path.name, "n": len(records), "success": sum(r.success for r in records),
           "caught": sum(r.caught for r in records)}
    errors = [r.landing_error_m for r in records if r.landing_error_m is not None]
    out["landing_mm"] = f"{np.median(errors) * 1e3:.1f}" if errors else "—"
    reasons = collections.Counter(r.failure.reason.value for r in records if r.failure is not None)
    out["failures"] = ", ".join(f"{k} {v}" for k, v in reasons.most_common())
    hil = path / "hil.jsonl"
    if hil.exists():
        rows = [json.loads(line) for line in hil.read_text().splitlines() if line.strip()]
        stats = [h["controller"] for h in rows if h.get("controller")]
        summary = json.loads((path / "hil_summary.json").read_text())
        settings = json.loads((path / "hil.json").read_text())
        out["station"] = f"{settings['realtime_rate']:g} → {summary['realtime_rate_achieved']:.2f}"
        out["wsg_period_ms"] = f"{settings['wsg_period_s'] * 1e3:g} ({settings['wsg_schedule']})"
        out["tick_ms"] = (f"{np.median([s['tick_compute_ms_p50'] for s in stats]):.2f} / "
                          f"{max(s['tick_compute_ms_p99'] for s in stats):.2f}") if stats else "—"
        ticks = sum(s["ticks"] for s in stats)
        out["misses"] = f"{sum(s['deadline_misses'] for s in stats)} / {ticks}"
        out["late_plans"] = f"{sum(s['late_catch_plans'] for s in stats)} / {sum(s['catch_plans'] for s in stats)}"
        out["would_abort"] = sum(h["would_abort"] for h in rows)
    return out


def main(paths: list[str]) -> None:
    rows = [row(Path(p)) for p in paths]
    keys = ["run", "n", "success", "caught", "landing_mm", "station", "wsg_period_ms", "tick_ms", "misses",
            "late_plans", "would_abort", "failures"]
    print("| " + " | ".join(keys) + " |")
    print("|" + "---|" * len(keys))
    for r in rows:
        print("| " + " | ".join(str(r.get(k, "—")) for k in keys) + " |")


if __name__ == "__main__":
    main(sys.argv[1:])
