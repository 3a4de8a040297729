"""IMU sentences -> orientation, angular velocity and specific force in REP-103/145 frames.

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.imu``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common.config import param

from .compass import wrap_pi
from .core import LinkConfig
from .nmea import NoData, Sentence, opt_float, time_of_day

SUPPORTED = ("VNYMR", "PASHR")
GAUSS = 1.0e-4  # tesla


@dataclass(frozen=True)
class ImuConfig(LinkConfig):
    """imu_node parameters."""

    port: str = param("/dev/ttyUSB2", "serial device, pty or pyserial URL (socket://...)")
    baud: int = param(115200, "serial baud rate (ignored by ptys and socket:// URLs)")
    frame_id: str = param("imu_link", "frame_id of imu/data")
    max_line_length: int = param(
        128, "longest accepted sentence in characters ($VNYMR lines are about 110)"
    )
    stale_timeout: float = param(0.2, "s without good data before diagnostics WARN")
    lost_timeout: float = param(2.0, "s without a good sentence before diagnostics ERROR")
    yaw_offset_deg: float = param(
        0.0, "added to the device's yaw/heading (deg): declination if it reports magnetic"
    )
    roll_pitch_sigma_deg: float = param(0.5, "sigma of roll and pitch, deg")
    yaw_sigma_deg: float = param(2.0, "sigma of yaw, deg")
    gyro_sigma: float = param(0.002, "sigma of each angular rate, rad/s")
    accel_sigma: float = param(0.05, "sigma of each acceleration, m/s^2")

    def validate(self) -> None:
        super().validate()
        if not self.port:
            raise ValueError("port must not be empty")
        for name in ("roll_pitch_sigma_deg", "yaw_sigma_deg", "gyro_sigma", "accel_sigma"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")


def quaternion_from_euler(roll: float, pitch: float, yaw: float) -> tuple:
    """Tait-Bryan ZYX (yaw, then pitch, then roll) -> quaternion (x, y, z, w)."""
    cr, sr = math.cos(roll / 2), math.sin(roll / 2)
    cp, sp = math.cos(pitch / 2), math.sin(pitch / 2)
    cy, sy = math.cos(yaw / 2), math.sin(yaw / 2)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def frd_ned_to_flu_enu(roll_deg: float, pitch_deg: float, yaw_deg: float) -> tuple:
    """NED/FRD Euler angles (deg) -> ENU/FLU (roll, pitch, yaw) in rad (module doc)."""
    return (
        math.radians(roll_deg),
        -math.radians(pitch_deg),
        wrap_pi(math.pi / 2 - math.radians(yaw_deg)),
    )


def frd_to_flu(v: tuple) -> tuple:
    return (v[0], -v[1], -v[2])


def _diag(a: float, b: float, c: float) -> tuple:
    return (a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c)


@dataclass(frozen=True, slots=True)
class ImuSample:
    """One IMU measurement in REP-145 frames; None = not measured (covariance[0] = -1)."""

    orientation: tuple | None  # (x, y, z, w), FLU in ENU
    orientation_covariance: tuple | None
    angular_velocity: tuple | None  # rad/s FLU
    angular_velocity_covariance: tuple | None
    linear_acceleration: tuple | None  # m/s^2 FLU, specific force
    linear_acceleration_covariance: tuple | None
    magnetic_field: tuple | None  # tesla FLU
    rpy: tuple | None  # (roll, pitch, yaw) rad, ENU/FLU
    source: str

    has_data = True


def _vector(s: Sentence, first: int) -> tuple | None:
    vals = [opt_float(s.at(i)) for i in range(first, first + 3)]
    if any(v is None for v in vals):
        return None
    return tuple(vals)


def _check_angles(roll: float, pitch: float, yaw: float) -> None:
    if not (-180.0 <= roll <= 180.0 and -90.0 <= pitch <= 90.0 and -360.0 <= yaw <= 360.0):
        raise ValueError(f"attitude out of range roll {roll} pitch {pitch} yaw {yaw}")


class ImuMapper:
    def __init__(self, cfg: ImuConfig):
        self.cfg = cfg
        rp = math.radians(cfg.roll_pitch_sigma_deg) ** 2
        self._orientation_cov = _diag(rp, rp, math.radians(cfg.yaw_sigma_deg) ** 2)
        g = cfg.gyro_sigma**2
        self._gyro_cov = _diag(g, g, g)
        a = cfg.accel_sigma**2
        self._accel_cov = _diag(a, a, a)

    def handle(self, s: Sentence, t: float) -> list:
        if s.kind == "VNYMR":
            return [self._vnymr(s)]
        return [self._pashr(s)]

    def _orientation(self, roll, pitch, yaw):
        _check_angles(roll, pitch, yaw)
        rpy = frd_ned_to_flu_enu(roll, pitch, yaw + self.cfg.yaw_offset_deg)
        return quaternion_from_euler(*rpy), rpy

    def _vnymr(self, s: Sentence) -> ImuSample:
        if len(s.fields) != 12:
            raise ValueError(f"VNYMR has {len(s.fields)} fields, not 12")
        ypr = _vector(s, 0)
        mag, acc, gyro = _vector(s, 3), _vector(s, 6), _vector(s, 9)
        if ypr is None and mag is None and acc is None and gyro is None:
            raise NoData("VNYMR with empty fields")
        q = rpy = None
        if ypr is not None:
            q, rpy = self._orientation(ypr[2], ypr[1], ypr[0])
        return ImuSample(
            q,
            self._orientation_cov if q is not None else None,
            frd_to_flu(gyro) if gyro is not None else None,
            self._gyro_cov if gyro is not None else None,
            frd_to_flu(acc) if acc is not None else None,
            self._accel_cov if acc is not None else None,
            tuple(GAUSS * c for c in frd_to_flu(mag)) if mag is not None else None,
            rpy,
            "VNYMR",
        )

    def _pashr(self, s: Sentence) -> ImuSample:
        if len(s.fields) < 5:
            raise ValueError(f"PASHR has {len(s.fields)} fields, at least 5 needed")
        time_of_day(s.at(0))  # validated, not used (the stamp is the receive time)
        heading, roll, pitch = opt_float(s.at(1)), opt_float(s.at(3)), opt_float(s.at(4))
        if heading is None or roll is None or pitch is None:
            raise NoData("PASHR without attitude")
        if (s.at(2) or "T").upper() != "T":
            raise ValueError(f"PASHR heading flag {s.at(2)!r}")
        acc = [opt_float(s.at(i)) for i in (6, 7, 8)]
        q, rpy = self._orientation(roll, pitch, heading)
        cov = self._orientation_cov
        if all(a is not None and a > 0 for a in acc):
            cov = _diag(*(math.radians(a) ** 2 for a in acc))
        return ImuSample(q, cov, None, None, None, None, None, rpy, "PASHR")
