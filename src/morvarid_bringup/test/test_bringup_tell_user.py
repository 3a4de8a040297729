"""Process-level: `morvarid launch` and `morvarid shore` say what is wrong where the user looks.

Each test runs the real command lines (the ``launch`` fixture: its own ROS_DOMAIN_ID,
every process stopped and checked at teardown) and asserts on what the user sees: the
launcher's output and exit code, and `morvarid shore`'s. The whole profile runs,
recorder included. Simulated.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import yaml
from morvarid_bringup.testing import LaunchFactory
from morvarid_common.testing import allocate_domain_id
from morvarid_guidance.mission import MissionError
from morvarid_guidance.mission_file import plan_mission_file
from morvarid_guidance.planner import DEFAULT_DATUM, MissionLimits

MISSIONS = Path(__file__).parent / "data" / "missions"
BOX = yaml.safe_load((MISSIONS / "short_box.yaml").read_text())["mission"]


def _mission(tmp_path: Path, name: str, **change) -> Path:
    m = dict(BOX, name=name, **change)
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump({"mission": m}))
    return path


def _planner_reason(path: Path) -> str:
    try:
        plan_mission_file(str(path), DEFAULT_DATUM, MissionLimits())
    except MissionError as exc:
        return str(exc)
    raise AssertionError(f"{path} is not refused")


def _shore(*args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "morvarid_bringup.cli", "shore", *args],
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def _lines(out: str, word: str) -> list[str]:
    return [ln for ln in out.splitlines() if ln.startswith("[morvarid launch") and word in ln]


# On a starved machine (these tests share two cores with others) the container can stall
# long enough for the sim clock to run past the mixer's 0.5 s watchdog and the
# arbiter's source time-out: thrust is cut and the launcher rightly says so. That is the
# lockstep-clock matter of issue 23, not a fault of a healthy graph; every other ERROR is.
LOAD_ERRORS = (
    "ERROR mixer: watchdog: no wrench command",
    "ERROR mode_arbiter: stop: no live command source",
    "ERROR mode_arbiter: stop: failsafe no_source",
)


def _default_sigint() -> None:
    """In the child: SIGINT at its default and unblocked, as from a terminal. In the
    full suite (not alone) the watcher has twice kept running after SIGINT, as if it
    inherited SIGINT ignored or blocked from the pytest process; the cause is not found."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, [signal.SIGINT])
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _errors(out: str) -> list[str]:
    return [ln for ln in _lines(out, "] ERROR") if not any(e in ln for e in LOAD_ERRORS)]


def test_a_mission_refused_at_launch_fails_at_once_with_the_planners_reason(launch, tmp_path):
    bad = _mission(tmp_path, "two_corners", corners=BOX["corners"][:2])
    reason = _planner_reason(bad)
    assert reason == "a mission needs exactly 4 corners, got 2"
    t0 = time.monotonic()
    run = launch("sim", "--mission", str(bad))
    code = run.wait(timeout=120)
    out = run.output()
    assert code == 2, out
    assert f"ERROR: mission refused by the planner: {reason}" in out
    assert "nodes up" not in out and "started" not in out  # no node was started
    assert not list((run.run_dir / "logs").glob("*.log"))
    assert (run.run_dir / "launch_result.txt").read_text().startswith("exit 2:")
    assert time.monotonic() - t0 < 60


