"""The tablet's commands and the tracked-feet console without DDS: parsing, when a command
may run and what carries it out, what the tablet then shows, and the allow-list with the
pedals coming from tracked feet."""
import json

import pytest

from isle_academy_ros.console.core import BridgeCore, Refused
from isle_academy_ros.console.policy import DEFAULT_TRACKER_IDS, InputKind, input_topics
from isle_academy_ros.console.tablet import (CalibrateFloor, CallTrigger, PedalBlock,
                                             SetParameter, Tablet, TabletRefused,
                                             ViewerHeight, parse_command)
from isle_academy_ros.console.validation import InputRefused, TabletInput, parse_input
from isle_academy_ros.interfaces.events import CLUTCHED, DISABLED, FOLLOWING

KNOWN = Tablet(True, viewer_position_m=(0.0, 0.0, 1.2), pedal_block_m=(0.0, 0.0, 0.01))


def test_the_three_commands_parse_to_typed_values():
    assert parse_command('viewer_height 1.25') == ViewerHeight(1.25)
    assert parse_command('pedal_block 0.02 -0.01') == PedalBlock(0.02, -0.01)
    assert parse_command('calibrate_floor') == CalibrateFloor()


@pytest.mark.parametrize('text, reason', [
    ('viewer_height 3', 'outside 0.8..2.0 m'),
    ('viewer_height nan', 'not finite'),
    ('viewer_height', 'takes 1 number'),
    ('viewer_height 1.2 1.3', 'takes 1 number'),
    ('pedal_block 0.6 0', 'beyond ±0.5 m'),
    ('pedal_block x 0', 'not a number'),
    ('calibrate_floor now', 'unknown tablet command'),
    ('rm -rf /', 'unknown tablet command'),
    ('', 'unknown tablet command'),
    ('viewer_height ' + '1' * 80, 'at most 64 characters'),
    (12, 'is a string'),
])
def test_bad_commands_are_refused_with_their_reason(text, reason):
    with pytest.raises(TabletRefused, match=reason):
        parse_command(text)


def test_the_head_height_goes_to_master_input_only_when_no_master_drives_its_arm():
    with pytest.raises(TabletRefused, match='MTMR_PSM1 following: hold the clutch'):
        KNOWN.request(ViewerHeight(1.3), {'MTMR_PSM1': FOLLOWING, 'MTML_PSM2': CLUTCHED})
    request = KNOWN.request(ViewerHeight(1.3), {'MTMR_PSM1': CLUTCHED, 'MTML_PSM2': DISABLED})
    assert request == SetParameter('master_input', 'viewer_position_m', (0.0, 0.0, 1.3))
    with pytest.raises(TabletRefused, match='has not reported'):
        Tablet(True).request(ViewerHeight(1.3), {})


def test_pedal_commands_need_tracked_feet_and_keep_the_block_height():
    assert KNOWN.request(PedalBlock(0.02, -0.01), {}) == \
        SetParameter('pedal_detector', 'pedal_block_offset', (0.02, -0.01, 0.01))
    assert KNOWN.request(CalibrateFloor(), {}) == CallTrigger('/pedal_detector/calibrate_floor')
    page_pedals = Tablet(False, viewer_position_m=(0.0, 0.0, 1.2))
    for command in (PedalBlock(0.0, 0.0), CalibrateFloor()):
        with pytest.raises(TabletRefused, match='the page is the pedal box'):
            page_pedals.request(command, {})


def test_the_tablet_shows_what_the_nodes_confirmed_and_the_last_outcome():
    request = KNOWN.request(ViewerHeight(1.3), {})
    failed = KNOWN.confirmed(request, False, 'refused by master_input', 'viewer_height 1.3')
    assert failed.viewer_position_m == (0.0, 0.0, 1.2)
    done = KNOWN.confirmed(request, True, 'ok', 'viewer_height 1.3')
    state = json.loads(done.to_json())
    assert state['viewer_position_m'] == [0.0, 0.0, 1.3]
    assert state['last'] == {'command': 'viewer_height 1.3', 'ok': True, 'message': 'ok',
                             'number': 1}
    assert Tablet(True).reported('pedal_detector', 'pedal_block_offset', [0.1, 0, 0]) \
        .pedal_block_m == (0.1, 0.0, 0.0)
    assert Tablet(True).reported('pedal_detector', 'other', [0.1, 0, 0]) == Tablet(True)
    following = Tablet(True).teleop({'MTMR_PSM1': FOLLOWING, 'MTML_PSM2': CLUTCHED})
    assert json.loads(following.to_json())['following'] == ['MTMR_PSM1']


def test_the_same_answer_twice_is_two_documents():
    # the page skips a state document it already has (the bridge sends it every 2 s)
    once = Tablet(True).refused('calibrate_floor', 'left foot: no current pose')
    twice = once.refused('calibrate_floor', 'left foot: no current pose')
    assert once.to_json() != twice.to_json()
    assert [json.loads(t.to_json())['last']['number'] for t in (once, twice)] == [1, 2]
    request = KNOWN.request(ViewerHeight(1.3), {})
    assert KNOWN.confirmed(request, True, 'ok', 'viewer_height 1.3').confirmed(
        request, True, 'ok', 'viewer_height 1.3').last.number == 2


def test_a_tablet_message_is_validated_like_any_browser_input():
    entry = input_topics()['/console/tablet/command']
    assert entry.kind is InputKind.TABLET
    value = parse_input(entry, json.dumps({'data': 'viewer_height 1.3'}).encode())
    assert value == TabletInput('viewer_height 1.3', ViewerHeight(1.3))
    with pytest.raises(InputRefused, match='pedal_block takes 2 number'):
        parse_input(entry, json.dumps({'data': 'pedal_block'}).encode())
    with pytest.raises(InputRefused, match='a tablet command is a string'):
        parse_input(entry, json.dumps({'data': ['calibrate_floor']}).encode())


def test_with_tracked_feet_the_pedals_are_refused_and_the_trackers_accepted():
    feet = BridgeCore.for_console(DEFAULT_TRACKER_IDS, pedals_from_feet=True)
    refused = feet.advertise(1, 1, '/footpedals/clutch', 'json', 'sensor_msgs/msg/Joy')
    assert isinstance(refused, Refused) and 'tracked feet' in refused.reason
    tracker = f'/vr/trackers/{DEFAULT_TRACKER_IDS[0]}/pose'
    assert feet.advertise(1, 2, tracker, 'json', 'geometry_msgs/msg/PoseStamped') is None
    pose = json.dumps({'pose': {'position': {'x': 0.4, 'y': 0.2, 'z': 0.1},
                                'orientation': {'x': 0, 'y': 0, 'z': 0, 'w': 1}}}).encode()
    accepted = feet.message(1, 2, pose, 0.0)
    assert accepted.entry.frame_id == 'vr_world'
    assert isinstance(feet.message(1, 2, pose.replace(b'"w": 1', b'"w": 2'), 0.1), Refused)
    page = BridgeCore.for_console(DEFAULT_TRACKER_IDS, pedals_from_feet=False)
    assert page.advertise(1, 1, '/footpedals/clutch', 'json', 'sensor_msgs/msg/Joy') is None
    assert page.advertise(1, 2, '/vr/trackers/someone_else/pose', 'json',
                          'geometry_msgs/msg/PoseStamped') is not None
