"""The Fast DDS profile the nodes run with unless the user chose one: a short participant lease.

A node that dies without a clean DDS shutdown (SIGKILL, a crash) stays matched until its participant
lease runs out, 20 s by Fast DDS's default, and meanwhile every writer it read from pays for it on
each publish: a 1 kHz publisher here went from 12 us to 110-480 us per publish after its reader was
killed, enough to make the plant and the feed-forward miss free-run ticks while a restarted
controller rejoins. The shipped profile (``config/fastdds_profile.xml``) announces a 2 s lease, so the
others drop a dead node within about 2 s (measured: back to 12 us). Other middlewares ignore it.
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
