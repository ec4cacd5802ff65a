"""Start node executables the way ``ros2 run`` finds them, and stop them without orphans."""

from __future__ import annotations

import collections
import ctypes
import os
import signal
import subprocess
import threading
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_prefix

from cdpr_ros.node_main import STOP_WITH_PARENT


def executable(package: str, name: str) -> Path:
    """Path of a node executable: ``<prefix of package>/lib/<package>/<name>``, as ``ros2 run`` resolves it.

    Raises:
        FileNotFoundError: the package or the executable is not installed.
    """
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError as exc:
        raise FileNotFoundError(
            f'package {package!r} not found in the ament index (is env.sh sourced?)'
        ) from exc
    path = Path(prefix) / 'lib' / package / name
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'no executable {name!r} in {path.parent}')
    return path


def _yaml_value(v: Any) -> Any:
    """A parameter value as ROS reads it: numbers in lists as floats, an enum member as its value.

    A ROS parameter's type is fixed, so ``[1, 2.5]`` must be a double array.
    """
    if isinstance(v, (list, tuple)) and not all(isinstance(x, str) for x in v):
        return [float(x) for x in v]
    if isinstance(v, (list, tuple)):
        return [str(x) for x in v]
    if isinstance(v, str):
        return str(v)
    return v


def _ros_text(v: Any) -> str:
    """A value in ``-p NAME:=VALUE`` form (YAML: lists and bools too; strings always strings)."""
    if isinstance(v, bool):
        return 'true' if v else 'false'
    if isinstance(v, (list, tuple)) and v and all(isinstance(x, str) for x in v):
        return '[' + ', '.join("'" + x.replace("'", "''") + "'" for x in v) + ']'
    if isinstance(v, (list, tuple)):
        return '[' + ', '.join(repr(float(x)) for x in v) + ']'
    if isinstance(v, str):
        return "'" + v.replace("'", "''") + "'"       # YAML single-quoted: always a string
    return str(v)


def params_document(params: Mapping[str, Mapping[str, Any]]) -> str:
    """A ``--params-file`` document: for each node pattern (``/ns/name``, ``/**``) its parameters."""
    doc = {pattern: {'ros__parameters': {k: _yaml_value(v) for k, v in p.items()}}
           for pattern, p in params.items()}
    return yaml.safe_dump(doc, sort_keys=False)


def params_file(namespace: str, params: Mapping[str, Mapping[str, Any]]) -> str:
    """A ``--params-file`` document giving each named node of ``namespace`` its parameters."""
    ns = namespace.rstrip('/')
    return params_document({f'{ns}/{name}': p for name, p in params.items()})


@dataclass(frozen=True)
class NodeSpec:
    """One node to start as ``ros2 run`` does: the one place its command line is made.

    The launcher, the composition, the experiment's ROS backend and ``tools/run_by_hand.py`` start their
    nodes from these.
    """

    package: str
    executable: str
    namespace: str = ''
    name: str = ''                                   # '': the executable's own node name
    params: Mapping[str, Any] = field(default_factory=dict)     # -p NAME:=VALUE each, after the files
    params_files: tuple[str, ...] = ()               # --params-file each, in order
    arguments: tuple[str, ...] = ()                  # before --ros-args (a composition's node names)
    extra: tuple[str, ...] = ()                      # more --ros-args (remaps, log levels)

    @property
    def label(self) -> str:
        """``namespace/name`` of the node, for messages."""
        return f'{self.namespace.rstrip("/")}/{self.name or self.executable}'

    def ros_args(self) -> list[str]:
        """``--ros-args``: namespace, name, parameter files, parameters, the rest."""
        args = ['--ros-args']
        if self.namespace:
            args += ['-r', f'__ns:={self.namespace}']
        if self.name:
            args += ['-r', f'__node:={self.name}']
        for path in self.params_files:
            args += ['--params-file', path]
        for key, value in self.params.items():
            args += ['-p', f'{key}:={_ros_text(value)}']
        return [*args, *self.extra]

    def argv(self) -> list[str]:
        """Everything after the executable."""
        return [*self.arguments, *self.ros_args()]


def ros_args(namespace: str = '', params: dict[str, Any] | None = None, name: str | None = None) -> list[str]:
    """``--ros-args`` for a namespace, a node name and parameters (:meth:`NodeSpec.ros_args`)."""
    return NodeSpec('', '', namespace, name or '', params or {}).ros_args()


