"""The coverage report: reads a coverage run's records and writes the
summary, the per-cell table and heat maps (oracle-catchable, caught by the
planner, missed though catchable). Reads results only: each muzzle height's
run directory, as typed records (`RunDir.trial_records`), whose `extras`
hold the cell (`coverage_cell`) and the oracle's answer (`oracle`).
"""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

from catchthrow.records import TrialRecord  # noqa: E402
from catchthrow.reporting.stats import wilson_interval  # noqa: E402
from catchthrow.runner.rundir import RunDir  # noqa: E402


def load_records(out_dir: str | Path) -> list[TrialRecord]:
    """Every record of every muzzle height's run (OUT/height_*/), each run's by seed."""
    records = []
    for path in sorted(Path(out_dir).glob("height_*/trials.jsonl")):
        records += RunDir(path.parent).trial_records()
    return records


def coverage_rows(records: list[TrialRecord]) -> list[dict]:
    """One flat row per cell: the launcher, the oracle, the planner."""
    rows = []
    for r in records:
        cell, oracle = r.extras.get("coverage_cell"), r.extras.get("oracle")
        if cell is None or oracle is None:
            continue
        rows.append({
            **cell,
            "seed": r.seed,
            "oracle": oracle["reason"],
            "oracle_catchable": bool(oracle["catchable"]),
            "oracle_margin_s": None if oracle["best"] is None else oracle["best"]["margin_s"],
            "caught": r.caught,
            "success": r.success,
            "planner_failure": r.failure_reason,
            "t_usable_prediction_s": None if r.perception_metrics is None else r.perception_metrics.t_usable_prediction_s,
        })
    return rows


def label_mismatch(row: dict) -> str | None:
    """Where the planner's label contradicts the oracle (None: consistent)."""
    reason = row["planner_failure"]
    if row["caught"] or reason is None:
        return None
    if reason == "workspace_boundary" and row["oracle"] != "no_intercept":
        return f"workspace_boundary, but the oracle has an intercept ({row['oracle']})"
    if reason == "perception_latency" and row["oracle"] == "no_intercept":
        return "perception_latency, but the oracle has no intercept at all"
    if reason == "perception_latency" and row["oracle"] == "catchable":
        return "perception_latency, but the oracle reaches an intercept in time after the first prediction"
    return None


def summary(rows: list[dict]) -> dict:
    catchable = [r for r in rows if r["oracle_catchable"]]
    caught_of_catchable = sum(r["caught"] for r in catchable)
    return {
        "launches": len(rows),
        "oracle_catchable": len(catchable),
        "caught": sum(r["caught"] for r in rows),
        "caught_of_catchable": caught_of_catchable,
        "catch_rate_on_catchable": caught_of_catchable / len(catchable) if catchable else float("nan"),
        "caught_not_catchable": sum(r["caught"] and not r["oracle_catchable"] for r in rows),
        "label_mismatches": sum(label_mismatch(r) is not None for r in rows),
    }


def marginal(rows: list[dict], x: str, y: str) -> tuple[list, list, np.ndarray, np.ndarray, np.ndarray]:
    """(xs, ys, oracle-catchable share, caught share, missed-though-catchable share) per (y, x) cell."""
    xs = sorted({r[x] for r in rows})
    ys = sorted({r[y] for r in rows})
    shape = (len(ys), len(xs))
    n, catchable, caught, missed = (np.zeros(shape) for _ in range(4))
    for r in rows:
        i, j = ys.index(r[y]), xs.index(r[x])
        n[i, j] += 1
        catchable[i, j] += r["oracle_catchable"]
        caught[i, j] += r["caught"]
        missed[i, j] += r["oracle_catchable"] and not r["caught"]
    with np.errstate(invalid="ignore", divide="ignore"):
        return xs, ys, catchable / n, caught / n, missed / n


HEAT_MAPS = (("elevation_deg", "azimuth_deg"), ("speed_mps", "muzzle_height_m"))
PANELS = ("catchable by the oracle", "caught by the planner", "catchable, not caught")


