"""Test and bench support: a console process, a browser, a boat that publishes telemetry.

- ``ConsoleProcess``: ``morvarid console`` as a subprocess; waits for its login link.
- ``browser()``: Debian's chromium (``/usr/bin/chromium``) driven by Playwright through
  ``executable_path`` (never a downloaded browser).
- ``FakeBoat``: a ``ShoreServer`` (the shore link's real socket server) fed with
  telemetry messages at a rate by a thread, for tests and the bench without a ROS graph.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path

from morvarid_control.server import ServerLimits, ShoreServer

from morvarid_control import protocol as P

CHROMIUM = "/usr/bin/chromium"
LOGIN = re.compile(r"log in \(the link works once\): (\S+)")


class ConsoleProcess:
    def __init__(self, *args: str, log: Path):
        self.log_path = log
        self._log = open(log, "wb")  # noqa: SIM115 - closed in stop()
        cmd = [sys.executable, "-m", "morvarid_bringup.cli", "console", *args]
        env = dict(os.environ, PYTHONUNBUFFERED="1")
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT, env=env)
        self.login_url: str | None = None
        self.base_url: str | None = None

    def output(self) -> str:
        return self.log_path.read_text(errors="replace")

    def wait_login(self, timeout: float = 30.0) -> str:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            m = LOGIN.search(self.output())
            if m:
                self.login_url = m.group(1)
                self.base_url = self.login_url.split("/login")[0]
                return self.login_url
            if self.proc.poll() is not None:
                break
            time.sleep(0.05)
        raise AssertionError(f"no login link from the console:\n{self.output()[-2000:]}")

    def next_login(self, after: str, timeout: float = 10.0) -> str:
        """The newest login link, once ``after`` (the last one) has been used."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            links = re.findall(r"next login link: (\S+)", self.output())
            if links and links[-1] != after:
                return links[-1]
            time.sleep(0.05)
        raise AssertionError(f"no login link after {after}:\n{self.output()[-2000:]}")

    def stop(self) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(2)
            try:
                self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self._log.close()
        return self.proc.returncode


@contextmanager
def browser(args=()):
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=["--no-sandbox", *args])
        try:
            yield b
        finally:
            b.close()


class FakeBoat:
    """The shore link's server with telemetry published by a thread (no ROS)."""

    def __init__(self, secret: bytes, rate=10.0, port=0, answer=True, simulated=True, **limits):
        self.server = ShoreServer(ServerLimits(**limits), secret, "test boat")
        self.port = self.server.start("127.0.0.1", port)
        self.rate = rate
        self.simulated = simulated  # its telemetry is made up: labelled so unless a test says
        self.answer = answer  # ack every command at once ("fake boat: done")
        self.commands: list[tuple] = []
        self.seq = 0
        self.published: dict[int, float] = {}  # seq -> time.time() of the publish
        self.paused = threading.Event()
        self._stop = threading.Event()
        self._th = threading.Thread(target=self._run, daemon=True)
        self._th.start()

    def _run(self) -> None:
        period = 1.0 / self.rate
        nxt = time.monotonic()
        while not self._stop.is_set():
            nxt += period
            if not self.paused.is_set():
                self.seq += 1
                msg = P.telemetry_message(
                    self.seq, time.time(), lat=36.8565 + 1e-6 * self.seq, lon=53.369,
                    heading_deg=45.0, speed=1.1, depth_center=8.0 + 0.01 * (self.seq % 50),
                    mode="auto", line=1, lines=2, fraction=0.1, cte=0.4,
                    simulated=self.simulated,
                )  # fmt: skip
                self.published[self.seq] = time.time()
                self.server.broadcast_telemetry(msg)
            while not self.server.inbound.empty():
                client, cid, name, args = self.server.inbound.get_nowait()
                self.commands.append((client, cid, name, args))
                if self.answer and not name.startswith("_"):
                    self.server.send(client, P.ack(cid, name, True, "fake boat: done"))
            time.sleep(max(0.0, nxt - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        self._th.join(5)
        self.server.stop()


def wait_js(page, expr: str, timeout: float = 20.0, poll: float = 0.05):
    """Poll ``() => expr`` in the page until truthy (the page's CSP forbids eval, so
    Playwright's wait_for_function cannot be used); AssertionError on time-out."""
    end = time.monotonic() + timeout
    while True:
        value = page.evaluate(f"() => ({expr})")
        if value:
            return value
        if time.monotonic() > end:
            shown = page.evaluate(
                "() => ['answer', 'log', 'link-state', 'alerts-active'].map("
                "(i) => document.getElementById(i) && document.getElementById(i).innerText)"
            )
            raise AssertionError(f"the page never showed {expr!r}; it shows {shown}")
        time.sleep(poll)
