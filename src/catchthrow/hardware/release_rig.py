"""How long the WSG 50 takes to let go of the held ball, measured in Drake.

The FSM starts the in-process release `RELEASE_LEAD_S` before t_r: its
fingers open on a fast ramp. A real WSG 50 opens at its own speed, towards
a target, so its fingers reach the ball later: the ball is squeezed (it
gives way under the grip) and the fingers must travel back past its
surface before it is free. The controller starts the WSG's opening this
long before t_r, measured here on the station's own parts: the dynamic
station with the arm locked and the palm horizontal, the ball held at p_GB
by the fingers closed on it (the finger PD with the dynamic fidelity's
gains), then the opening at the WSG's rate; the delay is the time from the
opening's start to the last contact between the ball and a finger.

For a real gripper, measure it on the hardware instead (docs/hardware.md).
"""

from __future__ import annotations

import functools

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem

from catchthrow.config import dump_scenario, scenario_from_yaml
from catchthrow.robot import kinematics
from catchthrow.sim.diagram import finger_gains
from catchthrow.systems.gripper_controller import GripperController
from catchthrow.systems.station import add_station, finger_positions_for_width
from catchthrow.systems.tactile_sensor import ball_contacts

# The arm's pose: the palm horizontal, the fingers pointing down-range, closing horizontally.
RIG_POSE_RAD = np.array([0.0, 0.5, 0.0, -1.2, 0.0, np.pi / 2 - 0.5 - 1.2, 0.0])
SETTLE_S = 0.15
MAX_DELAY_S = 0.1


class _Opening(LeafSystem):
    """`desired_width`: `closed_m` until `t_open_s`, then towards `open_m` at `rate_mps`."""

    def __init__(self, closed_m: float, open_m: float, t_open_s: float, rate_mps: float):
        super().__init__()
        self._c, self._o, self._t0, self._rate = closed_m, open_m, t_open_s, rate_mps
        self.DeclareVectorOutputPort("desired_width", BasicVector(1), self._calc)

    def _calc(self, context, output):
        travelled = self._rate * max(context.get_time() - self._t0, 0.0)
        output.SetAtIndex(0, min(self._o, self._c + travelled))


def release_delay_s(scenario, opening_rate_mps: float) -> float:
    """The time from the start of an opening at `opening_rate_mps` (width per second) to the
    held ball's last contact with a finger. Cached per scenario and rate."""
    return _release_delay_s(dump_scenario(scenario), float(opening_rate_mps))


@functools.lru_cache(maxsize=8)
def _release_delay_s(scenario_yaml: str, rate_mps: float) -> float:
    scenario = scenario_from_yaml(scenario_yaml)
    g = scenario.gripper
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    plant = station.plant
    gripper = builder.AddSystem(GripperController(force_limit_n=g.grip_force_n, **finger_gains(scenario)))
    opening = builder.AddSystem(_Opening(g.closed_width_m, g.open_width_m, SETTLE_S, rate_mps))
    builder.Connect(opening.get_output_port(), gripper.GetInputPort("desired_width"))
    builder.Connect(plant.get_state_output_port(station.wsg), gripper.GetInputPort("wsg_state"))
    builder.Connect(gripper.GetOutputPort("wsg_force"), plant.get_actuation_input_port(station.wsg))
    diagram = builder.Build()
    simulator = Simulator(diagram)
    ctx = plant.GetMyMutableContextFromRoot(simulator.get_mutable_context())
    plant.get_actuation_input_port(station.iiwa).FixValue(ctx, np.zeros(7))
    plant.SetPositions(ctx, station.iiwa, RIG_POSE_RAD)
    for index in plant.GetJointIndices(station.iiwa):
        joint = plant.get_joint(index)
        if joint.num_velocities() > 0:
            joint.Lock(ctx)
    plant.SetPositions(ctx, station.wsg, finger_positions_for_width(2 * scenario.ball.radius_m))
    X_WG = plant.EvalBodyPoseInWorld(ctx, station.gripper_body)
    plant.SetFreeBodyPose(ctx, station.ball_body, RigidTransform(X_WG.multiply(kinematics.P_GB_M)))
    plant.SetFreeBodySpatialVelocity(ctx, station.ball_body, SpatialVelocity(np.zeros(3), np.zeros(3)))
    fingers = {int(b) for b in plant.GetBodyIndices(station.wsg)} - {int(station.gripper_body.index())}
    dt = plant.time_step()
    simulator.AdvanceTo(SETTLE_S)
    last_contact = None
    t = SETTLE_S
    while t < SETTLE_S + MAX_DELAY_S:
        t += dt
        simulator.AdvanceTo(t)
        results = plant.get_contact_results_output_port().Eval(ctx)
        if any(int(other) in fingers for other, _ in ball_contacts(results, station.ball_body.index())):
            last_contact = t
        elif last_contact is not None:
            return last_contact - SETTLE_S
    raise RuntimeError("the rig's ball was never held, or never let go")
