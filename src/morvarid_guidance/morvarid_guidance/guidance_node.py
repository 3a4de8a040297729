"""``guidance_node`` (node name ``guidance``): follow ``mission/plan`` with a chosen law.

Thin adapter around ``guidance.Guidance`` (parameters: ``guidance.GuidanceConfig``; the
law by ``algorithm``: search_ball | los | ilos | alos).

Subscribes ``odometry/filtered`` (nav_msgs/Odometry: pose in map ENU, twist in
base_link FLU over ground) and ``mission/plan`` (std_msgs/String morvarid.plan/1 JSON,
transient local). A new plan restarts the guidance from the boat's position; a plan
that does not parse is refused, counted and logged, and the current one kept.

Publishes at ``rate`` Hz on the node clock: ``guidance/cmd_wrench``
(geometry_msgs/WrenchStamped in base_link: force.x = tau_u N, torque.z = tau_r N m;
zero while idle, and zero with a diagnostics ERROR when odometry is older than
``odom_timeout``), ``guidance/cross_track_error`` (std_msgs/Float64, m, + to port of
the path direction), ``guidance/desired_heading`` (std_msgs/Float64, rad ENU),
``guidance/progress`` (std_msgs/String JSON: line, lines, fraction, segment, state,
cte, remaining_m, speed) and ``diagnostics``.

With ``exit_when_complete`` the node's ``done()`` turns true once the mission is
complete and the boat has been held stopped for ``complete_hold_s``: ``run_node`` then
ends the process with ``exit_code`` 0, the launcher's normal end of a run.
"""

from __future__ import annotations

import json
import math

from geometry_msgs.msg import WrenchStamped
from morvarid_common.config import declare_config
from morvarid_common.diagnostics import ERROR, OK, WARN, DiagnosticsTimer, Status
from morvarid_common.runner import run_node
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64, String

from .guidance import Guidance, GuidanceConfig, GuidanceOutput
from .planner import Plan, PlanError

LATCHED = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


def _yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


class GuidanceNode(Node):
    def __init__(self, **kwargs):
        super().__init__("guidance", **kwargs)
        self.cfg = declare_config(self, GuidanceConfig)
        self.guidance = Guidance(self.cfg)
        self.exit_code = 0
        self._state = None
        self._t_odom: float | None = None
        self._pending: Plan | None = None
        self.plans = 0
        self.bad_plans = 0
        self.bad_odom = 0
        self.stale = False
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub_wrench = self.create_publisher(WrenchStamped, "guidance/cmd_wrench", reliable)
        self.pub_cte = self.create_publisher(Float64, "guidance/cross_track_error", reliable)
        self.pub_heading = self.create_publisher(Float64, "guidance/desired_heading", reliable)
        self.pub_progress = self.create_publisher(String, "guidance/progress", reliable)
        self.create_subscription(Odometry, "odometry/filtered", self._on_odom, reliable)
        self.create_subscription(String, "mission/plan", self._on_plan, LATCHED)
        self.create_timer(1.0 / self.cfg.rate, self._step)
        self.diagnostics = DiagnosticsTimer(self, self._status)
        self.get_logger().info(f"guidance: {self.cfg.algorithm} at {self.cfg.rate:g} Hz")

    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def done(self) -> bool:
        return bool(self.cfg.exit_when_complete and self.guidance.done)

    # ------------------------------------------------------------------ inputs
    def _on_odom(self, msg: Odometry) -> None:
        p = msg.pose.pose
        tw = msg.twist.twist
        s = (
            p.position.x,
            p.position.y,
            _yaw(p.orientation),
            tw.linear.x,
            tw.linear.y,
            tw.angular.z,
        )
        if not all(math.isfinite(v) for v in s):
            self.bad_odom += 1
            return
        self._state = s
        self._t_odom = self._now()
        if self._pending is not None:
            self._start(self._pending)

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
        t = self._now()
        stale = self._t_odom is None or (t - self._t_odom) > self.cfg.odom_timeout
        self.stale = stale and self.guidance.plan is not None
        if stale:
            out = GuidanceOutput(state=self.guidance.state if self.guidance.plan else "idle")
        else:
            prev = self.guidance.state
            out = self.guidance.update(t, self._state)
            if out.state != prev:
                self.get_logger().info(f"guidance state {prev} -> {out.state}")
        w = WrenchStamped()
        w.header.stamp = self.get_clock().now().to_msg()
        w.header.frame_id = "base_link"
        w.wrench.force.x = float(out.tau_u)
        w.wrench.torque.z = float(out.tau_r)
        self.pub_wrench.publish(w)
        if self.guidance.plan is not None and not stale:
            self.pub_cte.publish(Float64(data=float(out.e)))
            self.pub_heading.publish(Float64(data=float(out.psi_d)))
            self.pub_progress.publish(String(data=json.dumps(out.progress)))

    def _status(self) -> Status:
        g = self.guidance
        values = {
            "algorithm": self.cfg.algorithm,
            "state": g.state,
            "plans": self.plans,
            "bad_plans": self.bad_plans,
            "bad_odometry": self.bad_odom,
            "cte": round(g.last.e, 3),
            "done": g.done,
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
