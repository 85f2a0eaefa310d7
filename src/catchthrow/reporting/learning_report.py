"""The learning curve of `catchthrow learn`: landing error against ball
index, with the landing correction and without it, on the same seeds; and
its table. Reads the run directories only (runner/learning.py writes them,
and runner/stream_run.py a stream's, with `--learn` or without)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from catchthrow.reporting.figure_parts import new_figure, save
from catchthrow.runner.rundir import RunDir

FIRST_BALLS = 10  # the balls 1–10 ...
LAST_BALLS = 20  # ... against balls 31–50 (the last 20)


# A stream without `--learn` records no learning entry: nothing learned.
_NOT_LEARNING = {"estimate_along_across_m": [0.0, 0.0], "learned_from": 0, "gated": 0}


def _ball(record) -> int:
    learning = record.extras.get("learning")
    return int(learning["ball"] if learning is not None else record.extras["stream_ball"])


def _by_ball(run_dir) -> list:
    return sorted(RunDir(run_dir).trial_records(), key=_ball)


def ball_errors_m(run_dir, records=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ball index, landing error (NaN: no landing), on target) of a learning run, by ball."""
    records = _by_ball(run_dir) if records is None else records
    ball = np.array([_ball(r) for r in records])
    error = np.array([np.nan if r.landing_error_m is None else r.landing_error_m for r in records])
    success = np.array([bool(r.success) for r in records])
    return ball, error, success


def summary(run_dir) -> dict:
    """Median landing error of the first and of the last balls (thrown ones), success rate, the estimate learned."""
    records = _by_ball(run_dir)
    ball, error, success = ball_errors_m(run_dir, records)
    first, last = error[:FIRST_BALLS], error[-LAST_BALLS:] if len(error) >= FIRST_BALLS + LAST_BALLS else error[:0]
    final = records[-1].extras.get("learning", _NOT_LEARNING)
    return {
        "balls": len(ball),
        "success": float(np.mean(success)) if len(success) else float("nan"),
        "median_first_mm": float(np.nanmedian(first) * 1e3) if np.isfinite(first).any() else float("nan"),
        "median_last_mm": float(np.nanmedian(last) * 1e3) if np.isfinite(last).any() else float("nan"),
        "estimate_mm": [1e3 * v for v in final["estimate_along_across_m"]],
        "learned_from": final["learned_from"],
        "gated": final["gated"],
    }


def draw_learning_curve(curves: dict[str, Path], out_png, *, title: str, tolerance_m: float) -> Path:
    """Landing error against ball index, one line per run (label → run directory)."""
    fig = new_figure((7.0, 3.6))
    ax = fig.add_subplot(1, 1, 1)
    for (label, run_dir), colour in zip(curves.items(), ("tab:blue", "tab:grey", "tab:green", "tab:red"), strict=False):
        ball, error, _ = ball_errors_m(run_dir)
        ax.plot(ball + 1, error * 1e3, "o-", ms=3, lw=1, color=colour, label=label)
    ax.axhline(tolerance_m * 1e3, color="0.5", ls="--", lw=1, label=f"success radius {tolerance_m * 1e3:.0f} mm")
    ax.set_xlabel("ball")
    ax.set_ylabel("landing error (mm)")
    ax.set_ylim(bottom=0)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return save(fig, out_png)


def learning_table(curves: dict[str, Path]) -> str:
    """A markdown table of the runs' summaries."""
    rows = [
        f"| run | balls | on target | median error, balls 1–{FIRST_BALLS} | median error, last {LAST_BALLS} "
        "| residual learned (along, across) | reports learned / gated |",
        "|---|---|---|---|---|---|---|",
    ]
    for label, run_dir in curves.items():
        s = summary(run_dir)
        est = ", ".join(f"{v:+.1f}" for v in s["estimate_mm"])
        rows.append(
            f"| {label} | {s['balls']} | {s['success'] * 100:.0f} % | {s['median_first_mm']:.1f} mm "
            f"| {s['median_last_mm']:.1f} mm | ({est}) mm | {s['learned_from']} / {s['gated']} |"
        )
    return "\n".join(rows) + "\n"
