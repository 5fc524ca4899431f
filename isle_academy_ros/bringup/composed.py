"""``composed GROUP --node NAME [--ros-args ...] [--node NAME [--ros-args ...] ...]``: several
nodes of the graph in one process, on one executor (``bringup --compose``). Each node takes
only the ROS arguments after its own ``--node NAME`` (parameter files, ``-p``), exactly as
it would alone; ``GROUP`` names the process (its log, what bringup and ``faults`` call it).
"""
from __future__ import annotations

import functools
import importlib
import sys

from isle_academy_ros.executables import EXECUTABLES, NODE_CLASSES
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG
from isle_academy_ros.shell.node_main import run_nodes

__all__ = ['parse_composition', 'main']


def parse_composition(argv: list[str]) -> tuple[str, list[tuple[str, list[str]]]]:
    """The group name and each node with its own ROS arguments; ValueError with the reason
    for anything else (an unknown node, one named twice, arguments before the first)."""
    if not argv or argv[0].startswith('-'):
        raise ValueError('the first argument names the group')
    group, rest = argv[0], argv[1:]
    nodes: list[tuple[str, list[str]]] = []
    while rest:
        if rest[0] != '--node' or len(rest) < 2:
            raise ValueError(f'expected --node NAME, got {rest[0]!r}')
        name, rest = rest[1], rest[2:]
        if name not in NODE_CLASSES:
            raise ValueError(f'unknown node {name!r}; known: {sorted(NODE_CLASSES)}')
        if name in (n for n, _ in nodes):
            raise ValueError(f'node {name!r} named twice')
        end = rest.index('--node') if '--node' in rest else len(rest)
        nodes.append((name, rest[:end]))
        rest = rest[end:]
    if not nodes:
        raise ValueError('no --node NAME given')
    return group, nodes


def _make(name: str, ros_args: list[str]):
    module = importlib.import_module(f'isle_academy_ros.{EXECUTABLES[name]}')
    node_class = getattr(module, NODE_CLASSES[name])
    return node_class(cli_args=ros_args, use_global_arguments=False)


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    try:
        _group, nodes = parse_composition(args)
    except ValueError as err:
        print(f'error: composed: {err}', file=sys.stderr)
        sys.exit(EXIT_CONFIG)
    makers = [functools.partial(_make, name, ros_args) for name, ros_args in nodes]
    sys.exit(run_nodes(makers, [sys.argv[0]]))


if __name__ == '__main__':
    main()
