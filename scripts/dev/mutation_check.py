"""Break the code on purpose and watch the tests that guard it fail.

    python scripts/dev/mutation_check.py

Each case changes one thing in a copy-free way (the file is rewritten, the
tests run, the file restored): every branch of the failure classification
(sim/classify.py) disabled in turn, and each trajectory metric computed from
the plan instead of the simulated trace. Prints, for each, whether a test
failed ("caught"). Exit code 1 if any case is not caught.
"""

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CLASSIFY = "src/catchthrow/sim/classify.py"
CLASSIFY_TESTS = ["tests/test_classify.py", "tests/test_record.py"]
# Each branch's first line, disabled (`if False:`).
BRANCHES = {
    "bounce_out (touched)": "            if contact.touched_hand:\n",
    "workspace_boundary (never touched)": "            if fsm_failure.reason == FailureReason.BOUNCE_OUT:\n",
    "drop": "    if contact.drop_t_s is not None:\n",
    "torque_saturated": "    if contact.torque_saturation_in_throw_s > 0 and (too_fast or missed):\n",
    "joint_speed_exceeded": "    if too_fast:\n",
    "grasp_slip (dynamic)": "    if slip_m is not None and slip_m > scenario.gripper.slip_threshold_m:\n",
    "release_disturbed": "    if contact.disturbed_t_s is not None:\n",
    "sim_error (exception)": "    if error is not None:\n",
    "missed_grasp": "    if missed_grasp is not None:\n",
    "fsm failure": "    if fsm_failure is not None:\n        return fsm_failure\n    if slip",
    "grasp_slip (kinematic)": "    if slip is not None:\n        return slip\n",
    "sim_error (timeout)": "    if landing_error_m is None:\n        return FailureRecord(FailureReason.SIM_ERROR",
    "landing_error": "    if landing_error_m > tolerance_m:\n",
}

# (file, the code, what it becomes, the tests that must catch it)
CASES = {
    "the FSM skips the release clearance": ("src/catchthrow/planning/fsm.py",
        "    if settings.dynamic and fsm.mode in (Mode.GRASP_SUCCESS, Mode.THROW) and fsm.release_clearance is None:",
        "    if False:",
        ["tests/test_fsm.py"]),
    "gamma from the plan": ("src/catchthrow/sim/trial.py",
        "        qd_s, qd_r = qd[i_s], qd[i_r]\n        gamma = float(qd_s @ M @ qd_r / (qd_r @ M @ qd_r))",
        "        qd_s, qd_r = np.asarray(throw.qd_start_radps), traj.velocity(throw.t_release_s)\n        plant.SetPositions(ctx, traj.position(throw.t_release_s))\n        M = plant.CalcMassMatrix(ctx)\n        gamma = float(qd_s @ M @ qd_r / (qd_r @ M @ qd_r))",
        ["tests/test_dynamic_trial.py", "-k", "gamma"]),
    "cycle time from the plan": ("src/catchthrow/sim/record.py",
        "    cycle_time_s = _cycle_time_s(fsm) if release is not None else None",
        "    cycle_time_s = (fsm.throw.t_release_s - fsm.t_detect_s) if release is not None else None",
        ["tests/test_record.py", "-k", "trajectory_metrics"]),
    "max joint speed from the plan": ("src/catchthrow/sim/record.py",
        "        ratios = np.abs(qd) / VELOCITY_LIMIT_RADPS",
        "        ratios = np.abs(throw.trajectory.velocity(t)) / VELOCITY_LIMIT_RADPS if throw is not None else np.abs(qd) / VELOCITY_LIMIT_RADPS",
        ["tests/test_record.py", "-k", "trajectory_metrics"]),
    "the online search stops at a clock budget": ("src/catchthrow/planning/online_release.py",
        "    while probes:\n",
        "    import time\n\n    deadline = time.perf_counter() + 0.0035\n    while probes and time.perf_counter() <= deadline:\n",
        ["tests/test_level3.py", "-k", "not_the_clock"]),
    "the design on the machine's BLAS threads": ("src/catchthrow/planning/design.py",
        '        with threadpool_limits(limits=1, user_api="blas"):',
        '        with threadpool_limits(limits=None, user_api="blas"):',
        ["tests/test_design_threads.py"]),
    "the kept catch states not solved again as a design of their own": ("src/catchthrow/planning/release_design.py",
        "    for states in trail:\n",
        "    for states in []:\n",
        ["tests/test_catch_and_release_design.py", "-k", "drops"]),
}


def _caught(path: str, old: str, new: str, tests: list[str]) -> bool:
    p = ROOT / path
    original = p.read_text()
    assert original.count(old) == 1, old
    try:
        p.write_text(original.replace(old, new))
        rc = subprocess.call([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests],
                             cwd=ROOT, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        return rc != 0
    finally:
        p.write_text(original)


def main() -> int:
    missed = 0
    for name, line in BRANCHES.items():
        indent = line[: len(line) - len(line.lstrip())]
        first = line.split("\n")[0]
        disabled = line.replace(first, f"{indent}if False:  # {first.strip()}", 1)
        caught = _caught(CLASSIFY, line, disabled, CLASSIFY_TESTS)
        missed += not caught
        print(f"classifier branch {name:34s} {'caught' if caught else 'NOT CAUGHT'}", flush=True)
    for name, (path, old, new, tests) in CASES.items():
        caught = _caught(path, old, new, tests)
        missed += not caught
        print(f"{name:52s} {'caught' if caught else 'NOT CAUGHT'}", flush=True)
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main())
