"""Where a thrown ball landed, as a sensor over the target area reports it.

The robot never sees where its own throws land unless something measures
it. This is that something, stated: a camera looking down at the target
plane (or a pressure mat, or a person with a tape measure) that reports the
landing point on the plane with Gaussian noise of `noise_std_m` per
horizontal axis, `latency_s` after the ball crossed the plane. Its input is
the simulated ball's landing (the monitor's crossing of the target plane),
so what it reports is physics plus the stated noise; what decides from it
(planning/landing_correction.py) sees only what it reports.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow import seeds

# The allowed ranges (the sensor's own check and `catchthrow learn`'s flags).
NOISE_STD_RANGE_M = (0.0, 0.5)
LATENCY_RANGE_S = (0.0, 10.0)


@dataclass(frozen=True)
class LandingMeasurement:
    """One reported landing: the point on the target plane (world x, y) and
    the time it is reported at (the landing time plus the sensor's latency),
    both on the ball's own clock (s from its launch)."""

    point_xy_m: tuple[float, float]
    t_reported_s: float


@dataclass(frozen=True)
class LandingSensor:
    """A landing sensor over the target area.

    Args:
        noise_std_m: standard deviation of the reported point, per
            horizontal axis (a 1280-pixel camera 2 m above a 2 m wide target
            area: about 1.6 mm a pixel; a few pixels of blob centroid error).
        latency_s: from the landing to the report (a 30 Hz camera's frame,
            its processing and the message: about 0.1 s).
    """

    noise_std_m: float = 0.003
    latency_s: float = 0.1

    def __post_init__(self):
        (lo, hi), (lo_s, hi_s) = NOISE_STD_RANGE_M, LATENCY_RANGE_S
        if not lo <= self.noise_std_m <= hi:
            raise ValueError(f"noise_std_m {self.noise_std_m!r}: allowed {lo:g} to {hi:g} m")
        if not lo_s <= self.latency_s <= hi_s:
            raise ValueError(f"latency_s {self.latency_s!r}: allowed {lo_s:g} to {hi_s:g} s")

    def measure(self, landing_point_m, t_landing_s: float, *, scenario_seed: int, trial_seed: int) -> LandingMeasurement:
        """The report of a ball that landed at `landing_point_m` (world, on the
        target plane) at `t_landing_s`; its noise from the trial's own
        `landing_sensor` stream (catchthrow.seeds)."""
        noise = seeds.rng("landing_sensor", scenario_seed, trial_seed).normal(scale=self.noise_std_m, size=2)
        p = np.asarray(landing_point_m, float)[:2] + noise
        return LandingMeasurement(point_xy_m=(float(p[0]), float(p[1])), t_reported_s=float(t_landing_s + self.latency_s))
