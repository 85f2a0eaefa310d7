"""The motion planner: the FSM of planning/fsm.py as a Drake system.

It holds the `FsmState` in its abstract state, runs `fsm.step` in a
periodic unrestricted update with its input ports as the observations, and
its outputs only evaluate what the state holds (the MIT manipulation
`Planner` pattern). The throw at t_c comes from a `ThrowPlanner`
(planning/throw_planner.py): the scenario's own unless one is given.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from catchthrow import seeds
from catchthrow.config import Scenario
from catchthrow.planning import fsm as fsm_steps
from catchthrow.planning.fsm import FsmSettings, FsmState, Mode
from catchthrow.planning.throw_planner import ThrowPlanner
from catchthrow.systems.trial_seed import TrialSeedParameter

# The `reference` output's parts: desired state (q, q̇), desired q̈, finger opening.
REFERENCE_SIZES = (14, 7, 1)
# How many (trajectory, time) reference answers the planner keeps.
_RECENT_REFERENCES = 4


class MotionPlanner(LeafSystem):
    """The FSM (paper §4B) and the trajectory in force.

    Input ports: `prediction` (BallPrediction or None: what perception
    published; there is no ball-state input), `catch_plan` (the grasp
    selector's), `iiwa_state` (14, measured), `wsg_state` (4: the finger
    joints' positions and velocities), `ball_in_hand` (where the finger pads
    sense the ball, or None), and with `throw.state_delay_s` > 0
    `iiwa_state_delayed` (14, the state the throw is planned from at t_c;
    `throw.state_noise_*` is added from the trial's seed, paper §7 (i)).
    Output ports: `iiwa_desired_state` (14), `iiwa_desired_acceleration` (7,
    the inverse dynamics controller's feed-forward), `desired_width` (1, m),
    `reference` (22: the three in one vector [q, q̇, q̈, width], from one
    evaluation), `fsm` (FsmState).

    Whether the true ball is in the hand is not decided here, nor whether a
    held ball slips: the simulation monitor checks both on the plant.
    """

    def __init__(self, *, scenario: Scenario, throw_planner: ThrowPlanner, q_ready_rad, trial_seed: int):
        super().__init__()
        self._settings = FsmSettings.of_scenario(scenario, q_ready_rad)
        self._recent: dict = {}
        self._recent_vectors: dict = {}
        self._throw_planner = throw_planner
        self._prediction = self.DeclareAbstractInputPort("prediction", AbstractValue.Make(None))
        self._catch_plan = self.DeclareAbstractInputPort("catch_plan", AbstractValue.Make(None))
        self._iiwa_state = self.DeclareVectorInputPort("iiwa_state", BasicVector(14))
        th = scenario.throw
        self._state_delayed = None
        if th.state_delay_s > 0:
            self._state_delayed = self.DeclareVectorInputPort("iiwa_state_delayed", BasicVector(14))
        self._state_noise = (th.state_noise_position_std_rad, th.state_noise_velocity_std_radps)
        self._random_seed = scenario.random_seed
        self.trial_seed = TrialSeedParameter(self, trial_seed)
        throw_planner.warm_up()
        self._wsg_state = self.DeclareVectorInputPort("wsg_state", BasicVector(4))
        self._ball_in_hand = self.DeclareAbstractInputPort("ball_in_hand", AbstractValue.Make(None))
        self._fsm = self.DeclareAbstractState(AbstractValue.Make(FsmState()))
        # A stream's next ball (sim/stream.py): the motion the arm follows until there is a catch plan
        # (None: hold the ready posture).
        self._approach = self.DeclareAbstractState(AbstractValue.Make(_Held(None)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(scenario.simulation.time_step_s, 0.0, self._update)
        # The reference is a function of the time, the FSM and the catch plan
        # alone: its outputs are computed again only when one of them changes.
        reference_sources = {
            self.time_ticket(), self.abstract_state_ticket(self._fsm), self.input_port_ticket(self._catch_plan.get_index()),
            self.abstract_state_ticket(self._approach),
        }
        for name, size, calc in (
            ("iiwa_desired_state", 14, self._calc_desired),
            ("iiwa_desired_acceleration", 7, self._calc_desired_acceleration),
            ("desired_width", 1, self._calc_width),
            ("reference", sum(REFERENCE_SIZES), self._calc_reference),
        ):
            self.DeclareVectorOutputPort(name, BasicVector(size), calc, prerequisites_of_calc=reference_sources)
        # The FSM output depends on the state alone (the camera tracker reads
        # it, and feeds the planner: no algebraic loop).
        self.DeclareAbstractOutputPort(
            "fsm",
            lambda: AbstractValue.Make(FsmState()),
            self._calc_fsm,
            prerequisites_of_calc={self.abstract_state_ticket(self._fsm)},
        )

    def _update(self, context, state):
        fsm: FsmState = context.get_abstract_state(self._fsm).get_value()
        new = fsm_steps.step(fsm, context.get_time(), _PortObservations(self, context), self._settings, self._throw_planner)
        if new is fsm:
            # Nothing to write. DidNothing leaves the context's state as it
            # was; Succeeded would copy it back and invalidate everything
            # computed from the FSM (the reference, and what reads it).
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._fsm).set_value(new)
        return EventStatus.Succeeded()

    def state_at_t_c(self, context, q, qd):
        """(q_c, q̇_c) the throw is planned from, and (as FSM fields) how far
        that is from the true state: the true state; or the state
        `throw.state_delay_s` ago, plus Gaussian noise of
        `throw.state_noise_*` (seeded by the trial)."""
        sigma_q, sigma_qd = self._state_noise
        if self._state_delayed is None and not (sigma_q or sigma_qd):
            return q, qd, {}
        q_m, qd_m = q, qd
        if self._state_delayed is not None:
            x = self._state_delayed.Eval(context)
            q_m, qd_m = np.array(x[:7]), np.array(x[7:])
        # One stream each (index 0: position, 1: velocity): a velocity noise
        # draws the same numbers whether or not there is a position noise.
        error_seed = (self._random_seed, self.trial_seed.get(context))
        if sigma_q:
            q_m = q_m + seeds.rng("t_c_state_noise", *error_seed, 0).normal(0.0, sigma_q, 7)
        if sigma_qd:
            qd_m = qd_m + seeds.rng("t_c_state_noise", *error_seed, 1).normal(0.0, sigma_qd, 7)
        errors = {
            "t_c_state_error_rad": float(np.max(np.abs(q_m - q))),
            "t_c_state_error_radps": float(np.max(np.abs(qd_m - qd))),
        }
        return q_m, qd_m, errors

    def set_approach(self, context, trajectory) -> None:
        """The motion to follow until there is a catch plan (a stream's way to its next ball)."""
        context.get_mutable_abstract_state(self._approach).set_value(_Held(trajectory))

    # --- outputs ---------------------------------------------------------
    def _trajectory(self, context, fsm: FsmState):
        traj = fsm_steps.reference_trajectory(fsm, lambda: self._catch_plan.Eval(context))
        approach = context.get_abstract_state(self._approach).get_value().value
        if approach is None or traj is None:
            return approach if traj is None else traj
        # A stream's way back, set once done with this ball (after the FSM's last transition;
        # an earlier one led to this ball's catch and is past).
        done = fsm.mode in (Mode.POST_RELEASE, Mode.FAILED) and approach.start_time_s >= fsm.log[-1][1] - 1e-9
        return approach if done else traj

    def _reference(self, context) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fsm = context.get_abstract_state(self._fsm).get_value()
        traj = self._trajectory(context, fsm)
        t = context.get_time()
        # The simulator sets the same time again between a step's stages and
        # the plant's discrete updates, which empties Drake's cache of this
        # output: the last few (trajectory, time) answers are kept here (the
        # same numbers: the reference is a function of these two alone).
        key = (id(traj), t)
        hit = self._recent.get(key)
        if hit is not None and hit[0] is traj:
            return hit[1]
        value = fsm_steps.reference(traj, t, self._settings.q_ready_rad)
        if len(self._recent) >= _RECENT_REFERENCES:
            self._recent.pop(next(iter(self._recent)))
        self._recent[key] = (traj, value)  # holds traj: its id is not reused while the entry lives
        return value

    def _width(self, context) -> float:
        return fsm_steps.gripper_width_m(context.get_abstract_state(self._fsm).get_value(), context.get_time(), self._settings)

    def _calc_desired(self, context, output):
        q, qd, _ = self._reference(context)
        output.SetFromVector(np.concatenate([q, qd]))

    def _calc_desired_acceleration(self, context, output):
        output.SetFromVector(self._reference(context)[2])

    def _calc_width(self, context, output):
        output.SetFromVector([self._width(context)])

    def _calc_reference(self, context, output):
        # Kept whole, like `_reference`'s answers: the vector is a function of the FSM, the trajectory and the time.
        fsm = context.get_abstract_state(self._fsm).get_value()
        traj = self._trajectory(context, fsm)
        key = (id(fsm), id(traj), context.get_time())
        hit = self._recent_vectors.get(key)
        if hit is not None and hit[0] is fsm and hit[1] is traj:
            output.SetFromVector(hit[2])
            return
        q, qd, qdd = self._reference(context)
        vector = np.concatenate([q, qd, qdd, [self._width(context)]])
        if len(self._recent_vectors) >= _RECENT_REFERENCES:
            self._recent_vectors.pop(next(iter(self._recent_vectors)))
        self._recent_vectors[key] = (fsm, traj, vector)  # holds both: their ids are not reused while it lives
        output.SetFromVector(vector)

    def _calc_fsm(self, context, output):
        output.set_value(context.get_abstract_state(self._fsm).get_value())

    def fsm(self, context) -> FsmState:
        return context.get_abstract_state(self._fsm).get_value()


class _Held:
    """A trajectory in the abstract state, never copied: it is immutable, and Drake clones the
    abstract state before every unrestricted update (a deep copy each step would cost)."""

    __slots__ = ("value",)

    def __init__(self, value):
        self.value = value

    def __deepcopy__(self, memo):
        return self

    def __copy__(self):
        return self


class _PortObservations:
    """The planner's input ports in one context, as the FSM's `Observations`."""

    __slots__ = ("_planner", "_context")

    def __init__(self, planner: MotionPlanner, context):
        self._planner, self._context = planner, context

    def prediction(self):
        return self._planner._prediction.Eval(self._context)

    def catch_plan(self):
        return self._planner._catch_plan.Eval(self._context)

    def arm_state(self):
        x = self._planner._iiwa_state.Eval(self._context)
        return np.array(x[:7]), np.array(x[7:])

    def state_at_t_c(self, q, qd):
        return self._planner.state_at_t_c(self._context, q, qd)

    def finger_state(self):
        x = self._planner._wsg_state.Eval(self._context)
        return float(x[0] + x[1]), float(x[2] + x[3])

    def ball_in_hand(self):
        return self._planner._ball_in_hand.Eval(self._context)
