"""`catchthrow sweep SWEEP.yaml --out DIR`: one experiment per setting of a
scenario, over the same seeds, each cell an ordinary run directory.

A sweep file (by path, or by the name of one shipped in
`catchthrow/config/sweeps/`, e.g. `catchthrow sweep drag --out DIR`):

    name: state_delay                    # required; letters, digits and _ . - = , +
    description: t_c state delay (paper §7 (i))
    scenario_name: default               # a shipped scenario (default: default)
    scenario_text: "simulation: {fidelity: dynamic}"   # overrides of every cell (optional)
    planner: uct                         # throw.planner of every cell (optional)
    trials: 50                           # seeds seed … seed + trials − 1 in every cell
    seed: 300
    grid:                                # every combination of these values (file order) …
      throw.state_delay_s: [0.0, 0.005, 0.010, 0.020, 0.040]
    cells:                               # … or an explicit list of cells (one of the two)
      - label: drag_off                  # the cell's directory name
        overrides: "flight: {drag: false}"   # YAML text (or a mapping) layered on scenario_text
        paper_reduction_pct: 9.5         # optional, with `reference`: the paper's value
    reference: uct                       # optional: a cell's label; the report gives its
                                         # cycle-time reduction over every other cell

A grid cell's label is `key=value` (joined by `,` for several keys), e.g.
`throw.state_delay_s=0.005`. A cell's scenario is the shipped
`scenario_name`, then `scenario_text`, then `planner`, then the cell's own
overrides (a later layer wins key by key), loaded and validated by the
normal scenario loader (`load_scenario`), and named `<sweep>.<label>`.

The sweep file is read as strictly as a scenario (a key given twice is an
error) and checked field by field here; the values of the grid and of the
overrides are scenario values of any type, checked by the scenario loader.
Every cell's scenario is loaded, and every cell's throw design computed,
before anything is written: bad input is one line naming the key and the
allowed range (SweepError), and leaves no file behind.

The sweep directory:

    DIR/sweep.yaml          the resolved sweep (the grid expanded into cells), written first
    DIR/cells/<label>/      one run directory per cell (`run_experiment`: crash-safe, resumable)
    DIR/sweep.md, DIR/figures/*.png    the report (`catchthrow.reporting.sweep_report`)

Re-running the same sweep into DIR resumes every cell; a different sweep
(anything but its description) is refused. With `backend="ray"` one Ray
session serves every cell.
"""

from __future__ import annotations

import contextlib
import dataclasses as dc
import itertools
import re
from importlib import resources
from pathlib import Path

import yaml

from catchthrow.config import Scenario, ScenarioError, Throw, load_scenario, shipped_scenario_names
from catchthrow.config.loading import strict_yaml
from catchthrow.config.schema import MAX_SEED
from catchthrow.runner.rundir import atomic_write

SWEEP_FILE = "sweep.yaml"
CELLS_DIR = "cells"
REPORT_FILE = "sweep.md"
FIGURES_DIR = "figures"
SWEEPS_DIR = "sweeps"  # shipped sweep files, beside the shipped scenarios
MAX_TRIALS = 100_000
NAME_PATTERN = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.=,+-]*$")


class SweepError(ValueError):
    """A sweep that cannot be run as asked: one line naming the key and the allowed values."""


@dc.dataclass(frozen=True)
class SweepCell:
    """One cell: its directory name, its scenario overrides (canonical YAML
    flow text) and, optionally, the paper's cycle-time reduction of the
    sweep's reference over it."""

    label: str
    overrides: str = ""
    paper_reduction_pct: float | None = None

    def settings(self) -> dict:
        """The cell's overrides as dotted keys → values (what the report plots against)."""
        return _flatten(strict_yaml(self.overrides, "overrides") or {}) if self.overrides else {}


@dc.dataclass(frozen=True)
class Sweep:
    """A sweep with its grid expanded into cells (the resolved sweep)."""

    name: str
    cells: tuple[SweepCell, ...]
    description: str = ""
    scenario_name: str = "default"
    scenario_text: str = ""
    planner: str = ""
    trials: int = 50
    seed: int = 300
    reference: str = ""

    def document(self) -> dict:
        """The resolved sweep as written to DIR/sweep.yaml (itself a sweep file)."""
        cells = []
        for c in self.cells:
            cell = {"label": c.label, "overrides": c.overrides}
            if c.paper_reduction_pct is not None:
                cell["paper_reduction_pct"] = c.paper_reduction_pct
            cells.append(cell)
        doc = {f.name: getattr(self, f.name) for f in dc.fields(self) if f.name != "cells"}
        return {**doc, "cells": cells}

    def seeds(self) -> range:
        return range(self.seed, self.seed + self.trials)


