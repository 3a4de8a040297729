"""Survey missions: four corners, line and point spacing, speed, line direction, turns.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.mission``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import yaml

FRAMES = ("geodetic", "enu")
TURN_STYLES = ("auto", "arc", "bulb")
MAX_SPEED = 2.6  # m/s: the boat's top speed is about 5 knots


class MissionError(ValueError):
    """A mission the planner refuses; ``str(exc)`` is the reason given to the user."""


@dataclass(frozen=True)
class MissionLimits:
    """What the planner accepts (planner parameters)."""

    max_lines: int = 200
    max_points: int = 200_000
    max_extent: float = 20_000.0  # m: farthest corner from the datum (radio range 10 km)
    min_edge: float = 0.5  # m: shorter edges make a degenerate quadrilateral
    turning_diameter: float = 10.0  # m: below this spacing the planner uses bulb turns

    def validate(self) -> None:
        if self.max_lines < 1:
            raise ValueError(f"max_lines must be >= 1, got {self.max_lines}")
        if self.max_points < 2:
            raise ValueError(f"max_points must be >= 2, got {self.max_points}")
        for name in ("max_extent", "min_edge", "turning_diameter"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")


@dataclass(frozen=True)
class Mission:
    """A survey area and how to cover it (SI units; angles in degrees only at this edge).

    ``corners``: four (lat, lon) degrees when ``frame == "geodetic"``, four (east, north)
    metres in the map frame when ``frame == "enu"``, in order around the area.
    ``line_azimuth``: None for lines along the longest edge, else the line direction in
    degrees clockwise from true North (the first line runs along it, the next back).
    """

    corners: tuple[tuple[float, float], ...]
    line_spacing: float
    point_spacing: float = 1.0
    speed: float = 1.1
    frame: str = "geodetic"
    line_azimuth: float | None = None
    turn_style: str = "auto"
    lead_in: float = 10.0
    lead_out: float = 5.0
    cross_lines: int = 0
    name: str = "mission"
    extra: dict = field(default_factory=dict, compare=False)

    def validate(self) -> None:
        """Checks that need no geometry (the planner adds the geometric ones)."""
        if self.frame not in FRAMES:
            raise MissionError(f"frame must be one of {FRAMES}, got {self.frame!r}")
        if len(self.corners) != 4:
            raise MissionError(f"a mission needs exactly 4 corners, got {len(self.corners)}")
        for k, c in enumerate(self.corners):
            if len(c) != 2 or not all(math.isfinite(v) for v in c):
                raise MissionError(f"corner {k} must be two finite numbers, got {list(c)}")
            if self.frame == "geodetic":
                lat, lon = c
                if not -90.0 <= lat <= 90.0:
                    raise MissionError(
                        f"coordinates out of range: corner {k} latitude {lat} not in [-90, 90]"
                    )
                if not -180.0 <= lon <= 180.0:
                    raise MissionError(
                        f"coordinates out of range: corner {k} longitude {lon} not in [-180, 180]"
                    )
        if not (math.isfinite(self.line_spacing) and self.line_spacing > 0):
            raise MissionError(f"line_spacing must be > 0 m, got {self.line_spacing}")
        if not (math.isfinite(self.point_spacing) and self.point_spacing > 0):
            raise MissionError(f"point_spacing must be > 0 m, got {self.point_spacing}")
        if not (math.isfinite(self.speed) and 0 < self.speed <= MAX_SPEED):
            raise MissionError(f"speed must be in (0, {MAX_SPEED}] m/s, got {self.speed}")
        for name in ("lead_in", "lead_out"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise MissionError(f"{name} must be >= 0 m, got {v}")
        if not (isinstance(self.cross_lines, int) and 0 <= self.cross_lines <= 50):
            raise MissionError(f"cross_lines must be an integer 0..50, got {self.cross_lines!r}")
        if self.turn_style not in TURN_STYLES:
            raise MissionError(f"turn_style must be one of {TURN_STYLES}, got {self.turn_style!r}")
        if self.line_azimuth is not None and not math.isfinite(self.line_azimuth):
            raise MissionError(f"line_direction azimuth must be finite, got {self.line_azimuth}")


_KEYS = {
    "name",
    "frame",
    "corners",
    "line_spacing",
    "point_spacing",
    "speed",
    "line_direction",
    "line_azimuth",
    "turn_style",
    "lead_in",
    "lead_out",
    "cross_lines",
}


def _count(d: dict, key: str) -> int:
    v = d.get(key, 0)
    if isinstance(v, bool) or not isinstance(v, int | float) or v != int(v):
        raise MissionError(f"{key} must be a whole number, got {v!r}")
    return int(v)


def _number(d: dict, key: str, default: Any = None) -> float:
    v = d.get(key, default)
    if v is None:
        raise MissionError(f"mission is missing {key!r}")
    if isinstance(v, bool) or not isinstance(v, int | float):
        raise MissionError(f"{key} must be a number, got {v!r}")
    return float(v)


def mission_from_dict(d: Any) -> Mission:
    """Build and check a ``Mission`` from a parsed mapping (the file format above)."""
    if isinstance(d, dict) and "mission" in d and isinstance(d["mission"], dict):
        d = d["mission"]
    if not isinstance(d, dict):
        raise MissionError(f"a mission must be a mapping, got {type(d).__name__}")
    corners = d.get("corners")
    if not isinstance(corners, list | tuple):
        raise MissionError("mission is missing 'corners' (a list of 4 [a, b] pairs)")
    parsed = []
    for k, c in enumerate(corners):
        if isinstance(c, dict):  # {lat:, lon:} or {east:, north:}
            keys = ("lat", "lon") if "lat" in c else ("east", "north")
            c = [c.get(keys[0]), c.get(keys[1])]
        if not isinstance(c, list | tuple) or len(c) != 2:
            raise MissionError(f"corner {k} must be a pair [a, b], got {c!r}")
        try:
            parsed.append((float(c[0]), float(c[1])))
        except (TypeError, ValueError) as exc:
            raise MissionError(f"corner {k} must be two numbers, got {c!r}") from exc
    direction = d.get("line_direction", d.get("line_azimuth", "longest_edge"))
    if direction is None or (isinstance(direction, str) and direction == "longest_edge"):
        azimuth = None
    elif isinstance(direction, int | float) and not isinstance(direction, bool):
        azimuth = float(direction)
    else:
        raise MissionError(
            f"line_direction must be 'longest_edge' or an azimuth in degrees, got {direction!r}"
        )
    frame = d.get("frame", "geodetic")
    turn_style = d.get("turn_style", "auto")
    name = d.get("name", "mission")
    for key, v in (("frame", frame), ("turn_style", turn_style), ("name", name)):
        if not isinstance(v, str):
            raise MissionError(f"{key} must be a string, got {v!r}")
    m = Mission(
        corners=tuple(parsed),
        line_spacing=_number(d, "line_spacing"),
        point_spacing=_number(d, "point_spacing", 1.0),
        speed=_number(d, "speed", 1.1),
        frame=frame,
        line_azimuth=azimuth,
        turn_style=turn_style,
        lead_in=_number(d, "lead_in", 10.0),
        lead_out=_number(d, "lead_out", 5.0),
        cross_lines=_count(d, "cross_lines"),
        name=name,
        extra={k: v for k, v in d.items() if k not in _KEYS},
    )
    m.validate()
    return m


def parse_mission(text: str) -> Mission:
    """Parse a mission from YAML or JSON text (``MissionError`` on any problem)."""
    try:
        d = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise MissionError(f"mission is not valid YAML/JSON: {exc}") from exc
    return mission_from_dict(d)


def load_mission(path: str | Path) -> Mission:
    """Read and parse a mission file."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise MissionError(f"cannot read mission file {p}: {exc}") from exc
    return parse_mission(text)


