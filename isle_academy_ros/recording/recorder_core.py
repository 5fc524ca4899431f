"""The recorder's decisions without ROS: which topics, the session name and facts, status.

Topic names are absolute ROS names (``/PSM1/measured_js``); include and exclude lists hold
exact names. Times are int nanoseconds since the Unix epoch.
"""
from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

from isle_academy_ros import __version__

__all__ = ['DEFAULT_EXCLUDE', 'TopicSelection', 'default_session_name', 'session_facts',
           'status_json', 'parse_status', 'drain_in_turn']

#: Topics a recorder leaves out unless asked for.
DEFAULT_EXCLUDE = ('/rosout', '/parameter_events')


@dataclass(frozen=True)
class TopicSelection:
    """Which topics to take: all in ``include`` (every topic if it is empty), minus
    ``exclude``, minus ``always_exclude`` (the recorder's own status topic)."""
    include: frozenset[str] = frozenset()
    exclude: frozenset[str] = frozenset(DEFAULT_EXCLUDE)
    always_exclude: frozenset[str] = frozenset()

    @classmethod
    def of(cls, include: Iterable[str] = (), exclude: Iterable[str] = DEFAULT_EXCLUDE,
           always_exclude: Iterable[str] = ()) -> TopicSelection:
        """Build from lists; ValueError for a name that is not absolute (``/...``)."""
        lists = {'include': include, 'exclude': exclude, 'always_exclude': always_exclude}
        for label, names in lists.items():
            for name in names:
                if not isinstance(name, str) or not name.startswith('/'):
                    raise ValueError(f'{label}: topic {name!r} is not an absolute name')
        return cls(*(frozenset(names) for names in lists.values()))

    def accepts(self, topic: str) -> bool:
        if topic in self.always_exclude or topic in self.exclude:
            return False
        return not self.include or topic in self.include


def default_session_name(now: datetime) -> str:
    """``session_<YYYYmmdd_HHMMSS>`` of ``now`` (local time is the caller's choice)."""
    return now.strftime('session_%Y%m%d_%H%M%S')


def session_facts(*, session_name: str, start_time_ns: int, scenario: str = '',
                  trainee_id: str = '', parameters: Mapping[str, object] | None = None
                  ) -> dict[str, str]:
    """The string→string map of the ``isle_academy_session`` record: who, what, when,
    this package's version and the recorder parameters (as JSON)."""
    start = datetime.fromtimestamp(start_time_ns / 1e9).astimezone()
    return {
        'session_name': session_name,
        'scenario': scenario,
        'trainee_id': trainee_id,
        'package_version': __version__,
        'start_time': start.isoformat(timespec='milliseconds'),
        'start_time_ns': str(int(start_time_ns)),
        'parameters': json.dumps(dict(parameters or {}), sort_keys=True, default=str),
    }


def status_json(bag: str | Path, topic_counts: Mapping[str, int], flushed: int) -> str:
    """``{"bag", "messages", "flushed", "topics": {name: count}}``: ``flushed`` messages are
    on disk (survive a crash); subscribed topics with no message yet count 0."""
    counts = {name: int(count) for name, count in sorted(topic_counts.items())}
    return json.dumps({'bag': str(bag), 'messages': sum(counts.values()),
                       'flushed': int(flushed), 'topics': counts})


def parse_status(text: str) -> dict:
    """The mapping of a status message; ValueError if it is not a recorder status."""
    status = json.loads(text)
    if not isinstance(status, dict) or not {'bag', 'messages', 'topics'} <= set(status):
        raise ValueError(f'not a recorder status: {text[:80]!r}')
    return status


def drain_in_turn(takers: Sequence[tuple[str, Callable[[int], list]]], batch: int,
                  within_s: float, clock: Callable[[], float] = time.monotonic
                  ) -> Iterator[tuple[str, object]]:
    """(topic, item) for what waits on each topic, taken in turn: each round asks every
    ``take(n)`` for at most ``batch`` items, and a new round begins only while some topic
    gave a full batch and less than ``within_s`` has passed since the first. A topic with
    one message waiting (the final score) is thus written within one round, however far
    behind the busy streams are; and a recorder that cannot keep up still returns to its
    executor (its status timer) at least once a round."""
    if batch < 1:
        raise ValueError(f'batch must be at least 1, not {batch}')
    start = clock()
    pending = list(takers)
    while pending:
        fuller = []
        for topic, take in pending:
            items = take(batch)
            for item in items:
                yield topic, item
            if len(items) >= batch:
                fuller.append((topic, take))
        if clock() - start >= within_s:
            return
        pending = fuller

