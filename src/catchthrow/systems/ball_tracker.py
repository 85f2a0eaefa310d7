"""Ball tracker (camera perception): point cloud → ball centre → ballistic
prediction with covariance, with the latency of a real pipeline.

Every 1 ms step it checks the clock; at each frame time (every 1/frame_rate
s, from t = 0) while the FSM is IDLE or PRE_GRASP it reads the coloured
point cloud (which makes the camera render that frame), segments the ball,
adds the scenario's depth noise along each point's ray, and fits the centre
(perception/ball_estimation.py). The measurement is stamped with the frame's exposure time
and reaches the estimator `processing_delay_s` later. The prediction
(least-squares ballistic state, gravity known) is published once
`min_detections` measurements have arrived and its predicted position 0.3 s
ahead is within `usable_position_std_m`; after that it is updated with every
measurement (perception/ball_track.py, every tracker's back end). The grasp selector and planner see only what is published.

Inputs: `point_cloud` (PointCloud, world frame, XYZ + RGB), `fsm` (FsmState).
Output: `prediction` (BallPrediction with covariance, or None).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import EventStatus, LeafSystem

from catchthrow import seeds
from catchthrow.config import Perception
from catchthrow.perception import ball_estimation as perception
from catchthrow.perception import ball_track
from catchthrow.perception.ball_track import OUTLIER_DISTANCE_M, USABLE_HORIZON_S  # noqa: F401  (re-exported)
from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.planning.prediction import BallPrediction
from catchthrow.systems.trial_seed import TrialSeedParameter

# Floor on one measurement's σ (sphere-fit bias, tessellation).
MIN_MEASUREMENT_SIGMA_M = 1e-3


@dataclass(frozen=True)
class TrackerState:
    next_frame: int = 0
    pending: tuple = ()  # ((t_exposure_s, p_m, sigma_m, t_arrival_s), ...)
    measurements: tuple = ()  # ((t_exposure_s, p_m, sigma_m), ...) delivered to the estimator
    prediction: BallPrediction | None = None
    frames_seen: int = 0
    frames_detected: int = 0
    outliers: int = 0
    t_first_detection_s: float | None = None
    t_first_prediction_s: float | None = None
    frame_wall_s: tuple = ()

    def __deepcopy__(self, memo):
        # Immutable by construction (frozen, replaced on change, arrays never
        # written): Drake clones abstract state before every unrestricted
        # update, and a real deep copy of the trajectories here cost ~30 % of
        # a trial's wall time (profiled).
        return self


class CameraBallTracker(LeafSystem):
    def __init__(
        self, *, perception_cfg: Perception, ball_radius_m: float, step_s: float, camera_position_m, seed,
        drag_per_m: float = 0.0,
    ):
        super().__init__()
        self._drag_per_m = drag_per_m  # > 0: the estimate is fitted and flown with drag (perception.model_drag)
        self._cfg = perception_cfg
        self._r = ball_radius_m
        self._eye = np.asarray(camera_position_m, float)
        self._random_seed = int(seed[0])
        self.trial_seed = TrialSeedParameter(self, seed[1])
        self._frame_period_s = 1.0 / perception_cfg.frame_rate_hz
        self._cloud = self.DeclareAbstractInputPort(
            "point_cloud", AbstractValue.Make(PointCloud(0, Fields(BaseField.kXYZs | BaseField.kRGBs)))
        )
        self._fsm = self.DeclareAbstractInputPort("fsm", AbstractValue.Make(FsmState()))
        self._state = self.DeclareAbstractState(AbstractValue.Make(TrackerState()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(step_s, 0.0, self._update)
        self.DeclareAbstractOutputPort(
            "prediction",
            lambda: AbstractValue.Make(None),
            self._calc_prediction,
            prerequisites_of_calc={self.abstract_state_ticket(self._state)},
        )

    # --- update -------------------------------------------------------------
    def _update(self, context, state):
        s: TrackerState = context.get_abstract_state(self._state).get_value()
        t = context.get_time()
        new = s
        frame_time = new.next_frame * self._frame_period_s
        if t >= frame_time - 1e-9:
            mode = self._fsm.Eval(context).mode
            new = replace(new, next_frame=int(np.floor(t / self._frame_period_s + 1e-9)) + 1)
            if mode in (Mode.IDLE, Mode.PRE_GRASP):
                new = self._process_frame(context, new, t)
        new = self._deliver(new, t)
        if new is s:
            return EventStatus.DidNothing()  # the context keeps its state (and its cached outputs)
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _process_frame(self, context, s: TrackerState, t: float) -> TrackerState:
        wall0 = time.perf_counter()
        cloud = self._cloud.Eval(context)
        xyz, rgb = cloud.xyzs(), cloud.rgbs()
        mask = perception.segment_ball(xyz, rgb)
        s = replace(s, frames_seen=s.frames_seen + 1)
        n = int(mask.sum())
        centre = None
        if n >= perception.MIN_BALL_POINTS:
            pts = xyz[:, mask].astype(float)
            sigma_d = self._cfg.depth_noise_std_m
            if sigma_d > 0:
                rng = seeds.rng("camera_noise", self._random_seed, self.trial_seed.get(context), s.frames_seen)
                rays = pts - self._eye[:, None]
                rays /= np.linalg.norm(rays, axis=0)
                pts = pts + rays * rng.normal(0.0, sigma_d, size=n)
            pts = perception.without_stray_points(pts, self._r)
            n = pts.shape[1]
            if n >= perception.MIN_BALL_POINTS:
                centre = perception.fit_sphere_center(pts, self._eye, self._r)  # None: the fit was refused
        if centre is not None:
            sigma = max(MIN_MEASUREMENT_SIGMA_M, 2.0 * sigma_d / np.sqrt(n))
            s = replace(
                s,
                frames_detected=s.frames_detected + 1,
                t_first_detection_s=t if s.t_first_detection_s is None else s.t_first_detection_s,
                pending=s.pending + ((t, centre, sigma, t + self._cfg.processing_delay_s),),
            )
        return replace(s, frame_wall_s=s.frame_wall_s + (time.perf_counter() - wall0,))

    def _deliver(self, s: TrackerState, t: float) -> TrackerState:
        before = ball_track.Track(s.measurements, s.prediction, s.outliers, s.t_first_prediction_s)
        track, pending = ball_track.deliver_pending(
            before, s.pending, t, min_detections=self._cfg.min_detections,
            usable_position_std_m=self._cfg.usable_position_std_m, drag_per_m=self._drag_per_m,
        )
        if track is before:
            return s
        return replace(
            s,
            pending=pending,
            measurements=track.measurements,
            outliers=track.outliers,
            prediction=track.prediction,
            t_first_prediction_s=track.t_first_prediction_s,
        )

    # --- outputs ------------------------------------------------------------
    def _calc_prediction(self, context, output):
        output.set_value(context.get_abstract_state(self._state).get_value().prediction)

    def tracker_state(self, context) -> TrackerState:
        return context.get_abstract_state(self._state).get_value()
