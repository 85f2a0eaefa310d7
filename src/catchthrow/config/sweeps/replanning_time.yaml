# The paper's sensitivity of the cycle-time reduction to the baseline's
# replanning time, against our simulated sequential baseline.
#
# Paper §6.1 F: "even with conservative assumptions (50 ms replanning time),
# the cycle time reduction was 9.5 %; at the expected median value (145 ms),
# it reached 34.0 %". The paper's baseline was not simulated: its times were
# computed from the measured UCT phases plus a stop-start pause (Table 4:
# baseline ≥ 1.294 s with the 300 ms rest, 34 % headline). Ours is simulated
# (`throw.planner: sequential`): every joint decelerates to rest, rests
# `throw.sequential_rest_s` (the replanning time), then throws from rest to
# the same release state. The report pairs each baseline cell with the `uct`
# cell on the same seeds: (B − A) / B with a 95 % interval, beside the paper.
name: replanning_time
description: >-
  Cycle-time reduction of uct over the simulated sequential baseline against the baseline's replanning
  (rest) time: the paper's sensitivity analysis (§6.1 F: 50 ms → 9.5 %, 145 ms → 34.0 %; 300 ms rest → 34 %,
  Table 4), default scenario, camera perception, the paper's 150 seeds.
scenario_name: default
trials: 150
seed: 300
reference: uct
cells:
  - label: uct
    overrides: "throw: {planner: uct}"
  - label: sequential_rest_000ms
    overrides: "throw: {planner: sequential, sequential_rest_s: 0.0}"
  - label: sequential_rest_050ms
    overrides: "throw: {planner: sequential, sequential_rest_s: 0.050}"
    paper_reduction_pct: 9.5
  - label: sequential_rest_145ms
    overrides: "throw: {planner: sequential, sequential_rest_s: 0.145}"
    paper_reduction_pct: 34.0
  - label: sequential_rest_300ms
    overrides: "throw: {planner: sequential, sequential_rest_s: 0.300}"
    paper_reduction_pct: 34.0
