"""Every node's parameter declarations in one place: docs/parameters.md and params-file checks.

python -m cdpr_bringup_scripts.parameters docs/parameters.md          # write it (make docs)
python -m cdpr_bringup_scripts.parameters --check docs/parameters.md  # exit 1 if it is stale
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any, NamedTuple

from cdpr_ros.params import Param, check_value, markdown_table


class NodeInfo(NamedTuple):
    """Where a node of the stack lives."""

    package: str        # its ament package (``ros2 run PACKAGE NAME``)
    module: str         # the module holding its ``PARAMS`` list and its class
    cls: str            # the rclpy Node class, built without arguments
    what: str           # what it does, for the docs


# node name (= executable name) -> where it lives
NODES: dict[str, NodeInfo] = {
    'elastic_plant': NodeInfo('cdpr_sim', 'cdpr_sim.elastic_plant_node', 'ElasticPlantNode',
                              'the elastic plant; owns `/clock`'),
    'pid_controller': NodeInfo('cdpr_controller', 'cdpr_controller.pid_controller_node', 'PidControllerNode',
                               'the PID torque loop'),
    'feedforward': NodeInfo('cdpr_feedforward', 'cdpr_feedforward.feedforward_node', 'FeedforwardNode',
                            'the model-based feed-forward'),
    'trajectory_publisher': NodeInfo('cdpr_feedforward', 'cdpr_feedforward.trajectory_publisher',
                                     'TrajectoryPublisher', 'the desired motion'),
    'recorder': NodeInfo('cdpr_bringup_scripts', 'cdpr_bringup_scripts.recorder', 'Recorder',
                         'the MCAP recorder'),
}
# the four nodes of a run as (package, executable), in the order a bring-up starts them
STACK = tuple(
    (NODES[n].package, n) for n in ('elastic_plant', 'pid_controller', 'feedforward', 'trajectory_publisher')
)

# rclpy's own parameters, which every node has besides its declared ones
BUILTIN = ('use_sim_time',)


def node_params(node: str) -> list[Param]:
    """The declarations of one node.

    Raises:
        KeyError: an unknown node name.
    """
    if node not in NODES:
        raise KeyError(f'unknown node {node!r}; known: {", ".join(NODES)}')
    return list(importlib.import_module(NODES[node].module).PARAMS)


def check_params(node: str, values: Mapping[str, Any]) -> list[str]:
    """What is wrong with these parameter values of ``node``: unknown names and invalid values."""
    specs = {p.name: p for p in node_params(node)}
    problems = []
    for name, value in values.items():
        if name in BUILTIN:
            continue
        if name not in specs:
            problems.append(f'{node}: unknown parameter {name!r}; known: {", ".join(specs)}')
            continue
        why = check_value(specs[name], value)
        if why:
            problems.append(f'{node}: {why}')
    return problems


def check_params_file(data: Mapping[str, Any]) -> list[str]:
    """Problems of a ``--params-file`` document (``{node pattern: {ros__parameters: {...}}}``)."""
    problems = []
    for pattern, section in data.items():
        node = str(pattern).rsplit('/', 1)[-1]
        if node not in NODES:
            problems.append(f'{pattern}: no node of this stack is called {node!r}')
            continue
        if not isinstance(section, Mapping) or not isinstance(section.get('ros__parameters'), Mapping):
            problems.append(f'{pattern}: expected a ros__parameters mapping')
            continue
        problems += check_params(node, section['ros__parameters'])
    return problems


def render() -> str:
    """docs/parameters.md."""
    parts = ['# Node parameters\n',
             'Generated from each node\'s declarations (`PARAMS`, `cdpr_ros.params.Param`) by `make docs`;',
             '`tests/test_parameters.py` fails when this file and the declarations disagree. Every node also',
             'takes rclpy\'s `use_sim_time`. Units are SI; "modes" says in which plant/controller mode a',
             'parameter acts. The shipped `cdpr_bringup_scripts/config/creator.yaml` is checked against',
             'them. "run time": settable while the node runs (`ros2 param set`; docs/integration.md) or',
             'read-only (the node builds its topics, model and timing on it at start: restart to change',
             'it).\n']
    for node, info in NODES.items():
        parts.append(f'## {node} (`ros2 run {info.package} {node}`): {info.what}\n')
        parts.append(markdown_table(node_params(node)))
    return '\n'.join(parts)


def main(argv: list[str] | None = None) -> int:
    """Entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('path', type=Path)
    parser.add_argument('--check', action='store_true', help='exit 1 if the file is not what they give')
    args = parser.parse_args(argv)
    text = render()
    if args.check:
        if not args.path.exists() or args.path.read_text() != text:
            print(f'{args.path} is stale: run make docs', file=sys.stderr)
            return 1
        return 0
    args.path.write_text(text)
    return 0


if __name__ == '__main__':
    sys.exit(main())
