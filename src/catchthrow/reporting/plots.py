"""Per-trial figures (paper §6, Figures 4–8) from a trial record and trace.

Everything here reads only a SPEC §5 record dict and a trace dict (the arrays
of ``trace.npz``); nothing runs a simulation. Figures are drawn with
matplotlib's Agg canvas on `matplotlib.figure.Figure` objects (no pyplot
global state, safe in worker processes and threads).

* `figure4_fsm_timeline`: one horizontal bar per FSM state, with durations.
* `figure5_ee_velocity`: EE velocity components and |v| through t_c and t_r,
  optionally beside a second planner's trial.
* `figure6_paths_3d`: ball path (pre-catch / held / free flight), EE path,
  target.
* `figure7_ee_vs_ball_velocity`: EE vs ball velocity per axis, the held
  window shaded.
* `figure8_ee_acceleration`: |a_EE| from finite differences of ``ee_v_mps``
  (`catchthrow.sim.trace.ee_acceleration_mps2`, as the record's peak).
* `trial_figures`: all five into a directory.

A failed trial (no catch, no release, no landing, missing arrays) draws what
exists and says what is missing; no function raises on absent data.
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # headless: never pick an interactive backend

import numpy as np  # noqa: E402
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from catchthrow.sim.trace import ee_acceleration_mps2, trace_column  # noqa: E402

FSM_STATES = ("IDLE", "PRE_GRASP", "GRASP_SUCCESS", "THROW", "RELEASE", "POST_RELEASE", "FAILED")
STATE_COLOURS = {
    "IDLE": "#9e9e9e",
    "PRE_GRASP": "#1f77b4",
    "GRASP_SUCCESS": "#d62728",
    "THROW": "#ff7f0e",
    "RELEASE": "#9467bd",
    "POST_RELEASE": "#2ca02c",
    "FAILED": "#000000",
    "REST": "#8c564b",
}
COMPONENT_COLOURS = ("#d62728", "#2ca02c", "#1f77b4", "#000000")  # vx, vy, vz, |v|
FIGURE_FILES = ("fig4_fsm.png", "fig5_ee_velocity.png", "fig6_paths_3d.png", "fig7_ee_vs_ball.png", "fig8_accel.png")
DPI = 110


# ----------------------------------------------------------------- helpers


def _num(x) -> float | None:
    """A finite float, or None."""
    if x is None:
        return None
    try:
        v = float(np.asarray(x, dtype=float).reshape(-1)[0]) if np.ndim(x) else float(x)
    except (TypeError, ValueError, IndexError):
        return None
    return v if math.isfinite(v) else None


def _arr(trace, key: str, ncols: int | None = None) -> np.ndarray | None:
    """trace[key] as a float array (N,) or (N, ncols), or None if absent/malformed."""
    return trace_column(trace, key, ncols)


def _series(trace, key: str, ncols: int | None = None):
    """(t, values) with matching lengths, or (None, None)."""
    t = _arr(trace, "t_s")
    v = _arr(trace, key, ncols)
    if t is None or v is None:
        return None, None
    n = min(len(t), len(v))
    if n == 0:
        return None, None
    return t[:n], v[:n]


def _vec(x, n: int = 3) -> np.ndarray | None:
    if x is None:
        return None
    try:
        a = np.asarray(x, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        return None
    if a.size != n or not np.all(np.isfinite(a)):
        return None
    return a


def _get(d, *keys):
    """Nested dict lookup that tolerates None / missing levels."""
    for k in keys:
        if not isinstance(d, dict):
            return None
        d = d.get(k)
    return d


def t_catch(record) -> float | None:
    return _num(_get(record, "t_c_s"))


def t_release(record) -> float | None:
    return _num(_get(record, "release", "t_r_s"))


def t_landing(record) -> float | None:
    return _num(_get(record, "landing", "t_s"))


def _label(record, name: str | None = None) -> str:
    planner = name or _get(record, "planner") or "?"
    seed = _get(record, "seed")
    bits = [str(planner)]
    if seed is not None:
        bits.append(f"seed {seed}")
    status = _status(record)
    if status:
        bits.append(status)
    return ", ".join(bits)


def _status(record) -> str:
    if not isinstance(record, dict):
        return ""
    failure = record.get("failure")
    if isinstance(failure, dict) and failure.get("reason"):
        return f"FAILED: {failure['reason']}"
    if record.get("success"):
        return "success"
    return ""


def _new_figure(figsize) -> Figure:
    fig = Figure(figsize=figsize, dpi=DPI)
    FigureCanvasAgg(fig)
    return fig


def _save(fig: Figure, out_png) -> Path:
    out = Path(out_png)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=DPI)
    return out


def _legend(ax, **kw) -> None:
    """A legend only if something is labelled (no warning on an empty trial)."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(**kw)


