"""The graph's contract: every topic (name, type, QoS class, latched), frames, datum.

Pure (no rclpy): the nodes, the recorder, the player, the replay and the report all read
their topic names from here, and ``docs/interfaces.md``'s topic table is generated from
``TOPICS`` (``python -m morvarid_common.contract --markdown``; a test fails when the two
drift). Names are relative, so a namespace such as ``/morvarid`` works. The rclpy
profiles of the QoS classes are built once in ``morvarid_common.qos``.

Frames and units follow REP-103/105: ``map`` is the local ENU plane about the datum,
``base_link`` the FLU body; yaw 0 = East, counter-clockwise positive; SI units.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

# ----------------------------------------------------------------------------- frames
MAP_FRAME = "map"
BASE_FRAME = "base_link"

# Map origin when neither the mission nor the parameters give one: the paper's Caspian
# start (lat deg, lon deg, ellipsoidal alt m).
DEFAULT_DATUM = (36.856451, 53.369, 0.0)

# ------------------------------------------------------------------------- QoS classes
SENSOR = "sensor"  # best effort, volatile, depth 5 (rclpy qos_profile_sensor_data)
RELIABLE = "reliable"  # reliable, volatile, keep last ``depth``
LATCHED = "latched"  # reliable, transient local, depth 1
CLOCK = "clock"  # reliable, volatile, depth 10 (/clock as rosbag2 and the sim offer it)
QOS_CLASSES = (SENSOR, RELIABLE, LATCHED, CLOCK)

# ---------------------------------------------------------------------------- topics
GNSS_FIX = "gnss/fix"
GNSS_VEL = "gnss/vel"
GNSS_TIME_REFERENCE = "gnss/time_reference"
GNSS_NMEA = "gnss/nmea"
COMPASS_HEADING = "compass/heading"
COMPASS_NMEA = "compass/nmea"
IMU_DATA = "imu/data"
IMU_RAW = "imu/raw"
SONAR_TRANSDUCERS = ("port", "center", "stbd")


def sonar_depth(transducer: str) -> str:
    """``sonar/<transducer>/depth`` (the sonar driver's ``names``: port, center, stbd)."""
    return f"sonar/{transducer}/depth"


SONAR_DEPTH = {name: sonar_depth(name) for name in SONAR_TRANSDUCERS}
SONAR_WATER_TEMPERATURE = "sonar/water_temperature"
SONAR_NMEA = "sonar/nmea"
FIELD_NMEA = "field/nmea"  # ingested logs: sentences no driver reads, kept raw
BATTERY = "battery"
BOARD_PWM = "board/pwm"
BOARD_ESTOP = "board/estop"
BOARD_REQUEST = "board/request"
ODOMETRY = "odometry/filtered"
EKF_WATER_CURRENT = "ekf/water_current"
EKF_RESET = "ekf/reset"  # std_srvs/srv/Trigger service
MISSION_PATH = "mission/path"
MISSION_PLAN = "mission/plan"
MISSION_REQUEST = "mission/request"
MISSION_STATUS = "mission/status"
MISSION_PREVIEW = "mission/preview"
GUIDANCE_CMD_WRENCH = "guidance/cmd_wrench"
GUIDANCE_CROSS_TRACK_ERROR = "guidance/cross_track_error"
GUIDANCE_DESIRED_HEADING = "guidance/desired_heading"
GUIDANCE_PROGRESS = "guidance/progress"
THRUSTER_PORT = "thrusters/port/thrust"
THRUSTER_STBD = "thrusters/stbd/thrust"
CMD_SOURCES = ("manual", "rc", "gui")


def cmd(source: str) -> str:
    """``cmd/<source>``: a command source the mode arbiter selects (manual, rc, gui)."""
    return f"cmd/{source}"


CMD = {name: cmd(name) for name in CMD_SOURCES}
CMD_THRUST_SOURCES = (*CMD_SOURCES, "auto")


def cmd_thrust(source: str) -> str:
    """``cmd/<source>/thrust``: a thrust pair (port, stbd in x, y; N) given directly."""
    return f"cmd/{source}/thrust"


CMD_THRUST = {name: cmd_thrust(name) for name in CMD_THRUST_SOURCES}
CMD_GUI_THRUST = CMD_THRUST["gui"]
CONTROL_CMD_WRENCH = "control/cmd_wrench"
CONTROL_MODE = "control_mode"
CONTROL_STATUS = "control/status"
CONTROL_REQUEST = "control/request"
CONTROL_RESPONSE = "control/response"
SIM_GROUND_TRUTH = "sim/ground_truth"
SIM_BOARD_INPUT = "sim/board/input"
SIM_BOARD_THRUST = "sim/board/thrust"
SIM_BOARD_STATE = "sim/board/state"
CLOCK_TOPIC = "clock"
DIAGNOSTICS = "diagnostics"
BATHY_SOUNDINGS = "bathy/soundings"
BATHY_GRID = "bathy/grid"
BATHY_SHALLOW_WATER = "bathy/shallow_water"
LIDAR_SCAN = "lidar/scan"
ULTRASONIC_COUNT = 8


def ultrasonic(index: int) -> str:
    """``ultrasonic/range_<index>``: one of the ring's eight sensors (0 = bow, clockwise)."""
    return f"ultrasonic/range_{index}"  # a ROS name token must not start with a digit


ULTRASONIC_RANGES = tuple(ultrasonic(i) for i in range(ULTRASONIC_COUNT))
OBSTACLES = "obstacles"


@dataclass(frozen=True)
class Topic:
    """One topic of the graph: relative name, ROS type, QoS class and depth, who sends it."""

    name: str
    type: str  # "pkg/msg/Name"
    qos: str  # one of QOS_CLASSES (LATCHED means reliable + transient local)
    publisher: str
    depth: int = 10  # keep-last depth of RELIABLE (SENSOR 5, LATCHED 1, CLOCK 10)
    recorded: bool = True  # the recorder subscribes to it at start (bag.CONTRACT_TYPES)
    note: str = ""

    @property
    def latched(self) -> bool:
        return self.qos == LATCHED


_STRING = "std_msgs/msg/String"
_F64 = "std_msgs/msg/Float64"
_WRENCH = "geometry_msgs/msg/WrenchStamped"

TOPICS: tuple[Topic, ...] = (
    Topic(GNSS_FIX, "sensor_msgs/msg/NavSatFix", SENSOR, "gnss driver"),
    Topic(GNSS_VEL, "geometry_msgs/msg/TwistWithCovarianceStamped", SENSOR, "gnss driver",
          note="ENU velocity over ground"),
    Topic(GNSS_TIME_REFERENCE, "sensor_msgs/msg/TimeReference", SENSOR, "gnss driver"),
    Topic(GNSS_NMEA, _STRING, RELIABLE, "gnss driver", depth=100,
          note="raw sentences; bag log time = receive time"),
    Topic(COMPASS_HEADING, "sensor_msgs/msg/Imu", SENSOR, "compass driver",
          note="orientation only; other covariances[0] = -1"),
    Topic(COMPASS_NMEA, _STRING, RELIABLE, "compass driver", depth=100),
    Topic(IMU_DATA, "sensor_msgs/msg/Imu", SENSOR, "imu driver"),
    Topic(IMU_RAW, _STRING, RELIABLE, "imu driver", depth=100),
    *(
        Topic(SONAR_DEPTH[n], "sensor_msgs/msg/Range", SENSOR, "sonar driver")
        for n in SONAR_TRANSDUCERS
    ),
    Topic(SONAR_WATER_TEMPERATURE, "sensor_msgs/msg/Temperature", SENSOR, "sonar driver"),
    Topic(SONAR_NMEA, _STRING, RELIABLE, "sonar driver", depth=100),
    Topic(FIELD_NMEA, _STRING, RELIABLE, "morvarid ingest", depth=100,
          note="AIS, wind, proprietary and unknown sentences of a field log, raw"),
    Topic(BATTERY, "sensor_msgs/msg/BatteryState", SENSOR, "board driver or sim"),
    Topic(BOARD_PWM, "geometry_msgs/msg/Vector3Stamped", RELIABLE, "board driver",
          recorded=False),
    Topic(BOARD_ESTOP, "std_msgs/msg/Bool", LATCHED, "board driver", recorded=False),
    Topic(BOARD_REQUEST, _STRING, RELIABLE, "operator tools", recorded=False),
    Topic(ODOMETRY, "nav_msgs/msg/Odometry", RELIABLE, "ekf",
          note="frame map, child base_link, twist in body"),
    Topic(EKF_WATER_CURRENT, "geometry_msgs/msg/TwistWithCovarianceStamped", RELIABLE, "ekf",
          note="only with the water-current states"),
    Topic(MISSION_PATH, "nav_msgs/msg/Path", LATCHED, "planner", note="frame map"),
    Topic(MISSION_PLAN, _STRING, LATCHED, "planner", note="morvarid.plan/1 JSON"),
    Topic(MISSION_REQUEST, _STRING, RELIABLE, "shore link", depth=5),
    Topic(MISSION_STATUS, _STRING, LATCHED, "planner"),
    Topic(MISSION_PREVIEW, _STRING, RELIABLE, "planner", note="a previewed plan, not run"),
    Topic(GUIDANCE_CMD_WRENCH, _WRENCH, RELIABLE, "guidance",
          note="force.x = tau_u, torque.z = tau_r"),
    Topic(GUIDANCE_CROSS_TRACK_ERROR, _F64, RELIABLE, "guidance"),
    Topic(GUIDANCE_DESIRED_HEADING, _F64, RELIABLE, "guidance"),
    Topic(GUIDANCE_PROGRESS, _STRING, RELIABLE, "guidance"),
    Topic(THRUSTER_PORT, _F64, RELIABLE, "mixer", note="N; the VRX convention"),
    Topic(THRUSTER_STBD, _F64, RELIABLE, "mixer", note="N; the VRX convention"),
    Topic(CMD["manual"], _WRENCH, RELIABLE, "board driver", recorded=False),
    Topic(CMD["rc"], _WRENCH, RELIABLE, "board driver", recorded=False),
    Topic(CMD["gui"], _WRENCH, RELIABLE, "shore link", recorded=False),
    *(
        Topic(CMD_THRUST[n], "geometry_msgs/msg/Vector3Stamped", RELIABLE,
              "shore link" if n == "gui" else "operator tools", recorded=False,
              note="x = T_port, y = T_stbd (N)")
        for n in CMD_THRUST_SOURCES
    ),
    Topic(CONTROL_CMD_WRENCH, _WRENCH, RELIABLE, "mode arbiter", recorded=False),
    Topic(CONTROL_MODE, _STRING, LATCHED, "mode arbiter", note="manual, rc, gui, auto"),
    Topic(CONTROL_STATUS, _STRING, LATCHED, "mode arbiter", recorded=False),
    Topic(CONTROL_REQUEST, _STRING, RELIABLE, "shore link", depth=20, recorded=False),
    Topic(CONTROL_RESPONSE, _STRING, RELIABLE, "mode arbiter", depth=20, recorded=False),
    Topic(SIM_GROUND_TRUTH, "nav_msgs/msg/Odometry", RELIABLE, "sim hull", depth=50,
          note="simulated"),
    Topic(SIM_BOARD_INPUT, _STRING, RELIABLE, "rc_cli", recorded=False, note="simulated"),
    Topic(SIM_BOARD_THRUST, "geometry_msgs/msg/Vector3Stamped", RELIABLE, "sim hull",
          depth=50, recorded=False, note="simulated"),
    Topic(SIM_BOARD_STATE, _STRING, LATCHED, "sim hull", recorded=False, note="simulated"),
    Topic(CLOCK_TOPIC, "rosgraph_msgs/msg/Clock", CLOCK, "sim hull or player",
          recorded=False, note="with use_sim_time"),
    Topic(DIAGNOSTICS, "diagnostic_msgs/msg/DiagnosticArray", RELIABLE, "every node"),
    Topic(BATHY_SOUNDINGS, "sensor_msgs/msg/PointCloud2", RELIABLE, "bathy node", depth=50,
          note="frame map; x, y, z = -depth, tvu95, thu95, flag (0 clean), sounder"),
    Topic(BATHY_GRID, "nav_msgs/msg/OccupancyGrid", LATCHED, "bathy node",
          note="mean depth per cell scaled 0..100 over depth_min..depth_max; -1 no data"),
    Topic(BATHY_SHALLOW_WATER, "std_msgs/msg/Bool", LATCHED, "bathy node",
          note="true: under-keel clearance below min_ukc + alarm_margin (the arbiter's failsafe)"),
    Topic(LIDAR_SCAN, "sensor_msgs/msg/LaserScan", SENSOR, "lidar driver or sim",
          note="frame lidar_link; 360 deg"),
    *(
        Topic(n, "sensor_msgs/msg/Range", SENSOR, "ultrasonic driver or sim",
              note="frame ultrasonic_<i>_link; ULTRASOUND")
        for n in ULTRASONIC_RANGES
    ),
    Topic(OBSTACLES, "sensor_msgs/msg/PointCloud2", RELIABLE, "obstacle node",
          note="frame map; tracks: x, y, z, radius, vx, vy, age, id (obstacles.TRACK_FIELDS)"),
)  # fmt: skip

BY_NAME: dict[str, Topic] = {t.name: t for t in TOPICS}
if len(BY_NAME) != len(TOPICS):  # pragma: no cover - a typo in the table above
    raise RuntimeError("contract: a topic name is listed twice")


def topic(name: str) -> Topic:
    """The contract entry of a relative name (a leading "/" is ignored); KeyError if none."""
    return BY_NAME[name.lstrip("/")]


def names(qos: str | None = None, recorded: bool | None = None) -> tuple[str, ...]:
    """Relative names in table order, optionally only one QoS class / the recorded ones."""
    return tuple(
        t.name
        for t in TOPICS
        if (qos is None or t.qos == qos) and (recorded is None or t.recorded == recorded)
    )


def types(recorded: bool | None = None) -> dict[str, str]:
    """{relative name: ROS type} in table order."""
    return {t.name: t.type for t in TOPICS if recorded is None or t.recorded == recorded}


_QOS_TEXT = {
    SENSOR: "sensor data",
    RELIABLE: "reliable",
    LATCHED: "reliable, transient local",
    CLOCK: "clock",
}


def markdown_table() -> str:
    """The topic table of ``docs/interfaces.md`` (generated; do not edit it there)."""
    rows = [
        "| topic | type | from | QoS | depth | recorded | note |",
        "|---|---|---|---|---|---|---|",
    ]
    for t in TOPICS:
        depth = {SENSOR: 5, LATCHED: 1}.get(t.qos, t.depth)
        rows.append(
            f"| {t.name} | {t.type} | {t.publisher} | {_QOS_TEXT[t.qos]} | {depth} "
            f"| {'yes' if t.recorded else 'no'} | {t.note} |"
        )
    return "\n".join(rows) + "\n"


TABLE_BEGIN = "<!-- topic table: generated by `python -m morvarid_common.contract --write` -->"
TABLE_END = "<!-- end of topic table -->"


def render_doc(text: str) -> str:
    """``text`` (docs/interfaces.md) with its topic table replaced by ``markdown_table``."""
    try:
        head, rest = text.split(TABLE_BEGIN, 1)
        _, tail = rest.split(TABLE_END, 1)
    except ValueError:
        raise ValueError(f"the document has no {TABLE_BEGIN!r} ... {TABLE_END!r} block") from None
    return f"{head}{TABLE_BEGIN}\n{markdown_table()}{TABLE_END}{tail}"


def main(argv=None) -> int:
    import argparse
    from pathlib import Path

    ap = argparse.ArgumentParser(description="The graph's topic contract.")
    ap.add_argument("--markdown", action="store_true", help="print the topic table")
    ap.add_argument("--write", metavar="DOC", help="regenerate the table in DOC in place")
    args = ap.parse_args(argv)
    if args.write:
        p = Path(args.write)
        p.write_text(render_doc(p.read_text()))
        return 0
    sys.stdout.write(markdown_table())
    return 0


if __name__ == "__main__":
    sys.exit(main())
