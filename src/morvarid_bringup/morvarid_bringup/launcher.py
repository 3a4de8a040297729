"""The headless launcher: node processes (or containers of nodes), watched, stopped cleanly.

Design notes: ``docs/design/bringup.md``, section ``morvarid_bringup.launcher``.
"""

from __future__ import annotations

import ctypes
import json
import os
import shutil
import signal
import subprocess
import sys
import time
import uuid
from dataclasses import dataclass
from pathlib import Path

import yaml

from .health import GraphHealth, from_message
from .preflight import check_missions
from .profiles import Profile, ProfileError, node_parameters
from .speedup import SpeedupMeter

PR_SET_PDEATHSIG = 1
EXIT_NODE_DIED = 3
EXIT_STARTUP = 4


def _child_setup() -> None:  # runs in the child between fork and exec
    os.setsid()
    try:
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    except Exception:
        pass


def find_executable(package: str, executable: str) -> str:
    """Where a node's executable is: colcon install (lib/<pkg>/) or this venv's bin."""
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        cand = Path(prefix) / "lib" / package / executable
        if cand.exists() and os.access(cand, os.X_OK):
            return str(cand)
    cand = Path(sys.executable).parent / executable
    if cand.exists():
        return str(cand)
    found = shutil.which(executable)
    if found:
        return found
    raise ProfileError(f"executable {executable!r} of package {package} not found")


@dataclass
class Running:
    """One process of the run: a node, or a container of ``nodes``."""

    name: str
    proc: subprocess.Popen
    log_path: Path
    on_exit: str
    wait: bool
    log_file: object
    nodes: tuple[str, ...] = ()
    exit_file: Path | None = None  # containers: which node finished, with what code
    cmd: list[str] | None = None  # on_exit restart: the command to start it again
    restarts: int = 0
    restart_at: float | None = None  # monotonic time of a pending restart
    started_at: float = 0.0
    quick: int = -1  # consecutive restarts of a node that ran < RESTART_STABLE_S

    @property
    def is_container(self) -> bool:
        return self.exit_file is not None


def tail(path: Path, lines: int = 15) -> str:
    try:
        text = path.read_text(errors="replace")
    except OSError:
        return ""
    return "\n".join(text.splitlines()[-lines:])


# s a node has to stop after SIGINT before SIGTERM: a loaded 2-core machine took over 5 s
# to close a container of 12 nodes and its bag (issue 21's start-up loops)
STOP_GRACE = 10.0


def stop_process(
    r: Running, sigint_timeout: float = 5.0, sigterm_timeout: float = 3.0, sigint: bool = True
) -> None:
    """SIGINT to the node's group (unless ``sigint`` is False: it had one), then SIGTERM,
    then SIGKILL; reap it."""
    steps = [(signal.SIGINT, sigint_timeout)] if sigint else []
    for sig, timeout in steps + [(signal.SIGTERM, sigterm_timeout)]:
        if r.proc.poll() is not None:
            break
        try:
            os.killpg(r.proc.pid, sig)
        except ProcessLookupError:
            break
        try:
            r.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            continue
    try:  # anything left in the group (the leader may be gone already)
        os.killpg(r.proc.pid, signal.SIGKILL)
    except (ProcessLookupError, PermissionError):
        pass
    try:
        r.proc.wait(timeout=5.0)
    except subprocess.TimeoutExpired:
        pass
    try:
        r.log_file.close()
    except Exception:
        pass


