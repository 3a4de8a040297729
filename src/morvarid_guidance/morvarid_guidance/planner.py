"""Lawnmower (boustrophedon) survey planner: four corners -> lines, turns, path points.

``plan_survey(mission, datum, limits, boat)`` turns a ``mission.Mission`` into a
``Plan``: the survey lines, the lead-in and lead-out straights, the turns between the
lines, and the path points (``point_spacing`` apart) that the guidance follows and
``mission/path`` publishes. ``Plan.to_json()`` is the ``mission/plan`` message of
docs/interfaces.md (schema ``morvarid.plan/1``); ``plan_to_geojson`` exports it for a
GIS (coordinates [lon, lat], RFC 7946).

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.planner``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np
from morvarid_common import contract

from .mission import (
    Mission,
    MissionError,
    MissionLimits,
    check_geometry,
    corners_enu,
    enu_to_geodetic,
)

SCHEMA = "morvarid.plan/1"
DEFAULT_DATUM = contract.DEFAULT_DATUM  # the paper's Caspian start
SEGMENT_KINDS = ("transit", "lead_in", "line", "lead_out", "turn")
_COMPASS = ("N", "NE", "E", "SE", "S", "SW", "W", "NW")


class PlanError(ValueError):
    """A mission/plan JSON that does not follow the morvarid.plan/1 schema."""


def compass_direction(heading: float) -> str:
    """ENU heading (rad, 0 = East, CCW) -> compass direction of travel, e.g. 'W->E'."""
    bearing = (90.0 - math.degrees(heading)) % 360.0
    k = int(round(bearing / 45.0)) % 8
    return f"{_COMPASS[(k + 4) % 8]}->{_COMPASS[k]}"


@dataclass
class SurveyLine:
    """One straight survey line (the part the statistics are taken on)."""

    index: int
    start: np.ndarray
    end: np.ndarray
    heading: float  # rad ENU
    direction: str
    cross: bool = False  # a tie line across the main lines

    @property
    def length(self) -> float:
        return float(np.hypot(*(self.end - self.start)))

    def to_dict(self) -> dict:
        return {
            "index": self.index,
            "start": [float(self.start[0]), float(self.start[1])],
            "end": [float(self.end[0]), float(self.end[1])],
            "heading": float(self.heading),
            "direction": self.direction,
            "cross": self.cross,
        }


@dataclass
class Segment:
    """Consecutive path points [first, last] (inclusive; neighbours share an end point)."""

    kind: str
    line: int | None
    first: int
    last: int

    def to_dict(self) -> dict:
        return {"kind": self.kind, "line": self.line, "first": self.first, "last": self.last}


@dataclass
class Plan:
    """A planned survey: path points, survey lines and the segment structure."""

    points: np.ndarray  # (N, 2) east, north
    lines: list[SurveyLine]
    segments: list[Segment]
    speed: float
    line_spacing: float
    point_spacing: float
    datum: tuple[float, float, float] = DEFAULT_DATUM
    name: str = ""
    area: np.ndarray | None = None  # (4, 2) ENU corners
    turn_radius: float = 0.0
    extra: dict = field(default_factory=dict)

    @property
    def length(self) -> float:
        d = np.diff(self.points, axis=0)
        return float(np.hypot(d[:, 0], d[:, 1]).sum())

    def to_dict(self) -> dict:
        d = {
            "schema": SCHEMA,
            "name": self.name,
            "datum": {"lat": self.datum[0], "lon": self.datum[1], "alt": self.datum[2]},
            "speed": self.speed,
            "line_spacing": self.line_spacing,
            "point_spacing": self.point_spacing,
            "turn_radius": self.turn_radius,
            "points": [[round(float(e), 4), round(float(n), 4)] for e, n in self.points],
            "lines": [ln.to_dict() for ln in self.lines],
            "segments": [s.to_dict() for s in self.segments],
        }
        if self.area is not None:
            d["area"] = [[float(e), float(n)] for e, n in self.area]
        if "start" in self.extra:
            d["start"] = self.extra["start"]
        return d

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), separators=(",", ":"))

    @classmethod
    def from_json(cls, text: str) -> Plan:
        try:
            d = json.loads(text)
        except (TypeError, json.JSONDecodeError) as exc:
            raise PlanError(f"plan is not JSON: {exc}") from exc
        return cls.from_dict(d)

    @classmethod
    def from_dict(cls, d: dict) -> Plan:
        """Parse and check a morvarid.plan/1 mapping (``PlanError`` with the reason)."""
        if not isinstance(d, dict):
            raise PlanError("plan must be a JSON object")
        if d.get("schema") != SCHEMA:
            raise PlanError(f"plan schema must be {SCHEMA!r}, got {d.get('schema')!r}")
        try:
            pts = np.asarray(d["points"], dtype=float)
            datum = d.get("datum") or {}
            datum_t = (
                float(datum.get("lat", DEFAULT_DATUM[0])),
                float(datum.get("lon", DEFAULT_DATUM[1])),
                float(datum.get("alt", DEFAULT_DATUM[2])),
            )
            lines = [
                SurveyLine(
                    index=int(ln["index"]),
                    start=np.asarray(ln["start"], float),
                    end=np.asarray(ln["end"], float),
                    heading=float(ln["heading"]),
                    direction=str(ln.get("direction", compass_direction(float(ln["heading"])))),
                    cross=bool(ln.get("cross", False)),
                )
                for ln in d["lines"]
            ]
            segments = [
                Segment(
                    kind=str(s["kind"]),
                    line=None if s.get("line") is None else int(s["line"]),
                    first=int(s["first"]),
                    last=int(s["last"]),
                )
                for s in d["segments"]
            ]
            speed = float(d["speed"])
            spacing = float(d.get("line_spacing", 0.0))
            pspacing = float(d.get("point_spacing", 1.0))
            area = np.asarray(d["area"], float) if d.get("area") is not None else None
        except (KeyError, TypeError, ValueError) as exc:
            raise PlanError(f"plan is malformed: {exc!r}") from exc
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2 or not np.all(np.isfinite(pts)):
            raise PlanError("plan points must be at least 2 finite [e, n] pairs")
        if not (math.isfinite(speed) and speed > 0):
            raise PlanError(f"plan speed must be > 0, got {speed}")
        n = len(pts)
        prev_last = 0
        for s in segments:
            if s.kind not in SEGMENT_KINDS:
                raise PlanError(f"unknown segment kind {s.kind!r}")
            if not (0 <= s.first <= s.last < n):
                raise PlanError(f"segment {s.kind} [{s.first}, {s.last}] outside 0..{n - 1}")
            if s.first != prev_last:
                raise PlanError(f"segments must be contiguous: {s.kind} starts at {s.first}")
            if s.line is not None and not 0 <= s.line < len(lines):
                raise PlanError(f"segment {s.kind} refers to line {s.line} of {len(lines)}")
            prev_last = s.last
        if segments and segments[-1].last != n - 1:
            raise PlanError("segments must cover the path to its last point")
        return cls(
            points=pts,
            lines=lines,
            segments=segments,
            speed=speed,
            line_spacing=spacing,
            point_spacing=pspacing,
            datum=datum_t,
            name=str(d.get("name", "")),
            area=area,
            turn_radius=float(d.get("turn_radius", 0.0)),
            extra={"start": d["start"]} if isinstance(d.get("start"), dict) else {},
        )


# ---------------------------------------------------------------------- sampling
def _straight(a: np.ndarray, b: np.ndarray, spacing: float) -> np.ndarray:
    """Points from a to b (both included), at most ``spacing`` apart, evenly."""
    length = float(np.hypot(*(b - a)))
    n = max(1, int(math.ceil(length / spacing - 1e-4)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    return a[None, :] * (1.0 - t) + b[None, :] * t


def _arc(center, radius: float, theta0: float, sweep: float, spacing: float) -> np.ndarray:
    n = max(1, int(math.ceil(abs(sweep) * radius / spacing - 1e-4)))
    th = theta0 + np.linspace(0.0, sweep, n + 1)
    return np.stack([center[0] + radius * np.cos(th), center[1] + radius * np.sin(th)], axis=1)


def turn_arcs(spacing: float, radius: float) -> list[tuple[tuple[float, float], float, float]]:
    """The turn from (0, 0) heading +x to (0, spacing) heading -x, as arcs.

    Local frame: x along the finished line, y toward the next line. Returns a list of
    (center, theta0, sweep) with the common ``radius`` (sweep > 0 counter-clockwise).
    With radius == spacing/2: the paper's semicircle; larger: the bulb turn (arc away,
    wide arc round, arc in), the three circles tangent to each other.
    """
    s, r = spacing, max(radius, 0.5 * spacing)
    h = 0.5 * s + r
    xc = math.sqrt(max(0.0, 4.0 * r * r - h * h))
    arcs = []
    th1 = math.atan2(h, xc)
    if th1 < 0.5 * math.pi - 1e-12:
        arcs.append(((0.0, -r), 0.5 * math.pi, th1 - 0.5 * math.pi))
    phi1 = math.atan2(-h, -xc)
    phi2 = math.atan2(h, -xc)
    arcs.append(((xc, 0.5 * s), phi1, (phi2 - phi1) % (2.0 * math.pi)))
    th3 = math.atan2(-h, xc)
    if th3 > -0.5 * math.pi + 1e-12:
        arcs.append(((0.0, s + r), th3, -0.5 * math.pi - th3))
    return arcs


def turn_points(
    start: np.ndarray, heading: float, side: float, spacing: float, radius: float, ps: float
) -> np.ndarray:
    """World points of a 180 deg turn from ``start`` (heading rad) to the next line.

    ``side`` = +1 when the next line is to port (a left turn), -1 to starboard.
    """
    d = np.array([math.cos(heading), math.sin(heading)])
    nl = np.array([-d[1], d[0]]) * side
    parts = []
    # within a millimetre of the semicircle (geodetic round trip): the semicircle
    r = radius if radius > 0.5 * spacing + 1e-3 else 0.5 * spacing
    for center, th0, sweep in turn_arcs(spacing, r):
        loc = _arc(center, r, th0, sweep, ps)
        parts.append(loc if not parts else loc[1:])
    loc = np.concatenate(parts)
    loc[0] = (0.0, 0.0)
    loc[-1] = (0.0, spacing)
    return start[None, :] + loc[:, :1] * d[None, :] + loc[:, 1:] * nl[None, :]


# ---------------------------------------------------------------------- planning
def _chord(corners: np.ndarray, d: np.ndarray, n: np.ndarray, c: float, tol: float):
    """Along-d interval of the convex polygon's intersection with {p . n = c}, or None."""
    a = corners @ d
    cc = corners @ n
    hits = []
    for i in range(len(corners)):
        j = (i + 1) % len(corners)
        ci, cj = cc[i], cc[j]
        if abs(ci - cj) <= tol:
            if abs(ci - c) <= tol:
                hits += [a[i], a[j]]
            continue
        t = (c - ci) / (cj - ci)
        if -1e-9 <= t <= 1.0 + 1e-9:
            hits.append(a[i] + t * (a[j] - a[i]))
    if len(hits) < 2:
        return None
    return min(hits), max(hits)


