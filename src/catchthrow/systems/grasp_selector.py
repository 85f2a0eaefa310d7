"""Grasp selector: picks the intercept on the predicted ball path and the
catch motion to it (seeded; paper §4A: seed 300), as a Drake system.

What to plan and when is planning/catch_selection.py's (pure, shared with
the hardware controller); here it runs in periodic unrestricted updates:
the first plan as soon as a prediction exists (checked every `step_s`, the
simulation step), then on each `replan_period_s` tick. Output `catch_plan`:
a `CatchPlan`, a `NoCatch` (with its reason) or None before the first plan.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from catchthrow.config import Catch
from catchthrow.planning.catch_selection import REPLAN_SHIFT_M, CatchSelection, SelectorState  # noqa: F401
from catchthrow.systems.trial_seed import TrialSeedParameter


class GraspSelector(LeafSystem):
    def __init__(
        self, *, catch: Catch, base_m, q_ready_rad, trial_seed: int, throw_speed_ratio=None,
        confirmation_delay_s: float = 0.0, step_s: float | None = None, retry_after_no_catch: bool = False,
        rescue_speed_fraction_max: float | None = None, tilt_penalty_per_rad: float | None = None,
    ):
        """`throw_speed_ratio(q_c, q̇_c)`: the peak joint-speed ratio of the
        throw the planner would build from that catch state (None: ignore
        the throw when choosing the intercept). `confirmation_delay_s`: how
        long after the intercept the grasp is confirmed (0 for eq. 1's
        proximity trigger; the dynamic fidelity confirms when the fingers
        stall on the ball), so the throw is judged from the state it will
        start from. `step_s`: how often to look for the first prediction
        (None: only on the re-plan ticks). `rescue_speed_fraction_max`:
        the rescue's speed cap (None: the scenario's). `tilt_penalty_per_rad`:
        what a tilted palm costs a catch (None: the planner's default)."""
        super().__init__()
        self.selection = catch_selection(
            catch, base_m, q_ready_rad, throw_speed_ratio=throw_speed_ratio,
            confirmation_delay_s=confirmation_delay_s, retry_after_no_catch=retry_after_no_catch,
            rescue_speed_fraction_max=rescue_speed_fraction_max, tilt_penalty_per_rad=tilt_penalty_per_rad,
        )
        self.trial_seed = TrialSeedParameter(self, trial_seed)
        self._prediction = self.DeclareAbstractInputPort("prediction", AbstractValue.Make(None))
        self._state = self.DeclareAbstractState(AbstractValue.Make(SelectorState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(catch.replan_period_s, 0.0, self._update)
        if step_s is not None and step_s < catch.replan_period_s:
            # The first plan as soon as a prediction exists, not at the next
            # re-plan tick (up to replan_period_s later: at the edge of reach
            # those milliseconds decide the catch).
            self.DeclarePeriodicUnrestrictedUpdateEvent(step_s, 0.0, self._first_plan)
        # The plan is the state's: computed again only when the state changes
        # (not at every integrator stage).
        self.DeclareAbstractOutputPort(
            "catch_plan",
            lambda: AbstractValue.Make(None),
            self._calc_plan,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )

    def _first_plan(self, context, state):
        s: SelectorState = context.get_abstract_state(self._state).get_value()
        if s.plan is not None or s.pending is not None:
            return EventStatus.DidNothing()  # before evaluating the prediction
        return self._apply(state, s, self.selection.first_plan(s, self._prediction.Eval(context), context.get_time(),
                                                               self.trial_seed.get(context)))

    def _update(self, context, state):
        s: SelectorState = context.get_abstract_state(self._state).get_value()
        new = self.selection.update(s, self._prediction.Eval(context), context.get_time(), self.trial_seed.get(context))
        return self._apply(state, s, new)

    def _apply(self, state, s: SelectorState, new: SelectorState):
        if new is s:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _calc_plan(self, context, output):
        output.set_value(context.get_abstract_state(self._state).get_value().plan)

    def selector_state(self, context) -> SelectorState:
        return context.get_abstract_state(self._state).get_value()

    def set_state(self, context, s: SelectorState) -> None:
        """Start from `s` (a stream's next ball: where its first plan starts from, and when)."""
        context.get_mutable_abstract_state(self._state).set_value(s)


def catch_selection(
    catch: Catch, base_m, q_ready_rad, *, throw_speed_ratio=None, confirmation_delay_s: float = 0.0,
    retry_after_no_catch: bool = False, rescue_speed_fraction_max: float | None = None,
    tilt_penalty_per_rad: float | None = None,
) -> CatchSelection:
    """The pure selector with these settings (the planner's own defaults where a setting is None)."""
    options = {"rescue_speed_fraction_max": rescue_speed_fraction_max, "tilt_penalty_per_rad": tilt_penalty_per_rad}
    return CatchSelection(
        catch=catch,
        base_m=np.asarray(base_m, float),
        q_ready_rad=np.asarray(q_ready_rad, float),
        throw_speed_ratio=throw_speed_ratio,
        confirmation_delay_s=float(confirmation_delay_s),
        retry_after_no_catch=bool(retry_after_no_catch),
        plan_options={k: float(v) for k, v in options.items() if v is not None},
    )
