"""Where a trial's wall time goes: the cost per trial split by phase.

Usage:
    python benchmarks/trial_profile.py [--trials 5] [--seed 300] [--scenario_name default]
                                       [--scenario_text YAML] [--planner uct]

Runs the trials in this process as a trial worker does (`sim.trial.run_trial`,
then the record line and the trace written the way the runner writes them),
after one warm-up trial that loads the design and the imports. Each trial is
run twice: once plainly, for its wall time, and once under cProfile, for the
split. The phases are read off the profile by the functions they consist of:

- build: `sim.diagram.build_diagram` and the Simulator's set-up in `run_trial`
  (since the diagram is built once per process and scenario and reused, about 0
  after the warm-up trial: a worker pays it once);
- render: the camera's point cloud, evaluated by the tracker each frame
  (the render engine and the depth-to-cloud conversion);
- perception fit: segmenting the ball, the sphere fit and the ballistic estimate;
- planning: the catch planner (`plan_catch`) and the throw (`plan_throw`), and
  the release trim of the dynamic fidelity;
- monitor: the simulator's per-step monitor (`SimulationMonitor.__call__`);
- Python systems: the rest of the Python callbacks Drake makes while
  stepping (our LeafSystems' updates and outputs, and what they call:
  kinematics, trajectory evaluation, numpy);
- stepping: what is left of `Simulator.AdvanceTo`: Drake's C++ (the plant,
  the integrator, the scene graph, event dispatch);
- record: building the record after the simulation (`simulated_record`,
  perception metrics, the throw's inverse dynamics audit);
- write: the JSON line and the trace file (`np.savez`), timed plainly.

cProfile slows Python code more than C++, so the split is a profile's view
(the columns in % of the profiled total); the wall time column is the plain
run's. Prints one table: the median over the trials of each phase.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import json
import os
import pstats
import statistics
import tempfile
import time

import numpy as np

from catchthrow.config import load_scenario, with_overrides
from catchthrow.robot import ik
from catchthrow.sim.trial import run_trial

# Phase → the functions (file suffix, function name) whose cumulative time it is.
_CUMULATIVE = {
    "build": [("sim/diagram.py", "build_diagram"), (None, "Initialize")],
    "perception fit": [
        ("perception/ball_estimation.py", "segment_ball"),
        ("perception/ball_estimation.py", "without_stray_points"),
        ("perception/ball_estimation.py", "fit_sphere_center"),
        ("perception/ball_estimation.py", "estimate"),
    ],
    "planning": [
        ("planning/catch.py", "plan_catch"),
        ("planning/throw.py", "plan_throw"),
        ("planning/release_trim.py", "trim_release"),
    ],
    "monitor": [("sim/monitor.py", "__call__")],
    "record": [
        ("sim/record.py", "simulated_record"),
        ("sim/trial.py", "perception_metrics"),
        ("sim/trial.py", "_throw_dynamics"),
    ],
}
PHASES = ("build", "render", "perception fit", "planning", "monitor", "Python systems", "stepping", "record", "write")


def _matches(key, suffix, name) -> bool:
    """A Python function by file and name, or (suffix None) a bound C++ method by name."""
    filename, _, function = key
    if suffix is None:  # '<built-in method pydrake.systems.analysis.AdvanceTo>'
        return function.startswith("<built-in method ") and function.endswith(f".{name}>")
    return function == name and filename.replace(os.sep, "/").endswith(suffix)


def _cumulative(stats: dict, suffix, name) -> float:
    return sum(v[3] for k, v in stats.items() if _matches(k, suffix, name))


def _render_s(stats: dict) -> float:
    """The point cloud's evaluation inside the tracker's frame processing."""
    total = 0.0
    for key, (_, _, _, _, callers) in stats.items():
        if _matches(key, None, "Eval"):
            for caller, (_, _, _, ct) in callers.items():
                if caller[2] == "_process_frame":
                    total += ct
    return total


def _callbacks_s(stats: dict) -> float:
    """Time in the Python callbacks Drake makes while stepping: every
    catchthrow function called straight from `Simulator.AdvanceTo` (our
    LeafSystems' updates and outputs), the monitor excepted. Callbacks that
    one of them sets off (an input port's Eval computing another system's
    output) are inside its time already and are not counted again."""
    advance = [k for k in stats if _matches(k, None, "AdvanceTo")]
    total = 0.0
    for key, (_, _, _, _, callers) in stats.items():
        path = key[0].replace(os.sep, "/")
        if "/catchthrow/" in path and not path.endswith("sim/monitor.py"):
            total += sum(callers[a][3] for a in advance if a in callers)
    return total


def split(stats: dict) -> dict[str, float]:
    """Seconds per phase (write excluded) from one trial's pstats table."""
    out = {phase: sum(_cumulative(stats, s, n) for s, n in fns) for phase, fns in _CUMULATIVE.items()}
    out["render"] = _render_s(stats)
    callbacks = _callbacks_s(stats)
    out["Python systems"] = max(callbacks - out["render"] - out["perception fit"] - out["planning"], 0.0)
    advance = _cumulative(stats, None, "AdvanceTo")
    out["stepping"] = max(advance - callbacks - out["monitor"], 0.0)
    return out


def _write(out_dir: str, seed: int, result) -> float:
    """The record line and the trace as the runner writes them (seconds)."""
    t0 = time.perf_counter()
    with open(os.path.join(out_dir, "trials.jsonl"), "ab") as f:
        f.write((json.dumps(result.record, sort_keys=True) + "\n").encode())
    np.savez(os.path.join(out_dir, f"trace_{seed}.npz"), **result.trace)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--trials", type=int, default=5)
    ap.add_argument("--seed", type=int, default=300)
    ap.add_argument("--scenario_name", default="default")
    ap.add_argument("--scenario_text", default=None)
    ap.add_argument("--planner", default=None)
    args = ap.parse_args()
    scenario = load_scenario(scenario_name=args.scenario_name, scenario_text=args.scenario_text)
    if args.planner:
        scenario = with_overrides(scenario, throw={"planner": args.planner})
    run_trial(scenario, args.seed)  # warm-up: design, imports, caches
    rows = []
    with tempfile.TemporaryDirectory(prefix="trial_profile_") as out_dir:
        for seed in range(args.seed, args.seed + args.trials):
            # Each run of a seed solves its catch IKs as a first run does: a
            # worker runs a seed once, and the IK answers a repeated solve
            # from the ones made (robot/ik.py).
            ik.forget_solves()
            t0 = time.perf_counter()
            result = run_trial(scenario, seed)
            wall = time.perf_counter() - t0
            write_s = _write(out_dir, seed, result)
            ik.forget_solves()
            profiler = cProfile.Profile()
            profiler.enable()
            run_trial(scenario, seed)
            profiler.disable()
            stats = pstats.Stats(profiler, stream=io.StringIO()).stats
            profiled_total = sum(v[2] for v in stats.values())
            phases = split(stats)
            rows.append({"wall": wall, "write": write_s, "profiled": profiled_total, **phases})
    med = {k: statistics.median(r[k] for r in rows) for k in rows[0]}
    print(f"scenario {scenario.name}, perception {scenario.perception.mode}, planner {scenario.throw.planner}, "
          f"fidelity {scenario.simulation.fidelity}: {args.trials} trials from seed {args.seed}")
    print(f"wall time per trial (plain run, median): {med['wall']:.3f} s; under cProfile {med['profiled']:.3f} s")
    print(f"{'phase':<16} {'profiled s':>10} {'% of profiled':>14}")
    for phase in PHASES:
        value = med[phase]
        share = "" if phase == "write" else f"{100 * value / med['profiled']:13.1f}%"
        print(f"{phase:<16} {value:10.4f} {share:>14}" + ("   (plain)" if phase == "write" else ""))
    accounted = sum(med[p] for p in PHASES if p != "write")
    print(f"{'(accounted)':<16} {accounted:10.4f} {100 * accounted / med['profiled']:13.1f}%")


if __name__ == "__main__":
    main()