def _line_direction(c: np.ndarray, m: Mission) -> tuple[np.ndarray, int | None]:
    if m.line_azimuth is not None:
        az = math.radians(m.line_azimuth)
        return np.array([math.sin(az), math.cos(az)]), None
    edges = np.roll(c, -1, axis=0) - c
    lengths = np.hypot(edges[:, 0], edges[:, 1])
    longest = float(lengths.max())
    # the first edge on a tie (within a millimetre: geodetic corners round-trip)
    k = int(np.flatnonzero(lengths >= longest - 1e-3)[0])
    return edges[k] / lengths[k], k


def _join(pieces: list[tuple[str, int | None, np.ndarray]]) -> tuple[np.ndarray, list[Segment]]:
    """(kind, line, points) pieces end to end -> path points and their segments
    (neighbouring pieces share their end point)."""
    pts = [pieces[0][2][0]]
    segments = []
    for kind, line, p in pieces:
        first = len(pts) - 1
        pts.extend(p[1:])
        segments.append(Segment(kind, line, first, len(pts) - 1))
    return np.asarray(pts), segments


def plan_survey(
    mission: Mission,
    datum: tuple[float, float, float] = DEFAULT_DATUM,
    limits: MissionLimits | None = None,
    boat: tuple[float, float] | None = None,
) -> Plan:
    """Plan the survey of ``mission`` (``MissionError`` with the reason when refused).

    ``datum``: (lat, lon, alt) of the map origin; ``boat``: the boat's (east, north), to
    start at the path end nearest to it. A mission with ``excitation: zigzag|circles``
    gets that identification manoeuvre instead (``excitation_plan``).
    """
    limits = limits or MissionLimits()
    if mission.extra.get("excitation") is not None:  # an identification manoeuvre
        return excitation_plan(mission, str(mission.extra["excitation"]), datum)
    mission.validate()
    limits.validate()
    c = corners_enu(mission, datum)
    check_geometry(c, limits)
    s = mission.line_spacing
    ps = mission.point_spacing
    d, k_edge = _line_direction(c, mission)
    n = np.array([-d[1], d[0]])
    cc = c @ n
    width = float(cc.max() - cc.min())
    tol = 1e-9 * max(1.0, float(np.abs(c).max()))
    if s > width + 1e-3:
        raise MissionError(
            f"line_spacing {s:g} m is wider than the area ({width:.2f} m across the lines)"
        )
    count = int(math.floor((width + 1e-3) / s)) + 1  # 1 mm: geodetic round trip
    if count > limits.max_lines:
        raise MissionError(
            f"too many lines: {count} lines at {s:g} m spacing (limit {limits.max_lines})"
        )
    if k_edge is not None:
        c0 = float(cc[k_edge])
        sweep = 1.0 if cc.max() - c0 > c0 - cc.min() else -1.0
    else:
        c0, sweep = float(cc.min()), 1.0
    chords = []
    for j in range(count):
        off = c0 + sweep * j * s
        off = min(max(off, float(cc.min())), float(cc.max()))
        ch = _chord(c, d, n, off, tol)
        if ch is not None and ch[1] - ch[0] >= limits.min_edge:
            chords.append((off, ch[0], ch[1]))
    if not chords:
        raise MissionError("the area is too small for a single survey line")
    if mission.turn_style == "arc":
        radius = 0.5 * s
    elif mission.turn_style == "bulb":
        radius = max(0.5 * limits.turning_diameter, 0.5 * s)
    else:
        radius = 0.5 * limits.turning_diameter if s < limits.turning_diameter else 0.5 * s

    best = None
    for reverse in (False, True):
        for first_forward in (True, False):
            seq = chords[::-1] if reverse else chords
            g0 = 1.0 if first_forward else -1.0
            off, lo, hi = seq[0]
            a0 = (lo if g0 > 0 else hi) - g0 * mission.lead_in
            p0 = a0 * d + off * n
            dist = 0.0 if boat is None else float(np.hypot(*(p0 - np.asarray(boat, float))))
            if best is None or dist < best[0] - 1e-9:
                best = (dist, seq, g0)
    best_dist, seq, g0 = best

    # along-coordinates of each line's start/end and the (aligned) lead-in/out ends
    nl = len(seq)
    g = [g0 * (1.0 if j % 2 == 0 else -1.0) for j in range(nl)]
    a_start = [(lo if g[j] > 0 else hi) for j, (_, lo, hi) in enumerate(seq)]
    a_end = [(hi if g[j] > 0 else lo) for j, (_, lo, hi) in enumerate(seq)]
    a_in = [a_start[j] - g[j] * mission.lead_in for j in range(nl)]
    a_out = [a_end[j] + g[j] * mission.lead_out for j in range(nl)]
    for j in range(nl - 1):
        at = max(a_out[j], a_in[j + 1]) if g[j] > 0 else min(a_out[j], a_in[j + 1])
        a_out[j] = at
        a_in[j + 1] = at

    pieces: list[tuple[str, int | None, np.ndarray]] = []
    lines: list[SurveyLine] = []
    for j, (off, _, _) in enumerate(seq):
        heading = math.atan2(g[j] * d[1], g[j] * d[0])
        start = a_start[j] * d + off * n
        end = a_end[j] * d + off * n
        lines.append(SurveyLine(j, start, end, heading, compass_direction(heading)))
        if abs(a_start[j] - a_in[j]) > 1e-9:
            pieces.append(("lead_in", j, _straight(a_in[j] * d + off * n, start, ps)))
        pieces.append(("line", j, _straight(start, end, ps)))
        exit_pt = a_out[j] * d + off * n
        if abs(a_out[j] - a_end[j]) > 1e-9:
            pieces.append(("lead_out", j, _straight(end, exit_pt, ps)))
        if j + 1 < nl:
            dc = seq[j + 1][0] - off
            side = 1.0 if dc * g[j] > 0 else -1.0
            pieces.append(
                (
                    "turn",
                    None,
                    turn_points(exit_pt, heading, side, abs(dc), radius, ps),
                )
            )

    if mission.cross_lines:
        _cross_lines(pieces, lines, c, d, n, mission, radius, tol, limits)
    total = 1 + sum(len(p) - 1 for _, _, p in pieces)
    if total > limits.max_points:
        raise MissionError(
            f"too many path points: {total} at {ps:g} m spacing (limit {limits.max_points}); "
            "use a larger point_spacing"
        )
    points, segments = _join(pieces)
    return Plan(
        points=points,
        lines=lines,
        segments=segments,
        speed=mission.speed,
        line_spacing=s,
        point_spacing=ps,
        datum=tuple(float(v) for v in datum),
        name=mission.name,
        area=c,
        turn_radius=radius,
        extra={"start": start_choice(points[0], c, lines[0], boat, best_dist)},
    )


