"""The portal's ROS edge: a background rclpy node that feeds a
:class:`~isle_academy_ros.portal.live.LiveBoard` from the live ``/score`` and ``/scenario``
topics of a graph on this ROS domain."""
from __future__ import annotations


from geometry_msgs.msg import Vector3Stamped
from std_msgs.msg import String

from isle_academy_ros.portal.live import LiveBoard
from isle_academy_ros.shell.background import BackgroundNode
from isle_academy_ros.shell.messages import json_object
from isle_academy_ros.shell.qos import LATCHED, STREAM

__all__ = ['LiveScores']


class LiveScores(LiveBoard):
    """A :class:`LiveBoard` fed by a background rclpy node (``domain_id``: default
    ``ROS_DOMAIN_ID``); :meth:`close` when done."""

    def __init__(self, domain_id: int | None = None) -> None:
        super().__init__()
        self.background = BackgroundNode('portal_live', domain_id)
        node = self.background.node
        node.create_subscription(Vector3Stamped, '/score/total', lambda m: self.on_total(
            m.header.frame_id, m.vector.x), STREAM)
        node.create_subscription(String, '/scenario/status', lambda m: self._json(
            m.data, self.on_status), LATCHED)
        node.create_subscription(String, '/score/final', lambda m: self._json(
            m.data, self.on_final), LATCHED)

    def _json(self, text: str, handler) -> None:
        try:
            value = json_object(text)
        except ValueError as err:
            self.background.node.get_logger().warning(f'ignored a message: {err}',
                                                      throttle_duration_sec=1.0)
            return
        handler(value)

    def close(self) -> None:
        self.background.close()
