"""Process test: the boat profile against the simulated motor board (all simulated).

The boat profile (profiles/boat.yaml) as the boat runs it - drivers, motor_board_node,
EKF, planner, guidance, mixer, mode arbiter (auto not armed at start), shore link,
recorder - with every port pointed at the simulator's ptys (``$(run_dir)/dev/...``), and
``sim_hull`` added with ``thrust_source: board``: the thrust reaches the simulated hull
only through motor_board_node's PWM frames and the simulated board. On sim time with a
speed-up (the only changes to the boat profile besides the ports; the recorder is left
out, see the test). One run, in order:

1. the office's ``start``: a survey runs with the thrust going through the board;
2. the simulated RC transmitter switched on mid-line (``morvarid rc on``): RC drives at
   the arbiter's next step; switched off: auto again after the RC time-out;
3. the board's cable pulled for 4 s (``morvarid rc unplug 4``): the simulated board's
   own watchdog puts the motors to zero within its 0.5 s, motor_board_node reports
   ERROR on /diagnostics, and both recover when it is plugged back in;
4. the e-stop: zero thrust at once, still zero after the button is released, thrust
   again only after the operator's reset (``board/request reset``).
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys
import threading
import time

import pymap3d
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Vector3Stamped, WrenchStamped
from morvarid_common.paths import share_dir
from morvarid_common.timeutil import stamp_to_sec
from morvarid_control.mode_arbiter_node import LATCHED
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Bool, String

DATUM = (36.856451, 53.369, 0.0)
SPEEDUP = 3.0
WATCHDOG = 0.5  # the simulated board's (and the protocol's) command watchdog, s


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _mission(path) -> None:
    corners = []
    for e, n in ((0.0, 0.0), (70.0, 0.0), (70.0, 20.0), (0.0, 20.0)):
        lat, lon, _ = pymap3d.enu2geodetic(e, n, 0.0, *DATUM)
        corners.append([round(float(lat), 9), round(float(lon), 9)])
    m = {"name": "board_box", "corners": corners, "line_spacing": 20.0, "point_spacing": 1.0}
    m.update(speed=1.1, lead_in=5.0, lead_out=3.0)
    path.write_text(yaml.safe_dump({"mission": m}))


def boat_on_the_simulator(tmp_path):
    """boat.yaml with its ports on the simulator's ptys and the simulated hull added."""
    share = share_dir("morvarid_bringup") / "profiles"
    prof = yaml.safe_load((share / "boat.yaml").read_text())
    sim = yaml.safe_load((share / "sim.yaml").read_text())
    nodes = prof["nodes"]
    dev = "$(run_dir)/dev/"
    hull = sim["nodes"]["sim_hull"]
    hull["set"].update(thrust_source="board", speedup=SPEEDUP)
    prof["nodes"] = {"sim_hull": hull, **nodes}
    for name in ("gnss", "compass", "imu"):
        nodes[name]["set"] = {"port": dev + name}
    nodes["sonar"]["set"] = {"ports": [dev + f"sonar_{s}" for s in ("port", "center", "stbd")]}
    nodes["motor_board"]["set"] = {"port": dev + "board", "battery_location": "simulated"}
    mission = tmp_path / "board_box.yaml"
    _mission(mission)
    nodes["planner"]["set"] = {"mission_file": str(mission)}
    secret = tmp_path / "shore.secret"
    secret.write_text("board-process-test-secret-0123456789\n")
    os.chmod(secret, 0o600)
    nodes["shore_link"]["set"] = {"port": _free_port(), "secret_file": str(secret)}
    nodes["recorder"]["set"] = {"output": "$(run_dir)/bag", "simulated": True}
    prof.update(name="boat_on_sim", use_sim_time=True, container="graph")
    path = tmp_path / "boat_on_sim.yaml"
    path.write_text(yaml.safe_dump(prof, sort_keys=False))
    return path


