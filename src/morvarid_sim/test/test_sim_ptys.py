"""Pseudo-terminal devices, devices.yaml and symlinks, non-blocking writes, pacing."""

from __future__ import annotations

import os
import time

import serial
import yaml
from morvarid_sim.pacing import Pacer
from morvarid_sim.ptys import DeviceSet

from morvarid_sim import sentences as nm
from morvarid_sim.config import DEVICES


def read_for(port: serial.Serial, seconds: float = 0.5, want: int = 1) -> bytes:
    buf = b""
    end = time.monotonic() + seconds
    while time.monotonic() < end and len(buf) < want:
        buf += port.read(4096)
    return buf


def test_devices_yaml_symlinks_and_raw_bytes(tmp_path):
    ds = DeviceSet(tmp_path, DEVICES)
    try:
        paths = yaml.safe_load((tmp_path / "devices.yaml").read_text())
        assert list(paths) == list(DEVICES)
        for name in DEVICES:
            link = tmp_path / "dev" / name
            assert link.is_symlink() and os.readlink(link) == paths[name]
            assert paths[name].startswith("/dev/pts/")
        assert len(set(paths.values())) == len(DEVICES)
        line = nm.gga(1529049600.0, 36.85, 53.37, 0.0).encode()
        with serial.Serial(str(tmp_path / "dev" / "gnss"), 115200, timeout=0.05) as port:
            port.reset_input_buffer()
            data = line + b"\n\r\r\n" + line
            assert ds.write("gnss", data)
            got = read_for(port, 2.0, len(data))
        assert got == data  # raw: no CR/LF translation, no echo
        assert ds.devices["gnss"].stats.bytes_written == len(data)
    finally:
        ds.close()
    assert not (tmp_path / "dev" / "gnss").exists()


def test_write_never_blocks_without_reader_and_counts_drops(tmp_path):
    ds = DeviceSet(tmp_path, ["imu"])
    try:
        chunk = nm.vnymr(1, 2, 3, (0, 0, 0), (0, 0, -9.81), (0, 0, 0)).encode() * 20
        t0 = time.monotonic()
        results = [ds.write("imu", chunk) for _ in range(2000)]  # about 5 MB, nobody reads
        assert time.monotonic() - t0 < 30.0  # returned at all: it would hang if blocking
        st = ds.devices["imu"].stats
        assert not all(results) and st.dropped_writes > 0
        assert st.dropped_writes == results.count(False)
        assert st.bytes_written + st.dropped_bytes <= len(chunk) * 2000 + 4096
        assert st.bytes_written > 0
        # a reader that attaches later gets whole lines after the first line break
        with serial.Serial(str(tmp_path / "dev" / "imu"), timeout=0.05) as port:
            port.reset_input_buffer()
            ds.write("imu", chunk)
            got = read_for(port, 2.0, len(chunk))
        assert b"$VNYMR" in got
    finally:
        ds.close()


def test_device_disappears_and_comes_back(tmp_path):
    ds = DeviceSet(tmp_path, ["gnss", "compass"])
    try:
        first = ds.paths()["gnss"]
        assert ds.set_present("gnss", False)
        assert not ds.set_present("gnss", False)  # idempotent
        assert not (tmp_path / "dev" / "gnss").exists()
        assert yaml.safe_load((tmp_path / "devices.yaml").read_text())["gnss"] is None
        assert not ds.write("gnss", b"$x\r\n")  # dropped and counted, no error
        assert ds.devices["gnss"].stats.dropped_writes == 1
        assert ds.set_present("gnss", True)
        again = yaml.safe_load((tmp_path / "devices.yaml").read_text())["gnss"]
        assert again and os.readlink(tmp_path / "dev" / "gnss") == again
        with serial.Serial(str(tmp_path / "dev" / "gnss"), timeout=0.05) as port:
            ds.write("gnss", b"$GPTXT,back*00\r\n")
            assert read_for(port, 2.0, 16) == b"$GPTXT,back*00\r\n"
        assert ds.devices["gnss"].stats.opens == 2
        assert first.startswith("/dev/pts/")
    finally:
        ds.close()


class FakeClock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_pacer_tracks_speedup_and_resets_when_behind():
    clk = FakeClock()
    p = Pacer(speedup=10.0, dt=0.01, clock=clk, max_lag=0.5)
    steps = 0
    for _ in range(100):  # 1 wall second in 10 ms ticks
        clk.now += 0.01
        steps += p.due(steps)
    assert steps == 1000  # 10 sim s
    clk.now += 5.0  # the machine stalled for 5 s: no burst of 5000 steps
    assert p.due(steps) == 0 and p.lag_resets == 1
    clk.now += 0.1
    assert p.due(steps) == 100
    fast = Pacer(speedup=0.0, dt=0.01, clock=clk, budget=0.02)
    assert fast.due(0) > 10**6
    assert not fast.over_budget()
    clk.now += 0.03
    assert fast.over_budget()
    assert Pacer(1.0, 0.01, clock=clk).timer_period() == 0.02
    assert Pacer(2.0, 0.01, clock=clk).timer_period() == 0.01
    assert Pacer(4.0, 0.01, clock=clk).timer_period() == 0.005
    assert Pacer(100.0, 0.01, clock=clk).timer_period() == 0.005


def test_pacer_achieved_rate():
    clk = FakeClock()
    p = Pacer(speedup=5.0, dt=0.01, clock=clk)
    clk.now += 2.0
    assert p.update_rate(1000) == 5.0
