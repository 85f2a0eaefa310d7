"""Ball tracker (motion-capture perception): a tracker's stream of the
ball's centre → ballistic prediction with covariance.

Every simulation step it checks the clock; at each frame time (every
1/`perception.mocap_rate_hz` s from the launch, t = 0) while the FSM is IDLE
or PRE_GRASP it measures the ball's centre (perception/mocap.py: the true
centre with the tracker's noise), which reaches the estimator
`mocap_latency_s` later; the estimate is published as the camera's is
(perception/ball_track.py). The hardware controller runs the same back end
on the station's LCM stream (hardware/).

Inputs: `ball_state` (the plant's free-body state of the ball, 13: what the
tracker's markers see), `fsm` (FsmState). Output: `prediction`
(BallPrediction with covariance, or None).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from catchthrow.config import Perception
from catchthrow.perception import ball_track, mocap
from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.systems.trial_seed import TrialSeedParameter


@dataclass(frozen=True)
class MocapTrackerState:
    next_frame: int = 0
    pending: tuple = ()  # ((t_exposure_s, p_m, sigma_m, t_arrival_s), ...)
    track: ball_track.Track = ball_track.Track()
    frames_seen: int = 0
    t_first_detection_s: float | None = None

    @property
    def prediction(self):
        return self.track.prediction

    @property
    def t_first_prediction_s(self):
        return self.track.t_first_prediction_s

    def __deepcopy__(self, memo):
        return self  # immutable: replaced on change, arrays never written


class MocapBallTracker(LeafSystem):
    def __init__(self, *, perception_cfg: Perception, step_s: float, seed, drag_per_m: float = 0.0):
        super().__init__()
        self._cfg = perception_cfg
        self._drag_per_m = drag_per_m
        self._frame_period_s = 1.0 / perception_cfg.mocap_rate_hz
        self._sigma_m = mocap.measurement_sigma_m(perception_cfg.mocap_noise_std_m)
        self._random_seed = int(seed[0])
        self.trial_seed = TrialSeedParameter(self, seed[1])
        self._ball_state = self.DeclareVectorInputPort("ball_state", BasicVector(13))
        self._fsm = self.DeclareAbstractInputPort("fsm", AbstractValue.Make(FsmState()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(MocapTrackerState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(step_s, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "prediction",
            lambda: AbstractValue.Make(None),
            self._calc_prediction,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )

    def _update(self, context, state):
        s: MocapTrackerState = context.get_abstract_state(self._state).get_value()
        t = context.get_time()
        new = s
        if t >= new.next_frame * self._frame_period_s - 1e-9:
            frame = new.next_frame
            new = replace(new, next_frame=int(np.floor(t / self._frame_period_s + 1e-9)) + 1)
            if self._fsm.Eval(context).mode in (Mode.IDLE, Mode.PRE_GRASP):
                x = self._ball_state.Eval(context)
                p = mocap.measured_centre_m(
                    x[4:7], self._cfg.mocap_noise_std_m, self._random_seed, self.trial_seed.get(context), frame
                )
                new = replace(
                    new,
                    frames_seen=new.frames_seen + 1,
                    t_first_detection_s=t if new.t_first_detection_s is None else new.t_first_detection_s,
                    pending=new.pending + ((t, p, self._sigma_m, t + self._cfg.mocap_latency_s),),
                )
        track, pending = ball_track.deliver_pending(
            new.track, new.pending, t, min_detections=self._cfg.min_detections,
            usable_position_std_m=self._cfg.usable_position_std_m, drag_per_m=self._drag_per_m,
        )
        if track is not new.track:
            new = replace(new, pending=pending, track=track)
        if new is s:
            return EventStatus.DidNothing()
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _calc_prediction(self, context, output):
        output.set_value(context.get_abstract_state(self._state).get_value().track.prediction)

    def tracker_state(self, context) -> MocapTrackerState:
        return context.get_abstract_state(self._state).get_value()