class Launcher:
    def __init__(
        self,
        profile: Profile,
        run_dir: Path,
        domain_id: int,
        duration: float | None = None,
        startup_timeout: float = 60.0,
        status: bool = True,
        status_period: float = 1.0,
        out=sys.stderr,
    ):
        self.profile = profile
        self.run_dir = Path(run_dir).resolve()
        self.domain_id = domain_id
        self.duration = duration
        self.startup_timeout = startup_timeout
        self.status = status
        self.status_period = status_period
        self.out = out
        self.running: dict[str, Running] = {}
        self.run_tag = uuid.uuid4().hex
        self._signal: int | None = None
        self.reason = ""  # how the run ended, also written to <run_dir>/launch_result.txt
        self._progress: dict | None = None
        self._clock: float | None = None
        drivers = [n for n, spec in profile.nodes.items() if spec.package == "morvarid_drivers"]
        self.health = GraphHealth(devices=drivers)
        self._shore_said = False
        self._speed: SpeedupMeter | None = None  # with sim time: the speed-up reached

    # ---------------------------------------------------------------- output
    def end(self, code: int, reason: str) -> int:
        self.reason = reason
        self.say(reason)
        return code

    def say(self, msg: str) -> None:
        if self._status_shown and self.out.isatty():
            self.out.write("\r\033[K")
        self._status_shown = False
        print(f"[morvarid launch {self.profile.name}] {msg}", file=self.out, flush=True)

    _status_shown = False

    def show_status(self, up: int, elapsed: float) -> None:
        parts = [f"{up}/{len(self.profile.nodes)} nodes up", f"wall {elapsed:6.1f} s"]
        if self._clock is not None:
            parts.append(f"sim {self._clock:7.1f} s")
            if self._speed is not None:
                self._speed.add(elapsed, self._clock)
                if self._speed.label():
                    parts.append(self._speed.label())
        p = self._progress
        if p:
            parts.append(f"line {p.get('line', '?')} of {p.get('lines', '?')}")
            if "fraction" in p:
                parts.append(f"{100.0 * float(p['fraction']):5.1f} % of path")
            if p.get("cte") is not None:
                parts.append(f"xte {float(p['cte']):+6.2f} m")
            if p.get("time_left_s") is not None:  # the guidance's smoothed estimate
                parts.append(f"~{float(p['time_left_s']):5.0f} s left")
            elif p.get("remaining_m") is not None and p.get("speed"):
                left = float(p["remaining_m"]) / max(float(p["speed"]), 0.5)
                parts.append(f"~{left:5.0f} s left")
            if p.get("state"):
                parts.append(str(p["state"]))
        health = self.health.summary()
        if health:
            parts.append(health)
        line = " | ".join(parts)
        warning = self._speed.warning() if self._speed is not None else None
        if warning:
            self.say(warning)
        if self.out.isatty():
            self.out.write("\r\033[K" + line)
            self.out.flush()
            self._status_shown = True
        else:
            print(line, file=self.out, flush=True)

    # ---------------------------------------------------------------- start
    def prepare(self) -> dict[str, list[str]]:
        """Write the run directory and build each node's command line."""
        (self.run_dir / "logs").mkdir(parents=True, exist_ok=True)
        (self.run_dir / "params").mkdir(parents=True, exist_ok=True)
        (self.run_dir / "profile.yaml").write_text(
            yaml.safe_dump(self.profile.to_dict(), sort_keys=False)
        )
        commands: dict[str, list[str]] = {}
        for name, spec in self.profile.nodes.items():
            params = node_parameters(spec, self.profile, self.run_dir)
            if self.profile.use_sim_time and "speedup" in params and self._speed is None:
                self._speed = SpeedupMeter(float(params["speedup"] or 0.0))
            pfile = self.run_dir / "params" / f"{name}.yaml"
            pfile.write_text(yaml.safe_dump({"/**": {"ros__parameters": params}}, sort_keys=False))
            cmd = [find_executable(spec.package, spec.executable), *spec.args, "--ros-args"]
            cmd += ["-r", f"__node:={name}"]
            if self.profile.namespace:
                cmd += ["-r", f"__ns:={self.profile.namespace}"]
            for src, dst in spec.remappings.items():
                cmd += ["-r", f"{src}:={dst}"]
            cmd += ["--params-file", str(pfile)]
            commands[name] = cmd
        # one command per process: a node's own, or a container's for its nodes
        processes: dict[str, list[str]] = {}
        for group, members in self.profile.groups().items():
            if not self.profile.container_of(members[0]):
                processes[group] = commands[group]
                continue
            cdir = self.run_dir / "containers"
            cdir.mkdir(exist_ok=True)
            spec = {
                "name": group,
                "exit_file": str(cdir / f"{group}.exit.json"),
                "nodes": [
                    {
                        "name": n,
                        "package": self.profile.nodes[n].package,
                        "executable": self.profile.nodes[n].executable,
                        "on_exit": self.profile.nodes[n].on_exit,
                        "ros_args": commands[n][commands[n].index("--ros-args") :],
                    }
                    for n in members
                ],
            }
            spec_path = cdir / f"{group}.json"
            spec_path.write_text(json.dumps(spec, indent=1))
            processes[group] = [
                find_executable("morvarid_common", "morvarid_container"),
                str(spec_path),
            ]
        (self.run_dir / "commands.json").write_text(
            json.dumps({"processes": processes, "nodes": commands}, indent=1)
        )
        return processes

    def child_env(self) -> dict[str, str]:
        env = dict(os.environ)
        env["ROS_DOMAIN_ID"] = str(self.domain_id)
        env["MORVARID_RUN_DIR"] = str(self.run_dir)
        env["MORVARID_RUN_TAG"] = self.run_tag
        env["PYTHONUNBUFFERED"] = "1"
        env.setdefault("RCUTILS_COLORIZED_OUTPUT", "0")
        env["ROS_LOG_DIR"] = str(self.run_dir / "logs" / "ros")
        return env

    def start(self, commands: dict[str, list[str]]) -> None:
        env = self.child_env()
        groups = self.profile.groups()
        for name, cmd in commands.items():
            members = groups[name]
            specs = [self.profile.nodes[n] for n in members]
            container = bool(self.profile.container_of(members[0]))
            if container:
                policies = {s.on_exit for s in specs}
                # the container's exit file says which node finished; without one (a
                # crash) the strictest policy of its nodes applies
                on_exit = "ignore" if policies == {"ignore"} else "fail"
                if policies == {"restart"}:  # a container of restartable nodes only
                    on_exit = "restart"
                exit_file = self.run_dir / "containers" / f"{name}.exit.json"
            else:
                on_exit, exit_file = specs[0].on_exit, None
            log_path = self.run_dir / "logs" / f"{name}.log"
            log = open(log_path, "wb")  # noqa: SIM115 - closed in stop_process
            proc = subprocess.Popen(
                cmd,
                stdout=log,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=env,
                preexec_fn=_child_setup,
                cwd=self.run_dir,
            )
            self.running[name] = Running(
                name,
                proc,
                log_path,
                on_exit,
                any(s.wait for s in specs),
                log,
                tuple(members),
                exit_file,
                cmd=cmd,
                started_at=time.monotonic(),
            )
        conts = [r for r in self.running.values() if r.is_container]
        how = ", ".join(f"{len(r.nodes)} in container {r.name}" for r in conts)
        self.say(
            f"started {len(self.profile.nodes)} nodes{f' ({how})' if how else ''} on "
            f"ROS_DOMAIN_ID {self.domain_id}, "
            f"run dir {self.run_dir}"
        )

    # ---------------------------------------------------------------- watch
    def _exited(self) -> Running | None:
        for r in self.running.values():
            if r.proc.poll() is not None and r.on_exit != "ignore" and r.restart_at is None:
                return r
        return None

    def _finished_node(self, r: Running) -> tuple[str, int] | None:
        """The node whose end ended a container (its exit file), if it says so."""
        if r.exit_file is None:
            return None
        try:
            data = json.loads(r.exit_file.read_text())
            return str(data["node"]), int(data["code"])
        except (OSError, ValueError, KeyError, TypeError):
            return None

    def _died(self, r: Running) -> int:
        code = r.proc.returncode
        what = f"node {r.name}"
        if r.is_container:
            what = f"container {r.name} (nodes {', '.join(r.nodes)})"
            finished = self._finished_node(r)
            if finished is not None:
                node, ncode = finished
                if ncode == code == 0 and self.profile.nodes[node].on_exit == "shutdown":
                    return self.end(0, f"node {node} finished (exit 0): ending the run")
                what = f"{what}: node {node} ended it"
        elif r.on_exit == "shutdown" and code == 0:
            return self.end(0, f"node {r.name} finished (exit 0): ending the run")
        how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        self.end(
            EXIT_NODE_DIED,
            f"ERROR: {what} died unexpectedly ({how}); last lines of {r.log_path}:",
        )
        print(tail(r.log_path), file=self.out, flush=True)
        return EXIT_NODE_DIED

    # ---------------------------------------------------------------- restart
    RESTART_STABLE_S = 30.0  # a node that ran this long restarts after the base delay

    def _restart_limits(self, r: Running) -> tuple[int, float]:
        specs = [self.profile.nodes[n] for n in r.nodes or (r.name,)]
        return min(s.max_restarts for s in specs), max(s.restart_delay for s in specs)

    def _schedule_restart(self, r: Running) -> bool:
        """``on_exit: restart``: start ``r`` again after its back-off, if restarts are
        left (False: none left, its death ends the run)."""
        limit, base = self._restart_limits(r)
        code = r.proc.returncode
        how = f"killed by signal {-code}" if code < 0 else f"exit code {code}"
        what = f"container {r.name}" if r.is_container else f"node {r.name}"
        if r.restarts >= limit:
            self.say(f"ERROR: {what} died ({how}) after {r.restarts} restarts: giving up")
            return False
        ran = time.monotonic() - r.started_at
        r.quick = 0 if ran >= self.RESTART_STABLE_S else r.quick + 1
        delay = base * (2 ** max(0, r.quick))
        r.restart_at = time.monotonic() + delay
        self.say(
            f"WARNING: {what} died ({how}) after {ran:.1f} s; restarting it in {delay:.1f} s "
            f"(restart {r.restarts + 1} of {limit}); last lines of {r.log_path}:"
        )
        print(tail(r.log_path, 8), file=self.out, flush=True)
        return True

    def _restart_due(self) -> None:
        now = time.monotonic()
        for r in self.running.values():
            if r.restart_at is None or now < r.restart_at or r.cmd is None:
                continue
            r.restarts += 1
            r.restart_at = None
            try:
                r.log_file.close()
            except Exception:
                pass
            if r.exit_file is not None:
                r.exit_file.unlink(missing_ok=True)
            r.log_file = open(r.log_path, "ab")  # noqa: SIM115 - closed in stop_process
            r.log_file.write(f"--- restart {r.restarts} by the launcher ---\n".encode())
            r.log_file.flush()
            env = self.child_env()
            env["MORVARID_RESTART_COUNT"] = str(r.restarts)  # the recorder opens a new split
            r.proc = subprocess.Popen(
                r.cmd,
                stdout=r.log_file,
                stderr=subprocess.STDOUT,
                stdin=subprocess.DEVNULL,
                env=env,
                preexec_fn=_child_setup,
                cwd=self.run_dir,
            )
            r.started_at = now
            self.say(f"restarted {r.name} (restart {r.restarts}, pid {r.proc.pid})")

    def restart_summary(self) -> str:
        done = {r.name: r.restarts for r in self.running.values() if r.restarts}
        return ", ".join(f"{n} {k}x" for n, k in done.items())

    def _on_signal(self, signum, _frame) -> None:
        self._signal = signum

    def run(self) -> int:
        """Start the profile and watch it; returns the launcher's exit code."""
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        code = 1
        try:
            commands = self.prepare()
            for line in check_missions(self.profile, self.run_dir):
                self.say(line)
            (self.run_dir / "shore.json").unlink(missing_ok=True)  # a reused run dir's
            self.start(commands)
            code = self._watch()
            return code
        except ProfileError as exc:
            code = self.end(2, f"ERROR: {exc}")
            return code
        finally:
            self.stop_all()
            if self.restart_summary():
                self.say(f"restarted during the run: {self.restart_summary()}")
                self.reason += f" (restarted: {self.restart_summary()})"
            for s, h in old.items():
                signal.signal(s, h)
            try:
                (self.run_dir / "launch_result.txt").write_text(f"exit {code}: {self.reason}\n")
            except OSError:
                pass

    def _watch(self) -> int:
        from .graph import GraphWatcher

        t0 = time.monotonic()
        watcher = GraphWatcher(self.domain_id, ns=self.profile.namespace)
        try:
            expected = {n for n, spec in self.profile.nodes.items() if spec.wait}
            all_up = False
            last_status = 0.0
            last_names = 0.0
            up: set[str] = set()
            while True:
                if self._signal is not None:
                    name = signal.Signals(self._signal).name
                    return self.end(128 + self._signal, f"{name} received: stopping every node")
                r = self._exited()
                if r is not None and not (r.on_exit == "restart" and self._schedule_restart(r)):
                    return self._died(r)
                self._restart_due()
                now = time.monotonic()
                elapsed = now - t0
                watcher.spin(0.1)
                self._report_health(watcher, now)
                self._progress = watcher.progress or self._progress
                self._clock = watcher.clock
                # the graph query costs more than the /clock message that woke us: once
                # every node is up, four times a second is enough
                if not all_up or now - last_names >= 0.25:
                    up = expected & watcher.node_names()
                    last_names = now
                if not all_up:
                    if up == expected:
                        all_up = True
                        self.say(f"all {len(expected)} nodes are up after {elapsed:.1f} s")
                    elif elapsed > self.startup_timeout:
                        missing = ", ".join(sorted(expected - up))
                        self.end(
                            EXIT_STARTUP,
                            f"ERROR: node(s) never appeared in the ROS graph within "
                            f"{self.startup_timeout:.0f} s: {missing}",
                        )
                        logs = {
                            self.running[g].log_path: g
                            for g, members in self.profile.groups().items()
                            if set(members) & (expected - up)
                        }
                        for path, g in logs.items():
                            print(
                                f"--- last lines of {g}:\n{tail(path)}",
                                file=self.out,
                                flush=True,
                            )
                        return EXIT_STARTUP
                if self.duration is not None and elapsed >= self.duration:
                    return self.end(0, f"duration of {self.duration:g} s reached: stopping")
                if self.status and now - last_status >= self.status_period:
                    last_status = now
                    self.show_status(len(up), elapsed)
        finally:
            watcher.close()

    def _report_health(self, watcher, now: float) -> None:
        """Print what /diagnostics and mission/status say, the moment they change."""
        diags, missions = watcher.take_health()
        for text in missions:
            for line in self.health.mission_status_text(text):
                self.say(line)
        for msg in diags:
            for line in self.health.update(from_message(msg), now):
                self.say(line)
        for line in self.health.check_silence(now):
            self.say(line)
        if not self._shore_said:
            self._shore_said = self._announce_shore()

    def _announce_shore(self) -> bool:
        """Once the shore link wrote ``shore.json`` (sim profile): where to connect."""
        from morvarid_control.shore_info import read_info

        path = self.run_dir / "shore.json"
        if not path.exists():
            return False
        try:
            info = read_info(path)
        except ValueError:
            return False  # being written
        self.say(
            f"shore link on {info['address']}:{info['port']}: "
            f"morvarid shore {self.run_dir} (or --read-only to watch)"
        )
        return True

    # ---------------------------------------------------------------- stop
    def stop_all(self) -> None:
        alive = [r for r in self.running.values() if r.proc.poll() is None]
        for r in alive:  # SIGINT to all first, so they stop in parallel
            try:
                os.killpg(r.proc.pid, signal.SIGINT)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + STOP_GRACE
        for r in alive:
            try:
                r.proc.wait(timeout=max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                pass
        for r in self.running.values():  # still closing after the grace: SIGTERM, not
            stop_process(r, sigint=False, sigterm_timeout=3.0)  # a second SIGINT
        if alive:
            codes = ", ".join(f"{r.name}={r.proc.returncode}" for r in self.running.values())
            self.say(f"stopped ({codes})")
        health = self.health.summary()
        if health:
            self.say(f"health at the end: {health}")
