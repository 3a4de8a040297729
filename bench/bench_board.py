"""Sensor sentence in -> PWM frame out: the latency through motor_board_node.

The latency graph of ``bench_graph.py`` (part a, the event-driven chain: drivers on
three ptys this script owns, EKF, planner, guidance, mode arbiter, mixer, all on the
system clock; a writer process plays a synthetic boat, simulated data), plus
``motor_board_node`` on a fourth pty whose other end this script reads in a thread,
timing each ``$PMRVC`` frame when it is read (system clock). Each GGA written is
followed, as in bench_graph, to the mixer's ``thrusters/port/thrust`` publication, and
then to the first C frame read after it whose port pulse is that thrust's pulse
(``ThrusterCurve.pwm``; a fix whose pulse equals the previous fix's is ambiguous and
left out). No board answers (the frames are sent whatever the board says), so this is
the IPC's side alone: sentence in to frame on the wire.

Printed: median and p99 of GGA written -> thrust topic published (today's figure) and
GGA written -> C frame read, in the same run, and their ratio.

Part ``loop``: the truth-fed pure closed loop (no ROS) of bench_guidance.py with the
mixer's thrust sent through BoardLink -> C frame -> simulated board -> newtons and
without, same seeds: how much the board's path itself (calibration, integer
microseconds, the state machines) moves the line statistics, beside the seed-to-seed
spread.

Part ``survey``: the same seeded simulated survey (bench/data/survey_2lines.yaml)
through the sim profile as it is (thrust through motor_board_node, the pty and the
simulated board) and with ``thrust_source: topics`` (the mixer's topics straight into
the hull, motor_board_node left out), ``--survey-runs`` times each: the per-line true
cross-track mean, SD and RMSE (``morvarid report --json``), each path's repeat spread,
and how far the two paths differ.

    .venv/bin/python bench/bench_board.py [--parts loop,latency,survey] [--seconds 60]
        [--loop-seeds 5]
        [--survey-runs 2] [--survey-speedup 1]

The survey runs go all at once (each on its own domain), so on a loaded machine their
achieved speed-up (printed) can fall below the asked one; the line statistics do not
depend on it as long as the graph keeps up in sim time.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import sys
import threading
import time
from pathlib import Path

import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_graph as bg  # noqa: E402
from morvarid_common import board_protocol as bp  # noqa: E402
from morvarid_common.paths import config_file  # noqa: E402
from morvarid_common.pwm import ThrusterCurve, default_calibration_path, load_calibration  # noqa: E402
from morvarid_common.testing import NodeProcesses, allocate_domain_id  # noqa: E402


def _reader(fd: int, stop: threading.Event, frames: list) -> None:
    """The board's end of the pty: (read time ns, seq, pwm_port) of each C frame."""
    import select

    buf = b""
    poll = select.poll()
    poll.register(fd, select.POLLIN)
    while not stop.is_set():
        if not poll.poll(50):
            continue
        try:
            data = os.read(fd, 4096)
        except OSError:
            continue
        t = time.time_ns()
        buf += data
        *lines, buf = buf.split(b"\n")
        for line in lines:
            try:
                f = bp.decode(line.decode("ascii", "replace").strip(), bp.TO_BOARD)
            except bp.BadFrame:
                continue
            if isinstance(f, bp.Command):
                frames.append((t, f.seq, f.pwm_port))


