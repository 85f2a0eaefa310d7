"""When to plan the catch, and from where, pure: the grasp selector's logic
(paper §4A), shared by the simulated grasp selector
(systems/grasp_selector.py) and the hardware controller
(hardware/controller.py).

The first plan is made as soon as a prediction exists; then the catch is
planned again on each re-plan tick while the prediction moves the
intercept by more than REPLAN_SHIFT_M, from the current planned arm state
(so the reference stays C¹), until `commit_before_intercept_s` before the
intercept. With `retry_after_no_catch` (a prediction that improves as
measurements arrive: the camera's), a plan that finds no catch is
provisional: on each re-plan tick where the predicted path has moved by
REPLAN_SHIFT_M or more since the last try, the selector plans again, until a
catch is found or the predicted ball has passed its closest approach to the
shoulder. Until then the plan stays None (the arm holds its posture); only
then is the last `NoCatch` published.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from catchthrow import seeds
from catchthrow.config import Catch
from catchthrow.planning.catch import SHOULDER_HEIGHT_M, CatchPlan, NoCatch, plan_catch_for
from catchthrow.planning.fsm import reference

REPLAN_SHIFT_M = 0.005
# How far ahead a provisional NoCatch looks for the ball's closest approach
# (plan_catch's own horizon).
_APPROACH_HORIZON_S = 2.0


@dataclass(frozen=True)
class SelectorState:
    plan: CatchPlan | NoCatch | None = None
    calls: int = 0
    # retry_after_no_catch: the last NoCatch while the path is still to come
    # (not published; `plan` stays None), and the prediction it was made on.
    pending: NoCatch | None = None
    pending_prediction: object = None
    # A stream's next ball (sim/stream.py): the arm's motion before the first plan, which that plan
    # starts from (its state at the plan's time; None: at rest in the ready posture), and the time
    # before which no first plan is made (the arm is still on its way to the ready posture).
    start: object = None
    not_before_s: float = float("-inf")

    def __deepcopy__(self, memo):
        # Immutable by construction (frozen, replaced on change, arrays never
        # written): Drake clones abstract state before every unrestricted
        # update, and a real deep copy of the trajectories here cost ~30 % of
        # a trial's wall time (profiled).
        return self


@dataclass(frozen=True)
class CatchSelection:
    """The selector's settings; `update` is one re-plan tick.

    `throw_speed_ratio(q_c, q̇_c)`: the peak joint-speed ratio of the throw
    the planner would build from that catch state (None: ignore the throw
    when choosing the intercept). `confirmation_delay_s`: how long after the
    intercept the grasp is confirmed, so the throw is judged from the state
    it will start from. `plan_options`: `plan_catch_for`'s keyword settings
    (the rescue's speed cap, the tilt penalty) where not its defaults."""

    catch: Catch
    base_m: np.ndarray
    q_ready_rad: np.ndarray
    throw_speed_ratio: object = None
    confirmation_delay_s: float = 0.0
    retry_after_no_catch: bool = False
    plan_options: dict = field(default_factory=dict)

    def first_plan(self, s: SelectorState, prediction, t: float, trial_seed: int) -> SelectorState:
        """The first plan, between re-plan ticks (on a tick `update` makes it)."""
        if s.plan is not None or s.pending is not None:
            return s  # planned, or planning again on the re-plan ticks
        ticks = t / self.catch.replan_period_s
        if abs(ticks - round(ticks)) < 1e-6:
            return s
        return self.update(s, prediction, t, trial_seed)

    def update(self, s: SelectorState, prediction, t: float, trial_seed: int) -> SelectorState:
        """The selector's state after a re-plan tick at `t` with `prediction`
        (`s` itself when nothing changes)."""
        if prediction is None:
            return s
        plan = s.plan
        if isinstance(plan, NoCatch):
            return s
        approaching = None  # the provisional NoCatch's test, when made below (True then)
        if isinstance(plan, CatchPlan):
            if t >= plan.t_intercept_s - self.catch.commit_before_intercept_s:
                return s  # committed
            shift = np.linalg.norm(prediction.position(plan.t_intercept_s) - plan.p_intercept_m)
            if shift < REPLAN_SHIFT_M:
                return s
            q_now, qd_now = plan.trajectory.position(t), plan.trajectory.velocity(t)
        else:
            if s.pending is not None:  # a provisional NoCatch (retry_after_no_catch)
                approaching = self.approaching(prediction, t)
                if not approaching:
                    return SelectorState(plan=s.pending, calls=s.calls, start=s.start)  # the ball has passed: final
                if self._path_shift_m(prediction, s.pending_prediction, t) < REPLAN_SHIFT_M:
                    return s  # the same path as last time: the same answer
            if t < s.not_before_s - 1e-9:
                return s
            if s.start is None:
                q_now, qd_now = self.q_ready_rad, np.zeros(7)
            else:
                q_now, qd_now, _ = reference(s.start, t, self.q_ready_rad)
        rng = seeds.rng("grasp_selector", self.catch.selector_seed, trial_seed, s.calls)
        # The time-optimal rescue for a first plan, and to re-plan one: a
        # Hermite plan in hand is kept when its re-plan finds none, as before.
        rescue = not isinstance(plan, CatchPlan) or plan.motion == "time_optimal"
        new = plan_catch_for(
            self.catch,
            prediction,
            t_now_s=t,
            q_now_rad=q_now,
            qd_now_radps=qd_now,
            base_m=self.base_m,
            rng=rng,
            q_ready_rad=self.q_ready_rad,
            throw_speed_ratio=self.throw_speed_ratio,
            throw_state_delay_s=self.confirmation_delay_s,
            rescue=rescue,
            **self.plan_options,
        )
        if isinstance(new, NoCatch) and isinstance(plan, CatchPlan):
            new = plan  # keep the plan we have rather than give up
        elif isinstance(new, NoCatch) and self.retry_after_no_catch and (approaching or self.approaching(prediction, t)):
            return SelectorState(
                plan=None, calls=s.calls + 1, pending=new, pending_prediction=prediction, start=s.start,
                not_before_s=s.not_before_s,
            )
        return SelectorState(plan=new, calls=s.calls + 1, start=s.start, not_before_s=s.not_before_s)

    def approaching(self, prediction, t: float) -> bool:
        """Whether the predicted ball's closest approach to the shoulder is
        still at least `min_lead_s` ahead."""
        times = t + self.catch.min_lead_s + np.linspace(0.0, _APPROACH_HORIZON_S, 201)
        shoulder_m = self.base_m + np.array([0.0, 0.0, SHOULDER_HEIGHT_M])
        distance = np.linalg.norm(prediction.position(times) - shoulder_m, axis=1)
        return int(np.argmin(distance)) > 0

    def _path_shift_m(self, prediction, before, t: float) -> float:
        """How far the predicted path has moved since `before`, over the
        stretch a catch could be planned on (the next _APPROACH_HORIZON_S)."""
        times = t + self.catch.min_lead_s + np.linspace(0.0, _APPROACH_HORIZON_S, 41)
        return float(np.max(np.linalg.norm(prediction.position(times) - before.position(times), axis=1)))
