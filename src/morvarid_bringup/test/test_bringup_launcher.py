"""Process-level tests of `morvarid launch` with real project nodes."""

import os
import signal
import time
from pathlib import Path

import yaml
from morvarid_bringup.testing import processes_of_run
from morvarid_common.testing import NodeTestContext

PAIR = str(Path(__file__).parent / "data" / "profiles" / "pair.yaml")


def _pid_of(run_dir: Path, needle: str, timeout: float = 30.0) -> int:
    """The run's process whose command line contains ``needle``."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for p in processes_of_run(run_dir):
            try:
                if needle in " ".join(p.cmdline()):
                    return p.pid
            except Exception:
                continue
        time.sleep(0.1)
    raise AssertionError(f"no process with {needle!r} on its command line in {run_dir}")


def _node_pid(run_dir: Path, node: str) -> int:
    return _pid_of(run_dir, f"__node:={node}")


def test_two_nodes_start_and_a_message_crosses(launch, ros_domain):
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import NavSatFix

    run = launch(PAIR, "--set", "gnss.frame_id=test_gnss")
    assert run.wait_for_output("all 2 nodes are up", timeout=60), run.output()
    fixes = []
    with NodeTestContext(domain_id=ros_domain) as ctx:  # the run's domain
        node = Node("probe", context=ctx.context)
        node.create_subscription(NavSatFix, "gnss/fix", fixes.append, qos_profile_sensor_data)
        ctx.add(node)
        ctx.spin_until(lambda: len(fixes) >= 3, timeout=30)
    assert len(fixes) >= 3, run.output()
    # the fix came from the simulated hull's GNSS pty through the real driver, with the
    # command-line override applied, near the datum of the simulated start
    assert fixes[-1].header.frame_id == "test_gnss"
    assert abs(fixes[-1].latitude - 36.856451) < 1e-4
    assert abs(fixes[-1].longitude - 53.369) < 1e-4
    # the run directory holds the profile and parameters actually used
    used = yaml.safe_load((run.run_dir / "params" / "gnss.yaml").read_text())
    params = used["/**"]["ros__parameters"]
    assert params["port"] == f"{run.run_dir}/dev/gnss"
    assert params["frame_id"] == "test_gnss" and params["use_sim_time"] is True
    prof = yaml.safe_load((run.run_dir / "profile.yaml").read_text())
    assert set(prof["nodes"]) == {"sim_hull", "gnss"}
    assert (run.run_dir / "logs" / "sim_hull.log").exists()
    run.signal(signal.SIGINT)
    assert run.wait(timeout=30) == 128 + signal.SIGINT
    assert "stopping every node" in run.output()


def test_a_dying_node_is_named_and_nothing_is_left_behind(launch):
    run = launch(PAIR)
    assert run.wait_for_output("all 2 nodes are up", timeout=60), run.output()
    pid = _node_pid(run.run_dir, "gnss")
    t_kill = time.monotonic()
    os.kill(pid, signal.SIGKILL)
    assert run.wait_for_output("node gnss died unexpectedly", timeout=10), run.output()
    noticed = time.monotonic() - t_kill
    assert run.wait(timeout=30) == 3
    assert noticed < 2.0, f"the launcher took {noticed:.2f} s to notice"
    assert "killed by signal 9" in run.output()
    # no process of the run is left (the launch fixture checks again at teardown)
    end = time.monotonic() + 5
    while processes_of_run(run.run_dir) and time.monotonic() < end:
        time.sleep(0.1)
    assert processes_of_run(run.run_dir) == []


def test_missing_node_is_named_on_startup_timeout(launch, tmp_path):
    prof = yaml.safe_load(Path(PAIR).read_text())
    # a gnss driver renamed by a remap never shows up under the name the profile expects
    prof["nodes"]["gnss"]["args"] = ["--ros-args", "-r", "__node:=someone_else"]
    path = tmp_path / "renamed.yaml"
    path.write_text(yaml.safe_dump(prof))
    run = launch(str(path), "--startup-timeout", "8")
    assert run.wait(timeout=60) == 4
    assert "never appeared in the ROS graph" in run.output()
    assert "gnss" in run.output().split("never appeared")[1].splitlines()[0]


def test_bad_override_is_refused(launch):
    run = launch(PAIR, "--set", "nosuchnode.x=1")
    assert run.wait(timeout=30) == 2
    assert "no node 'nosuchnode'" in run.output()


def _container_profile(tmp_path: Path, **node_changes) -> str:
    """The pair profile with both nodes in one container process named ``pair``."""
    prof = yaml.safe_load(Path(PAIR).read_text())
    prof["container"] = "pair"
    for node, changes in node_changes.items():
        prof["nodes"][node].update(changes)
    path = tmp_path / "pair_container.yaml"
    path.write_text(yaml.safe_dump(prof, sort_keys=False))  # node order = start order
    return str(path)


def test_nodes_of_a_container_share_one_process_and_a_message_crosses(launch, ros_domain, tmp_path):
    from rclpy.node import Node
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import NavSatFix

    run = launch(_container_profile(tmp_path), "--set", "gnss.frame_id=in_container")
    assert run.wait_for_output("all 2 nodes are up", timeout=60), run.output()
    assert "2 in container pair" in run.output()
    fixes = []
    with NodeTestContext(domain_id=ros_domain) as ctx:
        node = Node("probe", context=ctx.context)
        node.create_subscription(NavSatFix, "gnss/fix", fixes.append, qos_profile_sensor_data)
        ctx.add(node)
        ctx.spin_until(lambda: len(fixes) >= 3, timeout=30)
    assert len(fixes) >= 3, run.output()
    assert fixes[-1].header.frame_id == "in_container"
    # one process for both nodes, with each node's own ROS arguments
    procs = processes_of_run(run.run_dir)
    assert len([p for p in procs if "morvarid_container" in " ".join(p.cmdline())]) == 1
    assert not [p for p in procs if "__node:=" in " ".join(p.cmdline())]
    spec = yaml.safe_load((run.run_dir / "containers" / "pair.json").read_text())
    assert [n["name"] for n in spec["nodes"]] == ["sim_hull", "gnss"]
    assert "__node:=gnss" in spec["nodes"][1]["ros_args"]
    assert (run.run_dir / "logs" / "pair.log").exists()
    run.signal(signal.SIGINT)
    assert run.wait(timeout=30) == 128 + signal.SIGINT


def test_isolated_gives_each_node_of_a_container_its_own_process(launch, tmp_path):
    run = launch(_container_profile(tmp_path), "--isolated")
    assert run.wait_for_output("all 2 nodes are up", timeout=60), run.output()
    assert "in container" not in run.output()
    assert _node_pid(run.run_dir, "gnss") != _node_pid(run.run_dir, "sim_hull")
    run.signal(signal.SIGINT)
    assert run.wait(timeout=30) == 128 + signal.SIGINT


def test_a_dying_container_is_named_with_its_nodes(launch, tmp_path):
    run = launch(_container_profile(tmp_path))
    assert run.wait_for_output("all 2 nodes are up", timeout=60), run.output()
    os.kill(_pid_of(run.run_dir, "morvarid_container"), signal.SIGKILL)
    assert run.wait(timeout=30) == 3
    out = run.output()
    assert "container pair (nodes sim_hull, gnss) died unexpectedly" in out, out
    assert "killed by signal 9" in out


def test_a_node_that_cannot_start_in_a_container_is_named(launch, tmp_path):
    # a parameter of the wrong type: the gnss driver refuses its configuration
    prof = _container_profile(tmp_path, gnss={"set": {"port": "/nonexistent", "baud": "fast"}})
    run = launch(prof)
    assert run.wait(timeout=60) == 3
    out = run.output()
    assert "container pair (nodes sim_hull, gnss) died unexpectedly (exit code 1)" in out, out
    assert "gnss" in out.split("died unexpectedly")[1]
