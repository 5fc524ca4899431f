"""master_input as a process: a controller pose in vr_world becomes the master pose in
HRSV, and the viewer's height set at run time (the console tablet's head height) is used
from the next pose on; a bad viewer position is refused with the reason."""
import pytest
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter

from isle_academy_ros.geometry import transform
from isle_academy_ros.shell.messages import pose_stamped
from ros_harness import CONFIG, wait_until

pytestmark = pytest.mark.graph

CONTROLLER_Z_M = 1.0


def set_viewer(observer, value):
    client = observer.node.create_client(SetParameters, '/master_input/set_parameters')
    assert client.wait_for_service(timeout_sec=20.0)
    future = client.call_async(SetParameters.Request(parameters=[Parameter(
        'viewer_position_m', Parameter.Type.DOUBLE_ARRAY, value).to_parameter_msg()]))
    assert wait_until(future.done, 10.0)
    return future.result().results[0]


def test_the_viewer_height_changes_at_run_time_and_a_bad_one_is_refused(launcher, observer):
    launcher.start('master_input', param_files=[CONFIG / 'master_input.yaml',
                                                CONFIG / 'console.yaml'])
    masters = observer.collect(PoseStamped, '/MTMR/measured_cp')
    controller = observer.publisher(PoseStamped, '/vr/right_controller/pose')
    pose = pose_stamped(transform(None, [0.4, -0.1, CONTROLLER_Z_M]), 'vr_world',
                        observer.node.get_clock().now().to_msg())
    observer.node.create_timer(0.02, lambda: controller.publish(pose))

    def master_z_is(z):
        return lambda: bool(masters) and abs(masters[-1][1].pose.position.z - z) < 1e-9
    assert wait_until(master_z_is(CONTROLLER_Z_M - 1.2), 20.0)   # console.yaml: 1.2 m
    assert set_viewer(observer, [0.0, 0.0, 1.3]).successful
    assert wait_until(master_z_is(CONTROLLER_Z_M - 1.3), 5.0)
    refused = set_viewer(observer, [0.0, 1.3])
    assert not refused.successful and 'viewer_position_m' in refused.reason
    assert masters[-1][1].pose.position.z == pytest.approx(CONTROLLER_Z_M - 1.3)


def test_gripper_closed_is_an_event_sent_when_it_changes(launcher, observer):
    """As on the dVRK: ``gripper/closed`` only when the trigger crosses the closed opening
    (the opening itself goes on at every trigger message), latched for a late subscriber."""
    from sensor_msgs.msg import JointState, Joy
    from std_msgs.msg import Bool

    from isle_academy_ros.shell.qos import LATCHED
    launcher.start('master_input', param_files=[CONFIG / 'master_input.yaml',
                                                CONFIG / 'console.yaml'])
    closed = observer.collect(Bool, '/MTMR/gripper/closed', LATCHED)
    openings = observer.collect(JointState, '/MTMR/gripper/measured_js')
    joy = observer.publisher(Joy, '/vr/right_controller/joy')

    def sent(trigger):   # one trigger message, and its opening back
        seen = len(openings)
        joy.publish(Joy(axes=[trigger]))
        return wait_until(lambda: len(openings) > seen, 0.5)
    assert wait_until(lambda: sent(0.0), 20.0), 'master_input is not answering'
    for trigger in [0.0] * 4 + [1.0] * 5 + [0.2] * 5:   # open, squeezed, let go
        assert wait_until(lambda t=trigger: sent(t), 10.0), 'no opening'
    assert wait_until(lambda: len(closed) >= 3, 5.0)
    assert [m.data for _, m in closed] == [False, True, False]
    late = observer.collect(Bool, '/MTMR/gripper/closed', LATCHED)
    assert wait_until(lambda: late, 10.0) and late[-1][1].data is False