def test_a_healthy_sim_shows_its_health_logs_no_error_and_serves_observers_and_refusals(
    launch, tmp_path
):
    """One simulated run: the status line's health, no ERROR, shore.json with a free port
    and a generated secret, a read-only observer kept past the 10 s auth time-out, and a
    mission refused over the shore link shown by the launcher."""
    # the default mission (three lines, about 9 minutes): the run does not end by itself
    run = launch("sim", "--speedup", "2", "--status", "--duration", "300")
    assert run.wait_for_output("nodes are up after", timeout=150), run.output()[-3000:]
    assert run.wait_for_output("shore link on 127.0.0.1:", timeout=60), run.output()[-3000:]
    m = re.search(r"shore link on 127\.0\.0\.1:(\d+): morvarid shore (\S+)", run.output())
    assert m and int(m.group(1)) != 7788 and Path(m.group(2)) == run.run_dir
    shore_json = yaml.safe_load((run.run_dir / "shore.json").read_text())
    assert shore_json["port"] == int(m.group(1)) and len(shore_json["secret"]) == 64
    # the status line carries every device, the fix, the EKF, the mode and failsafes
    want = (
        "compass ok, gnss ok, imu ok, motor_board ok, sonar ok | fix GPS | ekf ok | mode auto "
        "| failsafes none"
    )
    assert run.wait_for_output(want, timeout=90), run.output()[-3000:]

    # a read-only observer: no secret, telemetry for longer than the 10 s auth time-out
    watcher = subprocess.Popen(
        [sys.executable, "-m", "morvarid_bringup.cli", "shore", str(run.run_dir),
         "--read-only", "--count", "100000"],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    # read its output as it comes: a pipe left full (64 kB of telemetry on a slow run)
    # would block the watcher in print()
    lines: list[str] = []
    reader = threading.Thread(target=lambda: lines.extend(watcher.stdout), daemon=True)
    reader.start()
    try:
        # a mission the planner refuses, sent over the shore link with the run's secret
        bowtie = _mission(
            tmp_path, "bowtie", corners=[BOX["corners"][i] for i in (0, 2, 1, 3)], frame="geodetic"
        )
        reason = _planner_reason(bowtie)
        sent = _shore(str(run.run_dir), "--mission", str(bowtie), "--once")
        assert sent.returncode == 3, sent.stdout + sent.stderr
        assert "authenticated" in sent.stdout and f"REFUSED: {reason}" in sent.stdout
        assert run.wait_for_output(f"WARN planner: mission refused: {reason}", timeout=30)
        assert run.wait_for_output("| mission REFUSED: ", timeout=30), run.output()[-2000:]
        t_watch = time.monotonic()
        while time.monotonic() - t_watch < 12.0:
            assert watcher.poll() is None, "".join(lines)
            time.sleep(0.5)
    finally:
        watcher.send_signal(signal.SIGINT)
        try:
            watcher.wait(timeout=30)
        except subprocess.TimeoutExpired:
            watcher.kill()
            watcher.wait()
            raise AssertionError(
                "morvarid shore --read-only ignored SIGINT: " + "".join(lines[-20:])
            ) from None
        reader.join(10)
    seen = "".join(lines)
    assert "observing read-only" in seen, seen
    telemetry = [ln for ln in seen.splitlines() if ln.startswith("#")]
    assert len(telemetry) > 50, seen[-2000:]
    assert "not authenticated" not in seen

    run.signal(signal.SIGINT)
    assert run.wait(timeout=60) == 128 + signal.SIGINT
    out = run.output()
    assert _errors(out) == [], out[-4000:]
    # the shore link no longer logs an ERROR about a missing secret. (The graph's log may
    # hold a mixer watchdog ERROR on a starved machine: a stall of the container lets the
    # sim clock jump past the 0.5 s watchdog; that is the lockstep-clock matter of issue
    # 23, and it is recovered within the 1 Hz diagnostics, so the launcher rightly shows
    # nothing for it.)
    graph_log = (run.run_dir / "logs" / "graph.log").read_text()
    shore_errors = [ln for ln in graph_log.splitlines() if "[ERROR]" in ln and "[shore_link]" in ln]
    assert shore_errors == []
    assert "a secret generated for this run" in graph_log


def test_boat_without_serial_devices_says_every_port_is_missing(launch):
    run = launch("boat", "--duration", "120")
    assert run.wait_for_output("every device port is missing", timeout=120), run.output()[-3000:]
    run.signal(signal.SIGINT)
    run.wait(timeout=60)
    out = run.output()
    (line,) = _lines(out, "every device port is missing")
    for dev in ("gnss", "compass", "imu", "morvarid-sonar-port", "morvarid-sonar-stbd"):
        assert dev in line
    assert line.endswith("no sensor delivers data")
    for node in ("gnss", "compass", "imu"):  # each driver's ERROR, once, with its node
        assert len(_lines(out, f"ERROR {node}: {node}: port not open")) == 1, out[-3000:]
    (end,) = _lines(out, "health at the end:")
    assert (
        "compass no port, gnss no port, imu no port, motor_board no port, sonar no port "
        "| fix none" in end
    )


def test_two_simulated_runs_at_once_both_complete(launch, tmp_path):
    """Two `morvarid launch sim` on one machine, each on its own domain, no --shore-port."""
    lease = allocate_domain_id()
    other = LaunchFactory(lease.domain_id, tmp_path / "second")
    try:
        args = ("--speedup", "2", "--duration", "70")
        runs = [launch("sim", *args), other("sim", *args)]
        codes = [r.wait(timeout=200) for r in runs]
        outs = [r.output() for r in runs]
    finally:
        leftovers = other.cleanup()
        lease.close()
    assert not leftovers
    ports = []
    for code, out in zip(codes, outs, strict=True):
        assert code == 0, out[-3000:]
        assert "nodes are up after" in out and "duration of 70 s reached" in out, out[-3000:]
        assert _errors(out) == [], out[-3000:]
        ports.append(int(re.search(r"shore link on 127\.0\.0\.1:(\d+)", out).group(1)))
        (end,) = _lines(out, "health at the end:")
        assert "gnss ok" in end and "mode auto" in end, end
    assert ports[0] != ports[1]
