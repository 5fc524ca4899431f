"""The bridge's decisions without DDS: allow-list, validation, rate limits, the driver."""
import json
import math

import pytest

from isle_academy_ros.console.access import token_matches, token_of_target
from isle_academy_ros.console.core import Accepted, BridgeCore, Refused
from isle_academy_ros.console.limits import Throttle, TokenBucket
from isle_academy_ros.console.policy import DISPLAY_TOPICS, INPUT_TOPICS, input_topic
from isle_academy_ros.console.validation import (InputRefused, PedalInput, PoseInput,
                                                 parse_input)

POSE = 'geometry_msgs/msg/PoseStamped'


def pose_json(x=0.3, y=0.0, z=-0.2, q=(0.0, 0.0, 0.0, 1.0)) -> bytes:
    return json.dumps({'header': {}, 'pose': {'position': {'x': x, 'y': y, 'z': z},
                       'orientation': dict(zip('xyzw', q))}}).encode()


def test_the_allow_list_never_holds_arm_commands_or_scenario_topics_but_the_menu_command():
    assert not [t for t in INPUT_TOPICS if '/servo' in t or t.startswith('/ECM')]
    assert [t for t in INPUT_TOPICS if t.startswith('/scenario/')] == ['/scenario/command']
    assert input_topic('/PSM1/servo_jp') is None
    assert input_topic('/MTMR/measured_cp').frame_id == 'HRSV'


def test_display_streams_are_throttled_below_control_rates():
    rates = {t.topic: t.max_rate_hz for t in DISPLAY_TOPICS}
    assert 0 < rates['/PSM1/measured_js'] <= 60 and 0 < rates['/PSM1/measured_cp'] <= 60


def test_a_valid_master_pose_parses_to_a_typed_input():
    value = parse_input(INPUT_TOPICS['/MTMR/measured_cp'], pose_json())
    assert value == PoseInput((0.3, 0.0, -0.2), (0.0, 0.0, 0.0, 1.0))


@pytest.mark.parametrize('payload, reason', [
    (b'{"pose": {"position": {"x": NaN, "y": 0, "z": 0}, '
     b'"orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}}', 'not finite'),
    (pose_json(q=(0.0, 0.0, 0.0, 2.0)), 'not a unit quaternion'),
    (pose_json(x=50.0), 'm from the origin'),
    (b'{"pose": ', 'not JSON'),
    (b'[1, 2]', 'not a JSON object'),
    (b'{"pose": {"position": {"x": "1", "y": 0, "z": 0}}}', 'not a number'),
    (b'{"pose": {"position": {"x": 0, "y": 0}}}', 'position.z is missing'),
    (b' ' * 5000, 'bytes'),
])
def test_bad_poses_are_refused_with_their_reason(payload, reason):
    with pytest.raises(InputRefused, match=reason):
        parse_input(INPUT_TOPICS['/MTMR/measured_cp'], payload)


def test_the_command_topic_takes_only_start_with_a_scenario_name():
    entry = INPUT_TOPICS['/scenario/command']
    assert parse_input(entry, b'{"data": "start clutch_1"}').scenario == 'clutch_1'
    for text in ('abort', 'start ../etc', 'start', 'stop clutch_1'):
        with pytest.raises(InputRefused, match="only 'start <scenario>'"):
            parse_input(entry, json.dumps({'data': text}).encode())


def test_pedals_and_grippers_are_range_checked():
    pedal = INPUT_TOPICS['/footpedals/clutch']
    assert parse_input(pedal, b'{"axes": [], "buttons": [1]}') == PedalInput(1)
    with pytest.raises(InputRefused, match='not 0, 1 or 2'):
        parse_input(pedal, b'{"axes": [], "buttons": [7]}')
    grip = INPUT_TOPICS['/MTMR/gripper/measured_js']
    assert parse_input(grip, b'{"name": ["gripper"], "position": [0.5]}').opening_rad == 0.5
    with pytest.raises(InputRefused, match='outside'):
        parse_input(grip, b'{"name": ["gripper"], "position": [9]}')


def test_a_channel_off_the_allow_list_is_refused_at_advertise_and_at_every_message():
    core = BridgeCore()
    refused = core.advertise(1, 7, '/PSM1/servo_jp', 'json', 'sensor_msgs/msg/JointState')
    assert isinstance(refused, Refused) and 'not a topic browsers may publish' in refused.reason
    decision = core.message(1, 7, b'{"name": [], "position": []}', 0.0)
    assert isinstance(decision, Refused) and decision.topic == '/PSM1/servo_jp'
    assert 'encoding' in core.advertise(1, 8, '/MTMR/measured_cp', 'cdr', POSE).reason


