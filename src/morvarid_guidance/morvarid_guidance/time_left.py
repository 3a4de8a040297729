"""Time left of a survey: the remaining path at the planned speeds, paced, smoothed.

Design notes: ``docs/design/guidance.md``, section ``morvarid_guidance.time_left``.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np


def time_table(s: np.ndarray, speed: np.ndarray, floor: float = 0.05) -> np.ndarray:
    """Planned seconds from each vertex to the last one (speeds below ``floor`` raised)."""
    s = np.asarray(s, float)
    u = np.maximum(np.asarray(speed, float), floor)
    if s.shape != u.shape or s.ndim != 1 or len(s) < 1:
        raise ValueError("s and speed must be 1-D arrays of the same length")
    dt = np.diff(s) / (0.5 * (u[:-1] + u[1:]))
    out = np.zeros(len(s))
    out[:-1] = np.cumsum(dt[::-1])[::-1]
    return out


def planned_left(table: np.ndarray, index: int, t: float) -> float:
    """Planned time left from a point ``t`` (0..1) along piece ``index``."""
    i = min(max(int(index), 0), len(table) - 2)
    t = min(max(float(t), 0.0), 1.0)
    return float(table[i + 1] + (1.0 - t) * (table[i] - table[i + 1]))


class TimeLeft:
    """Smoothed time left (see the module docstring)."""

    def __init__(
        self,
        window: float = 300.0,
        tau: float = 20.0,
        min_planned: float = 20.0,
        pace_bounds: tuple[float, float] = (0.5, 4.0),
        max_samples: int = 4096,
        stall: float = 10.0,
    ):
        if window <= 0 or tau <= 0 or min_planned <= 0 or stall <= 0:
            raise ValueError("window, tau, min_planned and stall must be > 0")
        self.stall = float(stall)
        if not 0 < pace_bounds[0] <= 1.0 <= pace_bounds[1]:
            raise ValueError("pace_bounds must bracket 1")
        self.window = float(window)
        self.tau = float(tau)
        self.min_planned = float(min_planned)
        self.pace_bounds = (float(pace_bounds[0]), float(pace_bounds[1]))
        # (t, planned) samples over the window, at most one per second, bounded
        self._samples: deque[tuple[float, float]] = deque(maxlen=max_samples)
        self.reset()

    def reset(self) -> None:
        self._samples.clear()
        self.pace = 1.0
        self.estimate: float | None = None
        self._t: float | None = None
        self._planned: float | None = None
        self._progress_t: float | None = None  # when the planned time left last fell

    def _measured_pace(self, t: float, planned: float) -> float | None:
        s = self._samples
        while len(s) > 2 and t - s[1][0] >= self.window:
            s.popleft()
        if not s:
            return None
        t0, p0 = s[0]
        made = p0 - planned
        if made < self.min_planned or t - t0 <= 0:
            return None
        lo, hi = self.pace_bounds
        return min(hi, max(lo, (t - t0) / made))

    def update(self, t: float, planned: float) -> float:
        """The estimate at time ``t`` with ``planned`` s of planned time left."""
        t, planned = float(t), max(0.0, float(planned))
        if not (math.isfinite(t) and math.isfinite(planned)):
            return self.estimate if self.estimate is not None else planned
        if self._t is None or t < self._t:  # first call, or the clock went back: restart
            self.reset()
            self._t, self._planned, self._progress_t = t, planned, t
            self._samples.append((t, planned))
            self.estimate = planned
            return planned
        dt = t - self._t
        if not self._samples or t - self._samples[-1][0] >= 1.0:
            self._samples.append((t, planned))
        measured = self._measured_pace(t, planned)
        a = dt / (self.tau + dt) if dt > 0 else 0.0
        if measured is not None:
            self.pace += a * (measured - self.pace)
        cand = planned * self.pace
        if planned < self._planned:
            self._progress_t = t
        if t - self._progress_t < self.stall:  # progressing: the estimate may only fall
            cand = min(self.estimate, cand)
        if planned <= 0.0:
            cand = 0.0
        self.estimate = max(0.0, cand)
        self._t, self._planned = t, planned
        return self.estimate
