"""Subscriptions read by their owner instead of dispatched by the executor.

rclpy's executor spends ~0.3 ms of Python on every message it dispatches (wait set,
task, handler). A node that only wants the newest value of a stream at its own pace (a
control loop), or every message in bulk (the recorder), takes them itself: a take costs
~10 µs, and the executor never wakes for these subscriptions.
"""
from __future__ import annotations

from rclpy.callback_groups import CallbackGroup

__all__ = ['Polled', 'take_all', 'take_latest', 'never_called']


class Polled(CallbackGroup):
    """A callback group the executor never waits on or calls."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


def never_called(*_args) -> None:
    """The callback of a polled subscription."""
    raise AssertionError('a polled subscription is never dispatched')


def take_all(subscription, limit: int = 1000) -> list[tuple]:
    """Every (message, info) waiting on ``subscription`` (at most ``limit``), oldest
    first; raw bytes for a raw subscription. Empty once the subscription is destroyed."""
    taken = []
    for _ in range(limit):
        try:
            with subscription.handle:
                item = subscription.handle.take_message(subscription.msg_type,
                                                        subscription.raw)
        except Exception:  # noqa: BLE001 - destroyed, or the context is shut down
            break
        if item is None:
            break
        taken.append(item)
    return taken


def take_latest(subscription):
    """The newest message waiting on ``subscription`` (older ones are dropped), or None."""
    taken = take_all(subscription)
    return taken[-1][0] if taken else None
