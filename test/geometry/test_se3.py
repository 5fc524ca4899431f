"""The SE(3) helpers used across the cores."""
import math

import numpy as np
import pytest

from isle_academy_ros.geometry import angle_between, rot_z


def test_angle_between_is_the_unsigned_angle_whatever_the_lengths():
    assert angle_between([1, 0, 0], [0, 3, 0]) == pytest.approx(math.pi / 2)
    assert angle_between([0, 0, 2], [0, 0, -0.5]) == pytest.approx(math.pi)
    assert angle_between([1, 1, 0], [2, 2, 0]) == pytest.approx(0.0, abs=1e-7)
    turned = rot_z(0.7) @ np.array([1.0, 0.0, 0.0])
    assert angle_between([5, 0, 0], turned) == pytest.approx(0.7)


def test_angle_between_rounding_past_one_and_a_zero_vector_give_an_angle_not_an_error():
    u = np.array([0.1, 0.2, 0.3])
    assert angle_between(u, u * (1 + 1e-15)) == pytest.approx(0.0, abs=1e-7)
    assert angle_between([0, 0, 0], [1, 0, 0]) == pytest.approx(math.pi / 2)
