"""Release states for targets given at run time: a library indexed by catch
state and target, built once for the robot's setup and shipped.

Pure math at run time (numpy); the build uses the release library's own
per-catch-state solver (planning.release_library.best_release_for).

A run-time target differs from the design's in bearing, distance and
height. Bearing costs nothing: joint 1 turns the whole throw about the
base's vertical axis (planning/retarget.py). Distance and height change the
release itself: the design's release states are already within a few per
cent of rated speed, so a target 0.2 m farther is out of their reach. This
library holds, for a grid of targets on the base's +x bearing
(TARGET_DISTANCES_M from the base axis × TARGET_HEIGHTS_M of the target
plane, out to the first distance no catch state reaches) and CATCH_STATES
catch states of the `default` design's library, the entry
`best_release_for` finds: the shortest release time whose min-max
throw stays within THROW_SPEED_FRACTION, landing on that grid target
exactly, kept only when the released ball clears the hand, as planned or
with the FSM's turn of the wrist (planning.release_clearance: a throw
solved for landing alone is mostly blocked there). At run time the entries
of the grid targets nearest to the given one are re-aimed at it
(retarget.py: turned to its bearing, their release velocity moved the
least rated-speed-weighted amount to its distance and height), a
millisecond's work before the first catch.

The library is valid for one robot setup: the base height, the throw's
tail, the ball's radius, the gripper's opening and release ramp, and this
code (`setup_key`). A scenario with another setup has none, and its
run-time targets are re-aimed from its own design only.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from catchthrow.planning.release_library import LibraryEntry

TARGET_DISTANCES_M = tuple(round(0.8 + 0.1 * k, 2) for k in range(15))  # 0.8 … 2.2 m
TARGET_HEIGHTS_M = (0.0, 0.4, 0.8)
CATCH_STATES = 40
# The grid distances whose entries are re-aimed at a run-time target: the nearest this many.
NEAREST_DISTANCES = 2
FILE_PREFIX = "target_library_"


@dataclass(frozen=True)
class TargetCell:
    distance_m: float  # of the target from the base's vertical axis, on the +x bearing
    height_m: float  # of the target plane
    entries: list[LibraryEntry]


@dataclass(frozen=True)
class TargetLibrary:
    base_height_m: float
    tail_s: float
    ball_radius_m: float
    cells: list[TargetCell]

    def cell_aim_m(self, cell: TargetCell) -> np.ndarray:
        """Where the ball centre lands on the cell's target (world frame)."""
        return np.array([cell.distance_m, 0.0, cell.height_m + self.ball_radius_m])

    def nearest_cells(self, aim_m, base_m) -> list[TargetCell]:
        """The cells of the target-plane height nearest to the aim's, at the
        NEAREST_DISTANCES grid distances nearest to its distance from the base."""
        aim_m, base_m = np.asarray(aim_m, float), np.asarray(base_m, float)
        distance = math.hypot(aim_m[0] - base_m[0], aim_m[1] - base_m[1])
        height = float(aim_m[2]) - self.ball_radius_m
        z = min({c.height_m for c in self.cells}, key=lambda h: abs(h - height))
        level = [c for c in self.cells if c.height_m == z and c.entries]
        return sorted(level, key=lambda c: abs(c.distance_m - distance))[:NEAREST_DISTANCES]

    def to_dict(self) -> dict:
        return {
            "base_height_m": self.base_height_m, "tail_s": self.tail_s, "ball_radius_m": self.ball_radius_m,
            "cells": [
                {"distance_m": c.distance_m, "height_m": c.height_m, "entries": [asdict(e) for e in c.entries]}
                for c in self.cells
            ],
        }

    @staticmethod
    def from_dict(d: dict) -> "TargetLibrary":
        cells = [
            TargetCell(c["distance_m"], c["height_m"], [LibraryEntry(**e) for e in c["entries"]]) for c in d["cells"]
        ]
        return TargetLibrary(d["base_height_m"], d["tail_s"], d["ball_radius_m"], cells)


def source_scenario():
    """The scenario whose design's catch states index the library."""
    from catchthrow.config import load_scenario

    return load_scenario(scenario_name="default", scenario_text="throw: {planner: uct_online}")


