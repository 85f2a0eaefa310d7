"""The ball's track, pure: measured ball centres in, the published prediction out.

Every tracker has the same back end: a measurement (the exposure time, the
ball centre, its σ) reaches the estimator some time after the exposure; an
arrived measurement far from the current prediction is an outlier; the
least-squares ballistic fit of all kept measurements is published once
`min_detections` of them have arrived and its position `USABLE_HORIZON_S`
ahead is within `usable_position_std_m`, and is updated with every
measurement after that. The camera tracker (systems/ball_tracker.py), the
motion-capture tracker (systems/mocap_tracker.py) and the hardware
controller (hardware/controller.py) all deliver through `deliver`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from catchthrow.perception.ball_estimation import BallisticEstimator
from catchthrow.planning.prediction import BallPrediction

# A prediction must be this certain this far ahead before the arm acts on it.
USABLE_HORIZON_S = 0.3
# A detection this far from the current prediction is an outlier.
OUTLIER_DISTANCE_M = 0.15


@dataclass(frozen=True)
class Track:
    """What the estimator holds: the kept measurements ((t_exposure_s, p_m,
    sigma_m), ...), the published prediction (None before it is usable), how
    many arrived measurements were outliers, and when the first prediction
    was published."""

    measurements: tuple = ()
    prediction: BallPrediction | None = None
    outliers: int = 0
    t_first_prediction_s: float | None = None

    def __deepcopy__(self, memo):
        return self  # immutable: replaced on change, arrays never written


def deliver_pending(track: Track, pending: tuple, t_s: float, **settings) -> tuple[Track, tuple]:
    """(`track` after the measurements of `pending` ((t_exposure_s, p_m,
    sigma_m, t_arrival_s), ...) that have arrived by `t_s`, those still on
    their way): the trackers' measurements in transit. `settings`: `deliver`'s."""
    arrived = [m[:3] for m in pending if m[3] <= t_s + 1e-9]
    if not arrived:
        return track, pending
    return deliver(track, arrived, t_s, **settings), tuple(m for m in pending if m[3] > t_s + 1e-9)


def deliver(
    track: Track, arrived, t_s: float, *, min_detections: int, usable_position_std_m: float, drag_per_m: float = 0.0
) -> Track:
    """`track` after the measurements `arrived` ((t_exposure_s, p_m, sigma_m),
    ..., in arrival order) reach the estimator at `t_s`."""
    if not arrived:
        return track
    measurements, outliers = list(track.measurements), track.outliers
    for t_exp, p, sigma in arrived:
        if track.prediction is not None and np.linalg.norm(track.prediction.position(t_exp) - p) > OUTLIER_DISTANCE_M:
            outliers += 1
            continue
        measurements.append((t_exp, p, sigma))
    track = replace(track, measurements=tuple(measurements), outliers=outliers)
    estimate = BallisticEstimator(list(measurements), drag_per_m=drag_per_m).estimate()
    if estimate is None:
        return track
    t_ref, p0, v0, cov = estimate
    usable = len(measurements) >= min_detections and (
        BallisticEstimator.position_std_at(cov, USABLE_HORIZON_S) <= usable_position_std_m
    )
    if track.prediction is None and not usable:
        return track
    return replace(
        track,
        prediction=BallPrediction(t0_s=t_ref, p0_m=p0, v0_mps=v0, covariance=cov, drag_per_m=drag_per_m),
        t_first_prediction_s=t_s if track.t_first_prediction_s is None else track.t_first_prediction_s,
    )
