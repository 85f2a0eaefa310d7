"""The LCM bus: its address, channels and messages, and the rates and limits
of the real drivers they stand for.

The iiwa and the WSG 50 speak Drake's driver messages on the channels
`drake-iiwa-driver` and `drake-schunk-driver` use. The ball and the trial's
bookkeeping have channels of their own:

| channel | message | from → to | what |
|---|---|---|---|
| IIWA_STATUS | lcmt_iiwa_status | station → controller | 200 Hz; `utime` is the station's clock |
| IIWA_COMMAND | lcmt_iiwa_command | controller → station | joint positions and feed-forward torques; `utime` is the status answered |
| SCHUNK_WSG_STATUS | lcmt_schunk_wsg_status | station → controller | 20 Hz; width (mm), speed (mm/s), force (N) |
| SCHUNK_WSG_COMMAND | lcmt_schunk_wsg_command | controller → station | target width (mm), force (N) |
| BALL_MOCAP | lcmt_scope | station → controller | one frame: `utime` the exposure time, `value` = [x, y, z] of the ball's centre in the world frame (m) |
| CATCHTHROW_LAUNCH | lcmt_scope | station → controller | `utime` the launch time, `value` = [trial seed, 1 while the trial runs / 0 once it has ended] (20 Hz) |
| CATCHTHROW_CONTROLLER | lcmt_scope | controller → station | `value` = [trial seed or −1, FSM mode index, 1 when at ready and waiting] (20 Hz) |
| CATCHTHROW_FSM | bytes | controller → station | the controller's FSM state (pickled), on each change: what the station records the trial with |

Everything stays on this machine: the default bus and every bus `hil`
makes are `udpm` with `ttl=0`, which the kernel loops back and never sends
out.
"""

from __future__ import annotations

import pickle
import random

import numpy as np

IIWA_STATUS = "IIWA_STATUS"
IIWA_COMMAND = "IIWA_COMMAND"
WSG_STATUS = "SCHUNK_WSG_STATUS"
WSG_COMMAND = "SCHUNK_WSG_COMMAND"
BALL_MOCAP = "BALL_MOCAP"
LAUNCH = "CATCHTHROW_LAUNCH"
CONTROLLER = "CATCHTHROW_CONTROLLER"
FSM = "CATCHTHROW_FSM"

MULTICAST_GROUP = "239.255.76.67"  # Drake's default LCM group
DEFAULT_URL = f"udpm://{MULTICAST_GROUP}:7667?ttl=0"

# The real drivers (drake-iiwa-driver's position-and-torque app; drake-schunk-driver's loop).
IIWA_PERIOD_S = 0.005
WSG_PERIOD_S = 0.05
# The real iiwa driver aborts on an external torque above these, per joint.
EXTERNAL_TORQUE_TRIP_NM = 60.0 * np.array([1.0, 1.0, 1.0, 0.5, 0.2, 0.2, 0.1])
# ... and on a command that arrives within this long of its first status.
FIRST_COMMAND_DELAY_S = 0.25
# It clamps commanded positions this far inside the joint limits.
COMMAND_LIMIT_MARGIN_RAD = np.deg2rad(1.0)


def private_url(rng: random.Random | None = None) -> str:
    """A bus of its own on this machine: Drake's group, a random port, ttl=0."""
    port = (rng or random.SystemRandom()).randrange(20000, 60000)
    return f"udpm://{MULTICAST_GROUP}:{port}?ttl=0"


def check_local(url: str) -> str:
    """`url` if it cannot leave this machine (memq, or udpm with ttl=0); else ValueError."""
    if url.startswith("memq://"):
        return url
    if url.startswith("udpm://") and "ttl=0" in url.split("?", 1)[-1].split("&"):
        return url
    raise ValueError(f"--lcm_url: {url!r} could leave this machine (allowed: memq://, or udpm://… with ttl=0)")


def encode_fsm(fsm) -> bytes:
    return pickle.dumps(fsm, protocol=pickle.HIGHEST_PROTOCOL)


def decode_fsm(data: bytes):
    return pickle.loads(data)
