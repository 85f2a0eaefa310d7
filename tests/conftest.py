import os
import tempfile

# Keep the per-scenario throw-design cache inside the test session, so a
# design the package does not ship is computed for real and tests never see a
# stale file. (The shipped scenarios' designs come with the package:
# tests/test_shipped_designs.py checks them against this code.)
os.environ.setdefault("CATCHTHROW_CACHE", tempfile.mkdtemp(prefix="catchthrow-cache-"))
# One BLAS thread per process. pytest-xdist runs a worker per core, and what a
# test runs in a process (a trial, a design) is one thread's work: OpenBLAS's
# other threads only spin, taking a core from the other worker (measured: the
# design and release-library tests alone take 15 % less CPU and 20 % less wall
# time on one). The designs are computed on one BLAS thread whatever this
# says (planning/design.py); what checks a thread count sets its own:
# test_design_threads.py runs 1 and 2, and the Ray comparison runs the local
# backend without this (its default threads) against Ray's one-thread workers.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
# Where the pytest-xdist workers leave the xdist groups of the tests they
# collected, for the scheduler below (set here in the controlling process,
# before the workers start: they inherit it).
os.environ.setdefault("CATCHTHROW_TEST_GROUPS", tempfile.mkdtemp(prefix="catchthrow-test-groups-"))


import copy  # noqa: E402
import dataclasses as dc  # noqa: E402
import json  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import pytest  # noqa: E402


