"""An rclpy node in a context of its own, spun on a daemon thread.

For programs whose main thread does something else: ``bringup`` supervises processes
while its node watches the session; graph tests act as an outside user while they
assert.
"""
from __future__ import annotations

import threading

import rclpy
import rclpy.parameter
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

from isle_academy_ros.environment import prepare_ros_environment

__all__ = ['BackgroundNode']


class BackgroundNode:
    """``node`` lives in a private context on ``domain_id`` (default: ROS_DOMAIN_ID)
    and is spun until :meth:`close`. Signals are left to the owning program."""

    def __init__(self, name: str, domain_id: int | None = None,
                 sim_time: bool = False) -> None:
        prepare_ros_environment()
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id,
                   signal_handler_options=rclpy.SignalHandlerOptions.NO)
        overrides = [rclpy.parameter.Parameter('use_sim_time', value=True)] if sim_time else []
        self.node = rclpy.create_node(name, context=self.context,
                                      parameter_overrides=overrides)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._closing = threading.Event()
        self._thread = threading.Thread(target=self._spin, name=f'{name}-spin', daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        try:
            while not self._closing.is_set() and self.context.ok():
                self.executor.spin_once(timeout_sec=0.05)
        except Exception:  # noqa: BLE001 — the context is being torn down by close()
            if self.context.ok() and not self._closing.is_set():
                raise

    def close(self) -> None:
        # The spin thread stops first: destroying the node under a running wait would
        # fail there ("destruction was requested").
        self._closing.set()
        self._thread.join(timeout=2.0)
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
