"""The design a trial throws with when its target is given at run time (`target.throw_to_m`).

Pure math: the scenario's design re-aimed (planning/retarget.py) with the
target library of its robot setup (planning/target_library.py), once, before
the first catch.
"""

from __future__ import annotations

import dataclasses

from catchthrow.config.schema import LEVEL3_PLANNERS
from catchthrow.planning.retarget import retarget_design
from catchthrow.planning.target_library import load_target_library
from catchthrow.planning.throw_design import ThrowDesign


def design_for_scenario(design: ThrowDesign, scenario) -> ThrowDesign:
    """The design as the scenario's trial throws it: re-aimed when its target is
    given at run time, else the design itself."""
    if not scenario.target.throw_to_m:
        return design
    moved = retarget_design(
        design, base_m=scenario.base_position_m(), design_aim_m=scenario.design_landing_aim_m(),
        aim_m=scenario.landing_aim_m(), target_library=load_target_library(scenario),
    )
    # `uct` and `sequential` throw through the fixed release only.
    return moved if scenario.throw.planner in LEVEL3_PLANNERS else dataclasses.replace(moved, library=None)
