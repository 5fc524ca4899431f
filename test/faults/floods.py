"""Malformed messages of every type the graph subscribes to, and a flooder that sends
them at a multiple of a topic's documented rate.

Each malformed variant of a stream carries a value *different* from the valid stream
beside it (a pose 5 cm away, joints 0.3 rad away, a pedal pressed): a node that took one
would show it in what it publishes, so "the arm holds" is tested by its output not
moving. Only the out-of-order stamp (10 s older than now) carries the valid value, as a
node may take an old sample that says nothing new.
"""
from __future__ import annotations

import math
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped, Vector3Stamped
from sensor_msgs.msg import Image, JointState, Joy
from std_msgs.msg import Bool, Float64, String

from isle_academy_ros.geometry import transform
from isle_academy_ros.shell.messages import ns_to_stamp, pose_stamped

#: Per topic at most this many messages a second, whatever 10× its rate would be.
MAX_FLOOD_HZ = 1000.0
FLOOD_FACTOR = 10.0
#: A corrupt string far larger than any of the graph's (256 KiB; the scenario JSON is ~10).
HUGE_TEXT = 'x' * (1 << 18)
#: The huge variants go out in the flood's first seconds only: a subscriber's DDS history
#: keeps each slot's buffer at the largest sample it held, so they grow memory up to
#: QoS depth × size and stay; after that any growth is the node's own.
HUGE_FOR_S = 2.0


def huge(make):
    """Mark a variant as huge (sent only in the first HUGE_FOR_S)."""
    make.huge = True
    return make
TYPES = {'geometry_msgs/msg/PoseStamped': PoseStamped, 'sensor_msgs/msg/JointState': JointState,
         'sensor_msgs/msg/Joy': Joy, 'std_msgs/msg/String': String,
         'std_msgs/msg/Float64': Float64, 'std_msgs/msg/Bool': Bool,
         'diagnostic_msgs/msg/DiagnosticArray': DiagnosticArray,
         'sensor_msgs/msg/Image': Image, 'geometry_msgs/msg/Vector3Stamped': Vector3Stamped}


def _now(node):
    return node.get_clock().now().nanoseconds


def bad_poses(node, frame: str, position, displaced=(0.05, 0.05, 0.05)) -> list:
    """PoseStamped variants: NaN, inf, zero and non-unit quaternions, a wrong frame, all
    ``displaced`` from ``position``; an old stamp at ``position``."""
    p = np.asarray(position, dtype=float)
    moved = p + np.asarray(displaced)

    def pose(xyz, frame_id=frame, stamp_ns=None, q=None):
        msg = pose_stamped(transform(None, xyz), frame_id,
                           ns_to_stamp(_now(node) if stamp_ns is None else stamp_ns))
        if q is not None:
            o = msg.pose.orientation
            o.x, o.y, o.z, o.w = q
        return msg
    return [lambda: pose([math.nan, *moved[1:]]), lambda: pose([*moved[:2], math.inf]),
            lambda: pose(moved, q=(0.0, 0.0, 0.0, 0.0)), lambda: pose(moved, q=(1.0, 1.0, 0, 0)),
            lambda: pose(moved, q=(math.nan, 0, 0, 1.0)),
            lambda: pose(moved, frame_id='not_a_frame'),
            lambda: pose(p, stamp_ns=max(0, _now(node) - 10_000_000_000))]


def bad_joints(node, names, position, displaced=0.3) -> list:
    """JointState variants: no positions, 1000 positions, NaN, inf, one too few, the
    wrong names, all displaced; an old stamp at ``position``."""
    q = list(map(float, position))
    moved = [v + displaced for v in q]

    def joints(values, names_=None, stamp_ns=None):
        msg = JointState()
        msg.header.stamp = ns_to_stamp(_now(node) if stamp_ns is None else stamp_ns)
        msg.name = list(names if names_ is None else names_)
        msg.position = [float(v) for v in values]
        return msg
    return [lambda: joints([], []),
            huge(lambda: joints([0.1] * 1000, [f'j{i}' for i in range(1000)])),
            lambda: joints([math.nan, *moved[1:]]), lambda: joints([*moved[:-1], -math.inf]),
            lambda: joints(moved[:-1], names[:-1]),
            lambda: joints(moved, [f'wrong_{n}' for n in names]),
            lambda: joints(q, stamp_ns=max(0, _now(node) - 10_000_000_000))]


