"""VR controller → master mapping and its inverse; trigger → gripper."""
import math

import numpy as np
import pytest

from isle_academy_ros.geometry import rot_z, transform
from isle_academy_ros.input.vr_mapping import ViewerPlacement, controller_from_master, \
    gripper_from_trigger, master_from_controller


def test_a_controller_in_front_of_the_viewer_is_a_master_in_front_of_hrsv():
    viewer = ViewerPlacement((1.0, 2.0, 1.2), math.pi / 2)   # viewer faces vr_world +y
    controller = transform(rot_z(math.pi / 2), [1.0, 2.4, 1.0])
    master = master_from_controller(controller, viewer)
    np.testing.assert_allclose(master[:3, 3], [0.4, 0.0, -0.2], atol=1e-12)
    np.testing.assert_allclose(master[:3, :3], np.eye(3), atol=1e-12)
    np.testing.assert_allclose(controller_from_master(master, viewer), controller, atol=1e-12)


def test_trigger_closes_the_gripper_and_rejects_nan():
    assert gripper_from_trigger(0.0) == pytest.approx(math.radians(60))
    assert gripper_from_trigger(1.0) == 0.0
    assert gripper_from_trigger(1.3) == 0.0
    with pytest.raises(ValueError, match='trigger value is not finite'):
        gripper_from_trigger(float('nan'))
