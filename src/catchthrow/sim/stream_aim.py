"""Where a stream throws each ball: the scenario's target, or in turn two
bins (`sort_apart_m`), and with `learn` aimed where the landing correction
says (planning/landing_correction.py) from the landing sensor's reports of
the balls before (perception/landing_sensor.py): the stream that learns
from where its throws land, in one simulation.

The aim of ball k is fixed when the controller turns to it, from the
reports that have arrived by then on the stream's clock; its throw planner
is the scenario's re-aimed there (a run-time target: planning/retarget.py,
milliseconds, outside the transition). The correction reads the landing
sensor alone: the sensor reports each landed ball's simulated landing with
its stated noise and latency.
"""

from __future__ import annotations

import numpy as np

from catchthrow.config import Scenario, with_overrides
from catchthrow.perception.landing_sensor import LandingSensor
from catchthrow.planning.landing_correction import LandingCorrection, Observation
from catchthrow.planning.stream_motion import ThrowPlannerByBall, bin_target_m
from catchthrow.planning.throw_planner import ScenarioThrowPlanner


def aimed_at(scenario: Scenario, point_m) -> Scenario:
    """The scenario with its throw aimed at `point_m` (a run-time target, `target.throw_to_m`)."""
    return with_overrides(scenario, target={"throw_to_m": [float(v) for v in point_m]})


class StreamAims:
    """Each ball's target, the scenario it is judged by, and the throw planner
    aimed for it. `throw_planner` is None when every ball goes to the
    scenario's own target unaided (the diagram's own planner then)."""

    def __init__(self, scenario: Scenario, design, *, sort_apart_m: float, learn: bool, sensor: LandingSensor):
        self._s, self._design = scenario, design
        self._sort_apart_m = float(sort_apart_m)
        self._sensor = sensor
        self.correction = LandingCorrection(base_m=tuple(scenario.base_position_m())) if learn else None
        self._judged = {}
        # aim → (its planner, that planner's speed_ratio() as first taken)
        self._planners: dict[tuple, tuple[ScenarioThrowPlanner, object]] = {}
        self.throw_planner = None
        if self._sort_apart_m or learn:
            self.throw_planner = ThrowPlannerByBall(*self._planner_at(self.target_m(0)))

    def target_m(self, k: int) -> np.ndarray:
        return bin_target_m(self._s.base_position_m(), self._s.target_position_m(), self._sort_apart_m, k)

    def judged(self, k: int) -> Scenario:
        """The scenario ball k's record is judged by: its own target's."""
        if not self._sort_apart_m:
            return self._s
        side = k % 2
        if side not in self._judged:
            self._judged[side] = aimed_at(self._s, self.target_m(k))
        return self._judged[side]

    def _planner_at(self, aim_m) -> tuple[ScenarioThrowPlanner, object]:
        key = tuple(round(float(v), 12) for v in aim_m)
        if key not in self._planners:
            planner = ScenarioThrowPlanner(aimed_at(self._s, aim_m), self._design)
            self._planners[key] = (planner, planner.speed_ratio())
        return self._planners[key]

    def turn_to(self, k: int, t_s: float) -> dict | None:
        """Aim ball k's throw, on the stream's clock at `t_s`; the learning entry
        of its record (None without learning)."""
        if self.throw_planner is None:
            return None
        target = self.target_m(k)
        if self.correction is None:
            self.throw_planner.use(*self._planner_at(target))
            return None
        aim = self.correction.aim_for(target, t_s)
        if len(self._planners) > 8:  # one per ball while learning: keep the last few
            self._planners.pop(next(iter(self._planners)))
        self.throw_planner.use(*self._planner_at(aim))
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
