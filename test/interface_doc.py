"""The subscriptions docs/interfaces.md promises, read from its topic tables: every
(topic, subscribing node) pair with the topic's type and documented rate. Placeholders are
expanded: ``<PSM>`` to PSM1 and PSM2, ``<id>`` to the foot trackers' ids, ``<name>`` to
the nine pedals (``/footpedals/<name>``) or the props of a scene (``/sim/props/<name>``)."""
from __future__ import annotations

import re
from dataclasses import dataclass

from isle_academy_ros.bringup.graph import CONSOLE_NODE, GRAPH
from isle_academy_ros.pedals.layout import ENERGY_PEDALS, REQUIRED_PEDALS as PEDALS
from isle_academy_ros.robot.arms import PSM_ARMS
from ros_harness import REPO

DOC = REPO / 'docs' / 'interfaces.md'
NODES = tuple(node.executable for node in GRAPH) + (CONSOLE_NODE.executable,)
#: A rate the doc gives as "on change", "on demand" or "per event": taken as this (Hz).
EVENT_RATE_HZ = 10.0


@dataclass(frozen=True)
class Subscription:
    topic: str
    ros_type: str          # e.g. geometry_msgs/msg/PoseStamped
    rate_hz: float         # as documented, or EVENT_RATE_HZ
    node: str
    qos: str               # the profile's name (docs/interfaces.md, shell.qos)


def _expand(name: str, tracker_ids, props) -> list[str]:
    if '<PSM>' in name:
        return [n for arm in PSM_ARMS for n in _expand(name.replace('<PSM>', arm),
                                                          tracker_ids, props)]
    if '<id>' in name:
        return [name.replace('<id>', i) for i in tracker_ids]
    if name == '/footpedals/<name>':
        return [f'/footpedals/{p}' for p in PEDALS]
    if name.startswith('/sim/props/<name>'):
        return [name.replace('<name>', p) for p in props]
    return [name]


def documented_subscriptions(tracker_ids=('tracker_left_foot', 'tracker_right_foot'),
                             props=()) -> list[Subscription]:
    """Every (topic, node) subscription of the topic tables, in document order, then the
    bridge's: each topic it forwards to browsers (with the type, rate and QoS its own row
    gives)."""
    found, rows = [], {}
    section = DOC.read_text().split('\n## Topics', 1)[1].split('\n## ', 1)[0]
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) != 7 or not cells[0].startswith('`/'):
            continue
        names = re.findall(r'`(/[A-Za-z0-9_/<>]+)`', cells[0])
        kind = re.match(r'([a-z_]+_msgs|rosgraph_msgs)/([A-Za-z0-9]+)', cells[1])
        if kind is None:
            continue
        ros_type = f'{kind.group(1)}/msg/{kind.group(2)}'
        rate = re.search(r'(\d+(?:\.\d+)?) (?:k?Hz)', cells[2])
        rate_hz = float(rate.group(1)) * (1000 if rate and 'kHz' in rate.group(0) else 1) \
            if rate else EVENT_RATE_HZ
        qos = re.match(r"[A-Z_]+", cells[4]).group(0)
        for name in names:
            for topic in _expand(name, tracker_ids, props):
                rows.setdefault(topic, (ros_type, rate_hz, qos))
        for node in NODES:
            said = re.search(rf'(?<![\w/`]){node}(?![\w/`])(?: \(((?:[^()]|\([^()]*\))*)\))?',
                             cells[6])
            if said is None:
                continue
            remark = said.group(1) or ''
            for name in names:
                for topic in _expand(name, tracker_ids, props):
                    if _remark_allows(remark, topic):
                        found.append(Subscription(topic, ros_type, rate_hz, node, qos))
    forwarded = section.split('Forwarded to clients', 1)[1].split('Accepted from clients', 1)[0]
    for line in forwarded.splitlines():
        cells = [c.strip() for c in line.strip().strip('|').split('|')]
        if len(cells) != 2 or not cells[0].startswith('`/'):
            continue
        for name in re.findall(r'`(/[A-Za-z0-9_/<>]+)`', cells[0]):
            for topic in _expand(name, tracker_ids, props):
                if topic not in rows:
                    raise AssertionError(f'the bridge forwards {topic}, which no table lists')
                if not any(f.topic == topic and f.node == 'bridge' for f in found):
                    found.append(Subscription(topic, *rows[topic][:2], 'bridge', rows[topic][2]))
    return found


def _remark_allows(remark: str, topic: str) -> bool:
    """Whether a subscriber's remark in the table keeps ``topic``: the pedals it names in
    backticks (and "the energy pedals"), "the ECM's" or "a PSM's" of a row of both."""
    if topic.startswith('/footpedals/'):
        named = set(re.findall(r'`([a-z_]+)`', remark)) & set(PEDALS)
        if 'energy pedals' in remark:
            named |= set(ENERGY_PEDALS)
        return not named or topic.rsplit('/', 1)[1] in named
    if "the ECM's" in remark:
        return topic.startswith('/ECM/')
    if "a PSM's" in remark:
        return topic.startswith('/PSM')
    return True
