"""sim_hull_node: the simulated Morvarid hull and its serial devices (thin ROS adapter).

Integrates ``engine.SimEngine`` (the 3-DOF hull of ``morvarid_model``) at a fixed step
from the thruster commands and writes the simulated devices' NMEA / $VNYMR byte streams
into pseudo-terminals (``ptys.DeviceSet``), as docs/interfaces.md specifies.

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.sim_hull_node``.
"""

from __future__ import annotations

import json
import math
import os
import tempfile

import numpy as np
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common import contract, qos
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from morvarid_common.timeutil import fill_stamp, stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import BatteryState, Imu, LaserScan, NavSatFix, NavSatStatus, Range
from std_msgs.msg import Float64, String

from . import board as sim_board
from .config import DEVICES, SimConfig
from .engine import SimEngine
from .lockstep import Lockstep
from .pacing import Pacer
from .ptys import DeviceSet
from .world import make_world


def resolve_run_dir(param_value: str) -> str:
    """``run_dir`` parameter, else $MORVARID_RUN_DIR, else a fresh temporary directory."""
    if param_value:
        return param_value
    env = os.environ.get("MORVARID_RUN_DIR", "")
    if env:
        return env
    return tempfile.mkdtemp(prefix="morvarid-sim-")


class SimHullNode(Node):
    def __init__(self, **kwargs):
        super().__init__("sim_hull", **kwargs)
        self.cfg = cfg = declare_config(self, SimConfig)
        self.use_sim_time = bool(self.get_parameter("use_sim_time").value)
        self.engine = SimEngine(cfg)
        self.run_dir = resolve_run_dir(cfg.run_dir)
        # thrust_source board: the simulated motor board on dev/board (board.py)
        self.board = (
            sim_board.BoardPort(sim_board.make_sim_board(cfg))
            if cfg.thrust_source == "board"
            else None
        )
        names = DEVICES + (("board",) if self.board else ())
        self.devices = DeviceSet(self.run_dir, names, cfg.device_symlinks)
        self._sync_presence()
        self._every_gt = cfg.every(cfg.ground_truth_rate)
        self._every_clock = cfg.every(cfg.clock_rate)
        self._every_batt = cfg.every(cfg.battery_rate)
        self._cmd = [0.0, 0.0]
        self._cmd_t = [-math.inf, -math.inf]
        self._cmd_stale = [True, True]
        self.counts = {"commands": 0, "bad_commands": 0, "command_timeouts": 0}
        reliable = qos.reliable(10)
        # deep enough for a tick's burst of ground truth at a high speed-up
        self._gt_pub = self.create_publisher(
            Odometry, contract.SIM_GROUND_TRUTH, qos.profile(contract.SIM_GROUND_TRUTH)
        )
        self._batt_pub = self.create_publisher(
            BatteryState, contract.BATTERY, qos_profile_sensor_data
        )
        self._clock_pub = (
            self.create_publisher(ClockMsg, contract.CLOCK_TOPIC, qos.CLOCK)
            if self.use_sim_time
            else None
        )
        self.create_subscription(
            Float64, contract.THRUSTER_PORT, lambda m: self._on_cmd(0, m), reliable
        )
        self.create_subscription(
            Float64, contract.THRUSTER_STBD, lambda m: self._on_cmd(1, m), reliable
        )
        if self.board is not None:
            self.create_subscription(String, contract.SIM_BOARD_INPUT, self._on_board_input, 10)
            # what the simulated board applies (simulated): thrust on change, state
            self._board_pub = self.create_publisher(Vector3Stamped, contract.SIM_BOARD_THRUST, 50)
            self._board_state_pub = self.create_publisher(
                String, contract.SIM_BOARD_STATE, qos.LATCHED
            )
            self._board_last = (None, None)
        self.world = make_world(cfg, self.engine.seabed)  # the obstacle sensors, or None
        if self.world is not None:
            self._setup_obstacle_sensors(cfg)
        self.lock: Lockstep | None = None
        if self.use_sim_time and cfg.lockstep:
            self._setup_lockstep(cfg)
        if self.use_sim_time:
            diag_period = cfg.speedup if cfg.speedup > 1 else (10.0 if cfg.speedup == 0 else 1.0)
        else:
            diag_period = 1.0
        self._diag = DiagnosticsTimer(self, self._status, period=diag_period)
        # as fast as possible: short ticks, so commands are taken in often
        self.pacer = Pacer(cfg.speedup, cfg.dt, budget=0.005 if cfg.speedup == 0 else 0.02)
        self._timer = self.create_timer(
            self.pacer.timer_period(), self._tick, clock=Clock(clock_type=ClockType.STEADY_TIME)
        )
        self.get_logger().info(
            f"simulated hull '{cfg.hull}' dt {cfg.dt} s speedup {cfg.speedup} "
            f"use_sim_time {self.use_sim_time}; devices in {self.run_dir}: "
            + ", ".join(f"{k}={v}" for k, v in self.devices.paths().items())
        )

    # ------------------------------------------------------------------ obstacle sensors
    def _setup_obstacle_sensors(self, cfg: SimConfig) -> None:
        """The simulated lidar and ultrasonic ring on the contract's topics and frames."""
        w = self.world
        self._every_lidar = cfg.every(cfg.lidar_rate)
        self._every_us = cfg.every(cfg.ultrasonic_rate)
        self._scan_pub = self.create_publisher(
            LaserScan, contract.LIDAR_SCAN, qos.profile(contract.LIDAR_SCAN)
        )
        names = contract.ULTRASONIC_RANGES[: len(w.ring.mounts)]
        self._us_pubs = [self.create_publisher(Range, n, qos.profile(n)) for n in names]
        self.get_logger().info(
            f"simulated lidar ({w.lidar_frame}) and {len(names)} ultrasonic sensors: "
            f"{len(w.obstacles)} obstacles from {cfg.obstacles_file}, shore at the draft "
            f"{w.shore.draft} m"
        )

    def _publish_obstacle_sensors(self, k: int) -> None:
        w, eng = self.world, self.engine
        pose = tuple(float(v) for v in eng.sim.state[:3])
        if k % self._every_lidar == 0:
            p = w.lidar.params
            msg = LaserScan(angle_min=p.angle_min, angle_increment=p.angle_increment,
                            range_min=p.range_min, range_max=p.range_max,
                            scan_time=1.0 / p.rate)  # fmt: skip
            msg.angle_max = p.angle_min + p.angle_increment * (p.beams - 1)
            self._stamp(msg.header.stamp)
            msg.header.frame_id = w.lidar_frame
            msg.ranges = w.lidar.scan(pose, w.obstacles, eng.t, w.shore).tolist()
            self._scan_pub.publish(msg)
            w.scans += 1
        if k % self._every_us == 0 and self._us_pubs:
            p = w.ring.params
            ranges = w.ring.ranges(pose, w.obstacles, eng.t, w.shore)
            for pub, frame, r in zip(self._us_pubs, w.ring_frames, ranges, strict=True):
                msg = Range(radiation_type=Range.ULTRASOUND, min_range=p.range_min,
                            max_range=p.range_max, range=float(r),
                            field_of_view=math.radians(p.field_of_view_deg))  # fmt: skip
                self._stamp(msg.header.stamp)
                msg.header.frame_id = frame
                pub.publish(msg)
            w.echoes += int(np.isfinite(ranges).sum())

    # ------------------------------------------------------------------ lockstep
    def _setup_lockstep(self, cfg: SimConfig) -> None:
        self.lock = Lockstep(
            lead=cfg.lockstep_lead,
            fix_lead=cfg.lockstep_fix_lead,
            timeout=cfg.lockstep_timeout,
            sensor_lead=cfg.lockstep_imu_lead,
            odometry_rate=cfg.lockstep_odometry_rate,
            compass_lead=cfg.lockstep_compass_lead,
        )
        if cfg.lockstep_compass_lead >= 0:
            self.create_subscription(
                Imu, contract.COMPASS_HEADING, self._on_compass, qos_profile_sensor_data
            )
        if cfg.lockstep_imu_lead > 0 or cfg.lockstep_odometry_rate > 0:
            self.create_subscription(Imu, contract.IMU_DATA, self._on_imu, qos_profile_sensor_data)
        self.create_subscription(
            NavSatFix, contract.GNSS_FIX, self._on_fix, qos_profile_sensor_data
        )
        self.create_subscription(
            WrenchStamped, contract.GUIDANCE_CMD_WRENCH, self._on_answer, qos.reliable(10)
        )
        self.create_subscription(String, contract.CONTROL_MODE, self._on_mode, qos.LATCHED)

    def _wake(self) -> None:
        """Step at once when the answer the lockstep waited for came."""
        if self.lock is not None and self.lock.holding:
            self._tick()

    def _on_fix(self, msg: NavSatFix) -> None:
        valid = msg.status.status >= NavSatStatus.STATUS_FIX and math.isfinite(msg.latitude)
        self.lock.on_fix(stamp_to_sec(msg.header.stamp), valid)
        self._wake()

    def _on_imu(self, msg: Imu) -> None:
        self.lock.on_sensor(stamp_to_sec(msg.header.stamp))
        self._wake()

    def _on_compass(self, msg: Imu) -> None:
        self.lock.on_compass(stamp_to_sec(msg.header.stamp))
        self._wake()

    def _on_answer(self, msg: WrenchStamped) -> None:
        self.lock.on_answer(stamp_to_sec(msg.header.stamp))
        self._wake()

    def _on_mode(self, msg: String) -> None:
        self.lock.set_mode(msg.data)

    # ------------------------------------------------------------------ inputs
    def _on_cmd(self, side: int, msg: Float64) -> None:
        v = float(msg.data)
        self.counts["commands"] += 1
        if not math.isfinite(v):
            self.counts["bad_commands"] += 1
            v = 0.0
        self._cmd[side] = v
        self._cmd_t[side] = self.engine.t
        if self.lock is not None and self.board is None:  # else the board's frame counts
            self.lock.on_thrust(side)
            self._wake()

    def _on_board_input(self, msg: String) -> None:
        """Simulated RC transmitter, joystick, e-stop button, unplugging (JSON object)."""
        try:
            self.board.set_inputs(json.loads(msg.data), self.devices, self.engine.t)
            self.get_logger().info(f"simulated board input: {msg.data}")
        except (ValueError, TypeError, RecursionError) as exc:
            self.counts["bad_board_inputs"] = self.counts.get("bad_board_inputs", 0) + 1
            self.get_logger().warning(f"bad sim/board/input {msg.data[:80]!r}: {exc}")

    def _board_report(self, t: float, thrust) -> None:
        state = self.board.board.state
        if (thrust, state) != self._board_last:
            msg = Vector3Stamped()
            self._stamp(msg.header.stamp)
            msg.header.frame_id = "simulated board"
            msg.vector.x, msg.vector.y = float(thrust[0]), float(thrust[1])
            msg.vector.z = float("ADEW".index(state))
            self._board_pub.publish(msg)
        if state != self._board_last[1]:
            self._board_state_pub.publish(String(data=state))
        self._board_last = (thrust, state)

    def _command(self, side: int, t: float) -> float:
        if t - self._cmd_t[side] > self.cfg.cmd_timeout:
            if not self._cmd_stale[side]:
                self._cmd_stale[side] = True
                self.counts["command_timeouts"] += 1
            return 0.0
        self._cmd_stale[side] = False
        return self._cmd[side]

    # ------------------------------------------------------------------ stepping
    def _board_exchange(self, t: float) -> tuple[float, float]:
        """The board's pty read at sim time ``t``; with the lockstep, a new command frame
        is the thrust answer it waits for (what the motors get, not the mixer's topic)."""
        before = self.board.board.counters.commands
        thrust = self.board.exchange(self.devices, t)
        if self.lock is not None:
            for _ in range(self.board.board.counters.commands - before):
                self.lock.on_thrust_frame()
        return thrust

    def _tick(self) -> None:
        eng, pacer = self.engine, self.pacer
        if self.board is not None and self.lock is not None and self.lock.holding:
            self._board_exchange(eng.t)  # a held step waits for the board's frame
        n = pacer.due(eng.sim.steps)
        lock, dt = self.lock, self.cfg.dt
        i = 0
        while i < n:
            if lock is not None and not lock.may_step(eng.t + dt):
                break
            self._step()
            i += 1
            if (i & 7) == 0 and pacer.over_budget():
                break
        pacer.update_rate(eng.sim.steps)

    def _step(self) -> None:
        eng = self.engine
        t = eng.t
        gnss, imu = eng.counters.devices["gnss"], eng.counters.devices["imu"]
        compass = eng.counters.devices["compass"]
        faults = gnss.corrupted + gnss.truncated
        imu_faults = imu.corrupted + imu.truncated
        compass_faults = compass.corrupted + compass.truncated
        if self.board is not None:
            thrust = self._board_exchange(t)
            out = eng.step(*thrust)
            self.board.after_step(self.devices, eng.t, eng.battery)
            self._board_report(t, thrust)
        else:
            out = eng.step(self._command(0, t), self._command(1, t))
        if eng.dropouts:
            self._sync_presence()
        for dev, data in out:
            written = self.devices.write(dev, data)
            if dev == "imu" and self.lock is not None:
                if written and imu.corrupted + imu.truncated == imu_faults:
                    self.lock.sensor_written(eng.t)  # a sample the IMU driver will publish
            if dev == "compass" and self.lock is not None:
                if written and compass.corrupted + compass.truncated == compass_faults:
                    self.lock.compass_written(eng.t)
            if dev == "gnss" and self.lock is not None:
                # a position the chain will answer (not a no-fix epoch, nothing mangled)
                if not eng.in_outage(eng.t) and gnss.corrupted + gnss.truncated == faults:
                    self.lock.fix_epoch(eng.t)
        k = eng.sim.steps
        if self._clock_pub is not None and k % self._every_clock == 0:
            msg = ClockMsg()
            fill_stamp(msg.clock, eng.t)
            self._clock_pub.publish(msg)
        if k % self._every_gt == 0:
            self._publish_ground_truth()
        if k % self._every_batt == 0 and self.board is None:  # else the board sends it
            self._publish_battery()
        if self.world is not None:
            self._publish_obstacle_sensors(k)

    def _sync_presence(self) -> None:
        for name, present in self.engine.present.items():
            if self.devices.set_present(name, present):
                state = "back at " + str(self.devices.paths()[name]) if present else "gone"
                self.get_logger().warn(f"fault injection: device {name} {state}")

    def _stamp(self, stamp) -> None:
        if self.use_sim_time:
            fill_stamp(stamp, self.engine.t)
        else:
            stamp.sec, stamp.nanosec = self.get_clock().now().seconds_nanoseconds()

    def _publish_ground_truth(self) -> None:
        x, y, psi, u, v, r = self.engine.sim.state
        msg = Odometry()
        self._stamp(msg.header.stamp)
        msg.header.frame_id = contract.MAP_FRAME
        msg.child_frame_id = contract.BASE_FRAME
        msg.pose.pose.position.x = float(x)
        msg.pose.pose.position.y = float(y)
        msg.pose.pose.orientation.z = math.sin(0.5 * psi)
        msg.pose.pose.orientation.w = math.cos(0.5 * psi)
        msg.twist.twist.linear.x = float(u)
        msg.twist.twist.linear.y = float(v)
        msg.twist.twist.angular.z = float(r)
        self._gt_pub.publish(msg)

    def _publish_battery(self) -> None:
        b = self.engine.battery
        msg = BatteryState()
        self._stamp(msg.header.stamp)
        msg.header.frame_id = contract.BASE_FRAME
        msg.voltage = float(b.voltage)
        msg.current = -float(b.current)  # ROS: negative while discharging
        msg.charge = float(b.charge_ah)
        msg.capacity = float(b.params.capacity_ah)
        msg.design_capacity = float(b.params.capacity_ah)
        msg.percentage = float(b.soc)
        msg.temperature = math.nan
        msg.power_supply_status = BatteryState.POWER_SUPPLY_STATUS_DISCHARGING
        msg.power_supply_health = (
            BatteryState.POWER_SUPPLY_HEALTH_GOOD
            if not b.depleted
            else BatteryState.POWER_SUPPLY_HEALTH_DEAD
        )
        msg.power_supply_technology = BatteryState.POWER_SUPPLY_TECHNOLOGY_LION
        msg.present = True
        msg.location = "simulated pack"
        msg.serial_number = "simulated"
        self._batt_pub.publish(msg)

    # ------------------------------------------------------------------ diagnostics
    def _status(self) -> list[Status]:
        eng = self.engine
        level, message = OK, "simulated hull running"
        slow = self.cfg.speedup > 0 and self.pacer.achieved < 0.9 * self.cfg.speedup
        if self.lock is not None and slow and self.lock.held_wall > 0:
            level = WARN
            message = (
                f"simulated hull running at {self.pacer.achieved:.1f}x of {self.cfg.speedup:g}x:"
                " held back by the lockstep (the graph cannot keep up)"
            )
        if eng.battery.depleted:
            level, message = ERROR, "simulated battery depleted: thrust cut"
        sim_status = Status(
            name="simulation",
            level=level,
            message=message,
            values={
                "sim_time": f"{eng.t:.2f}",
                "steps": eng.sim.steps,
                "speedup_target": self.cfg.speedup,
                "speedup_achieved": f"{self.pacer.achieved:.1f}",
                "lag_resets": self.pacer.lag_resets,
                "battery_soc": f"{eng.battery.soc:.4f}",
                **self.counts,
                **(self.lock.stats() if self.lock is not None else {"lockstep_armed": False}),
                "thruster_bad_commands": eng.sim.thrusters.bad_commands,
                "gnss_outage_epochs": eng.counters.outage_epochs,
                "run_dir": self.run_dir,
            },
        )
        out = [sim_status]
        if self.world is not None:
            w = self.world
            out.append(Status(name="device lidar and ultrasonic ring", level=OK,
                              message="simulated obstacle sensors", values={
                                  "obstacles_file": self.cfg.obstacles_file,
                                  "obstacles": len(w.obstacles), "scans": w.scans,
                                  "ultrasonic_echoes": w.echoes}))  # fmt: skip
        if self.board is not None:
            out.append(self._board_status())
        for name, dev in self.devices.devices.items():
            if name == "board":
                continue
            c = eng.counters.devices[name]
            st = dev.stats
            if not dev.is_open:
                level, message = WARN, "simulated device absent (fault injection)"
            elif st.dropped_writes:
                level, message = WARN, "simulated device: writes dropped (no reader?)"
            else:
                level, message = OK, "simulated device ok"
            out.append(
                Status(
                    name=f"device {name}",
                    level=level,
                    message=message,
                    values={
                        "path": dev.slave_path or "",
                        "sentences": c.sentences,
                        "corrupted": c.corrupted,
                        "truncated": c.truncated,
                        "suppressed": c.suppressed,
                        "bytes_written": st.bytes_written,
                        "dropped_writes": st.dropped_writes,
                        "dropped_bytes": st.dropped_bytes,
                        "opens": st.opens,
                    },
                )
            )
        return out

    def _board_status(self) -> Status:
        v = self.board.status_values()
        v["path"] = self.devices.devices["board"].slave_path or ""
        level = OK if v["plugged"] and v["state"] == "A" else WARN
        return Status(name="device board", level=level, message="simulated motor board", values=v)

    def close(self) -> None:
        self.devices.close()


def main(args=None) -> int:
    return run_node(SimHullNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
