"""catchthrow: catch a flying ball and throw it on to a target without stopping.

Commands:
  feasibility   the smallest fraction of rated joint speed that reaches the target
  trial         one seeded catch-to-throw trial, with figures (and --html replay)
  experiment    N seeded trials in parallel, crash-safe, resumable
  report        Tables 3–5 and figures from a run directory
  sweep         one experiment per setting (a grid or a list of scenario overrides), with a report
  sweep-report  the sweep's report again, from its directory
  coverage      the catch planner against the catchability oracle over a launcher grid
  learn         balls one after another, the throw learning from where they land, and without
  stream        balls launched Δ apart, caught and thrown without a reset; balls per minute on target
  station, controller, hil   the planner as a controller behind the iiwa's and WSG 50's LCM drivers,
                the simulated hardware, and both as two processes (docs/hardware.md)

Scenarios: --scenario_file F (a YAML file of named scenarios), --scenario_name
N (default: the shipped `default`), --scenario_text 'YAML' (inline overrides).
Bad input prints one line naming the key and the allowed range, exit code 2.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tempfile
from pathlib import Path

EXIT_BAD_INPUT = 2


class BadInput(Exception):
    pass


class OneLineParser(argparse.ArgumentParser):
    """Argparse errors as one line (`catchthrow <command>: <what>`), exit 2,
    without the usage block (`--help` still prints it)."""

    def error(self, message):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: {message}\n")


# Flags that set a scenario field: an error about the field names the flag.
FLAG_FOR_FIELD = {
    "throw.planner": "--planner", "throw.order": "--order", "throw.sequential_rest_s": "--rest_s",
    "target.throw_to_m": "--target_m",
}


# Wall time of one trial on one core, roughly (docs/performance.md; dynamic about twice).
ROUGH_TRIAL_WALL_S = {"camera": 4.0, "ground_truth": 1.5, "mocap": 1.5}


def _output_path(flag: str, path: str | Path, *, directory: bool) -> Path:
    """Refuse, before any computation, an output path that cannot be written:
    a file where a directory is wanted (or the reverse), or a parent that is
    missing, not a directory, or not writable."""
    path = Path(path)
    if path.exists():
        if directory and not path.is_dir():
            raise BadInput(f"{flag}: {path} exists and is not a directory")
        if not directory and path.is_dir():
            raise BadInput(f"{flag}: {path} is a directory (allowed: a file path)")
        if not os.access(path, os.W_OK):
            raise BadInput(f"{flag}: {path} is not writable")
        return path
    parent = path.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise BadInput(f"{flag}: {path} cannot be created ({parent} is not a directory)")
    if not directory and parent != path.parent:
        raise BadInput(f"{flag}: {path} cannot be written ({path.parent} does not exist)")
    try:  # a real probe (permission bits do not tell for root, or for /proc)
        probe = tempfile.mkdtemp(prefix=".catchthrow_probe_", dir=parent)
        os.rmdir(probe)
    except OSError as e:
        raise BadInput(f"{flag}: {path} cannot be created in {parent} ({e.strerror})") from None
    return path


def _add_scenario_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--scenario_file", help="YAML file of named scenarios (default: the shipped ones)")
    p.add_argument("--scenario_name", help="scenario to use (default: default)")
    p.add_argument("--scenario_text", help="inline YAML overrides, applied last")
    p.add_argument("--target_m", type=_point, default=None,
                   help="X,Y,Z: throw to this target (world frame; target.throw_to_m), with the design's release re-aimed")


def _point(value: str) -> list[float]:
    try:
        point = [float(x) for x in value.split(",")]
    except ValueError:
        point = []
    if len(point) != 3 or not all(math.isfinite(x) for x in point):
        raise argparse.ArgumentTypeError(f"{value!r} is not X,Y,Z (allowed: 3 finite numbers, m)")
    return point


def _scenario(args, **overrides):
    """The layered scenario, then flag overrides (e.g. --planner), validated."""
    from catchthrow.config import ScenarioError, load_scenario, validate, with_overrides

    try:
        scenario = load_scenario(
            scenario_file=args.scenario_file, scenario_name=args.scenario_name, scenario_text=args.scenario_text or None
        )
        overrides.setdefault("target", {"throw_to_m": getattr(args, "target_m", None)})
        given = {section: {k: v for k, v in fields.items() if v is not None} for section, fields in overrides.items()}
        given = {section: fields for section, fields in given.items() if fields}
        if given:
            scenario = with_overrides(scenario, **given)
            try:
                validate(scenario)
            except ScenarioError as e:
                key = str(e).split(":", 1)[0]
                flags = {FLAG_FOR_FIELD[f"{sec}.{k}"] for sec, fields in given.items() for k in fields}
                if FLAG_FOR_FIELD.get(key) in flags:
                    raise ScenarioError(f"{FLAG_FOR_FIELD[key]}:{str(e).split(':', 1)[1]}") from None
                raise
        return scenario
    except ScenarioError as e:
        raise BadInput(str(e)) from None


def _add_backend_flags(p: argparse.ArgumentParser) -> None:
    p.add_argument("--backend", choices=["local", "ray"], default="local",
                   help="local worker processes, or Ray tasks (needs the ray extra; default: local)")
    p.add_argument("--address", default=None,
                   help="--backend ray: the Ray cluster to run on (e.g. auto, HEAD:6379; default: a local instance)")


def _seed(value: str) -> int:
    try:
        seed = int(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{value!r} is not an integer (allowed: 0 to 2**31-1)") from None
    if not 0 <= seed < 2**31:
        raise argparse.ArgumentTypeError(f"{seed} is out of range (allowed: 0 to 2**31-1)")
    return seed


def cmd_feasibility(args) -> int:
    from catchthrow.coverage.commands import feasibility_command

    if not 1 <= args.starts <= 1000:
        raise BadInput(f"--starts: {args.starts} is out of range (allowed: 1 to 1000)")
    if not 0 <= args.launches <= 100:
        raise BadInput(f"--launches: {args.launches} is out of range (allowed: 0 to 100)")
    if args.json:
        _output_path("--json", args.json, directory=False)
    return feasibility_command(_scenario(args), starts=args.starts, json_path=args.json, launches=args.launches)


def cmd_throw_coverage(args) -> int:
    from catchthrow.coverage.commands import THROW_AXES, grid_flags, throw_coverage_command

    scenario = _scenario(args)
    if not 1 <= args.catch_states <= 200:
        raise BadInput(f"--catch_states: {args.catch_states} is out of range (allowed: 1 to 200)")
    try:
        axes = grid_flags(args, THROW_AXES)
    except ValueError as e:
        raise BadInput(str(e)) from None
    out = _output_path("--out", args.out, directory=True)
    return throw_coverage_command(scenario, out, catch_states=args.catch_states, workers=args.workers or 1, **axes)


def cmd_trial(args) -> int:
    from catchthrow.runner.trial_output import write_trial

    scenario = _scenario(
        args, throw={"planner": args.planner, "order": args.order, "sequential_rest_s": args.rest_s}
    )
    out = _output_path("--out", args.out, directory=True)
    if args.graphviz:
        _output_path("--graphviz", args.graphviz, directory=False)
    meshcat = None
    if args.meshcat:
        from pydrake.geometry import Meshcat, MeshcatParams

        # Bound to this machine only: a trial is nobody else's business.
        meshcat = Meshcat(MeshcatParams(host="localhost", port=args.meshcat_port))
        print(f"meshcat: open {meshcat.web_url()} to watch the trial (contact forces drawn)", flush=True)
    result = write_trial(scenario, args.seed, out, graphviz=args.graphviz, meshcat=meshcat)
    from catchthrow.reporting.representative import draw_trial

    draw_trial(out, scenario, result.trial, result.trace, replay=args.html)
    record = result.record
    status = "success" if record["success"] else f"failed ({record['failure']['reason']}: {record['failure']['message']})"
    print(f"trial seed {args.seed} on {scenario.name}: {status}")
    if record.get("landing_error_m") is not None:
        print(f"landing error {record['landing_error_m'] * 1000:.2f} mm; cycle time {record['cycle_time_s']:.3f} s; "
              f"transition latency {record['transition_latency_s'] * 1000:.2f} ms")
    print(f"wrote {out}/record.json, trace.npz, scenario.yaml and figures")
    if meshcat is not None and sys.stdin.isatty():
        input(f"meshcat: {meshcat.web_url()} still shows the trial; press Enter to quit ")
    return 0


def _interrupted_exit(e: KeyboardInterrupt) -> None:
    """Ctrl-C of a run: one line saying what was saved, exit 130."""
    saved = getattr(e, "summary", None)
    print(f"interrupted: {saved if saved is not None else 'finished trials are saved'}; "
          "re-run the same command to resume", file=sys.stderr)
    # Everything is saved (each record fsynced). Leave without the
    # interpreter's shutdown, where the stopped pool's manager thread can
    # print a second traceback ("Exception ignored in threading ... Bad
    # file descriptor").
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(130)


def cmd_experiment(args) -> int:
    from catchthrow.runner.experiment import ExperimentError, run_experiment

    scenario = _scenario(
        args, throw={"planner": args.planner, "order": args.order, "sequential_rest_s": args.rest_s}
    )
    if args.trials < 1 or args.trials > 100_000:
        raise BadInput(f"--trials: {args.trials} is out of range (allowed: 1 to 100000)")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise BadInput(f"--workers: {args.workers} is out of range (allowed: 1 to 256)")
    if not 0 <= args.preflight <= 100:
        raise BadInput(f"--preflight: {args.preflight} is out of range (allowed: 0 to 100)")
    if args.seed + args.trials - 1 >= 2**31:
        raise BadInput(
            f"--seed: {args.seed} with --trials {args.trials} runs seeds past 2**31-1 "
            f"(allowed: seed + trials - 1 ≤ {2**31 - 1})"
        )
    out = _output_path("--out", args.out, directory=True)
    workers = args.workers or os.cpu_count() or 1
    per_trial_s = ROUGH_TRIAL_WALL_S[scenario.perception.mode] * (2.0 if scenario.simulation.fidelity == "dynamic" else 1.0)
    estimate_h = args.trials * per_trial_s / min(workers, os.cpu_count() or 1) / 3600
    if estimate_h > 1.0:
        print(f"catchthrow experiment: {args.trials} trials will take about {estimate_h:.0f} h on {workers} workers "
              f"(~{per_trial_s:.0f} s per trial); Ctrl-C stops, the same command resumes", file=sys.stderr)
    if args.preflight:
        from catchthrow.coverage.commands import print_preflight

        print_preflight(scenario, list(range(args.seed, min(args.seed + args.preflight, 2**31))), force=args.force)
    try:
        summary = run_experiment(
            scenario, trials=args.trials, base_seed=args.seed, workers=args.workers, out_dir=out,
            force=args.force, backend=args.backend, address=args.address,
        )
    except ExperimentError as e:
        raise BadInput(str(e).splitlines()[0]) from None
    except KeyboardInterrupt as e:
        _interrupted_exit(e)
    print(summary)
    return 0


def cmd_sweep(args) -> int:
    from catchthrow.reporting.sweep_report import write_sweep_report
    from catchthrow.runner.experiment import ExperimentError
    from catchthrow.runner.sweep import SweepError, load_sweep, run_sweep

    if args.trials is not None and not 1 <= args.trials <= 100_000:
        raise BadInput(f"--trials: {args.trials} is out of range (allowed: 1 to 100000)")
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise BadInput(f"--workers: {args.workers} is out of range (allowed: 1 to 256)")
    out = _output_path("--out", args.out, directory=True)
    try:
        sweep, where = load_sweep(args.sweep, trials=args.trials)
        summaries = run_sweep(
            sweep, out, where=where, backend=args.backend, address=args.address, workers=args.workers,
        )
    except (SweepError, ExperimentError) as e:
        raise BadInput(str(e).splitlines()[0]) from None
    except KeyboardInterrupt as e:
        _interrupted_exit(e)
    for summary in summaries:
        print(summary)
    print(f"wrote {write_sweep_report(out)}")
    return 0


def cmd_sweep_report(args) -> int:
    from catchthrow.reporting.sweep_report import write_sweep_report
    from catchthrow.runner.experiment import ExperimentError
    from catchthrow.runner.sweep import SweepError

    try:
        path = write_sweep_report(args.sweep_dir)
    except (SweepError, ExperimentError) as e:
        raise BadInput(str(e).splitlines()[0]) from None
    print(f"wrote {path}")
    return 0


def cmd_coverage(args) -> int:
    from catchthrow.coverage.commands import COVERAGE_AXES, coverage_command, grid_flags

    scenario = _scenario(args, throw={"planner": args.planner})
    if args.workers is not None and not 1 <= args.workers <= 256:
        raise BadInput(f"--workers: {args.workers} is out of range (allowed: 1 to 256)")
    try:
        given = grid_flags(args, COVERAGE_AXES)
        out = _output_path("--out", args.out, directory=True)
        return coverage_command(scenario, given, out, workers=args.workers)
    except ValueError as e:
        raise BadInput(str(e).splitlines()[0]) from None


def cmd_learn(args) -> int:
    from catchthrow.learning.commands import learn_command, settings_from_flags

    scenario = _scenario(args, throw={"planner": args.planner})
    try:
        settings = settings_from_flags(args)
        out = _output_path("--out", args.out, directory=True)
        return learn_command(scenario, out, settings=settings, workers=args.workers or min(2, os.cpu_count() or 1))
    except ValueError as e:
        raise BadInput(str(e).splitlines()[0]) from None


def _hardware_scenario(args):
    """The scenario for the station and the controller: the dynamic fidelity, a motion-capture ball."""
    if getattr(args, "resolved_scenario", None):
        from catchthrow.config import scenario_from_yaml

        return scenario_from_yaml(Path(args.resolved_scenario).read_text())
    return _scenario(args, simulation={"fidelity": "dynamic"}, perception={"mode": "mocap"})


def _trial_count(args) -> None:
    """--trials, --seed, --realtime_rate and --wsg_period_s of `station` and `hil`, in range."""
    if not 0.0 <= args.realtime_rate <= 10.0:
        raise BadInput(f"--realtime_rate: {args.realtime_rate} is out of range (allowed: 0 to 10; 0: as fast as it goes)")
    if not 0.0005 <= args.wsg_period_s <= 1.0:
        raise BadInput(f"--wsg_period_s: {args.wsg_period_s} is out of range (allowed: 0.0005 to 1 s)")
    if not 1 <= args.trials <= 10_000:
        raise BadInput(f"--trials: {args.trials} is out of range (allowed: 1 to 10000)")
    if args.seed + args.trials - 1 >= 2**31:
        raise BadInput(f"--seed: {args.seed} with --trials {args.trials} runs seeds past 2**31-1")


def cmd_station(args) -> int:
    from catchthrow.hardware.commands import station_command

    _trial_count(args)
    out = _output_path("--out", args.out, directory=True)
    try:
        return station_command(_hardware_scenario(args), out, lcm_url=args.lcm_url, trials=args.trials, seed=args.seed,
                               realtime_rate=args.realtime_rate, wsg_period_s=args.wsg_period_s)
    except ValueError as e:
        raise BadInput(str(e).splitlines()[0]) from None


def cmd_controller(args) -> int:
    from catchthrow.hardware.commands import controller_command

    return controller_command(_hardware_scenario(args), lcm_url=args.lcm_url, wsg_schedule=args.wsg_schedule,
                              max_wall_s=args.max_wall_s)


def cmd_hil(args) -> int:
    from catchthrow.hardware.commands import hil_command

    _trial_count(args)
    out = _output_path("--out", args.out, directory=True)
    scenario = _scenario(args, simulation={"fidelity": "dynamic"}, perception={"mode": "mocap"},
                         throw={"planner": args.planner})
    return hil_command(scenario, out, trials=args.trials, seed=args.seed, realtime_rate=args.realtime_rate,
                       wsg_schedule=args.wsg_schedule, wsg_period_s=args.wsg_period_s)


def cmd_report(args) -> int:
    import logging

    from catchthrow.reporting.report import write_report
    from catchthrow.runner.rundir import RunDir, RunDirError

    run = Path(args.run_dir)
    dirs = [("run_dir", run)] + [("--vs", Path(v)) for v in args.vs or []]
    seen = {}
    try:
        for flag, d in dirs:
            if not RunDir(d).has_records():
                raise BadInput(f"{flag}: {d} has no trials.jsonl (allowed: a run directory of `catchthrow experiment`)")
            if d.resolve() in seen:
                raise BadInput(f"{flag}: {d} is the same run as {seen[d.resolve()]} (allowed: another run to compare)")
            seen[d.resolve()] = d
            RunDir(d).checked_records(what=flag)
    except RunDirError as e:
        raise BadInput(str(e).splitlines()[0]) from None
    # The replay's Meshcat server announces itself at INFO; a report is not interactive.
    logging.getLogger("drake").setLevel(logging.WARNING)
    try:
        path = write_report(run, vs=[Path(v) for v in args.vs] if args.vs else None)
    except RunDirError as e:
        raise BadInput(str(e).splitlines()[0]) from None
    print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = OneLineParser(prog="catchthrow", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("feasibility", help="can any release state reach the scenario's target?")
    _add_scenario_flags(p)
    p.add_argument("--starts", type=int, default=40, help="optimiser starts (default 40)")
    p.add_argument("--json", help="also write the result as JSON here")
    p.add_argument("--launches", type=int, default=4, help="launches the two oracles judge (default 4; 0: none)")
    p.set_defaults(func=cmd_feasibility)

    p = sub.add_parser("trial", help="run one seeded trial and write its record, trace and figures")
    _add_scenario_flags(p)
    p.add_argument("--seed", type=_seed, default=300)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    p.add_argument("--rest_s", type=float, default=None, help="the sequential baseline's rest (throw.sequential_rest_s)")
    p.add_argument("--order", choices=["cubic", "quintic", "ruckig"], default=None)
    p.add_argument("--out", required=True, help="output directory")
    p.add_argument("--html", action="store_true", help="also write replay.html (standalone Meshcat replay)")
    p.add_argument("--graphviz", help="write the diagram's Graphviz source to this file")
    p.add_argument("--meshcat", action="store_true",
                   help="show the trial live in the browser (Meshcat on localhost, contact forces drawn)")
    p.add_argument("--meshcat_port", type=int, default=None, help="port for --meshcat (default: the first free from 7000)")
    p.set_defaults(func=cmd_trial)

    p = sub.add_parser("experiment", help="run N seeded trials in parallel into RUN_DIR/trials.jsonl")
    _add_scenario_flags(p)
    p.add_argument("--planner", choices=["uct", "uct_library", "uct_online", "sequential"], default=None)
    p.add_argument("--rest_s", type=float, default=None, help="the sequential baseline's rest (throw.sequential_rest_s)")
    p.add_argument("--order", choices=["cubic", "quintic", "ruckig"], default=None)
    p.add_argument("--trials", type=int, default=150)
    p.add_argument("--seed", type=_seed, default=300, help="first seed (trials use seed … seed+N-1)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--force", action="store_true", help="run even when no release state reaches the target")
    p.add_argument("--preflight", type=int, default=4,
                   help="first N launches the catch and throw oracles judge before the run (default 4; 0: none)")
    _add_backend_flags(p)
    p.set_defaults(func=cmd_experiment)

    p = sub.add_parser("sweep", help="one experiment per setting of a sweep file, each cell a run directory, and a report")
    p.add_argument("sweep", metavar="SWEEP", help="a sweep file, or a shipped sweep's name (e.g. drag)")
    p.add_argument("--out", required=True, help="sweep directory (sweep.yaml, cells/<label>/, sweep.md, figures/)")
    p.add_argument("--trials", type=int, default=None, help="seeds per cell (default: the sweep file's)")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: all cores)")
    _add_backend_flags(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("sweep-report", help="write sweep.md and figures/ again for a sweep directory")
    p.add_argument("sweep_dir", metavar="SWEEP_DIR")
    p.set_defaults(func=cmd_sweep_report)

    from catchthrow.coverage.commands import add_coverage_parsers

    add_coverage_parsers(sub, scenario_flags=_add_scenario_flags,
                         run={"coverage": cmd_coverage, "throw-coverage": cmd_throw_coverage})

    from catchthrow.hardware.commands import add_hardware_parsers
    from catchthrow.learning.commands import add_learning_parser

    add_learning_parser(sub, scenario_flags=_add_scenario_flags, seed=_seed, run=cmd_learn)
    from catchthrow.runner.stream_commands import add_stream_parser

    add_stream_parser(sub, scenario_flags=_add_scenario_flags, seed=_seed, scenario_of=_scenario,
                      output_path=_output_path, bad_input=BadInput)

    add_hardware_parsers(sub, scenario_flags=_add_scenario_flags, seed=_seed,
                         run={"station": cmd_station, "controller": cmd_controller, "hil": cmd_hil})

    p = sub.add_parser("report", help="write report.md and figures for a run")
    p.add_argument("run_dir")
    p.add_argument(
        "--vs", action="append", metavar="OTHER_RUN_DIR",
        help="another run to compare on common seeds (repeat for a sweep table)",
    )
    p.set_defaults(func=cmd_report)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse already printed one line; bad input is 2
        return int(e.code) if e.code is not None else 0
    try:
        return args.func(args)
    except BadInput as e:
        print(f"catchthrow {args.command}: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    os.environ.setdefault("PYTHONUNBUFFERED", "1")
    sys.exit(main())
