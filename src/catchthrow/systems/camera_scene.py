"""The camera's own scene graph: the station's perception geometry alone,
posed from the plant only when the camera renders.

A SceneGraph passes every pose update to each of its renderers
(`GeometryState::FinalizePoseUpdate`), and the plant asks for one at each
contact query: at both RK2 stages of every 1 ms step for the ball and the
floor, about 3 800 times in a trial whose camera renders 19 frames. Each of
those updates moves every actor of the VTK renderer. Here the renderer lives
in a second scene graph, which holds a copy of the station scene graph's
perception geometry (its shapes, their poses in their frames and their
perception properties, in the order of their ids) and takes its frames'
poses from the plant's geometry pose output, the same numbers. The renderer
is then posed only when the camera renders, and it renders the images it
rendered in the station's scene graph (`tests/test_perception.py` compares
them pixel for pixel).

`add_camera_scene(builder, station)` adds the scene graph and the
`PlantFramePoses` system that poses it, and returns the scene graph.
"""

from __future__ import annotations

from pydrake.common.value import AbstractValue
from pydrake.geometry import FramePoseVector, GeometryFrame, GeometryInstance, PerceptionProperties, Role, SceneGraph
from pydrake.systems.framework import LeafSystem


class PlantFramePoses(LeafSystem):
    """The plant's body frame poses (its geometry pose output, for the
    station's scene graph) as the poses of the camera scene's frames."""

    def __init__(self, frame_ids: dict):
        """`frame_ids`: station scene graph frame id → camera scene frame id."""
        super().__init__()
        self._frame_ids = list(frame_ids.items())
        self._plant_poses = self.DeclareAbstractInputPort("plant_poses", AbstractValue.Make(FramePoseVector()))
        self.DeclareAbstractOutputPort("poses", lambda: AbstractValue.Make(FramePoseVector()), self._calc_poses)

    def _calc_poses(self, context, output):
        plant_poses = self._plant_poses.Eval(context)
        poses = output.get_mutable_value()
        poses.clear()
        for station_frame, camera_frame in self._frame_ids:
            poses.set_value(camera_frame, plant_poses.value(station_frame))


def add_camera_scene(builder, station) -> SceneGraph:
    """A scene graph with a copy of the station's perception geometry, posed
    from the station plant: the camera's (see the module docstring)."""
    inspector = station.scene_graph.model_inspector()
    scene = builder.AddNamedSystem("camera_scene_graph", SceneGraph())
    source = scene.RegisterSource("station_perception_geometry")
    world = inspector.world_frame_id()
    frame_ids = {}
    for geometry in inspector.GetAllGeometryIds(Role.kPerception):
        frame = inspector.GetFrameId(geometry)
        instance = GeometryInstance(inspector.GetPoseInFrame(geometry), inspector.GetShape(geometry), inspector.GetName(geometry))
        instance.set_perception_properties(PerceptionProperties(inspector.GetPerceptionProperties(geometry)))
        if frame == world:
            scene.RegisterAnchoredGeometry(source, instance)
            continue
        if frame not in frame_ids:
            frame_ids[frame] = scene.RegisterFrame(source, GeometryFrame(inspector.GetName(frame)))
        scene.RegisterGeometry(source, frame_ids[frame], instance)
    poses = builder.AddNamedSystem("camera_scene_poses", PlantFramePoses(frame_ids))
    builder.Connect(station.plant.get_geometry_pose_output_port(), poses.GetInputPort("plant_poses"))
    builder.Connect(poses.GetOutputPort("poses"), scene.get_source_pose_port(source))
    return scene
