"""compass_node: heading sensor over serial -> compass/heading (sensor_msgs/Imu).

Publishes ``compass/heading`` (sensor_msgs/Imu: ENU orientation from the heading, roll
and pitch with a huge variance; angular_velocity.z from a recent ROT, else REP-145
covariance[0] = -1; linear acceleration always -1), ``compass/nmea`` (std_msgs/String)
and ``diagnostics``. Parameters: ``compass.CompassConfig``; rules in ``compass.py``.
"""

from __future__ import annotations

from morvarid_common import contract
from morvarid_common.config import declare_config
from morvarid_common.runner import run_node
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from . import compass
from .core import DriverCore
from .driver_node import RAW_QOS, SENSOR_QOS, SerialDriverNode


class CompassNode(SerialDriverNode):
    def __init__(self, node_name: str = "compass", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, compass.CompassConfig)
        self.outputs[contract.COMPASS_HEADING] = self.create_publisher(
            Imu, contract.COMPASS_HEADING, SENSOR_QOS
        )
        raw = self.create_publisher(String, contract.COMPASS_NMEA, RAW_QOS)
        core = DriverCore(compass.CompassMapper(cfg), compass.SUPPORTED, cfg)
        self.add_input("compass", cfg.port, cfg.frame_id, core, cfg, raw)
        self.start_inputs()


def main(args=None) -> int:
    return run_node(CompassNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
