"""The exit codes every executable of the package uses (one home, so a caller such as
``cohort`` can tell a time-out from a crash from a bad configuration)."""

__all__ = ['EXIT_OK', 'EXIT_FAILURE', 'EXIT_CONFIG', 'EXIT_SESSION_TIMEOUT', 'EXIT_INTERRUPTED']

#: The job was done (a session ended and was recorded, a file was written).
EXIT_OK = 0
#: Something failed at run time (a node died, a file could not be written).
EXIT_FAILURE = 1
#: A usage or configuration error: a bad parameter, a malformed or missing file.
EXIT_CONFIG = 2
#: A session started but did not end within its time bound.
EXIT_SESSION_TIMEOUT = 3
#: Stopped by Ctrl-C or SIGTERM (128 + SIGINT, as shells report it).
EXIT_INTERRUPTED = 130