def bad_joys(node, pressing: bool = True) -> list:
    """Joy variants: no buttons, 1000 buttons, a button value 7, NaN and out-of-range
    axes; ``pressing``: the oversized ones say pressed."""
    v = 1 if pressing else 0

    def joy(buttons, axes=()):
        msg = Joy(buttons=list(buttons), axes=[float(a) for a in axes])
        msg.header.stamp = ns_to_stamp(_now(node))
        return msg
    return [lambda: joy([]), lambda: joy([v] * 1000), lambda: joy([7]), lambda: joy([v, v]),
            lambda: joy([v], [math.nan]), lambda: joy([], [5.0]), lambda: joy([], [math.inf])]


def bad_strings(extra=()) -> list:
    """String variants: empty, not JSON, JSON of the wrong shape, NaN in JSON, 64 KiB."""
    texts = ['', 'not json {', '[]', '{}', '{"type": "no_such_type", "stamp_ns": "soon"}',
             '{"x": NaN}', 'null', '\u0000\u0001\u0002', *extra]
    return [lambda t=t: String(data=t) for t in texts] + [huge(lambda: String(data=HUGE_TEXT))]


def bad_floats() -> list:
    return [lambda v=v: Float64(data=v) for v in (math.nan, math.inf, -math.inf, -1.0, 0.0,
                                                   1e9)]


def bad_vectors() -> list:
    def vector(x):
        msg = Vector3Stamped()
        msg.vector.x = x
        return msg
    return [lambda: vector(math.nan), lambda: vector(math.inf)]


def bools() -> list:
    return [lambda: Bool(data=True), lambda: Bool(data=False)]


def bad_diagnostics(status_names) -> list:
    """DiagnosticArray variants: empty, 1000 unknown statuses, ours with a level that
    does not exist, with no name."""
    def array(statuses):
        msg = DiagnosticArray(status=statuses)
        return msg
    return [lambda: array([]),
            huge(lambda: array([DiagnosticStatus(name=f'unknown_{i}', level=b'\x00')
                                for i in range(1000)])),
            *[lambda n=n: array([DiagnosticStatus(name=n, level=b'\x63', message='?')])
              for n in status_names],
            huge(lambda: array([DiagnosticStatus(name='', level=b'\x02', message=HUGE_TEXT)]))]


def bad_images() -> list:
    def image(w, h, data):
        return Image(width=w, height=h, encoding='rgb8', step=w * 3, data=bytes(data))
    return [lambda: image(0, 0, b''), lambda: image(640, 480, b'\x01' * 10),
            lambda: image(8, 8, b'\x00' * (8 * 8 * 3))]


class Flood:
    """Publishes each topic's variants in turn at ``rate_hz`` for ``seconds`` from the
    test's own node; the variants are made afresh every 0.2 s (fresh stamps) and sent as
    made, so the loop's cost is the publishing."""

    REMAKE_S = 0.2

    def __init__(self, node, topics: dict[str, tuple[type, float, list]], qos: dict):
        """``qos``: each topic's QoS profile (a latched topic needs a latched publisher)."""
        self.node = node
        self.topics = topics
        self.pubs = {t: node.create_publisher(kind, t, qos[t])
                     for t, (kind, _, _) in topics.items()}
        self.sent = {t: 0 for t in topics}

    def run(self, seconds: float, sample=None, every_s: float = 0.5) -> dict[str, float]:
        """Flood for ``seconds``, calling ``sample()`` every ``every_s`` (its values are
        in :attr:`samples`); each topic's rate reached (messages per second)."""
        self.samples = []
        next_sample = time.monotonic()
        start = time.monotonic()
        plan = {t: 1.0 / rate for t, (_, rate, _) in self.topics.items()}
        due = {t: start for t in self.topics}
        made, made_at = {}, -1.0
        while (now := time.monotonic()) - start < seconds:
            if sample is not None and now >= next_sample:
                self.samples.append(sample())
                next_sample += every_s
            if now - made_at >= self.REMAKE_S:
                late = now - start > HUGE_FOR_S
                made = {t: [make() for make in v if not (late and getattr(make, 'huge', False))]
                        for t, (_, _, v) in self.topics.items()}
                made_at = now
            for topic, period in plan.items():
                burst, messages, pub = 0, made[topic], self.pubs[topic]
                while due[topic] <= now and burst < 50:
                    pub.publish(messages[self.sent[topic] % len(messages)])
                    self.sent[topic] += 1
                    due[topic] += period
                    burst += 1
                if due[topic] < now - 0.5:          # behind: do not bank more than 0.5 s
                    due[topic] = now - 0.5
            time.sleep(0.0005)
        elapsed = time.monotonic() - start
        return {t: n / elapsed for t, n in self.sent.items()}


def flood_rate(documented_hz: float) -> float:
    return min(FLOOD_FACTOR * documented_hz, MAX_FLOOD_HZ)
