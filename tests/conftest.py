"""Test session set-up: an isolated ROS graph, ROS tests in killable child processes, no orphan left."""

from __future__ import annotations

import faulthandler
import json
import os
import select
import signal
import subprocess
import sys
import tempfile
import time
import zlib
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
from _pytest.runner import runtestprotocol

# One ROS graph per test session, and per pytest-xdist worker: its own domain id and localhost-only
# discovery, set before any rclpy import so that every node it starts (in-process or child) inherits them.
# Each gets a block of four ids (cdpr-experiment --jobs takes the next ones), sessions spread over 56.
_WORKER = int(os.environ.get('PYTEST_XDIST_WORKER', 'gw0')[2:] or 0)
_WORKERS = int(os.environ.get('PYTEST_XDIST_WORKER_COUNT', '1'))
_SESSION = zlib.crc32(os.environ.get('PYTEST_XDIST_TESTRUNUID', str(os.getpid())).encode())
os.environ['ROS_DOMAIN_ID'] = str(1 + 4 * ((_SESSION * _WORKERS + _WORKER) % 56))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'


# No test may hang the suite. Fast DDS 2.14 can deadlock while destroying entities (issue 6502; seen
# here in a long-lived test process that had created and destroyed many probes), so the pytest
# process itself creates no DDS entity: a test marked ``ros_process`` runs, set-up, call and teardown,
# in a forked child that the session kills at its deadline. faulthandler's watchdog is a C thread: it
# fires even when the main thread is stuck in C holding the GIL, writes every thread's stack and
# exits. Nodes started by NodeGroup get SIGINT when the process that started them dies (PR_SET_PDEATHSIG).
TEST_TIME_LIMIT = 300.0   # s, per test, fixtures included (the slowest here takes under 100)
ROS_MARK = 'ros_process'
WALL_MARK = 'wall_clock'

HELPERS = Path(__file__).parent / 'helpers'


@pytest.fixture
def ros_context() -> Iterator[None]:
    """Rclpy for one test (a ``ros_process`` test: in its forked child); shut down after it."""
    import rclpy
    rclpy.init()
    try:
        yield
    finally:
        rclpy.try_shutdown()


def experiment_json(*args: str, timeout: float = 300.0) -> Any:
    """Run ``cdpr-experiment ARGS --json --no-plots``; its printed results (it must exit 0)."""
    proc = subprocess.run(['cdpr-experiment', *args, '--json', '--no-plots'], capture_output=True, text=True,
                          timeout=timeout)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.fixture(scope='session')
def python() -> str:
    return sys.executable


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        '--known-defects',
        action='store_true',
        help='also run the tests of known defects (docs/known-issues.md): they fail now and then',
    )


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        'markers', 'known_defect: exercises a known defect (docs/known-issues.md); run with --known-defects'
    )
    config.addinivalue_line(
        'markers',
        f'{ROS_MARK}: creates DDS entities in the test process: runs in a forked child '
        'killed at its deadline',
    )
    config.addinivalue_line(
        'markers',
        f'{WALL_MARK}: runs a node set on the wall clock (free-run): one such test at a time (xdist group)',
    )
    config.pluginmanager.register(HangGuard(), 'cdpr_hang_guard')
    if not hasattr(config, 'workerinput'):        # this session's first process (xdist's controller)
        warm_numba_kernels()


def warm_numba_kernels() -> None:
    """Every cached numba kernel compiled once, before any worker or node starts (cdpr_model.study.warm).

    ``make build`` compiles them; a workspace built otherwise (colcon alone, or sources edited since) may
    not have them. On an empty cache the workers and the nodes they start would each compile the same
    kernels at once: in one fresh clone a free-run plant beside them missed its test's 120 s deadline.
    """
    from cdpr_model.study.warm import warm_in_processes
    try:
        took = warm_in_processes(TEST_TIME_LIMIT)
    except RuntimeError as e:
        raise pytest.UsageError(str(e)) from e
    print(f'numba kernels ready in {took:.1f} s', file=sys.stderr)


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    # Under pytest-xdist (--dist loadgroup) the tests of node sets on the wall clock run one at a time on
    # one worker, beside the others: two free-running node sets at once would each get half the cores.
    for item in items:
        if item.get_closest_marker(WALL_MARK) is not None:
            item.add_marker(pytest.mark.xdist_group(WALL_MARK))
    if config.getoption('--known-defects'):
        return
    skip = pytest.mark.skip(reason='known defect (docs/known-issues.md): run with --known-defects')
    for item in items:
        if 'known_defect' in item.keywords:
            item.add_marker(skip)