def rc(domain: int, *args: str) -> None:
    """``morvarid rc ...`` (the command line a tester would type)."""
    cmd = [sys.executable, "-m", "morvarid_bringup.cli", "rc", "--domain-id", str(domain)]
    out = subprocess.run([*cmd, *args], capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stdout + out.stderr


class Probe:
    """Everything the test watches, with the sim time (last /clock) of each arrival."""

    def __init__(self, domain: int):
        self.ctx = rclpy.context.Context()
        rclpy.init(context=self.ctx, domain_id=domain)
        n = self.node = rclpy.create_node("board_probe", context=self.ctx)
        self.t = 0.0
        self.modes: list = []
        self.thrust: list = []  # (t, port N, stbd N, state) applied by the simulated board
        self.states: list = []
        self.board_diag: list = []  # (t, level, message)
        self.estop: list = []
        self.pwm: list = []  # (t, port us, stbd us) acknowledged to the IPC
        self.progress: list = []
        self.rc_cmds: list = []
        n.create_subscription(
            Clock,
            "clock",
            self._clock,
            QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT),
        )
        n.create_subscription(
            String, "control_mode", lambda m: self._add(self.modes, m.data), LATCHED
        )
        n.create_subscription(
            Vector3Stamped,
            "sim/board/thrust",
            lambda m: self.thrust.append(
                (stamp_to_sec(m.header.stamp), m.vector.x, m.vector.y, "ADEW"[int(m.vector.z)])
            ),
            50,
        )
        n.create_subscription(
            String, "sim/board/state", lambda m: self._add(self.states, m.data), LATCHED
        )
        n.create_subscription(Bool, "board/estop", lambda m: self._add(self.estop, m.data), LATCHED)
        n.create_subscription(
            Vector3Stamped,
            "board/pwm",
            lambda m: self.pwm.append((stamp_to_sec(m.header.stamp), m.vector.x, m.vector.y)),
            50,
        )
        n.create_subscription(
            String, "guidance/progress", lambda m: self._add(self.progress, json.loads(m.data)), 10
        )
        n.create_subscription(
            WrenchStamped, "cmd/rc", lambda m: self._add(self.rc_cmds, m.wrench.force.x), 10
        )
        n.create_subscription(DiagnosticArray, "diagnostics", self._diag, 50)
        self.request = n.create_publisher(String, "control/request", 10)
        self.board_request = n.create_publisher(String, "board/request", 10)
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(n)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.ex.spin_once(timeout_sec=0.05)

    def _clock(self, m):
        self.t = stamp_to_sec(m.clock)

    def _add(self, lst, v):
        lst.append((self.t, v))

    def _diag(self, msg):
        for s in msg.status:
            if s.name == "motor_board: board":
                self.board_diag.append((self.t, s.level[0], s.message))

    def mode(self):
        return self.modes[-1][1] if self.modes else None

    def wait(self, pred, timeout: float, what: str = "") -> None:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if pred():
                return
            time.sleep(0.05)
        raise AssertionError(f"timed out waiting for {what}: mode {self.mode()}, t {self.t:.1f}")

    def close(self):
        self._stop.set()
        self._thread.join(5.0)
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


def moving(probe, since: float) -> bool:
    return any(t > since and (abs(p) > 5.0 or abs(s) > 5.0) for t, p, s, _ in probe.thrust)


