"""Obstacles: the world's (simulated truth, from a file) and the tracked ones (pure).

``Circle`` (a buoy, a moored or moving vessel: centre, radius, constant velocity) and
``Polygon`` (a pier, a breakwater) in ``map`` (ENU, m); ``load_obstacles(path)`` reads
the YAML file the simulator and the closed loop share. ``Track`` is what
``obstacle_node`` publishes on ``contract.OBSTACLES`` as a PointCloud2 whose float32
fields are ``TRACK_FIELDS`` (``pack_tracks`` / ``unpack_tracks``). File format and
reasoning: docs/design/obstacles.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np


@dataclass(frozen=True)
class Circle:
    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0
    name: str = ""
    kind: str = "buoy"  # buoy | vessel | other

    def at(self, t: float) -> Circle:
        """The circle moved along its constant velocity to time ``t`` (s from start)."""
        if self.vx == 0.0 and self.vy == 0.0:
            return self
        return Circle(
            self.x + self.vx * t,
            self.y + self.vy * t,
            self.radius,
            self.vx,
            self.vy,
            self.name,
            self.kind,
        )

    def distance(self, px: float, py: float) -> float:
        """Distance from a point to the circle's edge (negative inside)."""
        return math.hypot(px - self.x, py - self.y) - self.radius


@dataclass(frozen=True)
class Polygon:
    points: tuple[tuple[float, float], ...]
    name: str = ""
    kind: str = "pier"

    def at(self, t: float) -> Polygon:
        return self

    def distance(self, px: float, py: float) -> float:
        """Distance from a point to the polygon's boundary (negative inside)."""
        pts = np.asarray(self.points, dtype=float)
        a, b = pts, np.roll(pts, -1, axis=0)
        ab = b - a
        p = np.array([px, py])
        s = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0, 1)
        d = float(np.min(np.hypot(*(a + s[:, None] * ab - p).T)))
        # even-odd rule for inside
        inside = False
        for (x1, y1), (x2, y2) in zip(a, b, strict=True):
            if (y1 > py) != (y2 > py) and px < x1 + (py - y1) * (x2 - x1) / (y2 - y1):
                inside = not inside
        return -d if inside else d


Obstacle = Circle | Polygon


def parse_obstacles(doc: dict) -> list[Obstacle]:
    """Obstacles from the file's mapping: ``{obstacles: [{circle: ...} | {polygon: ...}]}``.

    A circle is ``{circle: [x, y, radius], velocity: [vx, vy], name, kind}``; a polygon is
    ``{polygon: [[x, y], ...], name, kind}`` (at least three points). Raises
    ``ValueError`` naming the entry on anything else.
    """
    out: list[Obstacle] = []
    for i, entry in enumerate((doc or {}).get("obstacles") or []):
        name = str(entry.get("name", f"obstacle {i + 1}"))
        if "circle" in entry:
            x, y, r = (float(v) for v in entry["circle"])
            if not r > 0:
                raise ValueError(f"{name}: circle radius must be > 0")
            vx, vy = (float(v) for v in entry.get("velocity", (0.0, 0.0)))
            kind = str(entry.get("kind", "vessel" if (vx or vy) else "buoy"))
            out.append(Circle(x, y, r, vx, vy, name, kind))
        elif "polygon" in entry:
            pts = tuple((float(p[0]), float(p[1])) for p in entry["polygon"])
            if len(pts) < 3:
                raise ValueError(f"{name}: a polygon needs at least three points")
            out.append(Polygon(pts, name, str(entry.get("kind", "pier"))))
        else:
            raise ValueError(f"{name}: expected 'circle' or 'polygon', got {sorted(entry)}")
    return out


def load_obstacles(path: str | Path) -> list[Obstacle]:
    """Read an obstacle file (YAML, see ``parse_obstacles``)."""
    import yaml

    return parse_obstacles(yaml.safe_load(Path(path).read_text()))


def min_distance(obstacles: list[Obstacle], px: float, py: float, t: float = 0.0) -> float:
    """Smallest edge distance from a point to any obstacle at time ``t`` (inf if none)."""
    return min((o.at(t).distance(px, py) for o in obstacles), default=math.inf)


# ------------------------------------------------------------------ tracked obstacles
TRACK_FIELDS = ("x", "y", "z", "radius", "vx", "vy", "age", "id")


@dataclass(frozen=True)
class Track:
    """One tracked obstacle in ``map``: centre, extent radius, velocity, age (s), id."""

    x: float
    y: float
    radius: float
    vx: float = 0.0
    vy: float = 0.0
    age: float = 0.0
    id: int = 0
    extra: dict = field(default_factory=dict, compare=False)


def pack_tracks(tracks: list[Track]) -> bytes:
    """PointCloud2 ``data`` (little-endian float32, ``TRACK_FIELDS``, one point each)."""
    a = np.array(
        [(t.x, t.y, 0.0, t.radius, t.vx, t.vy, t.age, float(t.id)) for t in tracks],
        dtype="<f4",
    ).reshape(-1, len(TRACK_FIELDS))
    return a.tobytes()


def unpack_tracks(data: bytes) -> list[Track]:
    """Inverse of ``pack_tracks``."""
    a = np.frombuffer(bytes(data), dtype="<f4").reshape(-1, len(TRACK_FIELDS))
    return [
        Track(
            float(r[0]),
            float(r[1]),
            float(r[3]),
            float(r[4]),
            float(r[5]),
            float(r[6]),
            int(round(float(r[7]))),
        )
        for r in a
    ]
