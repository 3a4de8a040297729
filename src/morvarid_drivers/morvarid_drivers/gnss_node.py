"""gnss_node: GNSS receiver over serial -> gnss/fix, gnss/vel, gnss/time_reference.

Publishes (relative names): ``gnss/fix`` (sensor_msgs/NavSatFix), ``gnss/vel``
(geometry_msgs/TwistWithCovarianceStamped, ENU velocity over ground),
``gnss/time_reference`` (sensor_msgs/TimeReference: UTC from ZDA/RMC/GGA, stamped with
the receive time), ``gnss/nmea`` (std_msgs/String, every sentence candidate as
received) and ``diagnostics``. Parameters: ``gnss.GnssConfig``; mapping rules in
``gnss.py``.
"""

from __future__ import annotations

from geometry_msgs.msg import TwistWithCovarianceStamped
from morvarid_common import contract
from morvarid_common.config import declare_config
from morvarid_common.runner import run_node
from sensor_msgs.msg import NavSatFix, TimeReference
from std_msgs.msg import String

from . import gnss
from .core import DriverCore
from .driver_node import RAW_QOS, SENSOR_QOS, SerialDriverNode


class GnssNode(SerialDriverNode):
    def __init__(self, node_name: str = "gnss", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, gnss.GnssConfig)
        for cls, topic in (
            (NavSatFix, contract.GNSS_FIX),
            (TwistWithCovarianceStamped, contract.GNSS_VEL),
            (TimeReference, contract.GNSS_TIME_REFERENCE),
        ):
            self.outputs[topic] = self.create_publisher(cls, topic, SENSOR_QOS)
        raw = self.create_publisher(String, contract.GNSS_NMEA, RAW_QOS)
        core = DriverCore(gnss.GnssMapper(cfg), gnss.SUPPORTED, cfg)
        self.add_input("gnss", cfg.port, cfg.frame_id, core, cfg, raw)
        self.start_inputs()


def main(args=None) -> int:
    return run_node(GnssNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
