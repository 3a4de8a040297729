"""The thin rclpy adapter the four drivers share: ports, wake-up, raw topic, diagnostics.

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.driver_node``.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass

from morvarid_common import qos
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data

from . import ros_convert
from .core import DriverCore, LinkConfig, link_status
from .serial_io import PortEvent, SerialReader

SENSOR_QOS = qos_profile_sensor_data
RAW_QOS = qos.reliable(100)


@dataclass
class DriverInput:
    name: str
    url: str
    frame_id: str
    core: DriverCore
    reader: SerialReader
    raw_pub: object
    tag: str = ""  # NMEA 4.10 TAG block prepended to the raw sentences (sonar)
    level: int = -1
    unstamped: int = 0  # sentences received while ROS time was still 0 (not published)


class SerialDriverNode(Node):
    """Base class: subclasses declare their config (``self.cfg``), fill ``self.outputs``
    (relative topic -> publisher), call ``add_input`` per port, then ``start_inputs()``;
    outputs go out through ``ros_convert.messages``."""

    def __init__(self, node_name: str, **kwargs):
        super().__init__(node_name, **kwargs)
        self.inputs: list[DriverInput] = []
        self.outputs: dict = {}  # relative topic -> publisher (ros_convert.messages)
        self._link_cfg: LinkConfig | None = None
        self._drain_lock = threading.Lock()
        self._closed = False

    def now_sec(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def add_input(self, name, url, frame_id, core, cfg: LinkConfig, raw_pub, tag=""):
        reader = SerialReader(
            url,
            cfg.baud,
            clock=self.now_sec,
            wakeup=self._drain_from_reader,
            read_timeout=cfg.read_timeout,
            backoff_initial=cfg.reconnect_initial,
            backoff_max=cfg.reconnect_max,
            name=f"{self.get_name()}:{name}",
        )
        core.stats.first_t = self.now_sec()
        inp = DriverInput(name, url, frame_id, core, reader, raw_pub, tag)
        self.inputs.append(inp)
        self._link_cfg = cfg
        return inp

    def start_inputs(self) -> None:
        for inp in self.inputs:
            inp.reader.start()
        self._diag = DiagnosticsTimer(
            self, self._status, hardware_id=",".join(i.url for i in self.inputs)
        )

    def publish_output(self, inp: DriverInput, output, stamp: float) -> None:
        for topic, msg in ros_convert.messages(output, stamp, inp.frame_id, self.cfg):
            self.outputs[topic].publish(msg)

    def diagnostics_extra(self, inp: DriverInput) -> dict:
        fn = getattr(inp.core.mapper, "diagnostics", None)
        extra = fn() if callable(fn) else {}
        extra["unpublished_before_clock"] = inp.unstamped
        return extra

    def _drain_from_reader(self) -> None:
        """Wake-up of a reader thread: drain and publish there (errors logged, the
        thread goes on reading)."""
        try:
            self._drain()
        except Exception as exc:
            # the context shutting down under a publish (SIGINT) is the normal end
            if not self._closed and self.context.ok():
                self.get_logger().error(f"drain failed: {exc!r}")

    def _drain(self) -> None:
        with self._drain_lock:
            self._drain_locked()

    def _drain_locked(self) -> None:
        if self._closed:
            return
        log = self.get_logger()
        for inp in self.inputs:
            for t, item in inp.reader.drain():
                if isinstance(item, PortEvent):
                    if item.kind == "opened":
                        log.info(f"{inp.name}: {item.text}")
                        if item.opens > 1:
                            inp.core.link_reset()
                    else:
                        log.warning(f"{inp.name}: {item.text}")
                    continue
                frames, outputs = inp.core.feed_stamped(item, t)
                if t <= 0.0:
                    # use_sim_time before the first /clock: ROS time is 0, and a message
                    # stamped 0 would be wrong; parse (keeps counters and framing state)
                    # but do not publish, and count it
                    if frames and not inp.unstamped:
                        log.warning(f"{inp.name}: ROS time is 0 (no /clock yet): not publishing")
                    inp.unstamped += len(frames)
                    continue
                for f in frames:
                    inp.raw_pub.publish(ros_convert.raw(inp.tag + f.text))
                for o, stamp in outputs:
                    self.publish_output(inp, o, stamp)

    def _status(self):
        self._drain()
        now = self.now_sec()
        out = []
        log = self.get_logger()
        for inp in self.inputs:
            if not inp.core.stats.first_t and now > 0.0:
                inp.core.stats.first_t = now  # sim time: start counting at the first /clock
            st = link_status(
                inp.name,
                inp.core,
                inp.reader.state(),
                now,
                self._link_cfg,
                self.diagnostics_extra(inp),
            )
            if st.level != inp.level:
                text = f"{inp.name}: {st.message}"
                if st.level >= ERROR:
                    log.error(text)
                elif st.level == WARN:
                    log.warning(text)
                elif inp.level != -1 and st.level == OK:
                    log.info(text)
                inp.level = st.level
            out.append(st)
        return out

    def close(self) -> None:
        if self._closed:
            return
        with self._drain_lock:  # no reader thread is publishing from here on
            self._closed = True
        for inp in self.inputs:
            inp.reader.close()

    def destroy_node(self):
        self.close()
        return super().destroy_node()
