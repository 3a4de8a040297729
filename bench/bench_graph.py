"""The whole node graph: GNSS-to-thrust latency, CPU at real time, sim-time speed-up.

Three measurements, each on its own leased ROS_DOMAIN_ID (allocate_domain_id), every
process it starts stopped at the end, on failure too (NodeProcesses, or the launcher in
its own session with its nodes' process groups remembered and killed).

a. latency: ``gnss_node``, ``compass_node`` and ``imu_node`` on three ptys this script
   owns (os.openpty, raw), plus ``ekf_node``, ``planner_node`` (the Caspian mission),
   ``guidance_node``, ``mode_arbiter_node`` and ``mixer_node`` (cmd_topic
   control/cmd_wrench, slew_rate 0), all on the system clock (use_sim_time false). A
   writer process plays a synthetic boat (simulated: East at 1.1 m/s along the first
   survey line, GNSS noise 0.3 m): GGA, then RMC+VTG+GST every 0.2011 s (so the phase
   between the receiver's epochs and the nodes' timers walks through every value in a
   run, as an independent receiver clock's does; at exactly 5 Hz the timer-driven
   latency would be one constant set by the start-up phase), HDT at 10 Hz, $VNYMR at
   50 Hz, and notes the monotonic time just before each GGA write. This process
   listens on the chain and follows each fix through it:

   - ``gnss/fix`` with the GGA's latitude/longitude (parsed from the written text by
     the drivers' own ``nmea.latlon``): the fix's stamp;
   - ``guidance/cmd_wrench``: the first (in arrival order) stamped at or after the fix
     (the guidance stamps its wrench with the odometry it used; with ``publish_on_gnss``
     the EKF stamps the fix-driven odometry with the fix's stamp, counted as "exact");
   - ``control/cmd_wrench``: the first after it with the same (tau_u, tau_r);
   - ``thrusters/port/thrust``: the first after that equal to ``mixer.allocate`` of it
     (exact with slew_rate 0 and no deadband). A fix whose thrust equals the previous
     command's (saturation, zero) is ambiguous and left out (counted).

   Every message is timed by its DDS source timestamp (the publishing node's system
   clock when it published) and received timestamp (this process's middleware), so
   the figures do not include this process's own executor delays. Latency = the
   mixer's publication of that thrust - the GGA write (and, printed too, its reception
   here), median and p99 over >= 200 fixes,
   for the event-driven chain (the defaults: EKF publish_on_gnss, guidance trigger
   odometry, arbiter publish_on_command) and the timer-driven one (EKF 20 Hz timer,
   guidance 10 Hz timer, arbiter 20 Hz timer; the mixer publishes on each command in
   both, as it always did). In the timer-driven chain "stamped at or after the fix" can
   pick an odometry whose timer fired between the fix's stamp and its processing (a few
   ms in 50): those timer-driven figures are lower bounds.
b. cpu: ``morvarid launch`` of a profile for ``--cpu-seconds`` after start-up; psutil CPU
   time (user + system) of every node process / wall time, per node and total, in % of
   one core; the target (<= 25 %) is for the first row. Profiles: sim (use_sim_time,
   clock at 50 Hz, every node in one ``morvarid_container`` process, EventsExecutor)
   with the event-driven and the timer-driven chain; the same with ``--isolated`` (one
   process per node: the per-node figures), and isolated with rclpy's
   SingleThreadedExecutor in every node (the baseline, how the graph ran before);
   bench/data/sim_realtime.yaml (no sim time, no clock) in a container and isolated.
c. speedup: the same seeded simulated survey (bench/data/survey_2lines.yaml: two 60 m
   lines) through ``morvarid launch sim --speedup X`` for X in 1 (twice: the run-to-run
   spread at real time, which is not zero: the drivers stamp on receipt with a sim
   clock that moves in 20 ms ticks, and the closed loop carries such differences on)
   and ``--speedups``; ``morvarid report BAG --json`` of each; the per-line true
   cross-track statistics (sim/ground_truth, simulated) compared with the first speed-1
   run: the max absolute difference of mean, SD and RMSE (the verdict, against
   ``--tolerance``), and of min and max (extremes, printed only), and the achieved
   sim/wall ratio from the clock this script hears. A speed-up "keeps up" when the run
   completed the mission, reached >= 90 % of the asked ratio and stayed within the
   tolerance.

    .venv/bin/python bench/bench_graph.py [--parts latency,cpu,speedup]
        [--latency-seconds 60] [--cpu-seconds 60] [--speedups 2,4,8] [--tolerance 0.05]
        [--keep]

Takes about 25 minutes with every part. Not a test: it prints numbers.
"""

