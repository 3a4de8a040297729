"""The rclpy-free driver pipeline: bytes -> frames -> sentences -> device outputs.

``DriverCore`` glues ``framing.LineAssembler``, ``nmea.SentenceDecoder`` and a device
mapper (``gnss.GnssMapper``, ``compass.CompassMapper``, ``imu.ImuMapper``,
``sonar.SonarMapper``) and keeps the counters the 1 Hz diagnostics report
(``LinkStats``). Nothing a byte stream contains can make it raise: every candidate
either yields outputs, or is counted as good-without-data, or is counted under one
``Reject`` reason with the last error kept as text.

Mappers implement ``handle(sentence, t) -> list`` and may raise ``nmea.Rejected``
(e.g. stale), ``nmea.NoData`` or ValueError (garbage in a field: unparsable).
``t`` is the receive time in seconds on the node clock (ROS time, so sim time works).
"""

from __future__ import annotations

from dataclasses import dataclass

from morvarid_common.config import param
from morvarid_common.diagnostics import ERROR, OK, WARN, Status
from morvarid_common.framing import tag_time

from .framing import NMEA_MAX_LENGTH, Frame, LineAssembler
from .nmea import NoData, Reject, Rejected, SentenceDecoder

# Variance used for "not measured" parts of a covariance that REP-145's -1 cannot mark
# (e.g. roll and pitch of a heading-only orientation): large enough to carry no weight.
UNKNOWN_VARIANCE = 1.0e6


@dataclass(frozen=True)
class LinkConfig:
    """Parameters every serial driver shares (a sonar_node has one set for all ports)."""

    baud: int = param(4800, "serial baud rate (ignored by ptys and socket:// URLs)")
    accept_missing_checksum: bool = param(
        False, "accept sentences that carry no *hh checksum (else rejected: no_checksum)"
    )
    max_line_length: int = param(
        160,
        "longest accepted sentence, characters from '$' through the checksum without CR LF; "
        "NMEA 0183 allows 80 (82 with CR LF) but real receivers send longer ones (many-"
        "constellation GSA/GSV, high-precision GGA): those are accepted and counted in "
        "long_sentences; longer than this: rejected as too_long",
    )
    stale_timeout: float = param(1.0, "s without good data before diagnostics WARN")
    lost_timeout: float = param(5.0, "s without a good sentence before diagnostics ERROR")
    source_timeout: float = param(
        2.0, "s after which a preferred sentence type counts as absent and the next is used"
    )
    reconnect_initial: float = param(0.5, "s: first retry delay after a port failed or vanished")
    reconnect_max: float = param(10.0, "s: longest retry delay (the delay doubles up to it)")
    read_timeout: float = param(0.1, "s: serial read timeout of the reader thread")
    stamp_source: str = param(
        "receipt",
        "receipt: stamp with the node clock when the bytes were read; tag: with the "
        "sentence's NMEA 4.10 TAG block c: time when it has one (a logger or a simulator "
        "on the same clock as ROS), else on receipt",
    )

    def validate(self) -> None:
        if self.stamp_source not in ("receipt", "tag"):
            raise ValueError("stamp_source must be receipt or tag")
        if self.baud <= 0:
            raise ValueError("baud must be > 0")
        if not 8 <= self.max_line_length <= 4096:
            raise ValueError("max_line_length must be in 8..4096")
        if not 0 < self.stale_timeout <= self.lost_timeout:
            raise ValueError("need 0 < stale_timeout <= lost_timeout")
        if self.source_timeout <= 0:
            raise ValueError("source_timeout must be > 0")
        if not 0 < self.reconnect_initial <= self.reconnect_max:
            raise ValueError("need 0 < reconnect_initial <= reconnect_max")
        if not 0 < self.read_timeout <= 1.0:
            raise ValueError("read_timeout must be in (0, 1] s")


