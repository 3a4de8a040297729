"""Issue 21: a recorder the launcher restarts (``on_exit: restart``) adds a split, not
overwriting the bag, and the gap is in its metadata and in ``morvarid bag info``."""

from __future__ import annotations

import json

import pytest
from std_msgs.msg import Float64

from morvarid_bringup import bag, profiles, repair

S = 1_000_000_000


def _write(w: bag.BagWriter, t0: float, t1: float, rate: float = 10.0) -> int:
    from rclpy.serialization import serialize_message

    w.add_topic("/thrusters/port/thrust", "std_msgs/msg/Float64")
    n = round((t1 - t0) * rate)
    for i in range(n):
        t = t0 + i / rate
        w.write("/thrusters/port/thrust", round(t * S), serialize_message(Float64(data=t)))
    return n


def test_a_resumed_bag_gets_a_new_split_and_its_gap(tmp_path, capsys):
    path = tmp_path / "bag"
    first = bag.BagWriter(path, custom_data={"morvarid.source": "simulated"})
    n1 = _write(first, 100.0, 110.0)
    first.flush()
    first._file.stream.close()  # SIGKILL: the file is cut after its last closed chunk
    with pytest.raises(bag.BagError, match="not overwriting"):
        bag.BagWriter(path)
    second = bag.BagWriter(
        path, resume=True, resume_note="recorder restarted (restart 1)", custom_data={}
    )
    assert second.files[0].path == "bag_1.mcap"
    n2 = _write(second, 112.5, 120.0)
    second.close()  # repairs bag_0.mcap, rebuilds metadata.yaml over both files
    assert bag.bag_health(path) == []
    info = bag.read_metadata(path)
    assert info["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap"]
    assert info["message_count"] == n1 + n2
    (gap,) = json.loads(info["custom_data"][bag.GAPS_KEY])
    assert gap["file"] == "bag_1.mcap" and gap["why"] == "recorder restarted (restart 1)"
    assert (gap["from_ns"], gap["to_ns"]) == (round(109.9 * S), round(112.5 * S))
    assert abs(gap["seconds"] - 2.6) < 0.01
    assert info["custom_data"]["morvarid.source"] == "simulated"  # from the first file
    with bag.BagReader(path) as r:
        times = [t for _, t, _ in r.messages(["/thrusters/port/thrust"])]
    assert len(times) == n1 + n2 and times == sorted(times)
    assert bag.info_main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "Gaps:              2.600 s from" in out and "before bag_1.mcap" in out
    # bag repair, run again later, finds the same gap
    summary = repair.repair(path, force=True)
    assert json.loads(bag.read_metadata(path)["custom_data"][bag.GAPS_KEY]) == [gap]
    assert summary["message_count"] == n1 + n2


def test_restart_policy_in_profiles():
    p = profiles.parse_profile(
        {
            "nodes": {
                "rec": {
                    "package": "x",
                    "executable": "y",
                    "on_exit": "restart",
                    "max_restarts": 3,
                    "restart_delay": 0.2,
                },
                "ctl": {"package": "x", "executable": "z"},
            }
        }
    )
    assert (p.nodes["rec"].on_exit, p.nodes["rec"].max_restarts) == ("restart", 3)
    assert p.nodes["rec"].restart_delay == 0.2
    assert p.to_dict()["nodes"]["rec"]["max_restarts"] == 3
    assert "max_restarts" not in p.to_dict()["nodes"]["ctl"]
    with pytest.raises(profiles.ProfileError, match="max_restarts and restart_delay >= 0"):
        profiles.parse_profile(
            {"nodes": {"a": {"package": "x", "executable": "y", "max_restarts": -1}}}
        )
    # the shipped profiles: the recorder restarts, every node of the control chain fails
    for name in ("boat", "sim", "replay"):
        prof = profiles.load_profile(name)
        assert prof.nodes["recorder"].on_exit == "restart", name
        for n in ("ekf", "guidance", "mixer", "mode_arbiter", "gnss", "compass", "imu"):
            if n in prof.nodes and not (name == "sim" and n == "guidance"):
                assert prof.nodes[n].on_exit in ("fail", "shutdown"), (name, n)
