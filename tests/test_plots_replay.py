"""Per-trial figures (catchthrow.reporting.plots) and the Meshcat HTML replay (catchthrow.reporting.replay).

A synthetic but kinematically consistent trial is built here (no simulation):
a smooth iiwa joint motion, the ball point p_GB and its velocity from the MDH
kinematics, the ball on a ballistic arc into the gripper at t_c, held to t_r,
then a ballistic arc to the floor; a SPEC §5 record to match, read as the
typed record (`TrialRecord.from_json`) the figures take.

* every figure is written and is a non-trivial PNG, for a successful trial,
  for a failed one (no catch: t_c null, no release, no landing), with an
  empty trace, and for Figure 5 with a second planner beside it;
* `write_replay_html` writes a standalone HTML file holding the scene and the
  animation (the recording's frames, no server URL needed);
* browser (`-m browser`): headless Chromium loads that file:// page and
  renders the scene — the screenshot is not blank and shows the iiwa's orange.
  Chromium missing: skipped locally, a failure under CI.
"""

from __future__ import annotations

import base64
import dataclasses
import fcntl
import json
import os
import re
import select
import shutil
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from catchthrow.planning.failure import FailureReason
from catchthrow.records import FailureRecord, FsmEntry, TrialRecord
from catchthrow.reporting import motion_figures, plots
from catchthrow.robot import kinematics

G = np.array([0.0, 0.0, -9.81])
BALL_R = 0.035
DT = 0.001
T_C = 0.80
T_R = 1.25
T_END = 2.2
T_DETECT = 0.05
T_STOP = 0.4  # the arm brakes to rest within this after release
MUZZLE = np.array([3.8, 0.55, 1.0])
Q_C = np.array([0.51, 0.01, 0.0, -1.10, 0.0, 0.62, 0.0])  # p_GB ≈ (0.55, 0.31, 0.91) m
Q_R = np.array([0.22, -0.24, 0.0, -1.24, 0.0, 0.84, 0.0])  # p_GB ≈ (0.49, 0.11, 0.91) m
Q_READY = Q_C - np.array([0.25, -0.15, 0.0, 0.30, 0.0, -0.20, 0.0])
V_C = np.array([-0.4, -0.1, -0.2])  # EE moving with the ball at the catch, m/s
V_R = np.array([1.4, -0.15, 1.4])  # release velocity, m/s

# Chromium flags that render Meshcat's WebGL scene headless on a CPU-only box:
# SwiftShader (software GL) must be allowed explicitly since Chromium 120+.
# (Its start-up, which compiles SwiftShader's shaders, costs about 8 CPU-s:
# one browser takes all of a test's screenshots.)
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--window-size=800,600",
    "--use-gl=angle",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
)


ANSWER_TIMEOUT_S = 120.0


