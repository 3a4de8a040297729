"""Per-line survey statistics of the paper (Table 3), as pure numpy functions.

``line_stats`` takes the arithmetic from ``morvarid_guidance.line_stats`` (one
implementation in the workspace); this module adds what the report needs around it:
sample selection from a recorded track, line extraction from a recorded plan or path,
time alignment of the EKF estimate with ground truth.

Design notes: ``docs/design/report.md``, section ``morvarid_report.stats``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from morvarid_common.angles import wrap_pi
from morvarid_guidance.line_stats import offset_statistics


@dataclass(frozen=True)
class LineStats:
    """The paper's statistics of one line's signed cross-track error (metres)."""

    n: int
    range: float
    min: float
    max: float
    mean: float
    sd: float
    rmse: float

    def as_dict(self) -> dict:
        return {
            "n": self.n,
            "range": self.range,
            "min": self.min,
            "max": self.max,
            "mean": self.mean,
            "sd": self.sd,
            "rmse": self.rmse,
        }


def line_stats(e) -> LineStats:
    """Range, min, max, mean, SD (1/n) and RMSE (1/n) of signed offsets ``e``
    (``morvarid_guidance.line_stats.offset_statistics``); non-finite offsets dropped."""
    e = np.asarray(e, dtype=float).ravel()
    return LineStats(**offset_statistics(e[np.isfinite(e)]))


@dataclass(frozen=True)
class ErrorSummary:
    """Mean, RMS and largest magnitude of an error series (EKF vs ground truth)."""

    n: int
    mean: float
    rms: float
    max_abs: float

    def as_dict(self) -> dict:
        return {"n": self.n, "mean": self.mean, "rms": self.rms, "max_abs": self.max_abs}


def error_summary(err) -> ErrorSummary:
    err = np.asarray(err, dtype=float)
    err = err[np.isfinite(err)]
    if err.size == 0:
        nan = float("nan")
        return ErrorSummary(0, nan, nan, nan)
    return ErrorSummary(
        int(err.size),
        float(err.mean()),
        float(np.sqrt(np.mean(err * err))),
        float(np.max(np.abs(err))),
    )


# ---------------------------------------------------------------------------------------
# Lines
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SurveyLine:
    """One straight survey line of the plan (ENU metres)."""

    index: int
    start: tuple[float, float]
    end: tuple[float, float]
    direction: str = ""

    @property
    def length(self) -> float:
        return math.hypot(self.end[0] - self.start[0], self.end[1] - self.start[1])

    @property
    def heading(self) -> float:
        """Direction of travel, rad ENU (0 = East, CCW +)."""
        return math.atan2(self.end[1] - self.start[1], self.end[0] - self.start[0])

    @property
    def label(self) -> str:
        return self.direction or direction_label(self.heading)


def direction_label(heading: float) -> str:
    """Compass direction of travel for an ENU heading: W->E, SW->NE, S->N, ..."""
    names = ["W->E", "SW->NE", "S->N", "SE->NW", "E->W", "NE->SW", "N->S", "NW->SE"]
    k = int(round((heading % (2 * math.pi)) / (math.pi / 4))) % 8
    return names[k]


def lines_from_plan(plan: dict) -> list[SurveyLine]:
    """Survey lines of a ``morvarid.plan/1`` document (``docs/interfaces.md``).

    The ``line`` segments' first/last point indices give each line's extent when
    present (the points actually flown); otherwise the ``lines`` start/end.
    """
    points = plan.get("points") or []
    by_index: dict[int, SurveyLine] = {}
    for ln in plan.get("lines") or []:
        idx = int(ln["index"])
        by_index[idx] = SurveyLine(
            idx,
            (float(ln["start"][0]), float(ln["start"][1])),
            (float(ln["end"][0]), float(ln["end"][1])),
            str(ln.get("direction", "")),
        )
    for seg in plan.get("segments") or []:
        if seg.get("kind") != "line" or seg.get("line") is None:
            continue
        idx = int(seg["line"])
        first, last = int(seg["first"]), int(seg["last"])
        if not (0 <= first < last < len(points)):
            continue
        old = by_index.get(idx)
        by_index[idx] = SurveyLine(
            idx,
            (float(points[first][0]), float(points[first][1])),
            (float(points[last][0]), float(points[last][1])),
            old.direction if old else "",
        )
    return [by_index[k] for k in sorted(by_index)]


def lines_from_path(points, min_length: float = 20.0, angle_tol_deg: float = 0.5):
    """Straight runs of a planned path (``mission/path`` poses) taken as survey lines.

    Consecutive legs whose direction stays within ``angle_tol_deg`` of the run's first
    leg are merged; runs at least ``min_length`` long are lines, the rest (turns,
    short connectors) are left out. Used when the bag has no ``mission/plan``. The
    tolerance is below the first leg of a turn (half its chord angle: 2.3 deg for the
    planner's 1 m points on a 12.5 m radius), above the path's rounding (0.01 deg).
    """
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    if len(pts) < 2:
        return []
    legs = np.diff(pts, axis=0)
    keep = np.hypot(legs[:, 0], legs[:, 1]) > 1e-9
    pts = np.vstack([pts[0], pts[1:][keep]])
    legs = np.diff(pts, axis=0)
    if len(legs) == 0:
        return []
    ang = np.arctan2(legs[:, 1], legs[:, 0])
    tol = math.radians(angle_tol_deg)
    runs = []
    first = 0
    for i in range(1, len(legs) + 1):
        if i == len(legs) or abs(wrap_pi(ang[i] - ang[first])) > tol:
            runs.append((first, i))  # legs first..i-1 -> points first..i
            first = i
    lines = []
    for a, b in runs:
        start, end = pts[a], pts[b]
        if math.hypot(*(end - start)) >= min_length:
            lines.append(
                SurveyLine(
                    len(lines), (float(start[0]), float(start[1])), (float(end[0]), float(end[1]))
                )
            )
    return lines


def along_cross(xy, line: SurveyLine):
    """Along-track s and signed cross-track e (+ to port) of positions ``xy`` (N x 2)."""
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    sx, sy = line.start
    L = line.length
    if L <= 0:
        raise ValueError(f"line {line.index} has zero length")
    tx, ty = (line.end[0] - sx) / L, (line.end[1] - sy) / L
    dx, dy = xy[:, 0] - sx, xy[:, 1] - sy
    return dx * tx + dy * ty, tx * dy - ty * dx


def select_on_line(
    xy,
    course,
    line: SurveyLine,
    lead_in: float = 10.0,
    lead_out: float = 0.0,
    corridor: float = 10.0,
    heading_tol: float = math.radians(45.0),
):
    """Mask of samples that belong to the straight part of ``line`` (turns excluded).

    ``course`` is the boat's course over ground (rad ENU) per sample, or None to skip
    the direction test.
    """
    s, e = along_cross(xy, line)
    mask = (s >= lead_in) & (s <= line.length - lead_out) & (np.abs(e) <= corridor)
    if course is not None:
        dpsi = np.abs(wrap_pi(np.asarray(course, dtype=float) - line.heading))
        mask &= dpsi <= heading_tol
    return mask


def course_over_ground(psi, u=None, v=None, min_speed: float = 0.1):
    """Course (rad ENU) from heading and body velocities: psi + atan2(v, u).

    Falls back to the heading where the speed is below ``min_speed`` or u/v are absent.
    """
    psi = np.asarray(psi, dtype=float)
    if u is None or v is None:
        return psi
    u = np.asarray(u, dtype=float)
    v = np.asarray(v, dtype=float)
    crab = np.where(np.hypot(u, v) >= min_speed, np.arctan2(v, u), 0.0)
    return wrap_pi(psi + crab)


# ---------------------------------------------------------------------------------------
# Time alignment
# ---------------------------------------------------------------------------------------
def interp_aligned(t_src, y_src, t_query, max_gap: float = 0.5):
    """Linear interpolation of ``y_src(t_src)`` at ``t_query``, and a validity mask.

    A query is valid when it lies inside the source time span and its bracketing source
    samples are at most ``max_gap`` seconds apart (no interpolation across dropouts).
    """
    t_src = np.asarray(t_src, dtype=float)
    y_src = np.asarray(y_src, dtype=float)
    t_query = np.asarray(t_query, dtype=float)
    if t_src.size < 2:
        return np.full(t_query.shape, np.nan), np.zeros(t_query.shape, dtype=bool)
    order = np.argsort(t_src, kind="stable")
    t_src, y_src = t_src[order], y_src[order]
    y = np.interp(t_query, t_src, y_src)
    idx = np.searchsorted(t_src, t_query, side="left")
    idx = np.clip(idx, 1, t_src.size - 1)
    gap = t_src[idx] - t_src[idx - 1]
    valid = (t_query >= t_src[0]) & (t_query <= t_src[-1]) & (gap <= max_gap)
    y = np.where(valid, y, np.nan)
    return y, valid


def interp_angle(t_src, a_src, t_query, max_gap: float = 0.5):
    """``interp_aligned`` for angles: interpolates the unwrapped angle, re-wraps."""
    t_src = np.asarray(t_src, dtype=float)
    order = np.argsort(t_src, kind="stable")
    un = np.unwrap(np.asarray(a_src, dtype=float)[order])
    y, valid = interp_aligned(t_src[order], un, t_query, max_gap)
    return np.where(valid, wrap_pi(y), np.nan), valid
