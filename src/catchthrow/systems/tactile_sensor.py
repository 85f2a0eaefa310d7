"""Finger-pad tactile sensor (`dynamic` fidelity): where the hand holds the ball.

A tactile pad on each finger reports where on the pad it is pressed, as the
WSG 50's tactile fingers (Weiss Robotics DSA 9205) do. The held ball touches
each pad at its own centre's projection onto the pad, so the midpoint of the
two pressed points is the ball's centre: along the closing axis x it is the
middle of the pads (the finger encoders say the same), along the finger (y)
and across it (z) it is where the pads are pressed. The planner uses it to
correct the release for where the ball really is (planning/release_trim.py).

Each pad's reading is its contact point (force-weighted over the point
contacts on it) with Gaussian noise of `gripper.tactile_noise_std_m` per
axis, drawn from the scenario seed, the trial seed and the step index. It is
expressed in the gripper frame G from the measured arm state (forward
kinematics): the sensor has no input from the plant's ball or body poses,
only the contact results (what the pads feel) and the joint encoders.

Inputs: `contact_results` (the plant's ContactResults), `iiwa_state` (14).
Output: `ball_in_hand` (np.ndarray (3,), the ball centre in G [m]), or None
unless both pads are pressed by the ball.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.plant import ContactResults
from pydrake.systems.framework import BasicVector, LeafSystem

from catchthrow import seeds
from catchthrow.robot import kinematics
from catchthrow.systems.trial_seed import TrialSeedParameter


def ball_contacts(results: ContactResults, ball_body_index):
    """(the other body's index, PointPairContactInfo) of each point contact the ball is in now."""
    ball = int(ball_body_index)
    for i in range(results.num_point_pair_contacts()):
        info = results.point_pair_contact_info(i)
        a, b = int(info.bodyA_index()), int(info.bodyB_index())
        if a == ball:
            yield b, info
        elif b == ball:
            yield a, info


class FingerTactileSensor(LeafSystem):
    def __init__(self, *, ball_body_index, finger_body_indices, base_m, noise_std_m: float, step_s: float, seed):
        """`ball_body_index`: the ball's body, or a stream's balls' bodies (the pads sense whichever
        ball they both press: they cannot tell one ball from another)."""
        super().__init__()
        indices = ball_body_index if isinstance(ball_body_index, (tuple, list)) else (ball_body_index,)
        self._balls = tuple(int(i) for i in indices)
        self._fingers = tuple(int(i) for i in finger_body_indices)
        self._base_m = np.asarray(base_m, float)
        self._noise_std_m = float(noise_std_m)
        self._step_s = float(step_s)
        self._random_seed = int(seed[0])
        self.trial_seed = TrialSeedParameter(self, seed[1])
        self._contacts = self.DeclareAbstractInputPort("contact_results", AbstractValue.Make(ContactResults()))
        self._iiwa_state = self.DeclareVectorInputPort("iiwa_state", BasicVector(14))
        self.DeclareAbstractOutputPort("ball_in_hand", lambda: AbstractValue.Make(None), self._calc)

    def pressed_points_W(self, results: ContactResults) -> list[np.ndarray | None]:
        """Each finger pad's force-weighted contact point with the ball (world frame), or None.
        With several balls: those of the first ball both pads press (else of the first ball)."""
        first = None
        for ball in self._balls:
            sums = {f: [np.zeros(3), 0.0] for f in self._fingers}
            for finger, info in ball_contacts(results, ball):
                if finger not in sums:
                    continue
                f = float(np.linalg.norm(info.contact_force()))
                sums[finger][0] += f * np.asarray(info.contact_point())
                sums[finger][1] += f
            points = [s / w if w > 0 else None for s, w in sums.values()]
            if all(p is not None for p in points):
                return points
            first = points if first is None else first
        return first

    def _calc(self, context, output):
        points = self.pressed_points_W(self._contacts.Eval(context))
        if any(p is None for p in points):
            output.set_value(None)
            return
        q = np.asarray(self._iiwa_state.Eval(context)[:7])
        X_0G = kinematics.gripper_pose(q)
        R, p_WG = X_0G[:3, :3], X_0G[:3, 3] + self._base_m
        pads_G = [R.T @ (p - p_WG) for p in points]
        if self._noise_std_m > 0:
            step = int(round(context.get_time() / self._step_s))
            rng = seeds.rng("tactile_noise", self._random_seed, self.trial_seed.get(context), step)
            pads_G = [p + rng.normal(0.0, self._noise_std_m, 3) for p in pads_G]
        output.set_value(0.5 * (pads_G[0] + pads_G[1]))
