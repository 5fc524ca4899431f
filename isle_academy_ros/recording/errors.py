"""The error types of the recording layer, all under :class:`RecordingError` (itself under
the package base :class:`~isle_academy_ros.errors.IsleError`)."""

from isle_academy_ros.errors import IsleError

__all__ = ['RecordingError', 'DefinitionNotFoundError', 'QosFormatError', 'BagWriteError',
           'BagExistsError', 'BagStateError', 'BagReadError', 'BagCorruptError']


class RecordingError(IsleError):
    """Base of every error raised by ``isle_academy_ros.recording``."""


class DefinitionNotFoundError(RecordingError):
    """A message type name is malformed or its ``.msg`` file is not in the ament index."""


class QosFormatError(RecordingError, ValueError):
    """An ``offered_qos_profiles`` entry is not a rosbag2 QoS profile."""


class BagWriteError(RecordingError):
    """The bag could not be written (disk full, permissions, bad path); names the file."""


class BagExistsError(BagWriteError):
    """The bag folder already exists; bags are never overwritten."""


class BagStateError(RecordingError):
    """A writer or reader was used out of order (write after close, unknown topic)."""


class BagReadError(RecordingError):
    """A bag could not be opened or read; names the file."""


class BagCorruptError(BagReadError):
    """An MCAP file is truncated or corrupt; the readable part was yielded first."""