def _no_data(ax, what: str) -> None:
    ax.text(
        0.5, 0.5, f"no {what} in this trial", transform=ax.transAxes, ha="center", va="center", color="0.4", fontsize=11
    )


def _event_lines(ax, record, *, with_labels: bool = True) -> None:
    """Vertical lines at t_c (GRASP_SUCCESS) and t_r (release)."""
    for t, name, style in ((t_catch(record), "$t_c$", "--"), (t_release(record), "$t_r$", ":")):
        if t is None:
            continue
        ax.axvline(t, color="0.25", ls=style, lw=1.2, label=f"{name} = {t:.3f} s" if with_labels else None)


# --------------------------------------------------------------- figure 4


def fsm_segments(record, t_end_s: float | None = None) -> list[tuple[str, float, float]]:
    """[(state, t_enter_s, t_exit_s)] from the record's FSM log.

    Each state lasts until the next entry; the last one ends at `t_end_s`, or
    the landing time, or the end of the last recorded phase (whichever is
    given first and later than its entry), else it is drawn zero-length.
    """
    log = []
    for entry in _get(record, "fsm") or []:
        state = _get(entry, "state")
        t = _num(_get(entry, "t_s"))
        if state is not None and t is not None:
            log.append((str(state), t))
    if not log:
        return []
    ends = [t_end_s, t_landing(record)]
    for phase in _get(record, "phases") or []:
        ends.append(_num(_get(phase, "t_end_s")))
    last_t = log[-1][1]
    end = next((e for e in ends if e is not None and e > last_t), last_t)
    segments = []
    for i, (state, t) in enumerate(log):
        t_next = log[i + 1][1] if i + 1 < len(log) else end
        segments.append((state, t, max(t_next, t)))
    return segments


def _rest_caption(record, segments) -> str:
    planner = str(_get(record, "planner") or "")
    entries = {s: a for s, a, _ in segments}
    rest = None
    for phase in _get(record, "phases") or []:
        if str(_get(phase, "name") or "").upper() in ("REST", "SEQUENTIAL_REST"):
            a, b = _num(_get(phase, "t_start_s")), _num(_get(phase, "t_end_s"))
            if a is not None and b is not None:
                rest = (rest or 0.0) + (b - a)
    if "GRASP_SUCCESS" in entries and "THROW" in entries:
        gap = entries["THROW"] - entries["GRASP_SUCCESS"]
        if planner == "uct":
            return (
                f"UCT: no rest segment between GRASP_SUCCESS and THROW — the throw starts at $t_c$ "
                f"(GRASP_SUCCESS → THROW in {gap * 1e3:.1f} ms)."
            )
        rest = gap if rest is None else rest
        return f"{planner or 'planner'}: rest segment of {rest:.3f} s between GRASP_SUCCESS and THROW."
    if "GRASP_SUCCESS" not in entries:
        return "No GRASP_SUCCESS in this trial (ball not caught)."
    return "GRASP_SUCCESS reached but no THROW (throw rejected)."


