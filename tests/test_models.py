"""The offline Drake models in catchthrow/models agree with catchthrow.robot.kinematics.

* all three models parse from `package://catchthrow_models/...` without
  anything remote (primitive geometry only);
* the iiwa's limits are the KUKA data-sheet values;
* Drake's forward kinematics and Jacobian of the URDF equal the pure-numpy MDH
  kinematics to 1e-9 over 1,000+ random configurations;
* the inertial parameters are Drake's published iiwa14 ones: same total mass,
  physically valid inertias, and the same mass matrix and gravity torques as a
  reference model built in Drake's own link frames from the published figures;
* the WSG 50 and tennis-ball conventions (finger travel, held-ball position,
  mass, radius, contact properties).
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from pydrake.geometry import Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlantSceneGraph, MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import DiagramBuilder

from catchthrow.robot import kinematics, models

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
        (self.ball,) = parser.AddModelsFromUrl(models.BALL_URL)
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


@pytest.mark.parametrize("url", [models.IIWA14_URL, models.WSG50_URL, models.BALL_URL])
def test_each_model_parses_alone(url: str) -> None:
    plant = MultibodyPlant(0.0)
    parser = Parser(plant)
    models.register_package(parser.package_map())
    models.register_package(parser.package_map())  # idempotent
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


@pytest.mark.parametrize("filename", ["iiwa14.urdf", "wsg50.sdf", "tennis_ball.sdf"])
def test_model_files_are_offline_and_relative(filename: str) -> None:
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
    plant.SetPositions(ctx, station.wsg, [models.BALL_RADIUS_M + gap] * 2)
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
            X_GF.translation(), [sign * (models.BALL_RADIUS_M + gap), 0, 0], atol=1e-12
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
    assert ball.default_mass() == pytest.approx(models.BALL_MASS_KG)
    assert ball.default_mass() == pytest.approx(0.058)
    inertia = ball.default_rotational_inertia().get_moments()
    np.testing.assert_allclose(inertia, [4.0e-5] * 3)
    inspector = station.scene_graph.model_inspector()
    geometries = plant.GetCollisionGeometriesForBody(ball)
    assert len(geometries) == 1
    shape = inspector.GetShape(geometries[0])
    assert isinstance(shape, Sphere)
    assert shape.radius() == pytest.approx(models.BALL_RADIUS_M)
    assert shape.radius() == pytest.approx(0.035)
    props = inspector.GetProximityProperties(geometries[0])
    assert props.GetProperty("material", "point_contact_stiffness") > 0
    assert props.GetProperty("material", "hunt_crossley_dissipation") > 0
    friction = props.GetProperty("material", "coulomb_friction")
    assert friction.static_friction() == pytest.approx(0.8)
    assert friction.dynamic_friction() == pytest.approx(0.8)


def test_wsg_masses(station: Station) -> None:
    plant = station.plant
    assert plant.GetBodyByName("wsg_body", station.wsg).default_mass() == pytest.approx(
        1.2
    )
    for finger in ("left_finger", "right_finger"):
        assert plant.GetBodyByName(finger, station.wsg).default_mass() == pytest.approx(
            0.05
        )
