"""Per-line cross-track statistics (the paper's Table 3) and turn overshoot, pure numpy.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.line_stats``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .planner import Plan


@dataclass(frozen=True)
class LineStats:
    line: int  # 0-based survey line index
    direction: str
    n: int
    range: float
    min: float
    max: float
    mean: float
    sd: float
    rmse: float

    def as_dict(self) -> dict:
        return asdict(self)


def line_frame(plan: Plan, k: int):
    ln = plan.lines[k]
    d = np.array([math.cos(ln.heading), math.sin(ln.heading)])
    n = np.array([-d[1], d[0]])
    return np.asarray(ln.start, float), d, n, ln.length


def offsets(xy: np.ndarray, plan: Plan, k: int) -> tuple[np.ndarray, np.ndarray]:
    """(along, offset + to port) of positions ``xy`` (n, 2) relative to line k."""
    s, d, n, _ = line_frame(plan, k)
    rel = np.asarray(xy, float) - s[None, :]
    return rel @ d, rel @ n


def fixed_sign(plan: Plan, k: int) -> float:
    """+1 when line k's port side is the first line's port side, else -1."""
    _, _, n0, _ = line_frame(plan, 0)
    _, _, nk, _ = line_frame(plan, k)
    return 1.0 if float(n0 @ nk) >= 0 else -1.0


def line_statistics(
    xy: np.ndarray,
    plan: Plan,
    line_of_sample: np.ndarray | None = None,
    skip_start: float = 10.0,
    skip_end: float = 0.0,
    frame: str = "port",
) -> list[LineStats]:
    """Table 3 statistics per survey line (see the module docstring)."""
    if frame not in ("port", "fixed"):
        raise ValueError(f"frame must be 'port' or 'fixed', got {frame!r}")
    out = []
    half = 0.5 * plan.line_spacing if plan.line_spacing > 0 else np.inf
    for k, ln in enumerate(plan.lines):
        a, y = offsets(xy, plan, k)
        sel = (a >= skip_start) & (a <= ln.length - skip_end)
        if line_of_sample is not None:
            sel &= np.asarray(line_of_sample) == k
        else:
            sel &= np.abs(y) < half
        y = y[sel]
        if frame == "fixed":
            y = y * fixed_sign(plan, k)
        out.append(LineStats(k, ln.direction, **offset_statistics(y)))
    return out


def offset_statistics(y) -> dict:
    """n, range, min, max, mean, SD (1/n) and RMSE (1/n) of signed offsets ``y`` (NaN
    statistics when there are none): the paper's Table 3 columns, for every caller."""
    y = np.asarray(y, dtype=float).ravel()
    if y.size == 0:
        nan = float("nan")
        return dict(n=0, range=nan, min=nan, max=nan, mean=nan, sd=nan, rmse=nan)
    mean = float(y.mean())
    return dict(
        n=int(y.size),
        range=float(y.max() - y.min()),
        min=float(y.min()),
        max=float(y.max()),
        mean=mean,
        sd=float(np.sqrt(np.mean((y - mean) ** 2))),
        rmse=float(np.sqrt(np.mean(y**2))),
    )


def turn_overshoot(xy: np.ndarray, plan: Plan) -> list[float]:
    """How far (m, >= 0) the boat went beyond the next line in each turn.

    For the turn from line k to line k+1 the samples from the first one past line k's
    end to the first one past line k+1's end are taken in line k+1's frame; the
    overshoot is the largest offset beyond line k+1 on the side away from line k. For
    bulb turns (radius above spacing/2) the planned path itself goes beyond the next
    line, so only the samples once the boat is level with the turn's end (past the
    start of the lead-in) count.
    """
    xy = np.asarray(xy, float)
    res = []
    bulb = plan.turn_radius > 0.5 * plan.line_spacing + 1e-6
    lead_in = {
        s.line: float(np.hypot(*(plan.points[s.last] - plan.points[s.first])))
        for s in plan.segments
        if s.kind == "lead_in"
    }
    for k in range(len(plan.lines) - 1):
        a_k, y_k = offsets(xy, plan, k)
        on_k = np.flatnonzero(
            (np.abs(y_k) < 0.5 * plan.line_spacing) & (a_k > plan.lines[k].length)
        )
        if on_k.size == 0:
            res.append(float("nan"))
            continue
        i0 = int(on_k[0])
        a1, y1 = offsets(xy, plan, k + 1)
        past = np.flatnonzero((np.arange(len(xy)) > i0) & (a1 > plan.lines[k + 1].length))
        i1 = int(past[0]) if past.size else len(xy) - 1
        s0, _, n1, _ = line_frame(plan, k + 1)
        side_prev = 1.0 if float((np.asarray(plan.lines[k].end) - s0) @ n1) > 0 else -1.0
        window = slice(i0, i1 + 1)
        beyond = -side_prev * y1[window]
        if bulb:
            beyond = beyond[a1[window] >= -lead_in.get(k + 1, 0.0)]
        res.append(float(max(0.0, beyond.max())) if beyond.size else 0.0)
    return res


def format_table(stats: list[LineStats], title: str = "") -> str:
    """A Table 3 style text table."""
    lines = [title] if title else []
    lines.append(
        f"{'line':>4} {'dir':>5} {'n':>5} {'range':>7} {'min':>7} {'max':>7} "
        f"{'mean':>7} {'SD':>6} {'RMSE':>6}"
    )
    for s in stats:
        lines.append(
            f"{s.line + 1:>4} {s.direction:>5} {s.n:>5} {s.range:7.3f} {s.min:7.3f} "
            f"{s.max:7.3f} {s.mean:7.3f} {s.sd:6.3f} {s.rmse:6.3f}"
        )
    return "\n".join(lines)
