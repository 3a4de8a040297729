"""A 1 Hz diagnostics publisher for thin node adapters.

Each node keeps its counters in its pure layer and hands a status function to
``DiagnosticsTimer``; the timer turns the returned ``Status`` into a
diagnostic_msgs/DiagnosticArray on ``diagnostics`` with the node's hardware id. When
the runner survived executor dispatch errors for the node (``faults``), a second status
``<node>: executor`` (WARN, ``dispatch_errors``, ``last``) is added.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from . import contract

OK, WARN, ERROR, STALE = 0, 1, 2, 3


@dataclass
class Status:
    level: int = OK
    message: str = "ok"
    values: dict = field(default_factory=dict)
    name: str = ""


def executor_status(node_name: str) -> Status | None:
    """The runner's survived dispatch errors of this node (``faults``), if any."""
    from .faults import PROCESS_FAULTS

    n, last = PROCESS_FAULTS.for_node(node_name)
    if not n:
        return None
    return Status(
        WARN,
        f"{n} executor dispatch errors skipped (entity being destroyed)",
        {"dispatch_errors": n, "last": last},
        name="executor",
    )


class DiagnosticsTimer:
    """Publish ``status_fn()`` (a Status or a list of them) on ``diagnostics``."""

    def __init__(self, node, status_fn, period: float = 1.0, hardware_id: str = ""):
        from diagnostic_msgs.msg import DiagnosticArray

        self._node = node
        self._fn = status_fn
        self._hw = hardware_id or node.get_name()
        self._pub = node.create_publisher(DiagnosticArray, contract.DIAGNOSTICS, 10)
        self._timer = node.create_timer(period, self.publish)

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

        statuses = self._fn()
        if isinstance(statuses, Status):
            statuses = [statuses]
        faults = executor_status(self._node.get_name())
        if faults is not None:
            statuses = [*statuses, faults]
        msg = DiagnosticArray()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        for s in statuses:
            d = DiagnosticStatus()
            d.level = bytes([int(s.level)])
            d.name = f"{self._node.get_name()}: {s.name}" if s.name else self._node.get_name()
            d.message = s.message
            d.hardware_id = self._hw
            d.values = [KeyValue(key=str(k), value=str(v)) for k, v in s.values.items()]
            msg.status.append(d)
        self._pub.publish(msg)
