"""The numbered examples run as a user runs them, and the public API they import."""

from __future__ import annotations

import runpy
import subprocess
import sys
from pathlib import Path

import pytest

import catchthrow

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def _run(script: str, *args, cwd: Path) -> str:
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=600
    )
    assert out.returncode == 0, out.stderr[-3000:]
    return out.stdout


def test_the_examples_are_numbered_one_idea_each():
    assert sorted(p.name for p in EXAMPLES.glob("*.py")) == [
        "01_one_trial.py", "02_own_scenario.py", "03_own_planner.py", "04_read_a_run.py",
    ]


def test_every_public_name_resolves_and_each_is_imported_only_when_used():
    for name in catchthrow.__all__:
        assert getattr(catchthrow, name) is not None, name
    probe = (
        "import sys, catchthrow; print('pydrake' in sys.modules); "
        "catchthrow.load_scenario; print('catchthrow.sim.trial' in sys.modules); "
        "catchthrow.run_trial; print('catchthrow.sim.trial' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["False", "False", "True"], out.stderr
    with pytest.raises(AttributeError):
        catchthrow.no_such_name  # noqa: B018


# Example 01 runs from a pip-installed package, as a user first runs it: tests/test_install.py.


def test_02_own_scenario_runs_from_yaml_and_python_and_its_design_ships():
    """The example's scenario starts at once: its design is among the shipped ones."""
    from catchthrow.config import load_scenario
    from catchthrow.planning import design

    example = runpy.run_path(str(EXAMPLES / "02_own_scenario.py"))
    scenario = load_scenario(scenario_text=example["SCENARIO_YAML"])
    assert scenario == example["from_python"]()
    assert design.shipped_design_path(design.cache_file_names(scenario)[0]) is not None


def test_02_own_scenario_runs_a_trial(tmp_path):
    stdout = _run("02_own_scenario.py", "--out", tmp_path / "out", cwd=tmp_path)
    assert "target at" in stdout and "caught" in stdout
    assert len(list((tmp_path / "out").glob("fig*.png"))) == 5


def test_03_own_planner_throws_with_its_own_release_time(tmp_path):
    stdout = _run("03_own_planner.py", "--out", tmp_path / "out", cwd=tmp_path)
    lines = [line for line in stdout.splitlines() if "success" in line]
    assert len(lines) == 2 and "uct (the paper)" in lines[0] and "shortest release time" in lines[1]
    paper, mine = (float(line.split("t_r - t_c ")[1].split(" s")[0]) for line in lines)
    assert paper == pytest.approx(0.45, abs=0.002)  # the paper's fixed segment (released as the fingers let go)
    assert mine < 0.44  # the planner's own choice reached the FSM and the plant


def test_04_reads_a_run_and_plots(tmp_path):
    """The example reads a run given on its command line. (Without one it first
    runs six trials with `run_experiment`, the call tests/test_experiment.py covers.)"""
    from catchthrow import load_scenario, run_experiment

    run_dir = tmp_path / "run"
    scenario = load_scenario(scenario_text="{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}")
    run_experiment(scenario, trials=3, base_seed=300, workers=1, out_dir=run_dir, progress=False)
    stdout = _run("04_read_a_run.py", run_dir, cwd=tmp_path)
    assert f"{run_dir}: 3 trials" in stdout
    assert (run_dir / "landing_errors.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
