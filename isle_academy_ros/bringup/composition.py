"""A session's composition: which cores it is made of and the parameters each one takes,
read from the same ``config/*.yaml`` files (the ones :mod:`.graph` hands each node) with
the same defaults (the cores' own). The graph's nodes build their cores from their ROS
parameters; the headless executor (:mod:`.lockstep`) builds the same cores from here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from isle_academy_ros.bringup.graph import GRAPH
from isle_academy_ros.config import ConfigError, ParameterFiles, share_path
from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, CartSetup, cart_from_parameters

__all__ = ['Composition']


@dataclass(frozen=True)
class Composition:
    """The parameter files under ``config_dir`` (default: the package's ``config/``) and
    per-node ``overrides`` (``-p`` on the command line: they win over the files)."""
    config_dir: Path = field(default_factory=lambda: share_path('config'))
    overrides: dict[str, dict[str, Any]] = field(default_factory=dict)

    def parameters(self, node: str) -> ParameterFiles:
        """``get(name, default)`` of ``node`` as the graph would start it."""
        entry = next((n for n in GRAPH if n.executable == node), None)
        if entry is None:
            raise ConfigError(f'no node {node!r} in the graph')
        paths = [Path(self.config_dir) / name for name in entry.param_files]
        for path in paths:
            if not path.is_file():
                raise ConfigError(f'{path}: parameter file of {node} is missing')
        return ParameterFiles(paths, node, self.overrides.get(node))

    def path(self, *parts: str) -> Path:
        """A file under the configuration directory (e.g. ``pedals.yaml``)."""
        return Path(self.config_dir).joinpath(*parts)

    def cart(self) -> CartSetup:
        """The cart as arm_sim sets it up: where each arm is mounted, from its parameters
        (``cart.yaml`` and the overrides)."""
        sim = self.parameters('arm_sim')
        return cart_from_parameters(lambda name: sim(name, CART_PARAMETER_DEFAULTS[name]),
                                    source=str(self.path('cart.yaml')))
