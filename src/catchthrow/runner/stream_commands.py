"""`catchthrow stream`: a stream of balls launched `--interval_s` apart,
caught and thrown without a reset (sim/stream.py), into a run directory
(runner/stream_run.py), with its summary printed."""

from __future__ import annotations

from pathlib import Path


def add_stream_parser(sub, *, scenario_flags, seed, scenario_of, output_path, bad_input) -> None:
    """`catchthrow stream`'s flags. `scenario_of(args, **overrides)`, `output_path` and `bad_input`
    (the exception for one line of bad input) are the cli's."""
    from catchthrow.planning.stream_motion import RETURN_MOTIONS

    p = sub.add_parser("stream", help="balls launched --interval_s apart, caught and thrown without a reset")
    scenario_flags(p)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    p.add_argument("--perception", choices=["camera", "ground_truth", "mocap"], default=None,
                   help="what sees the balls (default: the scenario's)")
    p.add_argument("--balls", type=int, default=10, help="how many balls (default 10)")
    p.add_argument("--interval_s", type=float, default=1.2, help="launch interval Δ (default 1.2 s)")
    p.add_argument("--return_motion", choices=RETURN_MOTIONS, default="direct",
                   help="direct: plan the next catch from the moving arm; ready: from rest at the ready posture")
    p.add_argument("--sort_apart_m", type=float, default=0.0,
                   help="throw to two bins this far apart in turn, across the target line, each with a throw "
                        "design of its own (shipped for 0.5 on default; else computed once; default 0: one target)")
    p.add_argument("--learn", action="store_true",
                   help="aim each throw where the landing correction says, from a landing sensor's reports")
    p.add_argument("--seed", type=seed, default=300, help="the first ball's seed (ball k: seed + k; default 300)")
    p.add_argument("--out", required=True, help="run directory (trials.jsonl, stream.json, stream_summary.json)")

    def run(args) -> int:
        from catchthrow.runner.rundir import RunDirError
        from catchthrow.sim.stream import StreamError, StreamSettings, check_scenario

        scenario = scenario_of(args, throw={"planner": args.planner}, perception={"mode": args.perception})
        settings = StreamSettings(balls=args.balls, interval_s=args.interval_s, return_motion=args.return_motion,
                                  first_seed=args.seed, sort_apart_m=args.sort_apart_m, learn=args.learn)
        try:
            settings.validate(prefix="--")
            check_scenario(scenario)
            out = output_path("--out", args.out, directory=True)
            return stream_command(scenario, settings, out)
        except (StreamError, RunDirError) as e:
            raise bad_input(str(e).splitlines()[0]) from None

    p.set_defaults(func=run)


def stream_command(scenario, settings, out: Path) -> int:
    from catchthrow.runner.stream_run import run_stream_into
    from catchthrow.sim.stream_aim import bins_to_design

    def progress(done: int, total: int) -> None:
        print(f"  {done}/{total} balls done", flush=True)

    for bin_m in bins_to_design(scenario, settings.sort_apart_m):
        where = ", ".join(f"{v:.2f}" for v in bin_m)
        print(f"computing the throw design for the bin at ({where}) m: once, a minute or two; cached after", flush=True)

    run, s = run_stream_into(scenario, settings, out, progress=progress)
    print(
        f"{s['balls']} balls {s['interval_s']:g} s apart ({s['planner']}, {s['return_motion']}, {s['perception']}): "
        f"{s['on_target']} on target ({100 * s['success_rate']:.0f} %), {s['caught']} caught; "
        f"{s['on_target_per_min']:.1f} balls per minute on target"
    )
    if s["failures"]:
        print("  failures: " + ", ".join(f"{k} {v}" for k, v in s["failures"].items()))
    print(f"wrote {run}")
    return 0
