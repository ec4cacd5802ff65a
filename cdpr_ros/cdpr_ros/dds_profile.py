"""The Fast DDS profile the nodes run with unless the user chose one: user data over UDP only.

Fast DDS 2.14's shared-memory transport does not survive a node that dies without a clean DDS
shutdown (SIGKILL, a crash): its port stays behind, every writer that kept writing to it slowed from
10 us to 115 us per publish at 1 kHz until the dead node's lease ran out (20 s), and a restarted
controller sometimes matched but never received. rmw_fastrtps adds the shared-memory transport
itself under ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, so the profile does not remove it: it gives
every participant a UDPv4 default unicast locator, and a participant that announces no shared-memory
locator is never written to through shared memory. Measured: the same 1 kHz round-trip floor and
lockstep speed as with shared memory, and publishes stay at 10 us after a reader is killed.

An earlier version also shortened the participant lease to 2 s; that made Fast DDS's lease check
run ten times as often, and it deadlocks against the removal of a peer's writers (Fast DDS issue
6502, seen here in the test process), so the lease is Fast DDS's default again. Other middlewares
ignore the file.
"""

from __future__ import annotations

import os
from pathlib import Path

from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

# Fast DDS 2.x (Jazzy) reads the first, 3.x the second; either set by the user wins.
PROFILE_VARIABLES = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def shipped_profile() -> Path:
    """Path of the installed profile (share/cdpr_ros/config/fastdds_profile.xml).

    Raises:
        FileNotFoundError: the package or the file is not installed.
    """
    try:
        path = Path(get_package_share_directory('cdpr_ros')) / 'config' / 'fastdds_profile.xml'
    except PackageNotFoundError as exc:
        raise FileNotFoundError(f'cdpr_ros is not installed: {exc}') from exc
    if not path.is_file():
        raise FileNotFoundError(f'{path} is missing')
    return path


def use_shipped_profile(environ: dict[str, str] | None = None) -> str:
    """Point Fast DDS at the shipped profile unless a profile file is already chosen.

    Must run before the process's first DDS participant is created (before ``rclpy.init``).

    Args:
        environ: the environment to change (default: this process's ``os.environ``).

    Returns:
        The profile file in effect, or '' if none could be found (Fast DDS defaults then apply).
    """
    env = os.environ if environ is None else environ
    chosen = next((env[v] for v in PROFILE_VARIABLES if env.get(v)), '')
    if chosen:
        return chosen
    try:
        path = str(shipped_profile())
    except FileNotFoundError:
        return ''
    for variable in PROFILE_VARIABLES:
        env[variable] = path
    return path