def test_input_over_its_rate_is_refused():
    core = BridgeCore()
    assert core.advertise(1, 1, '/scenario/command', 'json', 'std_msgs/msg/String') is None
    msg = b'{"data": "start clutch_1"}'
    results = [core.message(1, 1, msg, 0.0) for _ in range(5)]
    assert [isinstance(r, Accepted) for r in results] == [True, True, False, False, False]
    assert 'rate limit' in results[2].reason
    assert isinstance(core.message(1, 1, msg, 1.5), Accepted)


def test_one_browser_drives_and_others_watch_until_it_leaves():
    core = BridgeCore()
    for client in (1, 2):
        core.advertise(client, 1, '/MTMR/measured_cp', 'json', POSE)
    assert isinstance(core.message(1, 1, pose_json(), 0.0), Accepted)
    watcher = core.message(2, 1, pose_json(), 0.01)
    assert isinstance(watcher, Refused) and 'driving' in watcher.reason
    core.client_left(1)
    assert isinstance(core.message(2, 1, pose_json(), 0.02), Accepted)


def test_a_pedal_press_clicks_once():
    core = BridgeCore()
    core.advertise(1, 1, '/footpedals/clutch', 'json', 'sensor_msgs/msg/Joy')
    clicks = [core.message(1, 1, json.dumps({'axes': [], 'buttons': [v]}).encode(), t * 0.1).click
              for t, v in enumerate([0, 1, 1, 0, 1])]
    assert clicks == [None, 'clutch', None, None, 'clutch']


def test_throttle_and_token_bucket_bound_rates():
    throttle = Throttle(60.0)
    passed = sum(throttle.allow(i / 250.0) for i in range(250))
    assert 55 <= passed <= 61
    bucket = TokenBucket(10.0, 2)
    assert sum(bucket.allow(i / 1000.0) for i in range(1000)) <= 2 + 10 + 1
    assert math.isclose(Throttle(0).allow(0.0), True)


def test_the_token_comes_from_the_query_or_the_cookie_and_must_match():
    assert token_of_target('/?token=abc') == 'abc'
    assert token_of_target('/static/app.js', 'a=b; isle_console_token=xyz') == 'xyz'
    assert token_of_target('/') is None
    assert token_matches('abc', 'abc') and not token_matches('abc', 'abd')
    assert not token_matches('abc', None) and not token_matches('abc', '')


def test_a_burst_of_streamed_input_goes_on_as_its_latest_item():
    from isle_academy_ros.console.limits import LatestSlots
    slots = LatestSlots(0.005)
    assert slots.offer('/MTMR/measured_cp', 1, 0.0) == 1
    assert [slots.offer('/MTMR/measured_cp', k, 0.0001 * k) for k in (2, 3, 4)] == [None] * 3
    assert slots.due(0.002) == []
    assert slots.due(0.006) == [4] and slots.due(0.02) == []
    assert slots.offer('/MTMR/measured_cp', 5, 0.03) == 5


def test_the_tablet_sets_only_a_motion_scale_in_range():
    entry = INPUT_TOPICS['/console/teleop/set_scale']
    assert parse_input(entry, b'{"data": 0.4}').scale == 0.4
    for bad in (b'{"data": 0}', b'{"data": 3}', b'{"data": NaN}', b'{"data": "0.2"}'):
        with pytest.raises(InputRefused):
            parse_input(entry, bad)


def test_a_scored_stream_from_the_browser_keeps_the_history_of_every_scored_stream():
    # The bridge publishes the page's masters; the recorder and the analytics must both get
    # every sample (a depth of 10 lost some under load: the live master path and the bag's
    # differed by 5 mm in CI).
    from isle_academy_ros.analytics.score_keeper import SCORED_STREAMS
    from isle_academy_ros.console.bridge_node import INPUT_PUBLISHERS
    from isle_academy_ros.shell.qos import EVENTS, SCORED_STREAM, STREAM
    core = BridgeCore.for_console(['tracker_left_foot', 'tracker_right_foot'], False)
    scored = [e for e in core.inputs.values() if e.topic in SCORED_STREAMS]
    assert {e.topic for e in scored} >= {'/MTMR/measured_cp', '/MTML/measured_cp',
                                         '/footpedals/coag'}
    for entry in scored:
        _, profile = INPUT_PUBLISHERS[entry.kind]
        if entry.kind.value == 'master_pose':          # a stream: SCORED_STREAM's 4 s
            assert profile == SCORED_STREAM, entry.topic
        else:                                          # a pedal: one message per change
            assert profile == EVENTS, entry.topic
    vr = next(e for e in core.inputs.values() if e.topic == '/vr/right_controller/pose')
    assert INPUT_PUBLISHERS[vr.kind][1] == STREAM       # not scored: latest wins
