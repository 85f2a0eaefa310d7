"""The offline Drake models in catchthrow/models agree with catchthrow.robot.kinematics.

* both model files parse from `package://catchthrow_models/...` without
  anything remote (primitive geometry only), and so does the generated ball;
* the iiwa's limits are the KUKA data-sheet values;
* Drake's forward kinematics and Jacobian of the URDF equal the pure-numpy MDH
  kinematics to 1e-9 over 1,000+ random configurations;
* the inertial parameters are Drake's published iiwa14 ones: same total mass,
  physically valid inertias, and the same mass matrix and gravity torques as a
  reference model built in Drake's own link frames from the published figures;
* the WSG 50 and tennis-ball conventions (finger travel, held-ball position,
  mass, radius, contact properties);
* the generated ball's physics (robot/models/ball.py): the thick-shell
  inertia, and the Hunt–Crossley dissipation chosen for a restitution gives
  that restitution at 7 m/s when Drake simulates the impact, and when the
  impact is integrated independently in SI units.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.geometry import AddContactMaterial, HalfSpace, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, ContactModel, CoulombFriction, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from catchthrow.config import Ball
from catchthrow.robot import batched_kinematics, kinematics, models
from catchthrow.robot.models import ball as ball_model

DEFAULT_BALL = Ball()  # the `default` scenario's ball: r = 35 mm, m = 58 g, e = 0.75

N_CONFIGS = 1200
TOL = 1e-9

POSITION_LIMIT_DEG = np.array([170, 120, 170, 120, 170, 120, 175], dtype=float)
VELOCITY_LIMIT_DEGPS = np.array([85, 85, 100, 75, 130, 135, 135], dtype=float)
EFFORT_LIMIT_NM = np.array([320, 320, 176, 176, 110, 40, 40], dtype=float)

# RobotLocomotion/drake manipulation/models/iiwa_description/sdf/
# iiwa14_no_collision.sdf: joint i's pose in Drake's link i-1 frame
# (xyz, rpy) and each link's (mass, COM, principal moments), all in Drake's link
# frames. Used only as an independent reference for the dynamics check.
_PI = np.pi
DRAKE_IIWA14_JOINT_POSES = [
    ((0, 0, 0.1575), (0, 0, 0)),
    ((0, 0, 0.2025), (_PI / 2, 0, _PI)),
    ((0, 0.2045, 0), (_PI / 2, 0, _PI)),
    ((0, 0, 0.2155), (_PI / 2, 0, 0)),
    ((0, 0.1845, 0), (-_PI / 2, _PI, 0)),
    ((0, 0, 0.2155), (_PI / 2, 0, 0)),
    ((0, 0.081, 0), (-_PI / 2, _PI, 0)),
]
DRAKE_IIWA14_INERTIALS = [
    (5.0, (-0.1, 0.0, 0.07), (0.05, 0.06, 0.03)),
    (5.76, (0.0, -0.03, 0.12), (0.033, 0.0333, 0.0123)),
    (6.35, (0.0003, 0.059, 0.042), (0.0305, 0.0304, 0.011)),
    (3.5, (0.0, 0.03, 0.13), (0.025, 0.0238, 0.0076)),
    (3.5, (0.0, 0.067, 0.034), (0.017, 0.0164, 0.006)),
    (3.5, (0.0001, 0.021, 0.076), (0.01, 0.0087, 0.00449)),
    (1.8, (0.0, 0.0006, 0.0004), (0.0049, 0.0047, 0.0036)),
    (1.2, (0.0, 0.0, 0.02), (0.001, 0.001, 0.001)),
]
DRAKE_IIWA14_TOTAL_MASS_KG = sum(m for m, _, _ in DRAKE_IIWA14_INERTIALS)  # 30.61


def _drake_frame_reference_sdf() -> str:
    """An SDF of the iiwa14 in Drake's own link frames, inertials only."""

    def fmt(values) -> str:
        return " ".join(repr(float(v)) for v in values)

    links, joints = [], []
    for i, (mass, com, moments) in enumerate(DRAKE_IIWA14_INERTIALS):
        pose = "" if i == 0 else f'<pose relative_to="iiwa_joint_{i}"/>'
        links.append(
            f'<link name="iiwa_link_{i}">{pose}<inertial>'
            f"<pose>{fmt(com)} 0 0 0</pose><mass>{mass}</mass><inertia>"
            f"<ixx>{moments[0]}</ixx><iyy>{moments[1]}</iyy><izz>{moments[2]}</izz>"
            "<ixy>0</ixy><ixz>0</ixz><iyz>0</iyz></inertia></inertial></link>"
        )
    for i, (xyz, rpy) in enumerate(DRAKE_IIWA14_JOINT_POSES, start=1):
        joints.append(
            f'<joint name="iiwa_joint_{i}" type="revolute">'
            f'<pose relative_to="iiwa_link_{i - 1}">{fmt(xyz)} {fmt(rpy)}</pose>'
            f"<parent>iiwa_link_{i - 1}</parent><child>iiwa_link_{i}</child>"
            "<axis><xyz>0 0 1</xyz></axis></joint>"
        )
    return (
        '<?xml version="1.0"?><sdf version="1.7"><model name="iiwa14_drake_frames">'
        + "".join(links)
        + "".join(joints)
        + "</model></sdf>"
    )


