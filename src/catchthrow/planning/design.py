"""The scenario's offline throw design: ready posture, design catch states
and the fixed release state (`uct`), and for `uct_library` / `uct_online` the
release library; computed once per scenario and cached.

Pure math (no Drake systems); the cache is a JSON file keyed by a hash of
every scenario value the design depends on (`design_input_values`: all but
`NOT_DESIGN_INPUTS`), DESIGN_VERSION and the code that computes it (its
syntax trees: a comment or docstring edit keeps the key). The shipped
scenarios' designs come with the package (`catchthrow.designs`, the same
files under the same keys) and are read before the cache.
"""

from __future__ import annotations

import ast
import dataclasses as dc
import functools
import hashlib
import importlib.util
import json
import os
from pathlib import Path

import numpy as np
import scipy.optimize  # noqa: F401  (its BLAS loaded here, so that `one_blas_thread` reaches it)
from threadpoolctl import threadpool_limits

from catchthrow import designs, seeds
from catchthrow.config import LEVEL3_PLANNERS, Scenario, dump_scenario
from catchthrow.config.launcher import draw_launch, nominal_launch
from catchthrow.files import atomic_write, exclusive_lock
from catchthrow.planning import catch as catch_planner
from catchthrow.planning.prediction import BallPrediction
from catchthrow.planning.release import FixedRelease, min_speed_release
from catchthrow.planning.release_design import plan_fixed_release
from catchthrow.planning.release_library import (
    LIBRARY_LAUNCHES,
    LIBRARY_SEED_OFFSET,
    ReleaseLibrary,
    build_library,
)
from catchthrow.planning.throw import throw_speed_ratio_fn
from catchthrow.planning.throw_design import ThrowDesign
from catchthrow.robot.limits import VELOCITY_LIMIT_RADPS

DESIGN_VERSION = 5
DESIGN_SAMPLES = 24  # design launches besides the nominal one
# Ready postures tried: the nominal launch's and the first design launches'.
READY_CANDIDATES = 8
# The fixed release suits a design catch state when its throw needs at most
# this share of rated joint speed (headroom for the measured catch state).
DESIGN_RATIO_TARGET = 0.95


def _rated_throw_ratio(scenario: Scenario, design: "ThrowDesign", planner: str | None = None):
    """The throw's speed ratio to rated joint speed, as the design judges its
    catch states: the design is shared by the kinematic and the dynamic
    fidelity (which checks a trial's throw against a margin below rated)."""
    return throw_speed_ratio_fn(scenario, design, planner, velocity_limit_radps=VELOCITY_LIMIT_RADPS)


# The modules whose code decides the design: an edit to their code (not to
# a comment or a docstring) invalidates the cache.
_DESIGN_MODULES = (
    "catchthrow.flight.gravity", "catchthrow.flight.ballistics", "catchthrow.flight.aerodynamics",
    "catchthrow.seeds", "catchthrow.config.launcher", "catchthrow.config.schema",  # schema: geometry
    "catchthrow.robot.ik", "catchthrow.robot.kinematics", "catchthrow.robot.limits",
    "catchthrow.planning.catch", "catchthrow.planning.design", "catchthrow.planning.throw_design",
    "catchthrow.planning.hermite", "catchthrow.planning.prediction", "catchthrow.planning.release",
    "catchthrow.planning.release_design", "catchthrow.planning.throw", "catchthrow.planning.throw_eval",
    "catchthrow.planning.release_library", "catchthrow.planning.online_release", "catchthrow.planning.ruckig_segment",
)