from __future__ import annotations

import argparse
import bisect
import contextlib
import json
import math
import multiprocessing as mp
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import psutil
import yaml
from morvarid_common.paths import config_file
from morvarid_common.runner import EXECUTOR_ENV
from morvarid_common.testing import NodeProcesses, NodeTestContext, allocate_domain_id

BIN = Path(sys.executable).parent
MORVARID = str(BIN / "morvarid")
BENCH = Path(__file__).resolve().parent
DATA = BENCH / "data"
DATUM = (36.856451, 53.369, 0.0)
TEMP_DIRS: list[Path] = []  # run and log directories, removed at the end unless --keep


def _tempdir(prefix: str) -> Path:
    d = Path(tempfile.mkdtemp(prefix=prefix))
    TEMP_DIRS.append(d)
    return d


# chain configurations (node -> parameter overrides)
CHAINS = {
    "event": {
        "ekf": {"publish_on_gnss": True},
        "guidance": {"trigger": "odometry"},
        "mode_arbiter": {"publish_on_command": True},
        "mixer": {"publish_on_command": True},
    },
    "timer": {
        "ekf": {"publish_on_gnss": False},
        "guidance": {"trigger": "timer"},
        "mode_arbiter": {"publish_on_command": False},
        "mixer": {"publish_on_command": True},
    },
}


def _load() -> str:
    la = os.getloadavg()
    return f"load average {la[0]:.1f} {la[1]:.1f} {la[2]:.1f} on {os.cpu_count()} cores"


def _pct(values, q: float) -> float:
    return float(np.percentile(np.asarray(values, dtype=float), q)) if values else math.nan


# --------------------------------------------------------------------------------------
# a. latency
# --------------------------------------------------------------------------------------
def _writer(fds: dict, stop, out_path: str, seed: int) -> None:
    """Child process: the synthetic boat's sentences into the ptys (simulated data)."""
    import pynmea2
    from morvarid_drivers.nmea import latlon
    from morvarid_ekf.conversions import enu_to_geodetic

    from morvarid_sim import sentences as S

    def write(fd: int, data: bytes) -> bool:
        try:
            os.write(fd, data)
            return True
        except (BlockingIOError, OSError):
            return False  # no reader yet and the pty is full: dropped

    rng = np.random.default_rng(seed)
    t0 = time.monotonic()
    wall0 = time.time()  # UTC of the sentences only; timing is monotonic
    nxt = {"gnss": t0, "compass": t0 + 0.013, "imu": t0 + 0.007}
    period = {"gnss": 0.2011, "compass": 0.1, "imu": 0.02}  # gnss: see the docstring
    recs = []
    x0, speed = -20.0, 1.1  # East along the Caspian mission's first line (y = 0)
    while not stop.is_set():
        now = time.monotonic()
        name = min(nxt, key=nxt.get)
        if nxt[name] > now:
            time.sleep(min(nxt[name] - now, 0.05))
            continue
        tau = now - t0
        x = x0 + speed * tau
        if name == "gnss":
            e, n = x + rng.normal(0.0, 0.3), rng.normal(0.0, 0.3)
            lat, lon, _ = enu_to_geodetic(e, n, DATUM)
            utc = wall0 + tau
            gga = S.gga(utc, lat, lon, 0.0)
            p = pynmea2.parse(gga.strip())
            t_w = time.time_ns()  # the system clock, as the DDS source timestamps
            ok = write(fds["gnss"], gga.encode())
            rest = S.rmc(utc, lat, lon, speed, 90.0, 0.0) + S.vtg(90.0, 0.0, speed)
            rest += S.gst(utc, 0.3, 0.3, 0.6)
            write(fds["gnss"], rest.encode())
            recs.append((t_w, latlon(p.lat, p.lat_dir, True), latlon(p.lon, p.lon_dir, False), ok))
        elif name == "compass":
            write(fds["compass"], S.hdt(90.0 + rng.normal(0.0, 0.3)).encode())
        else:
            gyro = tuple(rng.normal(0.0, 0.002, 3))
            acc = (rng.normal(0.0, 0.05), rng.normal(0.0, 0.05), -9.81)
            line = S.vnymr(90.0, 0.0, 0.0, (0.0, 0.2, 0.45), acc, gyro)
            write(fds["imu"], line.encode())
        nxt[name] += period[name]
        if nxt[name] < now - 1.0:  # fell far behind (machine stalled): do not burst
            nxt[name] = now
    Path(out_path).write_text(json.dumps(recs))


