"""The subset of the ROS 2 YAML launch format the shipped launch file uses, read without ``ros2 launch``.

``cdpr-launch FILE [name:=value ...]`` starts what ``ros2 launch`` would start from the same file: each
``node`` as its own process (:class:`~cdpr_bringup_scripts.processes.NodeGroup`), its ``param`` entries
as parameter files in their order (a later one wins, as in launch_ros). Understood: ``arg`` (name,
default, description), ``node`` (pkg, exec, name, namespace, param, output) and the substitutions
``$(var NAME)`` and ``$(find-pkg-share PKG)``. Anything else is an error naming it.
"""

from __future__ import annotations

import argparse
import re
import signal
import sys
import tempfile
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from cdpr_bringup_scripts.processes import NodeGroup, NodeProcess, NodeSpec, params_document

PACKAGE = 'cdpr_bringup_scripts'
LAUNCH_FILE = 'cdpr.launch.yaml'
_ARG_KEYS = {'name', 'default', 'description'}
_NODE_KEYS = {'pkg', 'exec', 'name', 'namespace', 'param', 'output'}
_SUBSTITUTION = re.compile(r'\$\(([^)\s]+)\s*([^)]*)\)')


class LaunchFileError(ValueError):
    """The launch file or its arguments are not what this reader understands."""


@dataclass(frozen=True)
class LaunchArg:
    """A launch argument: ``name:=value`` on the command line, else its default."""

    name: str
    default: str | None
    description: str


@dataclass
class LaunchNode:
    """One node of a launch file, its substitutions done."""

    package: str
    executable: str
    name: str                   # '' : the executable's own node name
    namespace: str
    # each a parameter file path (``from``) or {name: value}, in the file's order
    params: list[str | dict[str, Any]] = field(default_factory=list)

    @property
    def label(self) -> str:
        """``namespace/name`` of the node, for messages."""
        return f'{self.namespace.rstrip("/")}/{self.name or self.executable}'


def shipped_launch_file() -> Path:
    """The installed ``cdpr.launch.yaml``."""
    return Path(get_package_share_directory(PACKAGE)) / 'launch' / LAUNCH_FILE


def declared_args(path: Path) -> list[LaunchArg]:
    """The arguments a launch file declares."""
    return [a for kind, a in _items(path) if kind == 'arg' and isinstance(a, LaunchArg)]


def read_launch(path: Path, given: Mapping[str, str]) -> list[LaunchNode]:
    """The nodes a launch file starts with the arguments ``given`` (name -> value).

    Raises:
        LaunchFileError: an unknown tag, key or substitution, an argument given that the file does not
            declare, or one declared without a default and not given.
    """
    values: dict[str, str] = {}
    declared = declared_args(path)
    unknown = sorted(set(given) - {a.name for a in declared})
    if unknown:
        raise LaunchFileError(f'{path}: unknown argument {", ".join(unknown)} '
                              f'(declared: {", ".join(a.name for a in declared)})')
    nodes = []
    for _, item in _items(path):
        if isinstance(item, LaunchArg):
            if item.name in given:
                values[item.name] = given[item.name]
            elif item.default is not None:
                values[item.name] = _substitute(item.default, values, path)
            else:
                raise LaunchFileError(
                    f'{path}: argument {item.name!r} has no default: give {item.name}:=VALUE')
        else:
            nodes.append(_node(item, values, path))
    return nodes


def node_spec(node: LaunchNode, scratch: Path) -> NodeSpec:
    """The node to start: one parameter file per ``param`` entry, in order.

    A later file wins, as in launch_ros; ``{name: value}`` entries are written to ``scratch``.
    """
    files = []
    for i, entry in enumerate(node.params):
        if isinstance(entry, str):
            files.append(entry)
        else:
            f = scratch / f'{node.label.strip("/").replace("/", "_")}_{i}.yaml'
            f.write_text(params_document({'/**': entry}))
            files.append(str(f))
    return NodeSpec(node.package, node.executable, node.namespace, node.name, params_files=tuple(files))


def node_arguments(node: LaunchNode, scratch: Path) -> list[str]:
    """``--ros-args`` for one node (:func:`node_spec`)."""
    return node_spec(node, scratch).argv()


def start_launch(group: NodeGroup, nodes: Sequence[LaunchNode], scratch: Path) -> list[NodeProcess]:
    """Start every node of a launch file in ``group`` (labels ``namespace/name``)."""
    return [group.start_node(node_spec(n, scratch)) for n in nodes]


