"""Offline scoring and reports on a small synthetic session bag (no DDS)."""
import json
import math

import numpy as np
import pytest

from corridors import scenario_event, sim_event
from isle_academy_ros.interfaces.codec import from_text, to_text
from isle_academy_ros.interfaces.events import ScenarioEvent, SimEvent
from isle_academy_ros.analytics.score_keeper import InstrumentFrames, ScoreKeeper
from isle_academy_ros.analytics.rescore import score_bag
from isle_academy_ros.analytics.scoring import SessionScorer
from isle_academy_ros.robot.kinematics import PSM_CHAIN
from isle_academy_ros.config import share_path
from isle_academy_ros.environment import prepare_ros_environment
from isle_academy_ros.recording.bag_qos import OfferedQos
from isle_academy_ros.recording.bag_writer import BagWriter
from isle_academy_ros.recording.definitions import DefinitionCache
from isle_academy_ros.recording.errors import BagReadError
from isle_academy_ros.reports.html import cohort_page, session_page
from isle_academy_ros.reports.report_cli import write_reports
from isle_academy_ros.reports.session_data import load_session
from isle_academy_ros.reports.svg import line_plot, nice_ticks
from isle_academy_ros.scenarios.definition import definition_to_json, load_scenario

prepare_ros_environment()
T0 = 1_800_000_000_000_000_000
SCENARIO = load_scenario(share_path('config', 'scenarios', 'wrist_articulation_1.yaml'))


def joints(k):
    t = k / 100.0
    return [0.15 * math.sin(t), 0.1 * math.sin(2 * t), 0.16, 0.5 * t, 0.2, -0.2]


