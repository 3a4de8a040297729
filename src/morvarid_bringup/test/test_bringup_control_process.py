"""Process-level tests: the simulated graph with the mode arbiter and the shore link.

The sim profile (morvarid_bringup/profiles/sim.yaml) plus ``mode_arbiter`` and
``shore_link``, with the mixer reading the arbiter's ``control/cmd_wrench``; started
through ``morvarid launch`` (the ``launch`` fixture, its own ROS_DOMAIN_ID, every
process killed at teardown). Everything here is simulated.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time

import psutil
import pymap3d
import rclpy
import yaml
from geometry_msgs.msg import WrenchStamped
from morvarid_bringup.testing import processes_of_run
from morvarid_common.paths import share_dir
from morvarid_common.testing import NodeTestContext
from morvarid_control.mode_arbiter_node import LATCHED
from morvarid_control.shore_client import MessageCollector, ShoreClient
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import Float64, String

SECRET = "process-test-secret-0123456789"
DATUM = (36.856451, 53.369, 0.0)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def control_profile(tmp_path, port: int, guidance_on_exit: str, planner: dict | None = None):
    """The sim profile with the two control nodes added; returns (profile path, secret file)."""
    secret = tmp_path / "shore.secret"
    secret.write_text(SECRET + "\n")
    os.chmod(secret, 0o600)
    prof = yaml.safe_load((share_dir("morvarid_bringup") / "profiles" / "sim.yaml").read_text())
    nodes = prof["nodes"]
    nodes["mixer"].setdefault("set", {})["cmd_topic"] = "control/cmd_wrench"
    nodes["guidance"]["on_exit"] = guidance_on_exit
    if planner:
        nodes["planner"].setdefault("set", {}).update(planner)
    nodes["mode_arbiter"] = {
        "package": "morvarid_control",
        "executable": "mode_arbiter_node",
        "parameters": ["morvarid_control/config/mode_arbiter.yaml"],
    }
    nodes["shore_link"] = {
        "package": "morvarid_control",
        "executable": "shore_link_node",
        "parameters": ["morvarid_control/config/shore_link.yaml"],
        "set": {"port": port, "secret_file": str(secret)},
    }
    prof["name"] = "sim_control"
    path = tmp_path / "sim_control.yaml"
    path.write_text(yaml.safe_dump(prof))
    return path, secret


def connect(port: int, run, timeout: float = 90.0) -> ShoreClient:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            c = ShoreClient("127.0.0.1", port)
            c.authenticate(SECRET.encode())
            return c
        except OSError:
            if run.proc.poll() is not None:
                break
            time.sleep(0.5)
    raise AssertionError(f"shore link never came up:\n{run.output()[-3000:]}")


def _corners(width: float, height: float) -> list[list[float]]:
    out = []
    for e, n in ((0.0, 0.0), (width, 0.0), (width, height), (0.0, height)):
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *DATUM)
        out.append([round(float(lat), 9), round(float(lon), 9)])
    return out


def test_mission_sent_by_morvarid_shore_is_planned_and_surveyed(launch, tmp_path, ros_domain):
    port = _free_port()
    path, secret = control_profile(
        tmp_path, port, guidance_on_exit="shutdown", planner={"mission_file": ""}
    )
    mission = tmp_path / "office.yaml"
    mission.write_text(
        yaml.safe_dump(
            {
                "mission": {
                    "name": "office_box",
                    "corners": _corners(40.0, 15.0),
                    "line_spacing": 15.0,
                    "point_spacing": 1.0,
                    "speed": 1.1,
                    "lead_in": 5.0,
                    "lead_out": 3.0,
                }
            }
        )
    )
    run = launch(str(path), "--set", "sim_hull.speedup=5.0")
    # the office sends its mission once the boat's planner listens: a request published
    # before the planner's subscription is matched is not delivered (mission/request is
    # volatile), and the shore link's 10 s answer timeout is 2 s of wall time at 5x
    assert run.wait_for_output("nodes are up after", timeout=120), run.output()[-3000:]
    with NodeTestContext(domain_id=ros_domain) as ctx:
        probe = rclpy.create_node("probe_planner", context=ctx.context)
        ctx.add(probe)
        assert ctx.spin_until(
            lambda: any(
                i.node_name == "planner"
                for i in probe.get_subscriptions_info_by_topic("/mission/request")
            ),
            timeout=60,
        ), "the planner never subscribed to mission/request"
    watcher = connect(port, run)
    reader = MessageCollector(watcher)
    try:
        # the office client: `morvarid shore HOST:PORT --mission FILE --once`
        cli = subprocess.run(
            [
                sys.executable,
                "-m",
                "morvarid_control.shore_client",
                f"127.0.0.1:{port}",
                "--secret-file",
                str(secret),
                "--mission",
                str(mission),
                "--once",
            ],
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert cli.returncode == 0, cli.stdout + cli.stderr
        assert "ack mission" in cli.stdout and "REFUSED" not in cli.stdout
        path_msg = reader.wait(lambda m: m.get("type") == "path", 30.0)
        assert path_msg is not None and len(path_msg["lines"]) == 2
        code = run.wait(timeout=240)  # guidance exits 0 when complete: the run's normal end
        assert code == 0, run.output()[-3000:]
    finally:
        reader.stop()
        watcher.close()
    tel = reader.telemetry()
    assert {m["mode"] for m in tel} >= {"auto"}
    lines = [(m["line"], m["lines"]) for m in tel if m["lines"] is not None]
    assert (2, 2) in lines and (1, 2) in lines
    on_line = [abs(m["cte"]) for m in tel if m["state"] == "running" and m["cte"] is not None]
    assert on_line and max(on_line) < 5.0


def test_rc_gui_loss_and_guidance_kill_in_the_simulated_graph(launch, tmp_path, ros_domain):
    port = _free_port()
    path, _ = control_profile(tmp_path, port, guidance_on_exit="ignore")
    # one process per node: the test kills the guidance's process alone. The simulator's
    # lockstep off: the failsafes are timed here in wall time, as on the boat, and a
    # lockstep waiting for the killed guidance's answer holds sim time (so the arbiter's
    # sim-time auto_timeout) for up to its 0.5 s timeout first; the simulated hull does
    # not move while held, but a wall-clock bound would count the hold
    run = launch(str(path), "--isolated", "--set", "sim_hull.lockstep=false")
    client = connect(port, run)
    reader = MessageCollector(client)
    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=ros_domain)
    node = rclpy.create_node("control_probe", context=ctx)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    modes: list[tuple[float, str]] = []
    thrust: list[tuple[float, str, float]] = []
    node.create_subscription(
        String, "control_mode", lambda m: modes.append((time.monotonic(), m.data)), LATCHED
    )
    for side in ("port", "stbd"):
        node.create_subscription(
            Float64,
            f"thrusters/{side}/thrust",
            lambda m, s=side: thrust.append((time.monotonic(), s, m.data)),
            10,
        )
    wrench: list[tuple[float, float, float]] = []
    node.create_subscription(
        WrenchStamped,
        "control/cmd_wrench",
        lambda m: wrench.append((time.monotonic(), m.wrench.force.x, m.wrench.torque.z)),
        10,
    )
    pub_rc = node.create_publisher(WrenchStamped, "cmd/rc", 10)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ex.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin, daemon=True)
    spinner.start()

    def mode() -> str | None:
        return modes[-1][1] if modes else None

    def wait(pred, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not pred():
            time.sleep(0.05)
        return pred()

    try:
        assert wait(lambda: mode() == "auto", 90.0), (modes, run.output()[-2000:])
        assert reader.wait(lambda m: m.get("type") == "telemetry" and (m["speed"] or 0) > 0.5, 60)
        # RC overrides auto while live, auto resumes when it goes quiet
        for _ in range(30):
            w = WrenchStamped()
            w.wrench.force.x = 50.0
            pub_rc.publish(w)
            time.sleep(0.05)
        assert "rc" in [m for _, m in modes], modes
        assert wait(lambda: mode() == "auto", 10.0), modes
        # gui from the shore link, then the link goes quiet: the configured hold
        for _ in range(20):
            client.send(client.session.command("gui_thrust", port=40.0, stbd=40.0))
            time.sleep(0.1)
        t_last_gui = time.monotonic()
        assert wait(lambda: mode() == "hold", 10.0), modes
        t_hold = next(t for t, m in modes if m == "hold")
        assert 1.5 - 0.2 <= t_hold - t_last_gui <= 1.5 + 1.0, t_hold - t_last_gui
        client.send(client.session.command("set_mode", mode="auto", id="auto"))
        ack = reader.wait(lambda m: m.get("id") == "auto", 10.0)
        assert ack and ack["ok"], ack
        assert wait(lambda: mode() == "auto", 10.0), modes
        assert wait(lambda: any(abs(v) > 5.0 for t, s, v in thrust[-4:]), 10.0)
        # kill the guidance process: thrust to zero within 0.5 s
        guidance = [
            p for p in processes_of_run(run.run_dir) if "guidance_node" in " ".join(p.cmdline())
        ]
        assert len(guidance) == 1
        t_kill = time.monotonic()
        os.kill(guidance[0].pid, signal.SIGKILL)
        psutil.wait_procs(guidance, timeout=5)
        assert wait(lambda: mode() == "stop", 5.0), modes
        time.sleep(1.0)
        # the arbiter's output (the mixer's input) is zero within 0.5 s and stays zero
        after_w = [(t, u, r) for t, u, r in wrench if t > t_kill]
        last_w = max((t for t, u, r in after_w if (u, r) != (0.0, 0.0)), default=t_kill)
        assert all((u, r) == (0.0, 0.0) for t, u, r in after_w if t > last_w)
        zero_w = min(t for t, u, r in after_w if t > last_w)
        # the thrusters follow through the mixer at once (its slew limits only rises)
        after = [(t, s, v) for t, s, v in thrust if t > t_kill]
        last_nonzero = max((t for t, s, v in after if v != 0.0), default=t_kill)
        assert all(v == 0.0 for t, s, v in after if t > last_nonzero)
        zero_t = max(
            min(t for t, s, v in after if t > last_nonzero and s == side)
            for side in ("port", "stbd")
        )
        print(
            f"after the guidance was killed (simulated): control/cmd_wrench zero after "
            f"{zero_w - t_kill:.3f} s, thrusters zero after {zero_t - t_kill:.3f} s"
        )
        assert zero_w - t_kill <= 0.5
        assert zero_t - t_kill <= 0.5
    finally:
        stop.set()
        spinner.join(5.0)
        reader.stop()
        client.close()
        ex.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    assert json.dumps(run.output()).count("Traceback") == 0, run.output()[-3000:]
