"""Where a stream throws each ball: the scenario's target, or in turn two
bins (`sort_apart_m`), and with `learn` aimed where the landing correction
says (planning/landing_correction.py) from the landing sensor's reports of
the balls before (perception/landing_sensor.py): the stream that learns
from where its throws land, in one simulation.

The bins are known before the stream, so each has a throw design of its
own (`designed_at`: the scenario with its design target on the bin,
computed once and cached like any scenario's design, 1–2 minutes).
Re-aiming the scenario's design at a bin instead (a run-time target) holds
from the ready posture, but a stream catches from the moving arm, and the
re-aimed library, turned ±11° at joint 1, has less margin there: measured
in docs/stream.md.

The aim of ball k is fixed when the controller turns to it, from the
reports that have arrived by then on the stream's clock; with learning its
throw planner is the bin's (or the scenario's) design re-aimed there (a
run-time target: planning/retarget.py, milliseconds, outside the
transition). The correction reads the landing sensor alone: the sensor
reports each landed ball's simulated landing with its stated noise and
latency.
"""

from __future__ import annotations

import numpy as np

from catchthrow.config import LEVEL3_PLANNERS, Scenario
from catchthrow.config.targets import aimed_at, bin_target_m, designed_at, sorting_bins
from catchthrow.perception.landing_sensor import LandingSensor
from catchthrow.planning.design import cache_dir, cache_file_names, load_design, shipped_design_path
from catchthrow.planning.landing_correction import LandingCorrection, Observation
from catchthrow.planning.stream_motion import ThrowPlannerByBall
from catchthrow.planning.throw_planner import ScenarioThrowPlanner


def has_design(scenario: Scenario) -> bool:
    """Whether what `load_design` reads for the scenario (its design, and its
    release library for a Level 3 planner) is shipped or cached: no
    computation to wait for."""
    design_name, library_name = cache_file_names(scenario)
    names = [design_name, library_name] if scenario.throw.planner in LEVEL3_PLANNERS else [design_name]
    return all(shipped_design_path(n) is not None or (cache_dir() / n).is_file() for n in names)


def bins_to_design(scenario: Scenario, sort_apart_m: float) -> list[np.ndarray]:
    """The bins of a sorting stream whose designs it will compute (not yet shipped or cached)."""
    if not sort_apart_m:
        return []
    return [b for b in sorting_bins(scenario, sort_apart_m) if not has_design(designed_at(scenario, b))]


class StreamAims:
    """Each ball's target, the scenario it is judged by, and the throw planner
    aimed for it. `throw_planner` is None when every ball goes to the
    scenario's own target unaided (the diagram's own planner then)."""

    def __init__(self, scenario: Scenario, design, *, sort_apart_m: float, learn: bool, sensor: LandingSensor):
        self._s = scenario
        self._sort_apart_m = float(sort_apart_m)
        self._sensor = sensor
        self.correction = LandingCorrection(base_m=tuple(scenario.base_position_m())) if learn else None
        # bin (0 or 1; None: the scenario's target) → (its designed scenario, its design)
        self._bins: dict[int | None, tuple[Scenario, object]] = {None: (scenario, design)}
        # (bin, aim) → (its planner, that planner's speed_ratio() as first taken)
        self._planners: dict[tuple, tuple[ScenarioThrowPlanner, object]] = {}
        self.throw_planner = None
        if self._sort_apart_m:
            for side in (0, 1):  # both bins' designs now, not in the middle of the stream
                self._designed(side)
        if self._sort_apart_m or learn:
            self.throw_planner = ThrowPlannerByBall(*self._planner_at(self._bin(0), self.target_m(0), reaim=learn))

    def target_m(self, k: int) -> np.ndarray:
        return bin_target_m(self._s.base_position_m(), self._s.target_position_m(), self._sort_apart_m, k)

    def _bin(self, k: int) -> int | None:
        return k % 2 if self._sort_apart_m else None

    def _designed(self, side: int | None) -> tuple[Scenario, object]:
        """The bin's scenario with its design target there, and its design (computed once, cached)."""
        if side not in self._bins:
            scenario = designed_at(self._s, self.target_m(side))
            self._bins[side] = (scenario, load_design(scenario))
        return self._bins[side]

    def judged(self, k: int) -> Scenario:
        """The scenario ball k's record is judged by: its own target's."""
        return self._designed(self._bin(k))[0]

    def _planner_at(self, side: int | None, aim_m, *, reaim: bool) -> tuple[ScenarioThrowPlanner, object]:
        """The throw planner of the bin's design: its own (`aim_m` is the bin), or
        with `reaim` re-aimed at `aim_m` (a run-time target: the landing correction's aims)."""
        key = (side, reaim, *(round(float(v), 12) for v in aim_m))
        if key not in self._planners:
            scenario, design = self._designed(side)
            if reaim:
                scenario = aimed_at(scenario, aim_m)
            planner = ScenarioThrowPlanner(scenario, design)
            self._planners[key] = (planner, planner.speed_ratio())
        return self._planners[key]

    def turn_to(self, k: int, t_s: float) -> dict | None:
        """Aim ball k's throw, on the stream's clock at `t_s`; the learning entry
        of its record (None without learning)."""
        if self.throw_planner is None:
            return None
        target = self.target_m(k)
        if self.correction is None:
            self.throw_planner.use(*self._planner_at(self._bin(k), target, reaim=False))
            return None
        aim = self.correction.aim_for(target, t_s)
        if len(self._planners) > 8:  # one per ball while learning: keep the last few
            self._planners.pop(next(iter(self._planners)))
        self.throw_planner.use(*self._planner_at(self._bin(k), aim, reaim=True))
        c = self.correction
        return {
            "ball": k, "t_aimed_s": float(t_s), "aim_m": [float(v) for v in aim],
            "estimate_along_across_m": [float(v) for v in c.estimate_m], "learned_from": c.learned,
            "gated": c.gated, "landing_report": None, "correct": True,
        }

    def landed(self, k: int, seed: int, t_launch_s: float, landing_point_m, t_landing_s: float, aim_m) -> dict | None:
        """The sensor's report of ball k's landing (t in the ball's time), given to the correction."""
        if self.correction is None:
            return None
        m = self._sensor.measure(landing_point_m, t_landing_s, scenario_seed=self._s.random_seed, trial_seed=seed)
        self.correction.observe(Observation(t_launch_s + m.t_reported_s, tuple(aim_m), m.point_xy_m))
        return {"point_xy_m": list(m.point_xy_m), "t_reported_s": m.t_reported_s}