def measure(seconds: float, seed: int = 11) -> dict:
    from morvarid_sim.ptys import PtyDevice

    lease = allocate_domain_id()
    log_dir = bg._tempdir("morvarid-bench-board-")
    devs = {n: PtyDevice(n) for n in ("gnss", "compass", "imu", "board")}
    paths = {n: d.open() for n, d in devs.items()}
    stop = mp.get_context("fork").Event()
    rec_path = log_dir / "writes.json"
    sensors = {n: d.master for n, d in devs.items() if n != "board"}
    writer = mp.get_context("fork").Process(
        target=bg._writer, args=(sensors, stop, str(rec_path), seed), daemon=True
    )
    frames: list = []
    rstop = threading.Event()
    reader = threading.Thread(target=_reader, args=(devs["board"].master, rstop, frames))
    over = bg.CHAINS["event"]
    wall = {"use_sim_time": False}
    mixer_cfg = yaml.safe_load(config_file("morvarid_guidance", "mixer.yaml").read_text())
    mixer_cfg = mixer_cfg["mixer"]["ros__parameters"]
    listener = None
    writer.start()
    reader.start()
    cmd = bg._node_cmd
    try:
        with NodeProcesses(lease.domain_id, log_dir=log_dir) as procs:
            drv, g = "morvarid_drivers", "morvarid_guidance"
            for n in ("gnss", "compass", "imu"):
                procs.start(n, cmd(f"{n}_node", (drv, f"{n}.yaml"), {**wall, "port": paths[n]}))
            procs.start(
                "ekf", cmd("ekf_node", ("morvarid_ekf", "ekf.yaml"), {**wall, **over["ekf"]})
            )
            procs.start("planner", cmd("planner_node", (g, "planner.yaml"), wall))
            procs.start("guidance", cmd("guidance_node", (g, "guidance.yaml"),
                                        {**wall, **over["guidance"]}))  # fmt: skip
            procs.start("mode_arbiter", cmd(
                "mode_arbiter_node", ("morvarid_control", "mode_arbiter.yaml"),
                {**wall, **over["mode_arbiter"]}))  # fmt: skip
            procs.start("mixer", cmd("mixer_node", (g, "mixer.yaml"), {
                **wall, **over["mixer"], "cmd_topic": "control/cmd_wrench", "slew_rate": 0.0}))  # fmt: skip
            procs.start("motor_board", cmd("motor_board_node", (drv, "motor_board.yaml"),
                                           {**wall, "port": paths["board"]}))  # fmt: skip
            listener = bg._Listener(lease.domain_id)
            ok = listener.spin(90.0, lambda: any(c[1] != 0.0 for c in listener.controls))
            if not ok:
                raise RuntimeError("the chain never produced a command")
            listener.spin(3.0)
            t_from = time.time_ns()
            listener.spin(seconds)
            t_to = time.time_ns()
            stop.set()
            writer.join(10.0)
            listener.spin(1.0)
            board_log = procs.log_text("motor_board")
        recs = json.loads(rec_path.read_text())
        res = bg.follow_chain(
            recs, listener.fixes, listener.wrenches, listener.controls, listener.thrusts,
            mixer_cfg, t_from, t_to - 500_000_000,
        )  # fmt: skip
        res["frames"] = list(frames)
        res["board_errors"] = [ln for ln in board_log.splitlines() if "[ERROR]" in ln][:5]
        return res
    finally:
        stop.set()
        rstop.set()
        if writer.is_alive():
            writer.terminate()
        writer.join(5.0)
        reader.join(5.0)
        if listener is not None:
            listener.close()
        for d in devs.values():
            d.close()
        lease.close()


def to_frames(res: dict, curve: ThrusterCurve) -> tuple[list, int, int]:
    """GGA written -> C frame read (ns) for each followed fix; (list, ambiguous, lost)."""
    frames = sorted(res["frames"])
    times = [f[0] for f in frames]
    out, amb, lost, prev = [], 0, 0, None
    import bisect

    for t_w, t_src, thrust in res["matched"]:
        p = curve.pwm(thrust)
        if p == prev:
            amb += 1
            continue
        prev = p
        k = bisect.bisect_left(times, t_src)
        while k < len(frames) and frames[k][2] != p:
            k += 1
        if k >= len(frames):
            lost += 1
            continue
        out.append(frames[k][0] - t_w)
    return out, amb, lost


THRUST_PATHS = {
    "board": (),  # the sim profile as it is: thrust through motor_board_node and the pty
    "topics": ("--set", "sim_hull.thrust_source=topics", "--without", "motor_board"),
}


def _f(v, fmt: str = ".3f") -> str:
    return "-" if v is None else format(v, fmt)


