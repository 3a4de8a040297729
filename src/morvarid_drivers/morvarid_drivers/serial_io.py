"""A serial reader thread that never blocks the executor and survives vanishing ports.

Design notes: ``docs/design/drivers.md``, section ``morvarid_drivers.serial_io``.
"""

from __future__ import annotations

import collections
import threading
from typing import NamedTuple

import serial

from .core import PortState


class PortEvent(NamedTuple):
    kind: str  # "opened", "lost", "error"
    text: str
    opens: int  # successful opens so far (2+ on "opened": a reconnection)


class SerialReader:
    def __init__(
        self,
        url: str,
        baud: int = 4800,
        clock=None,
        wakeup=None,
        read_timeout: float = 0.1,
        backoff_initial: float = 0.5,
        backoff_max: float = 10.0,
        queue_max: int = 2000,
        name: str = "",
    ):
        if clock is None:
            import time

            clock = time.monotonic
        self.url = url
        self.baud = int(baud)
        self.name = name or url
        self._clock = clock
        self._wakeup = wakeup
        self._read_timeout = float(read_timeout)
        self._backoff_initial = float(backoff_initial)
        self._backoff_max = float(backoff_max)
        self._queue_max = int(queue_max)
        self._chunks: collections.deque = collections.deque()
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._state = PortState(url=url)
        self._thread: threading.Thread | None = None
        self._serial = None

    # ---- node side ------------------------------------------------------------

    def start(self) -> SerialReader:
        if self._thread is None:
            self._thread = threading.Thread(
                target=self._run, name=f"serial:{self.name}", daemon=True
            )
            self._thread.start()
        return self

    def close(self, timeout: float = 2.0) -> None:
        self._stop.set()
        ser = self._serial
        if ser is not None:
            try:
                ser.cancel_read()
            except Exception:
                pass
        if self._thread is not None:
            self._thread.join(timeout)

    def drain(self) -> list[tuple[float, bytes | PortEvent]]:
        """Everything received since the last call: (receive time, bytes or PortEvent)."""
        out = []
        pop = self._chunks.popleft
        while True:
            try:
                out.append(pop())
            except IndexError:
                return out

    def write(self, data: bytes) -> bool:
        """Send ``data`` on the open port (any thread); False when the port is not open
        or the write failed (the reader thread notices a vanished port and reopens)."""
        ser = self._serial
        if ser is None:
            return False
        try:
            ser.write(data)
            return True
        except Exception:  # SerialException / OSError: the port went away
            return False

    def state(self) -> PortState:
        with self._lock:
            s = self._state
            return PortState(
                s.url, s.connected, s.opens, s.failures, s.last_error, s.retry_in, s.dropped_chunks
            )

    @property
    def alive(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    # ---- reader thread ------------------------------------------------------------

    def _event(self, kind: str, text: str) -> None:
        try:
            t = self._clock()
        except Exception:
            t = 0.0
        self._chunks.append((t, PortEvent(kind, text, self._state.opens)))
        if self._wakeup is not None:
            self._wakeup()

    def _run(self) -> None:
        delay = self._backoff_initial
        last_error = None
        while not self._stop.is_set():
            try:
                ser = serial.serial_for_url(
                    self.url, baudrate=self.baud, timeout=self._read_timeout, write_timeout=0.2
                )
            except Exception as exc:  # SerialException, OSError, ValueError (bad URL)
                msg = f"{type(exc).__name__}: {exc}"
                with self._lock:
                    self._state.connected = False
                    self._state.failures += 1
                    self._state.last_error = msg
                    self._state.retry_in = delay
                if msg != last_error:  # log each distinct failure once, not every retry
                    self._event("error", f"cannot open {self.url}: {msg}; retrying")
                    last_error = msg
                if self._stop.wait(delay):
                    break
                delay = min(delay * 2.0, self._backoff_max)
                continue
            self._serial = ser
            with self._lock:
                self._state.connected = True
                self._state.opens += 1
                self._state.retry_in = None
                opens = self._state.opens
            self._event("opened", f"opened {self.url}" + (" again" if opens > 1 else ""))
            delay = self._backoff_initial
            last_error = None
            try:
                self._read_loop(ser)
            except Exception as exc:  # SerialException / OSError: the port went away
                msg = f"{type(exc).__name__}: {exc}"
                with self._lock:
                    self._state.connected = False
                    self._state.failures += 1
                    self._state.last_error = msg
                    self._state.retry_in = delay
                if not self._stop.is_set():
                    self._event("lost", f"lost {self.url}: {msg}; reopening")
                    last_error = None
            finally:
                self._serial = None
                try:
                    ser.close()
                except Exception:
                    pass
                with self._lock:
                    self._state.connected = False
            if self._stop.wait(delay):
                break

    def _read_loop(self, ser) -> None:
        clock = self._clock
        chunks = self._chunks
        while not self._stop.is_set():
            data = ser.read(1)
            if not data:
                continue
            n = ser.in_waiting
            if n:
                data += ser.read(n)
            t = clock()
            if len(chunks) >= self._queue_max:
                with self._lock:
                    self._state.dropped_chunks += 1
                continue
            chunks.append((t, data))
            if self._wakeup is not None and (b"\n" in data or b"\r" in data or b"\x00" in data):
                self._wakeup()
