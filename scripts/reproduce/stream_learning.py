"""The learning streams of docs/stream.md: 50 balls 1.2 s apart in one
simulation (default geometry, dynamic, camera, uct_online), with `--learn`
and without, with drag, with drag and 30 rad/s of backspin, and in still
air (the conditions of scripts/reproduce/learning.sh: the throw planned by
eq. 11, gravity alone; with drag the tracker models it, not the spin); then
the learning curves and the table.

    python scripts/reproduce/stream_learning.py --out runs/stream_learning [--balls 50] [--workers 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

# (label, scenario text): the flight conditions; the planner's model has no drag in any of them.
CONDITIONS = (
    ("drag", "flight: {drag: true}\nperception: {model_drag: true}"),
    ("drag and backspin", "flight: {drag: true, magnus: true, spin_radps: [0.0, 30.0, 0.0]}\n"
                          "perception: {model_drag: true}"),
    ("still air", ""),
)
RUNS = {"with correction": True, "without": False}


def _stream(flight_text: str, learn: bool, balls: int, out_dir: str) -> str:
    from catchthrow.config import load_scenario
    from catchthrow.runner.stream_run import run_stream_into
    from catchthrow.sim.stream import StreamSettings

    text = "simulation: {fidelity: dynamic}\nthrow: {planner: uct_online}\n" + flight_text
    run_stream_into(load_scenario(scenario_text=text), StreamSettings(balls=balls, interval_s=1.2, learn=learn), out_dir)
    return out_dir


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", required=True)
    ap.add_argument("--balls", type=int, default=50)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--docs", default="docs")
    args = ap.parse_args()
    out = Path(args.out)
    dirs = {(c, r): out / c.replace(" ", "_") / ("corrected" if learn else "uncorrected")
            for c, _ in CONDITIONS for r, learn in RUNS.items()}
    from catchthrow.runner.pool import run_each

    texts = dict(CONDITIONS)
    todo = [(texts[c], RUNS[r], args.balls, str(d)) for (c, r), d in dirs.items() if not (d / "stream_summary.json").exists()]
    run_each(_stream, todo, args.workers, report=lambda done: print(f"wrote {done}", flush=True))

    from catchthrow.reporting.learning_report import draw_learning_curve, learning_table

    docs = Path(args.docs) / "stream"
    docs.mkdir(parents=True, exist_ok=True)
    tables = []
    for condition, _ in CONDITIONS:
        curves = {r: dirs[(condition, r)] for r in RUNS}
        name = condition.replace(" ", "_")
        draw_learning_curve(curves, docs / f"learning_{name}.png", tolerance_m=0.041,
                            title=f"one stream of {args.balls} balls 1.2 s apart, {condition}; uct_online, camera")
        tables.append(f"**{condition}**\n\n" + learning_table(curves))
    (docs / "learning.md").write_text("\n".join(tables))
    print(f"wrote {docs / 'learning.md'} and the curves")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
