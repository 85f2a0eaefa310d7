"""Same records before and after a change meant to keep behaviour.

Runs a fixed set of seeded trials through the CLI (which is stable across
refactors), or compares two such sets field for field, apart from wall-clock
fields and fields added on purpose, and each trial's trace array for array.

    # before the change (e.g. in a clone at the old commit):
    python scripts/dev/compare_records.py record --out /tmp/records_before
    # after it:
    python scripts/dev/compare_records.py record --out /tmp/records_after
    python scripts/dev/compare_records.py compare /tmp/records_before /tmp/records_after

The default set: `default` scenario, uct seeds 300-309 and sequential seeds
300-304, each with ground-truth and camera perception (30 trials), in the
kinematic fidelity; `--set seeds30` / `dynamic30`: uct, seeds 300-329, both
perceptions, kinematic / dynamic; `--set online10`: uct_online, camera,
dynamic, seeds 300-309. `record --busy N` runs N spinning processes beside
the set (a loaded machine). `compare --rel_tol R --abs_tol A` accepts
numbers within R relative or A absolute, and lists every trial whose
outcome (success, failure reason) changed.
Exit code 0 when every record matches, 1 otherwise (each difference printed).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np

# Fields that measure the computer, not the simulation.
WALL_CLOCK_FIELDS = ("transition_latency_s", "wall_time_s", "perception_frame_wall_ms_p50")
# Fields added on purpose by a change (not present before it).
ADDED_FIELDS = ("schema_version", "catch_motion")

# (run name, planner, perception, first seed, trials)
DEFAULT_SET = (
    ("uct_ground_truth", "uct", "ground_truth", 300, 10),
    ("uct_camera", "uct", "camera", 300, 10),
    ("sequential_ground_truth", "sequential", "ground_truth", 300, 5),
    ("sequential_camera", "sequential", "camera", 300, 5),
)
# `--set level3`: the release chosen at t_c, every segment order (ground
# truth), and the library with the camera. `uct_online` stops at a time budget
# when its search has not finished: its records match only where it finished.
LEVEL3_SET = tuple(
    (f"{planner}_{order}_ground_truth", planner, "ground_truth", 300, 10, order)
    for planner in ("uct_library", "uct_online")
    for order in ("cubic", "quintic", "ruckig")
) + (("uct_library_cubic_camera", "uct_library", "camera", 300, 10, "cubic"),)
# `--set seeds30`: the default `uct` on seeds 300-329 with either perception,
# in the state-written (kinematic) fidelity; `--set dynamic30`: the same in
# the dynamic fidelity (the speed-ups of the trial loop keep these records).
SEEDS30_SET = (
    ("uct_ground_truth", "uct", "ground_truth", 300, 30, "cubic", "kinematic"),
    ("uct_camera", "uct", "camera", 300, 30, "cubic", "kinematic"),
)
DYNAMIC30_SET = tuple(row[:-1] + ("dynamic",) for row in SEEDS30_SET)
# `--set online10`: `uct_online` with the camera, dynamic, seeds 300-309 (its
# search is bounded by work: with `record --busy 2` the records are the same).
ONLINE10_SET = (("uct_online_camera", "uct_online", "camera", 300, 10, "cubic", "dynamic"),)
SETS = {
    "default": tuple(row + ("cubic", "kinematic") for row in DEFAULT_SET),
    "level3": tuple(row + ("kinematic",) for row in LEVEL3_SET),
    "seeds30": SEEDS30_SET,
    "dynamic30": DYNAMIC30_SET,
    "online10": ONLINE10_SET,
}


def _catchthrow() -> str:
    exe = Path(sys.executable).with_name("catchthrow")
    return str(exe) if exe.exists() else "catchthrow"


# A busy process beside a recorded run: a core's worth of pure Python work.
_SPIN = "while True:\n    pass\n"


def record(out: Path, scenario_name: str, workers: int | None, set_name: str = "default", busy: int = 0) -> int:
    """Run the set into `out`; with `busy` N, N processes spin beside it the whole time."""
    out.mkdir(parents=True, exist_ok=True)
    spinners = [subprocess.Popen([sys.executable, "-c", _SPIN]) for _ in range(busy)]
    try:
        return _record(out, scenario_name, workers, set_name)
    finally:
        for proc in spinners:
            proc.kill()
            proc.wait()


def _record(out: Path, scenario_name: str, workers: int | None, set_name: str) -> int:
    for name, planner, perception, seed, trials, order, fidelity in SETS[set_name]:
        cmd = [
            _catchthrow(), "experiment", "--scenario_name", scenario_name, "--planner", planner,
            "--scenario_text",
            f"{{perception: {{mode: {perception}}}, throw: {{order: {order}}}, simulation: {{fidelity: {fidelity}}}}}",
            "--trials", str(trials), "--seed", str(seed), "--out", str(out / name),
        ]
        if workers is not None:
            cmd += ["--workers", str(workers)]
        print(" ".join(cmd), flush=True)
        rc = subprocess.call(cmd)
        if rc != 0:
            return rc
    return 0


def _records(run_dir: Path) -> dict[int, dict]:
    out: dict[int, dict] = {}
    for line in (run_dir / "trials.jsonl").read_text().splitlines():
        if line.strip():
            rec = json.loads(line)
            out[rec["seed"]] = rec
    return out


def _diff(a, b, path: str, out: list[str], tol: tuple[float, float], ignore: tuple = ()) -> None:
    """Each field of a and b that differs by more than tol = (relative, absolute)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k in WALL_CLOCK_FIELDS or k in ADDED_FIELDS or (not path and k in ignore):
                continue
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'after' if k in b else 'before'}")
                continue
            _diff(a[k], b[k], f"{path}.{k}", out, tol)
        return
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            out.append(f"{path}: length {len(a)} != {len(b)}")
            return
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _diff(x, y, f"{path}[{i}]", out, tol)
        return
    numbers = (int, float)
    if isinstance(a, numbers) and isinstance(b, numbers) and not isinstance(a, bool) and not isinstance(b, bool):
        if a == b or math.isclose(a, b, rel_tol=tol[0], abs_tol=tol[1]):
            return
    elif a == b:
        return
    out.append(f"{path}: {a!r} != {b!r}")


