"""Offline Drake model files for catchthrow and helpers to load them.

The files in this directory form the ROS-style package ``catchthrow_models``
(see ``package.xml``); register it with a Drake parser's package map and load
models by ``package://`` URL::

    parser = Parser(plant)
    register_package(parser.package_map())
    (iiwa,) = parser.AddModelsFromUrl(IIWA14_URL)

* ``iiwa14.urdf``: KUKA LBR iiwa 14 R820 generated from the MDH table in
  `catchthrow.robot.kinematics` (link frame ``iiwa_link_i`` is MDH frame i), with
  Drake's published inertial parameters re-expressed in those frames.
* ``wsg50.sdf``: Schunk WSG 50; the ``wsg_body`` frame is the gripper frame G
  (weld it to ``iiwa_link_7`` with `gripper_mount_transform()`).
* the ball (model ``tennis_ball``, free body ``ball``) has no file: its SDF
  is generated from the scenario's ``ball`` section by
  `catchthrow.robot.models.ball.ball_sdf` (radius, mass, thick-shell
  inertia, contact dissipation from the restitution); add it with `add_ball`.

Only primitive geometry is used, so nothing is fetched from the network.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from catchthrow.robot import kinematics
from catchthrow.robot.models import ball

MODELS_DIR = Path(__file__).resolve().parent
PACKAGE_NAME = "catchthrow_models"

IIWA14_URL = f"package://{PACKAGE_NAME}/iiwa14.urdf"
WSG50_URL = f"package://{PACKAGE_NAME}/wsg50.sdf"

IIWA_MODEL_NAME = "iiwa14"
WSG_MODEL_NAME = "wsg50"
BALL_MODEL_NAME = ball.MODEL_NAME

IIWA_BASE_LINK = "iiwa_link_0"
IIWA_FLANGE_LINK = "iiwa_link_7"
IIWA_JOINT_NAMES = tuple(f"iiwa_joint_{i}" for i in range(1, kinematics.NUM_JOINTS + 1))
WSG_BODY = "wsg_body"
# The fingers reach this far out of the palm along +y of G (wsg50.sdf: 110 mm boxes from the palm face).
WSG_FINGER_TIP_Y_M = 0.11
WSG_FINGER_JOINT_NAMES = ("left_finger_sliding_joint", "right_finger_sliding_joint")
WSG_FINGER_LINKS = ("left_finger", "right_finger")
BALL_BODY = ball.BODY_NAME


def register_package(package_map) -> None:
    """Add ``catchthrow_models`` to a pydrake ``PackageMap`` (idempotent)."""
    if package_map.Contains(PACKAGE_NAME):
        return
    package_map.AddPackageXml(str(MODELS_DIR / "package.xml"))


def gripper_mount_transform():
    """X_7G, the gripper frame in the flange frame, as a pydrake RigidTransform."""
    from pydrake.math import RigidTransform

    return RigidTransform(kinematics.GRIPPER_MOUNT)


def parse_robot(plant, base_height_m: float, *, with_gripper: bool = True):
    """iiwa welded at the base (and the WSG 50 at the flange) into `plant`
    (a pydrake MultibodyPlant); returns the model instances (wsg: None without it)."""
    from pydrake.math import RigidTransform
    from pydrake.multibody.parsing import Parser

    parser = Parser(plant)
    register_package(parser.package_map())
    (iiwa,) = parser.AddModelsFromUrl(IIWA14_URL)
    plant.WeldFrames(
        plant.world_frame(),
        plant.GetFrameByName(IIWA_BASE_LINK, iiwa),
        RigidTransform([0.0, 0.0, base_height_m]),
    )
    wsg = None
    if with_gripper:
        (wsg,) = parser.AddModelsFromUrl(WSG50_URL)
        plant.WeldFrames(
            plant.GetFrameByName(IIWA_FLANGE_LINK, iiwa),
            plant.GetFrameByName(WSG_BODY, wsg),
            gripper_mount_transform(),
        )
    return iiwa, wsg


def add_ball(
    plant, radius_m: float, mass_kg: float, restitution: float, *, dissipation_s_per_m: float | None = None,
    name_prefix: str = "",
):
    """The free ball body, generated for these values (a scenario's `ball`
    section), added to `plant`; returns its model instance.
    `dissipation_s_per_m` overrides the continuous-plant Hunt–Crossley d
    (a discrete plant's is calibrated to its time step, `robot.ball_contact`).
    `name_prefix`: scopes the model's name (a stream's further balls:
    `ball_2::ball`), its body keeps the name BALL_BODY."""
    from pydrake.multibody.parsing import Parser

    sdf = ball.ball_sdf(radius_m, mass_kg, restitution, dissipation_s_per_m=dissipation_s_per_m)
    (instance,) = Parser(plant, name_prefix).AddModelsFromString(sdf, "sdf")
    return instance


@functools.cache
def wsg_collision_boxes() -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The WSG 50's collision boxes as wsg50.sdf declares them, by link name:
    (centre in the link frame, full size), m. The finger links' frames
    coincide with G at a closed joint and move along −x (left) and +x
    (right) of G by the joint's value (half the opening). Read with the
    standard library, so that pure planning code can use them."""
    import xml.etree.ElementTree as ET

    root = ET.parse(MODELS_DIR / "wsg50.sdf").getroot()
    boxes = {}
    for link in root.iter("link"):
        for collision in link.iter("collision"):
            pose = collision.find("pose")
            size = collision.find("geometry/box/size")
            if size is None:
                continue
            centre = np.zeros(3) if pose is None else np.array([float(x) for x in pose.text.split()[:3]])
            boxes[link.get("name")] = (centre, np.array([float(x) for x in size.text.split()]))
    return boxes
