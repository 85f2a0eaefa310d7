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

With `stream` (sim/stream.py: several balls in view) it also reads
`iiwa_state`, splits each frame into one detection per ball and keeps its
own ball's (perception/ball_association.py: not the ball in the hand, not
one it threw, not one on the floor); and once the FSM has caught its ball,
the frames go on into the track of the next ball, which `move_on` makes
the current one when the controller moves on.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.perception import BaseField, Fields, PointCloud
from pydrake.systems.framework import BasicVector, EventStatus, LeafSystem

from catchthrow import seeds
from catchthrow.config import Perception
from catchthrow.flight.gravity import GRAVITY_MPS2
from catchthrow.perception import ball_association as association
from catchthrow.perception import ball_estimation as perception
from catchthrow.perception import ball_track
from catchthrow.perception.ball_track import OUTLIER_DISTANCE_M, USABLE_HORIZON_S  # noqa: F401  (re-exported)
from catchthrow.planning.fsm import FsmState, Mode
from catchthrow.planning.prediction import BallPrediction
from catchthrow.robot import kinematics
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
    # A stream's tracker: the next ball's track (frames after this ball was caught), and the
    # balls this controller has thrown, as it planned them (perception/ball_association.py).
    next_track: TrackerState | None = None
    thrown: tuple = ()

    def __deepcopy__(self, memo):
        # Immutable by construction (frozen, replaced on change, arrays never
        # written): Drake clones abstract state before every unrestricted
        # update, and a real deep copy of the trajectories here cost ~30 % of
        # a trial's wall time (profiled).
        return self