def survey(runs: int, speedup: float, seed: int = 7) -> None:
    """The same seeded survey through the board and through the topics, ``runs`` times
    each: per-line true cross-track mean, SD, RMSE (simulated), the spread of each path's
    repeats, and the difference between the paths' averages."""
    mission = bg.DATA / "survey_2lines.yaml"
    print(
        f"\n== the survey {mission.name} (seed {seed}, x{speedup:g}) through the board and "
        f"through the topics, {runs} runs each; true cross-track statistics, simulated "
        f"({bg._load()})"
    )
    res: dict = {}
    shore = ("--shore-port", "0", "--startup-timeout", "180")

    def one(path: str, extra: tuple, k: int) -> None:
        for _attempt in range(3):
            r = bg.run_survey(speedup, seed, mission, shore + extra)
            # the recorder's start-up crash (issue 21: an event handler of a
            # subscription it re-created) kills the container: run it again, said so
            if r["completed"] or "died unexpectedly" not in r["result"]:
                break
            print(f"{path:6s} run {k + 1}: the container died at start-up, again", flush=True)
        res.setdefault(path, []).append(r)
        rm = ", ".join(
            f"L{n} mean {_f(st.get('mean'), '+.3f')} sd {_f(st.get('sd'))} "
            f"rmse {_f(st.get('rmse'))}"
            for n, st in sorted(r["truth"].items())
        )
        done = "completed" if r["completed"] else "NOT completed: " + r["result"][-120:]
        print(
            f"{path:6s} run {k + 1}: {done}, wall {r['wall']:.0f} s, achieved "
            f"{r['ratio']:.2f}x; {rm or r['report_error']}",
            flush=True,
        )

    # every run at once, each on its own leased domain: the machine's time is short
    threads = [
        threading.Thread(target=one, args=(path, extra, k))
        for k in range(runs)
        for path, extra in THRUST_PATHS.items()
    ]
    for th in threads:
        th.start()
        time.sleep(20.0)  # start-ups one after the other
    for th in threads:
        th.join()
    for path in THRUST_PATHS:  # only completed runs count
        res[path] = [r for r in res.get(path, []) if r["completed"]]
    if not all(len(res[p]) >= 1 for p in THRUST_PATHS):
        print("not enough completed runs to compare")
        return
    spread = {}
    for path, rs in res.items():
        ds = [bg.max_diff(a["truth"], b["truth"]) for i, a in enumerate(rs) for b in rs[i + 1 :]]
        spread[path] = max(ds, default=0.0)
    avg = {}
    for path, rs in res.items():
        lines = set.intersection(*(set(r["truth"]) for r in rs)) if rs else set()
        avg[path] = {
            n: {k: statistics.mean(r["truth"][n][k] for r in rs) for k in bg.STATS} for n in lines
        }
    between = bg.max_diff(avg["board"], avg["topics"])
    cross = max(
        (bg.max_diff(a["truth"], b["truth"]) for a in res["board"] for b in res["topics"]),
        default=float("nan"),
    )
    print(
        f"repeat spread (max |diff| of a line's mean/SD/RMSE between runs of one path): "
        f"board {spread['board']:.3f} m, topics {spread['topics']:.3f} m"
    )
    print(
        f"board vs topics: averages differ by at most {between:.3f} m; any board run vs any "
        f"topics run by at most {cross:.3f} m; ratio to the larger repeat spread "
        f"{between / max(spread.values()) if max(spread.values()) > 0 else float('nan'):.2f}"
    )


def board_thrust_path():
    """The IPC's BoardLink and the simulated board in series (no ROS, no pty, no time
    lost): the mixer's thrust -> C frame (calibration, integer microseconds) -> the
    board's pulse -> newtons (the curve in reverse), with both state machines running;
    the board is armed through the protocol first, as motor_board_node does."""
    from morvarid_sim.board import make_sim_board

    from morvarid_drivers import board as ipc
    from morvarid_sim.config import SimConfig

    link = ipc.make_link(ipc.MotorBoardConfig())
    sb = make_sim_board(SimConfig(thrust_source="board"))
    link.feed(sb.frames(0.0), 0.0)
    for f in link.tick(0.0):
        link.feed(sb.feed(f, 0.0), 0.0)
    assert sb.state == "A", sb.state

    def path(t, tp, ts):
        link.thrust(0, tp, t)
        frame = link.thrust(1, ts, t)
        link.feed(sb.feed(frame, t), t)
        link.feed(sb.frames(t), t)
        return sb.thrust(t)

    return path


