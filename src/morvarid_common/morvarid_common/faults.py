"""Dispatch errors the runner survives, counted per node, within a bounded budget (pure).

The runner (``morvarid_common.runner``) keeps spinning after an exception the executor
raised for an entity that was being destroyed (rclpy's ``InvalidHandle``: an event of a
destroyed subscription still queued in the EventsExecutor, issue 21); that is safe, the
entity is gone. It records each one here: ``DiagnosticsTimer`` reports a node's count on
``/diagnostics`` (status ``<node>: executor``), and ``FaultBudget`` ends the process with
an error when they come as a storm (more than ``limit`` within ``window`` seconds), which
is no longer a race but a bug.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

ANY_NODE = ""  # a fault whose node is not known counts for every node of the process


@dataclass
class FaultBudget:
    """At most ``limit`` faults within any ``window`` seconds (of a monotonic clock)."""

    limit: int = 10
    window: float = 10.0
    _times: deque = field(default_factory=deque)

    def __post_init__(self) -> None:
        if self.limit < 1 or self.window <= 0:
            raise ValueError("fault budget: limit must be >= 1 and window > 0")

    def record(self, t: float) -> bool:
        """Count a fault at time ``t``; False when the budget is exceeded."""
        self._times.append(t)
        while self._times and self._times[0] < t - self.window:
            self._times.popleft()
        return len(self._times) <= self.limit


@dataclass
class FaultLog:
    """Faults per node name: how many, and the last one's description."""

    counts: dict = field(default_factory=dict)
    last: dict = field(default_factory=dict)

    def record(self, node: str, description: str) -> None:
        self.counts[node] = self.counts.get(node, 0) + 1
        self.last[node] = description

    def for_node(self, node: str) -> tuple[int, str]:
        """The faults of ``node`` (its own and those of no known node)."""
        n = self.counts.get(node, 0) + (self.counts.get(ANY_NODE, 0) if node else 0)
        last = self.last.get(node) or self.last.get(ANY_NODE, "")
        return n, last

    def total(self) -> int:
        return sum(self.counts.values())


# the process's log: one runner per process
PROCESS_FAULTS = FaultLog()