class CameraBallTracker(LeafSystem):
    def __init__(
        self, *, perception_cfg: Perception, ball_radius_m: float, step_s: float, camera_position_m, seed,
        drag_per_m: float = 0.0, stream: bool = False, base_m=None, landing_z_m: float = 0.0,
        restitution: float = 1.0,
    ):
        """`stream`: several balls in view (the module docstring); then `base_m` (the robot base in
        the world), `landing_z_m` (where a thrown ball's centre lands) and `restitution` (the ball's)
        place the thrown balls."""
        super().__init__()
        self._stream = stream
        self._base_m = None if base_m is None else np.asarray(base_m, float)
        self._landing_z_m = float(landing_z_m)
        self._restitution = float(restitution)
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
        self._iiwa_state = self.DeclareVectorInputPort("iiwa_state", BasicVector(14)) if stream else None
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
            fsm = self._fsm.Eval(context)
            new = replace(new, next_frame=int(np.floor(t / self._frame_period_s + 1e-9)) + 1)
            if self._stream:
                new = self._stream_frame(context, new, fsm, t)
            elif fsm.mode in (Mode.IDLE, Mode.PRE_GRASP):
                new = self._process_frame(context, new, t)
        new = self._deliver(new, t)
        if new.next_track is not None:
            nxt = self._deliver(new.next_track, t)
            if nxt is not new.next_track:
                new = replace(new, next_track=nxt)
        if new is s:
            return EventStatus.DidNothing()  # the context keeps its state (and its cached outputs)
        state.get_mutable_abstract_state(self._state).set_value(new)
        return EventStatus.Succeeded()

    def _ball_points(self, context, s: TrackerState):
        """The frame's ball-coloured points with the depth noise, (3, n), and s with the frame counted."""
        cloud = self._cloud.Eval(context)
        xyz, rgb = cloud.xyzs(), cloud.rgbs()
        mask = perception.segment_ball(xyz, rgb)
        s = replace(s, frames_seen=s.frames_seen + 1)
        n = int(mask.sum())
        pts = None
        if n >= perception.MIN_BALL_POINTS:
            pts = xyz[:, mask].astype(float)
            sigma_d = self._cfg.depth_noise_std_m
            if sigma_d > 0:
                rng = seeds.rng("camera_noise", self._random_seed, self.trial_seed.get(context), s.frames_seen)
                rays = pts - self._eye[:, None]
                rays /= np.linalg.norm(rays, axis=0)
                pts = pts + rays * rng.normal(0.0, sigma_d, size=n)
        return pts, s

    def _fit(self, pts):
        """(the ball centre fitted to these points, or None; how many points it used)."""
        pts = perception.without_stray_points(pts, self._r)
        n = pts.shape[1]
        if n < perception.MIN_BALL_POINTS:
            return None, n
        return perception.fit_sphere_center(pts, self._eye, self._r), n  # None: the fit was refused

    def _process_frame(self, context, s: TrackerState, t: float) -> TrackerState:
        wall0 = time.perf_counter()
        pts, s = self._ball_points(context, s)
        centre, n = (None, 0) if pts is None else self._fit(pts)
        return self._measured(s, centre, n, t, wall0)

    def _measured(self, s: TrackerState, centre, n: int, t: float, wall0: float) -> TrackerState:
        sigma_d = self._cfg.depth_noise_std_m
        if centre is not None:
            sigma = max(MIN_MEASUREMENT_SIGMA_M, 2.0 * sigma_d / np.sqrt(n))
            s = replace(
                s,
                frames_detected=s.frames_detected + 1,
                t_first_detection_s=t if s.t_first_detection_s is None else s.t_first_detection_s,
                pending=s.pending + ((t, centre, sigma, t + self._cfg.processing_delay_s),),
            )
        return replace(s, frame_wall_s=s.frame_wall_s + (time.perf_counter() - wall0,))

    # --- a stream's frames ---------------------------------------------------
    def _stream_frame(self, context, s: TrackerState, fsm: FsmState, t: float) -> TrackerState:
        """One frame with several balls in view: into this ball's track until
        it is caught, then into the next ball's (`next_track`)."""
        s = self._note_thrown(s, fsm)
        x = self._iiwa_state.Eval(context)
        hand_m = kinematics.point_position(np.asarray(x[:7])) + self._base_m
        own = fsm.mode in (Mode.IDLE, Mode.PRE_GRASP)
        if not own and s.next_track is None:  # the first frame past this ball: it flies on as last predicted
            s = self._note_tracked(s)
        track = s if own else (s.next_track or TrackerState(next_frame=s.next_frame))
        wall0 = time.perf_counter()
        pts, track = self._ball_points(context, track)
        centre, n = None, 0
        if pts is not None:
            fits = [self._fit(cluster) for cluster in association.split_balls(pts, self._r)]
            kept = [
                (c, k) for c, k in fits
                if c is not None and not association.excluded(
                    c, t, hand_m=None if own else hand_m, thrown=s.thrown,
                    radius_m=self._r, gravity_mps2=GRAVITY_MPS2,
                )
            ]
            expected = association.expected_position_m(track.measurements + tuple(m[:3] for m in track.pending),
                                                       track.prediction, t)
            i = association.pick_detection([c for c, _ in kept], t, expected_m=expected, hand_m=hand_m)
            if i is not None:
                centre, n = kept[i]
        track = self._measured(track, centre, n, t, wall0)
        return track if own else replace(s, next_track=track)

    def _note_thrown(self, s: TrackerState, fsm: FsmState) -> TrackerState:
        """Add the ball the FSM has released to the thrown balls, as it planned the release."""
        throw = fsm.throw
        if throw is None or fsm.mode not in (Mode.RELEASE, Mode.POST_RELEASE):
            return s
        if any(abs(b.t_release_s - throw.t_release_s) < 1e-9 for b in s.thrown):
            return s
        p_r = kinematics.point_position(throw.q_r_rad, throw.p_G_ball_m) + self._base_m
        v_r = kinematics.point_velocity(throw.q_r_rad, throw.qd_r_radps, throw.p_G_ball_m)
        ball = association.ThrownBall.from_path(
            throw.t_release_s, p_r, v_r, self._landing_z_m, self._restitution, GRAVITY_MPS2
        )
        return replace(s, thrown=s.thrown[-3:] + (ball,))  # the last few: older ones lie where they landed

    def _note_tracked(self, s: TrackerState) -> TrackerState:
        """Add this track's ball, as last predicted, to the balls to ignore: if it
        was not caught it flies on past the hand (to the floor)."""
        p = s.prediction
        if p is None:
            return s
        ball = association.ThrownBall.from_path(p.t0_s, p.p0_m, p.v0_mps, self._r, self._restitution, GRAVITY_MPS2)
        return replace(s, thrown=s.thrown[-3:] + (ball,))

    def move_on(self, context) -> None:
        """The controller moves on to the next ball: its track (from the frames
        since this ball was caught) becomes the current one."""
        s: TrackerState = context.get_abstract_state(self._state).get_value()
        if s.next_track is None:  # left before its ball was caught: it flies on
            s = self._note_tracked(s)
        nxt = s.next_track or TrackerState()
        nxt = replace(nxt, next_frame=s.next_frame, thrown=s.thrown, next_track=None)
        context.get_mutable_abstract_state(self._state).set_value(nxt)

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