def _random_configs(rng: np.random.Generator, n: int) -> np.ndarray:
    limit = np.deg2rad(POSITION_LIMIT_DEG)
    return rng.uniform(-limit, limit, size=(n, kinematics.NUM_JOINTS))


class Station:
    """iiwa (link 0 welded to world) + WSG 50 welded at X_7G + free ball."""

    def __init__(self) -> None:
        builder = DiagramBuilder()
        self.plant, self.scene_graph = AddMultibodyPlantSceneGraph(builder, 0.0)
        parser = Parser(self.plant)
        models.register_package(parser.package_map())
        (self.iiwa,) = parser.AddModelsFromUrl(models.IIWA14_URL)
        (self.wsg,) = parser.AddModelsFromUrl(models.WSG50_URL)
        self.ball = models.add_ball(self.plant, DEFAULT_BALL.radius_m, DEFAULT_BALL.mass_kg, DEFAULT_BALL.restitution)
        plant = self.plant
        self.F0 = plant.GetFrameByName(models.IIWA_BASE_LINK, self.iiwa)
        self.F7 = plant.GetFrameByName(models.IIWA_FLANGE_LINK, self.iiwa)
        self.FG = plant.GetFrameByName(models.WSG_BODY, self.wsg)
        plant.WeldFrames(plant.world_frame(), self.F0)
        plant.WeldFrames(self.F7, self.FG, models.gripper_mount_transform())
        plant.Finalize()
        self.diagram = builder.Build()
        self.context = self.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyMutableContextFromRoot(self.context)
        self.link_frames = [
            plant.GetFrameByName(f"iiwa_link_{i}", self.iiwa) for i in range(8)
        ]
        self.iiwa_v_indices = [
            plant.GetJointByName(name, self.iiwa).velocity_start()
            for name in models.IIWA_JOINT_NAMES
        ]

    def set_q(self, q: np.ndarray) -> None:
        self.plant.SetPositions(self.plant_context, self.iiwa, q)


@pytest.fixture(scope="module")
def station() -> Station:
    return Station()


@pytest.fixture(scope="module")
def configs() -> np.ndarray:
    return _random_configs(np.random.default_rng(20240607), N_CONFIGS)


# --------------------------------------------------------------------------
# Parsing, offline.


@pytest.mark.parametrize("url", [models.IIWA14_URL, models.WSG50_URL, "ball"])
def test_each_model_parses_alone(url: str) -> None:
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    models.register_package(parser.package_map())
    models.register_package(parser.package_map())  # idempotent
    if url == "ball":
        instances = parser.AddModelsFromString(ball_model.ball_sdf(0.035, 0.058, 0.75), "sdf")
    else:
        instances = parser.AddModelsFromUrl(url)
    assert len(instances) == 1
    plant.Finalize()


def test_package_registered_at_models_dir() -> None:
    plant = MultibodyPlant(0.0)
    package_map = Parser(plant).package_map()
    models.register_package(package_map)
    assert package_map.Contains(models.PACKAGE_NAME)
    assert package_map.GetPath(models.PACKAGE_NAME).rstrip("/") == str(
        models.MODELS_DIR
    )


