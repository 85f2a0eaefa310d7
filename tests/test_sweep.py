"""`catchthrow sweep`: a grid of scenario settings × seeds, each cell a run
directory of real trials, then sweep.md and figures; resumed by the same
command; bad input refused in one line with nothing written.

Trials are real (the full Drake diagram) with ground-truth perception in the
state-written fidelity, about 1 s each; the sweep is 2 cells × 2 seeds, run
once (conftest puts the tests that read it on one xdist worker). Everything
goes through `catchthrow.cli.main`, as a user runs it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib.image
import pytest
import yaml

from catchthrow.cli import main
from catchthrow.runner.rundir import RunDir
from catchthrow.runner.sweep import SweepError, cell_scenarios, load_sweep, shipped_sweep_names, sweep_from_yaml

REST_SWEEP = """\
name: rest_test
description: the sequential baseline at two rest times
scenario_text: "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"
planner: sequential
trials: 2
seed: 300
reference: throw.sequential_rest_s=0.0
grid:
  throw.sequential_rest_s: [0.0, 0.05]
"""
LABELS = ["throw.sequential_rest_s=0.0", "throw.sequential_rest_s=0.05"]
SEEDS = [300, 301]


def _files(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("catchthrow sweep: "), err
    return lines[0]


@pytest.fixture(scope="module")
def swept(tmp_path_factory) -> tuple[Path, Path]:
    """The rest sweep run once through the CLI: (sweep file, sweep directory)."""
    root = tmp_path_factory.mktemp("sweep")
    sweep_file = root / "rest.yaml"
    sweep_file.write_text(REST_SWEEP)
    out = root / "out"
    assert main(["sweep", str(sweep_file), "--out", str(out), "--workers", "1"]) == 0
    return sweep_file, out


def test_each_cell_is_a_run_directory_of_its_setting(swept):
    _, out = swept
    resolved = yaml.safe_load((out / "sweep.yaml").read_text())
    assert [c["label"] for c in resolved["cells"]] == LABELS
    for label, rest_s in zip(LABELS, (0.0, 0.05), strict=True):
        run = RunDir(out / "cells" / label)
        scenario = run.scenario()
        assert scenario.throw.planner == "sequential" and scenario.throw.sequential_rest_s == rest_s
        assert scenario.perception.mode == "ground_truth" and scenario.simulation.fidelity == "kinematic"
        records = run.checked_records()
        assert [r.seed for r in records] == SEEDS
        for rec in records:
            assert run.load_trace(rec) is not None, rec.seed
    # The rest shows in the simulated baseline's cycle: 50 ms longer on every seed that has one.
    by_rest = [{r.seed: r.cycle_time_s for r in RunDir(out / "cells" / label).trial_records()} for label in LABELS]
    paired = [s for s in SEEDS if by_rest[0][s] is not None and by_rest[1][s] is not None]
    assert paired
    for seed in paired:
        assert by_rest[1][seed] - by_rest[0][seed] == pytest.approx(0.05, abs=2e-3)


def test_report_has_the_table_the_intervals_and_the_figures(swept):
    _, out = swept
    report = (out / "sweep.md").read_text()
    for label in LABELS:
        assert f"`{label}`" in report
    assert "Wilson" in report and "(B − A) / B" in report
    figures = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert figures == ["cells.png", "cycle_time_reduction.png", "throw.sequential_rest_s.png"]
    for name in figures:
        assert f"figures/{name}" in report
        image = matplotlib.image.imread(out / "figures" / name)
        assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 200
    # The table's success column is the records' count with its Wilson interval.
    successes = sum(r.success for r in RunDir(out / "cells" / LABELS[0]).trial_records())
    assert f"({successes}/2) [" in report


def test_the_same_command_resumes_without_running_a_trial(swept, capsys):
    sweep_file, out = swept
    before = {label: (out / "cells" / label / "trials.jsonl").read_bytes() for label in LABELS}
    capsys.readouterr()
    assert main(["sweep", str(sweep_file), "--out", str(out), "--workers", "1"]) == 0
    printed = capsys.readouterr().out
    assert printed.count("0 run now, 2 resumed") == 2, printed
    assert {label: (out / "cells" / label / "trials.jsonl").read_bytes() for label in LABELS} == before


def test_sweep_report_rewrites_the_report_from_the_results_only(swept):
    _, out = swept
    cells_before = _files(out / "cells")
    (out / "sweep.md").unlink()
    for png in (out / "figures").glob("*.png"):
        png.unlink()
    assert main(["sweep-report", str(out)]) == 0
    assert (out / "sweep.md").is_file() and len(list((out / "figures").glob("*.png"))) == 3
    assert _files(out / "cells") == cells_before


def test_a_different_sweep_into_the_same_directory_is_refused(swept, tmp_path, capsys):
    _, out = swept
    other = tmp_path / "other.yaml"
    other.write_text(REST_SWEEP.replace("[0.0, 0.05]", "[0.0, 0.1]"))
    before = _files(out)
    assert main(["sweep", str(other), "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert "holds a different sweep (differs in: cells)" in line
    assert _files(out) == before


@pytest.mark.parametrize(
    "edit, expected",
    [
        (lambda t: t.replace("trials: 2", "trails: 2"), "trails: unknown key (allowed keys here: name, description"),
        (lambda t: t.replace("throw.sequential_rest_s", "throw.rest_time_s"), "throw.rest_time_s: unknown key"),
        (lambda t: t.replace("[0.0, 0.05]", "[0.0, 7.0]"),
         "cell 'throw.sequential_rest_s=7.0': throw.sequential_rest_s: 7.0 is out of range (allowed: 0 to 5 s)"),
        (lambda t: t.replace("planner: sequential", "planner: fastest"), "planner: 'fastest' is out of range"),
        (lambda t: t.replace("trials: 2", "trials: 0"), "trials: 0 is out of range (allowed: 1 to 100000)"),
        (lambda t: t + "cells:\n  - {label: a}\n", "grid, cells: give exactly one of the two"),
        (lambda t: t.replace("seed: 300", "seed: 300\nseed: 301"), "key 'seed' appears twice"),
        (lambda t: t.replace("reference: throw.sequential_rest_s=0.0", "reference: nope"),
         "reference: 'nope' is not a cell's label"),
    ],
    ids=["unknown-key", "unknown-scenario-key", "out-of-range-cell", "bad-planner", "trials", "grid-and-cells",
         "duplicate-key", "bad-reference"],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(tmp_path, capsys, edit, expected):
    sweep_file = tmp_path / "bad.yaml"
    sweep_file.write_text(edit(REST_SWEEP))
    out = tmp_path / "out"
    assert main(["sweep", str(sweep_file), "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert line.startswith(f"catchthrow sweep: {sweep_file}: "), line
    assert expected in line, line
    assert not out.exists()


def test_a_missing_file_or_unknown_name_is_one_line(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["sweep", str(tmp_path / "missing.yaml"), "--out", str(out)]) == 2
    assert "missing.yaml does not exist" in _one_error_line(capsys)
    assert main(["sweep", "no_such_sweep", "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert "'no_such_sweep' is neither a file nor a shipped sweep (shipped: drag, " in line
    assert not out.exists()


def test_ray_backend_without_the_extra_is_one_line(tmp_path, capsys, monkeypatch):
    sweep_file = tmp_path / "rest.yaml"
    sweep_file.write_text(REST_SWEEP)
    monkeypatch.setitem(sys.modules, "ray", None)  # `import ray` fails as if it were not installed
    out = tmp_path / "out"
    assert main(["sweep", str(sweep_file), "--out", str(out), "--backend", "ray"]) == 2
    assert _one_error_line(capsys) == "catchthrow sweep: --backend ray: needs the ray extra (pip install -e '.[ray]')"
    assert main(["experiment", "--out", str(out), "--trials", "1", "--preflight", "0", "--backend", "ray"]) == 2
    assert "--backend ray: needs the ray extra (pip install -e '.[ray]')" in capsys.readouterr().err
    assert not out.exists()


def test_explicit_cells_take_yaml_text_or_a_mapping_and_layer_on_the_base():
    sweep = sweep_from_yaml(
        'name: layered\nscenario_text: "catch: {epsilon_c_m: 0.04}\\nperception: {mode: ground_truth}"\n'
        "reference: a\ncells:\n"
        "  - {label: a, overrides: 'catch: {epsilon_c_m: 0.06}'}\n"
        "  - {label: b, overrides: {perception: {delay_s: 0.05}}, paper_reduction_pct: 9.5}\n",
        "inline",
    )
    assert [c.settings() for c in sweep.cells] == [{"catch.epsilon_c_m": 0.06}, {"perception.delay_s": 0.05}]
    scenarios = dict((cell.label, scenario) for cell, scenario in cell_scenarios(sweep, "inline"))
    assert scenarios["a"].catch.epsilon_c_m == 0.06 and scenarios["a"].perception.mode == "ground_truth"
    assert scenarios["b"].catch.epsilon_c_m == 0.04 and scenarios["b"].perception.delay_s == 0.05
    assert scenarios["b"].name == "layered.b"
    with pytest.raises(SweepError, match=r"cells: 'a': paper_reduction_pct needs a reference cell other than"):
        sweep_from_yaml("name: x\nreference: a\ncells:\n  - {label: a, paper_reduction_pct: 1}\n", "inline")


def test_a_grid_is_every_combination_in_file_order():
    sweep = sweep_from_yaml(
        "name: g\ngrid:\n  catch.epsilon_c_m: [0.04, 0.06]\n  perception.mode: [ground_truth, camera]\n", "inline"
    )
    assert [c.label for c in sweep.cells] == [
        "catch.epsilon_c_m=0.04,perception.mode=ground_truth", "catch.epsilon_c_m=0.04,perception.mode=camera",
        "catch.epsilon_c_m=0.06,perception.mode=ground_truth", "catch.epsilon_c_m=0.06,perception.mode=camera",
    ]
    assert sweep.cells[1].settings() == {"catch.epsilon_c_m": 0.04, "perception.mode": "camera"}


SECTION7_KEYS = {
    "state_delay": {"throw.state_delay_s"},
    "state_noise": {"throw.state_noise_position_std_rad", "throw.state_noise_velocity_std_radps"},
    "drag": {"flight.drag", "perception.model_drag"},
    "spin": {"flight.spin_radps"},
    "grip_force": {"gripper.grip_force_n"},
    "finger_stiffness": {"gripper.finger_stiffness_npm", "gripper.finger_damping_nspm"},
}


@pytest.mark.parametrize("name", ["replanning_time", *SECTION7_KEYS])
def test_shipped_sweeps_load_and_every_cell_validates(name):
    assert name in shipped_sweep_names()
    sweep, where = load_sweep(name)
    assert sweep.name == name and sweep.seed == 300 and sweep.description
    cells = cell_scenarios(sweep, where)
    swept = {key for cell, _ in cells for key in cell.settings()}
    if name in SECTION7_KEYS:
        assert swept == SECTION7_KEYS[name]
        assert sweep.trials == 50
    for _, scenario in cells:
        uses_the_t_c_state = any(key.startswith("throw.state_") for key in swept)
        if uses_the_t_c_state or name in ("grip_force", "finger_stiffness"):  # the held ball slips by contact only in the dynamic fidelity
            assert scenario.simulation.fidelity == "dynamic"


def test_shipped_sweeps_say_what_the_issue_asks():
    state_delay, _ = load_sweep("state_delay")
    delays_ms = [round(c.settings()["throw.state_delay_s"] * 1000) for c in state_delay.cells]
    assert delays_ms == [0, 5, 10, 20, 40]
    drag, where = load_sweep("drag")
    settings = {cell.label: cell.settings() for cell, _ in cell_scenarios(drag, where)}
    assert settings == {
        "drag_off": {"flight.drag": False, "perception.model_drag": False},
        "drag_on_predictor_unaware": {"flight.drag": True, "perception.model_drag": False},
        "drag_on_predictor_aware": {"flight.drag": True, "perception.model_drag": True},
    }
    replanning, where = load_sweep("replanning_time")
    assert replanning.reference == "uct" and replanning.trials == 150
    by_label = {cell.label: (cell, scenario) for cell, scenario in cell_scenarios(replanning, where)}
    assert by_label["uct"][1].throw.planner == "uct"
    paper = {round(s.throw.sequential_rest_s * 1000): c.paper_reduction_pct
             for c, s in by_label.values() if s.throw.planner == "sequential"}
    assert paper == {0: None, 50: 9.5, 145: 34.0, 300: 34.0}
    # As the paper ran it: the default scenario, camera perception.
    assert all(s.perception.mode == "camera" for _, s in by_label.values())


def test_the_resolved_sweep_file_is_itself_the_same_sweep(swept, capsys):
    """DIR/sweep.yaml given back as SWEEP is the same sweep: it resumes."""
    _, out = swept
    resolved = (out / "sweep.yaml").read_text()
    assert sweep_from_yaml(resolved, "resolved").document() == yaml.safe_load(resolved)
    capsys.readouterr()
    assert main(["sweep", str(out / "sweep.yaml"), "--out", str(out), "--workers", "1"]) == 0
    assert capsys.readouterr().out.count("0 run now, 2 resumed") == 2