def _node_cmd(exe: str, cfg: tuple[str, str] | None, params: dict) -> list[str]:
    cmd = [str(BIN / exe), "--ros-args"]
    if cfg is not None:
        cmd += ["--params-file", str(config_file(*cfg))]
    for k, v in params.items():
        if isinstance(v, bool):
            v = "true" if v else "false"
        cmd += ["-p", f"{k}:={v}"]
    return cmd


class _Listener:
    """This process's subscriptions along the chain. Each message is kept with its DDS
    source timestamp (when its node published it, system clock) and received timestamp
    (when this process's middleware got it), so neither depends on when this process's
    executor came round to it."""

    def __init__(self, domain_id: int):
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
        from sensor_msgs.msg import NavSatFix
        from std_msgs.msg import Float64

        self.ctx = NodeTestContext(domain_id=domain_id).__enter__()  # the run's domain
        self.node = rclpy.create_node("bench_graph_listener", context=self.ctx.context)
        rel = QoSProfile(depth=200, reliability=ReliabilityPolicy.RELIABLE)
        self.fixes: list = []  # (source ns, received ns, stamp ns, lat, lon)
        self.wrenches: list = []  # (source ns, received ns, stamp ns, tau_u, tau_r)
        self.controls: list = []  # (source ns, received ns, tau_u, tau_r)
        self.thrusts: list = []  # (source ns, received ns, T_port)

        def ns(stamp) -> int:
            return stamp.sec * 1_000_000_000 + stamp.nanosec

        def src(info) -> tuple[int, int]:
            return info["source_timestamp"], info["received_timestamp"]

        n = self.node
        n.create_subscription(
            NavSatFix,
            "gnss/fix",
            lambda m, i: self.fixes.append((*src(i), ns(m.header.stamp), m.latitude, m.longitude)),
            qos_profile_sensor_data,
        )
        n.create_subscription(
            WrenchStamped,
            "guidance/cmd_wrench",
            lambda m, i: self.wrenches.append(
                (*src(i), ns(m.header.stamp), m.wrench.force.x, m.wrench.torque.z)
            ),
            rel,
        )
        n.create_subscription(
            WrenchStamped,
            "control/cmd_wrench",
            lambda m, i: self.controls.append((*src(i), m.wrench.force.x, m.wrench.torque.z)),
            rel,
        )
        n.create_subscription(
            Float64,
            "thrusters/port/thrust",
            lambda m, i: self.thrusts.append((*src(i), m.data)),
            rel,
        )
        self.ctx.add(self.node)

    def spin(self, seconds: float, until=None) -> bool:
        if until is None:
            self.ctx.spin_for(seconds)
            return True
        return self.ctx.spin_until(until, timeout=seconds)

    def close(self) -> None:
        self.ctx.__exit__(None, None, None)