@pytest.mark.parametrize("filename", ["iiwa14.urdf", "wsg50.sdf", "generated ball"])
def test_model_files_are_offline_and_relative(filename: str) -> None:
    if filename == "generated ball":
        raw = ball_model.ball_sdf(0.035, 0.058, 0.75)
    else:
        raw = (models.MODELS_DIR / filename).read_text()
    text = re.sub(r"<!--.*?-->", "", raw, flags=re.DOTALL)  # comments may cite sources
    assert "<mesh" not in text
    assert "drake_models" not in text
    assert "file://" not in text
    # The only URL allowed is the drake XML namespace name (never fetched).
    assert not re.search(
        r"https?://", text.replace('xmlns:drake="http://drake.mit.edu"', "")
    )
    assert not re.search(r"package://(?!catchthrow_models/)", text)
    assert str(models.MODELS_DIR) not in raw
    assert not re.search(r"(filename|uri)[=>]\s*\"?/", text)  # no absolute paths


def test_model_names(station: Station) -> None:
    plant = station.plant
    assert plant.GetModelInstanceName(station.iiwa) == models.IIWA_MODEL_NAME
    assert plant.GetModelInstanceName(station.wsg) == models.WSG_MODEL_NAME
    assert plant.GetModelInstanceName(station.ball) == models.BALL_MODEL_NAME
    assert plant.num_positions(station.iiwa) == 7
    assert plant.num_positions(station.wsg) == 2
    assert plant.num_positions(station.ball) == 7  # free body: quaternion + xyz


# --------------------------------------------------------------------------
# Limits.


def test_iiwa_limits_match_data_sheet(station: Station) -> None:
    plant = station.plant
    for i, name in enumerate(models.IIWA_JOINT_NAMES):
        joint = plant.GetJointByName(name, station.iiwa)
        lim = np.deg2rad(POSITION_LIMIT_DEG[i])
        vel = np.deg2rad(VELOCITY_LIMIT_DEGPS[i])
        np.testing.assert_allclose(
            joint.position_lower_limits(), [-lim], rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            joint.position_upper_limits(), [lim], rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            joint.velocity_lower_limits(), [-vel], rtol=0, atol=1e-12
        )
        np.testing.assert_allclose(
            joint.velocity_upper_limits(), [vel], rtol=0, atol=1e-12
        )
        assert joint.default_damping() == 0.0
        actuators = [
            plant.get_joint_actuator(index)
            for index in plant.GetJointActuatorIndices(station.iiwa)
            if plant.get_joint_actuator(index).joint().name() == name
        ]
        assert len(actuators) == 1, name
        assert actuators[0].effort_limit() == pytest.approx(
            EFFORT_LIMIT_NM[i], abs=1e-12
        )


def test_wsg_joints(station: Station) -> None:
    plant = station.plant
    for name in models.WSG_FINGER_JOINT_NAMES:
        joint = plant.GetJointByName(name, station.wsg)
        np.testing.assert_allclose(joint.position_lower_limits(), [0.0])
        np.testing.assert_allclose(joint.position_upper_limits(), [0.055])
        np.testing.assert_allclose(joint.velocity_upper_limits(), [0.42])
        actuator = plant.GetJointActuatorByName(name, station.wsg)
        assert actuator.effort_limit() == pytest.approx(80.0)


# --------------------------------------------------------------------------
# Kinematics: Drake == MDH.


def test_forward_kinematics_matches_mdh(station: Station, configs: np.ndarray) -> None:
    plant, ctx = station.plant, station.plant_context
    worst_p = worst_R = 0.0
    for q in configs:
        station.set_q(q)
        X_0i_mdh = kinematics.link_poses(q)
        for i in range(1, 8):
            X = plant.CalcRelativeTransform(ctx, station.F0, station.link_frames[i])
            worst_p = max(
                worst_p, np.max(np.abs(X.translation() - X_0i_mdh[i - 1, :3, 3]))
            )
            worst_R = max(
                worst_R, np.max(np.abs(X.rotation().matrix() - X_0i_mdh[i - 1, :3, :3]))
            )
        for X_mdh, frame in [
            (kinematics.flange_pose(q), station.F7),
            (kinematics.gripper_pose(q), station.FG),
        ]:
            X = plant.CalcRelativeTransform(ctx, station.F0, frame).GetAsMatrix4()
            worst_p = max(worst_p, np.max(np.abs(X[:3, 3] - X_mdh[:3, 3])))
            worst_R = max(worst_R, np.max(np.abs(X[:3, :3] - X_mdh[:3, :3])))
        p_drake = plant.CalcPointsPositions(
            ctx, station.FG, kinematics.P_GB_M.reshape(3, 1), station.F0
        ).ravel()
        worst_p = max(worst_p, np.max(np.abs(p_drake - kinematics.point_position(q))))
    print(f"max FK error: position {worst_p:.3e} m, rotation {worst_R:.3e}")
    assert worst_p < TOL
    assert worst_R < TOL