def gap_plan(plan: Plan, gaps: list[dict], lead_in: float = 10.0, lead_out: float = 5.0) -> Plan:
    """A plan that re-runs the skipped stretches (``gaps``: the guidance's
    ``{"line": 1-based, "start_m", "end_m"}``, along the line from its start) of ``plan``.

    Each gap becomes a survey line over the same stretch, in the original direction,
    with its lead-in and lead-out; straight connectors (kind turn) join them. An open
    gap (``end_m`` None) runs to the line's end. ``PlanError`` when there is none or a
    gap names a line the plan does not have.
    """
    pieces: list[tuple[str, int | None, np.ndarray]] = []
    lines: list[SurveyLine] = []
    ps = max(plan.point_spacing, 0.5)
    for g in gaps:
        k = int(g.get("line", 0)) - 1
        if not 0 <= k < len(plan.lines):
            raise PlanError(f"gap on line {g.get('line')!r}: the plan has {len(plan.lines)} lines")
        ln = plan.lines[k]
        d = (ln.end - ln.start) / max(ln.length, 1e-9)
        s0 = min(max(float(g.get("start_m", 0.0)), 0.0), ln.length)
        end = g.get("end_m")
        s1 = ln.length if end is None else min(max(float(end), s0), ln.length)
        if s1 - s0 < 1e-6:
            continue
        a, b = ln.start + s0 * d, ln.start + s1 * d
        j = len(lines)
        if pieces:
            prev = pieces[-1][2][-1]
            pieces.append(("turn", None, _straight(prev, a - lead_in * d, ps)))
        pieces.append(("lead_in", j, _straight(a - lead_in * d, a, ps)))
        pieces.append(("line", j, _straight(a, b, ps)))
        pieces.append(("lead_out", j, _straight(b, b + lead_out * d, ps)))
        lines.append(SurveyLine(j, a, b, ln.heading, ln.direction, ln.cross))
    if not lines:
        raise PlanError("no gap to re-run")
    points, segments = _join(pieces)
    return Plan(
        points=points,
        lines=lines,
        segments=segments,
        speed=plan.speed,
        line_spacing=plan.line_spacing,
        point_spacing=plan.point_spacing,
        datum=plan.datum,
        name=f"{plan.name} gaps" if plan.name else "gaps",
        area=plan.area,
        turn_radius=plan.turn_radius,
    )