def code_fingerprint_of_source(source: str) -> str:
    """What the design key takes of one module's source: its syntax tree
    without docstrings or other bare string statements (comments are not in
    the tree), so that only an edit of the code itself changes it."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list):
            kept = [
                b for b in body
                if not (isinstance(b, ast.Expr) and isinstance(b.value, ast.Constant) and isinstance(b.value.value, str))
            ]
            node.body = kept or [ast.Pass()]
    return ast.dump(tree, annotate_fields=False, include_attributes=False)


@functools.cache
def _code_fingerprint() -> str:
    h = hashlib.sha256()
    for name in _DESIGN_MODULES:
        source = Path(importlib.util.find_spec(name).origin).read_text()
        h.update(name.encode() + b"\0" + code_fingerprint_of_source(source).encode() + b"\0")
    return h.hexdigest()[:16]


# Scenario values `compute_design` never reads: changing one reuses the cached
# design (a sweep over, say, perception noise or the grip force computes the
# design once). Everything else a scenario holds is in the key, so a setting
# added later invalidates the cache until someone lists it here;
# tests/test_settings_reach.py runs the design on a scenario that records
# every value read and checks that none of these is among them. An entry is
# a section ("gripper": all of it) or "section.field".
NOT_DESIGN_INPUTS = frozenset(
    {
        "name",
        "ball.mass_kg",  # the design flies the ball by eq. (11): only its radius (the landing aim) enters
        "ball.restitution",
        "target.tolerance_m",  # the design aims at the centre; the tolerance only judges a trial
        "target.throw_to_m",  # a run-time target: the trial re-aims the design (planning/retarget.py)
        "gripper",
        "catch.epsilon_c_m",  # grasp confirmation, replanning and commit happen in the trial only
        "catch.replan_period_s",
        "catch.commit_before_intercept_s",
        "throw.planner",  # the design is the uct one; `sequential` throws to the same release state
        "throw.sequential_rest_s",
        "throw.release_trim",  # corrects a trial's throw for the sensed hold point, after the design
        "throw.state_delay_s",  # what the trial's planner measures at t_c
        "throw.state_noise_position_std_rad",
        "throw.state_noise_velocity_std_radps",
        "flight",  # the design flies the ball by eq. (11): drag and spin act in the trial
        "perception.model_drag",
        "perception.mode",  # the design plans from the launch state seen `perception.delay_s` late
        "perception.camera_position_m",
        "perception.camera_look_at_m",
        "perception.width_px",
        "perception.height_px",
        "perception.fov_y_deg",
        "perception.frame_rate_hz",
        "perception.processing_delay_s",
        "perception.depth_noise_std_m",
        "perception.min_detections",
        "perception.usable_position_std_m",
        "perception.mocap_rate_hz",
        "perception.mocap_latency_s",
        "perception.mocap_noise_std_m",
        "controller",
        "simulation",
    }
)


def scenario_values(scenario: Scenario) -> dict[str, object]:
    """Every leaf value of a scenario by dotted path ("ball.radius_m",
    "random_seed"), in declaration order."""
    out = {}
    for f in dc.fields(scenario):
        value = getattr(scenario, f.name)
        if dc.is_dataclass(value):
            for g in dc.fields(value):
                out[f"{f.name}.{g.name}"] = getattr(value, g.name)
        else:
            out[f.name] = value
    return out


def design_input_values(scenario: Scenario) -> dict[str, object]:
    """The scenario values the design depends on: all but `NOT_DESIGN_INPUTS`."""
    return {
        path: value
        for path, value in scenario_values(scenario).items()
        if path not in NOT_DESIGN_INPUTS and path.split(".")[0] not in NOT_DESIGN_INPUTS
    }


def _design_inputs(scenario: Scenario) -> str:
    keep = {"version": DESIGN_VERSION, "code": _code_fingerprint(), **design_input_values(scenario)}
    return repr(keep)


def design_key(scenario: Scenario) -> str:
    """The design cache key: a hash of the design's inputs and code."""
    return hashlib.sha256(_design_inputs(scenario).encode()).hexdigest()[:16]


def cache_file_names(scenario: Scenario) -> tuple[str, str]:
    """The names of this scenario's files, in the cache and among the shipped
    designs: (the fixed design, the release library)."""
    key = design_key(scenario)
    return f"throw_design_{key}.json", f"release_library_{key}.json"


def cache_dir() -> Path:
    root = os.environ.get("CATCHTHROW_CACHE") or os.path.join(
        os.environ.get("XDG_CACHE_HOME", os.path.expanduser("~/.cache")), "catchthrow"
    )
    return Path(root)


def _prediction_from_launch(launch) -> BallPrediction:
    return BallPrediction(0.0, launch.position_m, launch.velocity_mps)


def _design_catch_states(scenario, q_ready, launches, throw_speed_ratio) -> list:
    """The catch states the grasp selector would plan for these launches
    with its Hermite catch motion (the time-optimal rescue of a launch at
    the edge of reach, `planning.catch`, is not what a release is designed
    around: those catch states are thrown from the library, or not)."""
    base = scenario.base_position_m()
    rng = seeds.rng("design_selector", scenario.catch.selector_seed, 0)
    states = []
    for launch in launches:
        plan = catch_planner.plan_catch_for(
            scenario.catch,
            _prediction_from_launch(launch),
            t_now_s=scenario.perception.delay_s,
            q_now_rad=q_ready,
            qd_now_radps=np.zeros(7),
            base_m=base,
            rng=rng,
            q_ready_rad=q_ready,
            throw_speed_ratio=throw_speed_ratio,
            rescue=False,
        )
        if isinstance(plan, catch_planner.CatchPlan) and plan.motion == "hermite":
            states.append((plan.q_intercept_rad, plan.qd_intercept_radps))
    return states or [(q_ready, np.zeros(7))]


