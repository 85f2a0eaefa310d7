"""Where the simulation monitor's trace columns sit in the station plant's
whole state [q; v]: the monitor reads that state once a step
(`MultibodyPlant.GetPositionsAndVelocities`) and slices the columns out at
the trial's end."""

from __future__ import annotations

import numpy as np


class StateColumns:
    """Where the trace's columns sit in the station plant's state [q; v]."""

    def __init__(self, station):
        plant = station.plant
        q_all, v_all = np.arange(plant.num_positions()), np.arange(plant.num_velocities())
        nq = plant.num_positions()
        self.iiwa_q = plant.GetPositionsFromArray(station.iiwa, q_all).astype(int)
        self.iiwa_v = nq + plant.GetVelocitiesFromArray(station.iiwa, v_all).astype(int)
        self.wsg_q = plant.GetPositionsFromArray(station.wsg, q_all).astype(int)
        ball = station.ball_body
        # A free body's q is [quaternion; p_WB] and its v [ω_WB; v_WB], both in the world.
        self.ball_p = ball.floating_positions_start() + 4 + np.arange(3)
        self.ball_v = nq + ball.floating_velocities_start_in_v() + 3 + np.arange(3)
        self._scratch = None

    def scratch_context(self, plant):
        """A context of the plant's own, to evaluate a recorded state in."""
        if self._scratch is None:
            self._scratch = plant.CreateDefaultContext()
        return self._scratch
