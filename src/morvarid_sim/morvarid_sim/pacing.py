"""Wall-clock pacing of the simulator (the one place wall time is legitimate).

With ``use_sim_time`` the simulator *is* the clock: it must not pace itself on the
``clock`` topic it publishes. ``Pacer`` tells the node how many fixed steps are due so
that sim time tracks ``speedup`` x the monotonic wall clock (``time.monotonic``,
injectable for tests). The steps themselves are fixed-size, so the speed-up changes
only when results come out in wall time, never the results.

- ``speedup > 0``: steps due = floor((now - anchor) * speedup / dt) - steps since the
  anchor. If the machine falls behind by more than ``max_lag`` wall seconds the anchor
  is moved (``lag_resets`` counts it) instead of bursting to catch up.
- ``speedup == 0``: as fast as possible; the caller runs batches until ``over_budget``.
"""

from __future__ import annotations

import time
from collections.abc import Callable


class Pacer:
    def __init__(
        self,
        speedup: float,
        dt: float,
        clock: Callable[[], float] = time.monotonic,
        max_lag: float = 0.5,
        budget: float = 0.02,
    ):
        if speedup < 0 or dt <= 0:
            raise ValueError("need speedup >= 0 and dt > 0")
        self.speedup = float(speedup)
        self.dt = float(dt)
        self.clock = clock
        self.max_lag = float(max_lag)
        self.budget = float(budget)
        self.lag_resets = 0
        self._anchor_wall = clock()
        self._anchor_steps = 0
        self._start_wall = self._anchor_wall
        self._tick_end = 0.0
        self._rate_wall = self._anchor_wall
        self._rate_steps = 0
        self.achieved = 0.0  # sim s per wall s over the last >= 1 s window

    def due(self, steps_done: int) -> int:
        """Steps to run now (``steps_done`` = total steps so far); starts a tick budget."""
        now = self.clock()
        self._tick_end = now + self.budget
        if self.speedup == 0:
            return 1 << 30
        elapsed_steps = (now - self._anchor_wall) * self.speedup / self.dt
        target = int(elapsed_steps + 1e-6) + self._anchor_steps  # 1e-6: float rounding
        behind = target - steps_done
        if behind * self.dt / self.speedup > self.max_lag:
            self.lag_resets += 1
            self._anchor_wall, self._anchor_steps = now, steps_done
            return 0
        return max(0, behind)

    def over_budget(self) -> bool:
        """True once the current tick has used its wall-time budget."""
        return self.clock() >= self._tick_end

    def update_rate(self, steps_done: int) -> float:
        """Refresh and return the achieved speed-up (sim s / wall s, >= 1 s windows)."""
        now = self.clock()
        if now - self._rate_wall >= 1.0:
            self.achieved = (steps_done - self._rate_steps) * self.dt / (now - self._rate_wall)
            self._rate_wall, self._rate_steps = now, steps_done
        return self.achieved

    def timer_period(self, tick_sim: float = 0.02) -> float:
        """A sensible wall period for the node's pacing timer.

        One tick per ``tick_sim`` of sim time (at least one step): 20 ms is the sim
        profile's clock period and the IMU's, the finest time any other node sees, so
        running two 10 ms steps per tick at real time changes nothing downstream and
        halves the timer wake-ups; never shorter than 5 ms nor longer than 20 ms wall.
        """
        if self.speedup == 0:
            return 0.001
        p = max(self.dt, tick_sim) / self.speedup
        return min(p, 0.02) if p >= 0.005 else 0.005