def follow_chain(recs, fixes, wrenches, controls, thrusts, mixer_cfg, t_from, t_to) -> dict:
    """Each GGA written in [t_from, t_to] (system clock ns) followed to its thrust.

    Everything is ordered by the publishers' source timestamps (a node publishes its
    output after it received its input). Latencies in ns: to the mixer's publication
    of the thrust ("pub") and to its reception in this process ("recv").
    """
    from morvarid_guidance.mixer import allocate
    from morvarid_model.params import HULLS

    hull = HULLS[mixer_cfg["hull"]]

    def port(tu, tr) -> float:
        return allocate(
            tu, tr, hull, mixer_cfg["max_thrust"], mixer_cfg["reverse_limit"],
            mixer_cfg["yaw_priority"],
        )[0]  # fmt: skip

    fixes, wrenches = sorted(fixes), sorted(wrenches)
    controls, thrusts = sorted(controls), sorted(thrusts)
    lat_s = np.array([f[3] for f in fixes]) if fixes else np.zeros(0)
    lon_s = np.array([f[4] for f in fixes]) if fixes else np.zeros(0)
    w_t = [w[0] for w in wrenches]
    c_t = [c[0] for c in controls]
    th_t = [th[0] for th in thrusts]
    out = {"written": 0, "no_fix": 0, "no_wrench": 0, "no_control": 0, "ambiguous": 0}
    out.update(no_thrust=0, exact=0, pub=[], recv=[], hops=[], matched=[])
    for t_w, lat, lon, ok in recs:
        if not (t_from <= t_w <= t_to) or not ok:
            continue
        out["written"] += 1
        i = np.flatnonzero((np.abs(lat_s - lat) < 1e-8) & (np.abs(lon_s - lon) < 1e-8))
        if i.size == 0:
            out["no_fix"] += 1
            continue
        f_src, _, s_fix = fixes[i[0]][:3]
        k = bisect.bisect_left(w_t, t_w)
        while k < len(wrenches) and wrenches[k][2] < s_fix:
            k += 1
        if k >= len(wrenches):
            out["no_wrench"] += 1
            continue
        w_src, _, s_w, tu, tr = wrenches[k]
        j = bisect.bisect_left(c_t, w_src)
        while j < len(controls) and (controls[j][2], controls[j][3]) != (tu, tr):
            j += 1
        if j >= len(controls):
            out["no_control"] += 1
            continue
        c_src = controls[j][0]
        want = port(tu, tr)
        if k > 0 and abs(port(wrenches[k - 1][3], wrenches[k - 1][4]) - want) < 1e-9:
            out["ambiguous"] += 1
            continue
        m = bisect.bisect_left(th_t, c_src)
        while m < len(thrusts) and abs(thrusts[m][2] - want) >= 1e-9:
            m += 1
        if m >= len(thrusts):
            out["no_thrust"] += 1
            continue
        t_src, t_recv, _ = thrusts[m]
        out["exact"] += int(s_w == s_fix)
        out["pub"].append(t_src - t_w)
        out["recv"].append(t_recv - t_w)
        out["hops"].append((f_src - t_w, w_src - f_src, c_src - w_src, t_src - c_src))
        out["matched"].append((t_w, t_src, want))  # for bench_board.py: on to the PWM frame
    return out


def measure_latency(chain: str, seconds: float, seed: int = 11) -> dict:
    from morvarid_sim.ptys import PtyDevice

    lease = allocate_domain_id()
    log_dir = _tempdir(f"morvarid-bench-graph-lat-{chain}-")
    devs = {n: PtyDevice(n) for n in ("gnss", "compass", "imu")}
    paths = {n: d.open() for n, d in devs.items()}
    stop = mp.get_context("fork").Event()
    rec_path = log_dir / "writes.json"
    writer = mp.get_context("fork").Process(
        target=_writer,
        args=({n: d.master for n, d in devs.items()}, stop, str(rec_path), seed),
        daemon=True,
    )
    over = CHAINS[chain]
    wall = {"use_sim_time": False}
    mixer_cfg = yaml.safe_load(config_file("morvarid_guidance", "mixer.yaml").read_text())
    mixer_cfg = mixer_cfg["mixer"]["ros__parameters"]
    listener = None
    writer.start()
    try:
        with NodeProcesses(lease.domain_id, log_dir=log_dir) as procs:
            drv = "morvarid_drivers"
            procs.start("gnss", _node_cmd("gnss_node", (drv, "gnss.yaml"),
                                          {**wall, "port": paths["gnss"]}))  # fmt: skip
            procs.start("compass", _node_cmd("compass_node", (drv, "compass.yaml"),
                                             {**wall, "port": paths["compass"]}))  # fmt: skip
            procs.start("imu", _node_cmd("imu_node", (drv, "imu.yaml"),
                                         {**wall, "port": paths["imu"]}))  # fmt: skip
            procs.start("ekf", _node_cmd("ekf_node", ("morvarid_ekf", "ekf.yaml"),
                                         {**wall, **over["ekf"]}))  # fmt: skip
            g = "morvarid_guidance"
            procs.start("planner", _node_cmd("planner_node", (g, "planner.yaml"), wall))
            procs.start("guidance", _node_cmd("guidance_node", (g, "guidance.yaml"),
                                              {**wall, **over["guidance"]}))  # fmt: skip
            procs.start("mode_arbiter", _node_cmd(
                "mode_arbiter_node", ("morvarid_control", "mode_arbiter.yaml"),
                {**wall, **over["mode_arbiter"]}))  # fmt: skip
            procs.start("mixer", _node_cmd("mixer_node", (g, "mixer.yaml"), {
                **wall, **over["mixer"], "cmd_topic": "control/cmd_wrench",
                "slew_rate": 0.0}))  # fmt: skip
            listener = _Listener(lease.domain_id)
            # warm: the guidance follows the plan and the arbiter passes it on (auto)
            ok = listener.spin(90.0, lambda: any(c[1] != 0.0 for c in listener.controls))
            if not ok:
                tails = {n: procs.log_text(n)[-600:] for n in ("ekf", "guidance", "planner")}
                raise RuntimeError(f"the chain never produced a command: {tails}")
            listener.spin(3.0)
            t_from = time.time_ns()
            listener.spin(seconds)
            t_to = time.time_ns()
            stop.set()
            writer.join(10.0)
            listener.spin(1.0)  # the last fixes' thrust
            logs = {n: procs.log_text(n) for n in ("ekf", "guidance", "mode_arbiter", "mixer")}
        recs = json.loads(rec_path.read_text())
        res = follow_chain(
            recs,
            listener.fixes,
            listener.wrenches,
            listener.controls,
            listener.thrusts,
            mixer_cfg,
            t_from,
            t_to - 500_000_000,
        )
        span = (t_to - t_from) * 1e-9
        res["rates"] = {
            topic: len([m for m in msgs if t_from <= m[0] <= t_to]) / span
            for topic, msgs in (
                ("guidance/cmd_wrench", listener.wrenches),
                ("control/cmd_wrench", listener.controls),
                ("thrusters/port/thrust", listener.thrusts),
            )
        }
        errors = [ln for text in logs.values() for ln in text.splitlines() if "[ERROR]" in ln]
        res["errors"] = errors[:5]
        return res
    finally:
        stop.set()
        if writer.is_alive():
            writer.terminate()
        writer.join(5.0)
        if listener is not None:
            listener.close()
        for d in devs.values():
            d.close()
        lease.close()