def test_jacobian_matches_drake(station: Station, configs: np.ndarray) -> None:
    plant, ctx = station.plant, station.plant_context
    worst = 0.0
    for q in configs:
        station.set_q(q)
        J_full = plant.CalcJacobianTranslationalVelocity(
            ctx,
            JacobianWrtVariable.kV,
            station.FG,
            kinematics.P_GB_M,
            station.F0,
            station.F0,
        )
        J_drake = J_full[:, station.iiwa_v_indices]
        worst = max(
            worst, np.max(np.abs(J_drake - kinematics.translational_jacobian(q)))
        )
    print(f"max Jacobian error vs Drake: {worst:.3e}")
    assert worst < TOL


def test_batched_point_states_are_the_ball_points_motion_row_by_row(station: Station, configs: np.ndarray) -> None:
    """The monitor's trace takes p_GB's position and velocity for a whole trial at once
    (`batched_kinematics.point_states`): the same as point by point, and as Drake's J_v q̇."""
    plant, ctx = station.plant, station.plant_context
    rng = np.random.default_rng(7)
    q, qd = configs[:100], rng.normal(0.0, 1.5, (100, kinematics.NUM_JOINTS))
    p, v = batched_kinematics.point_states(q, qd)
    assert p.shape == v.shape == (100, 3)
    np.testing.assert_allclose(p, [kinematics.point_position(x) for x in q], rtol=0, atol=1e-15)
    np.testing.assert_allclose(v, [kinematics.point_velocity(a, b) for a, b in zip(q, qd, strict=True)], rtol=0,
                               atol=1e-14)
    for q_i, qd_i, v_i in zip(q[:20], qd[:20], v[:20], strict=True):
        station.set_q(q_i)
        J = plant.CalcJacobianTranslationalVelocity(
            ctx, JacobianWrtVariable.kV, station.FG, kinematics.P_GB_M, station.F0, station.F0
        )[:, station.iiwa_v_indices]
        np.testing.assert_allclose(v_i, J @ qd_i, rtol=0, atol=TOL)


def test_jacobian_matches_finite_difference(configs: np.ndarray) -> None:
    h = 1e-6
    worst = 0.0
    for q in configs[:200]:
        J = kinematics.translational_jacobian(q)
        J_fd = np.empty_like(J)
        for j in range(kinematics.NUM_JOINTS):
            dq = np.zeros(kinematics.NUM_JOINTS)
            dq[j] = h
            J_fd[:, j] = (
                kinematics.point_position(q + dq) - kinematics.point_position(q - dq)
            ) / (2 * h)
        worst = max(worst, np.max(np.abs(J - J_fd)))
    print(f"max Jacobian error vs central difference: {worst:.3e}")
    assert worst < 1e-6


def test_held_ball_between_fingers(station: Station) -> None:
    """Fingers at half-width r + 1 mm leave 1 mm either side of the held ball."""
    plant, ctx = station.plant, station.plant_context
    q = np.array([0.3, 0.5, -0.2, -1.2, 0.4, 0.9, -0.6])
    station.set_q(q)
    gap = 0.001
    plant.SetPositions(ctx, station.wsg, [DEFAULT_BALL.radius_m + gap] * 2)
    X_WB = RigidTransform(kinematics.point_position(q))
    plant.SetFreeBodyPose(
        ctx, plant.GetBodyByName(models.BALL_BODY, station.ball), X_WB
    )
    query = station.scene_graph.get_query_output_port().Eval(
        station.scene_graph.GetMyContextFromRoot(station.context)
    )
    ball_geometry = plant.GetCollisionGeometriesForBody(
        plant.GetBodyByName(models.BALL_BODY, station.ball)
    )[0]
    for finger in ("left_finger", "right_finger"):
        (finger_geometry,) = plant.GetCollisionGeometriesForBody(
            plant.GetBodyByName(finger, station.wsg)
        )
        result = query.ComputeSignedDistancePairClosestPoints(
            ball_geometry, finger_geometry
        )
        assert result.distance == pytest.approx(gap, abs=1e-9), finger
    # Left finger on G's -x side, right finger on +x.
    for finger, sign in (("left_finger", -1.0), ("right_finger", 1.0)):
        X_GF = plant.CalcRelativeTransform(
            ctx, station.FG, plant.GetFrameByName(finger, station.wsg)
        )
        np.testing.assert_allclose(
            X_GF.translation(), [sign * (DEFAULT_BALL.radius_m + gap), 0, 0], atol=1e-12
        )


