"""Where a node reads a typed corridor off a std_msgs/String: decode it, or log why it
was refused (rate-limited, naming the topic and the field) and go on without it."""
from __future__ import annotations

from typing import TypeVar

from isle_academy_ros.interfaces.codec import CorridorError, from_text
from isle_academy_ros.shell.refusals import refusal_log

__all__ = ['received']

T = TypeVar('T')


def received(node, kind: type[T], msg, topic: str) -> T | None:
    """``msg.data`` decoded as ``kind``; None (after a warning on ``node``'s logger) when it
    does not match."""
    try:
        return from_text(kind, msg.data)
    except CorridorError as err:
        refusal_log(node).refused(topic, str(err)[:300])
        return None
