"""Obstacle avoidance for the guidance: repulsive field, safety window, COLREGs (pure).

``Avoidance.step`` bends the law's desired heading around the tracked obstacles
(``morvarid_common.obstacles.Track``): the repulsive half of the paper's potential field
(each obstacle ahead within ``influence_radius`` adds k_rep ((R_i - d)/(R_i - R_s))^2
(n + s t): away from it, plus a circulation t on the side s it is passed), then a hard
heading window (constant-velocity closest approach within ``horizon`` at least
``safety_radius`` + ``safety_margin`` off every edge; none: brake), with COLREGs 13-15
for moving tracks (head-on and give-way: leave it to port). ``GapRecorder`` keeps the
stretches of line skipped.

Design notes: ``docs/design/obstacles.md``, section ``Avoidance``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_common.config import param
from morvarid_common.obstacles import Track

ENCOUNTERS = ("none", "static", "head_on", "crossing_give_way", "crossing_stand_on",
              "overtaking", "overtaken")  # fmt: skip


@dataclass(frozen=True)
class AvoidanceConfig:
    """Parameters of the avoidance (distances to the obstacle's edge, m)."""

    enabled: bool = param(True, "bend the desired heading around tracked obstacles")
    influence_radius: float = param(18.0, "m from an obstacle's edge: the repulsive field")
    safety_radius: float = param(3.0, "m from an obstacle's edge the boat never enters")
    safety_margin: float = param(1.5, "m added to the safety radius in the heading window")
    k_rep: float = param(0.5, "repulsive gain (the attraction is a unit vector)")
    horizon: float = param(20.0, "s: closest-approach horizon of the heading window")
    heading_step_deg: float = param(2.0, "deg between candidate headings of the window")
    vessel_speed: float = param(0.3, "m/s: a track faster than this is a vessel (COLREGs)")
    vessel_min_age: float = param(
        2.0, "s: a younger track's velocity is not trusted (it is taken as static)"
    )
    vessel_lead: float = param(
        10.0, "s: a moving track's influence radius grows by its speed times this"
    )
    head_on_deg: float = param(15.0, "deg: reciprocal courses within this are head-on")
    active_deg: float = param(2.0, "deg of heading change counted as an avoidance manoeuvre")
    episode_gap: float = param(5.0, "s without a bend that end one manoeuvre (counting)")
    gap_tolerance: float = param(1.5, "m off the line while avoiding: the line is skipped")
    rejoin_lookahead: float = param(
        3.0, "m: LOS lookahead back to the line after an obstacle (LOS family; 0 = the law's)"
    )
    track_timeout: float = param(1.0, "s: tracks older than this are dropped (node)")

    def validate(self) -> None:
        for name in ("influence_radius", "safety_radius", "horizon", "heading_step_deg",
                     "gap_tolerance", "track_timeout"):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be finite and > 0, got {v}")
        for name in ("safety_margin", "k_rep", "vessel_speed", "vessel_min_age", "vessel_lead",
                     "head_on_deg",
                     "active_deg",
                     "rejoin_lookahead"):  # fmt: skip
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {v}")
        if self.influence_radius <= self.safety_radius + self.safety_margin:
            raise ValueError("influence_radius must exceed safety_radius + safety_margin")


@dataclass
class Decision:
    heading: float  # rad ENU, the heading to steer
    speed_scale: float = 1.0  # 0..1 of the law's speed (0: brake)
    active: bool = False  # the heading or speed differs from the law's
    encounter: str = "none"  # ENCOUNTERS of the track that bent it most
    nearest: float = math.inf  # m, smallest edge distance to a track
    track_id: int = -1


def classify(psi: float, u: float, tr: Track, bx: float, by: float, cfg: AvoidanceConfig) -> str:
    """COLREGs encounter with a track (rules 13-15, seen from our boat at (bx, by))."""
    sp = math.hypot(tr.vx, tr.vy)
    if sp < cfg.vessel_speed or tr.age < cfg.vessel_min_age:
        return "static"
    course = math.atan2(tr.vy, tr.vx)
    rel = wrap_pi(math.atan2(tr.y - by, tr.x - bx) - psi)  # bearing of it from our bow
    back = wrap_pi(math.atan2(by - tr.y, bx - tr.x) - course)  # our bearing from its bow
    if abs(wrap_pi(course - psi - math.pi)) < math.radians(cfg.head_on_deg) and abs(rel) < (
        math.radians(cfg.head_on_deg + 10.0)
    ):
        return "head_on"  # rule 14
    if abs(back) > math.radians(112.5) and abs(rel) < math.radians(67.5) and u > sp:
        return "overtaking"  # rule 13: we come from more than 22.5 deg abaft its beam
    if abs(rel) > math.radians(112.5) and sp > u:
        return "overtaken"
    if -math.radians(112.5) <= rel < 0.0:
        return "crossing_give_way"  # rule 15: it is on our starboard side
    return "crossing_stand_on"


@dataclass
class Avoidance:
    """Per-obstacle memory (the side each is passed on) around the pure decision."""

    cfg: AvoidanceConfig = field(default_factory=AvoidanceConfig)
    sides: dict = field(default_factory=dict)  # track id -> +1 (leave it to port) / -1
    encounters: dict = field(default_factory=dict)  # track id -> the encounter, kept
    manoeuvres: int = 0  # episodes: bends more than episode_gap s apart
    _last_active: float | None = None

    def __post_init__(self):
        self.cfg.validate()

    def reset(self) -> None:
        self.sides.clear()
        self.encounters.clear()
        self._last_active = None

    def _side(self, tr: Track, enc: str, bx: float, by: float, heading: float) -> float:
        """+1: pass with the obstacle on our port side (we go to its right), -1 starboard."""
        if enc in ("head_on", "crossing_give_way"):
            self.sides[tr.id] = 1.0
            return 1.0
        s = self.sides.get(tr.id)
        if s is None:
            # the side the boat already is on, across the direction of travel
            lat = -math.sin(heading) * (bx - tr.x) + math.cos(heading) * (by - tr.y)
            s = 1.0 if lat <= 0.5 else -1.0  # near dead ahead: keep to starboard
            self.sides[tr.id] = s
        return s

    def step(
        self,
        t: float,
        x: float,
        y: float,
        psi: float,
        u: float,
        heading: float,
        tracks,
        drift=(0.0, 0.0),
    ) -> Decision:
        """The heading (and speed scale) to steer at time ``t`` instead of ``heading``;
        ``drift`` the water current (ENU, m/s) added to the boat's velocity on each."""
        cfg = self.cfg
        dx, dy = float(drift[0]), float(drift[1])
        if not cfg.enabled or not tracks:
            return Decision(heading)
        speed = max(u, 0.3)
        ri, rs = cfg.influence_radius, cfg.safety_radius
        ax, ay = math.cos(heading), math.sin(heading)
        fx, fy = ax, ay
        worst, worst_w, nearest, encs = "none", 0.0, math.inf, {}
        for tr in tracks:
            px, py = x - tr.x, y - tr.y
            dc = math.hypot(px, py)
            d = dc - tr.radius
            nearest = min(nearest, d)
            # the encounter as seen on our course, kept while it lasts: our own turn
            # away must not turn a head-on into a crossing
            zone = cfg.influence_radius + (speed + math.hypot(tr.vx, tr.vy)) * cfg.horizon
            # (a static one is looked at again: a young track's velocity is noise)
            enc = self.encounters.get(tr.id) or classify(heading, u, tr, x, y, cfg)
            if d < zone and enc != "static":
                self.encounters[tr.id] = enc
            else:
                self.encounters.pop(tr.id, None)
            encs[tr.id] = enc
            # relative motion: only obstacles we approach (ahead, or closing in)
            wx, wy = tr.vx - speed * ax - dx, tr.vy - speed * ay - dy
            closing = (px * wx + py * wy) > 0.0  # |p| shrinks: p.(v_o - v_b) > 0 with p = b - o
            # within 60 deg of the bow: abeam, the window alone keeps the distance and
            # lets the heading come back towards the line as the obstacle passes
            ahead = -(px * math.cos(psi) + py * math.sin(psi)) > 0.5 * max(dc, 1e-6)
            ri_t = ri + math.hypot(tr.vx, tr.vy) * cfg.vessel_lead
            if d >= ri_t or (not (closing and ahead) and d > rs + cfg.safety_margin):
                continue
            if enc in ("overtaken", "crossing_stand_on") and d > rs + 2.0 * cfg.safety_margin:
                continue  # the other vessel keeps clear; we keep course until close
            s = self._side(tr, enc, x, y, heading)
            w = cfg.k_rep * ((ri_t - max(d, rs)) / (ri_t - rs)) ** 2
            nx, ny = px / max(dc, 1e-6), py / max(dc, 1e-6)
            # tangent: s = +1 leaves the obstacle to port: we move clockwise around it
            tx, ty = -s * ny, s * nx
            fx += w * (nx + tx)
            fy += w * (ny + ty)
            if w > worst_w:
                worst, worst_w = enc, w
        h_field = math.atan2(fy, fx)
        h, scale, tid = self._window(x, y, psi, speed, h_field, tracks, encs, heading, (dx, dy))
        active = abs(wrap_pi(h - heading)) > math.radians(cfg.active_deg) or scale < 1.0
        if not active:
            h = heading  # a bend below active_deg is left to the law
        if active:
            if self._last_active is None or t - self._last_active > cfg.episode_gap:
                self.manoeuvres += 1
            self._last_active = t
        if tid >= 0 and worst == "none":
            worst = encs.get(tid, "static")
        return Decision(float(h), scale, active, worst if active else "none", nearest, tid)

    def _window(
        self, x, y, psi, speed, h0, tracks, encs, h_path=None, drift=(0.0, 0.0)
    ) -> tuple[float, float, int]:
        """Admissible heading nearest ``h0`` (closest approach >= safety + margin);
        ``drift`` the current added to the boat's velocity through the water."""
        cfg = self.cfg
        need = cfg.safety_radius + cfg.safety_margin
        step = math.radians(cfg.heading_step_deg)
        n = int(math.pi / step)
        k = np.arange(-n, n + 1)
        order = np.argsort(np.abs(k), kind="stable")
        cand = h0 + k[order] * step
        cx, cy = np.cos(cand), np.sin(cand)
        ok = np.ones(cand.size, bool)
        ok_side = np.ones(cand.size, bool)
        keep = np.ones(cand.size, bool)  # each remembered static pass on its side
        passes = {}  # track id -> +1 it lies left of each candidate's course (we pass right)
        worst = np.full(cand.size, np.inf)  # smallest closest approach per candidate
        blocker = -1
        for tr in tracks:
            px, py = tr.x - x, tr.y - y  # obstacle relative to us
            reach = (speed + math.hypot(tr.vx, tr.vy)) * cfg.horizon
            if math.hypot(px, py) - tr.radius > need + reach + 5.0:
                continue
            # the boat's velocity over ground on each heading: through the water plus the
            # current (without it, abeam in a 0.2 m/s set the boat drifted into the margin)
            wx = tr.vx - speed * cx - drift[0]
            wy = tr.vy - speed * cy - drift[1]
            w2 = np.maximum(wx * wx + wy * wy, 1e-9)
            tau = np.clip(-(px * wx + py * wy) / w2, 0.0, cfg.horizon)
            qx, qy = px + wx * tau, py + wy * tau  # it, relative to us, at closest approach
            dmin = np.hypot(qx, qy) - tr.radius
            bad = dmin < need
            # already inside the margin: headings that open the distance stay allowed
            # (p = it relative to us, w = its velocity relative to ours: d|p|^2/dt = 2 p.w)
            opening = (px * wx + py * wy) >= 0.0
            if math.hypot(px, py) - tr.radius < need:
                bad = ~opening
            if bad[0]:
                blocker = tr.id
            ok &= ~bad
            worst = np.minimum(worst, dmin)
            port = (cx * qy - cy * qx) > 0.0  # at closest approach it lies left of our course
            near = dmin <= cfg.influence_radius
            if encs.get(tr.id) in ("head_on", "crossing_give_way"):
                ok_side &= port | ~near  # leave it to port
            elif tr.id in self.sides or bad.any():
                if tr.id not in self.sides:  # the window acts before the field reaches it
                    self._side(tr, encs.get(tr.id, "static"), x, y, h0)
                # the side the field passes it on, kept by the window too: with a noisy
                # pose the nearest admissible heading otherwise flips between the sides
                # (not once it is behind, along the law's heading: any side is then the
                # one it was passed on, and holding it kept the boat off the line)
                hp = h0 if h_path is None else h_path
                if px * math.cos(hp) + py * math.sin(hp) > 0.0:
                    keep &= (port == (self.sides[tr.id] > 0)) | ~near
                passes[tr.id] = np.where(port, 1.0, -1.0)
        idx = np.flatnonzero(ok & ok_side & keep)
        if idx.size:
            return float(wrap_pi(cand[idx[0]])), 1.0, blocker
        idx = np.flatnonzero(ok & ok_side)
        if idx.size:
            # the remembered side is closed (a new track, the boat pushed across): take
            # the other and remember it
            for tid, side in passes.items():
                self.sides[tid] = float(side[idx[0]])
            return float(wrap_pi(cand[idx[0]])), 1.0, blocker
        if not ok_side.all() and ok_side.any():
            # the rules' side is too tight: never cross its bow; the widest pass on the
            # rules' side, slowing down (rule 8)
            side = np.flatnonzero(ok_side)
            j = side[int(np.argmax(worst[side]))]
            return float(wrap_pi(cand[j])), 0.5, blocker
        idx = np.flatnonzero(ok)
        if idx.size:
            return float(wrap_pi(cand[idx[0]])), 1.0, blocker
        # nothing admissible: brake, nose away from the nearest
        near = min(tracks, key=lambda tr: math.hypot(tr.x - x, tr.y - y) - tr.radius)
        return math.atan2(y - near.y, x - near.x), 0.0, near.id


# ---------------------------------------------------------------------- gaps
@dataclass
class GapRecorder:
    """The stretches of survey line skipped while avoiding (along-line metres).

    A gap opens on a line when an avoidance episode has the boat more than
    ``tolerance`` off it and closes when the boat is back within it (or the line
    ends); the episode lasts from the first manoeuvre until the boat is back on the
    line with no manoeuvre.
    """

    tolerance: float = 1.5
    merge: float = 3.0  # m: a gap starting this near the previous one's end continues it
    gaps: list = field(default_factory=list)  # dicts: line (1-based), start_m, end_m
    _episode: bool = False
    _open: dict | None = None

    def reset(self) -> None:
        self.gaps = []
        self._episode = False
        self._open = None

    def update(self, avoiding: bool, line: int, s_line: float, length: float, e: float):
        """``line`` 0-based (-1 off the lines), ``s_line`` along it from its start."""
        off = abs(e) > self.tolerance
        if avoiding:
            self._episode = True
        o = self._open
        if o is not None and (line != o["_line"] or not off):
            end = o["_len"] if line != o["_line"] else s_line
            o["end_m"] = round(float(min(max(end, o["start_m"]), o["_len"])), 2)
            o.pop("_line")
            o.pop("_len")
            self._open = None
        if self._episode and off and line >= 0 and self._open is None:
            s0 = round(float(min(max(s_line, 0.0), length)), 2)
            last = self.gaps[-1] if self.gaps else None
            if last is not None and last["line"] == line + 1 and s0 - last["end_m"] <= self.merge:
                last.update(end_m=None, _line=line, _len=length)  # the same gap, reopened
                self._open = last
                return
            self._open = {"line": line + 1, "start_m": s0, "end_m": None, "_line": line,
                          "_len": length}  # fmt: skip
            self.gaps.append(self._open)
        if self._episode and not avoiding and not off:
            last = self.gaps[-1] if self.gaps else None
            if (
                last is None
                or last["line"] != line + 1
                or last["end_m"] is None
                or s_line - last["end_m"] >= self.merge
            ):
                self._episode = False  # back on the line for ``merge`` m: the episode ends

    @property
    def in_episode(self) -> bool:
        """An avoidance episode is on: a manoeuvre, or not yet back on the line after it."""
        return self._episode

    def report(self) -> list[dict]:
        """Closed gaps and the open one (``end_m`` None), JSON-safe."""
        return [{k: v for k, v in g.items() if not k.startswith("_")} for g in self.gaps]