def boustrophedon(
    n_lines: int = 3,
    length: float = 150.0,
    spacing: float = 25.0,
    point_spacing: float = 1.0,
    lead_in: float = 0.0,
    origin: tuple[float, float] = (0.0, 0.0),
    speed: float = 1.1,
    datum: tuple[float, float, float] = DEFAULT_DATUM,
) -> Plan:
    """A rectangular survey in the map frame: the paper's field pattern, no corners.

    Line 0 runs W->E from ``origin`` (after ``lead_in`` m of lead-in), the others
    alternate E->W, W->E, stacked north ``spacing`` apart and joined by the paper's
    semicircle turns (``turn_points``, radius spacing/2). The one survey-path generator
    of the synthetic bags (morvarid_bag.synthetic) and the EKF's simulated runs.
    """
    x0, y0 = origin
    pieces: list[tuple[str, int | None, np.ndarray]] = []
    lines: list[SurveyLine] = []
    for k in range(n_lines):
        g = 1.0 if k % 2 == 0 else -1.0
        heading = 0.0 if g > 0 else math.pi
        y = y0 + k * spacing
        start = np.array([x0 if g > 0 else x0 + length, y])
        end = np.array([x0 + length if g > 0 else x0, y])
        lines.append(SurveyLine(k, start, end, heading, compass_direction(heading)))
        if k == 0 and lead_in > 0:
            pieces.append(("lead_in", k, _straight(start - [lead_in, 0.0], start, point_spacing)))
        pieces.append(("line", k, _straight(start, end, point_spacing)))
        if k + 1 < n_lines:  # the next line is to port after W->E, to starboard after E->W
            turn = turn_points(end, heading, g, spacing, 0.5 * spacing, point_spacing)
            pieces.append(("turn", None, turn))
    points, segments = _join(pieces)
    return Plan(
        points=points,
        lines=lines,
        segments=segments,
        speed=speed,
        line_spacing=spacing,
        point_spacing=point_spacing,
        datum=tuple(float(v) for v in datum),
        turn_radius=0.5 * spacing,
    )


