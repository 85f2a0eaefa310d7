"""The throw designs shipped with the package: for every named scenario its
`uct` design (cubic) and its release library (none where no release state
reaches the target: `paper_floor`); for `default` also the quintic design;
the design and library of examples/02's scenario of one's own
(`side_target.yaml` here), so that the example starts at once; those of
`default`'s two sorting bins 0.5 m apart (`catchthrow stream
--sort_apart_m 0.5`: a design per bin, sim/stream_aim.py); and the
target library of the default robot setup, for targets given at run time
(`target_library_*.json`, planning/target_library.py).
The JSON files here are the design cache's own files (`planning/design.py`),
named by the same key (the design's inputs and code), written by
`scripts/dev/ship_designs.py` from this commit's code.

`planning.design` reads a file here before the cache: a shipped scenario's
trials then use the same design on every machine. (A design computed on
another machine can differ at about 1e-9 rad: its optimiser's numbers
depend on the BLAS kernels and the core count.) A file whose key no longer
matches the code is never read, and `tests/test_shipped_designs.py` fails
until the designs are written again.
"""

from __future__ import annotations

import dataclasses as dc
from pathlib import Path

from catchthrow.config import Scenario, load_scenario, shipped_scenario_names
from catchthrow.config.targets import designed_at, sorting_bins

SHIPPED_DESIGNS_DIR = Path(__file__).resolve().parent
# The sorting stream of docs/stream.md: two bins this far apart.
SHIPPED_SORT_APART_M = 0.5


@dc.dataclass(frozen=True)
class ShippedDesign:
    label: str  # "default", "default quintic", ...
    scenario: Scenario
    with_library: bool  # the release library too (uct_library / uct_online)


def shipped_designs() -> list[ShippedDesign]:
    """What is shipped, in the order it is written."""
    out = []
    for name in shipped_scenario_names():
        out.append(ShippedDesign(name, load_scenario(scenario_name=name), with_library=True))
    quintic = load_scenario(scenario_name="default", scenario_text="throw: {order: quintic}")
    out.append(ShippedDesign("default quintic", quintic, with_library=False))
    example = load_scenario(scenario_text=(SHIPPED_DESIGNS_DIR / "side_target.yaml").read_text())
    out.append(ShippedDesign("side_target (examples/02)", example, with_library=True))
    default = load_scenario(scenario_name="default")
    for side, bin_m in zip(("left", "right"), sorting_bins(default, SHIPPED_SORT_APART_M), strict=True):
        out.append(ShippedDesign(f"default, {side} sorting bin", designed_at(default, bin_m), with_library=True))
    return out
