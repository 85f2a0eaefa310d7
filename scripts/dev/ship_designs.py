"""Write, or check, the throw designs shipped with the package
(src/catchthrow/designs/: see its docstring for what is shipped and why).

Usage:
    python scripts/dev/ship_designs.py            # write what is missing for this code, remove stale files
    python scripts/dev/ship_designs.py --check    # compute every shipped design afresh and compare
    python scripts/dev/ship_designs.py --same_as HEAD   # the shipped files against a git revision's

Writing takes the designs from the design cache (CATCHTHROW_CACHE or
~/.cache/catchthrow) when this code computed them there, and computes the
rest (minutes each: run it after an edit to a design module). With --fresh
it computes all of them in an empty cache.

--check computes every shipped design in an empty cache, never reading the
shipped files, and prints for each the largest difference from the shipped
one; exit code 1 when a shipped file is missing or stale, or a difference is
above --tolerance (default 1e-6: the same code on another machine differs
at about 1e-9, its BLAS kernels and core count).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from catchthrow import designs as shipped
from catchthrow.planning import design as design_mod


def _files(item: shipped.ShippedDesign) -> list[str]:
    design_name, library_name = design_mod.cache_file_names(item.scenario)
    return [design_name, library_name] if item.with_library else [design_name]


def _compute(item: shipped.ShippedDesign) -> None:
    """The design (and library) into the cache, never reading the shipped files."""
    fixed = design_mod._load_fixed_design(item.scenario)
    if item.with_library:
        design_mod.load_library(item.scenario, fixed)


def _numbers(value, path=""):
    """(path, float) of every number in a decoded JSON value."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return
    if isinstance(value, int | float):
        yield path, float(value)
    elif isinstance(value, dict):
        for k, v in value.items():
            yield from _numbers(v, f"{path}.{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _numbers(v, f"{path}[{i}]")


def _difference(a: dict, b: dict) -> tuple[float, str]:
    """(largest |a − b| over the numbers, where), inf where the structure differs."""
    a, b = {k: v for k, v in a.items() if k != "scenario"}, {k: v for k, v in b.items() if k != "scenario"}
    na, nb = list(_numbers(a)), list(_numbers(b))
    if [p for p, _ in na] != [p for p, _ in nb]:
        return float("inf"), "structure (entries or fields)"
    worst, where = 0.0, ""
    for (p, x), (_, y) in zip(na, nb, strict=True):
        if abs(x - y) > worst:
            worst, where = abs(x - y), p
    return worst, where


def write(fresh: bool) -> int:
    design_mod.SHIPPED_DESIGNS_DIR = None
    if fresh:
        os.environ["CATCHTHROW_CACHE"] = tempfile.mkdtemp(prefix="catchthrow-ship-")
    wanted = set()
    for item in shipped.shipped_designs():
        names = _files(item)
        wanted.update(names)
        if all((shipped.SHIPPED_DESIGNS_DIR / n).is_file() for n in names):
            print(f"{item.label}: shipped, current")
            continue
        t0 = time.perf_counter()
        _compute(item)
        for n in names:
            shutil.copyfile(design_mod.cache_dir() / n, shipped.SHIPPED_DESIGNS_DIR / n)
        print(f"{item.label}: written ({time.perf_counter() - t0:.0f} s): {', '.join(names)}")
    wanted.add(_write_target_library())
    for path in sorted(shipped.SHIPPED_DESIGNS_DIR.glob("*.json")):
        if path.name not in wanted:
            path.unlink()
            print(f"removed stale {path.name}")
    return 0


def _write_target_library() -> str:
    """The run-time targets' library of the default robot setup (planning/target_library.py):
    from the cache when this code built it there, else built (minutes)."""
    from catchthrow.files import atomic_write
    from catchthrow.planning import target_library as tl

    name = tl.file_name(tl.source_scenario())
    if (shipped.SHIPPED_DESIGNS_DIR / name).is_file():
        print(f"target library: shipped, current ({name})")
        return name
    cached = design_mod.cache_dir() / name
    t0 = time.perf_counter()
    if not cached.is_file():
        atomic_write(cached, json.dumps(tl.build_target_library().to_dict()))
    shutil.copyfile(cached, shipped.SHIPPED_DESIGNS_DIR / name)
    print(f"target library: written ({time.perf_counter() - t0:.0f} s): {name}")
    return name


def check(tolerance: float) -> int:
    design_mod.SHIPPED_DESIGNS_DIR = None
    os.environ["CATCHTHROW_CACHE"] = tempfile.mkdtemp(prefix="catchthrow-check-")
    failed = False
    for item in shipped.shipped_designs():
        missing = [n for n in _files(item) if not (shipped.SHIPPED_DESIGNS_DIR / n).is_file()]
        if missing:
            print(f"{item.label}: MISSING or stale for this code: {', '.join(missing)} (run scripts/dev/ship_designs.py)")
            failed = True
            continue
        t0 = time.perf_counter()
        _compute(item)
        for n in _files(item):
            ours = json.loads((shipped.SHIPPED_DESIGNS_DIR / n).read_text())
            fresh = json.loads((design_mod.cache_dir() / n).read_text())
            worst, where = _difference(ours, fresh)
            ok = worst <= tolerance
            failed |= not ok
            print(f"{item.label}: {n}: largest difference {worst:.3g} ({where or 'none'}) "
                  f"{'ok' if ok else 'ABOVE ' + format(tolerance, 'g')} [{time.perf_counter() - t0:.0f} s]")
    return 1 if failed else 0


def same_as(rev: str) -> int:
    """Are the shipped files the ones shipped at git revision `rev`, file by
    file (a throw design or a release library, for the same design inputs of
    its scenario), apart from their names (the keys, which change with the
    code) and the scenario text they carry (which names values the design
    does not read)? For a change meant to keep the designs."""
    from catchthrow.config import scenario_from_yaml

    folder = shipped.SHIPPED_DESIGNS_DIR.relative_to(Path(__file__).resolve().parents[2])

    def git(*args) -> str:
        return subprocess.run(["git", *args], check=True, capture_output=True, text=True).stdout

    def key(name: str, value: dict) -> tuple[str, str]:
        if "scenario" not in value:  # the target library: one per robot setup
            return name.rsplit("_", 1)[0], ""
        inputs = design_mod.design_input_values(scenario_from_yaml(value["scenario"]))
        return name.rsplit("_", 1)[0], repr(inputs)

    def design_only(value: dict) -> dict:
        return {k: v for k, v in value.items() if k != "scenario"}

    before = {}
    for name in git("ls-tree", "--name-only", f"{rev}:{folder}").split():
        if name.endswith(".json"):
            value = json.loads(git("show", f"{rev}:{folder}/{name}"))
            before[key(name, value)] = (name, value)
    now = {}
    for path in sorted(shipped.SHIPPED_DESIGNS_DIR.glob("*.json")):
        value = json.loads(path.read_text())
        now[key(path.name, value)] = (path.name, value)
    differ = 0
    for k in sorted(set(before) | set(now)):
        if k not in before or k not in now:
            differ += 1
            print(f"{(now.get(k) or before[k])[0]}: only {'now' if k in now else f'at {rev}'}")
            continue
        (old_name, old), (new_name, new) = before[k], now[k]
        same = design_only(old) == design_only(new)
        differ += not same
        print(f"{new_name} ({old_name} at {rev}): {'identical' if same else 'DIFFERS'}")
    print(f"{len(now) - differ} of {len(set(before) | set(now))} shipped files identical to {rev}'s")
    return 1 if differ else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--fresh", action="store_true", help="write: compute everything in an empty cache")
    ap.add_argument("--tolerance", type=float, default=1e-6)
    ap.add_argument("--same_as", metavar="REV", help="compare the shipped files with git revision REV's")
    args = ap.parse_args()
    if args.same_as:
        return same_as(args.same_as)
    return check(args.tolerance) if args.check else write(args.fresh)


if __name__ == "__main__":
    sys.exit(main())
