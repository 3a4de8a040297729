"""repair: cut and corrupted MCAPs, a missing metadata.yaml, and a recorder killed by SIGKILL."""

from __future__ import annotations

import os
import signal
import sys
from pathlib import Path

import pytest

from morvarid_bag import bag, repair, synthetic


def _recorded(tmp_path, n=300, rate=50.0):
    """A finished bag of Float64 0..n-1 at ``rate`` Hz (1 s chunks) and its file bytes."""
    path = tmp_path / "orig"
    with bag.BagWriter(path, chunk_interval=1.0, custom_data={"morvarid.source": "field"}) as w:
        w.add_topic("/x", "std_msgs/msg/Float64", synthetic.QOS["reliable"])
        for i in range(n):
            w.write("/x", 10**12 + int(i * 1e9 / rate), synthetic.float64_msg(i))
    return path, (path / "orig_0.mcap").read_bytes()


def _values(path):
    with bag.BagReader(path) as r:
        return [(t, r.decode(topic, raw).data) for topic, t, raw in r.messages()]


def _chunks(path):
    from mcap.reader import make_reader

    with open(path, "rb") as f:
        return sorted(
            make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset
        )


def _time_of(i: int) -> int:
    return 10**12 + int(i * 1e9 / 50.0)


@pytest.mark.parametrize("fraction", [0.15, 0.5, 0.8, 0.97])
def test_cut_file_loses_only_the_chunk_being_written(tmp_path, fraction):
    """A file cut at any point (a kill while writing) gives back every closed chunk."""
    orig, data = _recorded(tmp_path)
    chunks = _chunks(orig / "orig_0.mcap")
    cut_at = int(len(data) * fraction)
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut_0.mcap").write_bytes(data[:cut_at])
    assert repair.main([str(cut)]) == 0
    vals = [v for _, v in _values(cut)]
    whole = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut_at]
    started = [c for c in chunks if c.chunk_start_offset < cut_at]
    n_whole = sum(1 for i in range(300) if any(
        c.message_start_time <= _time_of(i) <= c.message_end_time for c in whole))  # fmt: skip
    assert vals == [float(i) for i in range(n_whole)]  # every whole chunk, in order
    # what had been handed to the writer but is lost: only the chunk the cut went through
    lost = [i for i in range(300) if any(
        c.message_start_time <= _time_of(i) <= c.message_end_time for c in started)
        and i >= n_whole]  # fmt: skip
    if lost:
        assert (_time_of(lost[-1]) - _time_of(lost[0])) < 1_000_000_000
    info = bag.read_metadata(cut)
    assert info["message_count"] == n_whole
    assert info["custom_data"]["morvarid.source"] == "field"
    assert info["custom_data"]["morvarid.repaired"] == "true"
    assert (cut / "cut_0.mcap.orig").read_bytes() == data[:cut_at]
    assert bag.bag_health(cut) == []
    assert bag.mcap_is_complete(cut / "cut_0.mcap")


def test_corrupt_chunk_is_dropped_and_counted(tmp_path):
    orig, data = _recorded(tmp_path)
    chunks = _chunks(orig / "orig_0.mcap")
    victim = chunks[1]
    buf = bytearray(data[: chunks[-1].chunk_start_offset + 10])  # cut short as well
    pos = victim.chunk_start_offset + victim.chunk_length - 20  # inside compressed data
    buf[pos] ^= 0xFF
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "cut_0.mcap").write_bytes(bytes(buf))
    s = repair.repair(cut)
    (f,) = s["files"]
    assert f["chunks_bad"] == 1 and f["chunks_ok"] == len(chunks) - 2
    vals = {v for _, v in _values(cut)}
    in_victim = {
        float(i)
        for i in range(300)
        if victim.message_start_time <= _time_of(i) <= victim.message_end_time
    }
    assert in_victim and not (in_victim & vals)
    assert float(0) in vals


def test_whole_bag_is_left_alone_and_lost_metadata_is_rebuilt(tmp_path, capsys):
    orig, _ = _recorded(tmp_path)
    before = (orig / "orig_0.mcap").read_bytes()
    assert repair.main([str(orig)]) == 0
    assert "nothing to repair" in capsys.readouterr().out
    assert (orig / "orig_0.mcap").read_bytes() == before
    want = bag.read_metadata(orig)
    (orig / "metadata.yaml").unlink()
    assert repair.main([str(orig)]) == 0
    got = bag.read_metadata(orig)
    assert (orig / "orig_0.mcap").read_bytes() == before  # a whole MCAP is not rewritten
    for key in ("version", "message_count", "duration", "starting_time", "files",
                "topics_with_message_count", "relative_file_paths", "ros_distro"):  # fmt: skip
        assert got[key] == want[key], key
    assert got["custom_data"]["morvarid.source"] == "field"


