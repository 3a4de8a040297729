"""Issue 21: a recorder the launcher restarts (``on_exit: restart``) adds a split, not
overwriting the bag, and the gap is in its metadata and in ``morvarid bag info``."""

from __future__ import annotations

import json

import pytest
from std_msgs.msg import Float64

from morvarid_bag import bag, repair
from morvarid_bringup import profiles

S = 1_000_000_000


def _write(w: bag.BagWriter, t0: float, t1: float, topic="/thrusters/port/thrust") -> int:
    from rclpy.serialization import serialize_message

    w.add_topic(topic, "std_msgs/msg/Float64")
    n = round((t1 - t0) * 10.0)
    for i in range(n):
        t = t0 + i / 10.0
        w.write(topic, round(t * S), serialize_message(Float64(data=t)))
    return n


def test_a_resumed_bag_gets_a_new_split_and_its_gap(tmp_path, capsys):
    path = tmp_path / "bag"
    first = bag.BagWriter(path, custom_data={"morvarid.source": "simulated"})
    early = _write(first, 100.0, 101.0, topic="/early")  # only before the restart
    n1 = _write(first, 100.0, 110.0)
    slow = _write(first, 100.0, 109.0, topic="/slow")  # in both files, late in the second
    first.flush()
    first._file.stream.close()  # SIGKILL: the file is cut after its last closed chunk
    with pytest.raises(bag.BagError, match="not overwriting"):
        bag.BagWriter(path)
    second = bag.BagWriter(
        path, resume=True, resume_note="recorder restarted (restart 1)", custom_data={}
    )
    assert second.files[0].path == "bag_1.mcap"
    assert second.repair_earlier() == ["bag_0.mcap"]  # in a child process, meanwhile
    late = _write(second, 112.5, 113.0, topic="/late")  # only after it: a new channel id
    n2 = _write(second, 112.5, 120.0)
    slow += _write(second, 114.0, 120.0, topic="/slow")
    second.close()  # then that child rebuilds metadata.yaml over both files
    assert _wait_for(lambda: not bag.bag_health(path), 120, step=0.2), bag.bag_health(path)
    info = bag.read_metadata(path)
    assert info["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap"]
    assert info["message_count"] == early + n1 + late + n2 + slow
    (gap,) = json.loads(info["custom_data"][bag.GAPS_KEY])
    assert gap["file"] == "bag_1.mcap" and gap["why"] == "recorder restarted (restart 1)"
    assert (gap["from_ns"], gap["to_ns"]) == (round(109.9 * S), round(112.5 * S))
    assert abs(gap["seconds"] - 2.6) < 0.01
    # per topic where it differs from the file's: /slow from 108.9 to 114.0 s
    assert gap["topics"] == {
        "/slow": {"from_ns": round(108.9 * S), "to_ns": round(114.0 * S), "seconds": 5.1}
    }
    assert info["custom_data"]["morvarid.source"] == "simulated"  # from the first file
    with bag.BagReader(path) as r:
        times = [t for _, t, _ in r.messages(["/thrusters/port/thrust"])]
        # every topic keeps its channel id in both files: read across the split
        assert len(list(r.messages(["/early"]))) == early
        assert len(list(r.messages(["/late"]))) == late
    assert len(times) == n1 + n2 and times == sorted(times)
    assert bag.info_main([str(path)]) == 0
    out = capsys.readouterr().out
    assert "Gaps:              2.600 s from" in out and "before bag_1.mcap" in out
    assert "/slow: 5.100 s from" in out
    # bag repair, run again later, finds the same gap
    summary = repair.repair(path, force=True)
    assert json.loads(bag.read_metadata(path)["custom_data"][bag.GAPS_KEY]) == [gap]
    assert summary["message_count"] == early + n1 + late + n2 + slow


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