def ready_posture_scores(scenario: Scenario, launches) -> tuple[list[np.ndarray], list[int]]:
    """The candidate ready postures (the rule of `planning.catch.ready_posture`
    applied to each of the first READY_CANDIDATES launches' paths, the
    nominal one first) and, for each, how many of the launches it can catch
    in time from rest at the first prediction (`planning.catch.reach_margin_s`
    ≥ 0). When the nominal one catches every launch, it is the only candidate
    (none can do better)."""
    base = scenario.base_position_m()
    predictions = [_prediction_from_launch(launch) for launch in launches]
    t_first = scenario.perception.delay_s
    candidates, scores = [], []
    for p in predictions[:READY_CANDIDATES]:
        q = catch_planner.ready_posture(p, base, scenario.catch.ready_shoulder_distance_m)
        candidates.append(q)
        scores.append(sum(
            catch_planner.reach_margin_s(other, q, t_first, base, scenario.catch, enough_s=0.0) >= 0.0
            for other in predictions
        ))
        if scores[0] == len(predictions):
            break
    return candidates, scores


def choose_ready_posture(scenario: Scenario, launches) -> np.ndarray:
    """Where the arm waits, from the scenario's whole launch distribution: of
    the candidates of `ready_posture_scores`, the one that can catch the most
    design launches in time; the nominal path's wherever it ties."""
    return best_ready_posture(*ready_posture_scores(scenario, launches))


def best_ready_posture(candidates: list[np.ndarray], scores: list[int]) -> np.ndarray:
    """The candidate of the highest score, the earliest (the nominal path's first) on a tie."""
    best = max(range(len(candidates)), key=lambda k: (scores[k], -k))
    return candidates[best]


def one_blas_thread(compute):
    """`compute` on one BLAS thread. The design's multistarts follow SLSQP's
    path, and BLAS sums a large product in an order that depends on its
    thread count: the same scenario's design came out different in the last
    bits with OPENBLAS_NUM_THREADS 1 and 2 (and a path can end at another
    optimum). Ray sets OMP_NUM_THREADS=1 in its workers, and each machine
    has its own core count: on one thread the design is the same everywhere
    (tests/test_design_threads.py)."""

    @functools.wraps(compute)
    def on_one_thread(*args, **kwargs):
        with threadpool_limits(limits=1, user_api="blas"):
            return compute(*args, **kwargs)

    return on_one_thread


@one_blas_thread
def compute_design(scenario: Scenario) -> ThrowDesign:
    """Two passes: release state for the catches a throw-blind selector would
    make; then again for the catches the throw-aware selector makes with the
    first design (the catches the trials will actually see)."""
    base = scenario.base_position_m()
    launches = [nominal_launch(scenario)] + [draw_launch(scenario, 10_000 + k) for k in range(DESIGN_SAMPLES)]
    q_ready = choose_ready_posture(scenario, launches)
    design = ThrowDesign(q_ready_rad=q_ready, fixed_release=None, catch_states=[])
    # A target no release state reaches within the allowed joint speed (e.g.
    # `paper_floor`): say so at once instead of failing every multistart of
    # the coverage design below (minutes, for the same answer).
    reachable, _ = min_speed_release(base, scenario.design_landing_aim_m(), seed=scenario.random_seed)
    if reachable is None or reachable.speed_fraction > scenario.throw.release_speed_fraction_max:
        return design
    for _ in range(2):
        # The fixed release is the uct design; sequential throws to the same state.
        states = _design_catch_states(scenario, q_ready, launches, _rated_throw_ratio(scenario, design, "uct"))
        fixed = plan_fixed_release(
            base,
            scenario.design_landing_aim_m(),
            states,
            release_offset_s=scenario.throw.release_offset_s,
            final_offset_s=scenario.throw.final_offset_s,
            speed_fraction_max=scenario.throw.release_speed_fraction_max,
            ratio_target=DESIGN_RATIO_TARGET,
            seed=scenario.random_seed,
        )
        if fixed is None:
            break
        design = ThrowDesign(q_ready_rad=q_ready, fixed_release=fixed, catch_states=states)
    return design


