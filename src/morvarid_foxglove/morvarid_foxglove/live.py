"""The live graph as Foxglove messages (pure: no rclpy; the Foxglove SDK's message types).

``LiveGraph`` takes plain values from the node (fix, odometry, plan, progress) and gives
``foxglove.messages`` objects: a ``LocationFix`` per fix (map panel), the plan and the
track as ``GeoJson`` (lat/lon FeatureCollections, RFC 7946 order [lon, lat]), a
``SceneUpdate`` of the boat, the survey lines (the active one red) and the trail in the
``map`` frame (ENU, m; 3D panel), and ``Odometry``. Every message of simulated data
carries ``source: simulation`` (LocationFix metadata, GeoJSON properties, entity
metadata). The plan's lines are put in lat/lon by ``protocol.path_message`` (the shore
link's, so the console and Foxglove show the same path).
"""

from __future__ import annotations

import collections
import json
import math
from dataclasses import dataclass

from foxglove.messages import (
    ArrowPrimitive,
    Color,
    CubePrimitive,
    GeoJson,
    KeyValuePair,
    LinePrimitive,
    LocationFix,
    LocationFixPositionCovarianceType,
    Odometry,
    Point3,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)
from morvarid_common import contract, geodesy
from morvarid_common.angles import quaternion_from_yaw

from morvarid_control import protocol as P

# the Foxglove channels: the ROS topic's name where it is that topic converted
CHANNELS = {
    "fix": "/" + contract.GNSS_FIX,
    "odometry": "/" + contract.ODOMETRY,
    "plan": "/" + contract.MISSION_PLAN + "/geojson",
    "track": "/foxglove/track/geojson",
    "scene": "/foxglove/scene",
}
# NavSatFix's position_covariance_type 0..3, the same meanings in the same order
_C = LocationFixPositionCovarianceType
COVARIANCE_TYPES = (_C.Unknown, _C.Approximated, _C.DiagonalKnown, _C.Known)
HULL = (4.0, 2.4, 0.6)  # m: the box drawn for the catamaran (length, beam, height)
GREEN, RED, BLUE, ORANGE = (0.18, 0.49, 0.2), (0.84, 0.0, 0.0), (0.05, 0.28, 0.63), (1.0, 0.44, 0.0)


def stamp(t: float) -> Timestamp:
    sec = math.floor(t)
    return Timestamp(sec=int(sec), nsec=min(999_999_999, int(round((t - sec) * 1e9))))


def _color(rgb, a=1.0) -> Color:
    return Color(r=rgb[0], g=rgb[1], b=rgb[2], a=a)


def _pose(e: float, n: float, yaw: float = 0.0) -> Pose:
    x, y, z, w = quaternion_from_yaw(yaw)
    return Pose(position=Vector3(x=e, y=n, z=0.0), orientation=Quaternion(x=x, y=y, z=z, w=w))


@dataclass
class Track:
    """Fixes kept every ``spacing`` m (at most ``max_points``, oldest dropped), lat/lon."""

    spacing: float = 0.5
    max_points: int = 5000

    def __post_init__(self):
        self.points: collections.deque = collections.deque(maxlen=self.max_points)

    def add(self, lat: float, lon: float) -> bool:
        if self.points:
            la, lo = self.points[-1]
            e, n, _ = geodesy.geodetic_to_enu(lat, lon, 0.0, (la, lo, 0.0))
            if math.hypot(float(e), float(n)) < self.spacing:
                return False
        self.points.append((lat, lon))
        return True