def _boat_on_the_simulator(tmp_path, speedup: float):
    """The boat profile with the simulated hull in place of the boat: its drivers on the
    simulator's pseudo-terminals, sim time, auto armed (no office here to start it), the
    short two-line test mission; the guidance ends the run at the mission's end."""
    import yaml
    from morvarid_common.paths import share_dir

    pdir = share_dir("morvarid_bringup") / "profiles"
    boat = yaml.safe_load((pdir / "boat.yaml").read_text())
    sim = yaml.safe_load((pdir / "sim.yaml").read_text())
    nodes = {"sim_hull": sim["nodes"]["sim_hull"], **boat["nodes"]}
    # not boat_ports.yaml: the simulator's ptys, the motor board's too (the sim profile's
    # hull takes its thrust from the simulated board)
    for n in ("gnss", "compass", "imu", "sonar", "motor_board"):
        nodes[n]["parameters"] = nodes[n]["parameters"][:1]
        nodes[n]["set"] = dict(sim["nodes"][n]["set"])
    nodes["sim_hull"]["set"].update(
        {"speedup": speedup, "x0": [-12.0, -3.0], "yaw0": 0.0}  # near the first line
    )
    nodes["planner"]["set"] = {"mission_file": str(MISSION)}
    nodes["guidance"].update({"set": {"exit_when_complete": True}, "on_exit": "shutdown"})
    nodes["mode_arbiter"]["set"]["auto_armed_at_start"] = True
    nodes["shore_link"]["set"] = {"port": 0}
    nodes["recorder"]["set"]["simulated"] = True
    boat.update({"name": "boat_on_sim", "use_sim_time": True, "nodes": nodes})
    path = tmp_path / "boat_on_sim.yaml"
    path.write_text(yaml.safe_dump(boat, sort_keys=False))
    return path


MISSION = __import__("pathlib").Path(__file__).parent / "data" / "missions" / "short_box.yaml"