def test_split_bag_with_cut_last_file(tmp_path):
    path = tmp_path / "s"
    w = bag.BagWriter(path, split_duration=2.0)
    w.add_topic("/x", "std_msgs/msg/Float64")
    for i in range(55):
        w.write("/x", 10**12 + i * 100_000_000, synthetic.float64_msg(i))
    w.flush()  # the recorder's flush timer; then the process dies: no close()
    w._file.stream.close()
    assert [f.name for f in sorted(path.glob("*.mcap"))] == ["s_0.mcap", "s_1.mcap", "s_2.mcap"]
    # metadata.yaml (written at each split) already lists the file being written
    assert bag.read_metadata(path)["relative_file_paths"][-1] == "s_2.mcap"
    assert bag.bag_health(path) == ["s_2.mcap has no MCAP summary/footer (recording cut short)"]
    assert repair.main([str(path)]) == 0
    assert [v for _, v in _values(path)] == [float(i) for i in range(55)]


def test_not_an_mcap_is_an_error(tmp_path, capsys):
    d = tmp_path / "junk"
    d.mkdir()
    (d / "junk_0.mcap").write_bytes(b"hello world, not an mcap file at all")
    assert repair.main([str(d)]) == 1
    assert "not an MCAP" in capsys.readouterr().err


def test_recorder_killed_with_sigkill_is_recovered(tmp_path):
    """A real recorder process on its own domain, SIGKILLed mid-recording."""
    from diagnostic_msgs.msg import DiagnosticArray
    from morvarid_common.testing import NodeProcesses, NodeTestContext
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from std_msgs.msg import Float64, String

    out = tmp_path / "killed"
    exe = str(Path(sys.executable).parent / "recorder_node")
    with NodeTestContext() as ctx, NodeProcesses(ctx.domain_id, log_dir=tmp_path / "logs") as procs:
        node = Node("pub", context=ctx.context)
        ctx.add(node)
        plan = node.create_publisher(
            String, "mission/plan", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        )
        plan.publish(String(data='{"schema": "morvarid.plan/1"}'))
        pub = node.create_publisher(Float64, "counter", 100)
        diag = {}

        def on_diag(msg):
            for st in msg.status:
                if st.name.startswith("recorder"):
                    diag.update({kv.key: kv.value for kv in st.values})

        node.create_subscription(DiagnosticArray, "diagnostics", on_diag, 10)
        procs.start("recorder", [exe, "--ros-args", "-p", f"output:={out}",
                                 "-p", "discovery_period:=0.2", "-p", "source_label:=kill-test",
                                 "-p", "exclude_topics:=/parameter_events,/clock,/rosout,/diagnostics"])  # fmt: skip
        # the latched plan is in the bag (topics counts the topics with messages)
        assert ctx.spin_until(lambda: int(diag.get("topics", 0)) >= 1, 30.0), procs.log_text(
            "recorder"
        )
        assert ctx.spin_until(lambda: node.count_subscribers("counter") > 0, 10.0)
        sent = 0
        for _ in range(100):  # phase 1: 100 messages
            pub.publish(Float64(data=float(sent)))
            sent += 1
            ctx.spin_for(0.01)
        # wait until the recorder has them and its flush timer has closed the chunk
        assert ctx.spin_until(
            lambda: (
                int(diag.get("written", 0)) >= 101 and int(diag.get("pending_in_chunk", 1)) == 0
            ),
            30.0,
        ), diag
        for _ in range(30):  # phase 2: in flight when the recorder dies
            pub.publish(Float64(data=float(sent)))
            sent += 1
            ctx.spin_for(0.005)
        proc = procs.procs["recorder"]
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        assert proc.returncode == -signal.SIGKILL
    assert bag.bag_health(out)  # needs repair
    assert repair.main([str(out)]) == 0
    with bag.BagReader(out) as r:
        counter = r.find("counter")
        vals = [r.decode(t, raw).data for t, _, raw in r.messages([counter])]
        assert r.custom_data["morvarid.source"] == "kill-test"
        assert r.counts[r.find("mission/plan")] == 1
    assert vals[:100] == [float(i) for i in range(100)]  # all of phase 1
    assert vals == [float(i) for i in range(len(vals))]
