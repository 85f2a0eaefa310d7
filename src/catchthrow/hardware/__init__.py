"""The planner as a controller a lab can run: two processes on an LCM bus.

- `station` (hardware/station.py): the simulated hardware. The dynamic
  plant behind Drake's own simulated iiwa driver (position and torque,
  200 Hz) and a WSG 50 driver at 20 Hz, the launcher, and a motion-capture
  stream of the ball, speaking the messages the real drivers speak.
- `controller` (hardware/controller.py): the FSM, predictor, grasp selector,
  throw planners and gripper logic, reading only LCM (status and ball
  frames) and publishing only commands. Its clock is the status messages'.
- `hil` (hardware/hil.py): both on a bus of their own, N launches, an
  ordinary run directory.

The channels and messages are in hardware/bus.py; docs/hardware.md says how
a lab points the controller at a real iiwa, WSG 50 and ball tracker.
"""