def part_latency(seconds: float) -> list[tuple]:
    print(f"\n== a. latency: GGA written into the pty -> thrusters/port/thrust ({_load()})")
    rows = []
    for chain in ("event", "timer"):
        r = measure_latency(chain, seconds)
        lat_ms = [v * 1e-6 for v in r["pub"]]
        recv_ms = [v * 1e-6 for v in r["recv"]]
        n = len(lat_ms)
        med, p99 = statistics.median(lat_ms) if lat_ms else math.nan, _pct(lat_ms, 99)
        hops = np.median(np.asarray(r["hops"]), axis=0) * 1e-6 if r["hops"] else [math.nan] * 4
        print(
            f"{chain:5s}: {n} fixes followed of {r['written']} written "
            f"(no fix {r['no_fix']}, no wrench {r['no_wrench']}, no control "
            f"{r['no_control']}, ambiguous {r['ambiguous']}, no thrust {r['no_thrust']}; "
            f"wrench stamp == fix stamp {r['exact']})"
        )
        print(
            f"       to the thrust's publication: median {med:6.1f} ms  p90 "
            f"{_pct(lat_ms, 90):6.1f}  p99 {p99:6.1f}  max {max(lat_ms, default=math.nan):6.1f} ms"
        )
        print(
            f"       to its reception here:       median "
            f"{statistics.median(recv_ms) if recv_ms else math.nan:6.1f} ms  p90 "
            f"{_pct(recv_ms, 90):6.1f}  p99 {_pct(recv_ms, 99):6.1f} ms"
        )
        print(
            "       median hops (publication times): pty->gnss/fix {:.1f}, "
            "->ekf->guidance wrench {:.1f}, ->arbiter {:.1f}, ->mixer thrust {:.1f} ms".format(
                *hops
            )
        )
        print("       rates here: " + ", ".join(f"{k} {v:.1f} Hz" for k, v in r["rates"].items()))
        for e in r["errors"]:
            print(f"       node error: {e[:160]}")
        rows.append((chain, n, med, p99))
    if len(rows) == 2 and rows[1][2] > 0:
        print(
            f"event/timer: median {rows[0][2] / rows[1][2]:.3f}, p99 {rows[0][3] / rows[1][3]:.3f}"
        )
    return rows


