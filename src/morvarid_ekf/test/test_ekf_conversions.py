"""Message-edge conversions of ekf_node (pure) and the parameter file's agreement with
the config dataclass."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import yaml
from morvarid_common.angles import quaternion_from_yaw, yaw_from_quaternion
from morvarid_common.paths import config_file
from morvarid_ekf.conversions import (
    NOT_ESTIMATED_VAR,
    current_covariance,
    enu_to_geodetic,
    geodetic_to_enu,
    pose_covariance,
    twist_covariance,
)

from morvarid_ekf.config import EkfConfig

DATUM = (36.856451, 53.369, 0.0)


def test_ekf_geodetic_to_enu_about_the_datum():
    assert geodetic_to_enu(*DATUM, DATUM) == pytest.approx((0.0, 0.0), abs=1e-6)
    # one arc-minute of latitude is about 1852 m north; of longitude cos(lat) times that
    e, n = geodetic_to_enu(DATUM[0] + 1 / 60, DATUM[1], 0.0, DATUM)
    assert abs(e) < 0.01 and n == pytest.approx(1849.0, abs=5.0)
    e, n = geodetic_to_enu(DATUM[0], DATUM[1] + 1 / 60, 0.0, DATUM)
    assert e == pytest.approx(1852.0 * math.cos(math.radians(DATUM[0])), rel=0.01)
    for east, north in ((123.4, -56.7), (-500.0, 800.0)):
        lat, lon, alt = enu_to_geodetic(east, north, DATUM)
        assert geodetic_to_enu(lat, lon, alt, DATUM) == pytest.approx((east, north), abs=1e-6)


@pytest.mark.parametrize("yaw", [0.0, 0.5, -2.0, math.pi - 1e-9, 3.0])
def test_ekf_yaw_quaternion_round_trip(yaw):
    q = quaternion_from_yaw(yaw)
    assert math.hypot(*q) == pytest.approx(1.0)
    assert math.remainder(yaw_from_quaternion(*q) - yaw, 2 * math.pi) == pytest.approx(0, abs=1e-9)


def test_ekf_odometry_covariance_layout():
    n = 11
    rng = np.random.default_rng(0)
    A = rng.normal(size=(n, n))
    P = A @ A.T
    pc = np.array(pose_covariance(P)).reshape(6, 6)
    tc = np.array(twist_covariance(P)).reshape(6, 6)
    # pose (x, y, z, roll, pitch, yaw) <- filter (x, y, psi); twist (vx, vy, .., wz) <- (u, v, r)
    for a, i in ((0, 0), (1, 1), (5, 2)):
        for b, j in ((0, 0), (1, 1), (5, 2)):
            assert pc[a, b] == P[i, j]
            assert tc[a, b] == P[i + 3, j + 3]
    for k in (2, 3, 4):
        assert pc[k, k] == tc[k, k] == NOT_ESTIMATED_VAR
        assert np.count_nonzero(pc[k]) == 1
    cc = np.array(current_covariance(P, 9)).reshape(6, 6)
    assert cc[0, 1] == P[9, 10] and cc[1, 1] == P[10, 10]


def test_ekf_parameter_file_matches_the_config_defaults():
    data = yaml.safe_load(config_file("morvarid_ekf", "ekf.yaml").read_text())
    params = data["ekf"]["ros__parameters"]
    defaults = EkfConfig()
    names = {f.name for f in dataclasses.fields(EkfConfig)}
    assert set(params) == names
    for name in names:
        v = getattr(defaults, name)
        if isinstance(v, float):
            assert params[name] == pytest.approx(v), name
        else:
            assert params[name] == v, name
    EkfConfig(**params).validate()


def test_ekf_config_refuses_bad_values():
    with pytest.raises(ValueError):
        EkfConfig(gnss_bias_mode="sometimes").validate()
    with pytest.raises(ValueError):
        EkfConfig(rate=0.0).validate()
    with pytest.raises(ValueError):
        EkfConfig(disturbance_sigma=[0.1, 0.1]).validate()
    with pytest.raises(ValueError):
        EkfConfig(hull="titanic").validate()
