"""Where the held ball sits, by the catch's palm tilt, from dynamic runs (docs/fidelity.md).

Usage: python scripts/reproduce/hold_by_tilt.py RUN_DIR [RUN_DIR ...]

For each run and each `catch_approach_tilt_deg`: the catches, the share held
within 10 mm of p_GB (`hold_offset_mm`), the median and largest offset, and
the ball's direction of arrival relative to the hand just before first
contact, in the gripper frame G (x: the fingers' travel, y: along the
fingers, out of the palm; z: the pads' height), averaged over the catches.
The arrival is read from each trial's trace: the last samples before the
ball's speed relative to the hand falls below 0.8 of the recorded relative
speed at first contact.
"""

import sys

import numpy as np

from catchthrow.reporting.markdown import markdown_table
from catchthrow.robot.kinematics import gripper_pose
from catchthrow.runner.rundir import RunDir

BEFORE_CONTACT_SAMPLES = 4  # trace samples before the drop in relative speed (0.5 ms each)


def arrival_in_G(run: RunDir, record) -> np.ndarray | None:
    """Unit vector from the hand towards where the ball comes from, in G, just before contact."""
    trace = run.load_trace(record)
    speed_at_contact = record.contact_metrics.contact_relative_speed_mps
    if trace is None or speed_at_contact is None:
        return None
    v_rel = trace["ball_v_mps"] - trace["ee_v_mps"]
    speed = np.linalg.norm(v_rel, axis=1)
    k = int(np.searchsorted(trace["t_s"], record.t_c_s))
    while k > 0 and speed[k] < 0.8 * speed_at_contact:
        k -= 1
    k = max(k - BEFORE_CONTACT_SAMPLES, 0)
    R_0G = gripper_pose(trace["q_rad"][k])[:3, :3]
    return R_0G.T @ (-v_rel[k] / speed[k])


def main(paths: list[str]) -> None:
    rows = []
    for path in paths:
        run = RunDir(path)
        by_tilt: dict[float, list] = {}
        for r in run.trial_records():
            c, tilt = r.contact_metrics, r.perception_metrics and r.perception_metrics.catch_approach_tilt_deg
            if c is None or c.hold_offset_mm is None or tilt is None:
                continue
            by_tilt.setdefault(round(tilt, 3), []).append(r)
        for tilt, records in sorted(by_tilt.items()):
            offsets = np.array([np.linalg.norm(r.contact_metrics.hold_offset_mm) for r in records])
            arrivals = [a for r in records if (a := arrival_in_G(run, r)) is not None]
            mean = np.mean(arrivals, axis=0) if arrivals else None
            rows.append([
                path, f"{tilt:+.0f}°", str(len(records)), f"{np.mean(offsets <= 10.0):.0%}",
                f"{np.median(offsets):.1f} / {offsets.max():.1f} mm",
                "—" if mean is None else f"({mean[0]:+.2f}, {mean[1]:+.2f}, {mean[2]:+.2f})",
                "—" if mean is None else f"{np.mean([abs(a[0]) for a in arrivals]):.2f} / "
                f"{np.mean([abs(a[2]) for a in arrivals]):.2f}",
            ])
    print("\n".join(markdown_table(
        ["run", "tilt", "catches", "within 10 mm", "offset median / max", "arrival in G (x, y, z), mean",
         "|x| / |z| of the arrival, mean"],
        rows,
    )))


if __name__ == "__main__":
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    main(sys.argv[1:])
