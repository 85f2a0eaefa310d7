"""What `catchthrow station`, `controller` and `hil` do once their flags are checked (cli.py)."""

from __future__ import annotations

import signal
import sys

from catchthrow.config import Scenario


def station_command(scenario: Scenario, out, *, lcm_url: str, trials: int, seed: int, realtime_rate: float,
                    wsg_period_s: float) -> int:
    """Run the launches on the bus into the run directory `out`: 0, or 1 when the controller was lost."""
    from catchthrow.hardware.station import HardwareStation, StationError, StationSettings
    from catchthrow.runner.rundir import RunDir, RunDirError

    try:
        run = RunDir(out).create()
        run.prepare_scenario(scenario)
    except RunDirError as e:
        raise ValueError(str(e)) from None
    settings = StationSettings(lcm_url=lcm_url, realtime_rate=realtime_rate, wsg_period_s=wsg_period_s)

    def progress(record, hil):
        failure = (record.get("failure") or {}).get("reason")
        print(f"seed {record['seed']}: {'on target' if record['success'] else failure}"
              f"{'  (the real driver would have aborted)' if hil['would_abort'] else ''}", flush=True)

    try:
        station = HardwareStation(scenario, settings)
        summary = station.run(range(seed, seed + trials), run, progress=progress)
    except StationError as e:
        print(f"catchthrow station: {e}", file=sys.stderr)
        return 1
    print(f"station: {summary['trials']} trials, real-time rate {summary['realtime_rate_achieved']:.2f} "
          f"(target {summary['realtime_rate_target']:g}) -> {out}")
    return 1 if summary["controller_lost"] else 0


def controller_command(scenario: Scenario, *, lcm_url: str, wsg_schedule: str, max_wall_s: float | None) -> int:
    """Serve the bus until SIGTERM, Ctrl-C or `max_wall_s`."""
    from catchthrow.hardware.controller import HardwareController

    controller = HardwareController(scenario, lcm_url=lcm_url, wsg_schedule=wsg_schedule)

    def stop(*_):
        controller.stopped = True

    signal.signal(signal.SIGTERM, stop)
    print(f"controller: listening on {lcm_url}", flush=True)
    try:
        controller.run(max_wall_s=max_wall_s)
    except KeyboardInterrupt:
        pass
    return 0


def hil_command(scenario: Scenario, out, *, trials: int, seed: int, realtime_rate: float, wsg_schedule: str,
                wsg_period_s: float) -> int:
    from catchthrow.hardware.hil import run_hil

    try:
        summary = run_hil(scenario, trials=trials, seed=seed, out_dir=out, realtime_rate=realtime_rate,
                          wsg_schedule=wsg_schedule, wsg_period_s=wsg_period_s)
    except RuntimeError as e:
        print(f"catchthrow hil: {e}", file=sys.stderr)
        return 1
    print(f"hil: {summary['trials']} trials, station real-time rate {summary['realtime_rate_achieved']:.2f} -> {out}"
          + ("  (the controller was lost)" if summary["controller_lost"] else ""))
    return 1 if summary["controller_lost"] else 0


def add_hardware_parsers(sub, *, scenario_flags, seed, run: dict) -> None:
    """The three commands' flags, on the CLI's subparsers (`run`: their cli functions by name)."""
    import argparse

    from catchthrow.hardware.bus import DEFAULT_URL, WSG_PERIOD_S, check_local

    def lcm_url(value: str) -> str:
        try:
            return check_local(value)
        except ValueError as e:
            raise argparse.ArgumentTypeError(str(e).split(": ", 1)[1]) from None

    def common(p, *, station: bool):
        scenario_flags(p)
        p.add_argument("--resolved_scenario", help=argparse.SUPPRESS)  # a run directory's scenario.yaml (hil)
        if station:
            p.add_argument("--trials", type=int, default=10)
            p.add_argument("--seed", type=seed, default=300, help="first seed (trials use seed … seed+N-1)")
            p.add_argument("--out", required=True, help="run directory")
            p.add_argument("--realtime_rate", type=float, default=1.0,
                           help="the station's pace, simulated s per wall s (default 1; 0: as fast as it goes)")
            p.add_argument("--wsg_period_s", type=float, default=WSG_PERIOD_S,
                           help=f"the WSG driver's loop period (default {WSG_PERIOD_S:g} s, drake-schunk-driver's)")

    p = sub.add_parser("station", help="the simulated hardware on LCM: N launches into a run directory")
    common(p, station=True)
    p.add_argument("--lcm_url", type=lcm_url, default=DEFAULT_URL)
    p.set_defaults(func=run["station"])

    p = sub.add_parser("controller", help="the planner as a controller on LCM (until stopped)")
    common(p, station=False)
    p.add_argument("--lcm_url", type=lcm_url, default=DEFAULT_URL)
    p.add_argument("--wsg_schedule", choices=["nearest", "next"], default="nearest",
                   help="which WSG loop tick a gripper change is sent for (default: the nearest)")
    p.add_argument("--max_wall_s", type=float, default=None, help=argparse.SUPPRESS)
    p.set_defaults(func=run["controller"])

    p = sub.add_parser("hil", help="station and controller as two processes on a private bus, N launches")
    common(p, station=True)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    p.add_argument("--wsg_schedule", choices=["nearest", "next"], default="nearest")
    p.set_defaults(func=run["hil"])
