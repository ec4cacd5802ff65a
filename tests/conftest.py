"""Test session set-up: an isolated ROS graph and process helpers that never leave an orphan."""

from __future__ import annotations

import faulthandler
import os
import signal
import subprocess
import sys
from pathlib import Path
from typing import Iterator

import pytest

# One ROS graph per test session: its own domain id and localhost-only discovery, set before any
# rclpy import so that every node this session starts (in-process or child) inherits them.
os.environ['ROS_DOMAIN_ID'] = str(1 + os.getpid() % 100)
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

from cdpr_bringup_scripts.processes import interrupt_when_parent_dies  # noqa: E402

# A test that hangs (a Fast DDS deadlock, issue 6502, hung the test process three times) must fail the session in
# minutes, not stall CI for its whole budget: faulthandler's watchdog is a C thread, so it fires even
# when the main thread is stuck in C holding the GIL; it prints every thread's stack and exits 1.
# Nodes started by NodeGroup get SIGINT when this process dies (PR_SET_PDEATHSIG).
TEST_TIME_LIMIT = 600.0   # s, per test (the slowest here, the crash-restart scenario, takes under 90)

HELPERS = Path(__file__).parent / 'helpers'


class Processes:
    """Start child processes in their own process group; stop them SIGINT -> SIGKILL."""

    def __init__(self) -> None:
        self.children: list[subprocess.Popen[str]] = []

    def start(self, *args: str) -> subprocess.Popen[str]:
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
                                preexec_fn=interrupt_when_parent_dies)
        self.children.append(proc)
        return proc

    def stop_all(self) -> None:
        for proc in self.children:
            if proc.poll() is None:
                os.killpg(proc.pid, signal.SIGINT)
        for proc in self.children:
            try:
                proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(timeout=5)


@pytest.fixture
def processes() -> Iterator[Processes]:
    procs = Processes()
    try:
        yield procs
    finally:
        procs.stop_all()


@pytest.fixture(scope='session')
def python() -> str:
    return sys.executable


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption('--known-defects', action='store_true',
                     help='also run the tests of known defects (README), which fail now and then on this stack')


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line('markers', 'known_defect: exercises a known defect (README); run with --known-defects')


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption('--known-defects'):
        return
    skip = pytest.mark.skip(reason='known defect (README, "Known defects"): run with --known-defects')
    for item in items:
        if 'known_defect' in item.keywords:
            item.add_marker(skip)


@pytest.fixture(autouse=True)
def hang_guard() -> Iterator[None]:
    faulthandler.dump_traceback_later(TEST_TIME_LIMIT, exit=True)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