PR_SET_PDEATHSIG = 1             # <linux/prctl.h>


def interrupt_when_parent_dies() -> None:
    """In the child before exec: SIGINT it if the bring-up dies, even by SIGKILL (Linux prctl).

    Without it a bring-up killed by a timeout or the OOM killer leaves its nodes running, still
    talking on the graph (measured: four orphans of a killed experiment kept a lockstep loop alive).
    """
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, signal.SIGINT)
    except (OSError, AttributeError):
        pass                         # not Linux: the NodeGroup's own stop is all there is


@dataclass
class NodeProcess:
    """One running node with the tail of its output."""

    label: str
    proc: subprocess.Popen[str]
    tail: collections.deque[str] = field(default_factory=lambda: collections.deque(maxlen=40))
    reader: threading.Thread | None = None      # drains its output
    lines: int = 0                              # how many lines it wrote so far

    def last_lines(self) -> str:
        """The newest lines the process wrote, for an error message."""
        return ''.join(self.tail)

    def cpu_seconds(self) -> float:
        """User + system CPU time the process has used so far, s (Linux /proc)."""
        try:
            fields = Path(f'/proc/{self.proc.pid}/stat').read_text().rsplit(')', 1)[1].split()
        except OSError:
            return float('nan')
        return (int(fields[11]) + int(fields[12])) / os.sysconf('SC_CLK_TCK')


class NodeGroup:
    """Processes started together and stopped together: SIGINT, then a timeout, then SIGKILL."""

    def __init__(self, echo: bool = False) -> None:
        self.nodes: list[NodeProcess] = []
        self.echo = echo            # also print each process's output, prefixed with its label

    def start(self, package: str, name: str, args: Sequence[str], label: str | None = None) -> NodeProcess:
        """Start ``package``/``name`` with ``args`` in its own process group."""
        return self.start_command([str(executable(package, name)), *args], label or f'{package}/{name}')

    def start_node(self, spec: NodeSpec) -> NodeProcess:
        """Start the node ``spec`` describes, labelled ``namespace/name``."""
        return self.start(spec.package, spec.executable, spec.argv(), spec.label)

    def start_command(self, argv: Sequence[str], label: str) -> NodeProcess:
        """Start any command line in its own process group, stopped with the others."""
        # STOP_WITH_PARENT: the node also watches for itself that its bring-up is alive (cdpr_ros.node_main)
        env = {**os.environ, STOP_WITH_PARENT: str(os.getpid())}
        proc = subprocess.Popen(list(argv), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                start_new_session=True, preexec_fn=interrupt_when_parent_dies, env=env)
        node = NodeProcess(label, proc)
        node.reader = threading.Thread(target=self._drain, args=(node, self.echo), daemon=True)
        node.reader.start()
        self.nodes.append(node)
        return node

    @staticmethod
    def _drain(node: NodeProcess, echo: bool) -> None:
        assert node.proc.stdout is not None
        for line in node.proc.stdout:
            node.tail.append(line)
            node.lines += 1
            if echo:
                print(f'[{node.label}] {line}', end='', flush=True)

    def dead(self) -> NodeProcess | None:
        """The first node that has exited, if any."""
        return next((n for n in self.nodes if n.proc.poll() is not None), None)

    def stop_one(self, node: NodeProcess, timeout: float = 10.0) -> None:
        """Stop one process: SIGINT, wait up to ``timeout``, then SIGKILL."""
        if node.proc.poll() is None:
            os.killpg(node.proc.pid, signal.SIGINT)
        try:
            node.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(node.proc.pid, signal.SIGKILL)
            node.proc.wait(timeout=5.0)

    def stop(self, timeout: float = 5.0, nodes: Sequence[NodeProcess] | None = None) -> None:
        """Stop every process (or ``nodes``) at once: SIGINT, wait up to ``timeout``, then SIGKILL."""
        nodes = self.nodes if nodes is None else nodes
        for n in nodes:
            if n.proc.poll() is None:
                try:
                    os.killpg(n.proc.pid, signal.SIGINT)
                except ProcessLookupError:
                    pass
        deadline = time.monotonic() + timeout
        for n in nodes:
            try:
                n.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(n.proc.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                n.proc.wait(timeout=5.0)
        for n in nodes:
            # its last lines read (and echoed) before this process goes on: a daemon thread still printing
            # at interpreter exit can abort it
            if n.reader is not None:
                n.reader.join(timeout=2.0)

    def __enter__(self) -> NodeGroup:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()