@pytest.fixture(scope="session")
def cli_trial_300(tmp_path_factory) -> Path:
    """`catchthrow trial --seed 300 --out DIR --html --graphviz DIR/diagram.dot`,
    the issue's command, run once as a user would (real diagram, camera)."""
    out = tmp_path_factory.mktemp("cli_trial_300")
    proc = subprocess.run(
        [sys.executable, "-m", "catchthrow.cli", "trial", "--seed", "300", "--out", str(out), "--html",
         "--graphviz", str(out / "diagram.dot")],
        capture_output=True, text=True, timeout=900,
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    (out / "stdout.txt").write_text(proc.stdout)
    return out


@pytest.fixture(scope="session")
def scenario():
    """The shipped `default` scenario, in its default (dynamic) fidelity (a module may define its own `scenario`)."""
    from catchthrow.config import load_scenario

    return load_scenario(scenario_name="default")


@pytest.fixture(scope="session")
def kinematic_scenario():
    """The shipped `default` scenario in the state-written (kinematic) fidelity, the paper's idealisation."""
    from catchthrow.config import load_scenario

    return load_scenario(scenario_name="default", scenario_text="simulation: {fidelity: kinematic}")


@pytest.fixture(scope="session")
def design(scenario):
    """The default scenario's throw design (shipped with the package: read, not computed)."""
    from catchthrow.planning.design import load_design

    return load_design(scenario)


def _recording_class(cls, prefix: str, reads: set):
    names = {f.name for f in dc.fields(cls)}

    def __getattribute__(self, name):
        value = object.__getattribute__(self, name)
        if name in names and not dc.is_dataclass(value):
            reads.add(f"{prefix}.{name}" if prefix else name)
        return value

    return type(cls.__name__, (cls,), {"__getattribute__": __getattribute__})


def recording_scenario(scenario, reads: set):
    """A copy of `scenario` (and of each section) that adds the dotted path
    of every leaf value read to `reads` — through methods such as
    `landing_aim_m()` too, since they read through `self`."""
    out = copy.deepcopy(scenario)
    for f in dc.fields(out):
        section = getattr(out, f.name)
        if dc.is_dataclass(section):
            section.__class__ = _recording_class(type(section), f.name, reads)
    out.__class__ = _recording_class(type(out), "", reads)
    return out


@pytest.fixture(scope="session")
def fresh_default_design(scenario):
    """The default scenario's throw design computed afresh by this code
    (`compute_design`, what `load_design(scenario, use_cache=False)` runs for
    it; about a minute), on a copy of the scenario that records every value
    the design reads: (design, the dotted paths read).

    One computation serves two slow tests: test_shipped_designs compares it
    with the shipped file, test_settings_reach checks that every value read
    is in the design's cache key. Both are in the xdist group
    `fresh_default_design`, so one worker computes it, once."""
    from catchthrow.planning.design import compute_design

    reads: set[str] = set()
    design = compute_design(recording_scenario(scenario, reads))
    return design, frozenset(reads)


# Fixtures that cost seconds (a real run, a design, a sweep) shared by several
# tests: the tests that use one of them are put in one xdist group, so that
# with `-n` one worker computes it, once, and runs them all (spread over two
# workers, a module-scoped fixture is computed on each; see
# `pytest_xdist_make_scheduler`).
# The group of a fixture of this file is its name: a test that gets one with
# `request.getfixturevalue` says so with `@pytest.mark.xdist_group(name)`.
SHARED_FIXTURES = frozenset({
    "cli_trial_300", "fresh_default_design",  # session-scoped, here
    "swept", "coverage_dir", "good_run", "small_library", "shipped_trial", "dynamic_300", "trial_ok", "reference",
    "five_balls",
})


def _group_by_shared_fixture(items) -> None:
    """An `xdist_group` mark on every test that uses a SHARED_FIXTURES
    fixture: one group for the tests that share one (transitively)."""
    parent: dict = {}

    def find(x):
        while parent.setdefault(x, x) != x:
            x = parent[x]
        return x

    keys = {}
    for item in items:
        info = getattr(item, "_fixtureinfo", None)
        if info is None:
            continue
        mine = []
        for name in item.fixturenames:
            defs = info.name2fixturedefs.get(name)
            if name in SHARED_FIXTURES and defs:
                mine.append((defs[-1].baseid, name))
        if mine:
            keys[item] = mine
            for key in mine[1:]:
                parent[find(key)] = find(mine[0])
    here = Path(__file__).parent
    for item, mine in keys.items():
        baseid, name = find(mine[0])
        in_conftest = (item.config.rootpath / baseid).resolve() == here
        item.add_marker(pytest.mark.xdist_group(name if in_conftest else f"{baseid}:{name}"))


def _xdist_group(item) -> str | None:
    """The item's group as pytest-xdist names it: its xdist_group marks' names, sorted, joined by `_`."""
    marks = item.iter_markers("xdist_group")
    return "_".join(sorted({str(m.args[0] if m.args else m.kwargs.get("name", "default")) for m in marks})) or None


# Files of long cases that are not marked `slow` (make test-fast runs them):
# each of their cases runs processes or trials for ten seconds or more.
LONG_FILES = frozenset({"test_examples.py", "test_ray_backend.py", "test_diagram_reuse.py", "test_hil.py"})


# The longest of them (half a minute to a minute and more each) go first of all.
LONGEST = frozenset({
    "fresh_default_design",  # a fixture: its tests
    "test_pip_install_with_no_extras_runs_a_trial_and_example_01",
    "test_real_trials_sigkill_resume_and_worker_count_give_the_same_records",
    "test_ray_sweep_gives_the_local_backends_records_and_traces",
})


def _order(item) -> int:
    if item.originalname in LONGEST or LONGEST & set(item.fixturenames):
        return 0
    long = item.get_closest_marker("slow") or item.get_closest_marker("browser") or item.path.name in LONG_FILES
    return 1 if long or item.get_closest_marker("xdist_group") else 2


@pytest.hookimpl(tryfirst=True)
def pytest_collection_modifyitems(config, items):
    """The long cases first (the LONGEST first of all), each in their order,
    then the rest in theirs: pytest-xdist hands the cases to the workers in
    this order, and a long case handed out last keeps one core busy while the
    other has nothing left to do. Long: marked `slow` or `browser`, in
    LONG_FILES, or sharing a costly fixture with others
    (`_group_by_shared_fixture`: one xdist group, handed out as one, where
    its first test is). A worker writes the groups down for
    `SharedFixtureScheduling`."""
    _group_by_shared_fixture(items)
    items.sort(key=_order)
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    if worker:
        groups = {item.nodeid: group for item in items if (group := _xdist_group(item))}
        out = Path(os.environ["CATCHTHROW_TEST_GROUPS"]) / f"{worker}.json"
        tmp = out.with_suffix(".tmp")
        tmp.write_text(json.dumps(groups))
        tmp.replace(out)  # whole, before the worker reports its collection


@pytest.hookimpl(tryfirst=True, optionalhook=True)  # before pytest-xdist's own; optional: -p no:xdist
def pytest_xdist_make_scheduler(config, log):
    """With `-n` (`--dist load`, the default, or `loadgroup`): the tests of
    one `xdist_group` go to one worker, as one unit, the others one by one, in
    the order `pytest_collection_modifyitems` sorted them (no reordering by
    group size). That is `--dist loadgroup` as pytest-xdist means it, but
    pytest-xdist 3.8 marks a group by rewriting the tests' node ids, which
    pytest 9.2's structured node ids ignore (pytest-dev/pytest-xdist#1386):
    its loadgroup spreads a group like `load`. Here the groups come from the
    files the workers write while collecting."""
    if config.getvalue("dist") not in ("load", "loadgroup"):
        return None
    from xdist.scheduler import LoadScopeScheduling

    config.option.loadscopereorder = False

    class SharedFixtureScheduling(LoadScopeScheduling):
        _groups: dict | None = None

        def _split_scope(self, nodeid: str) -> str:
            if self._groups is None:  # first asked once every worker has collected
                self._groups = {}
                for path in sorted(Path(os.environ["CATCHTHROW_TEST_GROUPS"]).glob("*.json")):
                    self._groups.update(json.loads(path.read_text()))
            group = self._groups.get(nodeid)
            return f"xdist_group:{group}" if group else nodeid

    return SharedFixtureScheduling(config, log)
