"""The ball's motion-capture stream and the launch signal, published on LCM.

While a trial runs, frame k is exposed at t_launch + k / `mocap_rate_hz`
and measures the ball's centre (perception/mocap.py: the same noise draws
as the in-process mocap tracker's frame k); it is published
`mocap_latency_s` after its exposure, on BALL_MOCAP (lcmt_scope: `utime` the
exposure time in µs, `value` = [x, y, z] m in the world frame). A lab's
tracker relay publishes the same. Every 50 ms, and with each launch and end,
CATCHTHROW_LAUNCH says which trial runs: `utime` its launch time,
`value` = [trial seed, 1 while it runs / 0 once ended].

Input `ball_state` (13, the plant's free-body state of the ball). The
station starts and ends trials with `start` and `end` (between simulator
calls); frames are published from the simulator's publish events.
"""

from __future__ import annotations

import collections

import numpy as np
from drake import lcmt_scope
from pydrake.systems.framework import BasicVector, LeafSystem

from catchthrow.config import Perception
from catchthrow.hardware.bus import BALL_MOCAP, LAUNCH
from catchthrow.perception import mocap

ANNOUNCE_PERIOD_S = 0.05


class MocapStream(LeafSystem):
    def __init__(self, *, lcm, perception_cfg: Perception, random_seed: int, step_s: float):
        super().__init__()
        self._lcm = lcm
        self._cfg = perception_cfg
        self._random_seed = int(random_seed)
        self._period_s = 1.0 / perception_cfg.mocap_rate_hz
        self._ball_state = self.DeclareVectorInputPort("ball_state", BasicVector(13))
        # The trial in progress (set by the station between simulator calls).
        self._seed: int | None = None
        self._t_launch_s = 0.0
        self._running = False
        self._next_frame = 0
        self._pending: collections.deque = collections.deque()  # (t_arrival, t_exposure, p)
        self._next_announce_s = 0.0
        self.frames_published = 0
        self.DeclarePeriodicPublishEvent(step_s, 0.0, self._publish)

    def start(self, seed: int, t_launch_s: float) -> None:
        self._seed, self._t_launch_s, self._running = int(seed), float(t_launch_s), True
        self._next_frame, self._pending = 0, collections.deque()
        self._announce(t_launch_s)

    def end(self, t_s: float) -> None:
        self._running = False
        self._pending.clear()
        self._announce(t_s)

    def _announce(self, t_s: float) -> None:
        if self._seed is None:
            return
        msg = lcmt_scope()
        msg.utime = int(round(self._t_launch_s * 1e6))
        msg.size = 2
        msg.value = [float(self._seed), 1.0 if self._running else 0.0]
        self._lcm.Publish(LAUNCH, msg.encode(), t_s)
        self._next_announce_s = t_s + ANNOUNCE_PERIOD_S

    def _publish(self, context):
        t = context.get_time()
        if t >= self._next_announce_s - 1e-9:
            self._announce(t)
        if not self._running:
            return
        frame_t = self._t_launch_s + self._next_frame * self._period_s
        if t >= frame_t - 1e-9:
            x = self._ball_state.Eval(context)
            p = mocap.measured_centre_m(x[4:7], self._cfg.mocap_noise_std_m, self._random_seed, self._seed,
                                        self._next_frame)
            self._pending.append((t + self._cfg.mocap_latency_s, t, p))
            self._next_frame = int(np.floor((t - self._t_launch_s) / self._period_s + 1e-9)) + 1
        while self._pending and self._pending[0][0] <= t + 1e-9:
            _, t_exposure, p = self._pending.popleft()
            msg = lcmt_scope()
            msg.utime = int(round(t_exposure * 1e6))
            msg.size = 3
            msg.value = [float(v) for v in p]
            self._lcm.Publish(BALL_MOCAP, msg.encode(), t)
            self.frames_published += 1