def session_rows(samples=300, trainee_late_samples=5):
    """(log ns, topic, message) of a short passed run; a few samples stamped inside the
    run arrive after the 'passed' event (as they can live)."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState, Joy
    from std_msgs.msg import String

    from isle_academy_ros.shell.messages import ns_to_stamp
    end = T0 + samples * 10_000_000
    rows = [(T0 - 10**9, '/scenario/definition',
             String(data=json.dumps(definition_to_json(SCENARIO)))),
            (T0, '/scenario/events', String(data=to_text(
                scenario_event('started', stamp_ns=T0, elapsed_s=0.0, repetition=1)))),
            (T0 + 10**9, '/sim/events', String(data=to_text(
                sim_event('contact_begin', role='glass', instrument='PSM1', body='glass_cube',
                          stamp_ns=T0 + 10**9)))),
            (end + 1_000_000, '/scenario/events', String(data=to_text(
                scenario_event('passed', stamp_ns=end, elapsed_s=(end - T0) / 1e9,
                               repetition=1, reason='done'))))]
    for k in range(samples + 1):
        stamp = T0 + k * 10_000_000
        late = k > samples - trainee_late_samples
        msg = JointState(name=list(PSM_CHAIN.joint_names), position=joints(k))
        msg.header.stamp = ns_to_stamp(stamp)
        rows.append((end + 2_000_000 + k if late else stamp + 500_000, '/PSM1/measured_js', msg))
        pose = PoseStamped()
        pose.header.stamp = ns_to_stamp(stamp)
        pose.pose.position.x, pose.pose.position.z = 0.01 * math.sin(k / 30), 0.15
        rows.append((stamp + 600_000, '/PSM1/measured_cp', pose))
    for k, value in enumerate([0, 1, 0, 2, 0]):
        rows.append((T0 + k * 500_000_000 + 7, '/footpedals/clutch', Joy(buttons=[value])))
    return sorted(rows, key=lambda r: r[0])


def write_session(path, rows, trainee='T-1'):
    from rclpy.serialization import serialize_message
    types = {'/PSM1/measured_js': 'sensor_msgs/msg/JointState',
             '/PSM1/measured_cp': 'geometry_msgs/msg/PoseStamped',
             '/footpedals/clutch': 'sensor_msgs/msg/Joy'}
    definitions = DefinitionCache()
    with BagWriter(path, session={'trainee_id': trainee, 'session_name': path.name,
                                  'start_time': '2026-01-01T10:00:00'}) as bag:
        for topic in dict.fromkeys(r[1] for r in rows):
            bag.add_topic(topic, definitions.definition(types.get(topic, 'std_msgs/msg/String')),
                          [OfferedQos()])
        for log_ns, topic, msg in rows:
            bag.write(topic, serialize_message(msg), log_ns)


def reference_final(rows):
    """The scoring rules applied plainly: every sample and contact stamped inside the run
    counts, in whatever order it arrived (the live node waits for late samples too)."""
    scorer, end = None, None
    for _, topic, msg in rows:
        if topic == '/scenario/definition':
            scorer = SessionScorer(SCENARIO, InstrumentFrames())
        elif topic == '/scenario/events':
            event = from_text(ScenarioEvent, msg.data)
            if event.type.ends_run:
                end = event
            else:
                scorer.on_scenario_event(event)
        elif topic == '/sim/events':
            scorer.on_sim_event(from_text(SimEvent, msg.data))
        elif topic == '/PSM1/measured_js':
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            scorer.on_joint_positions('PSM1', np.array(msg.position), stamp)
    return scorer.on_scenario_event(end)


def test_score_of_a_bag_equals_the_rules_applied_to_every_sample_of_the_run(tmp_path):
    rows = session_rows()
    write_session(tmp_path / 'run', rows)
    expected = reference_final(rows)
    assert expected['state'] == 'passed' and expected['penalties'][0]['count'] == 1
    assert score_bag(tmp_path / 'run').final == expected


def test_events_before_the_definition_are_held_back_until_it_arrives():
    scorer = ScoreKeeper()
    scorer.on_scenario_event(scenario_event('started', stamp_ns=T0))
    scorer.on_joints('PSM1', joints(0), T0)          # no scorer yet: dropped, as live
    scorer.on_definition(json.dumps(definition_to_json(SCENARIO)))
    scorer.on_joints('PSM1', joints(1), T0 + 10**7)
    scorer.on_joints('PSM1', [0.0, float('nan'), 0, 0, 0, 0], T0 + 2 * 10**7)
    scorer.on_scenario_event(scenario_event('failed', stamp_ns=T0 + 10**9))
    assert scorer.final is None and scorer.ending      # waits for samples up to the end
    scorer.finish()
    assert scorer.final['state'] == 'failed' and scorer.final['total'] == 0.0
    assert scorer.dropped_samples == 1


def test_score_of_a_missing_bag_is_a_read_error_naming_it(tmp_path):
    with pytest.raises(BagReadError, match='nothing_here: no such bag'):
        score_bag(tmp_path / 'nothing_here')


def test_the_session_page_and_the_cohort_page_show_a_synthetic_session(tmp_path):
    write_session(tmp_path / 'bags' / 'run_1', session_rows(), 'T-1')
    write_session(tmp_path / 'bags' / 'run_2', session_rows(200), 'T-1')
    data = load_session(tmp_path / 'bags' / 'run_1')
    assert data.trainee == 'T-1' and data.final['state'] == 'passed'
    assert [(round(a, 6), round(b, 6), kind) for a, b, kind in data.pedals['clutch']] == \
        [(0.5, 1.0, 'pressed'), (1.5, 2.0, 'tap')]
    assert len(data.tips['PSM1'][0]) == 301
    page = session_page(data)
    assert 'glass_contact' in page and 'penalty' in page and '<svg' in page
    assert 'No live final score in the bag' in page
    written = write_reports([tmp_path / 'bags' / 'run_1', tmp_path / 'bags' / 'run_2'],
                            tmp_path / 'out', stream=None)
    cohort = written[-1].read_text()
    assert cohort.count('<circle') == 2 and 'href="run_2.html"' in cohort


def test_plot_text_is_escaped_and_ticks_are_round_numbers():
    svg = line_plot([('<b>&', [0, 1], [0, 1])], title='a<b', x_label='x', y_label='y')
    assert '&lt;b&gt;&amp;' in svg and 'a&lt;b' in svg and '<b>' not in svg
    assert nice_ticks(0.0, 1.0) == [0.0, 0.2, 0.4, 0.6, 0.8, 1.0]
    assert cohort_page([]).count('<h2>') == 0