def test_boat_profile_drives_the_simulated_board(launch, tmp_path, ros_domain):
    run = launch(str(boat_on_the_simulator(tmp_path)))
    assert run.wait_for_output("nodes are up after", timeout=180), run.output()[-3000:]
    probe = Probe(ros_domain)
    try:
        p = probe
        p.wait(lambda: p.request.get_subscription_count() > 0, 60, "the arbiter")
        p.wait(lambda: p.states and p.states[-1][1] == "A", 60, "the board armed by the IPC")
        p.request.publish(String(data=json.dumps({"id": "go", "request": "start"})))
        # 1. a survey line under way, the thrust through the board
        p.wait(lambda: p.mode() == "auto", 60, "auto after start")
        p.wait(
            lambda: p.progress and p.progress[-1][1].get("state") == "running",
            240,
            "a survey line",
        )
        t_line = p.t
        p.wait(lambda: moving(p, t_line), 30, "thrust through the board")
        assert any(pp > 1530 for _, pp, _ in p.pwm if _ > t_line)  # PWM acked by the board

        # 2. RC on mid-line: takes over at once; off: auto after the RC time-out (1.5 s)
        rc(ros_domain, "on", "--throttle", "0.3")
        p.wait(lambda: p.mode() == "rc", 30, "RC takeover")
        t_first_rc = next(t for t, _ in p.rc_cmds)
        t_rc = next(t for t, m in p.modes if m == "rc")
        assert t_rc - t_first_rc <= 0.25, (t_first_rc, t_rc)  # the arbiter's next steps
        rc(ros_domain, "off")
        n_rc = len(p.rc_cmds)
        p.wait(lambda: p.mode() == "auto" and p.modes[-1][0] > t_rc, 60, "auto after RC off")
        t_last_rc = max(t for t, _ in p.rc_cmds[:n_rc])
        t_back = p.modes[-1][0]
        assert 1.5 - 0.2 <= t_back - t_last_rc <= 1.5 + 0.5, (t_last_rc, t_back)

        # 3. the board unplugged for 4 s: ERROR comes after the node's lost_timeout (1 s),
        # so 2 s left a 1 s window that one late 1 Hz diagnostics tick missed on a loaded
        # machine (CI beside a CPU hog)
        p.wait(lambda: moving(p, t_back + 1.0), 30, "moving again after RC")
        t0 = p.thrust[-1][0]
        rc(ros_domain, "unplug", "4")
        p.wait(lambda: any(t > t0 and s == "W" for t, *_, s in p.thrust), 30, "board watchdog")
        t_w, tp, ts, _ = next(e for e in p.thrust if e[0] > t0 and e[3] == "W")
        assert (tp, ts) == (0.0, 0.0)
        last_ack = max(t for t, *_ in p.pwm if t <= t_w)
        # motors zero within the watchdog of the last frame the board acknowledged
        assert t_w - last_ack <= WATCHDOG + 0.1, (last_ack, t_w)
        p.wait(lambda: any(t > t0 and lvl == 2 for t, lvl, _ in p.board_diag), 30, "ERROR")
        p.wait(lambda: moving(p, t_w + 1.0), 60, "thrust again after plugging back in")
        p.wait(lambda: p.board_diag[-1][1] == 0, 30, "board diagnostics OK again")

        # 4. e-stop: zero at once; released: still zero; reset: thrust again
        t1 = p.thrust[-1][0]
        rc(ros_domain, "estop", "press")
        p.wait(lambda: any(t > t1 and s == "E" for t, *_, s in p.thrust), 30, "e-stop")
        t_e, tp, ts, _ = next(e for e in p.thrust if e[0] > t1 and e[3] == "E")
        assert (tp, ts) == (0.0, 0.0)  # the same step as the button
        p.wait(lambda: p.estop and p.estop[-1][1] is True, 30, "board/estop true")
        p.wait(lambda: any(t > t_e and lvl == 2 for t, lvl, _ in p.board_diag), 30, "ERROR")
        rc(ros_domain, "estop", "release")
        t_rel = p.t
        p.wait(lambda: p.t > t_rel + 3.0, 60, "3 s after the release")
        assert not moving(p, t_e), "thrust after the e-stop without a reset"
        assert p.thrust[-1][3] == "E" and p.states[-1][1] == "E"
        t_reset = p.thrust[-1][0]
        rc(ros_domain, "reset")
        p.wait(lambda: moving(p, t_reset), 60, "thrust after the reset")
        first = next(e for e in p.thrust if e[0] > t_e and e[3] != "E")
        assert first[0] >= t_reset and first[3] == "D"  # reset: disarmed, then armed by the IPC
        p.wait(lambda: p.estop[-1][1] is False, 30, "board/estop false")
        print(
            f"(simulated) RC took over {t_rc - t_first_rc:.3f} s after its first command, "
            f"handed back {t_back - t_last_rc:.3f} s after its last; unplugged: motors zero "
            f"{t_w - last_ack:.3f} s after the last acknowledged frame"
        )
    except AssertionError as exc:
        raise AssertionError(f"{exc}\n--- launcher output:\n{run.output()[-4000:]}") from None
    finally:
        probe.close()
    assert "Traceback" not in run.output(), run.output()[-3000:]