def share_panels(shares, titles, xs, ys, xlabel: str, ylabel: str, out_png: Path) -> Path:
    """Three panels of shares over (xs, ys) (each (len(ys), len(xs)), in [0, 1]), the last in
    reds (what was missed), each cell labelled with its share; saved to out_png."""
    fig = Figure(figsize=(13, 4))
    FigureCanvasAgg(fig)
    for k, (title, share) in enumerate(zip(titles, shares, strict=True)):
        ax = fig.add_subplot(1, 3, k + 1)
        image = ax.imshow(share, origin="lower", vmin=0.0, vmax=1.0, cmap="Reds" if k == 2 else "viridis", aspect="auto")
        for i in range(len(ys)):
            for j in range(len(xs)):
                if np.isfinite(share[i, j]):
                    ax.text(j, i, f"{share[i, j]:.0%}", ha="center", va="center", fontsize=7,
                            color="white" if (share[i, j] < 0.5) != (k == 2) else "black")
        ax.set_xticks(range(len(xs)), [f"{v:g}" for v in xs])
        ax.set_yticks(range(len(ys)), [f"{v:g}" for v in ys])
        ax.set_xlabel(xlabel)
        ax.set_ylabel(ylabel)
        ax.set_title(title)
        fig.colorbar(image, ax=ax, fraction=0.046)
    fig.tight_layout()
    out_png = Path(out_png)
    fig.savefig(out_png, dpi=110)
    return out_png


def heat_map(rows: list[dict], x: str, y: str, out_png: Path) -> Path:
    """Three panels over (x, y), each cell the share over the other launcher values."""
    xs, ys, *shares = marginal(rows, x, y)
    return share_panels(shares, PANELS, xs, ys, x, y, out_png)


def write_coverage_report(out_dir: str | Path, perception: str) -> Path:
    """coverage.md (summary, mismatched labels, per-cell table) and the heat maps, in out_dir."""
    out_dir = Path(out_dir)
    rows = coverage_rows(load_records(out_dir))
    s = summary(rows)
    lo, hi = wilson_interval(s["caught_of_catchable"], s["oracle_catchable"]) if s["oracle_catchable"] else (0, 0)
    lines = [
        f"# Coverage ({perception})",
        "",
        f"- launches: {s['launches']}",
        f"- catchable by the oracle: {s['oracle_catchable']} ({s['oracle_catchable'] / max(s['launches'], 1):.1%})",
        f"- caught by the planner, of those: {s['caught_of_catchable']} "
        f"({s['catch_rate_on_catchable']:.1%}, 95 % CI {lo:.1%}–{hi:.1%})",
        f"- caught though the oracle says not: {s['caught_not_catchable']}",
        f"- failure labels that contradict the oracle: {s['label_mismatches']}",
        "",
    ]
    for x, y in HEAT_MAPS:
        png = heat_map(rows, x, y, out_dir / f"coverage_{y}_vs_{x}.png")
        lines += [f"![{y} vs {x}]({png.name})", ""]
    mismatched = [(r, why) for r in rows if (why := label_mismatch(r)) is not None]
    if mismatched:
        lines += ["## Labels that contradict the oracle", "", "| muzzle height | speed | elevation | azimuth | seed | |",
                  "|---|---|---|---|---|---|"]
        lines += [f"| {r['muzzle_height_m']:g} m | {r['speed_mps']:g} m/s | {r['elevation_deg']:g}° | "
                  f"{r['azimuth_deg']:g}° | {r['seed']} | {why} |" for r, why in mismatched]
        lines.append("")
    lines += ["## Every launch", "", "| muzzle height | speed | elevation | azimuth | oracle | margin | planner |",
              "|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["muzzle_height_m"], r["speed_mps"], r["elevation_deg"], r["azimuth_deg"])):
        margin = "—" if r["oracle_margin_s"] is None else f"{r['oracle_margin_s']:+.3f} s"
        planner = "caught" if r["caught"] else (r["planner_failure"] or "not caught")
        lines.append(f"| {r['muzzle_height_m']:g} m | {r['speed_mps']:g} m/s | {r['elevation_deg']:g}° | "
                     f"{r['azimuth_deg']:g}° | {r['oracle']} | {margin} | {planner} |")
    path = out_dir / "coverage.md"
    path.write_text("\n".join(lines) + "\n")
    (out_dir / "coverage_summary.json").write_text(json.dumps(s, indent=2) + "\n")
    return path
