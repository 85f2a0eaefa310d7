# Paper §7 (iii): gripper compliance and slip in the high-acceleration
# throw. In the dynamic fidelity the ball is held by contact, so the
# finger–ball friction coefficient decides whether it slips in the hand
# (`grasp_slip`) or is thrown as planned (the default is 0.8, rubber on felt).
name: gripper_friction
description: >-
  Grasp slip (paper §7 (iii)): the finger–ball friction coefficient from 0.05 to the default 0.8,
  dynamic fidelity, uct, camera perception.
scenario_name: default
scenario_text: "simulation: {fidelity: dynamic}"
planner: uct
trials: 50
seed: 300
grid:
  gripper.friction_coefficient: [0.05, 0.1, 0.2, 0.4, 0.8]
