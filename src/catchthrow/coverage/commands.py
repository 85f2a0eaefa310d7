"""What `catchthrow feasibility`, `coverage`, `throw-coverage` and the
experiment's up-front report do once their flags are checked (cli.py), and
the coverage grids' flags."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

# The coverage grid's flags: (field, unit, allowed range) — the launcher's own ranges.
COVERAGE_AXES = {
    "--muzzle_heights_m": ("muzzle_heights_m", "m", 0.2, 3.0),
    "--speeds_mps": ("speeds_mps", "m/s", 0.5, 30.0),
    "--elevations_deg": ("elevations_deg", "deg", -30.0, 80.0),
    "--azimuths_deg": ("azimuths_deg", "deg", -45.0, 45.0),
}
THROW_AXES = {
    "--distances_m": ("distances_m", "m", 0.3, 6.0),
    "--bearings_deg": ("bearings_deg", "deg", -180.0, 180.0),
    "--heights_m": ("heights_m", "m", 0.0, 2.0),
}


def grid_values(flag: str, text: str) -> tuple[float, ...]:
    """A grid flag's comma-separated values; ValueError naming the flag and its allowed range."""
    _, unit, lo, hi = {**COVERAGE_AXES, **THROW_AXES}[flag]
    try:
        values = tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise ValueError(f"{flag}: {text!r} is not a comma-separated list of numbers") from None
    if not values or any(not lo <= v <= hi for v in values) or len(set(values)) != len(values):
        raise ValueError(f"{flag}: {text!r} is out of range (allowed: distinct values from {lo:g} to {hi:g} {unit})")
    return values


def grid_flags(args, axes) -> dict[str, tuple[float, ...]]:
    """The grid flags given on the command line: field → values."""
    return {field: grid_values(flag, getattr(args, field)) for flag, (field, *_) in axes.items()
            if getattr(args, field) is not None}


def feasibility_command(scenario, *, starts: int, json_path: str | None, launches: int) -> int:
    """The release speed floor for the scenario's target, then the two oracles on a sample of its launches."""
    from catchthrow.coverage.preflight import cached_preflight
    from catchthrow.planning.release import min_speed_release

    target = scenario.target_position_m()
    base = scenario.base_position_m()
    best, solutions = min_speed_release(base, scenario.landing_aim_m(), starts=starts, seed=scenario.random_seed)
    distance = float(np.hypot(*(target[:2] - base[:2])))
    where = ("given at run time (target.throw_to_m)" if scenario.target.throw_to_m else
             f"{scenario.target.distance_m:.2f} m from the {scenario.target.reference}")
    print(f"scenario            {scenario.name}")
    print(f"robot base          {base.round(3).tolist()} m")
    print(f"target              {target.round(3).tolist()} m ({distance:.3f} m from the base, {where})")
    result: dict = {"scenario": scenario.name}
    if best is None:
        print("feasible            no: no release state within the position limits lands on the target")
        result["feasible"] = False
    else:
        feasible = best.speed_fraction <= 1.0
        print(f"min speed fraction  {best.speed_fraction * 100:.1f} % of rated joint speed "
              f"(over {len(solutions)} converged starts of {starts})")
        print(f"release height      {best.release_height_m:.3f} m")
        print(f"release angle       {best.release_elevation_deg:.1f} deg above horizontal")
        print(f"release speed       {best.release_speed_mps:.3f} m/s")
        print(f"release point       {np.round(best.p_r_m, 3).tolist()} m")
        print(f"landing error       {best.landing_error_m * 1000:.3f} mm (eq. 11)")
        print(f"feasible            {'yes' if feasible else 'no: needs more than the rated joint speed'}")
        result.update({"feasible": feasible, **best.to_dict()})
    if launches:
        pre = cached_preflight(scenario, list(range(scenario.random_seed, scenario.random_seed + launches)))
        for line in pre.lines():
            print(line)
        result["preflight"] = pre.to_dict()
    if json_path:
        Path(json_path).write_text(json.dumps(result, indent=2))
    return 0


def print_preflight(scenario, seeds, *, force: bool, out=None) -> None:
    """The experiment's up-front report, before any trial; none for a target no release state
    reaches, which the experiment refuses in one line (unless `force`)."""
    import sys

    from catchthrow.coverage.preflight import cached_preflight
    from catchthrow.planning.design import load_design

    if not force and load_design(scenario).fixed_release is None:
        return

    for line in cached_preflight(scenario, seeds).lines():
        print(f"catchthrow experiment: {line}", file=out or sys.stderr, flush=True)


def throw_coverage_command(scenario, out: Path, *, catch_states: int, workers: int, distances_m=None,
                           bearings_deg=None, heights_m=None) -> int:
    from catchthrow.coverage.throw_coverage import ThrowCoverageGrid, run_throw_coverage, summary
    from catchthrow.coverage.throw_report import write_throw_coverage_report

    given = {k: tuple(v) for k, v in (("distances_m", distances_m), ("bearings_deg", bearings_deg),
                                       ("heights_m", heights_m)) if v is not None}
    grid = ThrowCoverageGrid(catch_states=catch_states, **given)
    path = run_throw_coverage(scenario, grid, out, workers=workers)
    rows = [json.loads(line) for line in path.read_text().splitlines() if line]
    s = summary(rows)
    share = "—" if s["planner_share_of_feasible"] is None else f"{s['planner_share_of_feasible']:.1%}"
    print(f"throw coverage: {s['pairs']} pairs, {s['oracle_feasible']} throwable by the oracle, "
          f"planner throws {share} of those")
    print(f"wrote {write_throw_coverage_report(out)}")
    return 0


def coverage_command(scenario, grid_values: dict, out: Path, *, workers: int | None) -> int:
    """`catchthrow coverage`: the catch planner against the catch oracle (ValueError: a run that cannot start)."""
    from catchthrow.coverage.grid import CoverageGrid, run_coverage
    from catchthrow.coverage.report import write_coverage_report
    from catchthrow.runner.experiment import ExperimentError

    try:
        summaries = run_coverage(scenario, CoverageGrid(**grid_values), out, workers=workers)
    except ExperimentError as e:
        raise ValueError(str(e)) from None
    for summary in summaries:
        print(summary)
    print(f"wrote {write_coverage_report(out, scenario.perception.mode)}")
    return 0


def add_coverage_parsers(sub, *, scenario_flags, run) -> None:
    """The `coverage` and `throw-coverage` subcommands (`run`: name → the cli's command function)."""
    coverage_axes, throw_axes = COVERAGE_AXES, THROW_AXES
    p = sub.add_parser("coverage", help="the catch planner against the catchability oracle over a launcher grid")
    scenario_flags(p)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    for flag, (field, unit, lo, hi) in coverage_axes.items():
        p.add_argument(flag, dest=field, default=None,
                       help=f"comma-separated values, {lo:g} to {hi:g} {unit} (default: the grid of docs/coverage.md)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--out", required=True, help="output directory (one run directory per muzzle height)")
    p.set_defaults(func=run["coverage"])

    p = sub.add_parser("throw-coverage", help="the throw planner against the throw oracle over a grid of targets")
    scenario_flags(p)
    for flag, (field, unit, lo, hi) in throw_axes.items():
        p.add_argument(flag, dest=field, default=None,
                       help=f"comma-separated values, {lo:g} to {hi:g} {unit} (default: docs/throw-coverage.md's)")
    p.add_argument("--catch_states", type=int, default=6, help="catch states of the design (default 6)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default 1)")
    p.add_argument("--out", required=True, help="output directory")
    p.set_defaults(func=run["throw-coverage"])
