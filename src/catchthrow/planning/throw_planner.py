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
import dataclasses as dc
from collections.abc import Callable

import numpy as np

from catchthrow.config.schema import LEVEL3_PLANNERS
from catchthrow.planning import online_release
from catchthrow.planning.hermite import TRAJECTORY_ORDERS, CubicHermiteTrajectory
from catchthrow.planning.release_clearance import entry_clears_for
from catchthrow.planning.release_design import ReleaseProblem, release_of, release_x
from catchthrow.planning.release_library import ACCELERATION_SCALE, LibraryEntry, ReleaseLibrary
from catchthrow.planning.run_time_target import design_for_scenario
from catchthrow.planning.throw import ThrowPlan, ThrowRejected, plan_throw, throw_speed_ratio_fn
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.robot.limits import THROW_SPEED_FRACTION

# How many throws the scenario's planner plans before its first catch (see `ScenarioThrowPlanner.warm_up`).
WARM_UP_THROWS = 16
# `ScenarioThrowPlanner.prepare`: the release times tried, and each solve's iteration bound.
PREPARE_RELEASE_OFFSETS_S = (0.45, 0.60)
PREPARE_ITERATIONS = 30
PREPARE_SAMPLES = (16, 5)  # of the throw and of its tail: the exact check at t_c decides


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

    def prepare(self, q_i: np.ndarray, qd_i: np.ndarray) -> None:
        """Called once per catch, fsm.PREPARE_LEAD_S before the planned
        intercept (or at the first catch plan, when that comes later), with
        the planned catch state: work the planner may do before t_c, outside
        the transition. Nothing by default."""
        return None

    def fallback(self, t_s: float, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> ThrowPlan | ThrowRejected | None:
        """Another throw from the reference's state at t_s (just after t_c),
        when the one `plan` gave would meet its own ball after release and no
        turn of the wrist clears it (the FSM asks, once); None: there is none."""
        return None


class ScenarioThrowPlanner(ThrowPlanner):
    """The scenario's `throw.planner` with its offline `design`, re-aimed
    once here when the scenario gives its target at run time
    (`target.throw_to_m`, planning/retarget.py: milliseconds, before the
    first catch, outside the transition)."""

    def __init__(self, scenario, design: ThrowDesign, *, prepares: bool = True):
        self.scenario = scenario
        self.design = design_for_scenario(design, scenario)
        # The Level 3 library as designed (or re-aimed), to which `prepare` adds one entry per catch.
        self._base_library = self.design.library
        # A run-time target's library was not built for this launcher's catches: an entry for every
        # catch. At the design's own target, only for a catch none of its nearest entries suits.
        self._every_catch = bool(scenario.target.throw_to_m)
        self._prepares = prepares and self._base_library is not None and scenario.throw.planner in LEVEL3_PLANNERS
        # Under contact, a prepared release whose hand would meet its ball is not offered (the next release time is tried).
        dynamic = scenario.simulation.fidelity == "dynamic"
        self._clears = entry_clears_for(scenario, self._base_library.tail_s) if self._prepares and dynamic else None

    def plan(self, t_c_s, q_c, qd_c, qdd_c) -> ThrowPlan | ThrowRejected:
        return plan_throw(self.scenario, self.design, t_c_s, q_c, qd_c, qdd_c)

    def speed_ratio(self):
        return throw_speed_ratio_fn(self.scenario, self.design)

    def fallback(self, t_s, q, qd, qdd):
        """`uct_online`'s refined release blocked: the library's own entry for the state (`uct_library`'s throw)."""
        if self.scenario.throw.planner != "uct_online":
            return None
        library_only = dc.replace(self.scenario, throw=dc.replace(self.scenario.throw, planner="uct_library"))
        return plan_throw(library_only, self.design, t_s, q, qd, qdd)

    def prepare(self, q_i, qd_i) -> None:
        """A release for the planned catch state, added to the library for
        t_c: for a target given at run time (whose library was not built for
        this launcher's catches) at every catch; at the design's own target
        when none of the library's nearest entries suits the planned state
        (a catch the design's selector would not have made: the contact
        fidelity's squarer palm, a stream's moving arm). The
        release library's min-max problem for that one state
        (planning.release_design.ReleaseProblem), warm-started from the
        nearest entry, at PREPARE_RELEASE_OFFSETS_S in turn until one is
        within THROW_SPEED_FRACTION: at most two solves, bounded by their
        iterations (the release time is then shortened at t_c, as for any
        entry). It replaces the previous catch's, so a trial never sees
        another's."""
        if not self._prepares:
            return
        library, sc = self._base_library, self.scenario
        if self.design.library is not library:  # the last catch's release goes
            self.design = dc.replace(self.design, library=library)
        state = (np.asarray(q_i, float), np.asarray(qd_i, float))
        if not self._every_catch and online_release.library_choice(
            library, sc.throw.order, *state, np.zeros(7)
        ) is not None:
            return  # a catch the library covers
        nearest = library.nearest(q_i, qd_i, 1)[0]
        entry = None
        for offset in PREPARE_RELEASE_OFFSETS_S:
            problem = ReleaseProblem(
                sc.base_position_m(), sc.landing_aim_m(), release_offset_s=offset,
                final_offset_s=offset + library.tail_s, speed_fraction_max=THROW_SPEED_FRACTION,
                order_cls=TRAJECTORY_ORDERS.get(sc.throw.order, CubicHermiteTrajectory),
                acceleration_scale=ACCELERATION_SCALE, samples=PREPARE_SAMPLES,
            )
            x = problem.solve([state], release_x(nearest.q_r_rad, nearest.qd_r_radps), maxiter=PREPARE_ITERATIONS)
            if x is not None and x[14] <= THROW_SPEED_FRACTION:
                q_r, qd_r = release_of(x)
                entry = LibraryEntry(state[0].tolist(), state[1].tolist(), q_r.tolist(), qd_r.tolist(), offset,
                                     float(x[14]))
                if self._clears is None or self._clears(entry):
                    break
                entry = None  # its hand would meet its ball: the next release time
        entries = library.entries + ([entry] if entry is not None else [])
        self.design = dc.replace(self.design, library=ReleaseLibrary(entries, library.tail_s))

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
