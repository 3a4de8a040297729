"""The speed-up a simulated run actually reaches, for the launcher's status line.

``SpeedupMeter.add(wall, sim)`` takes (wall clock s, sim time s) pairs, one per status
line (the sim time from the guidance's progress ``t``); ``achieved`` is the sim time
per wall second over the last ``window`` wall seconds. ``warning()`` returns a message
once when the run has stayed below ``fraction`` of the asked speed-up for a whole
window (the lockstep simulator then waits for the graph: results stay valid, the run
takes longer), and once more each time it falls behind again after having recovered.

Pure module; no rclpy.
"""

from __future__ import annotations

from collections import deque


class SpeedupMeter:
    def __init__(self, asked: float | None, window: float = 10.0, fraction: float = 0.9):
        self.asked = asked if asked and asked > 0 else None  # None: as fast as possible
        self.window = float(window)
        self.fraction = float(fraction)
        self._samples: deque[tuple[float, float]] = deque(maxlen=256)
        self.achieved: float | None = None
        self._slow = False

    def add(self, wall: float, sim: float | None) -> float | None:
        if sim is None:
            return self.achieved
        s = self._samples
        if s and sim < s[-1][1]:  # sim time went back (a new run of the simulator)
            s.clear()
        s.append((float(wall), float(sim)))
        while len(s) > 2 and wall - s[1][0] >= self.window:
            s.popleft()
        w0, t0 = s[0]
        if wall - w0 >= 0.5 * self.window:
            self.achieved = (sim - t0) / (wall - w0)
        return self.achieved

    def full_window(self) -> bool:
        s = self._samples
        return len(s) >= 2 and s[-1][0] - s[0][0] >= 0.95 * self.window

    def warning(self) -> str | None:
        if self.asked is None or self.achieved is None or not self.full_window():
            return None
        slow = self.achieved < self.fraction * self.asked
        if slow and not self._slow:
            self._slow = True
            return (
                f"WARNING: sim time runs at {self.achieved:.1f}x, below the {self.asked:g}x "
                "asked: the graph cannot keep up on this machine (the simulator waits for it; "
                "results are unchanged, the run takes longer)"
            )
        if not slow and self.achieved >= self.asked * min(1.0, self.fraction + 0.05):
            self._slow = False
        return None

    def label(self) -> str | None:
        if self.achieved is None:
            return None
        asked = f"{self.asked:g}x" if self.asked else "max"
        return f"x{self.achieved:4.1f} of {asked}"
