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

from . import ros_convert, sonar
from .core import DriverCore
from .driver_node import RAW_QOS, SENSOR_QOS, SerialDriverNode
from .framing import tag_block


class SonarNode(SerialDriverNode):
    def __init__(self, node_name: str = "sonar", **kwargs):
        super().__init__(node_name, **kwargs)
        self.cfg = cfg = declare_config(self, sonar.SonarConfig)
        raw = self.create_publisher(String, contract.SONAR_NMEA, RAW_QOS)
        self.temp_pub = self.create_publisher(
            Temperature, contract.SONAR_WATER_TEMPERATURE, SENSOR_QOS
        )
        self.depth_pubs = {}
        for i, (name, url) in enumerate(zip(cfg.names, cfg.ports, strict=True)):
            self.depth_pubs[name] = self.create_publisher(
                Range, contract.sonar_depth(name), SENSOR_QOS
            )
            mapper = sonar.SonarMapper(cfg, name, cfg.offset(i))
            core = DriverCore(mapper, sonar.SUPPORTED, cfg)
            self.add_input(name, url, cfg.frame_id(i), core, cfg, raw, tag=tag_block(name))
        self.start_inputs()

    def publish_output(self, inp, out, stamp: float) -> None:
        cfg = self.cfg
        if isinstance(out, sonar.Depth):
            msg = ros_convert.range_msg(
                out, stamp, inp.frame_id, cfg.field_of_view, cfg.min_range, cfg.max_range
            )
            self.depth_pubs[out.name].publish(msg)
        elif isinstance(out, sonar.WaterTemperature):
            self.temp_pub.publish(ros_convert.temperature(out, stamp, inp.frame_id))


def main(args=None) -> int:
    return run_node(SonarNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
