"""``morvarid bag repair BAG``: recover a bag whose recorder was killed.

Design notes: ``docs/design/bag.md``, section ``morvarid_bag.repair``.
"""

from __future__ import annotations

import argparse
import io
import json
import os
import re
import sys
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from . import bag as bagmod

MAGIC = b"\x89MCAP0\r\n"


@dataclass
class ScanResult:
    """What a record walk of one ``.mcap`` found."""

    path: Path
    complete: bool = False
    schemas: dict = field(default_factory=dict)  # id -> mcap.records.Schema
    channels: dict = field(default_factory=dict)  # id -> mcap.records.Channel
    messages: list = field(default_factory=list)  # mcap.records.Message in file order
    metadata: dict = field(default_factory=dict)  # name -> dict (last one wins)
    chunks_ok: int = 0
    chunks_bad: int = 0
    good_bytes: int = 0
    size: int = 0

    @property
    def lost_bytes(self) -> int:
        return max(0, self.size - self.good_bytes)


def scan_mcap(path) -> ScanResult:
    """Read every whole, CRC-valid record of ``path`` (which may be cut short)."""
    from mcap.data_stream import ReadDataStream
    from mcap.opcode import Opcode
    from mcap.records import Channel, Chunk, Footer, Message, Metadata, Schema
    from mcap.stream_reader import breakup_chunk

    path = Path(path)
    res = ScanResult(path)
    data = path.read_bytes()
    res.size = len(data)
    if data[:8] != MAGIC:
        raise bagmod.BagError(f"{path}: not an MCAP file (bad magic)")
    pos = 8
    res.good_bytes = pos

    def take(records) -> None:
        for rec in records:
            if isinstance(rec, Schema):
                res.schemas[rec.id] = rec
            elif isinstance(rec, Channel):
                res.channels[rec.id] = rec
            elif isinstance(rec, Message):
                res.messages.append(rec)

    while pos + 9 <= len(data):
        opcode = data[pos]
        length = int.from_bytes(data[pos + 1 : pos + 9], "little")
        end = pos + 9 + length
        if end > len(data):
            break  # the cut: this record was never finished
        body = data[pos + 9 : end]
        stream = ReadDataStream(io.BytesIO(body))
        try:
            if opcode == Opcode.CHUNK:
                chunk = Chunk.read(stream)
                try:
                    take(breakup_chunk(chunk, validate_crc=True))
                    res.chunks_ok += 1
                except Exception:
                    res.chunks_bad += 1
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
                take([(Schema if opcode == Opcode.SCHEMA else Channel).read(stream)])
            elif opcode == Opcode.MESSAGE:
                take([Message.read(stream, length)])
            elif opcode == Opcode.METADATA:
                md = Metadata.read(stream)
                res.metadata[md.name] = dict(md.metadata)
            elif opcode == Opcode.FOOTER:
                Footer.read(stream)
                res.complete = data[end : end + 8] == MAGIC
                res.good_bytes = end + 8 if res.complete else end
                break
        except Exception:
            break  # a record that does not parse: treat like the cut
        pos = end
        res.good_bytes = pos
    return res


def _file_index(name: str) -> int:
    m = re.search(r"_(\d+)\.mcap$", name)
    return int(m.group(1)) if m else 0


def _qos_from_channel(meta: dict) -> list:
    text = meta.get("offered_qos_profiles", "")
    if not text:
        return []
    try:
        q = yaml.safe_load(text) or []
    except yaml.YAMLError:
        return []
    out = []
    for item in q:
        item = dict(item)
        if any(isinstance(item.get(k), int) for k in bagmod._V8_NAMES):
            item = bagmod._v8_qos(yaml.safe_dump([item]))[0]
        out.append(item)
    return out