class Preference:
    """Choose among sentence types that carry the same quantity (HDT > HDG > HDM...).

    A type is used when no better-ranked type was seen within ``timeout`` s before it;
    ``forced`` (a type name) uses that one only. Times are receive times in seconds.
    """

    def __init__(self, order: tuple[str, ...], timeout: float, forced: str = "auto"):
        self.order = tuple(order)
        self.timeout = float(timeout)
        forced = (forced or "auto").upper()
        if forced != "AUTO" and forced not in self.order:
            raise ValueError(f"source {forced!r} is not one of auto, {', '.join(self.order)}")
        self.forced = None if forced == "AUTO" else forced
        self._last: dict[str, float] = {}
        self._better = {s: self.order[:i] for i, s in enumerate(self.order)}

    def use(self, source: str, t: float) -> bool:
        self._last[source] = t
        if self.forced is not None:
            return source == self.forced
        better_ones = self._better.get(source)
        if better_ones is None:  # not one of order: ValueError, as order.index says
            better_ones = self.order[: self.order.index(source)]
        for better in better_ones:
            tb = self._last.get(better)
            if tb is not None and 0.0 <= t - tb <= self.timeout:
                return False
        return True

    def reset(self) -> None:
        self._last.clear()


class LinkStats:
    """Counters of one input (one port): the diagnostics values."""

    def __init__(self):
        self.good: dict[str, int] = {}
        self.no_data: dict[str, int] = {}
        self.rejected: dict[Reject, int] = {r: 0 for r in Reject}
        self.good_total = 0
        self.long_sentences = 0  # accepted sentences longer than NMEA's 80 characters
        self.tag_stamped = 0  # sentences stamped with their TAG block's c: time
        self.last_error = ""
        self.last_error_t: float | None = None
        self.last_sentence_t: float | None = None
        self.last_data_t: float | None = None
        self.first_t: float | None = None
        self._rate_t: float | None = None
        self._rate_counts: dict[str, int] = {}
        self.rates: dict[str, float] = {}

    def reject(self, reason: Reject, detail: str, text: str, t: float) -> None:
        self.rejected[reason] += 1
        snippet = text if len(text) <= 40 else text[:37] + "..."
        self.last_error = f"{reason.value}: {detail} [{snippet!r}]"
        self.last_error_t = t

    def sentence(self, kind: str, t: float, has_data: bool) -> None:
        self.good[kind] = self.good.get(kind, 0) + 1
        self.good_total += 1
        self.last_sentence_t = t
        if has_data:
            self.last_data_t = t
        else:
            self.no_data[kind] = self.no_data.get(kind, 0) + 1

    def update_rates(self, now: float) -> dict[str, float]:
        """Sentences per second of each type since the previous call."""
        if self._rate_t is not None and now > self._rate_t:
            dt = now - self._rate_t
            self.rates = {
                k: (n - self._rate_counts.get(k, 0)) / dt for k, n in sorted(self.good.items())
            }
        elif self._rate_t is None:
            self.rates = {}
        self._rate_t = now
        self._rate_counts = dict(self.good)
        return self.rates

    @property
    def rejected_total(self) -> int:
        return sum(self.rejected.values())


class DriverCore:
    """One input's pipeline: ``feed(bytes, t)`` -> (frames, outputs)."""

    def __init__(self, mapper, supported, cfg: LinkConfig):
        self.mapper = mapper
        self.cfg = cfg
        self.assembler = LineAssembler(cfg.max_line_length)
        self.decoder = SentenceDecoder(supported, cfg.accept_missing_checksum)
        self.stats = LinkStats()

    def feed(self, data: bytes, t: float) -> tuple[list[Frame], list]:
        frames, stamped = self.feed_stamped(data, t)
        return frames, [o for o, _ in stamped]

    def feed_stamped(self, data: bytes, t: float) -> tuple[list[Frame], list]:
        """``feed`` with each output's stamp: ``t``, or its TAG block's ``c:`` time with
        ``stamp_source: tag`` (counted in ``tag_stamped``; without one, ``t``)."""
        if self.stats.first_t is None:
            self.stats.first_t = t
        frames = self.assembler.feed(data)
        outputs: list = []
        by_tag = self.cfg.stamp_source == "tag"
        for frame in frames:
            ts = t
            if by_tag and frame.tag is not None:
                tt, _ = tag_time(frame.tag)
                if tt is not None:
                    ts = tt
                    self.stats.tag_stamped += 1
            outputs.extend((o, ts) for o in self.handle(frame, ts))
        return frames, outputs

    def handle(self, frame: Frame, t: float) -> list:
        stats = self.stats
        kind = "?"
        try:
            if frame.reject is not None:
                raise Rejected(
                    Reject.TOO_LONG,
                    f"{len(frame.text)} characters > max_line_length {self.assembler.max_length}",
                )
            sentence = self.decoder.decode(frame.text)
            kind = sentence.kind
            out = self.mapper.handle(sentence, t)
        except Rejected as exc:
            stats.reject(exc.reason, exc.detail, frame.text, t)
            return []
        except NoData as exc:
            stats.sentence(kind, t, has_data=False)
            stats.last_error = f"no data in {kind}: {exc}"
            stats.last_error_t = t
            return []
        except Exception as exc:  # garbage in a field (ValueError) or anything else
            stats.reject(Reject.UNPARSABLE, f"{kind}: {type(exc).__name__}: {exc}", frame.text, t)
            return []
        has_data = any(getattr(o, "has_data", True) for o in out) if out else True
        stats.sentence(kind, t, has_data)
        if len(frame.text) > NMEA_MAX_LENGTH:
            stats.long_sentences += 1
        return out

    def link_reset(self) -> None:
        """The port was reopened: drop the partial line and the time history."""
        self.assembler.reset()
        reset = getattr(self.mapper, "reset", None)
        if callable(reset):
            reset()


