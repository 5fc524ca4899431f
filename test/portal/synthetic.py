"""Small synthetic session bags (no DDS): a short run of wrist_articulation_1 with one
glass contact, a live final computed as the analytics node does (a live-tally
ScoreKeeper fed in arrival order) and written as the node writes it (``score.json`` and
``/score/final`` in the bag), plus the live penalty event."""
import json
import math
from pathlib import Path

from corridors import scenario_event, sim_event
from isle_academy_ros.interfaces.codec import to_text
from isle_academy_ros.analytics.score_keeper import ScoreKeeper
from isle_academy_ros.config import share_path
from isle_academy_ros.robot.kinematics import PSM_CHAIN
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.scenarios.definition import definition_to_json, load_scenario

prepare_ros_environment()
SCENARIO = load_scenario(share_path('config', 'scenarios', 'wrist_articulation_1.yaml'))
T0 = 1_800_000_000_000_000_000
_TYPES = {'/PSM1/measured_js': 'sensor_msgs/msg/JointState'}


def session_rows(t0=T0, samples=200, contacts=1, speed=1.0):
    """(log ns, topic, message) of one passed run starting at ``t0``."""
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    from isle_academy_ros.shell.messages import ns_to_stamp
    end = t0 + samples * 10_000_000
    rows = [(t0 - 10**9, '/scenario/definition',
             String(data=json.dumps(definition_to_json(SCENARIO)))),
            (t0, '/scenario/events', String(data=to_text(
                scenario_event('started', stamp_ns=t0, elapsed_s=0.0, repetition=1))))]
    for c in range(contacts):
        stamp = t0 + (c + 1) * 200_000_000
        rows.append((stamp, '/sim/events', String(data=to_text(
            sim_event('contact_begin', role='glass', instrument='PSM1', body='glass_cube',
                      stamp_ns=stamp)))))
    rows.append((end + 1_000_000, '/scenario/events', String(data=to_text(
        scenario_event('passed', stamp_ns=end, elapsed_s=(end - t0) / 1e9, repetition=1,
                       reason='done')))))
    for k in range(samples + 2):
        stamp = t0 + k * 10_000_000
        t = speed * k / 100.0
        msg = JointState(name=list(PSM_CHAIN.joint_names),
                         position=[0.15 * math.sin(t), 0.1 * math.sin(2 * t), 0.16, 0.5 * t,
                                   0.2, -0.2])
        msg.header.stamp = ns_to_stamp(stamp)
        rows.append((stamp + 500_000, '/PSM1/measured_js', msg))
    return sorted(rows, key=lambda r: r[0])


def live_final_of(rows):
    """The final as the live analytics node computes it, and its penalty events."""
    keeper = ScoreKeeper(live_tally=True)
    events = []
    for _, topic, msg in rows:
        keeper.feed(topic, msg, None)
    keeper.finish()
    return keeper.final, events


def write_scored_bag(path: Path, trainee='alice', *, t0=T0, samples=200, contacts=1,
                     speed=1.0, summary=True, in_bag_final=True) -> dict:
    """Write a finished bag folder ``path`` and its ``score.json``; returns the live final."""
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    rows = session_rows(t0, samples, contacts, speed)
    final, _ = live_final_of(rows)
    end_ns = rows[-1][0] + 1_000_000
    if in_bag_final:
        rows.append((end_ns, '/score/final', String(data=json.dumps(final))))
        for c, penalty in enumerate(p for p in final['penalties'] for _ in range(p['count'])):
            rows.append((end_ns + c + 1, '/score/penalty_events', String(data=json.dumps(
                {'penalty': penalty['name'], 'instrument': 'PSM1', 'body': 'glass_cube',
                 'points': penalty['points_each'], 'elapsed_s': 0.2 * (c + 1)}))))
    definitions = DefinitionCache()
    with BagWriter(path, session={'trainee_id': trainee, 'session_name': path.name,
                                  'start_time_ns': str(t0 - 2 * 10**9),
                                  'package_version': '0.1.0',
                                  'scenario': SCENARIO.name}) as bag:
        for topic in dict.fromkeys(r[1] for r in rows):
            bag.add_topic(topic, definitions.definition(_TYPES.get(topic, 'std_msgs/msg/String')),
                          [OfferedQos()])
        for log_ns, topic, msg in sorted(rows, key=lambda r: r[0]):
            bag.write(topic, serialize_message(msg), log_ns)
    if summary:
        (path / 'score.json').write_text(json.dumps(final, indent=2))
    return final
