"""The launcher's window on the ROS graph: node names, the guidance's progress, and the
``diagnostics`` and ``mission/status`` messages the status line's health comes from.

The run's clock for the status line comes from the progress messages (their ``t``, the
guidance's node time: sim time in simulation, 10 Hz), not from ``/clock``: a /clock
subscription woke the launcher 50 times a second for a number shown once a second.
"""

from __future__ import annotations

import json

from morvarid_common import contract


class GraphWatcher:
    """A private rclpy context on the run's domain with one small observer node."""

    def __init__(self, domain_id: int, ns: str = ""):
        import rclpy
        from rclpy.signals import SignalHandlerOptions
        from std_msgs.msg import String

        self._ctx = rclpy.context.Context()
        rclpy.init(
            context=self._ctx, domain_id=domain_id, signal_handler_options=SignalHandlerOptions.NO
        )
        self._node = rclpy.create_node(
            "morvarid_launcher",
            context=self._ctx,
            namespace=ns or None,
            enable_rosout=False,
            start_parameter_services=False,
        )
        from morvarid_common.runner import make_executor

        self._exec = make_executor(self._node, context=self._ctx)  # the nodes' executor
        self.clock: float | None = None
        self.progress: dict | None = None
        self._node.create_subscription(String, contract.GUIDANCE_PROGRESS, self._on_progress, 10)
        # the graph's health (health.GraphHealth): taken by the launcher after each spin
        from diagnostic_msgs.msg import DiagnosticArray
        from morvarid_common.qos import LATCHED as latched

        self._diagnostics: list = []
        self._mission_status: list[str] = []
        self._node.create_subscription(
            DiagnosticArray, contract.DIAGNOSTICS, self._diagnostics.append, 100
        )
        self._node.create_subscription(
            String, contract.MISSION_STATUS, lambda m: self._mission_status.append(m.data), latched
        )

    def _on_progress(self, msg) -> None:
        try:
            data = json.loads(msg.data)
        except ValueError:
            return
        if isinstance(data, dict):
            self.progress = data
            t = data.get("t")
            if isinstance(t, int | float) and t > 0.0:
                self.clock = float(t)

    def take_health(self) -> tuple[list, list[str]]:
        """The DiagnosticArray messages and mission/status texts received since last time."""
        diags, self._diagnostics[:] = list(self._diagnostics), []
        missions, self._mission_status[:] = list(self._mission_status), []
        return diags, missions

    def spin(self, seconds: float) -> None:
        self._exec.spin_once(timeout_sec=seconds)

    def node_names(self) -> set[str]:
        return {n for n, _ns in self._node.get_node_names_and_namespaces()}

    def close(self) -> None:
        import rclpy

        try:
            self._exec.shutdown()
            self._node.destroy_node()
        finally:
            rclpy.try_shutdown(context=self._ctx)
