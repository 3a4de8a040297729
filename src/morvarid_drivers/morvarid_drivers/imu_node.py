"""imu_node: IMU over serial ($VNYMR or $PASHR) -> imu/data (sensor_msgs/Imu, REP-145).

Publishes ``imu/data`` (orientation of FLU base axes in ENU, angular velocity and
specific force in FLU; unmeasured parts covariance[0] = -1), ``imu/raw``
(std_msgs/String, the sentences as received) and ``diagnostics``. Parameters:
``imu.ImuConfig``; the protocols and frame conversions are documented in ``imu.py``.
"""

from __future__ import annotations

from morvarid_common import contract
from morvarid_common.config import declare_config
from morvarid_common.runner import run_node
from sensor_msgs.msg import Imu
from std_msgs.msg import String

from . import imu
from .core import DriverCore
from .driver_node import RAW_QOS, SENSOR_QOS, SerialDriverNode


class ImuNode(SerialDriverNode):
    def __init__(self, node_name: str = "imu", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, imu.ImuConfig)
        self.outputs[contract.IMU_DATA] = self.create_publisher(Imu, contract.IMU_DATA, SENSOR_QOS)
        raw = self.create_publisher(String, contract.IMU_RAW, RAW_QOS)
        core = DriverCore(imu.ImuMapper(cfg), imu.SUPPORTED, cfg)
        self.add_input("imu", cfg.port, cfg.frame_id, core, cfg, raw)
        self.start_inputs()


def main(args=None) -> int:
    return run_node(ImuNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
