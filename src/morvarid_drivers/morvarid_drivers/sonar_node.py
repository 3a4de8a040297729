"""sonar_node: the boat's three echo sounders (named inputs) -> sonar/<name>/depth.

One node reads every sounder in ``names``/``ports`` (one reader thread each) and
publishes ``sonar/<name>/depth`` (sensor_msgs/Range, depth below transducer + the
sounder's offset), ``sonar/water_temperature`` (sensor_msgs/Temperature, from whichever
sounder sends MTW; frame_id tells which), ``sonar/nmea`` (std_msgs/String: each
sentence prefixed with an NMEA 4.10 TAG block ``\\s:<name>*hh\\`` naming its sounder,
so a bag can be re-parsed per sounder) and ``diagnostics`` (one status per sounder).
Parameters: ``sonar.SonarConfig``; rules in ``sonar.py``.
"""

from __future__ import annotations

from morvarid_common import contract
from morvarid_common.config import declare_config
from morvarid_common.runner import run_node
from sensor_msgs.msg import Range, Temperature
from std_msgs.msg import String

from . import sonar
from .core import DriverCore
from .driver_node import RAW_QOS, SENSOR_QOS, SerialDriverNode
from .framing import tag_block


class SonarNode(SerialDriverNode):
    def __init__(self, node_name: str = "sonar", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, sonar.SonarConfig)
        raw = self.create_publisher(String, contract.SONAR_NMEA, RAW_QOS)
        self.outputs[contract.SONAR_WATER_TEMPERATURE] = self.create_publisher(
            Temperature, contract.SONAR_WATER_TEMPERATURE, SENSOR_QOS
        )
        for i, (name, url) in enumerate(zip(cfg.names, cfg.ports, strict=True)):
            topic = contract.sonar_depth(name)
            self.outputs[topic] = self.create_publisher(Range, topic, SENSOR_QOS)
            mapper = sonar.SonarMapper(cfg, name, cfg.offset(i))
            core = DriverCore(mapper, sonar.SUPPORTED, cfg)
            self.add_input(name, url, cfg.frame_id(i), core, cfg, raw, tag=tag_block(name))
        self.start_inputs()


def main(args=None) -> int:
    return run_node(SonarNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
