"""The throughput sweep of docs/stream.md: streams of --balls balls on the
default geometry (dynamic fidelity, camera), for each planner and launch
interval, on the same launches (seeds 300…), and at Δ = 1.0 s the same
stream sorting into two bins 0.5 m apart and with ground truth; then the
table and figure.

    python scripts/reproduce/stream_throughput.py --out runs/stream_sweep [--balls 50] [--workers 2]

Each stream is a run directory under OUT/cells/; `--report_only` writes the
table and figure again from them.
"""

from __future__ import annotations

import argparse
from pathlib import Path

INTERVALS_S = (0.8, 0.9, 1.0, 1.2, 1.5)
SERIES = (("uct", "direct"), ("uct_online", "direct"), ("sequential", "direct"), ("uct_online", "ready"))
# (planner, return motion, Δ, perception, sort_apart_m) beside the series.
EXTRA_CELLS = (("uct_online", "direct", 1.0, "camera", 0.5), ("uct_online", "direct", 1.0, "ground_truth", 0.0))


def _cell(planner: str, return_motion: str, interval_s: float, perception: str, sort_apart_m: float, balls: int,
          out_dir: str) -> str:
    from catchthrow.config import load_scenario, with_overrides
    from catchthrow.runner.stream_run import run_stream_into
    from catchthrow.sim.stream import StreamSettings

    scenario = with_overrides(
        load_scenario(scenario_name="default"),
        throw={"planner": planner}, simulation={"fidelity": "dynamic"}, perception={"mode": perception},
    )
    settings = StreamSettings(balls=balls, interval_s=interval_s, return_motion=return_motion, first_seed=300,
                              sort_apart_m=sort_apart_m)
    run_stream_into(scenario, settings, out_dir)
    return out_dir


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--balls", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--report_only", action="store_true")
    ap.add_argument("--docs", default="docs", help="where stream.md's table and figure go (default docs/)")
    args = ap.parse_args()
    out = Path(args.out)
    specs = [(planner, motion, dt, "camera", 0.0) for planner, motion in SERIES for dt in INTERVALS_S]
    specs += list(EXTRA_CELLS)
    cells = {
        spec: out / "cells" / (f"{spec[0]}_{spec[1]}_{spec[2]:g}s_{spec[3]}" + (f"_sort{spec[4]:g}m" if spec[4] else ""))
        for spec in specs
    }
    if not args.report_only:
        from catchthrow.runner.pool import run_each

        todo = [(*spec, args.balls, str(d)) for spec, d in cells.items() if not (d / "stream_summary.json").exists()]
        run_each(_cell, todo, args.workers, report=lambda done: print(f"wrote {done}", flush=True))
    from catchthrow.reporting.stream_report import draw_throughput, read_summaries, throughput_table

    summaries = read_summaries([d for d in cells.values() if (d / "stream_summary.json").exists()])
    docs = Path(args.docs)
    (docs / "stream").mkdir(parents=True, exist_ok=True)
    png = draw_throughput(summaries, docs / "stream" / "throughput.png",
                          title=f"default geometry, dynamic, camera, {args.balls} balls per stream")
    (docs / "stream" / "throughput.md").write_text(throughput_table(summaries))
    print(f"wrote {png} and {docs / 'stream' / 'throughput.md'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
