"""One entry point for every node, alone or several in one process: environment, init,
spin, orderly teardown."""
from __future__ import annotations

import sys
from collections.abc import Callable, Sequence

from isle_academy_ros.config import ConfigError
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.shell.exit_codes import EXIT_CONFIG, EXIT_OK

__all__ = ['run_node', 'run_nodes']


def run_node(make_node: Callable[[], object], args: Sequence[str] | None = None,
             *, multithreaded: bool = False, interruptible: bool = True) -> int:
    """Create the node from ``make_node`` and spin it until Ctrl-C or shutdown; the
    process exit code (see :func:`run_nodes`)."""
    return run_nodes([make_node], args, multithreaded=multithreaded,
                     interruptible=interruptible)


def run_nodes(makers: Sequence[Callable[[], object]], args: Sequence[str] | None = None,
              *, multithreaded: bool = False, interruptible: bool = True) -> int:
    """Create a node from each of ``makers``, in order, and spin them on one executor until
    Ctrl-C or shutdown (several nodes in one process: ``bringup --compose``).

    Returns the process exit code: 0 after a normal stop, 2 on a configuration error:
    a :class:`ConfigError` (a :class:`~isle_academy_ros.config.ParameterError` among
    them) raised anywhere, rclpy refusing a parameter while a node is made (e.g. a
    ``-p use_sim_time:=fast`` of the wrong type) or ROS arguments rcl cannot parse —
    each printed as one ``error: ...`` line, without a traceback.

    Ctrl-C (SIGINT) shuts the ROS context down, which ends the spin between callbacks.
    By default Python also raises KeyboardInterrupt wherever the main thread is, even
    halfway through a callback; ``interruptible=False`` turns that off (the recorder: a
    KeyboardInterrupt inside the MCAP writer left a half-written record in the file).
    """
    if not interruptible:
        import signal
        # before rclpy.init: rclpy's handler then shuts the context down and calls no
        # Python handler after it
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    prepare_ros_environment()
    import rclpy
    from rclpy.exceptions import ParameterException
    from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor, \
        SingleThreadedExecutor
    from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

    try:
        rclpy.init(args=list(sys.argv if args is None else args))
    except _rclpy.RCLError as err:
        _error(f'bad ROS arguments: {err}')
        return 2
    nodes = []
    executor = MultiThreadedExecutor(num_threads=3) if multithreaded else SingleThreadedExecutor()
    code = EXIT_OK
    try:
        try:
            for make_node in makers:
                nodes.append(make_node())
                executor.add_node(nodes[-1])
        except ParameterException as err:  # rclpy's own checks, e.g. of a parameter's type
            raise ConfigError(f'parameter refused: {err}') from err
        except _rclpy.RCLError as err:     # a composed node's own ROS arguments
            raise ConfigError(f'bad ROS arguments: {err}') from err
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ConfigError as err:
        _error(str(err))
        code = EXIT_CONFIG
    except Exception:  # noqa: BLE001
        # A signal that lands inside a message take surfaces as a RuntimeError from the
        # bindings, possibly a moment before rclpy's handler has shut the context down;
        # once it is shut down that is an orderly stop, not a fault.
        if not _shut_down_soon(rclpy.ok):
            raise
    finally:
        for node in reversed(nodes):
            close = getattr(node, 'close', None)
            if close is not None:
                close()
            executor.remove_node(node)
            node.destroy_node()
        executor.shutdown(timeout_sec=1.0)
        rclpy.try_shutdown()
    return code


def _shut_down_soon(ok: Callable[[], bool], within_s: float = 1.0) -> bool:
    """Whether ``ok()`` turns false within ``within_s`` (the context being shut down)."""
    import time
    deadline = time.monotonic() + within_s
    while ok():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.02)
    return True


def _error(text: str) -> None:
    """One line on stderr, however many lines ``text`` has."""
    print('error: ' + ' / '.join(line for line in text.splitlines() if line.strip()),
          file=sys.stderr)
