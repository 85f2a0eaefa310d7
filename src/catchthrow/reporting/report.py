"""The paper's Tables 3, 4, 5 (and a landing scatter) regenerated from a run.

`write_report(run_dir, vs=None)` reads only what a run left on disk —
`trials.jsonl` (as typed records, `RunDir.trial_records`), `scenario.yaml`
and the per-trial traces, all through `catchthrow.runner.rundir.RunDir` —
and writes `run_dir/report.md`, `run_dir/landing_scatter.png`, and Figures
4–8 plus a Meshcat replay of a representative trial in
`run_dir/representative/`, each file atomically. Every number in the report
is computed from the records (`summary.summarize`); the paper's values are
printed beside them for comparison, never used.

The scenario is the typed one the run was made with (`RunDir.scenario`), so
the replay shows the run's own world (a pedestal, a base-referenced target);
a run without `scenario.yaml` is reported with the schema's defaults for the
success tolerance and the ball radius, and gets no replay (its world is
unknown).

With `vs=OTHER_RUN_DIR` a side-by-side section compares the two runs on the
seeds both hold (e.g. `uct` against the simulated `sequential` baseline): the
paired cycle-time difference with a 95 % t-interval, the reduction in %, and
success / catch / throw rates with 95 % Wilson intervals.

The sections are written by their own modules: `header`, `tables`,
`landing`, `representative`, `side_by_side` and, for a hardware-in-the-loop
run, `hardware`; this one puts them in order.
"""

from __future__ import annotations

from pathlib import Path

from catchthrow.reporting.hardware import hardware_section
from catchthrow.reporting.header import header_lines, run_label, tolerance_m
from catchthrow.reporting.landing import landing_scatter, residual_lines
from catchthrow.reporting.representative import representative_section
from catchthrow.reporting.side_by_side import planner_section, sweep_section, vs_section
from catchthrow.reporting.summary import summarize
from catchthrow.reporting.tables import further_metrics, palm_tilt_lines, perception_table, table3, table4, table5
from catchthrow.runner.rundir import RunDir

REPORT_FILE = "report.md"
SCATTER_FILE = "landing_scatter.png"


def _idealised_run(mode: str | None, scen, others: list[RunDir]) -> RunDir | None:
    """The first `vs` run of the same planner in the state-written (kinematic)
    fidelity, when this run is dynamic: Table 4's idealisation column."""
    if mode != "dynamic" or scen is None:
        return None
    for other in others:
        o = other.scenario()
        if o is not None and o.simulation.fidelity == "kinematic" and o.throw.planner == scen.throw.planner:
            return other
    return None


def write_report(run_dir: str | Path, *, vs=None) -> Path:
    """Write run_dir/report.md (and landing_scatter.png) from run_dir/trials.jsonl; return its path.

    `vs`: another run directory, or a list of them (each gets a side-by-side
    section; two or more also get the sweep table).

    Raises FileNotFoundError for a directory without trials.jsonl, and
    RunDirError for a scenario.yaml this version cannot read or a line that
    is not a trial record."""
    run = RunDir(run_dir)
    others = [RunDir(v) for v in ([] if vs is None else [vs] if isinstance(vs, (str, Path)) else vs)]
    for r in (run, *others):
        if not r.has_records():
            raise FileNotFoundError(f"{r.trials_path}: no such file (is {r.path} a run directory?)")
    records = run.trial_records()
    scen = run.scenario()
    tol_m = tolerance_m(scen)
    s = summarize(records)

    lines = header_lines(run.path, scen, records, tol_m)
    lines += ["## Table 3: phase timing", "", "Mean ± SD in seconds over the trials that reached each phase.", ""]
    lines += table3(s)
    lines += ["", "## Table 4: aggregate results", ""]
    mode = records[0].mode if records else None
    idealised = _idealised_run(mode, scen, others)
    lines += table4(s, mode=mode, idealised=None if idealised is None else summarize(idealised.trial_records()))
    if idealised is not None:
        lines += ["", f"The state-written column is `{idealised.path.name}`, the same planner's run."]
    lines += ["", "Further metrics:", ""]
    lines += further_metrics(s)
    lines += residual_lines(records, scen)
    lines += palm_tilt_lines(records)
    lines += ["", "## Perception", ""]
    lines += perception_table(s)
    lines += ["", "## Table 5: failure classification", ""]
    lines += table5(s)
    lines += [""] + hardware_section(run)

    landing_scatter([(run_label(run.path, scen, records), records)], tol_m, run.file(SCATTER_FILE))
    lines += ["", "## Landing scatter", "", f"![Landing points relative to the target]({SCATTER_FILE})", ""]

    lines += representative_section(run, scen, records)

    if others:
        lines += planner_section(run, scen, records, others)
    if len(others) > 1:
        lines += sweep_section(records, others)
    for other_run in others:
        lines += vs_section(run, records, scen, other_run)

    return run.write_file(REPORT_FILE, "\n".join(lines).rstrip() + "\n")