# ---------------------------------------------------------------------------
# Reading a sweep file.

_FIELDS = ("name", "description", "scenario_name", "scenario_text", "planner", "trials", "seed", "reference", "grid",
           "cells")
_CELL_FIELDS = ("label", "overrides", "paper_reduction_pct")


def shipped_sweep_names() -> list[str]:
    folder = resources.files("catchthrow.config").joinpath(SWEEPS_DIR)
    return sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))


def load_sweep(source: str | Path, *, trials: int | None = None) -> tuple[Sweep, str]:
    """A sweep file by path, or a shipped sweep by name → (resolved sweep, where it came from).

    `trials` replaces the file's own. Raises SweepError.
    """
    path = Path(source)
    if path.is_file():
        try:
            text, where = path.read_bytes().decode("utf-8"), str(path)
        except (OSError, UnicodeDecodeError) as e:
            raise SweepError(f"SWEEP: {path} cannot be read as UTF-8 text ({e})") from None
    elif path.is_dir():
        raise SweepError(f"SWEEP: {path} is a directory (allowed: a sweep file, or a shipped sweep's name)")
    elif path.suffix in (".yaml", ".yml") or len(path.parts) > 1:
        raise SweepError(f"SWEEP: {path} does not exist (allowed: a sweep file, or a shipped sweep's name)")
    elif str(source) in shipped_sweep_names():
        text = resources.files("catchthrow.config").joinpath(SWEEPS_DIR, f"{source}.yaml").read_text()
        where = f"shipped sweep {str(source)!r}"
    else:
        raise SweepError(
            f"SWEEP: {str(source)!r} is neither a file nor a shipped sweep "
            f"(shipped: {', '.join(shipped_sweep_names())})"
        )
    return sweep_from_yaml(text, where, trials=trials), where


def sweep_from_yaml(text: str, where: str, *, trials: int | None = None) -> Sweep:
    """Parse and check a sweep file's text (its grid expanded); SweepError names `where` and the key."""
    try:
        doc = strict_yaml(text, where)
    except ScenarioError as e:
        raise SweepError(str(e)) from None
    try:
        return _sweep(doc, trials)
    except (ScenarioError, SweepError) as e:  # ScenarioError: an override that is not valid YAML
        raise SweepError(f"{where}: {e}") from None


def _sweep(doc, trials: int | None) -> Sweep:
    if not isinstance(doc, dict):
        raise SweepError(f"expected a mapping with keys {', '.join(_FIELDS)}")
    for key in doc:
        if key not in _FIELDS:
            raise SweepError(f"{key}: unknown key (allowed keys here: {', '.join(_FIELDS)})")
    if trials is not None:
        doc = {**doc, "trials": trials}
    name = _typed(doc, "name", str, None)
    if not NAME_PATTERN.match(name):
        raise SweepError(f"name: {name!r} is out of range (allowed: letters, digits and _ . - = , +)")
    scenario_name = _typed(doc, "scenario_name", str, "default")
    if scenario_name not in shipped_scenario_names():
        raise SweepError(
            f"scenario_name: {scenario_name!r} is not a scenario (choose from: {', '.join(shipped_scenario_names())})"
        )
    planner = _typed(doc, "planner", str, "")
    planners = next(f for f in dc.fields(Throw) if f.name == "planner").metadata["allowed"].choices
    if planner and planner not in planners:
        raise SweepError(f"planner: {planner!r} is out of range (allowed: {', '.join(planners)})")
    n_trials = _typed(doc, "trials", int, 50)
    if not 1 <= n_trials <= MAX_TRIALS:
        raise SweepError(f"trials: {n_trials} is out of range (allowed: 1 to {MAX_TRIALS})")
    seed = _typed(doc, "seed", int, 300)
    if not 0 <= seed or seed + n_trials - 1 > MAX_SEED:
        raise SweepError(f"seed: {seed} is out of range (allowed: 0 to {MAX_SEED} − trials + 1)")
    grid, listed = doc.get("grid"), doc.get("cells")
    if (grid is None) == (listed is None):
        raise SweepError("grid, cells: give exactly one of the two (a grid of values, or a list of cells)")
    cells = _grid_cells(grid) if grid is not None else _listed_cells(listed)
    labels = [c.label for c in cells]
    repeated = sorted({label for label in labels if labels.count(label) > 1})
    if repeated:
        raise SweepError(f"cells: label {repeated[0]!r} appears twice (allowed: one cell per label)")
    reference = _typed(doc, "reference", str, "")
    if reference and reference not in labels:
        raise SweepError(f"reference: {reference!r} is not a cell's label (choose from: {', '.join(labels)})")
    for c in cells:
        if c.paper_reduction_pct is not None and (not reference or c.label == reference):
            raise SweepError(
                f"cells: {c.label!r}: paper_reduction_pct needs a reference cell other than this one (set reference)"
            )
    return Sweep(
        name=name, cells=tuple(cells), description=_typed(doc, "description", str, "").strip(),
        scenario_name=scenario_name, scenario_text=_canonical(_typed(doc, "scenario_text", str, ""), "scenario_text"),
        planner=planner, trials=n_trials, seed=seed, reference=reference,
    )


