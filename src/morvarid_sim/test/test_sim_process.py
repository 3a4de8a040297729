"""sim_hull_node as a real process: ptys read by pyserial, faults seen from outside."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import pynmea2
import serial
import yaml
from morvarid_common.testing import NodeProcesses, allocate_domain_id, wait_for
from morvarid_sim.sentences import checksum

from morvarid_sim.config import DEVICES

NODE = str(Path(sys.executable).with_name("sim_hull_node"))


def test_process_ptys_dropout_and_nofix(tmp_path):
    run_dir = tmp_path / "run"
    argv = [
        NODE,
        "--ros-args",
        "-p",
        "use_sim_time:=true",
        "-p",
        "speedup:=4.0",
        "-p",
        f"run_dir:={run_dir}",
        "-p",
        'device_dropouts:="[[compass, 2.0, 4.0]]"',  # quoted: a YAML string
        "-p",
        'gnss_outages:="[[1.0, 3.0]]"',
        "-p",
        "gnss_outage_mode:=nofix",
    ]
    with allocate_domain_id() as lease, NodeProcesses(lease.domain_id, tmp_path / "log") as procs:
        proc = procs.start("sim_hull", argv)
        link = run_dir / "dev" / "gnss"
        up = wait_for(
            lambda: (
                proc.poll() is not None or (run_dir / "devices.yaml").exists() and link.exists()
            ),
            20.0,
        )
        assert up and proc.poll() is None, procs.log_text("sim_hull")
        paths = yaml.safe_load((run_dir / "devices.yaml").read_text())
        assert set(paths) == set(DEVICES)
        gnss = serial.Serial(str(link), timeout=0.05)
        imu = serial.Serial(str(run_dir / "dev" / "imu"), timeout=0.05)
        gnss_data, imu_data = b"", b""
        compass_gone = compass_back = False
        try:
            end = time.monotonic() + 2.5  # about 10 s of sim time at speedup 4
            while time.monotonic() < end:
                gnss_data += gnss.read(8192)
                imu_data += imu.read(8192)
                exists = (run_dir / "dev" / "compass").exists()
                compass_gone |= not exists
                compass_back |= compass_gone and exists
        finally:
            gnss.close()
            imu.close()
        assert proc.poll() is None, procs.log_text("sim_hull")
        assert compass_gone and compass_back
        after = yaml.safe_load((run_dir / "devices.yaml").read_text())
        assert after["compass"] and (run_dir / "dev" / "compass").resolve() == Path(
            after["compass"]
        )
        with serial.Serial(str(run_dir / "dev" / "compass"), timeout=0.05) as compass:
            compass.reset_input_buffer()
            got = b""
            end = time.monotonic() + 3.0
            while got.count(b"\r\n") < 3 and time.monotonic() < end:
                got += compass.read(4096)
        lines = got.decode("ascii").split("\r\n")[1:-1]
        assert lines and all(pynmea2.parse(s, check=True).talker == "HC" for s in lines)
        glines = gnss_data.decode("ascii").split("\r\n")[1:-1]
        msgs = [pynmea2.parse(s, check=True) for s in glines]
        ggas = [m for m in msgs if m.sentence_type == "GGA"]
        assert len(ggas) > 10
        assert any(m.gps_qual == 0 for m in ggas) and any(m.gps_qual == 1 for m in ggas)
        vlines = imu_data.decode("ascii").split("\r\n")[1:-1]
        assert len(vlines) > 100
        for s in vlines:
            body, cs = s[1:].split("*")
            assert body.startswith("VNYMR,") and int(cs, 16) == checksum(body)
        assert procs.stop("sim_hull") == 0, procs.log_text("sim_hull")
    assert not (run_dir / "dev" / "gnss").exists()  # symlinks removed on shutdown
