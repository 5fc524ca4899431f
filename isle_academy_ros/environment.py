"""The process environment every isle_academy_ros executable needs before rclpy starts.

The PyPI ROS 2 wheels do not set ``AMENT_PREFIX_PATH``, yet ament index lookups (our
share/ files, message definitions for the recorder) need the venv prefix on it. DDS
discovery is kept on this machine unless the user chose a range explicitly.
"""
import os
import sys
from collections.abc import MutableMapping

__all__ = ['prepare_ros_environment', 'DEFAULT_DISCOVERY_RANGE']

DEFAULT_DISCOVERY_RANGE = 'LOCALHOST'


def _python_prefix_has_ament_index(prefix: str) -> bool:
    return os.path.isdir(os.path.join(prefix, 'share', 'ament_index', 'resource_index'))


def prepare_ros_environment(environ: MutableMapping[str, str] | None = None,
                            prefix: str | None = None) -> MutableMapping[str, str]:
    """Complete ``environ`` (default: ``os.environ``) in place and return it.

    - ``AMENT_PREFIX_PATH`` gains ``prefix`` (default: this interpreter's ``sys.prefix``)
      when that prefix holds an ament index and is not listed yet; a real ROS 2 install
      that already lists its prefixes is left as it is.
    - ``ROS_AUTOMATIC_DISCOVERY_RANGE`` defaults to ``LOCALHOST``; an explicit value wins.
    """
    env = os.environ if environ is None else environ
    prefix = sys.prefix if prefix is None else prefix
    if _python_prefix_has_ament_index(prefix):
        entries = [p for p in env.get('AMENT_PREFIX_PATH', '').split(os.pathsep) if p]
        if os.path.realpath(prefix) not in {os.path.realpath(p) for p in entries}:
            env['AMENT_PREFIX_PATH'] = os.pathsep.join([prefix, *entries])
    env.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', DEFAULT_DISCOVERY_RANGE)
    return env
