"""One entry point for every node: environment, init, spin, orderly teardown."""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

from isle_academy_ros.config import ConfigError
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG, EXIT_OK

__all__ = ['run_node']


def run_node(make_node: Callable[[], object], args: Sequence[str] | None = None,
             *, multithreaded: bool = False) -> int:
    """Create the node from ``make_node`` and spin it until Ctrl-C or shutdown.

    Returns the process exit code: 0 after a normal stop, 2 on a configuration error
    (printed as one line, without a traceback).
    """
    prepare_ros_environment()
    import rclpy
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, \
        SingleThreadedExecutor

    rclpy.init(args=list(sys.argv if args is None else args))
    node = None
    executor = MultiThreadedExecutor(num_threads=3) if multithreaded else SingleThreadedExecutor()
    code = EXIT_OK
    try:
        node = make_node()
        executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as err:
        print(f'error: {err}', file=sys.stderr)
        code = EXIT_CONFIG
    except Exception:  # noqa: BLE001
        # A signal that lands inside a message take surfaces as a RuntimeError from the
        # bindings; once the context is shut down that is an orderly stop, not a fault.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return code
