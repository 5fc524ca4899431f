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
