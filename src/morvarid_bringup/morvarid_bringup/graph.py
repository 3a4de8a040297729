"""The launcher's window on the ROS graph: node names, /clock, guidance progress."""

from __future__ import annotations

import json


class GraphWatcher:
    """A private rclpy context on the run's domain with one small observer node."""

    def __init__(self, domain_id: int, ns: str = ""):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import qos_profile_sensor_data
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock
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
        from morvarid_common.runner import executor_kind

        if executor_kind() == "events":  # as the nodes: a fraction of the CPU per message
            from rclpy.experimental import EventsExecutor

            self._exec = EventsExecutor(context=self._ctx)
        else:
            self._exec = SingleThreadedExecutor(context=self._ctx)
        self._exec.add_node(self._node)
        self.clock: float | None = None
        self.progress: dict | None = None
        self._node.create_subscription(Clock, "/clock", self._on_clock, qos_profile_sensor_data)
        self._node.create_subscription(String, "guidance/progress", self._on_progress, 10)

    def _on_clock(self, msg) -> None:
        self.clock = msg.clock.sec + msg.clock.nanosec * 1e-9

    def _on_progress(self, msg) -> None:
        try:
            data = json.loads(msg.data)
        except ValueError:
            return
        if isinstance(data, dict):
            self.progress = data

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
