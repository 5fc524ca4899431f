"""Conversions between ROS messages and the numpy types of the pure cores."""
from __future__ import annotations

import json
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Pose, PoseStamped
from sensor_msgs.msg import Image, JointState

from isle_academy_ros.geometry import quaternion_to_rotation, rotation_to_quaternion, transform
from isle_academy_ros.shell.stamps import stamp_to_ns  # noqa: F401 (re-exported)

__all__ = ['pose_to_matrix', 'matrix_to_pose', 'pose_stamped', 'joint_state', 'stamp_to_ns',
           'ns_to_stamp', 'joint_positions', 'json_object', 'pedal_value', 'pose_in_frame',
           'rgb_image']


def pose_to_matrix(pose: Pose) -> np.ndarray:
    """The 4×4 transform of a Pose; ``ValueError`` for NaN or non-unit orientation."""
    p = np.array([pose.position.x, pose.position.y, pose.position.z])
    if not np.all(np.isfinite(p)):
        raise ValueError(f'position is not finite: {p.tolist()}')
    o = pose.orientation
    return transform(quaternion_to_rotation([o.x, o.y, o.z, o.w]), p)


def json_object(text: str) -> dict:
    """A String message's JSON object; ``ValueError`` saying why not (not JSON, or JSON
    that is not an object)."""
    try:
        value = json.loads(text)
    except ValueError as err:
        raise ValueError(f'not JSON ({err})') from None
    if not isinstance(value, dict):
        raise ValueError(f'not a JSON object but {type(value).__name__}')
    return value


def pose_in_frame(msg: PoseStamped, frame: str) -> np.ndarray:
    """The 4×4 of a PoseStamped given in ``frame``; ``ValueError`` saying why not (another
    frame, NaN, a non-unit orientation)."""
    if msg.header.frame_id != frame:
        raise ValueError(f'frame {msg.header.frame_id[:40]!r} is not {frame}')
    return pose_to_matrix(msg.pose)


def matrix_to_pose(T: np.ndarray) -> Pose:
    """The Pose of a 4×4 transform."""
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in T[:3, 3])
    q = rotation_to_quaternion(T[:3, :3])
    pose.orientation.x, pose.orientation.y, pose.orientation.z, pose.orientation.w = (
        float(v) for v in q)
    return pose


def pose_stamped(T: np.ndarray, frame_id: str, stamp: Time) -> PoseStamped:
    """A PoseStamped of ``T`` expressed in ``frame_id``."""
    msg = PoseStamped()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    msg.pose = matrix_to_pose(T)
    return msg


def joint_state(names: Sequence[str], stamp: Time, position: Sequence[float] = (),
                velocity: Sequence[float] = (), effort: Sequence[float] = ()) -> JointState:
    """A JointState; CRTK wants each vector full length or empty."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = [float(v) for v in position]
    msg.velocity = [float(v) for v in velocity]
    msg.effort = [float(v) for v in effort]
    return msg


def joint_positions(msg: JointState, expected: int,
                    names: Sequence[str] | None = None) -> np.ndarray:
    """The positions of a JointState, checked for length and finiteness and, when
    ``names`` is given, for the joints it names (none named is taken as these, in order);
    ``ValueError`` says what is wrong."""
    if names is not None and len(msg.name) and list(msg.name) != list(names):
        shown = list(msg.name[:len(names) + 1])
        raise ValueError(f'joints named {shown}{" ..." if len(msg.name) > len(shown) else ""},'
                         f' expected {list(names)}')
    q = np.asarray(msg.position, dtype=float)
    if q.shape != (expected,):
        raise ValueError(f'expected {expected} joint positions, got {len(msg.position)}')
    if not np.all(np.isfinite(q)):
        raise ValueError(f'joint positions are not finite: {q.tolist()}')
    return q


def pedal_value(msg) -> int:
    """``buttons[0]`` of a dVRK foot-pedal Joy: exactly one button, 0 released, 1 pressed
    or 2 a quick tap, and no axes; ``ValueError`` otherwise."""
    if len(msg.buttons) != 1 or msg.buttons[0] not in (0, 1, 2) or len(msg.axes):
        raise ValueError(f'needs buttons=[v] with v 0, 1 or 2 and no axes, got '
                         f'{len(msg.buttons)} buttons and {len(msg.axes)} axes')
    return int(msg.buttons[0])


def ns_to_stamp(ns: int) -> Time:
    """Integer nanoseconds as a builtin_interfaces/Time."""
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def rgb_image(rgb: np.ndarray, stamp: Time, frame_id: str) -> Image:
    """An ``rgb8`` Image of an h×w×3 uint8 array (row 0 = the top row)."""
    height, width = rgb.shape[:2]
    msg = Image(height=int(height), width=int(width), encoding='rgb8', is_bigendian=0,
                step=int(width) * 3)
    msg.header.stamp, msg.header.frame_id = stamp, frame_id
    msg.data = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
    return msg
