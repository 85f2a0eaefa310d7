# Paper §7 (i): measurement noise on the joint state at t_c (per joint,
# Gaussian, from the trial's seed), position and velocity separately, each
# from about an encoder's resolution to a coarse estimate. Dynamic fidelity:
# the controller meets the noisy plan from where the arm really is.
name: state_noise
description: >-
  t_c joint-state noise (paper §7 (i)): Gaussian noise on the measured position or velocity the
  throw is planned from, dynamic fidelity, uct, camera perception.
scenario_name: default
scenario_text: "simulation: {fidelity: dynamic}"
planner: uct
trials: 50
seed: 300
cells:
  - {label: no_noise, overrides: "throw: {state_noise_position_std_rad: 0.0, state_noise_velocity_std_radps: 0.0}"}
  - {label: position_0.2mrad, overrides: "throw: {state_noise_position_std_rad: 0.0002, state_noise_velocity_std_radps: 0.0}"}
  - {label: position_0.5mrad, overrides: "throw: {state_noise_position_std_rad: 0.0005, state_noise_velocity_std_radps: 0.0}"}
  - {label: position_1mrad, overrides: "throw: {state_noise_position_std_rad: 0.001, state_noise_velocity_std_radps: 0.0}"}
  - {label: position_2mrad, overrides: "throw: {state_noise_position_std_rad: 0.002, state_noise_velocity_std_radps: 0.0}"}
  - {label: velocity_5mradps, overrides: "throw: {state_noise_position_std_rad: 0.0, state_noise_velocity_std_radps: 0.005}"}
  - {label: velocity_10mradps, overrides: "throw: {state_noise_position_std_rad: 0.0, state_noise_velocity_std_radps: 0.01}"}
  - {label: velocity_20mradps, overrides: "throw: {state_noise_position_std_rad: 0.0, state_noise_velocity_std_radps: 0.02}"}
  - {label: velocity_50mradps, overrides: "throw: {state_noise_position_std_rad: 0.0, state_noise_velocity_std_radps: 0.05}"}
