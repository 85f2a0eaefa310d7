"""The station: MultibodyPlant + SceneGraph with the iiwa 14, WSG 50, ball,
floor, optional pedestal and a target marker, from our offline models.

The ball is generated from the scenario's `ball` section (radius, mass,
inertia, contact dissipation from the restitution:
`catchthrow.robot.models.ball`), and the plant's gravity is the package's
`catchthrow.flight.gravity.GRAVITY_MPS2`, the one the planners fly the ball with.

`add_station(builder, scenario)` adds plant and scene graph to a builder and
returns a `Station` with the handles the rest of the diagram needs.

- `kinematic` fidelity: a continuous plant; the ball's contact with the robot
  is filtered out (the ball rides kinematically, paper §4A); the floor keeps
  its contact.
- `dynamic` fidelity: a discrete plant (`simulation.plant_time_step_s`,
  point contact, Drake's "similar" approximation solved by SAP) in which the
  ball touches the fingers, the housing (the palm) and the floor; the ball's
  dissipation is calibrated to the step so that its simulated rebound has
  the scenario's restitution where the step allows it
  (`catchthrow.robot.ball_contact`).
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    AddContactMaterial,
    Box,
    CollisionFilterDeclaration,
    Cylinder,
    GeometrySet,
    ProximityProperties,
    SceneGraph,
)
from pydrake.math import RigidTransform
from pydrake.multibody.math import SpatialVelocity
from pydrake.multibody.plant import (
    AddMultibodyPlant,
    AddMultibodyPlantSceneGraph,
    CoulombFriction,
    MultibodyPlant,
    MultibodyPlantConfig,
)
from pydrake.multibody.tree import ModelInstanceIndex

from catchthrow.config import Scenario
from catchthrow.flight.gravity import GRAVITY_MPS2
from catchthrow.robot import models
from catchthrow.robot.ball_contact import DISCRETE_CONTACT_APPROXIMATION, BallContact, station_ball_contact
from catchthrow.robot.models import add_ball, parse_robot


@dataclass
class Station:
    plant: MultibodyPlant
    scene_graph: SceneGraph
    iiwa: ModelInstanceIndex
    wsg: ModelInstanceIndex
    ball: ModelInstanceIndex
    ball_contact: BallContact | None = None  # dynamic fidelity: the calibrated ball contact
    # A stream's further balls (sim/stream.py): the same ball, one model each; `ball` is the first.
    extra_balls: tuple[ModelInstanceIndex, ...] = ()

    @property
    def balls(self) -> tuple[ModelInstanceIndex, ...]:
        """Every ball's model instance, the first (`ball`) first."""
        return (self.ball, *self.extra_balls)

    @functools.cached_property
    def ball_bodies(self) -> tuple:
        """Every ball's body, in the order of `balls`."""
        return tuple(self.plant.GetBodyByName(models.BALL_BODY, b) for b in self.balls)

    def launch_ball(self, plant_context, launch, spin_radps) -> None:
        """Give the ball (`ball`) the launcher's state: at `launch.position_m`,
        flying at `launch.velocity_mps` with `spin_radps`. A trial's one write
        into the plant after its start (a stream's, one per ball)."""
        self.plant.SetFreeBodyPose(plant_context, self.ball_body, RigidTransform(launch.position_m))
        self.plant.SetFreeBodySpatialVelocity(
            plant_context, self.ball_body, SpatialVelocity(np.array(spin_radps, float), launch.velocity_mps)
        )

    def for_ball(self, slot: int) -> "Station":
        """The same station with ball `slot` as its `ball` (what a monitor of that ball watches)."""
        return dataclasses.replace(self, ball=self.balls[slot])

    # Looked up once (the monitor asks for them at every step).
    @functools.cached_property
    def ball_body(self):
        return self.plant.GetBodyByName(models.BALL_BODY, self.ball)

    @functools.cached_property
    def gripper_body(self):
        return self.plant.GetBodyByName(models.WSG_BODY, self.wsg)


def _add_static_box(plant, name, size_m, center_m, rgba, collide=True, *, lossless=False):
    X = RigidTransform(center_m)
    body = plant.world_body()
    shape = Box(*size_m)
    plant.RegisterVisualGeometry(body, X, shape, f"{name}_visual", rgba)
    if not collide:
        return
    if lossless:
        # Far stiffer than the ball, no dissipation of its own: the ball's
        # rebound is its own restitution (Drake's defaults, from the
        # penetration allowance, are critically damped: e ≈ 0.23, measured).
        props = ProximityProperties()
        AddContactMaterial(dissipation=0.0, point_stiffness=1.0e6, friction=CoulombFriction(0.8, 0.6), properties=props)
        plant.RegisterCollisionGeometry(body, X, shape, f"{name}_collision", props)
    else:
        plant.RegisterCollisionGeometry(body, X, shape, f"{name}_collision", CoulombFriction(0.8, 0.6))


