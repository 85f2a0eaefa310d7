"""A self-contained Meshcat replay of one trial, from its trace.

`write_replay_html(scenario, trace, out_html)` rebuilds the station (plant +
scene graph, `catchthrow.systems.station.add_station`) with a
`MeshcatVisualizer`, writes the traced configuration into the plant at
`fps` frames per second of trial time (iiwa q from ``q_rad``, both WSG finger
joints = ``wsg_width_m / 2``, the ball at ``ball_p_m``), records each frame
into a Meshcat animation, and saves `Meshcat.StaticHtml()`: one HTML file
with the three.js viewer, the scene and the animation inlined, which plays in
a browser with no server. Nothing is simulated.

The Meshcat server Drake starts is bound to localhost on an ephemeral port and
lives only while the function runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Rgba
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from catchthrow.config import Scenario
from catchthrow.sim.trace import trace_column
from catchthrow.systems.station import add_station, finger_positions_for_width

# Camera: behind and above the robot, looking along +x towards the launcher,
# so the arm, the ball's arc and the target are all in view.
CAMERA_IN_WORLD_M = np.array([-0.9, -2.3, 1.7])
CAMERA_TARGET_M = np.array([1.1, 0.1, 0.7])


def _column(trace, key, ncols=None):
    """trace[key] as a float array, or None (the trace reader the plots use too)."""
    return trace_column(trace, key, ncols)


def _last_finite_rows(a: np.ndarray) -> np.ndarray:
    """Replace rows with non-finite values by the previous finite row (or the next one at the start)."""
    a = np.array(a, dtype=float, copy=True)
    ok = np.all(np.isfinite(a.reshape(len(a), -1)), axis=1)
    if not np.any(ok):
        return None
    idx = np.where(ok, np.arange(len(a)), -1)
    idx = np.maximum.accumulate(idx)
    idx[idx < 0] = int(np.argmax(ok))
    return a[idx]


def frame_indices(t_s: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """(frame times, trace index per frame): one frame every 1/fps s, the last sample included."""
    t0, t1 = float(t_s[0]), float(t_s[-1])
    n = int(np.floor((t1 - t0) * fps + 1e-9)) + 1
    times = t0 + np.arange(n) / fps
    if times[-1] < t1 - 1e-9:
        times = np.append(times, t1)
    idx = np.clip(np.searchsorted(t_s, times - 1e-9, side="left"), 0, len(t_s) - 1)
    return times, idx


def write_replay_html(scenario: Scenario, trace, out_html, *, fps: float = 30) -> Path:
    """Write a standalone Meshcat HTML replay of `trace` (a trace dict / npz) to `out_html`."""
    if fps <= 0:
        raise ValueError(f"fps must be > 0, got {fps}")
    t_s = _column(trace, "t_s")
    if t_s is None or t_s.ndim != 1:
        raise ValueError("trace has no t_s array; nothing to replay")
    n = len(t_s)
    q = _column(trace, "q_rad", 7)
    ball_p = _column(trace, "ball_p_m", 3)
    width = _column(trace, "wsg_width_m")
    q = _last_finite_rows(q[:n]) if q is not None else None
    ball_p = _last_finite_rows(ball_p[:n]) if ball_p is not None else None
    if width is not None:
        width = _last_finite_rows(width.reshape(-1)[:n, None])
        width = None if width is None else width[:, 0]

    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    plant = station.plant
    meshcat = Meshcat(MeshcatParams(host="localhost", port=0, show_stats_plot=False))
    visualizer = MeshcatVisualizer.AddToBuilder(
        builder,
        station.scene_graph,
        meshcat,
        MeshcatVisualizerParams(publish_period=1.0 / fps, delete_on_initialization_event=False),
    )
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    plant_context = plant.GetMyMutableContextFromRoot(context)
    viz_context = visualizer.GetMyContextFromRoot(context)

    meshcat.SetCameraPose(CAMERA_IN_WORLD_M, CAMERA_TARGET_M)
    if ball_p is not None:
        # The whole ball path as a thin static line, for context.
        path = np.asfortranarray(ball_p[:: max(1, len(ball_p) // 2000)].T)
        meshcat.SetLine("trace/ball_path", path, 2.0, Rgba(0.1, 0.3, 0.9, 1.0))

    half_open = scenario.gripper.open_width_m / 2
    ball_body = station.ball_body
    n_frames = min([n] + [len(a) for a in (q, ball_p, width) if a is not None])
    times, idx = frame_indices(t_s[:n_frames], fps)

    def set_frame(k: int) -> None:
        if q is not None:
            plant.SetPositions(plant_context, station.iiwa, q[k])
        fingers = finger_positions_for_width(width[k]) if width is not None else [half_open] * 2
        plant.SetPositions(plant_context, station.wsg, np.asarray(fingers, dtype=float))
        if ball_p is not None:
            plant.SetFreeBodyPose(plant_context, ball_body, RigidTransform(ball_p[k]))

    # Initial (non-animated) scene: the first frame.
    set_frame(int(idx[0]))
    context.SetTime(0.0)
    visualizer.ForcedPublish(viz_context)

    animation = visualizer.StartRecording(set_transforms_while_recording=False)
    t0 = float(times[0])
    for t, k in zip(times, idx, strict=True):
        set_frame(int(k))
        context.SetTime(float(t - t0))  # the recording starts at 0
        visualizer.ForcedPublish(viz_context)
    visualizer.StopRecording()
    animation.set_autoplay(True)
    animation.set_loop_mode(animation.LoopMode.kLoopRepeat)
    animation.set_repetitions(1000)
    visualizer.PublishRecording()

    out = Path(out_html)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(meshcat.StaticHtml(), encoding="utf-8")
    del diagram, visualizer, meshcat
    return out
