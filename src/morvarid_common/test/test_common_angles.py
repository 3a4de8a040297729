import math

import numpy as np
import pytest
from morvarid_common.angles import (
    quaternion_from_yaw,
    roll_pitch_from_quaternion,
    wrap_pi,
    yaw_from_quaternion,
)


def test_wrap_pi_floats_and_arrays():
    assert wrap_pi(math.pi) == pytest.approx(-math.pi)
    assert wrap_pi(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert isinstance(wrap_pi(7.0), float)
    w = wrap_pi([0.0, 2 * math.pi + 0.1, -math.pi - 0.1])
    assert isinstance(w, np.ndarray)
    assert w == pytest.approx([0.0, 0.1, math.pi - 0.1])


def test_yaw_round_trip_floats_and_arrays():
    yaws = [-3.0, -1.0, 0.0, 0.5, 2.5]
    for yaw in yaws:
        assert yaw_from_quaternion(*quaternion_from_yaw(yaw)) == pytest.approx(yaw)
    q = np.array([quaternion_from_yaw(y) for y in yaws])
    assert yaw_from_quaternion(*q.T) == pytest.approx(yaws)


def test_roll_pitch_of_a_pure_roll_and_a_pure_pitch():
    a = 0.3
    r, p = roll_pitch_from_quaternion(math.sin(a / 2), 0.0, 0.0, math.cos(a / 2))
    assert (float(r), float(p)) == pytest.approx((a, 0.0))
    r, p = roll_pitch_from_quaternion(0.0, math.sin(a / 2), 0.0, math.cos(a / 2))
    assert (float(r), float(p)) == pytest.approx((0.0, a))