def test_recorder_killed_mid_survey_on_the_boat_profile_the_survey_goes_on(
    launch, tmp_path, ros_domain
):
    """Issue 21: SIGKILL to the recorder of the boat profile (against the simulator)
    mid-survey: the survey goes on, a new split appears within 2 s, and the report over
    both splits loses only the seconds around the kill."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from diagnostic_msgs.msg import DiagnosticArray
    from morvarid_common.testing import NodeTestContext
    from nav_msgs.msg import Odometry
    from rclpy.node import Node
    from std_msgs.msg import String

    speedup = 3.0
    run = launch(str(_boat_on_the_simulator(tmp_path, speedup)))
    bagdir = run.run_dir / "bag"
    progress: list[tuple[float, dict]] = []
    with NodeTestContext(domain_id=ros_domain) as ctx:
        probe = Node("probe", context=ctx.context)
        probe.create_subscription(
            String,
            "guidance/progress",
            lambda m: progress.append((time.monotonic(), json.loads(m.data))),
            10,
        )
        # the recorders' own count of written messages: when the new one writes
        written: list[tuple[float, int]] = []

        def on_diag(msg):
            for st in msg.status:
                if st.name == "recorder":
                    kv = {x.key: x.value for x in st.values}
                    written.append((time.monotonic(), int(kv.get("messages", 0))))

        probe.create_subscription(DiagnosticArray, "diagnostics", on_diag, 50)
        # what the EKF published, as the recorder should have it (header stamps)
        live: list[int] = []
        probe.create_subscription(
            Odometry,
            "odometry/filtered",
            lambda m: live.append(m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec),
            100,
        )
        ctx.add(probe)

        def surveying(frac: float) -> bool:
            p = progress[-1][1] if progress else {}
            return p.get("line") == 1 and float(p.get("fraction") or 0.0) >= frac

        # mid-survey: a good way along the first line
        assert ctx.spin_until(lambda: surveying(0.2) or run.proc.poll() is not None, 300)
        assert run.proc.poll() is None, run.output()[-3000:]
        assert (bagdir / "bag_0.mcap").exists() and not (bagdir / "bag_1.mcap").exists()
        pid = _pid_of(run.run_dir, "__node:=recorder")
        t_kill = time.monotonic()
        os.kill(pid, signal.SIGKILL)
        while not (bagdir / "bag_1.mcap").exists() and time.monotonic() - t_kill < 30:
            ctx.spin_for(0.01)
        t_split = time.monotonic()
        new_split_s = t_split - t_kill
        # the new recorder's first written messages (its diagnostics count them)
        assert ctx.spin_until(lambda: any(t > t_split and n > 0 for t, n in written), 60)
        first_write_s = next(t for t, n in written if t > t_split and n > 0) - t_kill
        # the survey goes on meanwhile and after
        assert ctx.spin_until(lambda: progress[-1][0] > t_split + 2.0, 30)
        frac_then = float(progress[-1][1].get("fraction") or 0)
        assert ctx.spin_until(
            lambda: float(progress[-1][1].get("fraction") or 0) > frac_then + 0.02, 30
        )
    assert (bagdir / "bag_1.mcap").exists(), run.output()[-3000:]
    # 2 s on a machine with a core to spare; a recorder process's cold start (Python
    # imports, rclpy node, parameters) takes longer in proportion on an overloaded one
    load = max(1.0, os.getloadavg()[0] / (os.cpu_count() or 1))
    bound = 2.0 if load <= 1.5 else 2.0 * load
    assert new_split_s <= bound, (
        f"the new split appeared {new_split_s:.2f} s after the kill (load {load:.1f}/core)"
    )
    code = run.wait(timeout=400)
    out = run.output()
    assert code == 0, out[-4000:]
    assert "node guidance finished (exit 0): ending the run" in out
    assert "node recorder died (killed by signal 9)" in out and "restarted recorder" in out
    # the recorder's close, or on a loaded machine its repair child just after, rebuilds
    # metadata.yaml over both files
    assert _wait_for(lambda: not bag.bag_health(bagdir), 180, step=0.5), bag.bag_health(bagdir)
    info = bag.read_metadata(bagdir)
    assert info["relative_file_paths"] == ["bag_0.mcap", "bag_1.mcap"]
    (gap,) = json.loads(info["custom_data"][bag.GAPS_KEY])
    # the seconds around the kill, in sim time: from the killed recorder's last flushed
    # chunk (flush_period 0.5 s, chunk_interval 1 s of sim time) to the new recorder's
    # first write (seen on its diagnostics, up to 1 s late), at the speed-up
    bound = speedup * (first_write_s + 0.5) + 1.0
    assert gap["seconds"] <= bound, (gap, first_write_s)
    with bag.BagReader(bagdir) as r:
        recorded = set()
        for t, _, raw in r.messages(["/odometry/filtered"]):
            st = r.decode(t, raw).header.stamp
            recorded.add(st.sec * 1_000_000_000 + st.nanosec)
    # every odometry message the EKF published is in the bag, but for the gap's on this
    # topic (the gap's per-topic entry: the new recorder matches its subscriptions one by
    # one, so odometry may start later than the file; a quiet run once lost 20 of 898
    # there before the gap had per-topic edges); log times are reception times, so the
    # stamps of its edges are up to 1 s earlier (and but for what the EKF published before
    # the first recorder had subscribed: the probe may start a few messages earlier)
    og = (gap.get("topics") or {}).get("/odometry/filtered", gap)
    lo, hi = og["from_ns"] - 2 * S, og["to_ns"] + S
    first = min(recorded)
    missing = [t for t in live if t >= first and t not in recorded and not lo <= t <= hi]
    in_gap = [t for t in live if lo <= t <= hi and t not in recorded]
    assert len(missing) <= 0.01 * len(live), (len(missing), len(live))
    rep = subprocess.run(
        [sys.executable, "-m", "morvarid_bringup.cli", "report", str(bagdir), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert rep.returncode == 0, rep.stderr
    lines = json.loads(rep.stdout)
    assert [ln["direction"] for ln in lines] == ["W->E", "E->W"]
    for ln in lines:
        assert ln["simulated"] is True
        assert ln["truth"]["n"] > 50 and ln["truth"]["sd"] < 0.5, ln
    print(
        f"load {load:.1f} per core: new split {new_split_s:.2f} s after the kill, first "
        f"write {first_write_s:.2f} s after it; odometry: {len(live)} published, "
        f"{len(in_gap)} lost in its gap ({og['seconds']:.2f} s), {len(missing)} elsewhere; gap {gap['seconds']:.2f} s of sim "
        f"time at {speedup:g}x; per-line n {[ln['truth']['n'] for ln in lines]}"
    )
