#!/bin/bash
# docs/learning.md's runs: 50 balls with the landing correction and without, on the same seeds,
# in the default (dynamic, camera) fidelity with uct_online, the throw aimed by eq. (11), gravity alone:
# the air off; drag on; drag with 30 rad/s backspin (the Magnus force). With drag the ball tracker
# models it (perception.model_drag: unaware, no ball is caught: docs/effects-and-sweeps.md); it does not
# model spin. A second launcher (examples/02's side_target, its target 20 deg off the muzzle line) with
# drag, to see it hold elsewhere.
# Usage: bash scripts/reproduce/learning.sh OUT_DIR
R=${1:?usage: learning.sh OUT_DIR}
mkdir -p "$R"
AIR="flight: {drag: true}
perception: {model_drag: true}"
catchthrow learn --planner uct_online --balls 50 --seed 300 --out "$R/no_air" || exit 1
catchthrow learn --planner uct_online --balls 50 --seed 300 --scenario_text "$AIR" \
  --out "$R/drag" || exit 1
catchthrow learn --planner uct_online --balls 50 --seed 300 \
  --scenario_text "flight: {drag: true, magnus: true, spin_radps: [0.0, 30.0, 0.0]}
perception: {model_drag: true}" --out "$R/drag_backspin" || exit 1
catchthrow learn --planner uct_online --balls 50 --seed 300 \
  --scenario_text "$(cat src/catchthrow/designs/side_target.yaml)
$AIR" --out "$R/side_target_drag" || exit 1
# Sorting: two bins 0.5 m apart, across the line to the target, in turn (the air off).
catchthrow learn --planner uct_online --balls 50 --seed 300 --sort_apart_m 0.5 --out "$R/sort_0p5m" || exit 1
