# Paper §7 (iii): the gripper's compliance in the launch phase. In the dynamic
# fidelity each finger is a PD on its joint (`gripper.finger_stiffness_npm`,
# `finger_damping_nspm`, force limited to `grip_force_n`) squeezing a soft
# ball by contact: a softer finger follows the closing ramp less closely,
# squeezes less, and lets the ball move in the hand as the throw accelerates it.
# The damping is scaled with the square root of the stiffness (the same
# damping ratio, about 0.6 for a 50 g finger).
name: finger_stiffness
description: >-
  Gripper compliance (paper §7 (iii)): each finger's PD stiffness from 500 N/m to the default 20 kN/m,
  damping ratio kept, dynamic fidelity, uct, camera perception.
scenario_name: default
scenario_text: "simulation: {fidelity: dynamic}"
planner: uct
trials: 50
seed: 300
cells:
  - {label: stiffness_0.5kNpm, overrides: "gripper: {finger_stiffness_npm: 500.0, finger_damping_nspm: 6.3}"}
  - {label: stiffness_2kNpm, overrides: "gripper: {finger_stiffness_npm: 2000.0, finger_damping_nspm: 12.6}"}
  - {label: stiffness_5kNpm, overrides: "gripper: {finger_stiffness_npm: 5000.0, finger_damping_nspm: 20.0}"}
  - {label: stiffness_20kNpm, overrides: "gripper: {finger_stiffness_npm: 20000.0, finger_damping_nspm: 40.0}"}
