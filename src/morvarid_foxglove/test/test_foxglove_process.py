"""Process test: ``morvarid launch sim --foxglove PORT`` (the simulated hull, the GNSS
driver and the optional foxglove_node only), watched by a Foxglove WebSocket client: the
LocationFix it decodes carries a latitude the simulated receiver published on
``gnss/fix``, and every channel says its data is simulated. SIMULATED data."""

from __future__ import annotations

import asyncio
import json
import socket
import time

import rclpy
from morvarid_common import contract
from morvarid_common.testing import NodeTestContext
from morvarid_foxglove.live import CHANNELS
from morvarid_foxglove.testing import FoxgloveClient
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import NavSatFix


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


async def _watch(port: int, seen: list[float], timeout: float = 90.0) -> dict:
    end = time.monotonic() + timeout
    while True:  # the node may still be starting: connect when its server is up
        try:
            client = FoxgloveClient(f"ws://127.0.0.1:{port}")
            await client.__aenter__()
            break
        except OSError:
            if time.monotonic() > end:
                raise
            await asyncio.sleep(0.5)
    try:
        await client.advertised(CHANNELS.values(), timeout=30)
        await client.subscribe(CHANNELS["fix"], CHANNELS["track"])
        out: dict = {"channels": dict(client.channels)}
        while time.monotonic() < end and not ("fix" in out and "track" in out):
            topic, _, msg = await client.next_message(timeout=30)
            if topic == CHANNELS["fix"] and msg.latitude in seen:
                out["fix"] = msg
            elif topic == CHANNELS["track"] and json.loads(msg.geojson)["features"]:
                out["track"] = json.loads(msg.geojson)
        return out
    finally:
        await client.__aexit__(None, None, None)


def test_launch_sim_with_foxglove_serves_the_simulated_fix(launch, ros_domain):
    port = _free_port()
    run = launch("sim", "--foxglove", str(port), "--speedup", "2",
                 "--only", "sim_hull", "--only", "gnss", "--only", "foxglove")  # fmt: skip
    assert run.wait_for_output("nodes are up after", timeout=150), run.output()[-3000:]
    seen: list[float] = []
    with NodeTestContext(domain_id=ros_domain) as ctx:
        probe = rclpy.create_node("foxglove_probe", context=ctx.context)
        probe.create_subscription(NavSatFix, contract.GNSS_FIX, lambda m: seen.append(m.latitude),
                                  qos_profile_sensor_data)  # fmt: skip
        ctx.add(probe)
        with ctx.spinning():
            got = asyncio.run(_watch(port, seen))
    assert "fix" in got, (got.keys(), seen[-3:], run.output()[-2000:])
    assert abs(got["fix"].latitude - contract.DEFAULT_DATUM[0]) < 0.01  # near the sim's datum
    assert {kv.key: kv.value for kv in got["fix"].metadata} == {"source": "simulation"}
    assert {ch["metadata"]["source"] for ch in got["channels"].values()} == {"simulation"}
    assert got["track"]["features"][0]["properties"]["simulated"] is True
