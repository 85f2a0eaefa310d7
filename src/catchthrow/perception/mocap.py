"""Motion capture of the ball, pure: what one frame measures.

A frame k of a trial is exposed at k / `perception.mocap_rate_hz` after the
launch and measures the ball's centre with Gaussian noise of
`perception.mocap_noise_std_m` on each axis, drawn from the scenario seed,
the trial seed and k: the in-process tracker (systems/mocap_tracker.py) and
the hardware station's motion-capture stream (hardware/station.py) draw the
same numbers for the same frame. The measurement reaches the estimator
`perception.mocap_latency_s` after the exposure.
"""

from __future__ import annotations

import numpy as np

from catchthrow import seeds

# Floor on one measurement's σ: the fit weights by 1/σ², and a noise-free
# stream (σ = 0) is still fitted.
MIN_SIGMA_M = 1e-4


def measured_centre_m(true_centre_m, noise_std_m: float, random_seed: int, trial_seed: int, frame: int) -> np.ndarray:
    """The ball centre frame `frame` of trial `trial_seed` reports."""
    p = np.asarray(true_centre_m, float)
    if noise_std_m <= 0:
        return p.copy()
    return p + seeds.rng("mocap_noise", random_seed, trial_seed, frame).normal(0.0, noise_std_m, 3)


def measurement_sigma_m(noise_std_m: float) -> float:
    return max(MIN_SIGMA_M, float(noise_std_m))
