"""Trial throughput: trials per minute through the experiment runner, per planner and perception.

Usage: python benchmarks/throughput.py [--trials 8] [--workers 2] [--scenario_name default]

Runs `run_experiment` into a fresh temporary directory for each planner and
prints trials/min (wall clock, pool start-up included), the mean wall time
per trial, and the real-time factor (simulated time / wall time per trial).
"""

import argparse
import tempfile
import time
from pathlib import Path

from catchthrow.config import load_scenario, with_overrides
from catchthrow.reporting import stats
from catchthrow.runner.experiment import load_records, run_experiment


def _simulated_s(record) -> float | None:
    """The last simulated instant a record mentions (landing, phase end or FSM entry)."""
    times = [(record.get("landing") or {}).get("t_s")]
    times += [p.get("t_end_s") for p in record.get("phases") or []]
    times += [f.get("t_s") for f in record.get("fsm") or []]
    times = [t for t in times if t is not None]
    return max(times) if times else None


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--trials", type=int, default=8)
    ap.add_argument("--workers", type=int, default=None, help="default: all cores")
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--base_seed", type=int, default=300)
    args = ap.parse_args()
    base = load_scenario(scenario_name=args.scenario_name)
    print(f"scenario {base.name}, {args.trials} trials, workers {args.workers or 'all cores'}")
    print(f"{'planner':<12} {'mode':<10} {'perception':<13} {'trials/min':>10} {'wall/trial':>11} {'RTF':>6}")
    for planner, mode in (("uct", "camera"), ("uct", "ground_truth"), ("sequential", "camera")):
        scenario = with_overrides(base, throw={"planner": planner}, perception={"mode": mode})
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_experiment(
                scenario,
                trials=args.trials,
                base_seed=args.base_seed,
                workers=args.workers,
                out_dir=Path(tmp),
                progress=False,
                save_traces=False,
            )
            elapsed_s = time.perf_counter() - t0
            records = load_records(tmp)
        wall = stats.mean(r.get("wall_time_s") for r in records)
        rtf = stats.mean(
            _simulated_s(r) / r["wall_time_s"] for r in records if _simulated_s(r) and r.get("wall_time_s")
        )
        print(
            f"{planner:<12} {scenario.simulation.fidelity:<10} {scenario.perception.mode:<13} "
            f"{len(records) / elapsed_s * 60:>10.1f} {wall:>9.2f} s {rtf:>6.2f}"
        )


if __name__ == "__main__":
    main()
