"""Several balls in one camera frame, pure: which detection is the ball the
controller is tracking.

In a stream (sim/stream.py) the camera sees more than one ball: the one in
the hand, the one just thrown, balls lying where they landed, and the next
one coming. The tracker splits the frame's ball-coloured points into one
cluster per ball (`split_balls`), fits each, and keeps the detection of
its own ball (`pick_detection`). It decides from what the controller
knows, never from the simulator: where its hand is (the measured arm
state), where it threw its recent balls (each release's planned state,
eq. 10, flown by eq. 11, and where it bounces and rolls low after landing),
where the balls it tracked and did not catch fly on (their last
prediction, to the floor), and that a ball on the floor is out of play.
Of what is left, the detection closest to where its own track says its
ball is (predicted, or extrapolated from its last two measurements); a
track that has nothing yet takes the detection farthest from the hand, if
it is at least NEW_BALL_MIN_DISTANCE_M away: a new ball comes from far
away, and a ball near the arm is one the arm has met.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from catchthrow.flight import ballistics

# A detection this close to the grasp point is the ball in the hand.
HAND_EXCLUSION_M = 0.12
# ... this close to where a thrown ball should be, that ball.
THROWN_EXCLUSION_M = 0.20
# After its predicted landing a thrown ball bounces and rolls on, low: it is any detection within
# this of its landing point, plus its horizontal landing speed times the time since, and no higher
# than its rebound could take it (restitution e: (e v_z)² / 2g) plus this margin.
LANDED_EXCLUSION_M = 0.50
REBOUND_MARGIN_M = 0.10
# A ball whose centre is lower than this many radii above the floor is on the floor.
ON_FLOOR_RADII = 3.0
# A detection farther than this from the track's expected position is another ball.
ASSOCIATION_GATE_M = 0.30
# A new track starts only on a detection at least this far from the hand: a new ball comes from
# the launcher, far away; a ball near the arm is one the arm has met (deflected, dropped).
NEW_BALL_MIN_DISTANCE_M = 0.8
# Ball-coloured points farther than this many radii from a cluster's seed belong to another ball.
CLUSTER_RADII = 3.0


@dataclass(frozen=True)
class ThrownBall:
    """A ball the controller released: its planned release (time, position,
    velocity) and where it should land, all from its own plan."""

    t_release_s: float
    p_release_m: np.ndarray
    v_release_mps: np.ndarray
    t_landing_s: float
    p_landing_m: np.ndarray
    v_landing_mps: np.ndarray
    restitution: float

    @classmethod
    def from_path(cls, t0_s, p0_m, v0_mps, landing_z_m: float, restitution: float, gravity_mps2) -> ThrownBall:
        """A ball on a ballistic path from (t0, p0, v0), landing on the plane z = landing_z_m."""
        p0, v0 = np.asarray(p0_m, float), np.asarray(v0_mps, float)
        p_land, tof = ballistics.landing(p0, v0, landing_z_m, gravity_mps2)
        return cls(float(t0_s), p0, v0, float(t0_s) + tof, p_land, ballistics.velocity_at(v0, tof, gravity_mps2),
                   float(restitution))

    def position_m(self, t_s: float, gravity_mps2: np.ndarray) -> np.ndarray:
        dt = t_s - self.t_release_s
        return self.p_release_m + self.v_release_mps * dt + 0.5 * gravity_mps2 * dt * dt


def split_balls(points_m: np.ndarray, radius_m: float) -> list[np.ndarray]:
    """The ball-coloured points ((3, N)) as one (3, n) array per ball:
    greedily, each cluster all points within CLUSTER_RADII·r of its first
    remaining point's cluster median (balls in play are many radii apart)."""
    p = np.asarray(points_m, float)
    clusters = []
    remaining = np.ones(p.shape[1], dtype=bool)
    while remaining.any():
        seed = p[:, np.flatnonzero(remaining)[0]]
        near = remaining & (np.linalg.norm(p - seed[:, None], axis=0) <= CLUSTER_RADII * radius_m)
        centre = np.median(p[:, near], axis=1)
        near = remaining & (np.linalg.norm(p - centre[:, None], axis=0) <= CLUSTER_RADII * radius_m)
        if not near.any():  # cannot happen (the seed is near its own median); kept to end the loop
            near = np.zeros_like(remaining)
            near[np.flatnonzero(remaining)[0]] = True
        clusters.append(p[:, near])
        remaining &= ~near
    return clusters


def excluded(centre_m, t_s: float, *, hand_m, thrown: tuple[ThrownBall, ...], radius_m: float, gravity_mps2) -> bool:
    """Whether a detection is explained by a ball the controller already knows of."""
    c = np.asarray(centre_m, float)
    if c[2] < ON_FLOOR_RADII * radius_m:
        return True
    if hand_m is not None and np.linalg.norm(c - np.asarray(hand_m)) < HAND_EXCLUSION_M:
        return True
    for ball in thrown:
        if t_s < ball.t_release_s:
            continue
        if t_s <= ball.t_landing_s:
            if np.linalg.norm(c - ball.position_m(t_s, gravity_mps2)) < THROWN_EXCLUSION_M:
                return True
        else:
            v = ball.v_landing_mps
            reach_m = LANDED_EXCLUSION_M + float(np.linalg.norm(v[:2])) * (t_s - ball.t_landing_s)
            rebound_m = (ball.restitution * v[2]) ** 2 / (2.0 * abs(gravity_mps2[2]))
            top_m = ball.p_landing_m[2] + rebound_m + REBOUND_MARGIN_M
            if c[2] <= top_m and np.linalg.norm(c[:2] - ball.p_landing_m[:2]) < reach_m:
                return True
    return False


def pick_detection(centres, t_s: float, *, expected_m, hand_m) -> int | None:
    """The index of the detection that is the track's ball (`centres`: the
    ones not excluded), or None. `expected_m`: where the track's ball should
    be now (None: the track has nothing yet)."""
    if not centres:
        return None
    c = np.asarray(centres, float)
    if expected_m is not None:
        d = np.linalg.norm(c - np.asarray(expected_m, float), axis=1)
        i = int(np.argmin(d))
        return i if d[i] <= ASSOCIATION_GATE_M else None
    if hand_m is None:
        return 0
    d = np.linalg.norm(c - np.asarray(hand_m, float), axis=1)
    i = int(np.argmax(d))
    return i if d[i] >= NEW_BALL_MIN_DISTANCE_M else None


def expected_position_m(measurements, prediction, t_s: float):
    """Where a track's ball should be at t: its prediction; else its last
    measurement carried on at the speed of its last two; else None."""
    if prediction is not None:
        return prediction.position(t_s)
    if not measurements:
        return None
    t1, p1 = measurements[-1][0], np.asarray(measurements[-1][1], float)
    if len(measurements) < 2:
        return p1
    t0, p0 = measurements[-2][0], np.asarray(measurements[-2][1], float)
    return p1 + (p1 - p0) / max(t1 - t0, 1e-6) * (t_s - t1)