def figure4_fsm_timeline(record, out_png) -> Path:
    """Horizontal bar per FSM state (Gantt) with its duration; caption on the rest segment."""
    segments = fsm_segments(record)
    fig = _new_figure((9.0, 4.2))
    ax = fig.add_subplot(1, 1, 1)
    present = [s for s in FSM_STATES if any(seg[0] == s for seg in segments)]
    present += [s for s, _, _ in segments if s not in present]
    rows = {s: i for i, s in enumerate(present)}
    if not segments:
        _no_data(ax, "FSM log")
    t_max = max((b for _, _, b in segments), default=1.0)
    t_min = min((a for _, a, _ in segments), default=0.0)
    span = max(t_max - t_min, 1e-6)
    for i, (state, a, b) in enumerate(segments):
        y = rows[state]
        width = b - a
        if state == "FAILED" and i == len(segments) - 1:
            reason = _get(record, "failure", "reason") or "failed"
            ax.plot([a], [y], marker="X", color="black", ms=10)
            ax.text(a + span * 0.01, y, f"  t = {a:.3f} s: {reason}", va="center", ha="left", fontsize=8)
            continue
        ax.barh(
            y,
            max(width, span * 0.002),
            left=a,
            height=0.6,
            color=STATE_COLOURS.get(state, "#7f7f7f"),
            edgecolor="black",
            lw=0.6,
        )
        text = f"{width * 1e3:.1f} ms" if width < 0.1 else f"{width:.3f} s"
        inside = width > span * 0.12
        ax.text(
            a + width / 2 if inside else b + span * 0.01,
            y,
            text,
            va="center",
            ha="center" if inside else "left",
            fontsize=8,
            color="white" if inside else "black",
        )
    ax.set_yticks(range(len(present)), present)
    ax.invert_yaxis()
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("FSM state")
    ax.set_xlim(t_min - 0.02 * span, t_max + 0.3 * span)
    ax.grid(axis="x", alpha=0.3)
    _event_lines(ax, record, with_labels=False)
    cycle = _num(_get(record, "cycle_time_s"))
    title = f"Figure 4 — FSM phase timeline ({_label(record)})"
    if cycle is not None:
        title += f"\ncycle time (PRE_GRASP → release) = {cycle:.3f} s"
    ax.set_title(title, fontsize=10)
    fig.text(0.01, 0.01, _rest_caption(record, segments), fontsize=8.5, style="italic", ha="left", va="bottom")
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return _save(fig, out_png)


# --------------------------------------------------------------- figure 5


def _velocity_panel(ax, record, trace, label: str | None) -> None:
    t, v = _series(trace, "ee_v_mps", 3)
    if t is None:
        _no_data(ax, "EE velocity trace")
    else:
        for i, name in enumerate(("$v_x$", "$v_y$", "$v_z$")):
            ax.plot(t, v[:, i], color=COMPONENT_COLOURS[i], lw=1.2, label=name)
        ax.plot(t, np.linalg.norm(v, axis=1), color=COMPONENT_COLOURS[3], lw=1.6, label="$|v|$")
    _event_lines(ax, record)
    jump = _num(_get(record, "c1_joint_velocity_jump"))
    title = label or _label(record)
    if jump is not None:
        title += f"\nC¹ jump max|q̇(t_c⁺) − q̇(t_c⁻)| = {jump:.2e} rad/s"
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("EE velocity [m/s]")
    ax.grid(alpha=0.3)
    _legend(ax, fontsize=8, loc="best")


