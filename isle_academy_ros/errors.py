"""The package's error base: every error the project raises on purpose derives from
:class:`IsleError`, so a caller can tell ours (a clear message, nothing lost) from a bug."""

__all__ = ['IsleError']


class IsleError(Exception):
    """An error of isle_academy_ros with a message meant for the user."""