def test_no_self_collision_at_home(station: Station) -> None:
    plant, ctx = station.plant, station.plant_context
    station.set_q(np.zeros(7))
    plant.SetPositions(ctx, station.wsg, [0.055, 0.055])
    plant.SetFreeBodyPose(
        ctx,
        plant.GetBodyByName(models.BALL_BODY, station.ball),
        RigidTransform([2.0, 0.0, 1.0]),
    )
    query = station.scene_graph.get_query_output_port().Eval(
        station.scene_graph.GetMyContextFromRoot(station.context)
    )
    pairs = query.ComputePointPairPenetration()
    names = [
        (
            query.inspector().GetName(p.id_A),
            query.inspector().GetName(p.id_B),
        )
        for p in pairs
    ]
    assert not names


# --------------------------------------------------------------------------
# Inertial parameters.


def test_iiwa_mass_and_inertias(station: Station) -> None:
    plant = station.plant
    bodies = [plant.GetBodyByName(f"iiwa_link_{i}", station.iiwa) for i in range(8)]
    total = sum(body.default_mass() for body in bodies)
    assert total == pytest.approx(DRAKE_IIWA14_TOTAL_MASS_KG, rel=0.03)
    for i, body in enumerate(bodies):
        assert body.default_mass() == pytest.approx(DRAKE_IIWA14_INERTIALS[i][0])
    for instance in (station.iiwa, station.wsg, station.ball):
        for index in plant.GetBodyIndices(instance):
            M = plant.get_body(index).default_spatial_inertia()
            assert M.IsPhysicallyValid(), plant.get_body(index).name()
            assert M.CalcRotationalInertia().CouldBePhysicallyValid()


def test_iiwa_dynamics_match_drake_frame_reference() -> None:
    """Same M(q) and gravity torques as the published model in Drake's frames.

    Drake's link frames differ from the MDH ones by a rotation about / offset
    along each joint axis, so with the same joint zero and sign the two models
    must have identical joint-space dynamics if the inertials were re-expressed
    correctly.
    """

    def make(url: str | None, text: str | None):
        plant = MultibodyPlant(0.0)
        parser = Parser(plant)
        models.register_package(parser.package_map())
        if url is not None:
            (instance,) = parser.AddModelsFromUrl(url)
        else:
            (instance,) = parser.AddModelsFromString(text, "sdf")
        plant.WeldFrames(
            plant.world_frame(), plant.GetFrameByName("iiwa_link_0", instance)
        )
        plant.Finalize()
        return plant, plant.CreateDefaultContext()

    ours, ours_ctx = make(models.IIWA14_URL, None)
    ref, ref_ctx = make(None, _drake_frame_reference_sdf())
    rng = np.random.default_rng(7)
    worst_M = worst_g = worst_com = 0.0
    for q in _random_configs(rng, 200):
        ours.SetPositions(ours_ctx, q)
        ref.SetPositions(ref_ctx, q)
        worst_M = max(
            worst_M,
            np.max(np.abs(ours.CalcMassMatrix(ours_ctx) - ref.CalcMassMatrix(ref_ctx))),
        )
        worst_g = max(
            worst_g,
            np.max(
                np.abs(
                    ours.CalcGravityGeneralizedForces(ours_ctx)
                    - ref.CalcGravityGeneralizedForces(ref_ctx)
                )
            ),
        )
        worst_com = max(
            worst_com,
            np.max(
                np.abs(
                    ours.CalcCenterOfMassPositionInWorld(ours_ctx)
                    - ref.CalcCenterOfMassPositionInWorld(ref_ctx)
                )
            ),
        )
    print(f"max |dM| {worst_M:.3e}, |dg| {worst_g:.3e} Nm, |dCOM| {worst_com:.3e} m")
    assert worst_M < 1e-10
    assert worst_g < 1e-9
    assert worst_com < 1e-12