def figure5_ee_velocity(record, trace, out_png, *, other=None) -> Path:
    """EE velocity components and |v| vs time, lines at t_c and t_r.

    `other` = (record, trace, label) of a second trial (e.g. the sequential
    planner on the same seed) drawn beside it with the same y scale.
    """
    ncols = 2 if other is not None else 1
    fig = _new_figure((6.5 * ncols, 4.6))
    axes = [fig.add_subplot(1, ncols, 1)]
    if other is not None:
        axes.append(fig.add_subplot(1, ncols, 2, sharey=axes[0]))
    _velocity_panel(axes[0], record, trace, None)
    if other is not None:
        o_record, o_trace, o_label = (tuple(other) + (None, None, None))[:3]
        _velocity_panel(axes[1], o_record, o_trace, _label(o_record, o_label))
    fig.suptitle(
        "Figure 5 — end-effector Cartesian velocity through GRASP_SUCCESS ($t_c$) and release ($t_r$)", fontsize=10
    )
    fig.tight_layout()
    return _save(fig, out_png)


# --------------------------------------------------------------- figure 6


def _split_by_time(t, p, t_c, t_r, t_land):
    """Masks for pre-catch / held / free flight (until landing) / after landing."""
    n = len(t)
    pre = np.ones(n, bool)
    held = np.zeros(n, bool)
    free = np.zeros(n, bool)
    after = np.zeros(n, bool)
    if t_c is not None:
        pre = t <= t_c
        if t_r is not None:
            held = (t >= t_c) & (t <= t_r)
            free = t >= t_r
        else:
            held = t >= t_c
    if t_land is not None and np.any(free):
        after = free & (t > t_land)
        free = free & (t <= t_land)
    return pre, held, free, after


def figure6_paths_3d(record, trace, out_png) -> Path:
    """3-D paths: ball pre-catch (blue), catch→release (orange), free flight (green); EE dashed; target."""
    fig = _new_figure((8.0, 6.6))
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    t_c, t_r, t_land = t_catch(record), t_release(record), t_landing(record)
    points = []
    t, ball = _series(trace, "ball_p_m", 3)
    if t is not None:
        pre, held, free, after = _split_by_time(t, ball, t_c, t_r, t_land)
        for mask, colour, name, kw in (
            (pre, "#1f77b4", "ball: pre-catch arc" if t_c is not None else "ball (not caught)", {}),
            (held, "#ff7f0e", "ball: catch → release (held)", {"lw": 2.6}),
            (free, "#2ca02c", "ball: free flight", {}),
            (after, "#2ca02c", "ball: after landing", {"alpha": 0.3}),
        ):
            if np.any(mask):
                seg = ball[mask]
                ax.plot(
                    seg[:, 0],
                    seg[:, 1],
                    seg[:, 2],
                    color=colour,
                    label=name,
                    lw=kw.get("lw", 1.8),
                    alpha=kw.get("alpha", 1.0),
                )
                points.append(seg)
    t_e, ee = _series(trace, "ee_p_m", 3)
    if t_e is not None:
        ax.plot(ee[:, 0], ee[:, 1], ee[:, 2], color="black", ls="--", lw=1.1, label="EE ball point $p_{GB}$")
        points.append(ee)
    if t is None and t_e is None:
        ax.text2D(0.5, 0.5, "no position trace in this trial", transform=ax.transAxes, ha="center", color="0.4")

    target = _vec(_get(record, "target_m"))
    markers = (
        (_vec(_get(record, "launch", "position_m")), "k", "^", "launch (muzzle)"),
        (_vec(_get(record, "release", "p_r_m")), "#ff7f0e", "o", "release $p_r$"),
        (_vec(_get(record, "landing", "point_m")), "#2ca02c", "v", "landing"),
        (target, "red", "X", "target"),
    )
    for p, colour, marker, name in markers:
        if p is None:
            continue
        ax.scatter(
            [p[0]],
            [p[1]],
            [p[2]],
            color=colour,
            marker=marker,
            s=70 if marker == "X" else 40,
            label=name,
            depthshade=False,
        )
        points.append(p[None, :])
    if target is not None:
        tol = _num(_get(record, "tolerance_m")) or 0.041
        a = np.linspace(0, 2 * np.pi, 60)
        ax.plot(
            target[0] + tol * np.cos(a), target[1] + tol * np.sin(a), np.full_like(a, target[2]), color="red", lw=1.0
        )
    base_h = _num(_arr(trace, "base_height_m"))
    base = np.array([0.0, 0.0, base_h or 0.0])
    ax.scatter([0], [0], [base[2]], color="0.3", marker="s", s=40, label="robot base", depthshade=False)
    points.append(base[None, :])

    allp = np.vstack([p[np.all(np.isfinite(p), axis=1)] for p in points])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    lo[2] = min(lo[2], 0.0)
    # equal scale on all axes, but no axis thinner than 1/4 of the longest
    rng = np.maximum(hi - lo, 0.2)
    rng = np.maximum(rng, 0.25 * rng.max())
    mid = (hi + lo) / 2
    mid[2] = lo[2] + rng[2] / 2
    ax.set_xlim(mid[0] - 0.55 * rng[0], mid[0] + 0.55 * rng[0])
    ax.set_ylim(mid[1] - 0.55 * rng[1], mid[1] + 0.55 * rng[1])
    ax.set_zlim(lo[2], lo[2] + 1.05 * rng[2])
    ax.set_box_aspect(tuple(rng))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.view_init(elev=22, azim=-60)
    title = f"Figure 6 — ball and EE paths ({_label(record)})"
    err = _num(_get(record, "landing_error_m"))
    if err is not None:
        title += f"\nlanding error = {err * 1e3:.1f} mm"
    ax.set_title(title, fontsize=10)
    _legend(ax, fontsize=7.5, loc="upper left")
    fig.tight_layout()
    return _save(fig, out_png)


