"""Pseudo-terminals for the simulated serial devices (docs/interfaces.md), no rclpy.

Design notes: ``docs/design/sim.md``, section ``morvarid_sim.ptys``.
"""

from __future__ import annotations

import errno
import fcntl
import os
import select
import tty
from dataclasses import dataclass
from pathlib import Path

import yaml

PENDING_CAP = 4096


@dataclass
class PtyStats:
    bytes_written: int = 0
    writes: int = 0
    dropped_writes: int = 0
    dropped_bytes: int = 0
    opens: int = 0
    closes: int = 0


class PtyDevice:
    """One simulated serial device (see module docstring)."""

    def __init__(self, name: str):
        self.name = name
        self.master = -1
        self.slave = -1
        self.slave_path: str | None = None
        self.stats = PtyStats()
        self._pending = b""
        self._poll = None

    @property
    def is_open(self) -> bool:
        return self.master >= 0

    def open(self) -> str:
        master, slave = os.openpty()
        tty.setraw(slave)
        flags = fcntl.fcntl(master, fcntl.F_GETFL)
        fcntl.fcntl(master, fcntl.F_SETFL, flags | os.O_NONBLOCK)
        self.master, self.slave = master, slave
        self._poll = select.poll()
        self._poll.register(master, select.POLLOUT)
        self.slave_path = os.ttyname(slave)
        self._pending = b""
        self.stats.opens += 1
        return self.slave_path

    def close(self) -> None:
        for fd in (self.master, self.slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        if self.master >= 0:
            self.stats.closes += 1
        self.master = self.slave = -1
        self.slave_path = None
        self._pending = b""
        self._poll = None

    def write(self, data: bytes) -> bool:
        """Write without blocking; False (and counted) when the data had to be dropped."""
        if self.master < 0 or not self._poll.poll(0):  # gone, or full (cheaper than EAGAIN)
            self._drop(data)
            return False
        if self._pending:
            self._pending = self._try(self._pending)
            if self._pending:
                self._drop(data)
                return False
        rest = self._try(data)
        if rest:
            if len(rest) <= PENDING_CAP:
                self._pending = rest
            else:
                self._drop(rest)
                return False
        return True

    def read(self, n: int = 4096) -> bytes:
        """What the other end wrote (a device that also listens: the motor board), without
        blocking; b"" when nothing is there or the device is closed."""
        if self.master < 0:
            return b""
        try:
            return os.read(self.master, n)
        except (BlockingIOError, InterruptedError):
            return b""
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EIO):
                return b""
            raise

    def _try(self, data: bytes) -> bytes:
        """Write what the pty takes; return the unwritten tail."""
        try:
            n = os.write(self.master, data)
        except BlockingIOError:
            return data
        except OSError as exc:
            if exc.errno in (errno.EAGAIN, errno.EIO):
                return data
            raise
        self.stats.writes += 1
        self.stats.bytes_written += n
        return data[n:]

    def _drop(self, data: bytes) -> None:
        self.stats.dropped_writes += 1
        self.stats.dropped_bytes += len(data)


class DeviceSet:
    """The devices of one simulator run, their ``devices.yaml`` and ``dev/`` symlinks."""

    def __init__(self, run_dir, names, symlinks: bool = True):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.dev_dir = self.run_dir / "dev"
        self.symlinks = symlinks
        if symlinks:
            self.dev_dir.mkdir(exist_ok=True)
        self.devices = {n: PtyDevice(n) for n in names}
        for n in names:
            self._open(n)
        self.write_yaml()

    @property
    def yaml_path(self) -> Path:
        return self.run_dir / "devices.yaml"

    def link_path(self, name: str) -> Path:
        return self.dev_dir / name

    def paths(self) -> dict[str, str | None]:
        return {n: d.slave_path for n, d in self.devices.items()}

    def write_yaml(self) -> None:
        tmp = self.yaml_path.with_suffix(".yaml.tmp")
        tmp.write_text(yaml.safe_dump(self.paths(), sort_keys=False))
        os.replace(tmp, self.yaml_path)

    def _open(self, name: str) -> None:
        path = self.devices[name].open()
        if self.symlinks:
            link = self.link_path(name)
            tmp = link.with_name(f".{name}.tmp")
            if tmp.is_symlink() or tmp.exists():
                tmp.unlink()
            os.symlink(path, tmp)
            os.replace(tmp, link)

    def set_present(self, name: str, present: bool) -> bool:
        """Open or close ``name`` to match ``present``; True when something changed."""
        dev = self.devices[name]
        if present == dev.is_open:
            return False
        if present:
            self._open(name)
        else:
            dev.close()
            if self.symlinks:
                try:
                    self.link_path(name).unlink()
                except FileNotFoundError:
                    pass
        self.write_yaml()
        return True

    def write(self, name: str, data: bytes) -> bool:
        return self.devices[name].write(data)

    def close(self) -> None:
        """Close every pty and remove the symlinks (devices.yaml is left as a record)."""
        for name, dev in self.devices.items():
            dev.close()
            if self.symlinks:
                try:
                    self.link_path(name).unlink()
                except FileNotFoundError:
                    pass
