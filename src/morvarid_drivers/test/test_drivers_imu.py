"""IMU mapping (imu.py): $VNYMR and $PASHR to REP-103/145 (FLU body in ENU)."""

from __future__ import annotations

import math

import morvarid_drivers.imu as imu
import numpy as np
import pytest
from morvarid_drivers.core import DriverCore
from morvarid_drivers.framing import with_checksum
from morvarid_drivers.nmea import Reject

CFG = imu.ImuConfig()
T_ENU_NED = np.array([[0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]])
T_FRD_FLU = np.diag([1.0, -1.0, -1.0])


def rot_zyx(yaw, pitch, roll):
    cy, sy = math.cos(yaw), math.sin(yaw)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cr, sr = math.cos(roll), math.sin(roll)
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    return rz @ ry @ rx


def quat_matrix(q):
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def vnymr(yaw, pitch, roll, mag=(0.27, 0.0, 0.385), acc=(0.1, 0.2, -9.8), gyro=(0.01, -0.02, 0.03)):
    vals = [f"{yaw:+08.3f}", f"{pitch:+08.3f}", f"{roll:+08.3f}"]
    vals += [f"{m:+07.4f}" for m in mag] + [f"{a:+07.3f}" for a in acc]
    vals += [f"{g:+08.5f}" for g in gyro]
    return with_checksum("VNYMR," + ",".join(vals))


def decode(lines, cfg=CFG):
    core = DriverCore(imu.ImuMapper(cfg), imu.SUPPORTED, cfg)
    return core, core.feed(("\r\n".join(lines) + "\r\n").encode(), 0.0)[1]


@pytest.mark.parametrize(
    "yaw,pitch,roll",
    [(0.0, 0.0, 0.0), (10.0, -1.5, 2.0), (135.0, 20.0, -30.0), (-100.0, 5.0, 170.0)],
)
def test_orientation_is_the_ned_frd_attitude_seen_in_enu_flu(yaw, pitch, roll):
    _, (s,) = decode([vnymr(yaw, pitch, roll)])
    r_ned_frd = rot_zyx(math.radians(yaw), math.radians(pitch), math.radians(roll))
    r_enu_flu = T_ENU_NED @ r_ned_frd @ T_FRD_FLU
    assert np.allclose(quat_matrix(s.orientation), r_enu_flu, atol=1e-4)
    assert math.isclose(sum(c * c for c in s.orientation), 1.0, rel_tol=1e-12)


def test_vectors_to_flu_and_level_imu_reads_plus_g():
    _, (s,) = decode([vnymr(0.0, 0.0, 0.0, acc=(0.1, 0.2, -9.81), gyro=(0.01, -0.02, 0.03))])
    assert s.linear_acceleration == pytest.approx((0.1, -0.2, 9.81))
    assert s.angular_velocity == pytest.approx((0.01, 0.02, -0.03))
    assert s.magnetic_field == pytest.approx((0.27e-4, 0.0, -0.385e-4))
    assert s.angular_velocity_covariance[0] == pytest.approx(CFG.gyro_sigma**2)


def test_empty_groups_are_unmeasured():
    text = with_checksum("VNYMR,+010.000,-001.500,+002.000,,,,,,,+0.01000,-0.02000,+0.03000")
    _, (s,) = decode([text])
    assert s.orientation is not None and s.angular_velocity is not None
    assert s.linear_acceleration is None and s.magnetic_field is None


def test_wrong_field_count_and_range_are_unparsable():
    core, outs = decode(
        [with_checksum("VNYMR,+010.000,-001.500"), vnymr(10.0, 95.0, 0.0), vnymr(10, 0, 0)[:-3]]
    )
    assert outs == []
    assert core.stats.rejected[Reject.UNPARSABLE] == 2
    assert core.stats.rejected[Reject.NO_CHECKSUM] == 1


def test_yaw_offset():
    cfg = imu.ImuConfig(yaw_offset_deg=5.0)
    _, (s,) = decode([vnymr(85.0, 0.0, 0.0)], cfg)
    assert s.rpy[2] == pytest.approx(0.0, abs=1e-9)  # 85 + 5 = East


def test_pashr():
    text = with_checksum("PASHR,120000.00,90.00,T,-1.50,+2.00,0.05,0.030,0.030,0.100,1,1")
    _, (s,) = decode([text])
    assert s.source == "PASHR"
    assert s.rpy == pytest.approx((math.radians(-1.5), -math.radians(2.0), 0.0), abs=1e-9)
    assert s.orientation_covariance[0] == pytest.approx(math.radians(0.03) ** 2)
    assert s.orientation_covariance[8] == pytest.approx(math.radians(0.1) ** 2)
    assert s.angular_velocity is None and s.linear_acceleration is None