# --------------------------------------------------------------- figure 7


def held_velocity_mismatch(record, trace):
    """(max, mean |v_ball − v_EE| in m/s, mean / mean |v_EE|) over the open interval (t_c, t_r), or None.

    The end samples are left out: at t_c the ball still has its incoming
    velocity, and from t_r on it is free.
    """
    t_e, ee = _series(trace, "ee_v_mps", 3)
    t_b, ball = _series(trace, "ball_v_mps", 3)
    t_c, t_r = t_catch(record), t_release(record)
    if t_e is None or t_b is None or t_c is None or t_r is None:
        return None
    n = min(len(t_e), len(t_b))
    w = (t_e[:n] > t_c) & (t_e[:n] < t_r)
    diff = np.linalg.norm(ball[:n][w] - ee[:n][w], axis=1)
    speed = np.linalg.norm(ee[:n][w], axis=1)
    ok = np.isfinite(diff) & np.isfinite(speed)
    if not np.any(ok):
        return None
    d_mean = float(np.mean(diff[ok]))
    return float(np.max(diff[ok])), d_mean, d_mean / max(float(np.mean(speed[ok])), 1e-9)


def figure7_ee_vs_ball_velocity(record, trace, out_png) -> Path:
    """vx, vy, vz of the EE vs the ball; the catch→release window shaded."""
    fig = _new_figure((8.0, 7.2))
    axes = [fig.add_subplot(3, 1, 1)]
    axes += [fig.add_subplot(3, 1, i, sharex=axes[0]) for i in (2, 3)]
    t_e, ee = _series(trace, "ee_v_mps", 3)
    t_b, ball = _series(trace, "ball_v_mps", 3)
    t_c, t_r = t_catch(record), t_release(record)
    for i, (ax, name) in enumerate(zip(axes, ("x", "y", "z"), strict=True)):
        if t_e is not None:
            ax.plot(t_e, ee[:, i], color="black", lw=1.4, label=f"EE $v_{name}$")
        if t_b is not None:
            ax.plot(t_b, ball[:, i], color="#1f77b4", lw=1.2, ls="--", label=f"ball $v_{name}$")
        if t_e is None and t_b is None:
            _no_data(ax, "velocity trace")
        if t_c is not None and t_r is not None:
            ax.axvspan(t_c, t_r, color="gold", alpha=0.3, label="catch → release" if i == 0 else None)
        _event_lines(ax, record, with_labels=i == 0)
        ax.set_ylabel(f"$v_{name}$ [m/s]")
        ax.grid(alpha=0.3)
    _legend(axes[0], fontsize=8, loc="best", ncol=2)
    axes[-1].set_xlabel("time t [s]")
    title = f"Figure 7 — EE vs ball velocity ({_label(record)})"
    stats = held_velocity_mismatch(record, trace)
    if stats is not None:
        d_max, d_mean, rel = stats
        title += (
            f"\nheld window ($t_c$, $t_r$): |$v_{{ball}} - v_{{EE}}$| max {d_max:.3f} m/s, mean {d_mean:.3f} m/s "
            f"({100 * rel:.1f} % of mean |$v_{{EE}}$|)"
        )
    axes[0].set_title(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, out_png)