def loop(seeds: int) -> None:
    """The pure closed loop (guidance_node's law and the mixer on the simulated truth
    with measurement noise, bench_guidance's loop) with and without the board's path,
    on the Caspian field mission, calm and with 0.2 m/s current + 2 deg misalignment."""
    import math

    import numpy as np
    from morvarid_guidance.closed_loop import Noise, run_closed_loop
    from morvarid_guidance.line_stats import line_statistics
    from morvarid_guidance.mission import load_mission
    from morvarid_guidance.planner import plan_survey
    from morvarid_guidance.planner_node import resolve_mission_file
    from morvarid_model.environment import EnvironmentParams
    from morvarid_model.thrusters import ThrusterParams

    plan = plan_survey(load_mission(resolve_mission_file("caspian_field.yaml")))
    noise = Noise(position=0.7, heading=math.radians(0.5), velocity=0.05, yaw_rate=0.002)
    scenarios = {
        "calm": {},
        "current 0.2 m/s S + 2 deg misalignment": {
            "env": EnvironmentParams(current_north=-0.2),
            "thrusters": ThrusterParams(misalignment=math.radians(2.0)),
        },
    }
    print(
        f"\n== truth-fed closed loop (simulated; not the node graph): Caspian field mission, "
        f"alos, measurement noise, seeds 0..{seeds - 1}; per-line mean/SD/RMSE, m"
    )
    for name, kw in scenarios.items():
        res = {"topics": [], "board": []}
        for seed in range(seeds):
            for p in res:
                tp = board_thrust_path() if p == "board" else None
                r = run_closed_loop(plan, "alos", noise=noise, seed=seed, thrust_path=tp, **kw)
                lines = np.where(r.segment_code == 2, r.line, -1)
                st = line_statistics(r.xy, plan, lines)
                res[p].append(np.array([[x.mean, x.sd, x.rmse] for x in st]))
        a, b = np.array(res["topics"]), np.array(res["board"])
        paired = float(np.max(np.abs(a - b)))
        spread = float(np.max(a.max(axis=0) - a.min(axis=0)))
        means = "; ".join(
            f"L{k + 1} rmse topics {a[:, k, 2].mean():.3f} board {b[:, k, 2].mean():.3f}"
            for k in range(a.shape[1])
        )
        print(f"-- {name}: {means}")
        print(
            f"   same seed, board vs topics: max |diff| {paired:.4f} m; seed-to-seed spread "
            f"of the topics runs {spread:.4f} m; ratio {paired / spread:.3f}"
        )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--parts", default="loop,latency,survey")
    ap.add_argument("--loop-seeds", type=int, default=5)
    ap.add_argument("--survey-runs", type=int, default=2)
    ap.add_argument("--survey-speedup", type=float, default=1.0)
    args = ap.parse_args()
    if "loop" in args.parts:
        loop(args.loop_seeds)
    if "survey" in args.parts:
        try:
            survey(args.survey_runs, args.survey_speedup)
        finally:
            import shutil

            for d in bg.TEMP_DIRS:
                shutil.rmtree(d, ignore_errors=True)
    if "latency" not in args.parts:
        return 0
    print(f"== sensor sentence -> PWM frame, event-driven chain ({bg._load()}; simulated data)")
    try:
        res = measure(args.seconds)
    finally:
        import shutil

        for d in bg.TEMP_DIRS:
            shutil.rmtree(d, ignore_errors=True)
    curve = ThrusterCurve(load_calibration(default_calibration_path()))
    topic = [v * 1e-6 for v in res["pub"]]
    board, amb, lost = to_frames(res, curve)
    board = [v * 1e-6 for v in board]
    print(f"fixes followed to the thrust topic: {len(topic)} of {res['written']} written")
    print(f"  ... and on to a PWM frame: {len(board)} (ambiguous pulse {amb}, no frame {lost})")
    rows = []
    for name, vals in (("GGA -> thrusters/port/thrust", topic), ("GGA -> $PMRVC frame", board)):
        med, p99 = statistics.median(vals) if vals else float("nan"), bg._pct(vals, 99)
        rows.append((med, p99))
        print(f"  {name:30s} median {med:6.1f} ms  p90 {bg._pct(vals, 90):6.1f}  p99 {p99:6.1f} ms")
    if rows[0][0] > 0:
        print(
            f"  frame / topic: median {rows[1][0] / rows[0][0]:.3f}, p99 {rows[1][1] / rows[0][1]:.3f}"
        )
    for e in res["board_errors"]:
        print(f"  motor_board error: {e[:160]}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
