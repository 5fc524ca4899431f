"""The bridge's decisions about browser input, without rclpy or sockets.

A browser advertises a channel (topic, encoding, schema name), then sends messages on it.
``BridgeCore`` answers each message with ``Accepted`` (the typed input to publish, and a
click when a pedal went down) or ``Refused`` (the reason, to be logged). Nothing on a
topic outside the allow-list, in another encoding or schema, from a watching browser, or
over the topic's rate passes.
"""
from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

from isle_academy_ros.console.limits import DriverSeat, TokenBucket
from isle_academy_ros.console.policy import INPUT_TOPICS, PEDALS, PEDALS_FROM_FEET, InputKind, \
    InputTopic, input_topics
from isle_academy_ros.console.validation import InputRefused, PedalInput, parse_input

__all__ = ['Accepted', 'Refused', 'BridgeCore', 'CLIENT_ENCODING']

#: Browsers publish JSON in the shape of the ROS message (the Foxglove protocol's
#: ``json`` client encoding); the bridge stamps and frames it.
CLIENT_ENCODING = 'json'


@dataclass(frozen=True)
class Accepted:
    entry: InputTopic
    value: object          # a validation.*Input
    click: str | None = None   # the pedal's name when it was just pressed


@dataclass(frozen=True)
class Refused:
    client_id: int
    topic: str
    reason: str


@dataclass(frozen=True)
class _Channel:
    topic: str
    entry: InputTopic | None
    problem: str | None


@dataclass
class BridgeCore:
    """``inputs``: the allow-list (``policy.input_topics``); ``closed``: topics off it with
    the reason a browser is told (e.g. the pedals when they come from tracked feet)."""
    idle_driver_s: float = 2.0
    inputs: Mapping[str, InputTopic] = field(default_factory=lambda: INPUT_TOPICS)
    closed: Mapping[str, str] = field(default_factory=dict)
    _channels: dict[tuple[int, int], _Channel] = field(default_factory=dict)
    _buckets: dict[tuple[int, str], TokenBucket] = field(default_factory=dict)
    _pedals: dict[str, int] = field(default_factory=dict)
    seat: DriverSeat = field(default_factory=DriverSeat)

    def __post_init__(self) -> None:
        self.seat = DriverSeat(idle_s=self.idle_driver_s)

    def advertise(self, client_id: int, channel_id: int, topic: str, encoding: str,
                  schema_name: str) -> Refused | None:
        """Record a client channel; a Refused when its messages will all be refused."""
        entry = self.inputs.get(topic)
        problem = None
        if entry is None:
            problem = self.closed.get(topic, f'{topic} is not a topic browsers may publish')
        elif encoding != CLIENT_ENCODING:
            problem = f'{topic}: encoding {encoding!r} (only {CLIENT_ENCODING!r} is accepted)'
        elif schema_name not in (entry.ros_type, entry.ros_type.replace('/msg/', '/')):
            problem = f'{topic}: schema {schema_name!r} (expected {entry.ros_type})'
        self._channels[(client_id, channel_id)] = _Channel(topic, entry, problem)
        return Refused(client_id, topic, problem) if problem else None

    def unadvertise(self, client_id: int, channel_id: int) -> None:
        self._channels.pop((client_id, channel_id), None)

    def client_left(self, client_id: int) -> None:
        for key in [k for k in self._channels if k[0] == client_id]:
            del self._channels[key]
        for key in [k for k in self._buckets if k[0] == client_id]:
            del self._buckets[key]
        self.seat.leave(client_id)

    def message(self, client_id: int, channel_id: int, payload: bytes,
                now_s: float) -> Accepted | Refused:
        channel = self._channels.get((client_id, channel_id))
        if channel is None:
            return Refused(client_id, '?', f'channel {channel_id} was not advertised')
        if channel.problem is not None or channel.entry is None:
            return Refused(client_id, channel.topic, channel.problem or 'refused')
        entry = channel.entry
        bucket = self._buckets.setdefault((client_id, entry.topic),
                                          TokenBucket(entry.rate_hz, entry.burst))
        if not bucket.allow(now_s):
            return Refused(client_id, entry.topic,
                           f'over the rate limit of {entry.rate_hz:g} Hz')
        try:
            value = parse_input(entry, payload)
        except InputRefused as err:
            return Refused(client_id, entry.topic, str(err))
        if not self.seat.claim(client_id, now_s):
            return Refused(client_id, entry.topic,
                           f'client {self.seat.driver} is driving; this browser watches')
        click = None
        if entry.kind is InputKind.PEDAL and isinstance(value, PedalInput):
            name = entry.topic.rsplit('/', 1)[1]
            if value.value == 1 and self._pedals.get(name, 0) != 1:
                click = name
            self._pedals[name] = value.value
        return Accepted(entry, value, click)

    @classmethod
    def for_console(cls, tracker_ids, pedals_from_feet: bool) -> 'BridgeCore':
        """The core of a console whose pedals come from the page or from tracked feet."""
        closed = {f'/footpedals/{p}': f'/footpedals/{p}: {PEDALS_FROM_FEET}'
                  for p in PEDALS} if pedals_from_feet else {}
        return cls(inputs=input_topics(tracker_ids, not pedals_from_feet), closed=closed)
