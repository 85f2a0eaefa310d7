"""Perception throughput: frames per second for rendering and for the whole
camera chain, in one run.

Usage: python benchmarks/perception_fps.py [--frames 60] [--scenario_name default]

Renders the default scene with the ball at points along the nominal flight
(so each frame differs), timing per frame: colour render, depth render,
`DepthImageToPointCloud`, and segmentation + sphere fit (the tracker's own
work); prints p50 / p99 and frames per second, at the scenario's resolution
and at 320×240. The first frame (renderer warm-up) is excluded.
"""

import argparse
import time

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder

from catchthrow.config import load_scenario, with_overrides
from catchthrow.config.launcher import nominal_launch
from catchthrow.perception import ball_estimation as perception
from catchthrow.systems.camera import add_camera
from catchthrow.systems.station import add_station


def time_chain(scenario, frames: int) -> dict:
    builder = DiagramBuilder()
    station = add_station(builder, scenario)
    camera = add_camera(builder, station.scene_graph, scenario.perception)
    diagram = builder.Build()
    ctx = diagram.CreateDefaultContext()
    plant_ctx = station.plant.GetMyMutableContextFromRoot(ctx)
    sensor_ctx = camera.sensor.GetMyContextFromRoot(ctx)
    cloud_ctx = camera.to_point_cloud.GetMyContextFromRoot(ctx)
    launch = nominal_launch(scenario)
    P = scenario.perception
    out = {k: [] for k in ("colour", "depth", "cloud", "fit", "chain")}
    for k in range(frames + 1):
        t = 0.6 * k / frames
        p = launch.position_m + launch.velocity_mps * t + 0.5 * np.array([0, 0, -9.81]) * t * t
        station.plant.SetFreeBodyPose(plant_ctx, station.ball_body, RigidTransform(p))
        t0 = time.perf_counter()
        camera.sensor.color_image_output_port().Eval(sensor_ctx)
        t1 = time.perf_counter()
        camera.sensor.depth_image_32F_output_port().Eval(sensor_ctx)
        t2 = time.perf_counter()
        cloud = camera.to_point_cloud.point_cloud_output_port().Eval(cloud_ctx)
        t3 = time.perf_counter()
        xyz, rgb = cloud.xyzs(), cloud.rgbs()
        mask = perception.segment_ball(xyz, rgb)
        if mask.sum() >= perception.MIN_BALL_POINTS:
            perception.fit_sphere_center(xyz[:, mask], P.camera_position_m, scenario.ball.radius_m)
        t4 = time.perf_counter()
        if k == 0:
            continue
        out["colour"].append(t1 - t0)
        out["depth"].append(t2 - t1)
        out["cloud"].append(t3 - t2)
        out["fit"].append(t4 - t3)
        out["chain"].append(t4 - t0)
    return {k: np.array(v) * 1e3 for k, v in out.items()}


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--scenario_name", default="default")
    args = ap.parse_args()
    base = load_scenario(scenario_name=args.scenario_name)
    sizes = [(base.perception.width_px, base.perception.height_px), (320, 240)]
    print(f"scenario {base.name}, {args.frames} frames per resolution (warm-up frame excluded)")
    print(f"{'resolution':<11} {'stage':<34} {'p50 ms':>8} {'p99 ms':>8} {'fps (p50)':>10}")
    for w, h in sizes:
        scenario = with_overrides(base, perception={"width_px": w, "height_px": h})
        times = time_chain(scenario, args.frames)
        labels = {
            "colour": "colour render (RenderEngineVtk)",
            "depth": "depth render",
            "cloud": "DepthImageToPointCloud",
            "fit": "segmentation + sphere fit",
            "chain": "whole chain",
        }
        for key, label in labels.items():
            t = times[key]
            p50, p99 = np.percentile(t, 50), np.percentile(t, 99)
            print(f"{w}x{h:<7} {label:<34} {p50:>8.2f} {p99:>8.2f} {1000 / p50:>10.1f}")
    print(f"(the tracker processes {base.perception.frame_rate_hz:.0f} frames per simulated second while the ball flies)")


if __name__ == "__main__":
    main()