def pytest_sessionstart(session: pytest.Session) -> None:
    # the temporary base directory is made here, so that every forked test shares it
    factory = getattr(session.config, '_tmp_path_factory', None)
    if factory is not None:
        factory.getbasetemp()


class HangGuard:
    """A test that runs in this process: its hang guard covers its fixtures' set-up and teardown too."""

    @pytest.hookimpl(hookwrapper=True)
    def pytest_runtest_protocol(self, item: pytest.Item, nextitem: pytest.Item | None) -> Iterator[None]:
        if item.get_closest_marker(ROS_MARK) is not None:
            # forked: the child arms its own (a watchdog thread armed here would be half-copied into it)
            yield
            return
        faulthandler.dump_traceback_later(TEST_TIME_LIMIT, exit=True)
        try:
            yield
        finally:
            faulthandler.cancel_dump_traceback_later()


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> bool | None:
    if item.get_closest_marker(ROS_MARK) is None:
        return None
    item.ihook.pytest_runtest_logstart(nodeid=item.nodeid, location=item.location)
    for report in run_forked(item, nextitem):
        item.ihook.pytest_runtest_logreport(report=report)
    # What this process set up for earlier tests (a module's fixtures) and the next one does not need is
    # torn down here, as the child's teardown did for its own copy.
    item.session._setupstate.teardown_exact(nextitem)
    item.ihook.pytest_runtest_logfinish(nodeid=item.nodeid, location=item.location)
    return True


def _child(item: pytest.Item, nextitem: pytest.Item | None, out_fd: int, stacks: str) -> None:
    """In the forked child: run the whole protocol, send the serialised reports, exit without cleanup."""
    code = 0
    try:
        with open(stacks, 'w') as f:
            faulthandler.dump_traceback_later(TEST_TIME_LIMIT, exit=True, file=f)
            reports = runtestprotocol(item, nextitem=nextitem, log=False)
            data = [
                item.config.hook.pytest_report_to_serializable(config=item.config, report=r) for r in reports
            ]
            with os.fdopen(out_fd, 'wb') as out:
                out.write(json.dumps(data).encode())
    except BaseException:       # noqa: B036 - nothing may escape a forked child
        code = 1
    finally:
        os._exit(code)


def _failed_report(item: pytest.Item, why: str) -> Any:
    return pytest.TestReport(
        item.nodeid, item.location, {x: 1 for x in item.keywords}, 'failed', why, 'call', [], 0.0
    )


def run_forked(item: pytest.Item, nextitem: pytest.Item | None) -> list[Any]:
    """Run one test in a forked child; kill it (and its process group's nodes) at the deadline."""
    fd, stacks = tempfile.mkstemp(prefix='cdpr-test-stacks-')
    os.close(fd)
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.close(r)
        _child(item, nextitem, w, stacks)
    os.close(w)
    chunks: list[bytes] = []
    deadline = time.monotonic() + TEST_TIME_LIMIT + 30.0
    timed_out = False
    with os.fdopen(r, 'rb', buffering=0) as pipe:
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                timed_out = True
                os.kill(pid, signal.SIGKILL)
                break
            ready, _, _ = select.select([pipe], [], [], min(left, 1.0))
            if ready:
                chunk = pipe.read(1 << 16)
                if not chunk:
                    break
                chunks.append(chunk)
    _, status = os.waitpid(pid, 0)
    text = Path(stacks).read_text(errors='replace')
    os.unlink(stacks)
    if timed_out or not chunks:
        why = 'killed at its deadline' if timed_out else f'the test process died (wait status {status})'
        return [_failed_report(item, f'{why}; its threads at the watchdog:\n{text}')]
    data = json.loads(b''.join(chunks))
    return [item.config.hook.pytest_report_from_serializable(config=item.config, data=d) for d in data]
