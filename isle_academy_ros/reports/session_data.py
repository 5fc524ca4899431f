"""What a report shows about one recorded session, gathered from its bag in one pass.

Times in :class:`SessionData` are seconds since the run started (the ``started`` event;
the first message if the run never started). Tip positions are the tool tip in
``ECM_tip`` (``/PSM<n>/measured_cp``: x image-right, y image-down, z along the view), m.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

from isle_academy_ros.analytics.score_keeper import SCORED_TOPICS, ScoreKeeper
from isle_academy_ros.recording.bag_reader import BagReader
from isle_academy_ros.recording.decoding import decoded_messages
from isle_academy_ros.recording.progress import Progress
from isle_academy_ros.robot.arms import PSM_ARMS

__all__ = ['ARMS', 'PEDALS', 'SessionData', 'load_session']

ARMS = PSM_ARMS
PEDALS = ('clutch', 'camera', 'cam_minus', 'cam_plus', 'coag', 'bicoag')
_TIP_TOPICS = {f'/{arm}/measured_cp': arm for arm in ARMS}
_PEDAL_TOPICS = {f'/footpedals/{name}': name for name in PEDALS}
_OTHER = ('/scenario/instruction', '/score/final', '/score/penalty_events')


@dataclass
class SessionData:
    """One session: who, what, the scores (recomputed and as recorded live), paths,
    pedal intervals, events and instructions (see module docstring for units)."""
    bag: Path
    facts: dict[str, str]
    final: dict | None = None
    live_final: dict | None = None
    start_ns: int = 0
    duration_s: float = 0.0
    tips: dict[str, tuple[list[float], list[float], list[float], list[float]]] = \
        field(default_factory=dict)                 # arm -> (t, x, y, z)
    pedals: dict[str, list[tuple[float, float, str]]] = field(default_factory=dict)
    events: list[dict] = field(default_factory=list)
    penalties: list[dict] = field(default_factory=list)
    instructions: list[tuple[float, str]] = field(default_factory=list)
    problems: list[str] = field(default_factory=list)

    @property
    def name(self) -> str:
        return self.facts.get('session_name') or self.bag.name

    @property
    def trainee(self) -> str:
        return self.facts.get('trainee_id') or 'unnamed trainee'

    @property
    def scenario(self) -> str:
        if self.final:
            return self.final['scenario']
        return self.facts.get('scenario') or 'unknown scenario'

    def elapsed_s(self, stamp_ns: int) -> float:
        return (stamp_ns - self.start_ns) / 1e9


def load_session(bag: str | Path, progress: Progress | None = None,
                 max_path_points: int = 1500) -> SessionData:
    """Read bag ``bag`` once (BagReadError if it cannot be opened). Tip paths are thinned
    to at most ``max_path_points`` per arm."""
    bag = Path(bag)
    scorer = ScoreKeeper()
    tips_raw: dict[str, list[tuple[int, float, float, float]]] = {}
    presses: dict[str, list[tuple[int, int]]] = {}
    instructions_raw: list[tuple[int, str]] = []
    penalties: list[dict] = []
    live_final = None
    events: list[dict] = []
    topics = (*SCORED_TOPICS, *_TIP_TOPICS, *_PEDAL_TOPICS, *_OTHER)
    with BagReader(bag, strict=False) as reader:
        data = SessionData(bag, dict(reader.session))
        first = None
        for item in decoded_messages(reader, topics):
            topic, msg = item.topic, item.message
            first = item.log_time_ns if first is None else first
            if progress is not None:
                progress.update(item.log_time_ns - first)
            if topic in SCORED_TOPICS:     # some are also drawn below (the energy pedals)
                scorer.feed(topic, msg, item.publish_time_ns)
                if topic == '/scenario/events':
                    events.append(json.loads(msg.data))
            if topic in _TIP_TOPICS:
                p = msg.pose.position
                tips_raw.setdefault(_TIP_TOPICS[topic], []).append(
                    (item.log_time_ns, p.x, p.y, p.z))
            elif topic in _PEDAL_TOPICS:
                value = msg.buttons[0] if len(msg.buttons) else 0
                presses.setdefault(_PEDAL_TOPICS[topic], []).append((item.log_time_ns, value))
            elif topic == '/scenario/instruction':
                instructions_raw.append((item.log_time_ns, msg.data))
            elif topic == '/score/final':
                live_final = json.loads(msg.data)
            elif topic == '/score/penalty_events':
                penalties.append(json.loads(msg.data))
        data.problems = list(reader.problems)
    started = [e for e in events if e.get('type') == 'started']
    data.start_ns = int(started[-1]['stamp_ns']) if started else (first or 0)
    scorer.finish()  # the bag is over: nothing later can arrive
    data.final, data.live_final = scorer.final, live_final
    last = max([t for rows in tips_raw.values() for t, *_ in rows[-1:]] + [first or 0])
    data.duration_s = max(0.0, data.elapsed_s(last))
    if data.final:
        data.duration_s = max(data.duration_s, data.final['metrics'][0]['value'])
    for arm, rows in tips_raw.items():
        step = max(1, len(rows) // max_path_points)
        thinned = rows[::step] + ([rows[-1]] if (len(rows) - 1) % step else [])
        data.tips[arm] = ([data.elapsed_s(t) for t, *_ in thinned],
                          [x for _, x, _, _ in thinned], [y for _, _, y, _ in thinned],
                          [z for *_, z in thinned])
    for name, changes in presses.items():
        intervals, since, kind = [], None, ''
        for stamp, value in changes:
            if value and since is None:
                since, kind = stamp, 'tap' if value == 2 else 'pressed'
            elif not value and since is not None:
                intervals.append((data.elapsed_s(since), data.elapsed_s(stamp), kind))
                since = None
        if since is not None:
            intervals.append((data.elapsed_s(since), data.elapsed_s(changes[-1][0]), kind))
        data.pedals[name] = intervals
    data.events = events
    data.penalties = penalties
    data.instructions = [(data.elapsed_s(t), text) for t, text in instructions_raw]
    return data

