"""The robot of the free-run process tests: the shipped CREATOR with a 4 ms loop instead of 1 ms.

A free-run node set keeps wall time whatever the machine has to spare. At 1 kHz the plant, controller,
feed-forward, recorder and the test's reader together need more than 2 cores can give (the benchmark
measures it: ``benchmarks/bench_ros_loop.py``, docs/known-issues.md). A controller starved again and
again then brakes, rejoins and drifts, and the test judges the overloaded machine instead of the wiring
it is about. At 4 ms the same processes do a quarter of the work per second. The rules behind the
wiring are tested in simulated time at the shipped 1 ms (``tests/test_supervision.py``); the offline
loop at 4 ms follows the same motion (largest error 0.082 mm against 0.098 mm at 1 ms, elasto-static).

The motion is the shipped one (1 m up in 3 s) with ``SETTLE`` s of static-deflection compensation before
it and ``PAUSE`` s at the goal after it, instead of 2 and 3 s: the process tests judge the wiring, and
every second of wall time here is one the whole suite waits.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

import yaml

DT = 0.004     # s, dt_feedback and dt_feedforward of the free-run process tests
SETTLE = 0.5   # s before the motion starts (the motion's settle)
PAUSE = 1.0    # s at the goal after it


def free_run_robot(directory: Path, **sections: Any) -> Path:
    """Write CREATOR with a ``DT`` loop (and ``sections`` replaced) to ``directory``; its path."""
    data = yaml.safe_load((resources.files('cdpr_model') / 'robots' / 'creator.yaml').read_text())
    data['control'].update(dt_feedback=DT, dt_feedforward=DT)
    data['trajectory'].update(settle=SETTLE, pause=PAUSE)
    data.update(sections)
    path = directory / f'creator_{round(DT * 1e3)}ms.yaml'
    path.write_text(yaml.safe_dump(data))
    return path
