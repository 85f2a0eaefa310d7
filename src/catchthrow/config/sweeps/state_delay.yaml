# Paper §7 (i): delay in the joint state measured at t_c, which becomes the
# Hermite segment's initial condition. The throw is planned from the state
# of `throw.state_delay_s` before t_c while the arm has moved on; only the
# torque-driven arm can show what that does (the kinematic fidelity writes
# the planned state into the plant), hence the dynamic fidelity.
name: state_delay
description: >-
  t_c joint-state delay (paper §7 (i)): the throw planned from the state measured 0–40 ms before
  t_c, dynamic fidelity, uct, camera perception.
scenario_name: default
scenario_text: "simulation: {fidelity: dynamic}"
planner: uct
trials: 50
seed: 300
grid:
  throw.state_delay_s: [0.0, 0.005, 0.010, 0.020, 0.040]
