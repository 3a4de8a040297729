"""Start a launch profile N times for a few seconds each and count the runs a node died in.

Made for issue 21 (the recorder died at start-up in one run of three): every run is a
real ``morvarid launch`` of the profile, a run counts as a
recorder death when the launcher reports a node or container death naming the recorder,
or the recorder's log holds an ``InvalidHandle``. Each run is stopped with SIGINT a few
seconds after every node is up (the launcher's own message), so a loaded machine that
needs long to start the graph still gives every run the same time with all nodes up.

    .venv/bin/python tools/startup_loop.py sim --isolated -n 50 --domain-id 112
    .venv/bin/python tools/startup_loop.py sim -n 50 --domain-id 112
    .venv/bin/python tools/startup_loop.py replay bags/sim_caspian_run1 -n 20 --isolated

Options it does not know go to ``morvarid launch``. Prints one line per run and a
summary; ``--json FILE`` writes every run's details.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path


def classify(run_dir: Path, code: int, out: str) -> dict:
    """What one run shows: its exit, the recorder's exit and messages, tracebacks."""
    stopped = re.findall(r"stopped \((.*)\)", out)
    codes = {}
    if stopped:
        for item in stopped[-1].split(", "):
            name, _, c = item.rpartition("=")
            try:
                codes[name] = int(c)
            except ValueError:
                codes[name] = c
    logs = {p.stem: p.read_text(errors="replace") for p in (run_dir / "logs").glob("*.log")}
    rec_log = logs.get("recorder") or "\n".join(
        t for t in logs.values() if "[recorder]" in t or "recorder_node" in t
    )
    rec_proc = (
        "recorder"
        if "recorder" in codes
        else next((n for n in codes if n != "recorder" and "[recorder]" in logs.get(n, "")), None)
    )
    messages = re.findall(r"bag closed: .* \((\d+) messages\)", rec_log)
    tracebacks = {n: t.count("Traceback") for n, t in logs.items() if "Traceback" in t}
    died_line = next((ln for ln in out.splitlines() if "died unexpectedly" in ln), "")
    died = (
        ("recorder" in died_line)
        or ("container" in died_line and rec_proc is not None and rec_proc in died_line)
        or "InvalidHandle" in rec_log
    )
    return {
        "exit": code,
        "all_up": "nodes are up after" in out,
        "recorder_process": rec_proc,
        "recorder_exit": codes.get(rec_proc) if rec_proc else None,
        "recorder_messages": int(messages[-1]) if messages else None,
        "tracebacks": tracebacks,
        "recorder_died": bool(died),
        "reason": (run_dir / "launch_result.txt").read_text().strip()
        if (run_dir / "launch_result.txt").exists()
        else "",
    }


def run_one(cmd: list[str], log_path: Path, after: float, timeout: float) -> tuple[int, str]:
    """Launch; once every node is up, ``after`` s more, then SIGINT (as a crew's Ctrl-C)."""
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
        end = time.monotonic() + timeout
        up_at = None
        while proc.poll() is None and time.monotonic() < end:
            if up_at is None and "nodes are up after" in log_path.read_text(errors="replace"):
                up_at = time.monotonic()
            if up_at is not None and time.monotonic() - up_at >= after:
                break
            time.sleep(0.1)
        if proc.poll() is None:
            os.kill(proc.pid, signal.SIGINT)
        try:
            code = proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            code = proc.wait()
    return code, log_path.read_text(errors="replace")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("profile")
    p.add_argument("args", nargs="*", help="the profile's positional arguments")
    p.add_argument("-n", type=int, default=50, help="number of start-ups")
    p.add_argument("--isolated", action="store_true", help="one process per node")
    p.add_argument("--after", type=float, default=6.0, help="s to run once every node is up")
    p.add_argument("--timeout", type=float, default=90.0, help="s to wait for every node")
    p.add_argument("--domain-id", type=int, required=True)
    p.add_argument("--out", type=Path, default=Path("/tmp/morvarid-startup-loop"))
    p.add_argument("--keep", action="store_true", help="keep every run directory")
    p.add_argument("--json", type=Path, default=None)
    a, extra = p.parse_known_args(argv)  # options it does not know go to the launcher
    if a.profile == "sim":
        extra = ["--shore-port", "0", *extra]
    results = []
    t_start = time.monotonic()
    for i in range(a.n):
        run_dir = (a.out / f"{a.profile}{'-isolated' if a.isolated else ''}-{i:03d}").resolve()
        shutil.rmtree(run_dir, ignore_errors=True)
        run_dir.parent.mkdir(parents=True, exist_ok=True)
        cmd = [
            sys.executable,
            "-m",
            "morvarid_bringup.cli",
            "launch",
            a.profile,
            *a.args,
            "--domain-id",
            str(a.domain_id),
            "--run-dir",
            str(run_dir),
            "--no-status",
            *(["--isolated"] if a.isolated else []),
            *extra,
        ]
        t0 = time.monotonic()
        out = run_one(cmd, run_dir.parent / f"{run_dir.name}-launcher.log", a.after, a.timeout)
        r = classify(run_dir, out[0], out[1])
        r["run"] = i
        r["wall_s"] = round(time.monotonic() - t0, 1)
        results.append(r)
        print(
            f"run {i:3d}: exit {r['exit']} recorder exit {r['recorder_exit']} "
            f"({r['recorder_messages']} messages){' RECORDER DIED' if r['recorder_died'] else ''}"
            f"{'' if r['all_up'] else ' (not all nodes up)'} {r['wall_s']} s",
            flush=True,
        )
        unclean = (
            r["recorder_died"]
            or r["exit"] not in (0, 130)
            or r["tracebacks"]
            or r["recorder_exit"] not in (0, None)
        )
        if unclean:
            print(f"         kept {run_dir} (a traceback or an unclean exit)", flush=True)
        if not (a.keep or unclean):
            shutil.rmtree(run_dir, ignore_errors=True)
            (run_dir.parent / f"{run_dir.name}-launcher.log").unlink(missing_ok=True)
    died = sum(r["recorder_died"] for r in results)
    failed = sum(r["exit"] not in (0, 130) for r in results)  # 130: our SIGINT
    up = sum(r["all_up"] for r in results)
    bad_stop = sum(r["recorder_exit"] not in (0, None) and not r["recorder_died"] for r in results)
    how = "isolated (one process per node)" if a.isolated else "as the profile says"
    print(
        f"{a.profile} {how}: {a.n} start-ups (SIGINT {a.after:g} s after every node was up): "
        f"recorder died in {died}, recorder exit != 0 at the stop in {bad_stop}, "
        f"launcher exit other than 0 or 130 (SIGINT) in {failed}, all nodes up in {up} "
        f"({time.monotonic() - t_start:.0f} s in all)"
    )
    if a.json:
        a.json.write_text(json.dumps(results, indent=1))
    return 1 if died else 0


if __name__ == "__main__":
    raise SystemExit(main())