# --------------------------------------------------------------------------------------
# launcher runs (b, c)
# --------------------------------------------------------------------------------------
class Launch:
    """``morvarid launch`` in its own session; ``stop()`` ends it and every node."""

    def __init__(
        self, profile: str, domain_id: int, run_dir: Path, args: list[str], env: dict | None = None
    ):
        self.run_dir = run_dir
        run_dir.mkdir(parents=True, exist_ok=True)
        self.out_path = run_dir.parent / f"{run_dir.name}.launch.out"
        self._out = open(self.out_path, "wb")  # noqa: SIM115 - closed in stop()
        cmd = [MORVARID, "launch", profile, "--domain-id", str(domain_id)]
        cmd += ["--run-dir", str(run_dir), "--no-status", *args]
        self.t_start = time.monotonic()
        self.proc = subprocess.Popen(
            cmd,
            stdout=self._out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
            env=None if env is None else {**os.environ, **env},
        )
        self.seen: dict[int, psutil.Process] = {}

    def text(self) -> str:
        return self.out_path.read_text(errors="replace")

    def wait_up(self, timeout: float = 120.0) -> float:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if "nodes are up" in self.text():
                self.nodes()
                return time.monotonic() - self.t_start
            if self.proc.poll() is not None:
                break
            time.sleep(0.2)
        raise RuntimeError(f"the graph did not come up:\n{self.text()[-2000:]}")

    def nodes(self) -> dict[str, psutil.Process]:
        """Node name -> process (``__node:=NAME`` on its command line)."""
        out = {}
        with contextlib.suppress(psutil.Error):
            for c in psutil.Process(self.proc.pid).children(recursive=True):
                with contextlib.suppress(psutil.Error):
                    self.seen[c.pid] = c
                    cmd = c.cmdline()
                    name = next((a[8:] for a in cmd if a.startswith("__node:=")), c.name())
                    if any(a.endswith("morvarid_container") for a in cmd):
                        name = f"container {Path(cmd[-1]).stem}"  # its spec file
                    out[name] = c
        return out

    def wait(self, timeout: float) -> int | None:
        try:
            return self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            return None

    def stop(self) -> None:
        if self.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.proc.pid, signal.SIGINT)
            if self.wait(30.0) is None:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        for p in self.seen.values():  # each node leads its own process group
            with contextlib.suppress(psutil.Error, ProcessLookupError, PermissionError):
                if p.is_running():
                    os.killpg(p.pid, signal.SIGKILL)
        self._out.close()


def cpu_times(procs: dict[str, psutil.Process]) -> dict[str, float]:
    out = {}
    for name, p in procs.items():
        with contextlib.suppress(psutil.Error):
            ct = p.cpu_times()
            out[name] = ct.user + ct.system
    return out


def measure_cpu(
    profile: str,
    sets: list[str],
    seconds: float,
    settle: float = 10.0,
    flags: list[str] = (),
    env: dict | None = None,
) -> dict:
    lease = allocate_domain_id()
    run_dir = _tempdir("morvarid-bench-graph-cpu-") / "run"
    args = ["--duration", str(seconds + settle + 60.0), *flags]
    for s in sets:
        args += ["--set", s]
    launch = Launch(profile, lease.domain_id, run_dir, args, env=env)
    try:
        launch.wait_up()
        time.sleep(settle)  # start-up costs (imports, discovery) out of the window
        procs = launch.nodes()
        procs["(launcher)"] = psutil.Process(launch.proc.pid)
        a = cpu_times(procs)
        w0 = time.monotonic()
        time.sleep(seconds)
        b = cpu_times(procs)
        dw = time.monotonic() - w0
        alive = launch.proc.poll() is None
        per = {n: 100.0 * (b[n] - a[n]) / dw for n in a if n in b}
        return {"per": per, "alive": alive, "run_dir": run_dir}
    finally:
        launch.stop()
        lease.close()


