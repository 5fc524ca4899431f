"""Mini-map content as ROS messages (message types only, no rclpy node): the rendered
picture as ``sensor_msgs/Image`` and the same scene as ``visualization_msgs/MarkerArray``
in the ``console`` frame (see :mod:`isle_academy_ros.pedals.minimap`)."""
from __future__ import annotations

from builtin_interfaces.msg import Time
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from isle_academy_ros.pedals.layout import CONSOLE_FRAME, FOOT_NAMES
from isle_academy_ros.pedals.minimap import PEDAL_RGB, PRESSED_RGB, MinimapScene

__all__ = ['marker_array', 'FOOT_DISC_THICKNESS_M']

#: Thickness (m) of the flat disc marking a foot.
FOOT_DISC_THICKNESS_M = 0.005


def _colour(rgb, alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=rgb[0] / 255.0, g=rgb[1] / 255.0, b=rgb[2] / 255.0, a=alpha)


def marker_array(scene: MinimapScene, stamp: Time) -> MarkerArray:
    """Namespace ``pedals``: one CUBE per pedal (footprint × resting height, black while
    pressed); namespace ``feet``: one flat CYLINDER per foot at its sole point, diameter
    twice the icon radius (DELETE while the foot has no current pose)."""
    markers = []
    for index, tile in enumerate(scene.tiles):
        m = Marker(ns='pedals', id=index, type=Marker.CUBE, action=Marker.ADD)
        m.header.stamp, m.header.frame_id = stamp, CONSOLE_FRAME
        m.pose.position.x, m.pose.position.y = tile.x_m, tile.y_m
        m.pose.position.z = tile.top_z_m / 2.0
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = tile.size_x_m, tile.size_y_m, max(tile.top_z_m, 1e-3)
        m.color = _colour(PRESSED_RGB if tile.pressed else PEDAL_RGB)
        m.text = tile.name
        markers.append(m)
    icons = {icon.foot: icon for icon in scene.icons}
    for index, foot in enumerate(FOOT_NAMES):
        m = Marker(ns='feet', id=index, type=Marker.CYLINDER)
        m.header.stamp, m.header.frame_id = stamp, CONSOLE_FRAME
        m.text = foot
        icon = icons.get(foot)
        if icon is None:
            m.action = Marker.DELETE
        else:
            m.action = Marker.ADD
            m.pose.position.x, m.pose.position.y, m.pose.position.z = icon.x_m, icon.y_m, icon.z_m
            m.pose.orientation.w = 1.0
            m.scale.x = m.scale.y = 2.0 * icon.radius_m
            m.scale.z = FOOT_DISC_THICKNESS_M
            m.color = _colour(icon.rgb, 0.8)
        markers.append(m)
    return MarkerArray(markers=markers)
