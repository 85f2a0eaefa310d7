"""The RGB-D camera (paper §4A: 800×600): a Drake `RgbdSensor` rendering with
`RenderEngineVtk` (headless, no display), and `DepthImageToPointCloud`
turning its depth and colour images into a coloured point cloud in the world
frame.

Measured: with `CameraInfo(w, h, fov)` (principal point (w/2 − 0.5,
h/2 − 0.5) in pixel-centre coordinates) given to both, the cloud's points come
out half a pixel off in u and v (2.6–3.0 mm at 3 m): the VTK image is
rendered about a principal point half a pixel further on. The cloud's
intrinsics are shifted by −0.5 px in both axes to match the renderer; the
ball centre of a rendered frame then agrees with the truth to < 0.1 mm
(tests/test_perception.py asserts < 0.5 mm, which the uncorrected 3 mm fails).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from pydrake.geometry import (
    ClippingRange,
    ColorRenderCamera,
    DepthRange,
    DepthRenderCamera,
    MakeRenderEngineVtk,
    RenderCameraCore,
    RenderEngineVtkParams,
)
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.perception import BaseField, DepthImageToPointCloud
from pydrake.systems.sensors import CameraInfo, RgbdSensor

from catchthrow.config import Perception

RENDERER = "vtk"
NEAR_M, FAR_M = 0.1, 12.0


@dataclass
class Camera:
    sensor: RgbdSensor
    to_point_cloud: DepthImageToPointCloud
    X_WC: RigidTransform
    info: CameraInfo


def camera_pose(position_m, look_at_m) -> RigidTransform:
    """X_WC for a camera at `position_m` looking at `look_at_m`, image up ≈ world +z
    (Drake camera frame: +z forward, +x right, +y down)."""
    eye = np.asarray(position_m, float)
    z = np.asarray(look_at_m, float) - eye
    z /= np.linalg.norm(z)
    x = np.cross(z, [0.0, 0.0, 1.0])
    if np.linalg.norm(x) < 1e-6:  # looking straight up or down
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return RigidTransform(RotationMatrix(np.stack([x, y, z], axis=1)), eye)


def point_cloud_intrinsics(info: CameraInfo) -> CameraInfo:
    """The renderer's intrinsics in the convention `DepthImageToPointCloud` reads."""
    K = np.array(
        [
            [info.focal_x(), 0.0, info.center_x() - 0.5],
            [0.0, info.focal_y(), info.center_y() - 0.5],
            [0.0, 0.0, 1.0],
        ]
    )
    return CameraInfo(info.width(), info.height(), K)


def add_camera(builder, scene_graph, perception: Perception) -> Camera:
    if not scene_graph.HasRenderer(RENDERER):
        scene_graph.AddRenderer(RENDERER, MakeRenderEngineVtk(RenderEngineVtkParams()))
    info = CameraInfo(perception.width_px, perception.height_px, np.deg2rad(perception.fov_y_deg))
    core = RenderCameraCore(RENDERER, info, ClippingRange(NEAR_M, FAR_M), RigidTransform())
    X_WC = camera_pose(perception.camera_position_m, perception.camera_look_at_m)
    sensor = builder.AddNamedSystem(
        "rgbd_camera",
        RgbdSensor(
            scene_graph.world_frame_id(), X_WC, ColorRenderCamera(core, False), DepthRenderCamera(core, DepthRange(NEAR_M, FAR_M))
        ),
    )
    builder.Connect(scene_graph.get_query_output_port(), sensor.query_object_input_port())
    to_cloud = builder.AddNamedSystem(
        "point_cloud_generator",
        DepthImageToPointCloud(point_cloud_intrinsics(info), fields=BaseField.kXYZs | BaseField.kRGBs),
    )
    builder.Connect(sensor.depth_image_32F_output_port(), to_cloud.depth_image_input_port())
    builder.Connect(sensor.color_image_output_port(), to_cloud.color_image_input_port())
    builder.Connect(sensor.body_pose_in_world_output_port(), to_cloud.camera_pose_input_port())
    return Camera(sensor=sensor, to_point_cloud=to_cloud, X_WC=X_WC, info=info)
