"""The node graph as data: which executables make up a session, in start order, and the
parameter files each one takes. Used by ``bringup`` and by the launch file."""
from __future__ import annotations

from dataclasses import dataclass

from isle_academy_ros.shell.processes import COMPOSED_EXECUTABLE

__all__ = ['GraphNode', 'GRAPH', 'CONSOLE_NODE', 'BY_EXECUTABLE', 'CONSOLE_REPLACES', 'TRACKED_FEET_NODES',
           'INPUT_NODES', 'COMPOSED', 'COMPOSED_EXECUTABLE', 'node_names',
           'resolve_executable']


@dataclass(frozen=True)
class GraphNode:
    """``executable`` of the package; ``param_files`` under share/config, in order: the
    node's own file first, shared ``/**`` files after it — in the other order rcl lets the
    node's own file win over ``-p`` overrides. ``restartable``: the node keeps nothing a
    run needs, so bringup starts it again when it dies and the session goes on
    (docs/safety.md); a node that holds the run (the physics, the scenario, the score, the
    emulated person) ends the run aborted instead."""
    executable: str
    param_files: tuple[str, ...]
    role: str
    restartable: bool = False


#: Start order: the recorder first (it must see every topic appear), the trainee last.
GRAPH: tuple[GraphNode, ...] = (
    GraphNode('recorder', ('recorder.yaml',), 'recording', restartable=True),
    GraphNode('arm_sim', ('arm_sim.yaml', 'cart.yaml'), 'simulation'),
    GraphNode('scenario_manager', ('scenario_manager.yaml',), 'scenarios'),
    GraphNode('analytics', ('analytics.yaml',), 'analytics'),
    GraphNode('ik_controller', ('ik_controller.yaml', 'cart.yaml'), 'control', restartable=True),
    GraphNode('pedal_detector', ('pedal_detector.yaml',), 'pedals', restartable=True),
    GraphNode('feet_trackers', ('feet_trackers.yaml', 'console.yaml'), 'pedals',
              restartable=True),
    GraphNode('master_input', ('master_input.yaml', 'console.yaml'), 'input', restartable=True),
    GraphNode('trainee', ('trainee.yaml', 'console.yaml'), 'input'),
)

#: The web console's bridge (``bringup --console`` / ``--watch``), started after GRAPH.
CONSOLE_NODE = GraphNode('bridge', ('bridge.yaml', 'console.yaml'), 'console', restartable=True)

#: Every node bringup can start, by executable.
BY_EXECUTABLE: dict[str, GraphNode] = {n.executable: n for n in (*GRAPH, CONSOLE_NODE)}

#: What a person at the web console replaces: the emulated trainee and its tracked feet
#: (the page publishes the pedals; master_input stays for WebXR controllers).
CONSOLE_REPLACES = ('trainee', 'feet_trackers', 'pedal_detector')

#: What stays with ``--console --tracked-feet``: the pedals come from VR foot trackers.
TRACKED_FEET_NODES = ('feet_trackers', 'pedal_detector')

#: Nodes a real console, VR bridge or other publisher can replace (``--without``).
INPUT_NODES = ('trainee', 'master_input', 'feet_trackers', 'pedal_detector')


#: ``bringup --compose``: the nodes that share one process per group (one executor thread):
#: the light, callback-driven ones. Each costs ~75 MB of resident memory as a process of its
#: own (the Python interpreter, rclpy, NumPy, the DDS participant), most of it the same in
#: all. A group dies as one and is restarted only if all its nodes are restartable:
#: ``inputs`` holds nothing a run needs, ``session`` holds the run (the scenario, the score,
#: the emulated person). The nodes with a thread of their own (arm_sim's physics,
#: ik_controller's 1-kHz loop) and the recorder (it must outlive any other) keep their own.
COMPOSED: dict[str, tuple[str, ...]] = {
    'inputs': ('pedal_detector', 'feet_trackers', 'master_input'),
    'session': ('scenario_manager', 'analytics', 'trainee'),
}

def node_names() -> list[str]:
    return [n.executable for n in GRAPH]


def resolve_executable(name: str, package: str = 'isle_academy_ros') -> str:
    """The path ``ros2 run <package> <name>`` would run: ``<prefix>/lib/<package>/<name>``
    from the ament index; in a develop-mode venv, the console script beside the
    interpreter."""
    import os
    import sys

    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    try:
        candidate = os.path.join(get_package_prefix(package), 'lib', package, name)
        if os.access(candidate, os.X_OK):
            return candidate
    except PackageNotFoundError:
        pass
    candidate = os.path.join(os.path.dirname(sys.executable), name)
    if os.access(candidate, os.X_OK):
        return candidate
    raise FileNotFoundError(f'executable {name!r} of {package} not found in the ament index '
                            f'or beside {sys.executable}')
