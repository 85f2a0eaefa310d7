"""A throughput sweep's table and figure, read from its streams' run
directories (runner/stream_run.py writes each one's stream_summary.json):
per planner (and return motion), the success rate and the balls per
minute on target against the launch rate."""

from __future__ import annotations

import json
from pathlib import Path

from catchthrow.reporting.figure_parts import new_figure, save
from catchthrow.runner.stream_run import STREAM_SUMMARY_FILE


def read_summaries(run_dirs) -> list[dict]:
    """Each stream's summary, in the order given."""
    return [json.loads((Path(d) / STREAM_SUMMARY_FILE).read_text()) for d in run_dirs]


def _series_label(s: dict) -> str:
    label = s["planner"] if s["return_motion"] == "direct" else f"{s['planner']} (stop at ready)"
    if s.get("sort_apart_m"):
        label += f", two bins {s['sort_apart_m']:g} m apart"
    if s.get("perception", "camera") != "camera":
        label += f", {s['perception'].replace('_', ' ')}"
    return label


def throughput_table(summaries: list[dict]) -> str:
    """A markdown table, one row per stream, by series then by interval."""
    rows = [
        "| planner | Δ (s) | launched / min | balls | caught | on target | success | on target / min "
        "| median landing error | failures |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for s in sorted(summaries, key=lambda s: (_series_label(s), s["interval_s"])):
        err = "—" if s["landing_error_median_m"] is None else f"{s['landing_error_median_m'] * 1e3:.1f} mm"
        failures = ", ".join(f"{k} {v}" for k, v in s["failures"].items()) or "—"
        rows.append(
            f"| {_series_label(s)} | {s['interval_s']:g} | {s['launched_per_min']:.1f} | {s['balls']} | {s['caught']} "
            f"| {s['on_target']} | {100 * s['success_rate']:.0f} % | **{s['on_target_per_min']:.1f}** | {err} "
            f"| {failures} |"
        )
    return "\n".join(rows) + "\n"


def draw_throughput(summaries: list[dict], out_png, *, title: str) -> Path:
    """Success rate against launch rate (left) and balls per minute on target against launch rate (right)."""
    fig = new_figure((9.0, 3.6))
    ax_success, ax_rate = fig.add_subplot(1, 2, 1), fig.add_subplot(1, 2, 2)
    series: dict[str, list[dict]] = {}
    for s in summaries:
        series.setdefault(_series_label(s), []).append(s)
    for label, points in sorted(series.items()):
        points = sorted(points, key=lambda s: s["launched_per_min"])
        x = [s["launched_per_min"] for s in points]
        ax_success.plot(x, [100 * s["success_rate"] for s in points], "o-", ms=4, lw=1, label=label)
        ax_rate.plot(x, [s["on_target_per_min"] for s in points], "o-", ms=4, lw=1, label=label)
    top = max((s["launched_per_min"] for s in summaries), default=60.0)
    ax_rate.plot([0, top], [0, top], color="0.6", ls="--", lw=1, label="every ball on target")
    ax_success.set_xlabel("balls launched per minute")
    ax_success.set_ylabel("success (%)")
    ax_success.set_ylim(0, 105)
    ax_rate.set_xlabel("balls launched per minute")
    ax_rate.set_ylabel("balls on target per minute")
    ax_rate.set_ylim(bottom=0)
    for ax in (ax_success, ax_rate):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save(fig, out_png)
