"""``morvarid rc ...``: the simulated RC transmitter, joystick and e-stop button.

Publishes one JSON object on ``sim/board/input`` (std_msgs/String), which the
simulator's motor board (``thrust_source: board``, see ``board.py``) turns into the RC,
joystick and status frames motor_board_node reads: so the priorities manual > RC > GUI >
auto are exercised through the board. Everything here is simulated, except ``reset``,
which is the operator's e-stop reset through the IPC (``board/request``), the same
request as on the boat.

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.rc_cli``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

from morvarid_common import contract


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="morvarid rc", description=__doc__.split("\n\n")[0])
    p.add_argument("--domain-id", type=int, default=None)
    p.add_argument("--namespace", default="")
    p.add_argument("--wait", type=float, default=10.0)
    sub = p.add_subparsers(dest="action", required=True)
    on = sub.add_parser("on", help="transmitter on, RC switch up")
    on.add_argument("--throttle", type=float, default=0.0)
    on.add_argument("--steer", type=float, default=0.0)
    sub.add_parser("off", help="RC switch down")
    sub.add_parser("lost", help="transmitter off (receiver failsafe)")
    joy = sub.add_parser("joystick", help="manual override on with the stick at x, y")
    joy.add_argument("--x", type=float, default=0.0)
    joy.add_argument("--y", type=float, default=0.0)
    sub.add_parser("joystick-off", help="manual override off")
    es = sub.add_parser("estop", help="the e-stop button")
    es.add_argument("what", choices=("press", "release"))
    sub.add_parser("reset", help="reset a released e-stop (board/request)")
    un = sub.add_parser("unplug", help="pull the board's cable")
    un.add_argument("seconds", type=float)
    return p


def message_for(args: argparse.Namespace) -> tuple[str, str]:
    """(topic, String data) of the action (pure, for tests)."""
    a = args.action
    if a == "reset":
        return contract.BOARD_REQUEST, "reset"
    if a == "on":
        d = {"rc": {"on": True, "enable": True, "throttle": args.throttle, "steer": args.steer}}
    elif a == "off":
        d = {"rc": {"on": True, "enable": False, "throttle": 0.0, "steer": 0.0}}
    elif a == "lost":
        d = {"rc": {"on": False}}
    elif a == "joystick":
        d = {"joystick": {"override": True, "x": args.x, "y": args.y}}
    elif a == "joystick-off":
        d = {"joystick": {"override": False, "x": 0.0, "y": 0.0}}
    elif a == "estop":
        d = {"estop": args.what}
    else:
        d = {"unplug": args.seconds}
    return contract.SIM_BOARD_INPUT, json.dumps(d)


def send(topic: str, data: str, domain_id: int, namespace: str = "", wait: float = 10.0) -> bool:
    """Publish once a subscriber is matched; False if none appeared within ``wait`` s."""
    import rclpy
    from std_msgs.msg import String

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain_id)
    try:
        node = rclpy.create_node("morvarid_rc", namespace=namespace or None, context=ctx)
        pub = node.create_publisher(String, topic, 10)
        end = time.monotonic() + wait
        while pub.get_subscription_count() == 0:
            if time.monotonic() > end:
                return False
            time.sleep(0.05)
        pub.publish(String(data=data))
        time.sleep(0.3)  # let the reliable writer deliver before the context goes
        node.destroy_node()
        return True
    finally:
        rclpy.try_shutdown(context=ctx)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    domain = args.domain_id
    if domain is None:
        domain = int(os.environ.get("ROS_DOMAIN_ID", "0") or 0)
    topic, data = message_for(args)
    if not send(topic, data, domain, args.namespace, args.wait):
        print(f"morvarid rc: nobody subscribes to {topic} on domain {domain}", file=sys.stderr)
        return 1
    print(f"{topic}: {data}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
