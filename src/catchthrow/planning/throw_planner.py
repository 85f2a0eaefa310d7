"""The throw planner interface: what the FSM asks at grasp confirmation.

At t_c the FSM hands the measured state (q_c, q̇_c) and the catch
reference's acceleration q̈_c to `ThrowPlanner.plan`, which returns a
checked `ThrowPlan` (the joint trajectory from t_c through the release to
rest, and when to let go) or a `ThrowRejected` with the failure reason. The
time `plan` takes is the transition latency the record reports.

`ScenarioThrowPlanner` is the scenario's own (`throw.planner`: `uct`,
`uct_library`, `uct_online`, `sequential`; planning/throw.py). A planner of
one's own subclasses `ThrowPlanner` and is passed to `run_trial(...,
throw_planner=...)` (examples/03_own_planner.py). Its `speed_ratio`, if
given, lets the grasp selector prefer the catches it can throw from.
"""

from __future__ import annotations

import abc
from collections.abc import Callable

import numpy as np

from catchthrow.planning import online_release
from catchthrow.planning.run_time_target import design_for_scenario
from catchthrow.planning.throw import ThrowPlan, ThrowRejected, plan_throw, throw_speed_ratio_fn
from catchthrow.planning.throw_design import ThrowDesign

# How many throws the scenario's planner plans before its first catch (see `ScenarioThrowPlanner.warm_up`).
WARM_UP_THROWS = 16


class ThrowPlanner(abc.ABC):
    """Builds the throw at grasp confirmation from the measured state."""

    @abc.abstractmethod
    def plan(self, t_c_s: float, q_c: np.ndarray, qd_c: np.ndarray, qdd_c: np.ndarray) -> ThrowPlan | ThrowRejected:
        """The throw from (t_c, q_c, q̇_c, q̈_c), checked against the iiwa's
        limits, or why there is none."""

    def speed_ratio(self) -> Callable[[np.ndarray, np.ndarray], float] | None:
        """(q_c, q̇_c) ↦ the peak joint-speed ratio (to rated) of the throw
        this planner would make from that catch state, for the grasp
        selector to prefer catches it can throw from; None: no preference."""
        return None

    def warm_up(self) -> None:
        """Called once before the first catch (the diagram is built): work a
        controller would do before it goes live. Nothing by default."""
        return None


class ScenarioThrowPlanner(ThrowPlanner):
    """The scenario's `throw.planner` with its offline `design`, re-aimed
    once here when the scenario gives its target at run time
    (`target.throw_to_m`, planning/retarget.py: milliseconds, before the
    first catch, outside the transition)."""

    def __init__(self, scenario, design: ThrowDesign):
        self.scenario = scenario
        self.design = design_for_scenario(design, scenario)

    def plan(self, t_c_s, q_c, qd_c, qdd_c) -> ThrowPlan | ThrowRejected:
        return plan_throw(self.scenario, self.design, t_c_s, q_c, qd_c, qdd_c)

    def speed_ratio(self):
        return throw_speed_ratio_fn(self.scenario, self.design)

    def warm_up(self) -> None:
        """Plan WARM_UP_THROWS throws from the design's catch states, and drop
        them: a process's first transition runs code the interpreter has not
        yet specialised (Python 3.11) on tables not yet in the caches, as a
        controller's first call would (docs/performance.md measures it).
        `plan_throw` is a function of its arguments (its caches are exact),
        so the trials' throws are the same."""
        design = self.design
        if design.library is not None:
            online_release.warm_up(design.library, self.scenario.throw.order)
        states = design.catch_states or [(design.q_ready_rad, np.zeros(7))]
        for k in range(WARM_UP_THROWS):
            q_c, qd_c = states[k % len(states)]
            plan_throw(self.scenario, design, 0.0, np.asarray(q_c, float), np.asarray(qd_c, float), np.zeros(7))
