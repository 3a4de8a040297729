"""The bag's time line for a field log: one time per sentence, never going back.

Design notes: ``docs/design/ingest.md``, section ``morvarid_ingest.timeline``.
"""

from __future__ import annotations

from collections.abc import Callable

from morvarid_drivers.gnss import DAY, tod_difference

EPS = 1e-6


class Timeline:
    """``add(item, own, dup_key)`` -> items placed so far via ``emit(t, item)``, or, with
    ``emit=None``, appended as ``(t, item)`` to ``placed`` (the caller takes them)."""

    def __init__(
        self,
        emit: Callable | None,
        gap: float = 2.0,
        resync: float = 10.0,
        max_pending: int = 20000,
        start: float = 1.0,
    ):
        self.emit = emit
        self.placed: list = []
        self.gap = float(gap)
        self.resync = float(resync)
        self.max_pending = int(max_pending)
        self.start = float(start)  # where a log without any time starts
        self.epoch: float | None = None
        self.offset = 0.0
        self.pending: list = []
        self.before_first: list = []
        self.last_t: float | None = None
        self.gaps: list[float] = []
        self.backward: list[float] = []
        self.resets = 0
        self._behind_since: float | None = None  # own time where the backward run began
        self._epoch_keys: set = set()
        self.duplicate_epochs = 0
        self.first_epoch: float | None = None

    # -- placing ------------------------------------------------------------------
    def _place(self, t: float, item) -> None:
        if self.last_t is not None and t <= self.last_t:
            t = self.last_t + EPS
        self.last_t = t
        if self.emit is None:
            self.placed.append((t, item))
        else:
            self.emit(t, item)

    def _flush(self, until: float | None) -> None:
        """Place the pending lines of the current epoch, up to ``until``."""
        items, self.pending = self.pending, []
        if not items:
            return
        e = self.epoch
        span = None if until is None else until - e
        step = span / len(items) if span is not None and 0 < span <= self.gap else 1e-3
        if self.emit is not None:
            for k, item in enumerate(items):
                self._place(e + k * step, item)
        else:  # the ingest's batch path: _place inlined
            last = self.last_t
            add = self.placed.append
            for k, item in enumerate(items):
                t = e + k * step
                if last is not None and t <= last:
                    t = last + EPS
                last = t
                add((t, item))
            self.last_t = last
        if until is None:
            self.epoch = self.last_t

    def add(self, item, own: float | None, dup_key=None) -> str | None:
        """Queue one line; returns the quirk it showed ("backward", "gap", "duplicate")."""
        quirk = None
        if own is not None:
            own = own + self.offset
        if self.epoch is None:
            if own is None:
                self.before_first.append(item)
                if len(self.before_first) >= self.max_pending:
                    self._start_at(self.start, forward=True)
                return None
            self._start_at(own)
            self._epoch_keys = {dup_key} if dup_key else set()
            self.pending.append(item)
            return None
        if own is None:
            self.pending.append(item)
        elif own > self.epoch + 1e-3:
            if self._behind_since is not None:
                self._behind_since = None
            if own - self.epoch > self.gap:
                self.gaps.append(own - self.epoch)
                quirk = "gap"
            self._flush(own)
            self.epoch = own
            self._epoch_keys = {dup_key} if dup_key else set()
            self.pending.append(item)
        elif own >= self.epoch - 1e-3:
            if dup_key is not None:
                if dup_key in self._epoch_keys:
                    self.duplicate_epochs += 1
                    quirk = "duplicate"
                self._epoch_keys.add(dup_key)
            self.pending.append(item)
        else:
            quirk = self._backward(own)
            self.pending.append(item)
        if len(self.pending) >= self.max_pending:
            self._flush(None)
        return quirk

    def _backward(self, own: float) -> str:
        if self._behind_since is None:
            self._behind_since = own
            self.backward.append(self.epoch - own)
            return "backward"
        if own - self._behind_since >= self.resync:
            # the earlier time base goes on: a new time base continuing from here
            self.resets += 1
            self.offset += self.epoch - own + 1e-3
            self._behind_since = None
            return "reset"
        return "backward_run"

    def _start_at(self, t: float, forward: bool = False) -> None:
        """The first epoch: the lines before it placed 1 ms apart before it (closer
        when that would go below 0 s), or, ``forward`` (a log with no time yet: the
        lines from ``t`` on), after it."""
        early = self.before_first
        self.before_first = []
        n = len(early)
        self.first_epoch = t
        if forward:
            for k, item in enumerate(early):
                self._place(t + k * 1e-3, item)
            t = self.last_t if self.last_t is not None else t
        else:
            step = 1e-3 if t - n * 1e-3 >= 0 else max(t, 0.0) / (n + 1)
            for k, item in enumerate(early):
                self._place(max(t - (n - k) * step, 0.0), item)
        self.epoch = t

    def finish(self) -> None:
        if self.epoch is None:
            self._start_at(self.start, forward=True)
        self._flush(None)


class GnssClock:
    """GNSS times -> POSIX seconds: dates from RMC/ZDA, times of day on the running date.

    ``date_seconds`` is POSIX seconds at midnight of the running date; a time of day is
    placed within 12 h of the last one (``tod_difference``), so it rolls over midnight
    forward (and a late one backward) without a date.
    """

    def __init__(self, midnight: float | None = None):
        self.last: float | None = None  # POSIX s of the last GNSS time
        self.midnight = midnight  # a date known before any time (pre-scan or --date)
        self.dates = 0

    def with_date(self, midnight: float, tod: float) -> float:
        t = midnight + tod
        self.last = t
        self.dates += 1
        return t

    def time_of_day(self, tod: float) -> float | None:
        if self.last is None:
            if self.midnight is None:
                return None
            self.last = self.midnight + tod
            return self.last
        prev_tod = self.last % DAY
        t = self.last + tod_difference(tod, prev_tod)
        if t > self.last:
            self.last = t
        return t
