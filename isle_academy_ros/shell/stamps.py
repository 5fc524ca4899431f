"""Message stamps as integer nanoseconds, without importing any message module (cores
that take stamped samples use it on whatever stamp object they are handed)."""

__all__ = ['stamp_to_ns']


def stamp_to_ns(stamp) -> int:
    """A builtin_interfaces/Time (anything with ``sec`` and ``nanosec``) as integer ns."""
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)
