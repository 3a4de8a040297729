"""bag.BagWriter / BagReader: rosbag2 v9 + MCAP layout, the independent readers, chunking."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import yaml
from morvarid_common import contract

from morvarid_bag import bag, repair, synthetic

QOS_KEYS = {
    "history",
    "depth",
    "reliability",
    "durability",
    "deadline",
    "lifespan",
    "liveliness",
    "liveliness_lease_duration",
    "avoid_ros_namespace_conventions",
}


def _write_small(path: Path, n: int = 120, rate: float = 20.0, **kw) -> list[tuple]:
    """Odometry at ``rate`` Hz plus a latched plan; returns (topic, t_ns, x) written."""
    written = []
    with bag.BagWriter(path, custom_data={"morvarid.source": "simulated"}, **kw) as w:
        w.add_topic("/mission/plan", "std_msgs/msg/String", synthetic.QOS["latched"])
        w.add_topic("/odometry/filtered", "nav_msgs/msg/Odometry", synthetic.QOS["reliable"])
        w.add_topic("/gnss/fix", "sensor_msgs/msg/NavSatFix", synthetic.QOS["sensor"])
        t0 = 1_000_000_000_000
        w.write("/mission/plan", t0, synthetic.string_msg('{"schema": "x"}'))
        written.append(("/mission/plan", t0, None))
        for i in range(n):
            t = t0 + int(i * 1e9 / rate)
            x = 0.5 * i
            w.write("/odometry/filtered", t, synthetic.ser(
                synthetic.odometry(t * 1e-9, x, -1.0, 0.1, 1.1, 0.0, 0.0), "nav_msgs/msg/Odometry"
            ))  # fmt: skip
            written.append(("/odometry/filtered", t, x))
    return written


def test_metadata_yaml_has_the_rosbag2_v9_fields(tmp_path):
    written = _write_small(tmp_path / "b")
    doc = yaml.safe_load((tmp_path / "b" / "metadata.yaml").read_text())
    info = doc["rosbag2_bagfile_information"]
    assert info["version"] == 9
    assert info["storage_identifier"] == "mcap"
    assert info["ros_distro"] == "jazzy"
    assert info["compression_format"] == "" and info["compression_mode"] == ""
    assert info["relative_file_paths"] == ["b_0.mcap"]
    times = [t for _, t, _ in written]
    assert info["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert info["duration"]["nanoseconds"] == max(times) - min(times)
    assert info["message_count"] == len(written)
    assert info["custom_data"] == {"morvarid.source": "simulated"}
    (f,) = info["files"]
    assert f["path"] == "b_0.mcap" and f["message_count"] == len(written)
    assert f["starting_time"]["nanoseconds_since_epoch"] == min(times)
    assert f["duration"]["nanoseconds"] == max(times) - min(times)
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert topics["/odometry/filtered"]["message_count"] == len(written) - 1
    assert topics["/gnss/fix"]["message_count"] == 0
    md = topics["/mission/plan"]["topic_metadata"]
    assert md["type"] == "std_msgs/msg/String" and md["serialization_format"] == "cdr"
    (q,) = md["offered_qos_profiles"]  # v9: a YAML list, enums as names
    assert set(q) == QOS_KEYS
    assert q["durability"] == "transient_local" and q["reliability"] == "reliable"
    assert q["deadline"] == {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE
    # the RIHS01 hash is the one the ROS message package ships (share/<pkg>/msg/*.json)
    odo = topics["/odometry/filtered"]["topic_metadata"]["type_description_hash"]
    assert odo.startswith("RIHS01_") and odo == bag.typestore().hash_rihs01("nav_msgs/msg/Odometry")
    shipped = list(Path(bag.sys.prefix).glob("share/nav_msgs/msg/Odometry.json"))
    if shipped:
        assert odo in shipped[0].read_text()


def test_mcap_layer_is_what_rosbag2_storage_mcap_writes(tmp_path):
    from mcap.reader import make_reader

    _write_small(tmp_path / "b")
    info = bag.read_metadata(tmp_path / "b")
    with open(tmp_path / "b" / "b_0.mcap", "rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {
            "std_msgs/msg/String",
            "nav_msgs/msg/Odometry",
            "sensor_msgs/msg/NavSatFix",
        }
        assert all(s.encoding == "ros2msg" for s in schemas.values())
        assert b"MSG: geometry_msgs/PoseWithCovariance" in schemas["nav_msgs/msg/Odometry"].data
        by_topic = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in
                    info["topics_with_message_count"]}  # fmt: skip
        for ch in summary.channels.values():
            assert ch.message_encoding == "cdr"
            assert (
                yaml.safe_load(ch.metadata["offered_qos_profiles"])
                == (by_topic[ch.topic]["offered_qos_profiles"])
            )
            assert ch.metadata["topic_type_hash"] == by_topic[ch.topic]["type_description_hash"]
        assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)
        assert summary.statistics.message_count == info["message_count"]
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    ser = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert ser["version"] == 9 and ser["message_count"] == info["message_count"]
    assert records["morvarid"]["morvarid.source"] == "simulated"


def test_independent_readers_get_the_same_messages(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    from rosbags.highlevel import AnyReader

    written = _write_small(tmp_path / "b")
    xs = [x for topic, _, x in written if topic == "/odometry/filtered"]
    got = []
    with AnyReader([tmp_path / "b"], default_typestore=bag.typestore()) as r:
        conns = [c for c in r.connections if c.topic == "/odometry/filtered"]
        for c, t, raw in r.messages(connections=conns):
            got.append((t, r.deserialize(raw, c.msgtype).pose.pose.position.x))
    assert [x for _, x in got] == xs
    assert [t for t, _ in got] == [t for topic, t, _ in written if topic == "/odometry/filtered"]
    with open(tmp_path / "b" / "b_0.mcap", "rb") as f:
        mr = make_reader(f, decoder_factories=[DecoderFactory()])
        via_mcap = [
            m.pose.pose.position.x
            for _, _, _, m in mr.iter_decoded_messages(topics=["/odometry/filtered"])
        ]
        f.seek(0)
        mr = make_reader(f, decoder_factories=[DecoderFactory()])
        plans = [m.data for _, _, _, m in mr.iter_decoded_messages(topics=["/mission/plan"])]
    assert via_mcap == xs
    assert json.loads(plans[0]) == {"schema": "x"}


def test_chunks_close_by_log_time(tmp_path):
    from mcap.reader import make_reader

    _write_small(tmp_path / "b", n=200, rate=20.0, chunk_interval=1.0)  # 10 s of log time
    with open(tmp_path / "b" / "b_0.mcap", "rb") as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) >= 10
    assert all(c.message_end_time - c.message_start_time < 1_000_000_000 for c in chunks)


def test_flush_makes_messages_recoverable_while_the_writer_is_open(tmp_path):
    w = bag.BagWriter(tmp_path / "b", chunk_interval=3600.0)
    w.add_topic("/x", "std_msgs/msg/Float64")
    for i in range(25):
        w.write("/x", 10**9 + i, synthetic.float64_msg(i))
    assert w.pending == 25
    w.flush()
    assert w.pending == 0
    scan = repair.scan_mcap(tmp_path / "b" / "b_0.mcap")  # file still open, no footer
    assert not scan.complete
    assert len(scan.messages) == 25 and scan.chunks_ok == 1
    vals = [bag.deserialize(m.data, "std_msgs/msg/Float64").data for m in scan.messages]
    assert vals == [float(i) for i in range(25)]
    w.close()


def test_split_by_duration_and_size(tmp_path):
    w = bag.BagWriter(tmp_path / "d", split_duration=2.0)
    w.add_topic("/x", "std_msgs/msg/Float64")
    for i in range(50):  # 5 s at 10 Hz
        w.write("/x", 10**12 + i * 100_000_000, synthetic.float64_msg(i))
    w.close()
    info = bag.read_metadata(tmp_path / "d")
    assert info["relative_file_paths"] == ["d_0.mcap", "d_1.mcap", "d_2.mcap"]
    assert [f["message_count"] for f in info["files"]] == [20, 20, 10]
    assert all(f["duration"]["nanoseconds"] < 2_000_000_000 for f in info["files"])
    with bag.BagReader(tmp_path / "d") as r:
        vals = [r.decode(t, raw).data for t, _, raw in r.messages()]
    assert vals == [float(i) for i in range(50)]

    w = bag.BagWriter(tmp_path / "s", split_size=4000, chunk_interval=0.5)
    w.add_topic("/x", "std_msgs/msg/String")
    for i in range(200):
        w.write("/x", 10**12 + i * 50_000_000, synthetic.string_msg(f"{i:04d}" + "ab" * 40))
    w.close()
    info = bag.read_metadata(tmp_path / "s")
    assert len(info["files"]) >= 3
    assert sum(f["message_count"] for f in info["files"]) == 200
    with bag.BagReader(tmp_path / "s") as r:
        assert [r.decode(t, raw).data[:4] for t, _, raw in r.messages()] == [
            f"{i:04d}" for i in range(200)
        ]


def test_labels_changed_while_recording_are_in_the_file(tmp_path):
    w = bag.BagWriter(tmp_path / "b", custom_data={"morvarid.source": "field"})
    w.add_topic("/x", "std_msgs/msg/Float64")
    w.write("/x", 10**9, synthetic.float64_msg(1.0))
    w.set_custom_data("morvarid.source", "simulated")
    w.flush()
    scan = repair.scan_mcap(tmp_path / "b" / "b_0.mcap")
    assert bag._custom_from_mcap_records(scan.metadata)["morvarid.source"] == "simulated"
    w.close()
    assert bag.read_metadata(tmp_path / "b")["custom_data"]["morvarid.source"] == "simulated"


def test_bad_use_is_refused_clearly(tmp_path):
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "x").write_text("x")
    with pytest.raises(bag.BagError, match="not empty"):
        bag.BagWriter(tmp_path / "full")
    w = bag.BagWriter(tmp_path / "b")
    with pytest.raises(bag.BagError, match="not added"):
        w.write("/nope", 1, b"\x00\x01\x00\x00")
    with pytest.raises(bag.BagError, match="unknown message type"):
        w.add_topic("/y", "no_pkg/msg/Nothing")
    with pytest.raises(bag.BagError, match="compression"):
        bag.BagWriter(tmp_path / "c", compression="gzip")
    w.close()
    with pytest.raises(bag.BagError, match="closed"):
        w.write("/nope", 1, b"")


def test_reader_finds_namespaced_topics_and_qos(tmp_path):
    synthetic.write_survey_bag(tmp_path / "b", n_lines=1, length=30.0, namespace="/morvarid")
    with bag.BagReader(tmp_path / "b") as r:
        assert r.find("odometry/filtered") == "/morvarid/odometry/filtered"
        assert r.find("gnss/fix") is None
        assert r.simulated
        (q,) = r.offered_qos("/morvarid/mission/path")
        assert q["durability"] == "transient_local"
    assert bag.adapt_qos([q])["durability"] == "transient_local"
    mixed = [bag.qos_dict("reliable"), bag.qos_dict("best_effort")]
    assert bag.adapt_qos(mixed)["reliability"] == "best_effort"
    assert bag.default_qos("/ns/imu/data")["reliability"] == "best_effort"
    assert bag.default_qos("/control_mode")["durability"] == "transient_local"


def test_info_prints_the_bag_and_flags_a_cut_one(tmp_path, capsys):
    _write_small(tmp_path / "b")
    assert bag.info_main([str(tmp_path / "b")]) == 0
    out = capsys.readouterr().out
    assert "Storage id:        mcap" in out and "Messages:          121" in out
    assert "Topic: /odometry/filtered | Type: nav_msgs/msg/Odometry | Count: 120" in out
    assert "Source:            simulated" in out
    data = (tmp_path / "b" / "b_0.mcap").read_bytes()
    (tmp_path / "b" / "b_0.mcap").write_bytes(data[: len(data) // 2])
    assert bag.info_main([str(tmp_path / "b")]) == 1
    assert "morvarid bag repair" in capsys.readouterr().err


def test_v8_qos_strings_are_understood():
    text = yaml.safe_dump([{"history": 1, "depth": 5, "reliability": 2, "durability": 1,
                            "deadline": {"sec": 0, "nsec": 0}, "lifespan": {"sec": 0, "nsec": 0},
                            "liveliness": 1, "liveliness_lease_duration": {"sec": 0, "nsec": 0},
                            "avoid_ros_namespace_conventions": False}])  # fmt: skip
    (q,) = bag._v8_qos(text)
    assert (q["history"], q["reliability"], q["durability"], q["liveliness"]) == (
        "keep_last",
        "best_effort",
        "transient_local",
        "automatic",
    )
    assert np.isclose(q["depth"], 5)


def test_types_missing_from_rosbags_come_from_the_installed_msg_files(tmp_path):
    """nav_msgs/msg/Goals (new in Jazzy) is not in rosbags' store: loaded from share/."""
    shipped = Path(bag.sys.prefix) / "share" / "nav_msgs" / "msg" / "Goals.json"
    assert shipped.exists()  # the ROS wheels install the interface files here
    msgdef, type_hash = bag.message_definition("nav_msgs/msg/Goals")
    assert msgdef.startswith("std_msgs/Header header\ngeometry_msgs/PoseStamped[] goals")
    assert type_hash in shipped.read_text()  # same RIHS01 as ROS computes
    with bag.BagWriter(tmp_path / "g") as w:
        w.add_topic("/goals", "nav_msgs/msg/Goals")
        T = bag.typestore().types
        msg = T["nav_msgs/msg/Goals"](header=synthetic._header(5.0, "map"), goals=[])
        w.write("/goals", 5 * 10**9, bag.serialize(msg, "nav_msgs/msg/Goals"))
    with bag.BagReader(tmp_path / "g") as r:
        ((_, t, raw),) = list(r.messages())
        assert t == 5 * 10**9 and r.decode("/goals", raw).header.frame_id == "map"