EXCITATIONS = ("zigzag", "circles")


def excitation_plan(
    mission: Mission,
    kind: str,
    datum: tuple[float, float, float] = DEFAULT_DATUM,
    angle: float = 20.0,
    leg: float = 20.0,
    legs: int = 6,
    radius: float = 8.0,
) -> Plan:
    """An excitation manoeuvre for system identification, centred in the mission's area.

    ``zigzag``: legs of ``leg`` m alternately ``angle`` deg to port and starboard of the
    line direction (a path-following zig-zag, heading changes of 2 angle at each corner);
    ``circles``: a full circle of ``radius`` m to port, then one to starboard (a figure
    eight). Run at the mission's speed (speed steps need a speed per part, which the
    guidance does not take: ``morvarid_ident.manoeuvres.speed_steps`` is the thrust law).
    MissionError when it does not fit inside the area.
    """
    if kind not in EXCITATIONS:
        raise MissionError(f"excitation must be one of {EXCITATIONS}, got {kind!r}")
    mission.validate()
    c = corners_enu(mission, datum)
    d, _ = _line_direction(c, mission)
    n = np.array([-d[1], d[0]])
    h0 = math.atan2(d[1], d[0])
    center = c.mean(axis=0)
    ps = mission.point_spacing
    pieces: list[tuple[str, int | None, np.ndarray]] = []
    lines: list[SurveyLine] = []
    extra: dict = {"excitation": kind}
    if kind == "zigzag":
        a = math.radians(angle)
        step, w = leg * math.cos(a), 0.5 * leg * math.sin(a)
        start = center - 0.5 * legs * step * d
        corner = [start + k * step * d + (w if k % 2 else -w) * n for k in range(legs + 1)]
        for k in range(legs):
            p, q = corner[k], corner[k + 1]
            h = h0 + (a if k % 2 == 0 else -a)
            lines.append(SurveyLine(k, p, q, h, compass_direction(h)))
            pieces.append(("line", k, _straight(p, q, ps)))
    else:
        for sweep in (2 * math.pi, -2 * math.pi):
            side = 1.0 if sweep > 0 else -1.0
            cc = center + side * radius * n
            th0 = math.atan2(*(center - cc)[::-1])
            pieces.append(("turn", None, _arc(cc, radius, th0, sweep, ps)))
        lead = center - 2.0 * radius * d
        pieces.insert(0, ("lead_in", None, _straight(lead, center, ps)))
    points, segments = _join(pieces)
    if not _inside(points, c):
        raise MissionError(f"the {kind} excitation does not fit inside the survey area")
    return Plan(points=points, lines=lines, segments=segments,
                speed=mission.speed,
                line_spacing=mission.line_spacing, point_spacing=ps,
                datum=tuple(float(v) for v in datum), name=f"{mission.name} {kind}",
                area=c, turn_radius=radius if kind == "circles" else 0.0,
                extra=extra)  # fmt: skip


