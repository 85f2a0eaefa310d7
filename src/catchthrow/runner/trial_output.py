"""Write one trial's results: record.json, trace.npz, scenario.yaml, figures,
and optionally replay.html and the diagram's Graphviz source.

Each file is written to a temporary name and renamed into place, so a
directory never holds a half-written file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

import numpy as np

from catchthrow.config import Scenario, dump_scenario


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_trial(scenario: Scenario, seed: int, out: Path, *, html: bool = False, graphviz: str | None = None) -> dict:
    from catchthrow.sim.trial import run_trial

    out.mkdir(parents=True, exist_ok=True)
    result = run_trial(scenario, seed)
    _atomic_write_bytes(out / "scenario.yaml", dump_scenario(scenario).encode())
    tmp_npz = out / f".trace.{os.getpid()}.npz"
    np.savez_compressed(tmp_npz, **result.trace)
    os.replace(tmp_npz, out / "trace.npz")
    _atomic_write_bytes(out / "record.json", (json.dumps(result.record, indent=2) + "\n").encode())
    try:
        from catchthrow.reporting.plots import trial_figures
    except ImportError:  # plots not installed in a minimal build
        trial_figures = None
    if trial_figures is not None:
        trial_figures(result.record, result.trace, out)
    if html:
        from catchthrow.reporting.replay import write_replay_html

        write_replay_html(scenario, result.trace, out / "replay.html")
    if graphviz:
        from catchthrow.planning.design import load_design
        from catchthrow.sim.diagram import build_diagram

        handles = build_diagram(scenario, load_design(scenario), seed)
        _atomic_write_bytes(Path(graphviz), handles.diagram.GetGraphvizString().encode())
    return result.record
