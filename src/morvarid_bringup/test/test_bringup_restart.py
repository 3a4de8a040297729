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


# ---------------------------------------------------------------------------------------
# process tests: the launcher restarts a killed recorder
# ---------------------------------------------------------------------------------------
def _pid_of(run_dir, needle: str, timeout: float = 60.0, exclude=()) -> int:
    import time

    from morvarid_bringup.testing import processes_of_run

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for p in processes_of_run(run_dir):
            try:
                if p.pid not in exclude and needle in " ".join(p.cmdline()):
                    return p.pid
            except Exception:
                continue
        time.sleep(0.05)
    raise AssertionError(f"no process with {needle!r} in {run_dir}")


def _wait_for(pred, timeout: float, step: float = 0.02) -> float | None:
    """Monotonic time at which ``pred()`` held, None on time-out."""
    import time

    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return time.monotonic()
        time.sleep(step)
    return None


def test_a_killed_recorder_is_restarted_into_a_new_split_until_the_bound(launch, tmp_path):
    import os
    import signal

    import yaml

    prof = {
        "name": "rec_only",
        "nodes": {
            "recorder": {
                "package": "morvarid_bringup",
                "executable": "recorder_node",
                "set": {"output": "$(run_dir)/bag"},
                "on_exit": "restart",
                "max_restarts": 1,
                "restart_delay": 0.2,
            }
        },
    }
    path = tmp_path / "rec_only.yaml"
    path.write_text(yaml.safe_dump(prof))
    run = launch(str(path))
    assert run.wait_for_output("all 1 nodes are up", timeout=90), run.output()
    bagdir = run.run_dir / "bag"
    assert _wait_for(lambda: (bagdir / "bag_0.mcap").exists(), 30)
    first = _pid_of(run.run_dir, "__node:=recorder")
    os.kill(first, signal.SIGKILL)
    assert run.wait_for_output("restarted recorder (restart 1", timeout=30), run.output()
    assert "node recorder died (killed by signal 9)" in run.output()
    assert "restart 1 of 1" in run.output()
    assert _wait_for(lambda: (bagdir / "bag_1.mcap").exists(), 30), run.output()
    assert (bagdir / "bag_0.mcap").stat().st_size > 0  # the first split is still there
    log_path = run.run_dir / "logs" / "recorder.log"
    assert _wait_for(lambda: "new split bag_1.mcap" in log_path.read_text(), 30)
    second = _pid_of(run.run_dir, "__node:=recorder", exclude=(first,))
    os.kill(second, signal.SIGKILL)  # past the bound: the death ends the run
    assert run.wait(timeout=30) == 3, run.output()
    assert "node recorder died (killed by signal 9) after 1 restarts: giving up" in run.output()
    assert "restarted during the run: recorder 1x" in run.output()
    assert "--- restart 1 by the launcher ---" in log_path.read_text()