def _inside(points: np.ndarray, corners: np.ndarray) -> bool:
    """Every point inside the convex quadrilateral ``corners`` (either winding)."""
    e = np.roll(corners, -1, axis=0) - corners
    rel = points[:, None, :] - corners[None, :, :]
    cross = e[None, :, 0] * rel[:, :, 1] - e[None, :, 1] * rel[:, :, 0]
    return bool(np.all(cross >= -1e-9) or np.all(cross <= 1e-9))


def _cross_lines(pieces, lines, c, d, n, mission, radius, tol, limits) -> None:
    """Append the tie lines across the main lines (in place; see the module doc)."""
    ps = mission.point_spacing
    aa = c @ d
    k = mission.cross_lines
    offs = [float(aa.min() + (i + 1) / (k + 1) * (aa.max() - aa.min())) for i in range(k)]
    here = pieces[-1][2][-1]
    if abs(offs[-1] - here @ d) < abs(offs[0] - here @ d):  # nearest the exit first
        offs = offs[::-1]
    chords = [(o, *ch) for o in offs if (ch := _chord(c, n, d, o, tol)) is not None]
    chords = [ch for ch in chords if ch[2] - ch[1] >= limits.min_edge]
    if not chords:
        raise MissionError("cross_lines: the area has no chord across the lines")
    _, lo, hi = chords[0]
    g = 1.0 if abs(lo - here @ n) <= abs(hi - here @ n) else -1.0  # start at the near end
    turned = None  # where the last turn ended
    for j, (o, lo, hi) in enumerate(chords):
        gj = g if j % 2 == 0 else -g
        a_start, a_end = (lo, hi) if gj > 0 else (hi, lo)
        start, end = o * d + a_start * n, o * d + a_end * n
        entry = start - gj * mission.lead_in * n
        if turned is not None and gj * (a_start - turned @ n) >= 0:
            entry = o * d + (turned @ n) * n  # lead in from the turn's end
        exit_pt = end + gj * mission.lead_out * n
        heading = math.atan2(gj * n[1], gj * n[0])
        idx = len(lines)
        # the way onto it (kind turn: the guidance follows it as it follows the turns)
        pieces.append(("turn", None, _straight(pieces[-1][2][-1], entry, ps)))
        lines.append(SurveyLine(idx, start, end, heading, compass_direction(heading), True))
        if np.hypot(*(start - entry)) > 1e-9:
            pieces.append(("lead_in", idx, _straight(entry, start, ps)))
        pieces.append(("line", idx, _straight(start, end, ps)))
        if mission.lead_out > 0:
            pieces.append(("lead_out", idx, _straight(end, exit_pt, ps)))
        if j + 1 < len(chords):
            dc = chords[j + 1][0] - o  # along d, to the next cross line
            left = np.array([-math.sin(heading), math.cos(heading)])
            side = 1.0 if (left @ d) * dc > 0 else -1.0
            r = max(radius, 0.5 * abs(dc))
            pieces.append(("turn", None, turn_points(exit_pt, heading, side, abs(dc), r, ps)))
            turned = pieces[-1][2][-1]
    # a way on of zero length (the turn ends on the next entry) is dropped
    pieces[:] = [p for p in pieces if not (len(p[2]) == 2 and np.allclose(p[2][0], p[2][1]))]


