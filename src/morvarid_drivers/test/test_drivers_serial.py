"""SerialReader: ptys behind symlinks that vanish and come back, sockets, bad URLs."""

from __future__ import annotations

import socket
import threading
import time

import pytest
from morvarid_common.testing import FakePty, wait_for
from morvarid_drivers.serial_io import PortEvent, SerialReader

LINE = b"$HCHDT,123.4,T*2D\r\n"


class Collector:
    def __init__(self, reader):
        self.reader = reader
        self.data = b""
        self.events: list[PortEvent] = []
        self.times: list[float] = []

    def poll(self):
        for t, item in self.reader.drain():
            if isinstance(item, PortEvent):
                self.events.append(item)
            else:
                self.data += item
                self.times.append(t)
        return self

    def kinds(self):
        return [e.kind for e in self.events]


@pytest.fixture
def clock():
    return lambda: 1000.0 + time.monotonic()


def test_reads_a_pty_through_its_symlink_with_receive_times(tmp_path, clock):
    dev = FakePty(tmp_path / "compass")
    dev.open()
    wakeups = []
    r = SerialReader(dev.link, 4800, clock=clock, wakeup=lambda: wakeups.append(1)).start()
    try:
        c = Collector(r)
        assert wait_for(lambda: c.poll().kinds() == ["opened"])
        dev.write(LINE * 3)
        assert wait_for(lambda: c.poll().data == LINE * 3)
        assert all(t > 1000.0 for t in c.times)
        assert wakeups  # the node is woken for complete lines
        assert r.state().connected
    finally:
        r.close()
        dev.close()
    assert not r.alive


def test_pty_that_vanishes_and_comes_back(tmp_path, clock):
    dev = FakePty(tmp_path / "gnss")
    dev.open()
    r = SerialReader(dev.link, clock=clock, backoff_initial=0.05, backoff_max=0.2).start()
    try:
        c = Collector(r)
        # pyserial flushes the input buffer when it opens: write once it is open
        assert wait_for(lambda: r.state().connected)
        dev.write(LINE)
        assert wait_for(lambda: c.poll().data == LINE)
        dev.close()  # the simulator's "device disappears": pty closed, symlink removed
        assert wait_for(lambda: "lost" in c.poll().kinds())
        assert wait_for(lambda: not r.state().connected and r.state().failures >= 2)
        st = r.state()
        assert st.last_error and st.retry_in is not None
        assert "error" in c.poll().kinds()  # "cannot open" reported once, not per retry
        assert c.kinds().count("error") == 1
        dev.open()  # a new pty, the symlink re-pointed
        assert wait_for(lambda: r.state().opens == 2 and r.state().connected)
        dev.write(LINE * 2)
        assert wait_for(lambda: c.poll().data == LINE * 3)
        opened = [e for e in c.events if e.kind == "opened"]
        assert [e.opens for e in opened] == [1, 2]
    finally:
        r.close()
        if dev.master >= 0:
            dev.close()


def test_port_missing_at_start_is_retried(tmp_path, clock):
    dev = FakePty(tmp_path / "imu")
    r = SerialReader(dev.link, clock=clock, backoff_initial=0.05, backoff_max=0.1).start()
    try:
        assert wait_for(lambda: r.state().failures >= 3)  # keeps retrying, no exception
        assert r.alive and not r.state().connected
        dev.open()
        assert wait_for(lambda: r.state().connected)
        c = Collector(r)
        dev.write(LINE)
        assert wait_for(lambda: c.poll().data == LINE)
    finally:
        r.close()
        if dev.master >= 0:
            dev.close()


def test_backoff_is_bounded(tmp_path, clock):
    r = SerialReader(
        str(tmp_path / "never"), clock=clock, backoff_initial=0.01, backoff_max=0.04
    ).start()
    try:
        assert wait_for(lambda: r.state().failures >= 6)
        assert r.state().retry_in == pytest.approx(0.04)
    finally:
        r.close()


def test_bad_url_is_reported_not_raised(clock):
    r = SerialReader("nosuchscheme://x", clock=clock, backoff_initial=0.05).start()
    try:
        assert wait_for(lambda: r.state().failures >= 1)
        assert "ValueError" in r.state().last_error and r.alive
    finally:
        r.close()


def test_socket_url_reconnects(clock):
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    served = []

    def serve():
        for _ in range(2):
            conn, _ = server.accept()
            time.sleep(0.2)  # pyserial discards what is already waiting when it connects
            conn.sendall(LINE)
            served.append(1)
            time.sleep(0.1)
            conn.close()  # the far end hangs up

    th = threading.Thread(target=serve, daemon=True)
    th.start()
    r = SerialReader(
        f"socket://127.0.0.1:{port}", clock=clock, backoff_initial=0.05, backoff_max=0.1
    ).start()
    try:
        c = Collector(r)
        assert wait_for(lambda: c.poll().data == LINE * 2)
        assert wait_for(lambda: r.state().opens >= 2)
        assert "lost" in c.kinds()
    finally:
        r.close()
        server.close()
