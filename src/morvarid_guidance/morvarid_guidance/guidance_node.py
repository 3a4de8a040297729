"""``guidance_node`` (node name ``guidance``): follow ``mission/plan`` with a chosen law.

Thin adapter around ``guidance.Guidance`` (parameters ``guidance.GuidanceConfig``; law
``algorithm``: search_ball | los | ilos | alos). Subscribes ``odometry/filtered``,
``mission/plan``, ``ekf/water_current``, ``obstacles`` (tracks to avoid, parameters
``avoidance.*``: ``avoidance.AvoidanceConfig``); publishes ``guidance/cmd_wrench``,
``guidance/cross_track_error``, ``guidance/desired_heading``, ``guidance/progress`` and
``diagnostics`` (topics: docs/interfaces.md). What each message carries, timeouts and
refusals: docs/design/guidance.md (guidance_node.py).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass

from geometry_msgs.msg import TwistWithCovarianceStamped, WrenchStamped
from morvarid_common import contract, qos
from morvarid_common.config import declare_config, param
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.msgs import odometry_state
from morvarid_common.obstacles import TRACK_FIELDS, unpack_tracks
from morvarid_common.qos import LATCHED
from morvarid_common.runner import run_node
from morvarid_common.timeutil import stamp_to_sec
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import PointCloud2
from std_msgs.msg import Float64, String

from .avoidance import AvoidanceConfig
from .guidance import Guidance, GuidanceConfig, GuidanceOutput
from .planner import Plan, PlanError

TRIGGERS = ("odometry", "timer")


@dataclass(frozen=True)
class GuidanceNodeConfig:
    """Parameters of the node alone (the law's are ``guidance.GuidanceConfig``)."""

    trigger: str = param(
        "odometry", "compute on each odometry message (odometry) or at rate Hz (timer)"
    )
    law_time: str = param(
        "receipt",
        "the time the law's integrators and filters run on with trigger odometry: receipt "
        "(the node clock when the odometry came) or stamp (the odometry's stamp, never "
        "going back: the same time line at any CPU load)",
    )

    def validate(self) -> None:
        if self.trigger not in TRIGGERS:
            raise ValueError(f"trigger must be one of {TRIGGERS}, got {self.trigger!r}")
        if self.law_time not in ("receipt", "stamp"):
            raise ValueError("law_time must be receipt or stamp")


class GuidanceNode(Node):
    def __init__(self, **kwargs):
        super().__init__("guidance", **kwargs)
        self.cfg = declare_config(self, GuidanceConfig)
        self.node_cfg = declare_config(self, GuidanceNodeConfig)
        self.avoid_cfg = declare_config(self, AvoidanceConfig, prefix="avoidance.")
        self.on_odometry = self.node_cfg.trigger == "odometry"
        self.guidance = Guidance(self.cfg, avoidance=self.avoid_cfg)
        self._t_tracks: float | None = None
        self.bad_tracks = 0
        self.exit_code = 0
        self._state = None
        self._t_odom: float | None = None
        self._odom_stamp = None  # builtin_interfaces/Time of the latest odometry
        self._t_law: float | None = None  # the law's time of its last odometry-driven step
        self._t_aux: float | None = None  # node time of the last cte/heading/progress
        self.computed = 0
        self._pending: Plan | None = None
        self.plans = 0
        self.bad_plans = 0
        self.bad_odom = 0
        self.stale = False
        reliable = qos.reliable(10)
        self.pub_wrench = self.create_publisher(
            WrenchStamped, contract.GUIDANCE_CMD_WRENCH, reliable
        )
        self.pub_cte = self.create_publisher(Float64, contract.GUIDANCE_CROSS_TRACK_ERROR, reliable)
        self.pub_heading = self.create_publisher(
            Float64, contract.GUIDANCE_DESIRED_HEADING, reliable
        )
        self.pub_progress = self.create_publisher(String, contract.GUIDANCE_PROGRESS, reliable)
        self.create_subscription(Odometry, contract.ODOMETRY, self._on_odom, reliable)
        self.create_subscription(String, contract.MISSION_PLAN, self._on_plan, LATCHED)
        self._t_current: float | None = None
        self.bad_current = 0
        self.create_subscription(
            TwistWithCovarianceStamped, contract.EKF_WATER_CURRENT, self._on_current, reliable
        )
        self.create_subscription(PointCloud2, contract.OBSTACLES, self._on_tracks, reliable)
        self.create_timer(1.0 / self.cfg.rate, self._step)
        self.diagnostics = DiagnosticsTimer(self, self._status)
        when = "on each odometry message" if self.on_odometry else f"at {self.cfg.rate:g} Hz"
        self.get_logger().info(f"guidance: {self.cfg.algorithm}, computing {when}")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def done(self) -> bool:
        return bool(self.cfg.exit_when_complete and self.guidance.done)

    # ------------------------------------------------------------------ inputs
    def _on_odom(self, msg: Odometry) -> None:
        s = odometry_state(msg)
        if not all(math.isfinite(v) for v in s):
            self.bad_odom += 1
            return
        self._state = s
        self._t_odom = self._now()
        stamp = msg.header.stamp
        self._odom_stamp = stamp if (stamp.sec or stamp.nanosec) else None
        if self._pending is not None:
            self._start(self._pending)
        if self.on_odometry:
            self.stale = False
            t = self._t_odom
            if self.node_cfg.law_time == "stamp" and self._odom_stamp is not None:
                t = max(stamp_to_sec(stamp), self._t_law or 0.0)
            self._t_law = t
            self._compute(t)

    def _on_current(self, msg: TwistWithCovarianceStamped) -> None:
        """The EKF's water current (map ENU): the model feed-forwards and crab warm starts."""
        e, n = msg.twist.twist.linear.x, msg.twist.twist.linear.y
        cov = msg.twist.covariance
        var = max(float(cov[0]), float(cov[7]))
        if not (math.isfinite(e) and math.isfinite(n) and math.isfinite(var) and var >= 0):
            self.bad_current += 1
            return
        self.guidance.set_water_current(e, n, math.sqrt(var))
        self._t_current = self._now()

    def _on_tracks(self, msg: PointCloud2) -> None:
        """Tracked obstacles (``obstacles.TRACK_FIELDS``, map); refused if malformed."""
        names = tuple(f.name for f in msg.fields)
        if names != TRACK_FIELDS or msg.point_step != 4 * len(TRACK_FIELDS):
            self.bad_tracks += 1
            return
        try:
            tracks = unpack_tracks(bytes(msg.data))
        except ValueError:
            self.bad_tracks += 1
            return
        ok = [t for t in tracks if all(map(math.isfinite, (t.x, t.y, t.radius, t.vx, t.vy)))]
        self.bad_tracks += len(tracks) - len(ok)
        self.guidance.set_tracks(ok)
        self._t_tracks = self._now()

    def _on_plan(self, msg: String) -> None:
        try:
            plan = Plan.from_json(msg.data)
        except PlanError as exc:
            self.bad_plans += 1
            self.get_logger().error(f"mission/plan refused: {exc} (current plan kept)")
            return
        if self._state is None:
            self._pending = plan  # start it from the boat's position once odometry comes
            return
        self._start(plan)

    def _start(self, plan: Plan) -> None:
        self._pending = None
        self.guidance.set_plan(plan, self._state)
        self.plans += 1
        self.get_logger().info(
            f"following plan {plan.name!r}: {len(plan.lines)} lines, state {self.guidance.state}"
        )

    # ------------------------------------------------------------------ step
    def _step(self) -> None:
        """The rate timer: the zero wrench on stale odometry; the law in timer mode."""
        t = self._now()
        if self._t_current is not None and t - self._t_current > self.cfg.current_timeout:
            self.guidance.set_water_current(None, None)  # an old current is not used
            self._t_current = None
        if self._t_tracks is not None and t - self._t_tracks > self.avoid_cfg.track_timeout:
            self.guidance.set_tracks([])  # old tracks are not avoided
            self._t_tracks = None
        stale = self._t_odom is None or (t - self._t_odom) > self.cfg.odom_timeout
        self.stale = stale and self.guidance.plan is not None
        if stale:
            out = GuidanceOutput(state=self.guidance.state if self.guidance.plan else "idle")
            self._publish(out, None, aux=False)
        elif not self.on_odometry:
            self._compute(t)

    def _compute(self, t: float) -> None:
        prev = self.guidance.state
        out = self.guidance.update(t, self._state)
        self.computed += 1
        if out.state != prev:
            self.get_logger().info(f"guidance state {prev} -> {out.state}")
        aux = self.guidance.plan is not None
        if aux and self.on_odometry:  # at most about rate Hz for these
            aux = self._t_aux is None or not 0.0 <= t - self._t_aux < 0.75 / self.cfg.rate
        if aux:
            self._t_aux = t
        self._publish(out, self._odom_stamp, aux)

    def _publish(self, out: GuidanceOutput, stamp, aux: bool) -> None:
        w = WrenchStamped()
        if stamp is not None:
            w.header.stamp = stamp
        else:
            w.header.stamp = self.get_clock().now().to_msg()
        w.header.frame_id = contract.BASE_FRAME
        w.wrench.force.x = float(out.tau_u)
        w.wrench.torque.z = float(out.tau_r)
        self.pub_wrench.publish(w)
        if aux:
            self.pub_cte.publish(Float64(data=float(out.e)))
            self.pub_heading.publish(Float64(data=float(out.psi_d)))
            # with the node time (sim time in simulation): the launcher's status line
            # takes the run's clock from here instead of listening to /clock
            t = self.get_clock().now().nanoseconds * 1e-9
            self.pub_progress.publish(String(data=json.dumps({**out.progress, "t": t})))

    def _status(self) -> Status:
        g = self.guidance
        values = {
            "algorithm": self.cfg.algorithm,
            "trigger": self.node_cfg.trigger,
            "computed": self.computed,
            "state": g.state,
            "plans": self.plans,
            "bad_plans": self.bad_plans,
            "bad_odometry": self.bad_odom,
            "bad_water_current": self.bad_current,
            "water_current": "none"
            if (wc := g.water_current) is None
            else f"{wc[0]:+.3f},{wc[1]:+.3f}",
            "cte": round(g.last.e, 3),
            "done": g.done,
            "tracks": len(g.tracks),
            "bad_tracks": self.bad_tracks,
            "avoiding": g.decision.active,
            "encounter": g.decision.encounter,
            "manoeuvres": g.avoid.manoeuvres,
            "gaps": len(g.gaps.gaps),
        }
        if self.stale:
            return Status(ERROR, "odometry stale: zero wrench", values)
        if g.plan is None:
            return Status(WARN, "no plan", values)
        if self._t_odom is None:
            return Status(WARN, "waiting for odometry", values)
        return Status(OK, f"{g.state}: line {g.last.progress.get('line', 0)}", values)


def main(args=None) -> int:
    return run_node(lambda: GuidanceNode(), args)


if __name__ == "__main__":
    raise SystemExit(main())