@dataclass
class PortState:
    """What the reader thread reports about its port (see serial_io.SerialReader)."""

    url: str = ""
    connected: bool = False
    opens: int = 0
    failures: int = 0
    last_error: str = ""
    retry_in: float | None = None
    dropped_chunks: int = 0


def link_status(
    name: str,
    core: DriverCore,
    port: PortState,
    now: float,
    cfg: LinkConfig,
    extra: dict | None = None,
) -> Status:
    """The diagnostics Status of one input: OK, WARN (stale / no data), ERROR (lost or
    port not open), with rates, counts per sentence type and per rejection reason."""
    s = core.stats
    rates = s.update_rates(now)
    values: dict = {
        "port": port.url,
        "connected": port.connected,
        "port_opens": port.opens,
        "port_failures": port.failures,
        "port_error": port.last_error,
        "bytes": core.assembler.bytes,
        "junk_bytes": core.assembler.junk_bytes,
        "dropped_chunks": port.dropped_chunks,
        "good": s.good_total,
        "long_sentences": s.long_sentences,
        "tag_stamped": s.tag_stamped,
        "rate_hz": f"{sum(rates.values()):.2f}",
    }
    for k, n in sorted(s.good.items()):
        values[f"good_{k}"] = n
        values[f"rate_{k}_hz"] = f"{rates.get(k, 0.0):.2f}"
    for k, n in sorted(s.no_data.items()):
        values[f"no_data_{k}"] = n
    for r in Reject:
        values[f"rejected_{r.value}"] = s.rejected[r]
    values["last_error"] = s.last_error
    age_sentence = None if s.last_sentence_t is None else max(0.0, now - s.last_sentence_t)
    age_data = None if s.last_data_t is None else max(0.0, now - s.last_data_t)
    since_start = 0.0 if s.first_t is None else max(0.0, now - s.first_t)
    values["age_s"] = "never" if age_sentence is None else f"{age_sentence:.2f}"
    values["data_age_s"] = "never" if age_data is None else f"{age_data:.2f}"
    if extra:
        values.update(extra)

    if not port.connected:
        retry = "" if port.retry_in is None else f", retrying in {port.retry_in:.1f} s"
        level, msg = ERROR, f"port not open: {port.last_error or 'opening'}{retry}"
    elif age_sentence is None:
        if since_start > cfg.lost_timeout:
            level, msg = ERROR, "lost: no valid sentence received"
        elif since_start > cfg.stale_timeout or s.first_t is None:
            level, msg = WARN, "waiting for data"
        else:
            level, msg = OK, "starting"
    elif age_sentence > cfg.lost_timeout:
        level, msg = ERROR, f"lost: no valid sentence for {age_sentence:.1f} s"
    elif age_sentence > cfg.stale_timeout:
        level, msg = WARN, f"stale: no valid sentence for {age_sentence:.1f} s"
    elif age_data is None or age_data > cfg.stale_timeout:
        level, msg = WARN, "sentences without data (no fix / no bottom / invalid status)"
    else:
        level, msg = OK, f"ok: {sum(rates.values()):.1f} sentences/s"
    return Status(level=level, message=msg, values=values, name=name)
