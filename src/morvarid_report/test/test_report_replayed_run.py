"""A replayed run is recorded on sim time and reports like the original (player + recorder)."""

from __future__ import annotations

from morvarid_bag.player_node import PlayerNode
from morvarid_bag.recorder_node import RecorderNode
from morvarid_common.testing import NodeTestContext
from rclpy.parameter import Parameter

from morvarid_bag import bag
from morvarid_report import report


def test_replayed_run_is_recorded_on_sim_time_and_reports_like_the_original(sensor_bag, tmp_path):
    out = tmp_path / "replayed"
    with NodeTestContext() as ctx:
        rec = RecorderNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("output", value=str(out)),
                Parameter("use_sim_time", value=True),
                Parameter("discovery_period", value=0.1),
                Parameter("source_label", value="replay"),
                Parameter("exclude_topics", value="/parameter_events,/clock,/rosout,/diagnostics"),
            ],
        )
        player = PlayerNode(
            context=ctx.context,
            parameter_overrides=[
                Parameter("bag", value=str(sensor_bag)),
                Parameter("rate", value=8.0),
                Parameter("start_delay", value=0.2),
                Parameter("topics", value="odometry/filtered,mission/plan,mission/path"),
                Parameter("wait_for_subscribers", value="*,clock"),
            ],
        )
        ctx.add(rec, player)
        assert ctx.spin_until(player.done, 30.0)
        with bag.BagReader(sensor_bag) as r:
            n_odo = r.counts["/odometry/filtered"]
        topic = rec.writer.topics.get
        assert ctx.spin_until(lambda: topic("/odometry/filtered") is not None
                              and topic("/odometry/filtered").count == n_odo, 10.0)  # fmt: skip
        rec.close()
    with bag.BagReader(out) as a, bag.BagReader(sensor_bag) as b:
        ta = [t for _, t, _ in a.messages(["/odometry/filtered"])]
        tb = [t for _, t, _ in b.messages(["/odometry/filtered"])]
        assert a.custom_data["morvarid.source"] == "replay"
    # logged on the player's clock at the original times, or later when the recorder
    # (here sharing one executor with the player) took a newer clock message first;
    # never earlier: the player sends clock = a message's time before the message
    dev = [x - y for x, y in zip(ta, tb, strict=True)]
    assert len(ta) == len(tb) and min(dev) >= 0
    ra = report.analyse(report.load_run(out), lead_in=2.0)
    rb = report.analyse(report.load_run(sensor_bag), lead_in=2.0)
    assert ra.lines[0].estimate == rb.lines[0].estimate  # header stamps and poses unchanged