def add_station(builder, scenario: Scenario, *, time_step_s: float = 0.0, balls: int = 1) -> Station:
    """`balls`: how many (identical) balls the plant holds; more than one for a stream (sim/stream.py)."""
    dynamic = scenario.simulation.fidelity == "dynamic"
    b = scenario.ball
    ball_contact = None
    if dynamic:
        config = MultibodyPlantConfig(
            time_step=scenario.simulation.plant_time_step_s,
            discrete_contact_approximation=DISCRETE_CONTACT_APPROXIMATION,
            contact_model="point",
        )
        plant, scene_graph = AddMultibodyPlant(config, builder)
        ball_contact = station_ball_contact(b.restitution, scenario.simulation.plant_time_step_s, b.mass_kg, b.radius_m)
    else:
        plant, scene_graph = AddMultibodyPlantSceneGraph(builder, time_step=time_step_s)
    plant.set_name("plant")
    # One gravity for planners and plant (Drake's default is also 9.81, but by coincidence).
    plant.mutable_gravity_field().set_gravity_vector(GRAVITY_MPS2)
    iiwa, wsg = parse_robot(plant, scenario.robot.base_height_m)
    d = None if ball_contact is None else ball_contact.dissipation_s_per_m
    ball = add_ball(plant, b.radius_m, b.mass_kg, b.restitution, dissipation_s_per_m=d)
    extra_balls = tuple(
        add_ball(plant, b.radius_m, b.mass_kg, b.restitution, dissipation_s_per_m=d, name_prefix=f"ball_{i + 1}")
        for i in range(1, balls)
    )

    # Floor (top face at z = 0), pedestal, and a flat target marker.
    _add_static_box(
        plant, "floor", [12.0, 12.0, 0.1], [1.0, 0.0, -0.05], np.array([0.82, 0.82, 0.78, 1.0]), lossless=dynamic
    )
    h = scenario.robot.base_height_m
    if h > 0:
        _add_static_box(plant, "pedestal", [0.4, 0.4, h], [0.0, 0.0, h / 2], np.array([0.35, 0.35, 0.4, 1.0]))
    target = scenario.target_position_m()
    plant.RegisterVisualGeometry(
        plant.world_body(),
        RigidTransform(target + [0.0, 0.0, 0.001]),
        Cylinder(scenario.target.tolerance_m, 0.002),
        "target_visual",
        np.array([0.9, 0.1, 0.1, 1.0]),
    )
    plant.RegisterVisualGeometry(
        plant.world_body(),
        RigidTransform(target + [0.0, 0.0, 0.0005]),
        Cylinder(0.25, 0.001),
        "target_ring_visual",
        np.array([1.0, 1.0, 1.0, 1.0]),
    )
    # Launcher: a dark tube at the muzzle, pointing back at the robot.
    muzzle = scenario.muzzle_position_m()
    _add_static_box(
        plant, "launcher", [0.3, 0.12, 0.12], muzzle + [0.18, 0.0, 0.0], np.array([0.15, 0.15, 0.2, 1.0]), collide=False
    )
    _add_static_box(
        plant,
        "launcher_stand",
        [0.08, 0.08, muzzle[2] - 0.06],
        [muzzle[0] + 0.18, 0.0, (muzzle[2] - 0.06) / 2],
        np.array([0.3, 0.3, 0.3, 1.0]),
        collide=False,
    )
    plant.Finalize()

    robot_geometries = GeometrySet()
    for instance in (iiwa, wsg):
        for body_index in plant.GetBodyIndices(instance):
            for g in plant.GetCollisionGeometriesForBody(plant.get_body(body_index)):
                robot_geometries.Add(g)
    # No self-collision: the planners keep the arm clear of itself, and the
    # fingers' boxes overlap the flange's.
    declaration = CollisionFilterDeclaration().ExcludeWithin(robot_geometries)
    if scenario.simulation.fidelity == "kinematic":
        # The ball rides kinematically; its contact with the robot is not simulated.
        ball_geometries = GeometrySet()
        for instance in (ball, *extra_balls):
            ball_geometries.Add(plant.GetCollisionGeometriesForBody(plant.GetBodyByName(models.BALL_BODY, instance)))
        declaration.ExcludeBetween(robot_geometries, ball_geometries)
    scene_graph.collision_filter_manager().Apply(declaration)
    return Station(
        plant=plant, scene_graph=scene_graph, iiwa=iiwa, wsg=wsg, ball=ball, ball_contact=ball_contact,
        extra_balls=extra_balls,
    )


def finger_positions_for_width(width_m: float) -> np.ndarray:
    """Both finger joint values (half-width each) for a finger opening."""
    return np.array([width_m / 2, width_m / 2])
