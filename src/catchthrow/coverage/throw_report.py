"""The throw-coverage report: reads OUT/pairs.jsonl (coverage.throw_coverage), writes
OUT/throw_coverage.md, one heat map per target height and throw_coverage_summary.json."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from catchthrow.coverage.report import share_panels
from catchthrow.coverage.throw_coverage import summary

PANELS = ("throwable by the oracle", "thrown by the planner", "throwable, not thrown")


def _cell(r: dict) -> tuple[float, float]:
    """(distance, bearing) of a row's target, to the grid's precision (not the trigonometry's)."""
    return round(r["distance_m"], 3), round(r["bearing_deg"], 3)


def _shares(rows: list[dict]) -> tuple[list, list, list[np.ndarray]]:
    ds = sorted({_cell(r)[0] for r in rows})
    bs = sorted({_cell(r)[1] for r in rows})
    n, feasible, thrown, missed = (np.zeros((len(ds), len(bs))) for _ in range(4))
    for r in rows:
        d, b = _cell(r)
        i, j = ds.index(d), bs.index(b)
        n[i, j] += 1
        feasible[i, j] += r["oracle"] == "throwable"
        thrown[i, j] += r["planner"] == "thrown"
        missed[i, j] += r["label"] == "planner"
    return ds, bs, [feasible / n, thrown / n, missed / n]


def heat_map(rows: list[dict], height_m: float, out_png: Path) -> Path:
    ds, bs, shares = _shares(rows)
    return share_panels(
        shares, [f"{title} (plane {height_m:g} m)" for title in PANELS], bs, ds,
        "target bearing from the launcher line (deg)", "target distance from the base (m)", out_png,
    )


def _line(name: str, s: dict) -> str:
    share = "—" if s["planner_share_of_feasible"] is None else f"{s['planner_share_of_feasible']:.1%}"
    lab = s["labels"]
    return (f"| {name} | {s['pairs']} | {s['oracle_feasible']} ({s['oracle_share']:.0%}) | {share} | "
            f"{lab['planner']} | {lab['physics']} | {lab['oracle_miss']} |")


def write_throw_coverage_report(out_dir: str | Path) -> Path:
    out = Path(out_dir)
    rows = [json.loads(line) for line in (out / "pairs.jsonl").read_text().splitlines() if line]
    whole = summary(rows)
    heights = sorted({r["height_m"] for r in rows})
    lines = [
        "# Throw coverage", "",
        "Each (catch state, target) pair: can any throw land there (the throw oracle), and does the planner "
        "(`uct_online`, the target given at run time) throw? Labels: `planner` = the planner refuses where the "
        "oracle has a throw; `physics` = neither finds one; `oracle_miss` = the planner throws where the "
        "oracle found none.", "",
        "| targets | pairs | oracle: throwable | planner: thrown, of those | planner refuses, oracle throws | "
        "neither | planner only |",
        "|---|---|---|---|---|---|---|",
        _line("all", whole),
    ]
    for z in heights:
        lines.append(_line(f"plane {z:g} m", summary([r for r in rows if r["height_m"] == z])))
    near = [r for r in rows if abs(r["bearing_deg"]) <= 30.0 + 1e-9]
    lines.append(_line("bearing within ±30°", summary(near)))
    lines.append("")
    for z in heights:
        png = heat_map([r for r in rows if r["height_m"] == z], z, out / f"throw_coverage_plane_{z:g}m.png")
        lines += [f"![plane {z:g} m]({png.name})", ""]
    misses = [r for r in rows if r["label"] == "planner"]
    if misses:
        lines += ["## Pairs the oracle throws and the planner refuses", "",
                  "| target (m) | catch state | oracle's throw | margin | planner |", "|---|---|---|---|---|"]
        lines += [f"| {[round(x, 3) for x in r['target_m']]} | {r['catch_state']} | {r['oracle_order']} | "
                  f"{r['oracle_margin']:.3f} | {r['planner']} |" for r in misses]
        lines.append("")
    path = out / "throw_coverage.md"
    path.write_text("\n".join(lines) + "\n")
    (out / "throw_coverage_summary.json").write_text(json.dumps(whole, indent=2) + "\n")
    return path