class LiveGraph:
    def __init__(self, simulated: bool, track_spacing=0.5, max_track_points=5000):
        self.simulated = bool(simulated)
        self.source = "simulation" if simulated else "boat"
        self.track = Track(track_spacing, max_track_points)
        self.enu_trail: collections.deque = collections.deque(maxlen=max_track_points)
        self.plan_lines: list[tuple] = []  # ENU (start, end) of the survey lines
        self.path: dict | None = None  # protocol.path_message of the plan
        self.odom = None  # (t, e, n, yaw)
        self.line: int | None = None
        self.counters = collections.Counter()

    # ------------------------------------------------------------------ in
    def fix(self, t, lat, lon, alt, status: int, cov=None, cov_type=0) -> LocationFix | None:
        """A LocationFix for a NavSatFix's fields; None (counted) for no fix or NaN."""
        if status < 0 or not (math.isfinite(lat) and math.isfinite(lon)):
            self.counters["no_fix"] += 1
            return None
        self.counters["fixes"] += 1
        self.track.add(lat, lon)
        return LocationFix(
            timestamp=stamp(t),
            frame_id=contract.GNSS_FIX.split("/")[0],
            latitude=lat,
            longitude=lon,
            altitude=alt if math.isfinite(alt) else 0.0,
            position_covariance=list(cov) if cov is not None else None,
            position_covariance_type=COVARIANCE_TYPES[
                int(cov_type) if 0 <= int(cov_type) <= 3 else 0
            ],
            color=_color(ORANGE),
            metadata=[KeyValuePair(key="source", value=self.source)],
        )

    def odometry(self, t, e, n, yaw, vx=0.0, vy=0.0, wz=0.0) -> Odometry:
        self.odom = (t, e, n, yaw)
        last = self.enu_trail[-1] if self.enu_trail else None
        if last is None or math.hypot(e - last[0], n - last[1]) >= self.track.spacing:
            self.enu_trail.append((e, n))
        return Odometry(
            timestamp=stamp(t),
            frame_id=contract.MAP_FRAME,
            body_frame_id=contract.BASE_FRAME,
            pose=_pose(e, n, yaw),
            linear_velocity=Vector3(x=vx, y=vy, z=0.0),
            angular_velocity=Vector3(x=0.0, y=0.0, z=wz),
            metadata=[KeyValuePair(key="source", value=self.source)],
        )

    def plan(self, plan: dict) -> GeoJson | None:
        """The plan as GeoJSON; None (counted ``bad_plan``) when it cannot be read."""
        try:
            path = P.path_message(plan, self.counters["plans"] + 1)
            lines = [
                (tuple(ln["start"][:2]), tuple(ln["end"][:2])) for ln in plan.get("lines") or []
            ]
        except (KeyError, TypeError, ValueError, IndexError):
            self.counters["bad_plan"] += 1
            return None
        self.counters["plans"] += 1
        self.path, self.plan_lines = path, lines
        return self.plan_geojson()

    def progress(self, pr: dict) -> None:
        line = pr.get("line")
        self.line = line if isinstance(line, int) and not isinstance(line, bool) else None

    # ------------------------------------------------------------------ out
    def _props(self, **kw) -> dict:
        return {"source": self.source, "simulated": self.simulated, **kw}

    def plan_geojson(self) -> GeoJson | None:
        if self.path is None:
            return None
        feats = []
        pts = self.path["points"]
        if len(pts) > 1:
            feats.append(_line(pts, self._props(kind="path")))
        for ln in self.path["lines"]:
            props = self._props(
                kind="survey line", index=ln["index"], active=ln["index"] == self.line
            )
            feats.append(_line([ln["start"], ln["end"]], props))
        return GeoJson(geojson=json.dumps({"type": "FeatureCollection", "features": feats}))

    def track_geojson(self) -> GeoJson:
        pts = list(self.track.points)
        feats = [_line(pts, self._props(kind="track", points=len(pts)))] if len(pts) > 1 else []
        return GeoJson(geojson=json.dumps({"type": "FeatureCollection", "features": feats}))

    def scene(self, t: float) -> SceneUpdate:
        """The boat (box and heading arrow), the survey lines and the trail, frame map."""
        meta = [KeyValuePair(key="source", value=self.source)]
        ents = []
        if self.odom is not None:
            _, e, n, yaw = self.odom
            ents.append(SceneEntity(
                timestamp=stamp(t), frame_id=contract.MAP_FRAME, id="boat", metadata=meta,
                cubes=[CubePrimitive(pose=_pose(e, n, yaw), size=Vector3(x=HULL[0], y=HULL[1], z=HULL[2]),
                                     color=_color(ORANGE, 0.9))],
                arrows=[ArrowPrimitive(pose=_pose(e, n, yaw), shaft_length=4.0, shaft_diameter=0.3,
                                       head_length=1.2, head_diameter=0.8, color=_color(RED))],
            ))  # fmt: skip
        lines = [
            LinePrimitive(
                pose=_pose(0.0, 0.0),
                thickness=0.6 if i == self.line else 0.3,
                points=[Point3(x=float(a[0]), y=float(a[1])), Point3(x=float(b[0]), y=float(b[1]))],
                color=_color(RED if i == self.line else GREEN),
            )
            for i, (a, b) in enumerate(self.plan_lines, 1)
        ]
        if lines:
            ents.append(SceneEntity(timestamp=stamp(t), frame_id=contract.MAP_FRAME,
                                    id="survey_lines", metadata=meta, lines=lines))  # fmt: skip
        if len(self.enu_trail) > 1:
            trail = LinePrimitive(pose=_pose(0.0, 0.0), thickness=0.2, color=_color(BLUE),
                                  points=[Point3(x=e, y=n) for e, n in self.enu_trail])  # fmt: skip
            ents.append(SceneEntity(timestamp=stamp(t), frame_id=contract.MAP_FRAME,
                                    id="trail", metadata=meta, lines=[trail]))  # fmt: skip
        return SceneUpdate(entities=ents)


def _line(latlon, props: dict) -> dict:
    coords = [[round(float(p[1]), 8), round(float(p[0]), 8)] for p in latlon]  # [lon, lat]
    return {"type": "Feature", "geometry": {"type": "LineString", "coordinates": coords},
            "properties": props}  # fmt: skip
