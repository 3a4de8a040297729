"""Echo sounder sentences -> depth and water temperature (no rclpy).

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.sonar``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from morvarid_common.config import param

from .core import LinkConfig, Preference
from .nmea import NoData, Sentence, opt_float

SUPPORTED = ("DBT", "DPT", "MTW")
FOOT = 0.3048
FATHOM = 1.8288


@dataclass(frozen=True)
class SonarConfig(LinkConfig):
    """sonar_node parameters (one node, named inputs)."""

    names: list[str] = param(["port", "center", "stbd"], "sounder names: topics sonar/<name>/depth")
    ports: list[str] = param(
        ["/dev/ttyUSB3", "/dev/ttyUSB4", "/dev/ttyUSB5"],
        "serial device, pty or pyserial URL of each sounder (same order as names)",
    )
    offsets: list[float] = param(
        [0.0, 0.0, 0.0],
        "m added to the depth below each transducer (DPT convention: + = transducer draft "
        "-> depth below the surface), same order as names",
    )
    frame_ids: list[str] = param(
        ["sonar_port_link", "sonar_center_link", "sonar_stbd_link"],
        "frame_id of each sounder (same order as names)",
    )
    stale_timeout: float = param(2.0, "s without good data before diagnostics WARN")
    lost_timeout: float = param(10.0, "s without a good sentence before diagnostics ERROR")
    depth_source: str = param("auto", "auto (DPT, else DBT), DPT or DBT")
    use_dpt_offset: bool = param(False, "use a DPT's own offset field instead of offsets[i]")
    min_range: float = param(0.3, "m: sensor_msgs/Range min_range")
    max_range: float = param(200.0, "m: sensor_msgs/Range max_range")
    field_of_view: float = param(0.14, "rad: full beam angle of the transducers")
    temperature_sigma: float = param(0.2, "deg C: sigma of the MTW water temperature")

    def validate(self) -> None:
        super().validate()
        if not all(self.ports):
            raise ValueError("ports must not contain empty strings")
        if not self.names:
            raise ValueError("names must not be empty")
        if len(set(self.names)) != len(self.names):
            raise ValueError("names must be unique")
        for n in self.names:
            if not n or not n.replace("_", "").isalnum() or n[0].isdigit():
                raise ValueError(f"sounder name {n!r} is not a valid topic name part")
        if len(self.ports) != len(self.names):
            raise ValueError(f"{len(self.ports)} ports for {len(self.names)} names")
        if self.offsets and len(self.offsets) != len(self.names):
            raise ValueError(f"{len(self.offsets)} offsets for {len(self.names)} names")
        if self.frame_ids and len(self.frame_ids) != len(self.names):
            raise ValueError(f"{len(self.frame_ids)} frame_ids for {len(self.names)} names")
        if not all(math.isfinite(o) for o in self.offsets):
            raise ValueError("offsets must be finite")
        if self.depth_source.upper() not in ("AUTO", "DPT", "DBT"):
            raise ValueError("depth_source must be auto, DPT or DBT")
        if not 0 <= self.min_range < self.max_range:
            raise ValueError("need 0 <= min_range < max_range")
        if not self.field_of_view > 0 or not self.temperature_sigma > 0:
            raise ValueError("field_of_view and temperature_sigma must be > 0")

    def offset(self, i: int) -> float:
        return float(self.offsets[i]) if self.offsets else 0.0

    def frame_id(self, i: int) -> str:
        return self.frame_ids[i] if self.frame_ids else f"sonar_{self.names[i]}_link"


@dataclass(frozen=True, slots=True)
class Depth:
    name: str
    depth: float  # m, below transducer + offset
    below_transducer: float  # m
    offset: float  # m, applied
    source: str

    has_data = True


@dataclass(frozen=True, slots=True)
class WaterTemperature:
    name: str
    celsius: float
    variance: float

    has_data = True


class SonarMapper:
    """One sounder's mapper (``name``, configured ``offset``)."""

    def __init__(self, cfg: SonarConfig, name: str, offset: float):
        self.cfg = cfg
        self.name = name
        self.offset = float(offset)
        self.pref = Preference(("DPT", "DBT"), cfg.source_timeout, cfg.depth_source)

    def handle(self, s: Sentence, t: float) -> list:
        kind = s.kind
        if kind == "MTW":
            temp = opt_float(s.get("temperature"))
            if temp is None:
                raise NoData("MTW without temperature")
            unit = (s.get("units") or "C").upper()
            if unit == "F":
                temp = (temp - 32.0) * 5.0 / 9.0
            elif unit != "C":
                raise ValueError(f"MTW unit {unit!r}")
            if not -5.0 <= temp <= 60.0:
                raise ValueError(f"water temperature {temp:.1f} C out of range")
            return [WaterTemperature(self.name, temp, self.cfg.temperature_sigma**2)]
        offset = self.offset
        if kind == "DPT":
            depth = opt_float(s.get("depth"))
            dpt_offset = opt_float(s.get("offset"))
            if self.cfg.use_dpt_offset and dpt_offset is not None:
                offset = dpt_offset
        else:  # DBT
            depth = opt_float(s.get("depth_meters"))
            if depth is None:
                feet = opt_float(s.get("depth_feet"))
                fathoms = opt_float(s.get("depth_fathoms"))
                if feet is not None:
                    depth = feet * FOOT
                elif fathoms is not None:
                    depth = fathoms * FATHOM
        if depth is None:
            raise NoData(f"{kind} without depth (no bottom)")
        if depth < 0:
            raise ValueError(f"negative depth {depth}")
        if not self.pref.use(kind, t):
            return []
        return [Depth(self.name, depth + offset, depth, offset, kind)]
