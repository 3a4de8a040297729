"""Heading sentences -> ENU yaw and yaw rate (no rclpy).

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.compass``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common.angles import wrap_pi
from morvarid_common.config import param

from .core import LinkConfig, Preference
from .nmea import NoData, Sentence, opt_float, signed

SUPPORTED = ("HDT", "HDG", "HDM", "ROT")


def heading_to_yaw(true_heading_deg: float) -> float:
    """NMEA true heading (deg, clockwise from North) -> ENU yaw (rad, CCW from East)."""
    return wrap_pi(math.pi / 2.0 - math.radians(true_heading_deg))


def yaw_to_heading(yaw: float) -> float:
    """ENU yaw (rad) -> true heading in degrees [0, 360)."""
    return math.degrees(math.pi / 2.0 - yaw) % 360.0


@dataclass(frozen=True)
class CompassConfig(LinkConfig):
    """compass_node parameters."""

    port: str = param("/dev/ttyUSB1", "serial device, pty or pyserial URL (socket://...)")
    baud: int = param(4800, "serial baud rate (ignored by ptys and socket:// URLs)")
    frame_id: str = param("compass_link", "frame_id of compass/heading")
    stale_timeout: float = param(0.5, "s without good data before diagnostics WARN")
    lost_timeout: float = param(3.0, "s without a good sentence before diagnostics ERROR")
    heading_source: str = param("auto", "auto (HDT, else HDG, else HDM), HDT, HDG or HDM")
    declination_deg: float = param(
        0.0, "magnetic declination (deg, East positive) for HDM and HDG without variation"
    )
    deviation_deg: float = param(0.0, "compass deviation (deg, East positive) when HDG has none")
    heading_sigma_deg: float = param(1.0, "sigma of a true heading (HDT), deg")
    magnetic_sigma_deg: float = param(2.0, "sigma of a heading derived from HDG/HDM, deg")
    rot_sigma_deg_s: float = param(0.5, "sigma of the ROT yaw rate, deg/s")
    rot_max_age: float = param(0.5, "s: a ROT older than this is not carried in a heading")

    def validate(self) -> None:
        super().validate()
        if not self.port:
            raise ValueError("port must not be empty")
        if self.heading_source.upper() not in ("AUTO", "HDT", "HDG", "HDM"):
            raise ValueError("heading_source must be auto, HDT, HDG or HDM")
        for name in ("heading_sigma_deg", "magnetic_sigma_deg", "rot_sigma_deg_s"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} must be > 0")
        if not -180.0 <= self.declination_deg <= 180.0:
            raise ValueError("declination_deg must be in [-180, 180]")
        if self.rot_max_age < 0:
            raise ValueError("rot_max_age must be >= 0")


@dataclass(frozen=True, slots=True)
class Heading:
    """ENU yaw (rad) with variance; yaw rate (rad/s) when a recent ROT exists."""

    yaw: float
    yaw_variance: float
    yaw_rate: float | None
    yaw_rate_variance: float | None
    true_heading_deg: float
    source: str

    has_data = True


class CompassMapper:
    def __init__(self, cfg: CompassConfig):
        self.cfg = cfg
        self.pref = Preference(("HDT", "HDG", "HDM"), cfg.source_timeout, cfg.heading_source)
        self._rot: tuple[float, float] | None = None  # (rad/s, t)

    def reset(self) -> None:
        self._rot = None

    def handle(self, s: Sentence, t: float) -> list:
        kind = s.kind
        if kind == "ROT":
            rot = opt_float(s.get("rate_of_turn"))
            status = (s.get("status") or "").upper()
            if rot is None or status != "A":
                raise NoData(f"ROT {'status ' + status if rot is not None else 'empty'}")
            self._rot = (-math.radians(rot) / 60.0, t)
            return []
        heading = opt_float(s.get("heading"))
        if heading is None:
            raise NoData(f"{kind} without heading")
        if not 0.0 <= heading <= 360.0:
            raise ValueError(f"heading {heading} out of [0, 360]")
        cfg = self.cfg
        if kind == "HDT":
            true = heading
            sigma = cfg.heading_sigma_deg
        elif kind == "HDG":
            dev = signed(opt_float(s.get("deviation")), s.get("dev_dir"), "E", "W")
            var = signed(opt_float(s.get("variation")), s.get("var_dir"), "E", "W")
            dev = cfg.deviation_deg if dev is None else dev
            var = cfg.declination_deg if var is None else var
            true = heading + dev + var
            sigma = cfg.magnetic_sigma_deg
        else:  # HDM
            true = heading + cfg.declination_deg
            sigma = cfg.magnetic_sigma_deg
        if not self.pref.use(kind, t):
            return []
        rate = rate_var = None
        if self._rot is not None and 0.0 <= t - self._rot[1] <= cfg.rot_max_age:
            rate = self._rot[0]
            rate_var = math.radians(cfg.rot_sigma_deg_s) ** 2
        return [
            Heading(
                heading_to_yaw(true),
                math.radians(sigma) ** 2,
                rate,
                rate_var,
                true % 360.0,
                kind,
            )
        ]