def rewrite(scan: ScanResult, dest: Path, custom_data: dict, info_for_record: dict) -> None:
    """Write the recovered content of ``scan`` as a finished MCAP at ``dest``."""
    from importlib.metadata import version

    from mcap.writer import CompressionType, Writer

    with open(dest, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        w.start(profile="ros2", library=f"morvarid_bag repair/mcap-{version('mcap')}")
        schema_map = {}
        for sid, s in sorted(scan.schemas.items()):
            schema_map[sid] = w.register_schema(s.name, s.encoding, s.data)
        chan_map = {}
        for cid, c in sorted(scan.channels.items()):
            chan_map[cid] = w.register_channel(
                c.topic, c.message_encoding, schema_map.get(c.schema_id, 0), dict(c.metadata)
            )
        for m in scan.messages:
            if m.channel_id in chan_map:
                w.add_message(
                    chan_map[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence
                )
        if custom_data:
            w.add_metadata(bagmod.CUSTOM_RECORD, dict(custom_data))
        w.add_metadata("rosbag2", {"serialized_metadata": bagmod.dump_yaml(info_for_record)})
        w.finish()
        f.flush()
        os.fsync(f.fileno())


def _summary_of_complete(path: Path) -> ScanResult:
    """Schemas, channels, counts and metadata of a finished MCAP (no rewrite needed)."""
    from mcap.reader import make_reader

    res = ScanResult(path, complete=True)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        if summary is None:
            return scan_mcap(path)
        res.schemas = dict(summary.schemas)
        res.channels = dict(summary.channels)
        res.stats = summary.statistics  # type: ignore[attr-defined]
        for md in reader.iter_metadata():
            res.metadata[md.name] = dict(md.metadata)
    res.size = res.good_bytes = path.stat().st_size
    return res


# how far into a restarted file (and back from the cut in the files before it) the
# per-topic edges of a gap are looked for: a topic not seen within it has no edge
TOPIC_EDGE_WINDOW_NS = 30 * 1_000_000_000


def _by_log_time(scan: ScanResult, reverse: bool):
    """(topic, log time) of one file's messages in log-time order: from the scan when
    the file was cut short (its messages are at hand), else through the mcap reader."""
    if scan.messages:
        topic = {cid: c.topic for cid, c in scan.channels.items()}
        for m in sorted(scan.messages, key=lambda m: m.log_time, reverse=reverse):
            yield topic.get(m.channel_id, "?"), m.log_time
        return
    from mcap.reader import make_reader

    with open(scan.path, "rb") as f:
        for _, ch, m in make_reader(f).iter_messages(reverse=reverse):
            yield ch.topic, m.log_time


def _topic_edges(scan: ScanResult, last: bool, window_ns: int) -> dict[str, int]:
    """Each topic's first (``last`` False) or last log time in one file, looked for
    within ``window_ns`` of the file's own first (last) message."""
    found: dict[str, int] = {}
    want = {c.topic for c in scan.channels.values()}
    edge = None
    for topic, t in _by_log_time(scan, reverse=last):
        edge = t if edge is None else edge
        if abs(t - edge) > window_ns or want <= found.keys():
            break
        found.setdefault(topic, int(t))
    return found


def gaps_of(scans: list[ScanResult], files: list) -> list[dict]:
    """The recording's gaps: before each file a restarted recorder began (its
    ``morvarid.resume`` record), from the last message before it to its first; and
    per topic (``topics``: each topic's own last message before and first after, where
    they differ from the file's: a new recorder matches its subscriptions one by one,
    so a topic can start later than the file)."""
    gaps = []
    for i in range(1, len(scans)):
        resume = scans[i].metadata.get(bagmod.RESUME_RECORD)
        if resume is None:
            continue
        before = [k for k in range(i) if files[k].count]
        start = max((files[k].end_ns for k in before), default=0)
        end = files[i].start_ns if files[i].count else start
        per_topic = {}
        if before and files[i].count:
            prev = _topic_edges(scans[before[-1]], True, TOPIC_EDGE_WINDOW_NS)
            first = _topic_edges(scans[i], False, TOPIC_EDGE_WINDOW_NS)
            for topic in sorted(set(prev) & set(first)):
                a, b = prev[topic], first[topic]
                if (a, b) != (start, end):
                    per_topic[topic] = {
                        "from_ns": a,
                        "to_ns": b,
                        "seconds": round(max(0, b - a) / 1e9, 3),
                    }
        gap = {
            "file": files[i].path,
            "from_ns": int(start),
            "to_ns": int(end),
            "seconds": round(max(0, end - start) / 1e9, 3),
            "why": str(resume.get("why", "recorder restarted")),
        }
        if per_topic:
            gap["topics"] = per_topic
        gaps.append(gap)
    return gaps


def repair(path, backup: bool = True, force: bool = False) -> dict:
    """Repair the bag at ``path`` in place; returns a summary of what was done."""
    p = bagmod.bag_dir(path)
    mcaps = sorted(p.glob("*.mcap"), key=lambda m: (_file_index(m.name), m.name))
    if not mcaps:
        raise bagmod.BagError(f"{p}: no .mcap files")
    problems = bagmod.bag_health(p)
    summary = {"bag": str(p), "problems": problems, "files": [], "rewritten": []}
    if not problems and not force:
        summary["changed"] = False
        return summary

    old_custom = {}
    if (p / bagmod.METADATA_FILE).exists():
        try:
            old_custom = dict(bagmod.read_metadata(p).get("custom_data") or {})
        except bagmod.BagError:
            old_custom = {}

    scans = []
    for m in mcaps:
        scans.append(_summary_of_complete(m) if bagmod.mcap_is_complete(m) else scan_mcap(m))

    custom = dict(old_custom)
    for s in scans:
        custom.update(bagmod._custom_from_mcap_records(s.metadata))

    topics: dict[str, bagmod.TopicRecord] = {}
    files: list[bagmod.FileRecord] = []
    for s in scans:
        rec = bagmod.FileRecord(s.path.name)
        stats = getattr(s, "stats", None)
        counts: dict[int, int] = {}
        if stats is not None:
            counts = dict(stats.channel_message_counts)
            rec.count = int(stats.message_count)
            rec.start_ns, rec.end_ns = int(stats.message_start_time), int(stats.message_end_time)
        else:
            times = [m.log_time for m in s.messages]
            for m in s.messages:
                counts[m.channel_id] = counts.get(m.channel_id, 0) + 1
            rec.count = len(times)
            if times:
                rec.start_ns, rec.end_ns = min(times), max(times)
        files.append(rec)
        for cid, c in s.channels.items():
            schema = s.schemas.get(c.schema_id)
            msgtype = schema.name if schema is not None else ""
            t = topics.get(c.topic)
            if t is None:
                type_hash = dict(c.metadata).get("topic_type_hash", "")
                if not type_hash and msgtype and bagmod.ensure_type(msgtype):
                    type_hash = bagmod.typestore().hash_rihs01(msgtype)
                t = bagmod.TopicRecord(
                    c.topic,
                    msgtype,
                    _qos_from_channel(dict(c.metadata)),
                    type_hash,
                    c.message_encoding or "cdr",
                )
                topics[c.topic] = t
            t.count += counts.get(cid, 0)
        summary["files"].append(
            {
                "file": s.path.name,
                "complete": s.complete,
                "messages": rec.count,
                "chunks_ok": s.chunks_ok,
                "chunks_bad": s.chunks_bad,
                "bytes_dropped": s.lost_bytes,
                "last_log_time_ns": rec.end_ns,
            }
        )

    custom["morvarid.repaired"] = "true"
    gaps = gaps_of(scans, files)
    if gaps:
        custom[bagmod.GAPS_KEY] = json.dumps(gaps)
    info = bagmod.build_metadata(topics.values(), files, custom)
    for s in scans:
        if s.complete:
            continue
        tmp = s.path.with_suffix(".mcap.tmp")
        rewrite(s, tmp, custom, info)
        if backup:
            os.replace(s.path, s.path.with_suffix(".mcap.orig"))
        os.replace(tmp, s.path)
        summary["rewritten"].append(s.path.name)
    bagmod.write_metadata_file(p, info)
    summary["changed"] = True
    summary["message_count"] = info["message_count"]
    return summary


def repair_files(path, names, backup: bool = True) -> list[str]:
    """Rewrite the cut-short files ``names`` of the bag at ``path`` as finished MCAPs,
    leaving ``metadata.yaml`` alone: what a restarted recorder has done to the files of
    the recorder before it while it records into a new one (``bag.BagWriter``)."""
    p = bagmod.bag_dir(path)
    done = []
    for name in names:
        m = p / name
        if not m.exists() or bagmod.mcap_is_complete(m):
            continue
        s = scan_mcap(m)
        custom = bagmod._custom_from_mcap_records(s.metadata)
        rec = bagmod.FileRecord(m.name, count=len(s.messages))
        if s.messages:
            rec.start_ns = min(x.log_time for x in s.messages)
            rec.end_ns = max(x.log_time for x in s.messages)
        tmp = m.with_suffix(".mcap.tmp")
        rewrite(s, tmp, custom, bagmod.build_metadata([], [rec], custom))
        if backup:
            os.replace(m, m.with_suffix(".mcap.orig"))
        os.replace(tmp, m)
        done.append(name)
    return done


def merge_when_whole(path, pid: int, poll: float = 0.2) -> bool:
    """Wait until every ``.mcap`` of the bag is whole (the recorder ``pid`` closed its
    file), then rebuild ``metadata.yaml`` over all of them; False when ``pid`` exits
    first with a file still cut (killed again: the next repair does it)."""
    import time

    p = bagmod.bag_dir(path)
    while not all(bagmod.mcap_is_complete(m) for m in p.glob("*.mcap")):
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            if not all(bagmod.mcap_is_complete(m) for m in p.glob("*.mcap")):
                return False
            break
        except PermissionError:
            pass
        time.sleep(poll)
    repair(p, force=True)
    return True


def main(argv=None) -> int:
    """``morvarid bag repair BAG``: make a cut-short bag readable again."""
    ap = argparse.ArgumentParser(prog="morvarid bag repair", description=main.__doc__)
    ap.add_argument("bag", help="bag directory")
    ap.add_argument("--no-backup", action="store_true", help="do not keep <file>.mcap.orig")
    ap.add_argument("--force", action="store_true", help="rebuild metadata.yaml even if whole")
    ap.add_argument(
        "--only",
        action="append",
        default=[],
        metavar="FILE",
        help="rewrite just this cut-short .mcap, not metadata.yaml (repeatable)",
    )
    ap.add_argument(
        "--merge-when-whole",
        type=int,
        default=0,
        metavar="PID",
        help="with --only: then wait until every file is whole (the recorder PID closed "
        "its own) and rebuild metadata.yaml; give up if PID exits first",
    )
    args = ap.parse_args(argv)
    if args.only:
        try:
            done = repair_files(args.bag, args.only, backup=not args.no_backup)
            print(f"rewrote {', '.join(done) if done else 'nothing'}", flush=True)
            if args.merge_when_whole:
                merge_when_whole(args.bag, args.merge_when_whole)
        except (bagmod.BagError, OSError) as exc:
            print(f"error: {exc}", file=sys.stderr)
            return 1
        return 0
    try:
        s = repair(args.bag, backup=not args.no_backup, force=args.force)
    except (bagmod.BagError, OSError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if not s["changed"]:
        print(f"{s['bag']}: nothing to repair (metadata and every .mcap are whole)")
        return 0
    for prob in s["problems"]:
        print(f"found: {prob}")
    for f in s["files"]:
        state = "whole" if f["complete"] else "cut short"
        extra = ""
        if not f["complete"]:
            extra = (
                f", {f['chunks_ok']} chunks recovered, {f['chunks_bad']} corrupt chunks "
                f"dropped, {f['bytes_dropped']} trailing bytes dropped"
            )
        print(f"{f['file']}: {state}, {f['messages']} messages{extra}")
    print(
        f"{s['bag']}: repaired; metadata.yaml rebuilt with {s['message_count']} messages"
        + (f"; rewrote {', '.join(s['rewritten'])}" if s["rewritten"] else "")
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
