"""Real-time scheduling for the per-tick nodes (plant, controller).

On a loaded machine the kernel's fair scheduler lets other processes run while a 1 kHz node waits to be
scheduled; measured here (benchmarks/bench_ros_loop.py, 2 cores, 5 node processes): with SCHED_FIFO on
the plant and controller the free-run loop went from 2594 to 100 late ticks of 8000 and the lockstep
loop from 0.98x to 1.96x real time. ros2_control's controller manager does the same (SCHED_FIFO,
priority 50). Our loops block in a wait set between ticks, so they do not starve the machine, and the
kernel's RT throttling keeps 5 % of each second for everything else anyway.
"""

from __future__ import annotations

import gc
import os

from cdpr_ros.params import Param

REALTIME_PRIORITY = Param(
    'realtime_priority',
    50,
    'SCHED_FIFO priority of every thread of the node, 1..99; 0: normal '
    'scheduling. Without the right to it (root, CAP_SYS_NICE or an rtprio limit) the node '
    'warns (status realtime_unavailable) and runs with normal scheduling',
    low=0,
    high=99,
)


def make_realtime(priority: int) -> str:
    """Put every thread of this process (DDS threads included) under SCHED_FIFO at ``priority``.

    Threads created later inherit the policy from their creator.

    Args:
        priority: 1..99, or 0 for normal scheduling (nothing is changed).

    Returns:
        '' on success or for 0, else why it was not possible (the process keeps normal scheduling).
    """
    if priority == 0:
        return ''
    if not hasattr(os, 'sched_setscheduler'):
        return 'this platform has no sched_setscheduler'
    param = os.sched_param(priority)
    done: list[int] = []
    try:
        for tid in sorted(int(t) for t in os.listdir('/proc/self/task')):
            os.sched_setscheduler(tid, os.SCHED_FIFO, param)
            done.append(tid)
    except (PermissionError, OSError) as exc:
        for tid in done:  # all or nothing: a half real-time process is harder to reason about
            try:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        return (
            f'SCHED_FIFO priority {priority} refused ({exc}); grant it with an rtprio limit or CAP_SYS_NICE'
        )
    return ''


def freeze_startup_heap() -> int:
    """Collect once, then move every object the garbage collector tracks to its permanent generation.

    Call it once a process's nodes are built, before they spin. A node starts with about 150,000 tracked
    objects (imports, compiled kernels, the robot model); the collector's first full pass over them came
    within the first seconds of a run and stopped the process for 40-150 ms on a 2-core machine beside a
    busy process (up to 0.25 s: the free-run ``state_stale`` at start-up). Frozen, they are never scanned
    again, and a full pass covers only what the run allocates.

    Returns:
        How many objects are frozen.
    """
    gc.collect()
    gc.freeze()
    return gc.get_freeze_count()
