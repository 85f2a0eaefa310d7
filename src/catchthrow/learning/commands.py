"""`catchthrow learn`: the same balls with the landing correction and
without it (runner/learning.py), side by side, then their curve and table
(reporting/learning_report.py)."""

from __future__ import annotations

from pathlib import Path

RUNS = {"with correction": "corrected", "without": "uncorrected"}


def _run_one(scenario_yaml: str, settings, out_dir: str) -> str:
    from catchthrow.config import scenario_from_yaml
    from catchthrow.runner.learning import run_learning

    run_learning(scenario_from_yaml(scenario_yaml), settings, out_dir)
    return out_dir


def settings_from_flags(args):
    """The run's settings from `learn`'s flags; ValueError naming the flag and its allowed range."""
    from catchthrow.perception.landing_sensor import LATENCY_RANGE_S, NOISE_STD_RANGE_M, LandingSensor
    from catchthrow.planning.landing_correction import GAIN_FLOOR_RANGE
    from catchthrow.runner.learning import SETTING_RANGES, LearningSettings

    checks = (
        *((f"--{name}", getattr(args, name), lo, hi, unit) for name, (lo, hi, unit) in SETTING_RANGES.items()),
        ("--sensor_noise_m", args.sensor_noise_m, *NOISE_STD_RANGE_M, " m"),
        ("--sensor_latency_s", args.sensor_latency_s, *LATENCY_RANGE_S, " s"),
        ("--gain_floor", args.gain_floor, *GAIN_FLOOR_RANGE, ""),
        ("--workers", 1 if args.workers is None else args.workers, 1, 256, ""),
    )
    for flag, value, lo, hi, unit in checks:
        if not lo <= value <= hi:
            raise ValueError(f"{flag}: {value:g} is out of range (allowed: {lo:g} to {hi:g}{unit})")
    if args.seed + args.balls - 1 >= 2**31:
        raise ValueError(f"--seed: {args.seed} with --balls {args.balls} runs seeds past 2**31-1")
    return LearningSettings(balls=args.balls, base_seed=args.seed, interval_s=args.interval_s, gain_floor=args.gain_floor,
                            sort_apart_m=args.sort_apart_m,
                            sensor=LandingSensor(noise_std_m=args.sensor_noise_m, latency_s=args.sensor_latency_s))


def learn_command(scenario, out: Path, *, settings, workers: int) -> int:
    """Both runs into out/corrected and out/uncorrected (on two processes when `workers` ≥ 2), then out/learning.md."""
    import dataclasses as dc

    from catchthrow.config import dump_scenario
    from catchthrow.reporting.learning_report import draw_learning_curve, learning_table
    from catchthrow.runner.rundir import RunDir

    dirs = {label: out / name for label, name in RUNS.items()}
    for d in dirs.values():
        if RunDir(d).has_records():
            raise ValueError(f"--out: {d} holds a learning run already (a run starts from its first ball: another --out)")
    out.mkdir(parents=True, exist_ok=True)
    jobs = [(dump_scenario(scenario), dc.replace(settings, correct=label == "with correction"), str(d))
            for label, d in dirs.items()]
    from catchthrow.runner.pool import run_each  # its workers die with this process, even SIGKILLed

    run_each(_run_one, jobs, min(workers, 2), report=lambda done: print(f"wrote {done}", flush=True))
    title = (f"{scenario.name}: drag {'on' if scenario.flight.drag else 'off'}, "
             f"spin {list(scenario.flight.spin_radps) if scenario.flight.magnus else 'none'}, "
             f"{scenario.throw.planner}, {scenario.perception.mode}, {scenario.simulation.fidelity}")
    png = draw_learning_curve(dirs, out / "learning.png", title=title, tolerance_m=scenario.target.tolerance_m)
    table = learning_table(dirs)
    s = settings
    (out / "learning.md").write_text(
        f"# Learning from landings: {title}\n\n"
        f"{s.balls} balls from seed {s.base_seed}, launched {s.interval_s:g} s apart on the stream's clock; "
        f"landing sensor noise {s.sensor.noise_std_m * 1e3:g} mm per axis, latency {s.sensor.latency_s:g} s; "
        f"gain floor {s.gain_floor:g}, gate {s.gate_m * 1e3:g} mm"
        f"{f'; two bins {s.sort_apart_m:g} m apart, in turn' if s.sort_apart_m else ''}.\n\n"
        f"{table}\n![learning curve]({png.name})\n"
    )
    print(table, end="")
    print(f"wrote {out / 'learning.md'}")
    return 0


def add_learning_parser(sub, *, scenario_flags, seed, run) -> None:
    """`catchthrow learn`'s flags (`run`: the cli's command function)."""
    p = sub.add_parser("learn", help="balls one after another, the throw learning from where they land, and without")
    scenario_flags(p)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    p.add_argument("--balls", type=int, default=50, help="balls in each run (default 50)")
    p.add_argument("--seed", type=seed, default=300, help="the first ball's seed (default 300)")
    p.add_argument("--interval_s", type=float, default=1.2, help="launch interval on the stream's clock (default 1.2 s)")
    p.add_argument("--sensor_noise_m", type=float, default=0.003, help="landing sensor noise per axis (default 0.003 m)")
    p.add_argument("--sensor_latency_s", type=float, default=0.1, help="landing sensor latency (default 0.1 s)")
    p.add_argument("--gain_floor", type=float, default=0.1, help="the correction's least gain (default 0.1)")
    p.add_argument("--sort_apart_m", type=float, default=0.0,
                   help="throw to two bins this far apart in turn, across the target line (default 0: one target)")
    p.add_argument("--workers", type=int, default=None, help="2: both runs side by side (default: 2 if 2 cores)")
    p.add_argument("--out", required=True, help="output directory (corrected/, uncorrected/, learning.md)")
    p.set_defaults(func=run)