def _items(path: Path) -> list[tuple[str, LaunchArg | dict[str, Any]]]:
    try:
        doc = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise LaunchFileError(f'{path}: {exc}') from exc
    if not isinstance(doc, dict) or set(doc) != {'launch'} or not isinstance(doc['launch'], list):
        raise LaunchFileError(f"{path}: a launch file is one 'launch:' list")
    out: list[tuple[str, LaunchArg | dict[str, Any]]] = []
    for entry in doc['launch']:
        if not isinstance(entry, dict) or len(entry) != 1:
            raise LaunchFileError(f'{path}: each entry of launch is one tag, got {entry!r}')
        (kind, body), = entry.items()
        if kind not in ('arg', 'node'):
            raise LaunchFileError(f'{path}: unknown tag {kind!r} (this reader knows arg and node)')
        if not isinstance(body, dict):
            raise LaunchFileError(f'{path}: {kind} needs keys, got {body!r}')
        keys = _ARG_KEYS if kind == 'arg' else _NODE_KEYS
        extra = sorted(set(body) - keys)
        if extra:
            raise LaunchFileError(
                f'{path}: unknown key {", ".join(extra)} in {kind} (known: {", ".join(sorted(keys))})')
        if kind == 'arg':
            if 'name' not in body:
                raise LaunchFileError(f'{path}: an arg needs a name')
            default = body.get('default')
            out.append((kind, LaunchArg(str(body['name']), None if default is None else str(default),
                                        str(body.get('description', '')))))
        else:
            out.append((kind, body))
    return out


def _node(body: dict[str, Any], values: Mapping[str, str], path: Path) -> LaunchNode:
    missing = {'pkg', 'exec'} - set(body)
    if missing:
        raise LaunchFileError(f'{path}: a node needs {", ".join(sorted(missing))}')

    def sub(key: str) -> str:
        return _substitute(str(body.get(key, '')), values, path)

    params: list[str | dict[str, Any]] = []
    for p in body.get('param', []) or []:
        if isinstance(p, dict) and set(p) == {'from'}:
            params.append(_substitute(str(p['from']), values, path))
        elif isinstance(p, dict) and set(p) == {'name', 'value'}:
            text = _substitute(str(p['value']), values, path) if isinstance(p['value'], str) else p['value']
            # a substituted value is typed as YAML, as launch_ros does ('true' a bool, '2.0' a float)
            value = yaml.safe_load(text) if isinstance(text, str) and text else text
            params.append({str(p['name']): value})
        else:
            raise LaunchFileError(
                f'{path}: a param entry is {{from: FILE}} or {{name: N, value: V}}, got {p!r}')
    return LaunchNode(sub('pkg'), sub('exec'), sub('name'), sub('namespace'), params)


def _substitute(text: str, values: Mapping[str, str], path: Path) -> str:
    def one(m: re.Match[str]) -> str:
        kind, arg = m.group(1), m.group(2).strip()
        if kind == 'var':
            if arg not in values:
                raise LaunchFileError(f'{path}: $(var {arg}) names no argument declared before it')
            return values[arg]
        if kind == 'find-pkg-share':
            try:
                return get_package_share_directory(arg)
            except PackageNotFoundError as exc:
                raise LaunchFileError(f'{path}: $(find-pkg-share {arg}): package not found') from exc
        raise LaunchFileError(
            f'{path}: unknown substitution $({kind} ...) (this reader knows var, find-pkg-share)')
    return _SUBSTITUTION.sub(one, text)


def _parse_assignments(items: Sequence[str]) -> dict[str, str]:
    out = {}
    for item in items:
        name, sep, value = item.partition(':=')
        if not sep or not name:
            raise LaunchFileError(f'launch arguments are name:=value, got {item!r}')
        out[name] = value
    return out


def main(argv: list[str] | None = None) -> int:
    """``cdpr-launch``: start a launch file's nodes; stop them all on Ctrl-C or when one of them dies."""
    parser = argparse.ArgumentParser(prog='cdpr-launch', description=__doc__.splitlines()[0])
    parser.add_argument('file', nargs='?', default='',
                        help=f'launch file (default: the shipped {LAUNCH_FILE}; a bare name is looked '
                             'up beside it)')
    parser.add_argument('args', nargs='*', help='launch arguments, name:=value')
    parser.add_argument('--show-args', action='store_true', help='list the arguments and exit')
    opts = parser.parse_args(argv)
    if opts.file and ':=' in opts.file:
        opts.args.insert(0, opts.file)
        opts.file = ''
    path = Path(opts.file) if opts.file else shipped_launch_file()
    if opts.file and not path.exists():
        path = shipped_launch_file().parent / opts.file
    try:
        if opts.show_args:
            for a in declared_args(path):
                print(f'{a.name}: {a.description} (default: {a.default!r})')
            return 0
        nodes = read_launch(path, _parse_assignments(opts.args))
    except LaunchFileError as exc:
        print(f'cdpr-launch: {exc}', file=sys.stderr)
        return 2
    stop = []
    signal.signal(signal.SIGINT, lambda *_: stop.append(True))
    signal.signal(signal.SIGTERM, lambda *_: stop.append(True))
    with tempfile.TemporaryDirectory(prefix='cdpr_launch_') as tmp, NodeGroup(echo=True) as group:
        start_launch(group, nodes, Path(tmp))
        print(f'cdpr-launch: started {", ".join(n.label for n in nodes)}', flush=True)
        while not stop:
            dead = group.dead()
            if dead is not None:
                print(f'cdpr-launch: {dead.label} exited with code {dead.proc.returncode}; stopping the '
                      f'others. Its last lines:\n{dead.last_lines()}', file=sys.stderr, flush=True)
                return 1
            time.sleep(0.1)
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