# --------------------------------------------------------------------------
# Tennis ball and gripper bodies.


def test_ball(station: Station) -> None:
    plant = station.plant
    ball = plant.GetBodyByName(models.BALL_BODY, station.ball)
    assert ball.is_floating_base_body()
    assert ball.default_mass() == pytest.approx(DEFAULT_BALL.mass_kg)
    assert ball.default_mass() == pytest.approx(0.058)
    inertia = ball.default_rotational_inertia().get_moments()
    # Thick shell, 6 mm wall: within 0.5 % of the hand-written model's 4.0e-5 kg m².
    np.testing.assert_allclose(inertia, [ball_model.shell_inertia_kgm2(0.058, 0.035)] * 3, rtol=1e-12)
    np.testing.assert_allclose(inertia, [4.0e-5] * 3, rtol=0.005)
    inspector = station.scene_graph.model_inspector()
    geometries = plant.GetCollisionGeometriesForBody(ball)
    assert len(geometries) == 1
    shape = inspector.GetShape(geometries[0])
    assert isinstance(shape, Sphere)
    assert shape.radius() == pytest.approx(DEFAULT_BALL.radius_m)
    assert shape.radius() == pytest.approx(0.035)
    props = inspector.GetProximityProperties(geometries[0])
    assert props.GetProperty("material", "point_contact_stiffness") == pytest.approx(1.2e4)
    d = props.GetProperty("material", "hunt_crossley_dissipation")
    assert d == pytest.approx(ball_model.dissipation_for_restitution(0.75))
    assert d == pytest.approx(0.0708, abs=5e-5)  # e = 0.75 at 7 m/s (the hand-written file had 0.07)
    friction = props.GetProperty("material", "coulomb_friction")
    assert friction.static_friction() == pytest.approx(0.8)
    assert friction.dynamic_friction() == pytest.approx(0.8)


def test_shell_inertia_spans_solid_sphere_to_thin_shell() -> None:
    m, r = 0.058, 0.035
    assert ball_model.shell_inertia_kgm2(m, r, wall_m=r) == pytest.approx(0.4 * m * r**2, rel=1e-12)
    assert ball_model.shell_inertia_kgm2(m, r, wall_m=1.0) == pytest.approx(0.4 * m * r**2, rel=1e-12)
    assert ball_model.shell_inertia_kgm2(m, r, wall_m=1e-7) == pytest.approx(2 / 3 * m * r**2, rel=1e-5)
    # Equal-density difference of two solid spheres, written out.
    a = r - ball_model.WALL_THICKNESS_M
    rho = m / (4 / 3 * np.pi * (r**3 - a**3))
    expected = 0.4 * (4 / 3 * np.pi * rho) * (r**5 - a**5)
    assert ball_model.shell_inertia_kgm2(m, r) == pytest.approx(expected, rel=1e-12)


def test_restitution_of_the_hunt_crossley_impact() -> None:
    e = ball_model.restitution_for_dissipation_product
    assert e(0.0) == pytest.approx(1.0, abs=1e-8)
    values = [e(c) for c in (0.1, 0.3, 0.5, 1.0, 3.0, 10.0)]
    assert all(a > b for a, b in zip(values, values[1:], strict=False))  # more damping, less rebound
    assert e(0.49) == pytest.approx(0.752, abs=1e-3)  # the hand-written model's d = 0.07 s/m at 7 m/s
    # Beyond c = 1 the force vanishes at ξ' = −1/c and the ball coasts out at that speed.
    assert e(50.0) == pytest.approx(1 / 50.0, rel=1e-6)
    assert ball_model.dissipation_for_restitution(1.0) == 0.0
    with pytest.raises(ValueError):
        e(-0.1)