def _write_both(tmp_path, kw, entries):
    paths = []
    for name, many in (("one", False), ("many", True)):
        w = bag.BagWriter(tmp_path / name / "bag", **kw)
        for t in (contract.GNSS_NMEA, contract.GNSS_FIX):
            w.add_topic(t, "std_msgs/msg/String", [bag.default_qos(t)])
        if many:
            half = len(entries) // 2
            w.write_many(entries[:half])
            w.write_many(entries[half:])
        else:
            for topic, ns, data in entries:
                w.write(topic, ns, data)
        w.close()
        paths.append(tmp_path / name / "bag")
    return paths


def test_bag_write_many_is_write_byte_for_byte(tmp_path):
    """write_many (the ingest's batch path) writes the very file write() writes: across
    size-closed chunks, time-closed chunks, times out of order, and a split writer."""
    import random

    rnd = random.Random(3)
    topics = (contract.GNSS_NMEA, contract.GNSS_FIX)
    entries = [
        (
            rnd.choice(topics),
            10**9 + i * 7_000_000 - rnd.randrange(3) * 5_000_000,
            bytes(rnd.randrange(256) for _ in range(rnd.randrange(1, 300))),
        )  # fmt: skip
        for i in range(3000)
    ]
    for kw in ({"chunk_size": 4096, "chunk_interval": 1e9}, {"chunk_interval": 0.5},
               {"split_size": 20000, "chunk_interval": 0.5}):  # fmt: skip
        sub = tmp_path / str(len(list(tmp_path.iterdir())))
        sub.mkdir()
        one, many = _write_both(sub, kw, entries)
        files = sorted(p.name for p in one.iterdir())
        assert files == sorted(p.name for p in many.iterdir())
        assert len(files) >= 2
        for name in files:
            a = (one / name).read_bytes()
            assert a == (many / name).read_bytes(), (kw, name)
        with bag.BagReader(many) as r:
            got = [(c, t, bytes(d)) for c, t, d in r.messages()]
        assert sorted(got, key=lambda e: e[1]) == sorted(entries, key=lambda e: e[1])
