"""Real-time scheduling for a node's own loop thread, as the dVRK runs its control loops.

On a busy 2-core machine a thread under the normal scheduler wakes late: ik_controller's
1-kHz loop woke with gaps of 8-26 ms at p99 beside the whole graph, so it ran its periods
in bunches. Under ``SCHED_FIFO`` the kernel runs it as soon as it wakes (p99 gap 2.0-2.5
ms in the same conditions, docs/performance.md). Only a loop that sleeps between periods
may ask for it: a thread that never sleeps would starve the others on its core (the
kernel's real-time throttling still leaves them 5 %). Linux lets root, a process with
CAP_SYS_NICE or one whose RLIMIT_RTPRIO allows the priority do it; otherwise the thread
keeps the normal scheduler and says why.
"""
from __future__ import annotations

import os

__all__ = ['MAX_PRIORITY', 'schedule_this_thread']

#: SCHED_FIFO priorities run 1..99 on Linux; 0 keeps the normal scheduler.
MAX_PRIORITY = 99


def schedule_this_thread(priority: int) -> str:
    """Put the calling thread under SCHED_FIFO at ``priority`` (1..99; 0: leave it under
    the normal scheduler). What is in effect, to report: ``'SCHED_FIFO 10'``, ``'normal'``,
    or ``'normal (SCHED_FIFO 10 refused: <reason>)'``. ValueError for a priority outside
    0..99."""
    if isinstance(priority, bool) or not isinstance(priority, int) or \
            not 0 <= priority <= MAX_PRIORITY:
        raise ValueError(f'a real-time priority is an integer in 0..{MAX_PRIORITY}, '
                         f'got {priority!r}')
    if priority == 0:
        return 'normal'
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (OSError, AttributeError) as err:
        return f'normal (SCHED_FIFO {priority} refused: {err})'
    return f'SCHED_FIFO {priority}'
