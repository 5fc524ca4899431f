"""Cart mounts: arm bases aim their shafts where configured; the camera image stays upright."""
import numpy as np
import pytest

from isle_academy_ros.robot.cart import CART_PARAMETER_DEFAULTS, ArmMount, \
    cart_from_parameters, mount_matrix
from isle_academy_ros.robot.kinematics import ECM_CHAIN, PSM_CHAIN, forward_kinematics
from isle_academy_ros.geometry.frames import R_TIP_VIEW


def test_a_mounted_arm_at_zero_points_its_shaft_at_the_aim_point():
    mount = ArmMount((-0.03, -0.08, 0.20), (0.0, 0.0, 0.03))
    base = mount_matrix(mount)
    tip = base @ forward_kinematics(PSM_CHAIN, [0, 0, 0.12, 0, 0, 0])
    direction = tip[:3, 3] - base[:3, 3]
    aim = np.subtract(mount.aim_m, mount.port_m)
    cosine = direction @ aim / np.linalg.norm(direction) / np.linalg.norm(aim)
    assert cosine == pytest.approx(1.0, abs=1e-9)
    np.testing.assert_allclose(base[:3, :3] @ base[:3, :3].T, np.eye(3), atol=1e-12)


def test_the_default_camera_sees_the_table_upright_from_the_trainee_side():
    cart = cart_from_parameters(CART_PARAMETER_DEFAULTS.__getitem__)
    tip = cart.bases['ECM'] @ forward_kinematics(ECM_CHAIN, cart.ecm_joint_positions)
    view = tip[:3, :3] @ R_TIP_VIEW   # columns: forward, image-left, image-up in world
    assert view[0, 0] > 0.3 and view[2, 0] < -0.5    # looks forward and down
    assert view[1, 1] > 0.99                        # image-left is world +y
    assert view[2, 2] > 0.3                         # image-up points up


def test_an_aim_point_on_the_port_is_refused():
    with pytest.raises(ValueError, match='aim point equals its port'):
        mount_matrix(ArmMount((0.0, 0.0, 0.2), (0.0, 0.0, 0.2)))
