"""Targets a scenario can be given besides its own: a run-time target
(`aimed_at`: the design re-aimed, planning/retarget.py), a target with a
design of its own (`designed_at`), the two bins of a sorting stream, and
the throw's own horizontal frame (along the line from the base to an aim
point, and across it). Geometry and scenario to scenario, no planning."""

from __future__ import annotations

import math

import numpy as np

from catchthrow.config.loading import with_overrides
from catchthrow.config.schema import Scenario


def aimed_at(scenario: Scenario, point_m) -> Scenario:
    """The scenario with its throw aimed at `point_m` (a run-time target, `target.throw_to_m`)."""
    return with_overrides(scenario, target={"throw_to_m": [float(v) for v in point_m]})


def designed_at(scenario: Scenario, point_m) -> Scenario:
    """The scenario with its design target's centre at `point_m` (world
    frame), measured from the base: a target with a throw design of its own."""
    x, y, z = (float(v) for v in point_m)
    base_x, base_y, _ = scenario.base_position_m()
    dx, dy = x - base_x, y - base_y
    return with_overrides(scenario, target={
        "reference": "base", "distance_m": math.hypot(dx, dy), "angle_from_line_deg": math.degrees(math.atan2(dy, dx)),
        "height_m": z, "throw_to_m": [],
    })


def throw_frame(base_m, aim_m) -> np.ndarray:
    """Rows: the horizontal unit vector from the base to the aim point, and
    the one across it (to its left)."""
    d = np.asarray(aim_m, float)[:2] - np.asarray(base_m, float)[:2]
    n = float(np.hypot(*d))
    along = d / n if n > 1e-9 else np.array([1.0, 0.0])
    return np.array([along, [-along[1], along[0]]])


def bin_target_m(base_m, target_m, apart_m: float, ball: int) -> np.ndarray:
    """Where ball `ball` goes when balls are sorted into two bins `apart_m`
    apart, across the line from the base to `target_m` and centred on it,
    in turn (ball 0 to the left bin, seen from the base); `target_m` itself
    when `apart_m` is 0."""
    target = np.asarray(target_m, float)
    if not apart_m:
        return target
    across = throw_frame(base_m, target)[1]
    side = 1.0 if ball % 2 == 0 else -1.0
    return target + np.array([*(side * apart_m / 2 * across), 0.0])


def sorting_bins(scenario: Scenario, apart_m: float) -> list[np.ndarray]:
    """The two bins of a stream sorting `apart_m` apart (balls 0, 2, … to the first)."""
    return [bin_target_m(scenario.base_position_m(), scenario.target_position_m(), apart_m, k) for k in (0, 1)]
