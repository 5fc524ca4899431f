"""Messages of the simulated scene: a ``visualization_msgs/MarkerArray`` of the props,
the table and the instruments, and the endoscope's ``Image`` / ``CameraInfo``.

Message types only (no rclpy). Poses are 4×4 in ``world``; lengths in m.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Point
from sensor_msgs.msg import CameraInfo
from visualization_msgs.msg import Marker, MarkerArray

from isle_academy_ros.shell.messages import matrix_to_pose
from isle_academy_ros.simulation.camera import CameraModel

__all__ = ['marker_array', 'camera_info']

_TYPES = {'box': Marker.CUBE, 'sphere': Marker.SPHERE, 'cylinder': Marker.CYLINDER,
          'ring': Marker.LINE_STRIP, 'mesh': Marker.MESH_RESOURCE, 'wire': Marker.LINE_STRIP}


def _marker(ns, mid, kind, stamp, frame, T, rgba) -> Marker:
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = frame
    m.ns, m.id, m.type, m.action = ns, mid, kind, Marker.ADD
    m.pose = matrix_to_pose(T)
    m.color.r, m.color.g, m.color.b, m.color.a = (float(v) for v in rgba)
    return m


def marker_array(shapes: list[dict], stamp, frame: str, tips=None) -> MarkerArray:
    """One marker per shape (see ``World.scene_markers``), after a DELETEALL so removed
    props vanish; with ``tips`` = (T_world_ecm_tip, {arm: T_world_tip}), a sphere at each
    instrument tip and an arrow along the endoscope's view."""
    clear = Marker()
    clear.header.frame_id = frame
    clear.action = Marker.DELETEALL
    out = MarkerArray(markers=[clear])
    for k, shape in enumerate(shapes):
        m = _marker('props', k, _TYPES[shape['shape']], stamp, frame, shape['pose'],
                    shape['rgba'])
        m.text = shape['name']
        if shape['shape'] == 'box':
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in shape['size_m'])
        elif shape['shape'] == 'sphere':
            m.scale.x = m.scale.y = m.scale.z = 2.0 * shape['radius_m']
        elif shape['shape'] == 'cylinder':
            m.scale.x = m.scale.y = 2.0 * shape['radius_m']
            m.scale.z = float(shape['length_m'])
        elif shape['shape'] == 'mesh':  # the OBJ itself, scaled per axis
            m.mesh_resource = Path(shape['mesh_path']).as_uri()
            m.scale.x, m.scale.y, m.scale.z = (float(v) for v in shape['scale'] or (1, 1, 1))
        elif shape['shape'] == 'wire':  # its centre line, as wide as the wire
            m.scale.x = 2.0 * shape['radius_m']
            m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in shape['points_m']]
        else:  # ring: a closed line of the tube's width in the ring's x-y plane
            m.scale.x = float(shape['thickness_m'])
            r = shape['radius_m']
            m.points = [Point(x=r * math.cos(a), y=r * math.sin(a), z=0.0)
                        for a in np.linspace(0.0, 2.0 * math.pi, 25)]
        out.markers.append(m)
    if tips is not None:
        ecm, arms = tips
        for k, (arm, T) in enumerate(sorted(arms.items())):
            m = _marker('instruments', k, Marker.SPHERE, stamp, frame, T, (0.9, 0.9, 0.9, 1.0))
            m.scale.x = m.scale.y = m.scale.z = 0.004
            m.text = arm
            out.markers.append(m)
        view = ecm.copy()
        view[:3, :3] = ecm[:3, :3] @ np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0],
                                               [-1.0, 0.0, 0.0]])  # arrow x along tip z
        m = _marker('endoscope', 0, Marker.ARROW, stamp, frame, view, (1.0, 1.0, 0.2, 1.0))
        m.scale.x, m.scale.y, m.scale.z = 0.03, 0.003, 0.003
        out.markers.append(m)
    return out


def camera_info(camera: CameraModel, stamp, frame: str) -> CameraInfo:
    """The pinhole intrinsics of ``camera``, no distortion."""
    msg = CameraInfo()
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    msg.height, msg.width = camera.height, camera.width
    msg.distortion_model = 'plumb_bob'
    msg.d = [0.0] * 5
    K = camera.intrinsics()
    msg.k = K.flatten().tolist()
    msg.r = np.eye(3).flatten().tolist()
    msg.p = np.hstack([K, np.zeros((3, 1))]).flatten().tolist()
    return msg