def _setup(scenario) -> dict:
    return {
        "base_height_m": float(scenario.robot.base_height_m),
        "tail_s": round(float(scenario.throw.final_offset_s - scenario.throw.release_offset_s), 9),
        "ball_radius_m": float(scenario.ball.radius_m),
        # What decides whether the released ball clears the hand (the entries are kept only if it does).
        "open_width_m": float(scenario.gripper.open_width_m),
        "release_ramp_s": float(scenario.gripper.release_ramp_s),
    }


def setup_key(scenario) -> str:
    """The library's key for a scenario's robot setup: its setup values, the
    grid, the source design's key and the code (this module's and the design's)."""
    from catchthrow.planning import design as design_mod

    h = hashlib.sha256()
    h.update(json.dumps({**_setup(scenario), "distances": TARGET_DISTANCES_M, "heights": TARGET_HEIGHTS_M,
                         "catch_states": CATCH_STATES}, sort_keys=True).encode())
    h.update(design_mod.design_key(source_scenario()).encode())
    h.update(design_mod.code_fingerprint_of_source(Path(__file__).read_text()).encode())
    return h.hexdigest()[:16]


def file_name(scenario) -> str:
    return f"{FILE_PREFIX}{setup_key(scenario)}.json"


def load_target_library(scenario) -> TargetLibrary | None:
    """The shipped (or cached) library of the scenario's robot setup, or None.
    Never computed here: `build_target_library` is an offline step
    (scripts/dev/ship_designs.py)."""
    from catchthrow.planning import design as design_mod

    name = file_name(scenario)
    for path in (design_mod.shipped_design_path(name), design_mod.cache_dir() / name):
        if path is not None and Path(path).is_file():
            return TargetLibrary.from_dict(json.loads(Path(path).read_text()))
    return None


def build_target_library(scenario=None, *, progress=print) -> TargetLibrary:
    """Every grid cell's entries for the source design's catch states, in the
    setup of `scenario` (default: the source scenario's). Minutes."""
    from catchthrow.planning.design import load_design, one_blas_thread
    from catchthrow.planning.release_clearance import entry_clears_for
    from catchthrow.planning.release_design import release_x
    from catchthrow.planning.release_library import best_release_for
    from catchthrow.planning.retarget import retarget_release
    from catchthrow.robot.limits import THROW_SPEED_FRACTION

    source = source_scenario()
    scenario = scenario or source
    setup = _setup(scenario)
    design = load_design(source)
    entries = design.library.entries
    picked = [entries[round(k * (len(entries) - 1) / (CATCH_STATES - 1))] for k in range(CATCH_STATES)]
    base = np.array([0.0, 0.0, setup["base_height_m"]])
    design_aim = source.design_landing_aim_m()
    # Under contact a release whose hand meets its ball after release, with no turn of the wrist
    # that clears it, ends `release_blocked` (planning.release_clearance): such an entry is not kept.
    clears = entry_clears_for(scenario, setup["tail_s"])

    def compute():
        cells = []
        for height in TARGET_HEIGHTS_M:
            previous: dict[int, LibraryEntry] = {}
            for distance in TARGET_DISTANCES_M:
                aim = np.array([distance, 0.0, height + setup["ball_radius_m"]])
                found, solved = [], 0
                for k, e in enumerate(picked):
                    start = previous.get(k)
                    if start is not None:
                        x0 = release_x(start.q_r_rad, start.qd_r_radps)
                    else:
                        moved = retarget_release(e.q_r_rad, e.qd_r_radps, base_m=base, design_aim_m=design_aim,
                                                 aim_m=aim)
                        x0 = release_x(*(moved if moved is not None else (e.q_r_rad, e.qd_r_radps)))
                    entry = best_release_for(
                        (np.asarray(e.q_c_rad), np.asarray(e.qd_c_radps)), x0, base, aim, order="cubic",
                        tail_s=setup["tail_s"], speed_fraction_max=THROW_SPEED_FRACTION,
                    )
                    if entry is not None:
                        solved += 1
                        previous[k] = entry  # the next distance starts from it, offered or not
                        if clears(entry):
                            found.append(entry)
                cells.append(TargetCell(distance, height, found))
                progress(f"target {distance:.1f} m, plane {height:.1f} m: {len(found)} of {len(picked)} catch states "
                         f"({solved - len(found)} more land there, their hand meeting the ball)")
                if not solved:
                    break  # beyond the throw's reach on this plane: the farther targets are too
        return TargetLibrary(setup["base_height_m"], setup["tail_s"], setup["ball_radius_m"], cells)

    return one_blas_thread(compute)()