def mission_to_dict(m: Mission) -> dict:
    """The file format of a mission (round-trips through ``mission_from_dict``)."""
    return {
        "mission": {
            "name": m.name,
            "frame": m.frame,
            "corners": [list(c) for c in m.corners],
            "line_spacing": m.line_spacing,
            "point_spacing": m.point_spacing,
            "speed": m.speed,
            "line_direction": "longest_edge" if m.line_azimuth is None else m.line_azimuth,
            "turn_style": m.turn_style,
            "lead_in": m.lead_in,
            "lead_out": m.lead_out,
            "cross_lines": m.cross_lines,
        }
    }


# ---------------------------------------------------------------------- geodesy
def geodetic_to_enu(lat, lon, datum, alt=None) -> np.ndarray:
    """(lat, lon) degrees -> (east, north) m in the map frame about ``datum``.

    ``datum`` = (lat0, lon0, alt0). Points are taken at the datum's altitude (the sea
    surface). pymap3d does the WGS-84 geodetic -> ECEF -> ENU rotation.
    """
    from morvarid_common import geodesy

    h = datum[2] if alt is None else alt
    e, n, _ = geodesy.geodetic_to_enu(np.asarray(lat, float), np.asarray(lon, float), h, datum)
    return np.stack([np.asarray(e, float), np.asarray(n, float)], axis=-1)


