"""foxglove_node in process on a leased domain, watched by a Foxglove WebSocket client:
the client subscribes and decodes a LocationFix with the published latitude, the plan as
GeoJSON, the scene and the odometry; an unusable plan is counted on /diagnostics.
SIMULATED inputs."""

from __future__ import annotations

import asyncio
import json
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from morvarid_common import contract, qos
from morvarid_common.testing import NodeTestContext
from morvarid_foxglove.foxglove_node import FoxgloveNode
from morvarid_foxglove.live import CHANNELS
from morvarid_foxglove.testing import PLAN, FoxgloveClient
from nav_msgs.msg import Odometry
from rclpy.parameter import Parameter
from sensor_msgs.msg import NavSatFix
from std_msgs.msg import String

LAT0, LON0 = 36.8565, 53.369


class Feed:
    """Publishes a fix and odometry at 10 Hz (the boat creeping north) and a plan."""

    def __init__(self, ctx):
        n = rclpy.create_node("feed", context=ctx.context)
        self.node, self.k, self.lats = n, 0, []
        self.pub_fix = n.create_publisher(NavSatFix, contract.GNSS_FIX, qos.SENSOR)
        self.pub_odom = n.create_publisher(Odometry, contract.ODOMETRY, 10)
        self.pub_plan = n.create_publisher(String, contract.MISSION_PLAN, qos.LATCHED)
        self.diag: list = []
        n.create_subscription(DiagnosticArray, contract.DIAGNOSTICS,
                              lambda m: self.diag.extend(m.status), 50)  # fmt: skip
        self.pub_plan.publish(String(data=json.dumps(PLAN)))
        n.create_timer(0.1, self._tick)

    def _tick(self) -> None:
        self.k += 1
        f = NavSatFix()
        f.latitude, f.longitude = LAT0 + 1e-6 * self.k, LON0
        f.status.status = 0  # a fix (the message default is -2, unknown)
        self.lats.append(f.latitude)
        self.pub_fix.publish(f)
        o = Odometry()
        o.pose.pose.position.y = 0.11 * self.k
        o.pose.pose.orientation.w = 1.0
        self.pub_odom.publish(o)


async def watch(port: int) -> dict:
    got: dict = {}
    async with FoxgloveClient(f"ws://127.0.0.1:{port}") as c:
        assert c.protocol == "foxglove.sdk.v1"  # the SDK's name for foxglove.websocket.v1
        await c.advertised(CHANNELS.values())
        got["channels"] = dict(c.channels)
        await c.subscribe(
            CHANNELS["fix"], CHANNELS["plan"], CHANNELS["scene"], CHANNELS["odometry"]
        )
        end = time.monotonic() + 30
        while len(got) < 5 and time.monotonic() < end:
            topic, log_time, msg = await c.next_message()
            got.setdefault(topic, (log_time, msg))
    return got


def test_a_foxglove_client_subscribes_and_decodes_the_live_graph():
    with NodeTestContext() as ctx:
        node = FoxgloveNode(context=ctx.context, parameter_overrides=[
            Parameter("port", value=0), Parameter("simulated", value=True),
            Parameter("scene_rate", value=5.0)])  # fmt: skip
        feed = Feed(ctx)
        ctx.add(node, feed.node)
        with ctx.spinning():
            got = asyncio.run(watch(node.server.port))
            chans = got["channels"]
            schemas = {t: (ch["schemaName"], ch["metadata"]["source"]) for t, ch in chans.items()}
            assert schemas == {
                CHANNELS["fix"]: ("foxglove.LocationFix", "simulation"),
                CHANNELS["odometry"]: ("foxglove.Odometry", "simulation"),
                CHANNELS["plan"]: ("foxglove.GeoJSON", "simulation"),
                CHANNELS["track"]: ("foxglove.GeoJSON", "simulation"),
                CHANNELS["scene"]: ("foxglove.SceneUpdate", "simulation"),
            }
            _, fix = got[CHANNELS["fix"]]
            assert fix.latitude in feed.lats and fix.longitude == LON0  # what was published
            assert {kv.key: kv.value for kv in fix.metadata} == {"source": "simulation"}
            _, plan = got[CHANNELS["plan"]]
            lines = [
                f
                for f in json.loads(plan.geojson)["features"]
                if f["properties"]["kind"] == "survey line"
            ]
            assert len(lines) == 2 and lines[0]["geometry"]["coordinates"][0] == [LON0, LAT0]
            _, scene = got[CHANNELS["scene"]]
            assert {"boat", "survey_lines"} <= {e.id for e in scene.entities}
            _, odom = got[CHANNELS["odometry"]]
            assert odom.frame_id == "map" and odom.pose.position.y > 0.0
            # an unusable plan: counted, a WARN on /diagnostics, the node goes on
            feed.pub_plan.publish(String(data="{not json"))
            end = time.monotonic() + 20
            while time.monotonic() < end and not any(
                s.name == "foxglove" and s.level == b"\x01" and "unusable plans" in s.message
                for s in feed.diag
            ):
                time.sleep(0.05)
            assert node.live.counters["bad_plan"] == 1, feed.diag[-3:]
            assert any(s.name == "foxglove" and s.level == b"\x01" for s in feed.diag)
