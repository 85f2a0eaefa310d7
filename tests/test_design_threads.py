"""A scenario's design does not depend on the machine's BLAS thread count
(planning/design.py, `one_blas_thread`): the design of a scenario of one's
own (examples/02's `side_target`, on fewer design launches) computed in two
processes, one with OPENBLAS_NUM_THREADS=1 and one with 2, is the same to
the last bit. Without the pin the two differ (at about 1e-13 in the
nominal throw ratio, measured)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

_COMPUTE = """
import json, sys
from pathlib import Path
from catchthrow.config import load_scenario
from catchthrow.planning import design as design_mod
scenario = load_scenario(scenario_text=Path(sys.argv[1]).read_text())
design_mod.DESIGN_SAMPLES = 3
design = design_mod.compute_design(scenario)
print(json.dumps({
    "q_ready": design.q_ready_rad.tolist(),
    "fixed_release": design.fixed_release.to_dict(),
    "catch_states": [(a.tolist(), b.tolist()) for a, b in design.catch_states],
}))
"""


@pytest.mark.slow
def test_a_user_scenarios_design_is_the_same_with_one_and_two_blas_threads(tmp_path):
    scenario_file = REPO / "src" / "catchthrow" / "designs" / "side_target.yaml"
    runs = {}
    for threads in ("1", "2"):
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads, "CATCHTHROW_CACHE": str(tmp_path)}
        runs[threads] = subprocess.Popen(
            [sys.executable, "-c", _COMPUTE, str(scenario_file)], env=env, stdout=subprocess.PIPE, text=True
        )
    out = {threads: proc.communicate(timeout=300)[0] for threads, proc in runs.items()}
    assert all(proc.returncode == 0 for proc in runs.values())
    assert '"fixed_release"' in out["1"]
    assert out["1"] == out["2"]