def part_cpu(seconds: float) -> list[tuple]:
    print(f"\n== b. CPU at real time, % of one core, {seconds:g} s window ({_load()})")
    timer_sets = [f"{n}.{k}={str(v).lower()}" for n, o in CHAINS["timer"].items()
                  for k, v in o.items()]  # fmt: skip
    realtime = str(DATA / "sim_realtime.yaml")
    iso = ["--isolated"]  # one process per node: the per-node figures
    single = {EXECUTOR_ENV: "single"}  # rclpy's SingleThreadedExecutor in every node
    configs = [
        ("sim (one container), event-driven", "sim", [], [], None),
        ("sim (one container), timer-driven", "sim", timer_sets, [], None),
        ("sim --isolated, event-driven", "sim", [], iso, None),
        ("sim --isolated, SingleThreadedExecutor", "sim", [], iso, single),
        ("sim_realtime (no sim time), container", realtime, [], [], None),
        ("sim_realtime --isolated", realtime, [], iso, None),
    ]
    rows = []
    for label, prof, sets, flags, env in configs:
        r = measure_cpu(prof, sets, seconds, flags=flags, env=env)
        per = r["per"]
        nodes = {n: v for n, v in per.items() if n != "(launcher)"}
        total = sum(nodes.values())
        top = sorted(nodes.items(), key=lambda kv: -kv[1])
        print(
            f"{label:38s} total {total:5.1f} %  (launcher {per.get('(launcher)', 0):.1f} %)"
            + ("" if r["alive"] else "  [the run ended inside the window]")
        )
        print("    " + ", ".join(f"{n} {v:.1f}" for n, v in top))
        rows.append((label, total, top[:3]))
    base = next(t for lab, t, _ in rows if "SingleThreaded" in lab)
    print(
        f"sim in one container: {rows[0][1]:.1f} % of one core (target <= 25: "
        f"{'met' if rows[0][1] <= 25.0 else 'NOT met'}); {rows[0][1] / base:.2f}x the "
        f"baseline (one process per node, SingleThreadedExecutor: {base:.1f} %)"
    )
    return rows


# --------------------------------------------------------------------------------------
# c. speed-up
# --------------------------------------------------------------------------------------
class _ClockListener:
    def __init__(self, domain_id: int):
        import rclpy
        from rclpy.qos import qos_profile_sensor_data
        from rosgraph_msgs.msg import Clock

        self.ctx = NodeTestContext(domain_id=domain_id).__enter__()  # the run's domain
        self.node = rclpy.create_node("bench_graph_clock", context=self.ctx.context)
        self.samples: list[tuple[float, float]] = []
        self.node.create_subscription(
            Clock,
            "/clock",
            lambda m: self.samples.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)),
            qos_profile_sensor_data,
        )
        self.ctx.add(self.node)

    def spin(self, seconds: float) -> None:
        self.ctx.spin_for(seconds)

    def ratio(self) -> float:
        s = [x for x in self.samples if x[1] > 0.0]
        if len(s) < 2:
            return math.nan
        return (s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0])

    def close(self) -> None:
        self.ctx.__exit__(None, None, None)


STATS = ("mean", "sd", "rmse")  # the verdict
EXTREMES = ("min", "max")  # printed


