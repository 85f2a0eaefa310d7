# Paper §7 (iii): slip of the held ball in the launch phase. In the dynamic
# fidelity the fingers hold the ball by contact (point contact, SAP), with a
# force each that the gripper controller limits to `gripper.grip_force_n`
# (the WSG 50: 80 N); a weaker grip lets the ball move in the hand or drop
# while the throw accelerates it, and the fingers' compliance shows in the
# hold point the release trim corrects for.
name: grip_force
description: >-
  Grip force and slip (paper §7 (iii)): each finger's force limit from 2 N to the WSG 50's 80 N,
  dynamic fidelity, uct, camera perception.
scenario_name: default
scenario_text: "simulation: {fidelity: dynamic}"
planner: uct
trials: 50
seed: 300
grid:
  gripper.grip_force_n: [2.0, 5.0, 10.0, 20.0, 40.0, 80.0]