def enu_to_geodetic(east, north, datum) -> np.ndarray:
    """(east, north) m about ``datum`` -> (lat, lon) degrees on the datum's surface."""
    from morvarid_common import geodesy

    lat, lon, _ = geodesy.enu_to_geodetic(
        np.asarray(east, float), np.asarray(north, float), 0.0, datum
    )
    return np.stack([np.asarray(lat, float), np.asarray(lon, float)], axis=-1)


def corners_enu(m: Mission, datum) -> np.ndarray:
    """The mission's corners as a (4, 2) array of (east, north) metres."""
    c = np.asarray(m.corners, float)
    if m.frame == "enu":
        return c.copy()
    return geodetic_to_enu(c[:, 0], c[:, 1], datum)


# ---------------------------------------------------------------------- geometry
def _cross(a, b) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _segments_cross(p1, p2, q1, q2) -> bool:
    """True when segments p1p2 and q1q2 properly intersect (touching counts)."""

    def orient(a, b, c):
        return _cross(b - a, c - a)

    d1, d2 = orient(q1, q2, p1), orient(q1, q2, p2)
    d3, d4 = orient(p1, p2, q1), orient(p1, p2, q2)
    return (d1 * d2 <= 0) and (d3 * d4 <= 0)


def check_geometry(c: np.ndarray, limits: MissionLimits) -> float:
    """Refuse degenerate, self-intersecting, non-convex or far-away quadrilaterals.

    ``c``: (4, 2) ENU corners in order. Returns the orientation sign (+1 counter-
    clockwise, -1 clockwise). Raises ``MissionError`` with the reason.
    """
    if c.shape != (4, 2) or not np.all(np.isfinite(c)):
        raise MissionError("corners must be 4 finite (east, north) pairs")
    dist = np.hypot(c[:, 0], c[:, 1])
    k = int(np.argmax(dist))
    if dist[k] > limits.max_extent:
        raise MissionError(
            f"coordinates out of range: corner {k} is {dist[k]:.0f} m from the datum "
            f"(limit {limits.max_extent:.0f} m)"
        )
    edges = np.roll(c, -1, axis=0) - c
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    k = int(np.argmin(lengths))
    if lengths[k] < limits.min_edge:
        raise MissionError(
            f"degenerate quadrilateral: edge {k}-{(k + 1) % 4} is {lengths[k]:.3f} m long "
            f"(minimum {limits.min_edge} m)"
        )
    scale = float(lengths.max())
    # three corners on a line (a zero turn at a corner) also make it degenerate
    turns = [_cross(edges[i - 1], edges[i]) / (lengths[i - 1] * lengths[i]) for i in range(4)]
    for i, s in enumerate(turns):
        if abs(s) < 1e-3:
            raise MissionError(
                f"degenerate quadrilateral: corners {(i - 1) % 4}, {i} and {(i + 1) % 4} "
                "are on one line"
            )
    for a, b in ((0, 2), (1, 3)):
        if _segments_cross(c[a], c[(a + 1) % 4], c[b], c[(b + 1) % 4]):
            raise MissionError(
                f"self-intersecting quadrilateral: edge {a}-{(a + 1) % 4} crosses "
                f"edge {b}-{(b + 1) % 4} (give the corners in order around the area)"
            )
    area2 = sum(_cross(c[i], c[(i + 1) % 4]) for i in range(4))
    if abs(area2) < 1e-6 * scale * scale:
        raise MissionError("degenerate quadrilateral: its area is zero")
    sign = 1.0 if area2 > 0 else -1.0
    for i, s in enumerate(turns):
        if s * sign <= 0:
            raise MissionError(
                f"non-convex quadrilateral: the interior angle at corner {i} exceeds 180 deg"
            )
    return sign


def with_corners_enu(m: Mission, c: np.ndarray) -> Mission:
    """The same mission with ENU corners (after a geodetic conversion)."""
    return replace(m, frame="enu", corners=tuple((float(a), float(b)) for a, b in c))
