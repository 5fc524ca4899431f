"""The base class of every node of the graph."""
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.node import Node

__all__ = ['GraphNode']


class GraphNode(Node):
    """An rclpy Node whose publishers and subscriptions carry no QoS-event handlers
    unless asked for.

    By default rclpy gives every endpoint two event handlers (incompatible QoS, incompatible
    type) that only log, and the executor re-adds every handler of the node to its wait
    set on each wake-up. At the graph's message rates (250 Hz state, 1 kHz control) that
    bookkeeping cost more than the messages themselves: about a third of the CPU of a
    session (measured with py-spy). A peer with mismatched QoS still reports it on its
    own side, and ``event_callbacks=`` still gives an endpoint handlers when wanted."""

    def create_publisher(self, *args, **kwargs):
        kwargs.setdefault('event_callbacks', PublisherEventCallbacks(use_default_callbacks=False))
        return super().create_publisher(*args, **kwargs)

    def create_subscription(self, *args, **kwargs):
        kwargs.setdefault('event_callbacks',
                          SubscriptionEventCallbacks(use_default_callbacks=False))
        return super().create_subscription(*args, **kwargs)
