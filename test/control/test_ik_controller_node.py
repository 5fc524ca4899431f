"""ik_controller + arm_sim as processes: master motion moves the simulated instrument by
α in the camera view; the clutch holds it; bad input holds it still."""
import math

import numpy as np
import pytest
from geometry_msgs.msg import PoseStamped
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String

from isle_academy_ros.geometry import inverse, transform
from isle_academy_ros.geometry.frames import T_TIP_VIEW
from isle_academy_ros.shell.messages import pose_stamped, pose_to_matrix
from isle_academy_ros.shell.qos import EVENTS
from ros_harness import CONFIG

pytestmark = pytest.mark.graph

MASTER_HOME = np.array([0.35, -0.12, -0.25])


class Console:
    """Streams a master pose at 100 Hz from the observer, like master_input would."""

    def __init__(self, observer):
        self.observer = observer
        self.position = MASTER_HOME.copy()
        self.valid = True
        self.pub = observer.publisher(PoseStamped, '/MTMR/measured_cp')
        self.clutch = observer.publisher(Joy, '/footpedals/clutch', EVENTS)
        observer.node.create_timer(0.01, self.tick)

    def tick(self):
        msg = pose_stamped(transform(None, self.position), 'HRSV',
                           self.observer.node.get_clock().now().to_msg())
        if not self.valid:
            msg.pose.orientation.w = math.nan
        self.pub.publish(msg)

    def press_clutch(self, pressed):
        self.clutch.publish(Joy(axes=[], buttons=[1 if pressed else 0]))


def tip_in_view(messages):
    return (inverse(T_TIP_VIEW) @ pose_to_matrix(messages[-1][1].pose))[:3, 3]


def reaches(observer, tips, expected, tolerance_m=1.5e-3, timeout_s=15.0):
    """Wait until the tip (camera view, m) is within ``tolerance_m`` of ``expected``."""
    return observer.wait_for(
        lambda: bool(tips) and np.linalg.norm(tip_in_view(tips) - expected) < tolerance_m,
        timeout_s)


def after_commands(observer, commands, count=60):
    """Wait until the controller has sent ``count`` more commands (0.3 s at 200 Hz)."""
    target = len(commands) + count
    return observer.wait_for(lambda: len(commands) >= target, 10.0)


def test_master_motion_moves_the_instrument_by_the_scale_and_clutch_holds_it(launcher, observer):
    launcher.start('arm_sim', param_files=[CONFIG / 'cart.yaml', CONFIG / 'arm_sim.yaml'])
    launcher.start('ik_controller', param_files=[CONFIG / 'cart.yaml',
                                                 CONFIG / 'ik_controller.yaml'])
    tips = observer.collect(PoseStamped, '/PSM1/measured_cp')
    commands = observer.collect(JointState, '/PSM1/servo_jp')
    states = observer.collect(String, '/MTMR_PSM1/current_state', EVENTS)
    console = Console(observer)
    assert observer.wait_for(lambda: len(commands) > 10 and len(tips) > 10, 30.0), \
        'teleop never engaged'
    assert after_commands(observer, commands)
    start = tip_in_view(tips)

    console.position = MASTER_HOME + [0.05, -0.03, 0.02]
    assert reaches(observer, tips, start + 0.2 * np.array([0.05, -0.03, 0.02]))

    console.press_clutch(True)
    assert observer.wait_for(lambda: states and states[-1][1].data == 'CLUTCHED', 5.0)
    held = tip_in_view(tips)
    console.position = MASTER_HOME                      # re-centre the hand while clutched
    assert after_commands(observer, commands)
    np.testing.assert_allclose(tip_in_view(tips), held, atol=1e-3)

    console.press_clutch(False)
    assert observer.wait_for(lambda: states[-1][1].data == 'ENABLED', 5.0)
    np.testing.assert_allclose(tip_in_view(tips), held, atol=1e-3)   # no jump on release
    console.position = MASTER_HOME + [0.0, 0.05, 0.0]
    assert reaches(observer, tips, held + [0.0, 0.01, 0.0])

    before = tip_in_view(tips)
    console.valid = False                    # NaN quaternions: dropped, the arm holds
    console.position = MASTER_HOME + [0.1, 0.1, 0.1]
    assert observer.wait_for(lambda: states[-1][1].data == 'CLUTCHED', 5.0)
    assert after_commands(observer, commands)
    np.testing.assert_allclose(tip_in_view(tips), before, atol=1e-3)