def start_choice(first, area, line: SurveyLine, boat, dist: float) -> dict:
    """Which path end the plan starts at, and why (the plan's ``start`` entry)."""
    centre = np.asarray(area, float).mean(axis=0)
    off = np.asarray(first, float) - centre
    k = int(round((90.0 - math.degrees(math.atan2(off[1], off[0]))) / 45.0)) % 8
    where = f"the {_COMPASS[k]} end of the area"
    if boat is None:
        reason = "no boat position: the longest edge's first corner"
    else:
        reason = f"the path end nearest the boat, {dist:.1f} m from it"
    return {
        "first_point": [round(float(first[0]), 3), round(float(first[1]), 3)],
        "end": _COMPASS[k],
        "first_line_direction": line.direction,
        "boat": None if boat is None else [round(float(boat[0]), 3), round(float(boat[1]), 3)],
        "distance_m": None if boat is None else round(float(dist), 3),
        "text": f"starts at {where} ({reason}), first line {line.direction}",
    }


# ---------------------------------------------------------------------- export
def plan_to_geojson(plan: Plan) -> dict:
    """GeoJSON FeatureCollection (RFC 7946: [lon, lat]) of the plan about its datum."""

    def lonlat(xy: np.ndarray) -> list[list[float]]:
        ll = enu_to_geodetic(xy[:, 0], xy[:, 1], plan.datum)
        return [[round(float(lon), 8), round(float(lat), 8)] for lat, lon in ll]

    feats = []
    if plan.area is not None:
        ring = np.vstack([plan.area, plan.area[:1]])
        feats.append(
            {
                "type": "Feature",
                "properties": {"kind": "area", "name": plan.name},
                "geometry": {"type": "Polygon", "coordinates": [lonlat(ring)]},
            }
        )
    feats.append(
        {
            "type": "Feature",
            "properties": {"kind": "path", "name": plan.name, "length_m": round(plan.length, 2)},
            "geometry": {"type": "LineString", "coordinates": lonlat(plan.points)},
        }
    )
    for seg in plan.segments:
        props = {"kind": seg.kind, "line": seg.line, "first": seg.first, "last": seg.last}
        if seg.kind == "line" and seg.line is not None:
            ln = plan.lines[seg.line]
            props.update(
                {
                    "direction": ln.direction,
                    "heading_deg": round(math.degrees(ln.heading), 3),
                    "length_m": round(ln.length, 3),
                }
            )
        feats.append(
            {
                "type": "Feature",
                "properties": props,
                "geometry": {
                    "type": "LineString",
                    "coordinates": lonlat(plan.points[seg.first : seg.last + 1]),
                },
            }
        )
    return {"type": "FeatureCollection", "features": feats}
