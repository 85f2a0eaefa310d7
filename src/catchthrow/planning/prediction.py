"""What perception hands the planners: a ballistic ball path (eq. 11 from an
estimated state). Shared by the predictors (systems), the grasp selector and
the offline design, so none of them imports another's module for it."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.planning import ballistics


@dataclass(frozen=True)
class BallPrediction:
    """A ballistic ball path: state (p0, v0) at time t0 (world frame)."""

    t0_s: float
    p0_m: np.ndarray
    v0_mps: np.ndarray
    covariance: np.ndarray | None = None  # 6×6 over (p0, v0); None: exact (ground truth)

    def position(self, t_s):
        return ballistics.position_at(self.p0_m, self.v0_mps, np.asarray(t_s) - self.t0_s)

    def velocity(self, t_s):
        return ballistics.velocity_at(self.v0_mps, np.asarray(t_s) - self.t0_s)
