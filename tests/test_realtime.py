"""Real-time scheduling of the per-tick nodes, in a child process so the test runner keeps its own."""

import subprocess
import sys

PROBE = """
import os, threading
threading.Thread(target=lambda: __import__('time').sleep(1), daemon=True).start()   # a second thread
from cdpr_ros.realtime import make_realtime
reason = make_realtime({priority})
policies = {{os.sched_getscheduler(int(t)) for t in os.listdir('/proc/self/task')}}
print(repr(reason)); print(sorted(policies))
"""


def _run(priority):
    out = subprocess.run(
        [sys.executable, '-c', PROBE.format(priority=priority)], capture_output=True, text=True, timeout=60
    )
    assert out.returncode == 0, out.stderr
    reason, policies = out.stdout.strip().splitlines()
    return eval(reason), eval(policies)


def _fifo_allowed(priority):
    """Whether this machine lets a process take SCHED_FIFO at ``priority``, asked directly (in a child)."""
    code = (f'import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param({priority}))')
    return subprocess.run([sys.executable, '-c', code], capture_output=True, timeout=60).returncode == 0


def test_every_thread_gets_fifo_where_the_machine_allows_it_else_the_refusal_is_given():
    import os
    reason, policies = _run(50)
    if _fifo_allowed(50):
        assert reason == '' and policies == [os.SCHED_FIFO]     # all threads, not just the main one
    else:
        assert 'refused' in reason and policies == [os.SCHED_OTHER]


def test_an_impossible_priority_is_refused_and_leaves_normal_scheduling():
    import os
    reason, policies = _run(100)                              # SCHED_FIFO priorities end at 99
    assert 'SCHED_FIFO priority 100 refused' in reason
    assert policies == [os.SCHED_OTHER]


def test_priority_zero_changes_nothing():
    import os
    reason, policies = _run(0)
    assert reason == '' and policies == [os.SCHED_OTHER]


FREEZE = """
import gc
from cdpr_ros.realtime import freeze_startup_heap
startup = [[i] for i in range(10000)]          # what a node builds before it spins
frozen = freeze_startup_heap()
run = [[i] for i in range(100)]                # what the run allocates
tracked = {id(o) for o in gc.get_objects()}    # what a full collection scans
print(frozen >= len(startup), any(id(o) in tracked for o in startup), all(id(o) in tracked for o in run))
"""


def test_start_up_objects_are_frozen_out_of_the_garbage_collectors_scans():
    # a full collection over a node's start-up objects stopped a free-run plant for 0.25 s (state_stale)
    out = subprocess.run([sys.executable, '-c', FREEZE], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ['True', 'False', 'True']
