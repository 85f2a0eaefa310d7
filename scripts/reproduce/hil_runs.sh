#!/bin/bash
# docs/hardware.md's runs: in-process mocap against catchthrow hil, default, seeds 300-349.
# Usage: bash scripts/reproduce/hil_runs.sh OUT_DIR   (then: python scripts/reproduce/hil_table.py OUT_DIR/*)
# A hil run that lost its controller exits 1 and is still a run: go on.
R=${1:?usage: hil_runs.sh OUT_DIR}
mkdir -p "$R"
for P in uct uct_online; do
  catchthrow experiment --scenario_text '{perception: {mode: mocap}}' --planner $P --trials 50 --seed 300 \
    --out "$R/inproc_$P" --workers 2
done
for P in uct uct_online; do
  catchthrow hil --planner $P --trials 50 --seed 300 --out "$R/hil_rt1_$P"
done
for P in uct uct_online; do
  catchthrow hil --planner $P --trials 50 --seed 300 --out "$R/hil_rt025_wsg1ms_$P" --realtime_rate 0.25 --wsg_period_s 0.001
done
catchthrow hil --planner uct_online --trials 30 --seed 300 --out "$R/hil_rt025_uct_online" --realtime_rate 0.25
catchthrow hil --planner uct_online --trials 30 --seed 300 --out "$R/hil_rt025_next_uct_online" --realtime_rate 0.25 \
  --wsg_schedule next
