"""The control loop's share of the machine."""

from __future__ import annotations

import os

# SCHED_FIFO priority of the control loop: above every normal process, far below the kernel's own.
REALTIME_PRIORITY = 10


def realtime_scheduling() -> bool:
    """Run this process as SCHED_FIFO if the OS allows it (root, or CAP_SYS_NICE); whether it did."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
    except (AttributeError, PermissionError, OSError):
        return False
    return True


def realtime_permitted() -> bool:
    """Whether the OS would let this process run as SCHED_FIFO (asked by setting it and setting the
    policy back): where it would, the control loop will preempt any normal process."""
    try:
        before = os.sched_getscheduler(0), os.sched_getparam(0)
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
    except (AttributeError, PermissionError, OSError):
        return False
    os.sched_setscheduler(0, before[0], before[1])
    return True