def _impact_restitution_si(mass_kg, stiffness_npm, d_spm, v_mps, steps=20_000) -> float:
    """m ẍ = −max(0, k x (1 + d ẋ)) in SI units, classic RK4 at a fixed step
    (no scipy, no scaling): an independent check of the dimensionless ODE."""
    t_contact = np.pi * np.sqrt(mass_kg / stiffness_npm)
    h = 4 * t_contact / steps

    def acc(x, v):
        return -max(0.0, stiffness_npm * x * (1 + d_spm * v)) / mass_kg if x > 0 else 0.0

    x, v = 0.0, v_mps
    for _ in range(steps):
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + h / 2 * k1v, acc(x + h / 2 * k1x, v + h / 2 * k1v)
        k3x, k3v = v + h / 2 * k2v, acc(x + h / 2 * k2x, v + h / 2 * k2v)
        k4x, k4v = v + h * k3v, acc(x + h * k3x, v + h * k3v)
        x += h / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        v += h / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        if x < 0 and v < 0:
            return -v / v_mps
    raise AssertionError("no separation")


@pytest.mark.parametrize("restitution", [0.3, 0.75, 0.9])
def test_dissipation_gives_the_restitution_integrated_independently(restitution) -> None:
    d = ball_model.dissipation_for_restitution(restitution)
    e = _impact_restitution_si(0.058, ball_model.POINT_CONTACT_STIFFNESS_NPM, d, ball_model.REFERENCE_IMPACT_SPEED_MPS)
    assert e == pytest.approx(restitution, abs=0.01)
    # Independent of mass and stiffness (a linear spring): only d·v matters.
    e2 = _impact_restitution_si(0.2, 5e4, d, ball_model.REFERENCE_IMPACT_SPEED_MPS)
    assert e2 == pytest.approx(restitution, abs=0.01)


def _drake_restitution(radius_m, mass_kg, restitution, v_mps) -> float:
    """Drop the generated ball at v_mps on a near-rigid, undamped half-space in
    a continuous plant (point contact, no gravity so that only the contact
    acts) and return rebound speed / impact speed."""
    builder = DiagramBuilder()
    plant, _ = AddMultibodyPlantSceneGraph(builder, 0.0)
    plant.set_contact_model(ContactModel.kPoint)
    plant.mutable_gravity_field().set_gravity_vector([0.0, 0.0, 0.0])
    instance = models.add_ball(plant, radius_m, mass_kg, restitution)
    props = ProximityProperties()
    # k₂ ≫ k₁ and d₂ = 0: Drake's pair combination leaves the ball's k and d.
    AddContactMaterial(0.0, 1e12, CoulombFriction(0.8, 0.8), props)
    plant.RegisterCollisionGeometry(plant.world_body(), RigidTransform(), HalfSpace(), "ground", props)
    plant.Finalize()
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.get_mutable_integrator().set_target_accuracy(1e-9)
    context = simulator.get_mutable_context()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    body = plant.GetBodyByName(models.BALL_BODY, instance)
    gap_m = 1e-3
    plant.SetFreeBodyPose(plant_context, body, RigidTransform([0.0, 0.0, radius_m + gap_m]))
    plant.SetVelocities(plant_context, instance, [0.0, 0.0, 0.0, 0.0, 0.0, -v_mps])
    t_contact = np.pi * np.sqrt(mass_kg / ball_model.POINT_CONTACT_STIFFNESS_NPM)
    simulator.AdvanceTo(gap_m / v_mps + 3 * t_contact)
    v_after = plant.GetVelocities(plant_context, instance)[5]
    assert plant.GetPositions(plant_context, instance)[6] > radius_m  # left the ground
    return v_after / v_mps


@pytest.mark.parametrize(
    "radius_m, mass_kg, restitution", [(0.035, 0.058, 0.75), (0.04, 0.07, 0.5), (0.035, 0.058, 0.95)]
)
def test_drake_rebound_matches_the_scenario_restitution(radius_m, mass_kg, restitution) -> None:
    e = _drake_restitution(radius_m, mass_kg, restitution, ball_model.REFERENCE_IMPACT_SPEED_MPS)
    assert e == pytest.approx(restitution, abs=1e-3)  # measured: to 3e-9


def test_wsg_masses(station: Station) -> None:
    plant = station.plant
    assert plant.GetBodyByName("wsg_body", station.wsg).default_mass() == pytest.approx(
        1.2
    )
    for finger in ("left_finger", "right_finger"):
        assert plant.GetBodyByName(finger, station.wsg).default_mass() == pytest.approx(
            0.05
        )
