"""The package's base error. Every error this package raises on purpose derives from
:class:`IsleError`, so a caller can catch "anything isle_academy_ros refused" at once:

- :class:`isle_academy_ros.config.ConfigError` (also a ``ValueError``): a configuration
  file or value is unusable; the message names the file and field;

  - :class:`isle_academy_ros.config.ParameterError`: a node parameter is unusable; the
    message names the node and the parameter. ``run_node`` turns both into one
    ``error: ...`` line and exit code 2.
- :class:`isle_academy_ros.recording.errors.RecordingError`: the recording layer's errors;
- :class:`isle_academy_ros.interfaces.codec.CorridorError` (also a ``ValueError``): a JSON
  payload does not match its typed corridor; the message names the field.
"""

__all__ = ['IsleError']


class IsleError(Exception):
    """Base of every error raised on purpose by ``isle_academy_ros``."""
