"""The player's clock and pacing state machine (pure: steady nanoseconds in, events out).

``PlayClock.step(now_ns)`` advances the bag time by ``rate`` times the steady time since
the last step and returns what to publish, in order: ``("clock", ns)`` and
``("play", (play_ns, topic, log_ns, raw))``, and ``("warn", text)`` to log. Before the
first message it waits ``start_delay``, then for the subscribers (``unmatched``) at most
``wait_timeout``, then ``match_settle``. Pacing (``heard``): the bag time never leads
the newest ``pace_topic`` stamp by more than ``max_lead`` (extended by one ``max_lead``
per ``pace_stall`` held without news; dropped after ``pace_timeout`` of silence).
See docs/design/replay.md for why; ``player_node`` is its rclpy adapter.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable


class PlayClock:
    def __init__(
        self,
        items: Iterable[tuple],
        created_ns: int,
        *,
        rate: float = 1.0,
        clock_period: float = 0.01,
        publish_clock: bool = True,
        start_delay: float = 1.0,
        wait_timeout: float = 30.0,
        match_settle: float = 0.5,
        pace: bool = False,
        max_lead: float = 0.3,
        pace_stall: float = 0.5,
        pace_timeout: float = 5.0,
        pace_topic: str = "",
    ):
        self._iter = iter(items)
        self._t_created = int(created_ns)
        self.rate = float(rate)
        self.publish_clock = publish_clock
        self.start_delay, self.wait_timeout = start_delay, wait_timeout
        self.match_settle = match_settle
        self.max_lead, self.pace_stall, self.pace_timeout = max_lead, pace_stall, pace_timeout
        self.pace_topic = pace_topic
        self._clock_period_ns = int(clock_period * 1e9)
        self._next = None
        self._started = False
        self._gave_up_waiting = False
        self._matched_at = None
        self._bag_now = 0
        self._t_last = 0
        self.last_clock = -1
        self.counts = {"late_max_ms": 0.0, "held_s": 0.0, "stall_breaks": 0}
        self._pace_stamp = None  # newest header stamp heard on pace_topic (ns)
        self._pace_heard = 0  # steady ns when it was heard
        self._pace_extra = 0  # ns of lead added by stall breaks since that message
        self._stall_mark = 0  # steady ns of that message or of the last stall break
        self.pacing = bool(pace)
        self.done = False

    def heard(self, stamp_ns: int | None, now_ns: int) -> None:
        """A ``pace_topic`` message with header stamp ``stamp_ns`` came at ``now_ns``."""
        st = stamp_ns
        if st is not None and st > 0 and (self._pace_stamp is None or st > self._pace_stamp):
            self._pace_stamp = st
            self._pace_extra = 0
        self._pace_heard = self._stall_mark = now_ns

    def _clock(self, out: list, log_ns: int) -> None:
        if not self.publish_clock or log_ns <= self.last_clock:
            return
        out.append(("clock", int(log_ns)))
        self.last_clock = int(log_ns)

    def step(self, now: int, unmatched: Callable[[], list[str]] | None = None) -> list[tuple]:
        out: list[tuple] = []
        if self.done:
            return out
        if not self._started:
            waited = (now - self._t_created) * 1e-9
            if waited < self.start_delay:
                return out
            missing = [] if self._gave_up_waiting or unmatched is None else unmatched()
            if missing:
                if waited < self.start_delay + self.wait_timeout:
                    return out
                out.append(("warn", f"playing although nothing subscribes to {', '.join(missing)} yet"))  # fmt: skip
                self._gave_up_waiting = True
            if self._matched_at is None:
                self._matched_at = now
            if (now - self._matched_at) * 1e-9 < self.match_settle:
                return out  # the subscribers' side of the match may still be under way
            self._next = next(self._iter, None)
            if self._next is None:
                self.done = True
                return out
            self._started = True
            self._bag_now = self._next[0]
            self._t_last = now
            self._clock(out, self._next[0])
        step = int((now - self._t_last) * self.rate)
        self._t_last = now
        target = self._bag_now + step
        limit = self._pace_limit(now, out)
        if limit is not None and target > limit:
            target = max(self._bag_now, limit)
            self.counts["held_s"] = round(self.counts["held_s"] + step / self.rate * 1e-9, 3)
        self._bag_now = target
        # the clock advances first (never past the next message), then the due messages
        # go out, each preceded by clock = its play time when that is ahead of the clock
        if self._next is not None and target - self.last_clock >= self._clock_period_ns:
            self._clock(out, min(target, self._next[0]))
        while self._next is not None and self._next[0] <= target:
            play_ns = self._next[0]
            if play_ns > self.last_clock:
                self._clock(out, play_ns)
            out.append(("play", self._next))
            late = (target - play_ns) / (self.rate * 1e6)
            if late > self.counts["late_max_ms"]:
                self.counts["late_max_ms"] = round(late, 2)
            self._next = next(self._iter, None)
        if self._next is None:
            self.done = True
        return out

    def _pace_limit(self, now: int, out: list) -> int | None:
        """The bag time the clock may not pass (pacing on ``pace_topic``), or None."""
        if not self.pacing or self._pace_stamp is None:
            return None
        silent = (now - self._pace_heard) * 1e-9
        if silent > self.pace_timeout:
            self.pacing = False
            out.append(("warn", f"{self.pace_topic} silent for {self.pace_timeout:g} s: pacing stopped"))  # fmt: skip
            return None
        lead = int(self.max_lead * 1e9)
        limit = self._pace_stamp + lead + self._pace_extra
        # a consumer that publishes only when its clock passes its next period (an EKF
        # timer) can wait for a clock the player holds back: after pace_stall of silence
        # at the limit, allow one more max_lead (a real stall keeps stretching slowly)
        if self._bag_now >= limit and (now - self._stall_mark) * 1e-9 > self.pace_stall:
            self._pace_extra += lead
            self._stall_mark = now
            self.counts["stall_breaks"] += 1
            limit += lead
        return limit
