"""The package installs alone: `pip install .` into a fresh venv, no extras,
then `catchthrow trial` and example 01 run from it (not from this checkout).

The install is real: pip resolves the pinned dependencies against the
package index and downloads what it needs into a venv that holds nothing
else. Two things that only take time are left out: the venv gets no pip of
its own (ensurepip's copy; this interpreter's pip installs into the venv
with `--python`, as `make` installs with an up-to-date pip), and pip does
not byte-compile every installed module (`--no-compile`): Python compiles
what is imported when it is imported, and the runs below keep those .pyc
files (PYTHONDONTWRITEBYTECODE unset for them), as an ordinary install
would."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_pip_install_with_no_extras_runs_a_trial_and_example_01(tmp_path):
    source = tmp_path / "source"  # a copy: the build writes nothing into the checkout
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=120)
    py, exe = venv / "bin" / "python", venv / "bin" / "catchthrow"
    pip_into_venv = [sys.executable, "-m", "pip", "--python", str(py)]
    pip = subprocess.run(
        [*pip_into_venv, "install", "--quiet", "--disable-pip-version-check", "--no-compile", str(source)],
        capture_output=True, text=True, timeout=1200,
    )
    assert pip.returncode == 0, pip.stderr[-3000:]
    installed = {p["name"].lower() for p in json.loads(subprocess.run(
        [*pip_into_venv, "list", "--format=json", "--disable-pip-version-check"], capture_output=True, text=True,
        check=True,
    ).stdout)}
    assert {"catchthrow", "drake", "ruckig", "scipy", "matplotlib"} <= installed
    assert not installed & {"pytest", "hypothesis", "ruff", "ray"}  # no extra came along

    work = tmp_path / "work"  # outside the checkout: the venv's catchthrow is the one imported
    work.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    # The entry point and the shipped scenarios and designs (the state-written ground-truth trial: the least work).
    trial = subprocess.run(
        [exe, "trial", "--seed", "301", "--out", "trial",
         "--scenario_text", "{perception: {mode: ground_truth}, simulation: {fidelity: kinematic}}"],
        cwd=work, capture_output=True, text=True, timeout=600, env=env,
    )
    assert trial.returncode == 0, trial.stderr[-3000:]
    assert json.loads((work / "trial" / "record.json").read_text())["seed"] == 301
    # Example 01 as a user first runs it: the default scenario (dynamic, camera), its record and five figures.
    example = subprocess.run(
        [py, ROOT / "examples" / "01_one_trial.py", "--seed", "300", "--out", "ex01"], cwd=work, capture_output=True,
        text=True, timeout=600, env=env,
    )
    assert example.returncode == 0, example.stderr[-3000:]
    rec = json.loads((work / "ex01" / "record.json").read_text())
    assert rec["seed"] == 300 and rec["planner"] == "uct"
    assert len(list((work / "ex01").glob("fig*.png"))) == 5
    assert "seed 300" in example.stdout and ("success" in example.stdout or "failed" in example.stdout)
    where = subprocess.run(
        [py, "-c", "import catchthrow; print(catchthrow.__file__)"], cwd=work, capture_output=True, text=True,
        check=True, env=env,
    ).stdout
    assert str(venv) in where and str(ROOT / "src") not in where
