"""Point the CMake exports of the ROS 2 PyPI wheels at this interpreter.

The wheels' exported targets (share/*/cmake/*Export.cmake) name include directories of the image the
wheels were built in (/opt/python/cp3XX-cp3XX/...). CMake refuses imported targets whose include
paths do not exist, so building cdpr_msgs fails until those strings name this venv's Python headers
and numpy headers. Idempotent: a second run finds nothing to rewrite.
"""

from __future__ import annotations

import re
import sys
import sysconfig
from pathlib import Path

import numpy

_BUILD_PYTHON = re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+")
_BUILD_NUMPY = re.compile(
    r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/(?:_core|core)/include"
)


def main() -> int:
    """Rewrite the wheel build paths in every CMake file under the venv's share/ folder."""
    share = Path(sys.prefix) / "share"
    include = sysconfig.get_paths()["include"]
    numpy_include = numpy.get_include()
    changed = 0
    for path in share.glob("**/*.cmake"):
        text = path.read_text(encoding="utf-8", errors="surrogateescape")
        new = _BUILD_NUMPY.sub(numpy_include, _BUILD_PYTHON.sub(include, text))
        if new != text:
            path.write_text(new, encoding="utf-8", errors="surrogateescape")
            changed += 1
    print(f"fix_ros_wheel_cmake: rewrote {changed} CMake file(s) under {share}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
