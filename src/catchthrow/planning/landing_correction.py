"""A throw that learns from where its balls land: a residual on the landing model.

The throw is planned with eq. (11), gravity alone. A real ball also feels
drag and spin, so it lands off where the plan put it, by an amount that
changes little from one throw to the next (drag: about 21 mm short on the
default target). The residual r = (measured landing) − (where the throw was
aimed), in the throw's own frame (along the line from the robot base to
the aim point, and across it), is estimated from the landing sensor's
reports, and the next throw is aimed at the target less the estimate: what
lands at aim + r then lands on the target.

The estimate is the running mean of the residuals reported so far, with a
floor on its gain (`gain_floor`) so that it still follows a slow change.
With the model already right the residuals are noise of standard deviation
σ (the throw's own scatter and the sensor's), and the estimate's own
scatter is then σ √(g / (2 − g)) for gain g: 0.23 σ at the default 0.1, so
the correction can add at most a few per cent to the landing error it does
not remove. A residual larger than `gate_m` is not the landing model's (a
ball knocked by the hand, a drop): it is counted, not learned from.

Pure: what it reads is what `perception.landing_sensor` reports (tested:
tests/test_landing_learning.py).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from catchthrow.config.targets import throw_frame

# The allowed range of `gain_floor` (the correction's own check and `catchthrow learn`'s flag).
GAIN_FLOOR_RANGE = (0.0, 1.0)


@dataclass(frozen=True)
class Observation:
    """One reported landing of a ball aimed at `aim_m`."""

    t_reported_s: float  # on the stream's clock
    aim_m: tuple[float, float, float]
    measured_xy_m: tuple[float, float]


@dataclass
class LandingCorrection:
    """The residual estimate and the aim it gives.

    Args:
        base_m: the robot base (world), for the throw's frame.
        gain_floor: the least gain of the running mean (0: the plain mean).
        gate_m: a larger residual is not learned from.
    """

    base_m: tuple[float, float, float]
    gain_floor: float = 0.1
    gate_m: float = 0.1
    estimate_m: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (along, across)
    learned: int = 0
    gated: int = 0
    _pending: list[Observation] = field(default_factory=list)

    def __post_init__(self):
        lo, hi = GAIN_FLOOR_RANGE
        if not lo <= self.gain_floor <= hi:
            raise ValueError(f"gain_floor {self.gain_floor!r}: allowed {lo:g} to {hi:g}")
        if not self.gate_m > 0.0:
            raise ValueError(f"gate_m {self.gate_m!r}: allowed above 0 m")

    def observe(self, observation: Observation) -> None:
        """A landing report; learned from once the stream's clock reaches its report time (`aim_for`)."""
        self._pending.append(observation)

    def _learn(self, obs: Observation) -> None:
        frame = throw_frame(self.base_m, obs.aim_m)
        residual = frame @ (np.asarray(obs.measured_xy_m, float) - np.asarray(obs.aim_m, float)[:2])
        if float(np.hypot(*residual)) > self.gate_m:
            self.gated += 1
            return
        self.learned += 1
        gain = max(1.0 / self.learned, self.gain_floor)
        self.estimate_m = self.estimate_m + gain * (residual - self.estimate_m)

    def aim_for(self, target_m, t_now_s: float) -> np.ndarray:
        """Where to aim a throw planned at `t_now_s` (stream clock) so that it
        lands on `target_m`: the reports that have arrived by then learned
        from first, in the order they arrived."""
        ready = sorted((o for o in self._pending if o.t_reported_s <= t_now_s), key=lambda o: o.t_reported_s)
        self._pending = [o for o in self._pending if o.t_reported_s > t_now_s]
        for obs in ready:
            self._learn(obs)
        target = np.asarray(target_m, float)
        offset_xy = throw_frame(self.base_m, target).T @ self.estimate_m
        return target - np.array([offset_xy[0], offset_xy[1], 0.0])
