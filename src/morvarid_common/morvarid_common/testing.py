"""Test helpers shared by every package's tests (no rclpy import at module level).

``wait_for`` (poll a condition, never a fixed sleep), ``FakePty`` (a simulated serial
device), ``NodeTestContext`` and ``NodeProcesses``; pytest fixtures are in
``morvarid_bringup.testing``.

``allocate_domain_id`` (re-exported from ``morvarid_common.domains``) gives each test
its own ROS_DOMAIN_ID.
"""

from __future__ import annotations

import contextlib
import os
import time
import tty
from pathlib import Path

from .domains import DOMAIN_RANGE, LOCK_DIR, DomainLease, allocate_domain_id  # noqa: F401


def wait_for(pred, timeout: float = 10.0, step: float = 0.01) -> bool:
    """Poll ``pred()`` until it holds or ``timeout`` s pass; its last value."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(step)
    return bool(pred())


class FakePty:
    """A simulated device like morvarid_sim's: a raw pty and a symlink to its slave."""

    def __init__(self, link):
        self.link = str(link)
        self.master = self.slave = -1

    def open(self) -> FakePty:
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        tmp = self.link + ".tmp"
        os.symlink(os.ttyname(self.slave), tmp)
        os.replace(tmp, self.link)
        return self

    def close(self) -> None:
        if self.master >= 0:
            os.unlink(self.link)
            os.close(self.master)
            os.close(self.slave)
        self.master = self.slave = -1

    def write(self, data: bytes) -> None:
        os.write(self.master, data)

    def write_lines(self, payloads) -> None:
        """Write NMEA payloads as framed sentences (checksum, CR LF)."""
        from .framing import with_checksum

        self.write("".join(with_checksum(p) + "\r\n" for p in payloads).encode())


class NodeTestContext:
    """An rclpy Context on a private domain for in-process node tests.

    with NodeTestContext() as ctx:
        node = MixerNode(context=ctx.context, parameter_overrides=[...])
        ctx.spin_until(node, lambda: got, timeout=5.0)
    """

    def __init__(self, domain_id: int | None = None):
        """On a freshly leased domain, or on ``domain_id`` (a run's, leased elsewhere)."""
        self._lease = allocate_domain_id() if domain_id is None else None
        self.domain_id = self._lease.domain_id if domain_id is None else int(domain_id)
        self.context = None
        self.executor = None

    def __enter__(self) -> NodeTestContext:
        import rclpy
        from rclpy.executors import SingleThreadedExecutor

        self.context = rclpy.context.Context()
        rclpy.init(context=self.context, domain_id=self.domain_id)
        self.executor = SingleThreadedExecutor(context=self.context)
        return self

    def add(self, *nodes) -> None:
        for n in nodes:
            self.executor.add_node(n)

    def spin_for(self, seconds: float) -> None:
        import time

        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate, timeout: float = 5.0) -> bool:
        import time

        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return bool(predicate())

    @contextlib.contextmanager
    def spinning(self):
        """Spin the executor in a thread for the block (while the test talks to sockets)."""
        import threading

        stop = threading.Event()

        def spin():
            while not stop.is_set():
                self.executor.spin_once(timeout_sec=0.01)

        th = threading.Thread(target=spin, daemon=True)
        th.start()
        try:
            yield self
        finally:
            stop.set()
            th.join(5.0)

    def __exit__(self, *exc) -> None:
        import rclpy

        try:
            if self.executor is not None:
                for n in list(self.executor.get_nodes()):
                    self.executor.remove_node(n)
                    n.destroy_node()
                self.executor.shutdown()
        finally:
            rclpy.try_shutdown(context=self.context)
            if self._lease is not None:
                self._lease.close()


class NodeProcesses:
    """Start real node processes for a process-level test, and always clean them up.

    with NodeProcesses(domain_id) as procs:
        procs.start("sim_hull", ["sim_hull_node", "--ros-args", "-p", "speedup:=10.0"])
        ...
    Each process gets its own session/process group (so the whole group can be
    signalled), ROS_DOMAIN_ID, and a log file under ``log_dir``. On exit every group is
    sent SIGINT, then SIGTERM, then SIGKILL after short timeouts, whether the test
    passed or failed.
    """

    def __init__(self, domain_id: int, log_dir=None, env=None):
        import tempfile

        self.domain_id = domain_id
        self.log_dir = Path(log_dir or tempfile.mkdtemp(prefix="morvarid-test-"))
        self.log_dir.mkdir(parents=True, exist_ok=True)
        self.env = dict(os.environ if env is None else env)
        self.env["ROS_DOMAIN_ID"] = str(domain_id)
        self.env.setdefault("PYTHONUNBUFFERED", "1")
        self.procs: dict = {}

    def start(self, name: str, argv: list[str], extra_env=None):
        import subprocess

        env = dict(self.env)
        env.update(extra_env or {})
        log = open(self.log_dir / f"{name}.log", "wb")  # noqa: SIM115 - closed in stop()
        proc = subprocess.Popen(
            argv, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True
        )
        proc._morvarid_log = log  # type: ignore[attr-defined]
        self.procs[name] = proc
        return proc

    def log_text(self, name: str) -> str:
        return (self.log_dir / f"{name}.log").read_text(errors="replace")

    def stop(self, name: str, timeouts=(5.0, 3.0)) -> int | None:
        import signal
        import subprocess

        proc = self.procs.pop(name, None)
        if proc is None:
            return None
        for sig, wait in ((signal.SIGINT, timeouts[0]), (signal.SIGTERM, timeouts[1])):
            if proc.poll() is not None:
                break
            try:
                os.killpg(proc.pid, sig)
            except ProcessLookupError:
                break
            try:
                proc.wait(timeout=wait)
            except subprocess.TimeoutExpired:
                continue
        try:  # the group may hold children even after the leader exited
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        proc.wait()
        proc._morvarid_log.close()  # type: ignore[attr-defined]
        return proc.returncode

    def stop_all(self) -> None:
        for name in list(self.procs):
            self.stop(name)

    def __enter__(self) -> NodeProcesses:
        return self

    def __exit__(self, *exc) -> None:
        self.stop_all()
