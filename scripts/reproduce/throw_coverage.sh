#!/bin/bash
# docs/throw-coverage.md's runs: the throw planner against the throw oracle over the default target
# grid, for the default launcher and for examples/02's (side_target: 4.0 m, muzzle 1.2 m, 6.2-6.8 m/s,
# 20-24 deg); the run-time targets' trials; the up-front
# report for the default scenario and for a launcher aimed straight at the robot.
# Usage: bash scripts/reproduce/throw_coverage.sh OUT_DIR
R=${1:?usage: throw_coverage.sh OUT_DIR}
mkdir -p "$R"
catchthrow throw-coverage --workers 2 --out "$R/default"
catchthrow throw-coverage --scenario_text "$(cat src/catchthrow/designs/side_target.yaml)" --workers 2 \
  --out "$R/side_target"
for T in 1.3,0,0 1.256,0.336,0 1.126,0.65,0 1.126,-0.65,0 1.0,0,0 1.6,0,0 1.5,0.5,0 1.2,0.3,0.4; do
  catchthrow experiment --planner uct_online --trials 20 --seed 300 --workers 2 --target_m $T \
    --out "$R/target_${T//,/_}" || exit 1
done
catchthrow feasibility --json "$R/feasibility_default.json"
catchthrow feasibility --scenario_text "launcher: {muzzle_height_m: 1.1, speed_mps_range: [6.0, 6.8], \
elevation_deg_range: [18.0, 24.0], azimuth_deg_range: [-4.0, 4.0]}" --json "$R/feasibility_straight.json"
