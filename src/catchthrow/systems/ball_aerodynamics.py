"""The air on the flying ball: drag and the Magnus force (`flight.drag`,
`flight.magnus`) applied to the plant's ball body as an external force
(the kinematic fidelity's continuous plant: at every integrator stage; the
dynamic fidelity's discrete plant: once per plant step), from the ball's own
simulated velocity and spin
(the model and its numbers: catchthrow/flight/aerodynamics.py).

Input `ball_state` (the free body's [quat wxyz, p, ω, v], 13, world frame);
output `spatial_forces` (a list with one ExternallyAppliedSpatialForce at the
ball's centre), for the plant's `applied_spatial_force` input. Added to the
diagram only when the scenario's flight has drag or Magnus on. A stream's
plant holds several balls: one input each (`ball_state`, `ball_state_1`, …)
and one force each.
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.multibody.math import SpatialForce
from pydrake.multibody.plant import ExternallyAppliedSpatialForce
from pydrake.systems.framework import BasicVector, LeafSystem

from catchthrow.flight.aerodynamics import BallAerodynamics, aerodynamic_force_n


class BallAerodynamicForce(LeafSystem):
    def __init__(self, *, model: BallAerodynamics, ball_body_index):
        """`ball_body_index`: the ball's body, or a stream's balls' bodies (one input port each)."""
        super().__init__()
        self._model = model
        indices = ball_body_index if isinstance(ball_body_index, (tuple, list)) else (ball_body_index,)
        self._ball_body_indices = tuple(indices)
        self._ball_states = [
            self.DeclareVectorInputPort("ball_state" if i == 0 else f"ball_state_{i}", BasicVector(13))
            for i in range(len(indices))
        ]
        self.DeclareAbstractOutputPort(
            "spatial_forces",
            lambda: AbstractValue.Make([ExternallyAppliedSpatialForce()]),
            self._calc,
        )

    def force_n(self, context, i: int = 0) -> np.ndarray:
        x = self._ball_states[i].Eval(context)
        return aerodynamic_force_n(self._model, x[10:13], x[7:10])

    def _calc(self, context, output):
        forces = []
        for i, body_index in enumerate(self._ball_body_indices):
            applied = ExternallyAppliedSpatialForce()
            applied.body_index = body_index
            applied.p_BoBq_B = np.zeros(3)  # at the centre: the ball is a sphere, the force acts through it
            applied.F_Bq_W = SpatialForce(np.zeros(3), self.force_n(context, i))
            forces.append(applied)
        output.set_value(forces)