# --------------------------------------------------------------- figure 8


def ee_acceleration(trace):
    """(t, |a_EE|) from finite differences of ee_v_mps over each step, or (None, None).

    The same function gives the record's `peak_ee_accel_mps2` (sim/trace.py),
    so the figure's peak over the throw is the recorded one.
    """
    return ee_acceleration_mps2(trace)


def figure8_ee_acceleration(record, trace, out_png) -> Path:
    """|a_EE| (black) with t_c and t_r marked and the peak annotated."""
    fig = _new_figure((8.0, 4.4))
    ax = fig.add_subplot(1, 1, 1)
    t, a = ee_acceleration(trace)
    if t is None:
        _no_data(ax, "EE velocity trace")
    else:
        ax.plot(t, a, color="black", lw=1.2, label="$|a_{EE}|$")
        if np.any(np.isfinite(a)):
            k = int(np.nanargmax(a))
            ax.plot([t[k]], [a[k]], "o", color="red", ms=6)
            ax.annotate(
                f"peak {a[k]:.0f} m/s² at t = {t[k]:.3f} s",
                xy=(t[k], a[k]),
                xytext=(0.55, 0.9),
                textcoords="axes fraction",
                fontsize=9,
                arrowprops={"arrowstyle": "->", "color": "red"},
                color="red",
            )
            ax.set_ylim(0, 1.15 * float(np.nanmax(a)) + 1e-9)
    for tm, name, colour in ((t_catch(record), "$t_c$", "#d62728"), (t_release(record), "$t_r$", "#9467bd")):
        if tm is None:
            continue
        ax.axvline(tm, color=colour, ls="--", lw=1.1, label=f"{name} = {tm:.3f} s")
    ax.set_xlabel("time t [s]")
    ax.set_ylabel("EE acceleration $|a_{EE}|$ [m/s²]")
    title = f"Figure 8 — EE acceleration magnitude ({_label(record)})"
    peak = _num(_get(record, "peak_ee_accel_mps2"))
    if peak is not None:
        title += f"\nrecorded peak over the throw: {peak:.0f} m/s²"
    ax.set_title(title, fontsize=10)
    ax.grid(alpha=0.3)
    _legend(ax, fontsize=8, loc="upper left")
    fig.tight_layout()
    return _save(fig, out_png)


# -------------------------------------------------------------- all five


def trial_figures(record, trace, out_dir) -> list[Path]:
    """Figures 4–8 of one trial into `out_dir` as fig4_fsm.png … fig8_accel.png."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    f4, f5, f6, f7, f8 = (out / name for name in FIGURE_FILES)
    return [
        figure4_fsm_timeline(record, f4),
        figure5_ee_velocity(record, trace, f5),
        figure6_paths_3d(record, trace, f6),
        figure7_ee_vs_ball_velocity(record, trace, f7),
        figure8_ee_acceleration(record, trace, f8),
    ]
