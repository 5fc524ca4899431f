"""The edge's message checks: a pose in its frame, a String's JSON object."""
import math

import pytest
from geometry_msgs.msg import PoseStamped

from isle_academy_ros.shell.messages import json_object, pose_in_frame


def _pose(frame, w=1.0, x=0.1):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x = x
    msg.pose.orientation.w = w
    return msg


def test_a_pose_in_its_frame_is_a_transform_and_anything_else_says_why():
    T = pose_in_frame(_pose('HRSV'), 'HRSV')
    assert T[0, 3] == pytest.approx(0.1) and T[3, 3] == 1.0
    with pytest.raises(ValueError, match="frame 'map' is not HRSV"):
        pose_in_frame(_pose('map'), 'HRSV')
    with pytest.raises(ValueError, match="frame 'xxxxxxxxxx"):    # a long name is cut
        pose_in_frame(_pose('x' * 5000), 'HRSV')
    with pytest.raises(ValueError, match='not finite'):
        pose_in_frame(_pose('HRSV', x=math.nan), 'HRSV')
    with pytest.raises(ValueError):
        pose_in_frame(_pose('HRSV', w=0.0), 'HRSV')


@pytest.mark.parametrize(('text', 'why'), [('{"a": ', 'not JSON'), ('[1, 2]', 'but list'),
                                           ('"x"', 'but str'), ('', 'not JSON')])
def test_a_string_that_is_not_a_json_object_says_why(text, why):
    with pytest.raises(ValueError, match=why):
        json_object(text)


def test_a_json_object_is_returned():
    assert json_object('{"state": "running", "elapsed_s": 1.5}') == {
        'state': 'running', 'elapsed_s': 1.5}