def run_survey(speedup: float, seed: int, mission: Path, extra: tuple = ()) -> dict:
    lease = allocate_domain_id()
    run_dir = _tempdir(f"morvarid-bench-graph-x{speedup:g}-") / "run"
    cap = 60.0 + 600.0 / speedup
    # (the profile's --seed N option refuses a single value: "expected 2 value(s)
    # separated by ''", so the two seeds it stands for are set directly)
    args = ["--mission", str(mission), "--speedup", str(speedup)]
    args += ["--set", f"sim_hull.noise_seed={seed}", "--set", f"sim_hull.env_seed={seed}"]
    args += ["--duration", f"{cap:.0f}", *extra]
    launch = Launch("sim", lease.domain_id, run_dir, args)
    clock = None
    try:
        clock = _ClockListener(lease.domain_id)
        t0 = time.monotonic()
        code = None
        while code is None and time.monotonic() - t0 < cap + 60.0:
            clock.spin(0.5)
            launch.nodes()
            code = launch.proc.poll()
        wall = time.monotonic() - t0
        res_file = run_dir / "launch_result.txt"
        result = res_file.read_text().strip() if res_file.exists() else launch.text()[-300:]
        ratio = clock.ratio()
    finally:
        if clock is not None:
            clock.close()
        launch.stop()
        lease.close()
    completed = code == 0 and "guidance finished" in result
    rep = subprocess.run(
        [MORVARID, "report", str(run_dir / "bag"), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    lines = json.loads(rep.stdout) if rep.returncode == 0 else []
    truth = {ln["number"]: ln["truth"] for ln in lines if ln.get("truth")}
    return {
        "speedup": speedup,
        "ratio": ratio,
        "wall": wall,
        "completed": completed,
        "result": result,
        "truth": truth,
        "report_error": rep.stderr[-400:] if rep.returncode else "",
    }


def max_diff(a: dict, b: dict, keys=STATS) -> float:
    if set(a) != set(b) or not a:
        return math.inf
    d = 0.0
    for line, st in a.items():
        for k in keys:
            x, y = st.get(k), b[line].get(k)
            if x is None or y is None:
                return math.inf
            d = max(d, abs(x - y))
    return d


def part_speedup(speedups: list[float], tolerance: float, seed: int = 7) -> list[tuple]:
    mission = DATA / "survey_2lines.yaml"
    print(
        f"\n== c. speed-up: seeded survey {mission.name}, seed {seed}, per-line true "
        f"cross-track statistics (simulated) against the first speed-1 run ({_load()})"
    )
    runs = []
    for x in [1.0, 1.0, *speedups]:
        r = run_survey(x, seed, mission)
        runs.append(r)
        ref = runs[0]["truth"]
        d = max_diff(r["truth"], ref) if len(runs) > 1 else 0.0
        dx = max_diff(r["truth"], ref, EXTREMES) if len(runs) > 1 else 0.0
        rm = ", ".join(
            f"L{n} rmse {st['rmse']:.3f} sd {st['sd']:.3f} mean {st['mean']:+.3f}"
            for n, st in sorted(r["truth"].items())
        )
        print(
            f"x{x:<4g} achieved {r['ratio']:5.2f} sim s/wall s, wall {r['wall']:5.1f} s, "
            f"{'completed' if r['completed'] else 'NOT completed: ' + r['result']}; "
            f"max |diff| mean/SD/RMSE {d:.3f} m (min/max {dx:.3f} m); "
            f"{rm or 'no lines: ' + r['report_error']}"
        )
        r["diff"] = d
    spread = runs[1]["diff"]
    print(
        f"speed-1 repeat spread (same seed, real time): {spread:.3f} m; tolerance "
        f"{tolerance:g} m on each line's mean, SD and RMSE"
        + ("  [the repeat spread exceeds the tolerance]" if spread > tolerance else "")
    )
    rows = []
    for r in runs[2:]:
        keeps = r["completed"] and r["ratio"] >= 0.9 * r["speedup"]
        same = r["diff"] <= tolerance
        rows.append((r["speedup"], r["ratio"], r["diff"], keeps and same))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--parts", default="latency,cpu,speedup")
    ap.add_argument("--latency-seconds", type=float, default=60.0)
    ap.add_argument("--cpu-seconds", type=float, default=60.0)
    ap.add_argument("--speedups", default="2,4,8")
    ap.add_argument("--tolerance", type=float, default=0.05, help="m, speed-up comparison")
    ap.add_argument("--keep", action="store_true", help="keep the run directories (bags, logs)")
    args = ap.parse_args()
    try:
        return _main(args)
    finally:
        if args.keep:
            print("run directories kept: " + " ".join(str(d) for d in TEMP_DIRS))
        else:
            for d in TEMP_DIRS:
                shutil.rmtree(d, ignore_errors=True)


def _main(args) -> int:
    parts = set(args.parts.split(","))
    summary = []
    if "latency" in parts:
        for chain, n, med, p99 in part_latency(args.latency_seconds):
            summary.append(
                (
                    f"latency {chain}-driven (n={n})",
                    f"median {med:.1f} ms, p99 {p99:.1f} ms",
                    "10 ms / 30 ms",
                )  # fmt: skip
            )
    if "cpu" in parts:
        for label, total, top in part_cpu(args.cpu_seconds):
            dom = ", ".join(f"{n} {v:.0f}" for n, v in top)
            summary.append((f"CPU {label}", f"{total:.1f} % ({dom})", "<= 25 %"))
    if "speedup" in parts:
        xs = [float(v) for v in args.speedups.split(",") if v]
        best = 1.0
        for x, ratio, diff, ok in part_speedup(xs, args.tolerance):
            verdict = "keeps up, unchanged" if ok else "NO"
            summary.append((f"speed-up x{x:g}", f"{ratio:.2f}x, max diff {diff:.3f} m", verdict))
            if ok:
                best = max(best, x)
        summary.append(("highest speed-up kept", f"x{best:g}", f"tol {args.tolerance:g} m"))
    print("\n== summary")
    for a, b, c in summary:
        print(f"{a:48s} {b:46s} {c}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