def _typed(doc: dict, key: str, tp: type, default):
    if key not in doc or doc[key] is None:
        if default is None:
            raise SweepError(f"{key}: required")
        return default
    value = doc[key]
    if not isinstance(value, tp) or isinstance(value, bool):
        raise SweepError(f"{key}: {value!r} is not a {tp.__name__}")
    return value


def _canonical(overrides, where: str) -> str:
    """Overrides (YAML text or a mapping) as one canonical line of YAML flow text ("" for none)."""
    data = strict_yaml(overrides, where) if isinstance(overrides, str) else overrides
    if data is None or data == {}:
        return ""
    if not isinstance(data, dict):
        raise SweepError(f"{where}: expected a mapping of scenario sections (ball, throw, ...), got {data!r}")
    return yaml.safe_dump(data, default_flow_style=True, sort_keys=False, width=10_000).strip()


def _flatten(data: dict, prefix: str = "") -> dict:
    out = {}
    for key, value in data.items():
        if isinstance(value, dict):
            out.update(_flatten(value, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = value
    return out


def _nested(dotted: dict) -> dict:
    out: dict = {}
    for key, value in dotted.items():
        *sections, leaf = key.split(".")
        node = out
        for section in sections:
            node = node.setdefault(section, {})
        node[leaf] = value
    return out


def _label_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "_".join(_label_value(v) for v in value)
    return repr(value) if isinstance(value, float) else str(value)


def _grid_cells(grid) -> list[SweepCell]:
    if not isinstance(grid, dict) or not grid:
        raise SweepError(f"grid: expected a mapping of dotted scenario keys to lists of values, got {grid!r}")
    for key, values in grid.items():
        if not isinstance(key, str) or not re.match(r"^[a-z_]+(\.[a-z0-9_]+)+$", key):
            raise SweepError(f"grid: {key!r}: expected a dotted scenario key (e.g. throw.sequential_rest_s)")
        if not isinstance(values, list) or not values:
            raise SweepError(f"grid: {key}: {values!r} is not a non-empty list of values")
    cells = []
    for combination in itertools.product(*grid.values()):
        setting = dict(zip(grid, combination, strict=True))
        label = ",".join(f"{key}={_label_value(value)}" for key, value in setting.items())
        if not NAME_PATTERN.match(label):
            raise SweepError(f"grid: the cell label {label!r} is not a directory name (list cells with labels instead)")
        cells.append(SweepCell(label=label, overrides=_canonical(_nested(setting), f"grid: {label}")))
    return cells


def _listed_cells(listed) -> list[SweepCell]:
    if not isinstance(listed, list) or not listed:
        raise SweepError(f"cells: expected a non-empty list of cells ({{label, overrides}}), got {listed!r}")
    cells = []
    for i, entry in enumerate(listed):
        where = f"cells[{i}]"
        if not isinstance(entry, dict):
            raise SweepError(f"{where}: expected a mapping with keys {', '.join(_CELL_FIELDS)}, got {entry!r}")
        for key in entry:
            if key not in _CELL_FIELDS:
                raise SweepError(f"{where}.{key}: unknown key (allowed keys here: {', '.join(_CELL_FIELDS)})")
        label = entry.get("label")
        if not isinstance(label, str) or not NAME_PATTERN.match(label):
            raise SweepError(f"{where}.label: {label!r} is out of range (allowed: a directory name of letters, "
                             "digits and _ . - = , +)")
        paper = entry.get("paper_reduction_pct")
        if paper is not None and (isinstance(paper, bool) or not isinstance(paper, (int, float))):
            raise SweepError(f"{where}.paper_reduction_pct: {paper!r} is not a number (%)")
        overrides = entry.get("overrides") or ""
        if not isinstance(overrides, (str, dict)):
            raise SweepError(f"{where}.overrides: {overrides!r} is not YAML text or a mapping")
        cells.append(SweepCell(
            label=label, overrides=_canonical(overrides, f"cell {label!r}: overrides"),
            paper_reduction_pct=None if paper is None else float(paper),
        ))
    return cells


# ---------------------------------------------------------------------------
# Cells' scenarios.


def _merged(*layers: dict) -> dict:
    """Mappings layered key by key (a later layer wins; nested mappings merge)."""
    out: dict = {}
    for layer in layers:
        for key, value in layer.items():
            out[key] = _merged(out[key], value) if isinstance(value, dict) and isinstance(out.get(key), dict) else value
    return out


def cell_scenarios(sweep: Sweep, where: str) -> list[tuple[SweepCell, Scenario]]:
    """Every cell's scenario, loaded and validated by the scenario loader (SweepError on the first bad one)."""
    base = strict_yaml(sweep.scenario_text, "scenario_text") or {}
    planner = {"throw": {"planner": sweep.planner}} if sweep.planner else {}
    out = []
    for cell in sweep.cells:
        layered = _merged(base, planner, strict_yaml(cell.overrides, "overrides") or {})
        try:
            scenario = load_scenario(
                scenario_name=sweep.scenario_name, scenario_text=yaml.safe_dump(layered) if layered else None
            )
        except ScenarioError as e:
            raise SweepError(f"{where}: cell {cell.label!r}: {str(e).removeprefix('--scenario_text: ')}") from None
        out.append((cell, dc.replace(scenario, name=f"{sweep.name}.{cell.label}")))
    return out


def _check_designs(cells: list[tuple[SweepCell, Scenario]], where: str) -> None:
    """Every cell's throw design (cached for its run), and a cell no release state can serve refused now."""
    from catchthrow.planning.design import load_design

    for cell, scenario in cells:
        if load_design(scenario).fixed_release is None:
            raise SweepError(
                f"{where}: cell {cell.label!r}: target: no release state within throw.release_speed_fraction_max "
                f"({scenario.throw.release_speed_fraction_max:g}) of rated joint speed lands the ball on the target "
                "(see `catchthrow feasibility`)"
            )


# ---------------------------------------------------------------------------
# The sweep directory.


class SweepDir:
    """DIR/sweep.yaml, DIR/cells/<label>/ (run directories), DIR/sweep.md and DIR/figures/."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    @property
    def sweep_path(self) -> Path:
        return self.path / SWEEP_FILE

    @property
    def report_path(self) -> Path:
        return self.path / REPORT_FILE

    @property
    def figures_dir(self) -> Path:
        return self.path / FIGURES_DIR

    def cell_dir(self, label: str) -> Path:
        return self.path / CELLS_DIR / label

    def has_sweep(self) -> bool:
        return self.sweep_path.is_file()

    def read_sweep(self) -> Sweep:
        """The resolved sweep this directory holds (SweepError if it holds none, or one this version cannot read)."""
        if not self.has_sweep():
            raise SweepError(f"{self.path} has no {SWEEP_FILE} (allowed: a directory of `catchthrow sweep`)")
        return sweep_from_yaml(self.sweep_path.read_text(), str(self.sweep_path))

    def check_same(self, sweep: Sweep) -> None:
        """Refuse a different sweep than the one already here (its description aside)."""
        if not self.has_sweep():
            return
        here = self.read_sweep().document()
        wanted = sweep.document()
        diff = [k for k in wanted if k != "description" and here.get(k) != wanted[k]]
        if diff:
            raise SweepError(
                f"{self.sweep_path} holds a different sweep (differs in: {', '.join(diff)}); "
                "use another --out rather than mixing sweeps"
            )

    def write_sweep(self, sweep: Sweep) -> Path:
        return atomic_write(self.sweep_path, yaml.safe_dump(sweep.document(), sort_keys=False, allow_unicode=True,
                                                            width=120))


def run_sweep(
    sweep: Sweep,
    out_dir: str | Path,
    *,
    where: str = "sweep",
    backend: str = "local",
    address: str | None = None,
    workers: int | None = None,
    progress: bool = True,
) -> list:
    """Run (or resume) every cell of the sweep into out_dir/cells/<label>/; return their ExperimentSummary.

    Raises SweepError (nothing written) for a bad cell, a cell no release
    state can serve, or a different sweep already in out_dir; ExperimentError
    from a cell's run directory; ExperimentInterrupted on Ctrl-C (the same
    call resumes).
    """
    from catchthrow.runner.experiment import check_backend, run_experiment

    check_backend(backend, address, workers)  # before any cell's design is computed
    cells = cell_scenarios(sweep, where)
    sweep_dir = SweepDir(out_dir)
    sweep_dir.check_same(sweep)
    _check_designs(cells, where)
    session = contextlib.nullcontext()
    if backend == "ray":
        from catchthrow.runner import ray_backend

        session = ray_backend.ray_session(address=address, workers=workers)
    summaries = []
    with session:
        sweep_dir.write_sweep(sweep)
        for cell, scenario in cells:
            summaries.append(run_experiment(
                scenario, trials=sweep.trials, base_seed=sweep.seed, workers=workers,
                out_dir=sweep_dir.cell_dir(cell.label), progress=progress, backend=backend,
                address=address,
            ))
    return summaries