def _diff_traces(before_dir: Path, after_dir: Path, a: dict, b: dict, out: list[str], tol: tuple[float, float]) -> None:
    """The trial's trace (every array of trace.npz), where both records name one."""
    if not (a.get("trace_path") and b.get("trace_path")):
        return
    ta, tb = np.load(before_dir / a["trace_path"]), np.load(after_dir / b["trace_path"])
    for k in sorted(set(ta.files) | set(tb.files)):
        if k not in ta.files or k not in tb.files:
            out.append(f"trace.{k}: only in {'after' if k in tb.files else 'before'}")
        elif ta[k].shape != tb[k].shape:
            out.append(f"trace.{k}: shape {ta[k].shape} != {tb[k].shape}")
        elif not (np.array_equal(ta[k], tb[k]) or np.allclose(ta[k], tb[k], rtol=tol[0], atol=tol[1])):
            i = int(np.argmax(np.abs(ta[k] - tb[k])))
            out.append(f"trace.{k}: differs (largest at flat index {i}: {ta[k].flat[i]!r} != {tb[k].flat[i]!r})")


def _outcome(record: dict) -> tuple:
    failure = record.get("failure") or {}
    return bool(record.get("success")), failure.get("reason")


def compare(before: Path, after: Path, tol: tuple[float, float] = (0.0, 0.0), ignore: tuple = ()) -> int:
    """Print every record (and trace) that differs beyond `tol` and every
    trial whose outcome (success, failure reason) changed; 0 when none did."""
    runs = sorted(p.name for p in before.iterdir() if (p / "trials.jsonl").is_file())
    if not runs:
        print(f"{before}: no runs with a trials.jsonl", file=sys.stderr)
        return 1
    differences = 0
    n = 0
    outcomes: list[str] = []
    for name in runs:
        if not (after / name / "trials.jsonl").is_file():
            print(f"{name}: missing in {after}")
            differences += 1
            continue
        a, b = _records(before / name), _records(after / name)
        for seed in sorted(set(a) | set(b)):
            n += 1
            if seed not in a or seed not in b:
                print(f"{name} seed {seed}: only in {'after' if seed in b else 'before'}")
                differences += 1
                continue
            out: list[str] = []
            _diff(a[seed], b[seed], "", out, tol, ignore)
            _diff_traces(before / name, after / name, a[seed], b[seed], out, tol)
            if _outcome(a[seed]) != _outcome(b[seed]):
                outcomes.append(f"{name} seed {seed}: {_outcome(a[seed])} -> {_outcome(b[seed])}")
            if out:
                differences += 1
                print(f"{name} seed {seed}: {len(out)} field(s) differ")
                for line in out[:20]:
                    print(f"    {line}")
    ignored = ", ".join(WALL_CLOCK_FIELDS + ADDED_FIELDS + tuple(ignore))
    within = "identical" if tol == (0.0, 0.0) else f"equal within {tol[0]:g} relative or {tol[1]:g} absolute"
    print(f"{n - differences}/{n} records and their traces {within} (ignoring {ignored})")
    print(f"{len(outcomes)} outcome(s) changed" + "".join(f"\n    {line}" for line in outcomes))
    return 0 if differences == 0 else 1


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("record", help="run the fixed set of trials into OUT")
    r.add_argument("--out", required=True, type=Path)
    r.add_argument("--scenario_name", default="default")
    r.add_argument("--workers", type=int, default=None)
    r.add_argument("--set", dest="set_name", choices=sorted(SETS), default="default")
    r.add_argument("--busy", type=int, default=0, help="this many processes spin beside the run (a loaded machine)")
    c = sub.add_parser("compare", help="compare two recorded sets")
    c.add_argument("before", type=Path)
    c.add_argument("after", type=Path)
    c.add_argument("--rel_tol", type=float, default=0.0, help="relative tolerance (default 0: bit-identical)")
    c.add_argument("--abs_tol", type=float, default=None, help="absolute tolerance (default: --rel_tol)")
    c.add_argument(
        "--ignore", action="append", default=[],
        help="a top-level field a change redefined on purpose (repeatable), e.g. c1_joint_velocity_jump",
    )
    args = p.parse_args()
    if args.command == "record":
        return record(args.out, args.scenario_name, args.workers, args.set_name, args.busy)
    abs_tol = args.rel_tol if args.abs_tol is None else args.abs_tol
    return compare(args.before, args.after, (args.rel_tol, abs_tol), tuple(args.ignore))


if __name__ == "__main__":
    sys.exit(main())