class HeadlessChromium:
    """One headless Chromium driven over the DevTools protocol on a pipe
    (`--remote-debugging-pipe`: the browser reads commands on fd 3 and
    answers on fd 4, each a JSON message ending in NUL)."""

    def __init__(self, chromium: str, profile_dir: Path):
        to_browser_r, self._to_browser = os.pipe()
        self._from_browser, from_browser_w = os.pipe()
        # Above fd 4 first: a pipe end may itself be 3 or 4.
        ends = [fcntl.fcntl(fd, fcntl.F_DUPFD_CLOEXEC, 10) for fd in (to_browser_r, from_browser_w)]
        os.close(to_browser_r)
        os.close(from_browser_w)

        def wire():
            os.dup2(ends[0], 3)
            os.dup2(ends[1], 4)

        self.log = profile_dir.with_suffix(".stderr")
        with self.log.open("w") as log:  # a file: a full pipe would stall the browser
            self.proc = subprocess.Popen(
                [chromium, *CHROMIUM_FLAGS, "--remote-debugging-pipe", f"--user-data-dir={profile_dir}", "about:blank"],
                preexec_fn=wire,
                close_fds=False,
                stdout=subprocess.DEVNULL,
                stderr=log,
            )
        for fd in ends:
            os.close(fd)
        self._id, self._buffer, self._session = 0, b"", None

    def _message(self) -> dict:
        deadline = time.monotonic() + ANSWER_TIMEOUT_S
        while b"\0" not in self._buffer:
            ready, _, _ = select.select([self._from_browser], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(self._from_browser, 1 << 20) if ready else None
            if not chunk:
                why = "closed the pipe" if ready else f"sent nothing for {ANSWER_TIMEOUT_S} s"
                raise RuntimeError(f"Chromium {why}:\n{self.log.read_text(errors='replace')[-3000:]}")
            self._buffer += chunk
        message, self._buffer = self._buffer.split(b"\0", 1)
        return json.loads(message)

    def call(self, method: str, **params) -> dict:
        self._id += 1
        message = {"id": self._id, "method": method, "params": params}
        if self._session is not None:
            message["sessionId"] = self._session
        os.write(self._to_browser, json.dumps(message).encode() + b"\0")
        while True:
            answer = self._message()
            if answer.get("id") == self._id:
                if "error" in answer:
                    raise RuntimeError(f"{method}: {answer['error']}")
                return answer["result"]
            # an event: none is waited for

    def open(self, url: str, width: int, height: int, timeout_s: float = 120.0) -> None:
        """A page at `url` in a width × height viewport, loaded."""
        target = self.call("Target.createTarget", url=url)["targetId"]
        self._session = self.call("Target.attachToTarget", targetId=target, flatten=True)["sessionId"]
        self.call("Emulation.setDeviceMetricsOverride", width=width, height=height, deviceScaleFactor=1, mobile=False)
        deadline = time.monotonic() + timeout_s
        while self.call("Runtime.evaluate", expression="document.readyState")["result"]["value"] != "complete":
            assert time.monotonic() < deadline, f"{url} did not load in {timeout_s} s"
            time.sleep(0.05)

    def screenshot(self, out_png: Path) -> Path:
        out_png.write_bytes(base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"]))
        return out_png

    def close(self) -> None:
        if self.proc.poll() is None:
            try:
                self._session = None
                self.call("Browser.close")
                self.proc.wait(timeout=30)
            except (RuntimeError, OSError, subprocess.TimeoutExpired):
                self.proc.kill()
                self.proc.wait()
        os.close(self._to_browser)
        os.close(self._from_browser)


MUZZLE = np.array([3.8, 0.55, 1.0])
T_STOP = 0.4  # the arm brakes to the sinusoid within this after release


def _hermite(t, t0, t1, q0, qd0, q1, qd1):
    """Cubic Hermite q(t), q̇(t) on [t0, t1] (t clipped to it), rows per t."""
    T = t1 - t0
    s = np.clip((t - t0) / T, 0.0, 1.0)[:, None]
    h00, h10, h01, h11 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s, -2 * s**3 + 3 * s**2, s**3 - s**2
    d00, d10, d01, d11 = 6 * s**2 - 6 * s, 3 * s**2 - 4 * s + 1, -6 * s**2 + 6 * s, 3 * s**2 - 2 * s
    q = h00 * q0 + h10 * T * qd0 + h01 * q1 + h11 * T * qd1
    qd = (d00 * q0 + d10 * T * qd0 + d01 * q1 + d11 * T * qd1) / T
    return q, qd


def _arm(t):
    """q(t), q̇(t): rest → catch (q_c, q̇_c) → release (q_r, q̇_r) → rest, cubic Hermite pieces.

    C¹ at every knot (no rest at t_c: the UCT signature), not C² — so |a_EE|
    jumps at t_c and t_r, as in the paper's Figure 8.
    """
    qd_c = np.linalg.pinv(kinematics.translational_jacobian(Q_C)) @ V_C
    qd_r = np.linalg.pinv(kinematics.translational_jacobian(Q_R)) @ V_R
    q_f = Q_R + qd_r * T_STOP / 2
    zero = np.zeros(7)
    pieces = (
        (T_DETECT, T_C, Q_READY, zero, Q_C, qd_c),
        (T_C, T_R, Q_C, qd_c, Q_R, qd_r),
        (T_R, T_R + T_STOP, Q_R, qd_r, q_f, zero),
    )
    q = np.tile(Q_READY, (len(t), 1))
    qd = np.zeros((len(t), 7))
    for t0, t1, *ends in pieces:
        m = t >= t0
        q[m], qd[m] = _hermite(t[m], t0, t1, *ends)
    return q, qd


def synthetic_trial(*, caught: bool = True):
    t = np.round(np.arange(0.0, T_END + DT / 2, DT), 9)
    q, qd = _arm(t)
    ee_p = np.array([kinematics.point_position(qi) for qi in q])
    ee_v = np.array([kinematics.point_velocity(qi, qdi) for qi, qdi in zip(q, qd, strict=True)])
    k_c = int(round(T_C / DT))
    k_r = int(round(T_R / DT))

    # Incoming arc: ballistic from the muzzle at t = 0 into p_GB(t_c) at t_c.
    p_c = ee_p[k_c]
    v0 = (p_c - MUZZLE - 0.5 * G * T_C**2) / T_C
    ball_p = MUZZLE + v0 * t[:, None] + 0.5 * G * t[:, None] ** 2
    ball_v = v0 + G * t[:, None]
    launch_p, launch_v = ball_p[0].copy(), ball_v[0].copy()
    wsg = np.full(len(t), 0.11)
    landing = None
    release = None
    if caught:
        held = slice(k_c, k_r + 1)
        ball_p[held], ball_v[held] = ee_p[held], ee_v[held]
        p_r, v_r = ee_p[k_r].copy(), ee_v[k_r].copy()
        dt_r = (t - T_R)[:, None]
        flight_p = p_r + v_r * dt_r + 0.5 * G * dt_r**2
        flight_v = v_r + G * dt_r
        # Landing: ball centre at z = r (target plane z = 0).
        a, b, c = 0.5 * G[2], v_r[2], p_r[2] - BALL_R
        tau = (-b - np.sqrt(b * b - 4 * a * c)) / (2 * a)
        t_land = T_R + tau
        land_p = p_r + v_r * tau + 0.5 * G * tau**2
        after = t > T_R
        ball_p[after], ball_v[after] = flight_p[after], flight_v[after]
        on_floor = t > t_land
        ball_p[on_floor] = land_p
        ball_v[on_floor] = 0.0
        closing = (t >= T_C) & (t <= T_R)
        wsg[closing] = np.maximum(0.056, 0.11 - (t[closing] - T_C) * 0.42)
        wsg[t > T_R] = np.minimum(0.11, 0.056 + (t[t > T_R] - T_R) * 5.4)
        landing = {"point_m": land_p.tolist(), "t_s": float(t_land)}
        release = {
            "t_r_s": T_R,
            "q_r": q[k_r].tolist(),
            "qd_r": qd[k_r].tolist(),
            "p_r_m": p_r.tolist(),
            "v0_planned_mps": v_r.tolist(),
            "ball_velocity_mps": v_r.tolist(),
        }
        target = land_p + np.array([0.02, -0.01, 0.0])
        target[2] = 0.0
    else:
        # missed: the ball flies past and comes to rest on the floor
        k_floor = int(np.argmax((ball_p[:, 2] < BALL_R) & (t > T_C)))
        ball_p[k_floor:] = ball_p[k_floor] * [1, 1, 0] + [0, 0, BALL_R]
        ball_v[k_floor:] = 0.0
        target = np.array([1.3, 0.0, 0.0])

    trace = {
        "t_s": t,
        "q_rad": q,
        "qd_radps": qd,
        "ee_p_m": ee_p,
        "ee_v_mps": ee_v,
        "ball_p_m": ball_p,
        "ball_v_mps": ball_v,
        "wsg_width_m": wsg,
        "base_height_m": np.array(0.0),
    }
    t_detect = 0.05
    if caught:
        fsm = [
            {"state": "IDLE", "t_s": 0.0},
            {"state": "PRE_GRASP", "t_s": t_detect},
            {"state": "GRASP_SUCCESS", "t_s": T_C},
            {"state": "THROW", "t_s": T_C + 0.0004},
            {"state": "RELEASE", "t_s": T_R},
            {"state": "POST_RELEASE", "t_s": T_R + 0.01},
        ]
        phases = [
            {"name": "PRE_GRASP", "t_start_s": t_detect, "t_end_s": T_C},
            {"name": "THROW", "t_start_s": T_C, "t_end_s": T_R},
            {"name": "RELEASE", "t_start_s": T_R, "t_end_s": T_R + 0.01},
            {"name": "POST_RELEASE", "t_start_s": T_R + 0.01, "t_end_s": landing["t_s"]},
        ]
        err = float(np.hypot(*(np.asarray(landing["point_m"])[:2] - target[:2])))
        failure = None
    else:
        fsm = [
            {"state": "IDLE", "t_s": 0.0},
            {"state": "PRE_GRASP", "t_s": t_detect},
            {"state": "FAILED", "t_s": 0.95},
        ]
        phases = []
        err = None
        failure = {"reason": "perception_latency", "message": "ball passed 0.12 m from the gripper"}
    speed = float(np.linalg.norm(launch_v))
    record = {
        "seed": 7,
        "scenario": "default",
        "planner": "uct",
        "order": "cubic",
        "mode": "kinematic",
        "perception": "ground_truth",
        "launch": {
            "position_m": launch_p.tolist(), "velocity_mps": launch_v.tolist(), "speed_mps": speed,
            "elevation_deg": float(np.degrees(np.arcsin(launch_v[2] / speed))),
            "azimuth_deg": float(np.degrees(np.arctan2(launch_v[1], -launch_v[0]))),
        },
        "fsm": fsm,
        "caught": caught,
        "t_c_s": T_C if caught else None,
        "q_c": q[k_c].tolist() if caught else None,
        "qd_c": qd[k_c].tolist() if caught else None,
        "transition_latency_s": 0.0004 if caught else None,
        "release": release,
        "landing": landing,
        "target_m": target.tolist(),
        "landing_error_m": err,
        "success": caught and err is not None and err <= 0.041,
        "failure": failure,
        "phases": phases,
        "cycle_time_s": (T_R - t_detect) if caught else None,
        "c1_joint_velocity_jump": 1e-12 if caught else None,
        "peak_ee_accel_mps2": 42.0 if caught else None,
        "gamma": 0.6 if caught else None,
        "max_joint_speed_ratio": 0.4,
        "max_torque_ratio": 0.3 if caught else None,
    }
    return TrialRecord.from_json(record), trace


def _assert_png(path: Path, *, min_bytes: int = 15_000, min_colours: int = 50) -> None:
    from PIL import Image

    assert path.exists(), path
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", path
    assert path.stat().st_size > min_bytes, (path, path.stat().st_size)
    with Image.open(path) as im:
        w, h = im.size
        assert w >= 400 and h >= 300, (path, im.size)
        colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
        assert colours is not None and len(colours) >= min_colours, (path, colours and len(colours))


@pytest.fixture(scope="module")
def trial():
    return synthetic_trial(caught=True)


def test_synthetic_trial_is_consistent(trial):
    record, trace = trial
    t = trace["t_s"]
    k_c, k_r = int(round(T_C / DT)), int(round(T_R / DT))
    # caught where the ball is at the gripper; held exactly; lands on the plane
    assert np.linalg.norm(trace["ball_p_m"][k_c] - trace["ee_p_m"][k_c]) < 1e-12
    assert np.allclose(trace["ball_v_mps"][k_c:k_r], trace["ee_v_mps"][k_c:k_r])
    assert abs(record.landing.point_m[2] - BALL_R) < 1e-9
    assert record.success and len(t) == trace["q_rad"].shape[0]
    assert np.all(trace["ee_p_m"][:, 2] > 0.2)


def test_trial_figures_written(trial, tmp_path):
    record, trace = trial
    paths = plots.trial_figures(record, trace, tmp_path / "figs")
    assert [p.name for p in paths] == list(plots.FIGURE_FILES)
    for p in paths:
        _assert_png(p)


def test_figures_from_npz_and_json_roundtrip(trial, tmp_path):
    """The record as read back from JSON and the trace as read back from trace.npz."""
    import json

    record, trace = trial
    np.savez(tmp_path / "trace.npz", **trace)
    rec = TrialRecord.from_json(json.loads(json.dumps(record.to_json_dict())))
    assert rec.to_json_dict() == record.to_json_dict()
    with np.load(tmp_path / "trace.npz") as npz:
        paths = plots.trial_figures(rec, npz, tmp_path / "figs")
    for p in paths:
        _assert_png(p)


def test_figure5_side_by_side(trial, tmp_path):
    record, trace = trial
    other_record = dataclasses.replace(record, planner="sequential", seed=7)
    p = plots.figure5_ee_velocity(record, trace, tmp_path / "f5.png", other=(other_record, trace, "sequential"))
    _assert_png(p)
    from PIL import Image

    with Image.open(p) as im, Image.open(plots.figure5_ee_velocity(record, trace, tmp_path / "f5a.png")) as single:
        assert im.size[0] > 1.5 * single.size[0]


def test_figure4_caption_rest_segment(trial):
    record, _ = trial
    segments = plots.fsm_segments(record)
    assert [s for s, _, _ in segments] == ["IDLE", "PRE_GRASP", "GRASP_SUCCESS", "THROW", "RELEASE", "POST_RELEASE"]
    assert segments[-1][2] == pytest.approx(record.landing.t_s)
    assert "no rest segment" in plots.rest_caption(record, segments)
    fsm = list(record.fsm)
    fsm[3] = FsmEntry(fsm[3].state, T_C + 0.3)
    seq = dataclasses.replace(record, planner="sequential", fsm=tuple(fsm))
    assert "rest segment of 0.300 s" in plots.rest_caption(seq, plots.fsm_segments(seq))


def test_figures_failed_trial(tmp_path):
    """No catch (t_c null, release/landing null): every figure still drawn."""
    record, trace = synthetic_trial(caught=False)
    for p in plots.trial_figures(record, trace, tmp_path / "failed"):
        _assert_png(p, min_colours=20)


def test_figures_no_trace(tmp_path):
    """A sim_error trial with nothing recorded: nulls everywhere, empty/None trace."""
    record = TrialRecord(
        seed=3, scenario="default", planner="uct", order="cubic", mode="kinematic", perception="ground_truth",
        target_m=(1.3, 0.0, 0.0), launch=None, failure=FailureRecord(FailureReason.SIM_ERROR, "boom"),
    )
    assert TrialRecord.from_json(record.to_json_dict()) == record
    assert record.fsm == () and record.t_c_s is None and record.release is None and record.landing is None
    for trace in (None, {}, {"t_s": np.zeros(0), "ee_v_mps": None, "ball_p_m": np.zeros((0, 3))}):
        paths = plots.trial_figures(record, trace, tmp_path / "empty")
        for p in paths:
            _assert_png(p, min_bytes=5_000, min_colours=10)


# ------------------------------------------------------------------ replay


@pytest.fixture(scope="module")
def replay_html(trial, tmp_path_factory):
    from catchthrow.config import load_scenario
    from catchthrow.reporting.replay import write_replay_html

    _, trace = trial
    out = tmp_path_factory.mktemp("replay") / "replay.html"
    t0 = time.perf_counter()
    path = write_replay_html(load_scenario(scenario_name="default"), trace, out, fps=30)
    print(f"write_replay_html: {time.perf_counter() - t0:.2f} s")
    assert path == out
    return path


def _meshcat_commands(html: str) -> list[bytes]:
    """The msgpack command payloads the static page feeds to the viewer (base64 data: URLs)."""
    import base64

    payloads = re.findall(r"data:application/octet-binary;base64,([A-Za-z0-9+/=]+)", html)
    return [base64.b64decode(p) for p in payloads]


def test_replay_html_contains_recording(replay_html, trial):
    _, trace = trial
    html = replay_html.read_text(encoding="utf-8")
    assert "<html" in html[:1000].lower()
    assert "MeshCat.Viewer" in html or "new MeshCat" in html  # the viewer is inlined
    assert len(html) > 500_000
    # standalone: no <script src=...> to fetch, no websocket to connect to
    assert not re.search(r"<script[^>]*\bsrc=", html)
    commands = _meshcat_commands(html)
    assert commands, "no embedded Meshcat commands"
    scene = b"".join(c for c in commands if b"set_object" in c)
    for name in (b"iiwa14", b"wsg50", b"tennis_ball"):
        assert name in scene, name
    animations = [c for c in commands if b"set_animation" in c]
    assert len(animations) == 1
    anim = animations[0]
    n_frames = int(round((trace["t_s"][-1] - trace["t_s"][0]) * 30)) + 1
    assert b"/drake/visualizer/tennis_ball/ball" in anim
    assert b"/drake/visualizer/iiwa14/iiwa_link_7" in anim
    assert b"/drake/visualizer/wsg50/left_finger" in anim
    # a position and a quaternion keyframe per frame for each of >= 10 moving bodies
    assert anim.count(b"\xa4time") >= 2 * 10 * n_frames
    assert b"\xa4play\xc3" in anim  # autoplay: true


def test_replay_rejects_empty_trace(tmp_path):
    from catchthrow.config import load_scenario
    from catchthrow.reporting.replay import write_replay_html

    with pytest.raises(ValueError, match="t_s"):
        write_replay_html(load_scenario(scenario_name="default"), {}, tmp_path / "x.html")


def _chromium() -> str | None:
    for candidate in ("/usr/bin/chromium", shutil.which("chromium"), shutil.which("chromium-browser")):
        if candidate and os.path.exists(candidate):
            return candidate
    return None


def _rgb(png: Path) -> np.ndarray:
    from PIL import Image

    with Image.open(png) as im:
        return np.asarray(im.convert("RGB"), dtype=int)


def _iiwa_orange(rgb: np.ndarray) -> np.ndarray:
    """The iiwa's orange links (1.0, 0.42, 0.04 lit): strongly red, mid green, little blue."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return (r > 150) & (g > 40) & (g < 0.75 * r) & (b < 0.45 * g + 20) & (r - b > 100)


SCENE_TIMEOUT_S = 90.0


@pytest.mark.browser
@pytest.mark.parametrize(
    # The real trial's replay comes from conftest's `cli_trial_300`: on the xdist worker that makes it (conftest).
    "source", ["synthetic", pytest.param("trial_command_seed_300", marks=pytest.mark.xdist_group("cli_trial_300"))]
)
def test_replay_renders_in_headless_chromium(source, request, tmp_path):
    """The synthetic trial's replay, and the one `catchthrow trial --seed 300
    --html` wrote from a real simulated trial."""
    chromium = _chromium()
    if chromium is None:
        if "CI" in os.environ:
            pytest.fail("chromium not found at /usr/bin/chromium (required under CI)")
        pytest.skip("chromium not installed (install with apt-get install chromium)")
    if source == "synthetic":
        replay_html = request.getfixturevalue("replay_html")
    else:
        replay_html = request.getfixturevalue("cli_trial_300") / "replay.html"

    # The page loads, then the viewer builds the scene from the embedded
    # commands (its meshes decode asynchronously: seconds when the machine is
    # busy). The first shot is the first, at 0.5 s intervals, to show the
    # iiwa; then three later ones. The replay loops with the trial's own
    # period (~1.7 s for a real one), so a single later instant can land
    # close to the same phase: take three.
    browser = HeadlessChromium(chromium, tmp_path / "profile")
    try:
        t0 = time.perf_counter()
        browser.open(replay_html.resolve().as_uri(), 800, 600)
        deadline = time.monotonic() + SCENE_TIMEOUT_S
        while True:
            a = _rgb(browser.screenshot(tmp_path / "replay.png"))
            orange_px = int(_iiwa_orange(a).sum())
            if orange_px > 300 or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        later_shots = []
        for k, pause_s in enumerate((0.4, 0.4, 0.7)):
            time.sleep(pause_s)
            later_shots.append(_rgb(browser.screenshot(tmp_path / f"later_{k}.png")))
        print(f"chromium: {time.perf_counter() - t0:.2f} s")
    finally:
        browser.close()
    assert a.shape == (600, 800, 3)
    assert orange_px > 300, f"no iiwa orange in the screenshot ({orange_px} px) {SCENE_TIMEOUT_S} s after the page loaded"
    colours = np.unique(a.reshape(-1, 3), axis=0, return_counts=True)[1]
    assert len(colours) > 200, f"blank-looking screenshot: {len(colours)} colours"
    # not a single flat colour: the most common colour covers under 90 % of the frame
    assert colours.max() < 0.9 * a.shape[0] * a.shape[1]
    # the animation plays: later the arm and ball have moved.
    changed = [int((np.abs(later - a).max(axis=2) > 40).sum()) for later in later_shots]
    assert max(changed) > 200, f"the replay did not animate ({changed} px changed)"


def _capture_figures(monkeypatch) -> list:
    """Keep every Figure the EE-velocity figures save (still written to disk)."""
    figures = []
    save = motion_figures.save

    def keep(fig, out_png):
        figures.append(fig)
        return save(fig, out_png)

    monkeypatch.setattr(motion_figures, "save", keep)
    return figures


def _velocity_lines(ax) -> dict:
    """{label: (x, y)} of the labelled data lines (not the t_c / t_r markers)."""
    return {
        line.get_label(): (np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float))
        for line in ax.get_lines()
        if not line.get_label().startswith(("$t_c$", "$t_r$", "_"))
    }


def _assert_panel_shows_ee_velocity(ax, trace):
    """The panel's v_x, v_y, v_z and |v| lines are the trace's EE velocity, sample for sample."""
    t, ee = trace["t_s"], np.asarray(trace["ee_v_mps"])
    lines = _velocity_lines(ax)
    assert set(lines) == {"$v_x$", "$v_y$", "$v_z$", "$|v|$"}
    for i, name in enumerate(("$v_x$", "$v_y$", "$v_z$")):
        x, y = lines[name]
        np.testing.assert_allclose(x, t)
        np.testing.assert_allclose(y, ee[:, i], atol=1e-12)
    x, y = lines["$|v|$"]
    np.testing.assert_allclose(x, t)
    np.testing.assert_allclose(y, np.linalg.norm(ee, axis=1), atol=1e-12)
    assert ax.get_ylabel() == "EE velocity [m/s]"


def test_figure5_plots_the_ee_velocity_not_the_balls(trial, tmp_path, monkeypatch):
    record, trace = trial
    ee, ball = np.asarray(trace["ee_v_mps"]), np.asarray(trace["ball_v_mps"])
    # The premise: outside the held interval the two differ clearly, on every axis and in |v|.
    assert np.all(np.max(np.abs(ee - ball), axis=0) > 0.5)
    assert np.max(np.abs(np.linalg.norm(ee, axis=1) - np.linalg.norm(ball, axis=1))) > 3.0
    figures = _capture_figures(monkeypatch)
    plots.figure5_ee_velocity(record, trace, tmp_path / "f5.png")
    assert len(figures) == 1
    (ax,) = figures[0].axes
    _assert_panel_shows_ee_velocity(ax, trace)
    # Vertical lines at t_c and t_r.
    markers = [line for line in ax.get_lines() if line.get_label().startswith(("$t_c$", "$t_r$"))]
    assert sorted(float(np.asarray(m.get_xdata(), float)[0]) for m in markers) == pytest.approx([T_C, T_R])


def test_figure5_side_by_side_plots_each_trials_own_ee_velocity(trial, tmp_path, monkeypatch):
    record, trace = trial
    other_record, other_trace = synthetic_trial(caught=False)
    # Another trial's arm: slower and offset, so neither panel can pass for the other.
    other_trace = dict(other_trace, ee_v_mps=0.6 * np.asarray(other_trace["ee_v_mps"]) + [0.3, -0.2, 0.25])
    figures = _capture_figures(monkeypatch)
    plots.figure5_ee_velocity(record, trace, tmp_path / "f5.png", other=(other_record, other_trace, "other"))
    left, right = figures[0].axes
    _assert_panel_shows_ee_velocity(left, trace)
    _assert_panel_shows_ee_velocity(right, other_trace)