@one_blas_thread
def compute_library(scenario: Scenario, design: ThrowDesign) -> ReleaseLibrary | None:
    """The release library, in two passes like the fixed design: entries for
    the design's catch states and for the catch states the grasp selector
    makes over LIBRARY_LAUNCHES design launches (seeds 30000 + k, disjoint
    from the trial seeds and the fixed design's 10000 + k) when it ranks
    catches by the fixed release; then entries for the catch states it makes
    over the same launches when it ranks them by this library (the catches
    the trials will see)."""
    if design.fixed_release is None:
        return None
    q_ready = design.q_ready_rad
    launches = [draw_launch(scenario, LIBRARY_SEED_OFFSET + k) for k in range(LIBRARY_LAUNCHES)]
    th = scenario.throw

    def build(states):
        return build_library(
            states,
            design.fixed_release,
            scenario.base_position_m(),
            scenario.design_landing_aim_m(),
            order=th.order,
            tail_s=th.final_offset_s - th.release_offset_s,
            speed_fraction_max=th.release_speed_fraction_max,
        )

    states = list(design.catch_states)
    states += _design_catch_states(scenario, q_ready, launches, _rated_throw_ratio(scenario, design, "uct"))
    library = build(states)
    if library is None:
        return None
    first = dc.replace(design, library=library)
    # Ranked by the library whatever the scenario's planner (which is not in
    # the cache key): both Level 3 planners rank by the same library ratio.
    again = _design_catch_states(scenario, q_ready, launches, _rated_throw_ratio(scenario, first, "uct_library"))
    more = build(again)
    return library if more is None else ReleaseLibrary(library.entries + more.entries, library.tail_s)


# The designs shipped with the package, read before the cache; None: not
# read (scripts/dev/ship_designs.py computes them).
SHIPPED_DESIGNS_DIR: Path | None = designs.SHIPPED_DESIGNS_DIR


def shipped_design_path(name: str) -> Path | None:
    """The shipped file of this cache name, if the package has it."""
    if SHIPPED_DESIGNS_DIR is None:
        return None
    path = SHIPPED_DESIGNS_DIR / name
    return path if path.is_file() else None


def _cached(path: Path, scenario: Scenario, use_cache: bool, compute, encode, decode):
    """`decode` of the shipped JSON of this name, or of the cached one at
    `path`, else `compute()` written there (with the scenario it was
    computed for; atomically, so concurrent workers never see half a file).
    Processes that want the same missing design at once (parallel tests,
    experiments side by side) wait for the first to compute it, then read
    it: none computes it twice."""
    shipped = shipped_design_path(path.name) if use_cache else None
    if shipped is not None:
        return decode(json.loads(shipped.read_text()))
    if use_cache and path.is_file():
        return decode(json.loads(path.read_text()))
    if not use_cache:
        return compute()
    with exclusive_lock(path.with_name(path.name + ".lock")):
        if path.is_file():  # computed by another process while this one waited
            return decode(json.loads(path.read_text()))
        value = compute()
        atomic_write(path, json.dumps({"scenario": dump_scenario(scenario), **encode(value)}))
    return value


def load_library(scenario: Scenario, design: ThrowDesign, *, use_cache: bool = True) -> ReleaseLibrary | None:
    """The release library for this scenario, from the cache when it is there
    (keyed like the design: every input the design reads, and the code)."""
    return _cached(
        cache_dir() / cache_file_names(scenario)[1],
        scenario,
        use_cache,
        lambda: compute_library(scenario, design),
        lambda library: {"library": None if library is None else library.to_dict()},
        lambda d: None if d["library"] is None else ReleaseLibrary.from_dict(d["library"]),
    )


def load_design(scenario: Scenario, *, use_cache: bool = True) -> ThrowDesign:
    """The design for this scenario, from the cache when it is there; with
    the release library when the scenario's planner uses one."""
    design = _load_fixed_design(scenario, use_cache=use_cache)
    if scenario.throw.planner in LEVEL3_PLANNERS:
        design = dc.replace(design, library=load_library(scenario, design, use_cache=use_cache))
    return design


def _load_fixed_design(scenario: Scenario, *, use_cache: bool = True) -> ThrowDesign:
    return _cached(
        cache_dir() / cache_file_names(scenario)[0],
        scenario,
        use_cache,
        lambda: compute_design(scenario),
        lambda design: {
            "q_ready_rad": design.q_ready_rad.tolist(),
            "fixed_release": None if design.fixed_release is None else design.fixed_release.to_dict(),
            "catch_states": [(a.tolist(), b.tolist()) for a, b in design.catch_states],
        },
        lambda d: ThrowDesign(
            q_ready_rad=np.array(d["q_ready_rad"]),
            fixed_release=None if d["fixed_release"] is None else FixedRelease.from_dict(d["fixed_release"]),
            catch_states=[(np.array(a), np.array(b)) for a, b in d["catch_states"]],
        ),
    )
