"""rosbag2 (MCAP) writing and reading for the recorder, player, repair and report.

No rclpy import. ``BagWriter`` writes chunked, zstd-compressed MCAP with the ``mcap``
library plus the rosbag2 layer (Jazzy, metadata version 9: schemas, channel QoS and
type hashes, the ``rosbag2`` metadata record, ``metadata.yaml``), closing chunks by
time so a killed recorder loses at most a second; ``BagReader`` reads through
``rosbags``; labels (``morvarid.source``) live in ``custom_data``. Also QoS helpers,
``bag_health`` and ``morvarid bag info``. Why not rosbags' writer, and the format
checked against rosbag2: docs/design/bag.md (bag.py).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import functools
import importlib
import json
import os
import re
import struct
import sys
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml
from mcap.opcode import Opcode
from mcap.records import MessageIndex as _McapMessageIndex
from morvarid_common import contract

METADATA_FILE = "metadata.yaml"
ROS_DISTRO = "jazzy"
ROSBAG2_VERSION = 9
SOURCE_KEY = "morvarid.source"
DATUM_KEY = "morvarid.datum"  # custom_data: the map datum LAT,LON a field bag was ingested in
CUSTOM_RECORD = "morvarid"
RESUME_RECORD = "morvarid.resume"  # in the first file a restarted recorder writes
GAPS_KEY = "morvarid.gaps"  # custom_data: JSON list of the recording's gaps (restarts)
TOPICS_RECORD = "morvarid.topics"  # the channels in id order, top level (a cut file keeps it)
INFINITE_SEC, INFINITE_NSEC = 9223372036, 854775807  # RMW_DURATION_INFINITE
_INFINITE_NS = INFINITE_SEC * 1_000_000_000 + INFINITE_NSEC

# QoS the recorder requests before a publisher's offer is known (``default_qos``), and
# the player's latched topics: the first contract's guess, kept as it was. Discovery
# corrects the others (mission/status is offered latched, gnss/time_reference best effort:
# contract.TOPICS), and test_bag_recorder's issue-21 race depends on that.
LATCHED_TOPICS = (contract.MISSION_PATH, contract.MISSION_PLAN, contract.CONTROL_MODE)
SENSOR_TOPICS = tuple(
    t for t in contract.names(contract.SENSOR) if t != contract.GNSS_TIME_REFERENCE
)

# The contract's recorded topics (morvarid_common.contract, docs/interfaces.md): relative
# name -> type. The recorder subscribes to these at start, before discovery sees them.
CONTRACT_TYPES = contract.types(recorded=True)


class BagError(RuntimeError):
    """A bag that cannot be written or read as asked (message says why)."""


# ---------------------------------------------------------------------------------------
# QoS in the rosbag2 version-9 form
# ---------------------------------------------------------------------------------------
def _time_dict(ns: int | None) -> dict:
    if ns is None or ns >= _INFINITE_NS or ns < 0:
        return {"sec": INFINITE_SEC, "nsec": INFINITE_NSEC}
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return {"sec": sec, "nsec": nsec}


def qos_dict(
    reliability: str = "reliable",
    durability: str = "volatile",
    history: str = "keep_last",
    depth: int = 10,
    deadline_ns: int | None = None,
    lifespan_ns: int | None = None,
    liveliness: str = "automatic",
    liveliness_lease_ns: int | None = None,
    avoid_ros_namespace_conventions: bool = False,
) -> dict:
    """One offered QoS profile as rosbag2 v9 writes it (enum names, sec/nsec times).

    ``None`` durations mean infinite (RMW_DURATION_INFINITE, what Fast DDS reports for an
    unset deadline, lifespan and lease).
    """
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": _time_dict(deadline_ns),
        "lifespan": _time_dict(lifespan_ns),
        "liveliness": liveliness,
        "liveliness_lease_duration": _time_dict(liveliness_lease_ns),
        "avoid_ros_namespace_conventions": bool(avoid_ros_namespace_conventions),
    }


def relative_name(topic: str) -> str:
    return topic.lstrip("/")


def topic_matches(topic: str, rel: str) -> bool:
    """``/ns/gnss/fix`` matches ``gnss/fix`` (relative names under any namespace)."""
    t = "/" + relative_name(topic)
    return t == "/" + rel or t.endswith("/" + rel)


def default_qos(topic: str) -> dict:
    """The contract's QoS for a topic whose publisher offer is not known."""
    if any(topic_matches(topic, t) for t in LATCHED_TOPICS):
        return qos_dict("reliable", "transient_local", depth=1)
    if any(topic_matches(topic, t) for t in SENSOR_TOPICS):
        return qos_dict("best_effort", "volatile", depth=5)
    return qos_dict("reliable", "volatile", depth=10)


def adapt_qos(offers: list[dict]) -> dict:
    """The QoS to request (recorder) or offer (player) for a set of recorded offers.

    rosbag2's rule (``Rosbag2QoS::adapt_request_to_offers``): reliable only when every
    publisher offers reliable, transient local only when every publisher offers it.
    """
    if not offers:
        return qos_dict()
    reliable = all(o.get("reliability") == "reliable" for o in offers)
    latched = all(o.get("durability") == "transient_local" for o in offers)
    return qos_dict(
        "reliable" if reliable else "best_effort",
        "transient_local" if latched else "volatile",
        depth=max(10, max(int(o.get("depth") or 0) for o in offers)),
    )


# ---------------------------------------------------------------------------------------
# Types
# ---------------------------------------------------------------------------------------
@functools.lru_cache(maxsize=1)
def typestore():
    """rosbags' Jazzy typestore (message definitions, RIHS01 hashes, CDR codecs)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def message_class(msgtype: str):
    """The ROS message class of ``pkg/msg/Name`` (imported on first use)."""
    pkg, kind, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{pkg}.{kind}"), name)


def split_list(text: str) -> list[str]:
    """``"a, b c"`` -> ``["a", "b", "c"]`` (a list parameter given as one string)."""
    return [s for s in re.split(r"[,\s]+", text.strip()) if s]


def _share_dirs() -> list[Path]:
    dirs = []
    for prefix in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        if prefix:
            dirs.append(Path(prefix) / "share")
    dirs.append(Path(sys.prefix) / "share")
    return dirs


def ensure_type(msgtype: str) -> bool:
    """Make sure ``msgtype`` (``pkg/msg/Name``) is in the typestore.

    Types missing from rosbags' built-in Jazzy store are loaded from the ``.msg`` files
    the ROS packages install under ``share/<pkg>/msg/`` (ament prefixes, then this
    Python's prefix, where the PyPI ROS wheels put them). Returns False if not found.
    """
    store = typestore()
    if msgtype in store.types:
        return True
    from rosbags.typesys import get_types_from_msg

    parts = msgtype.split("/")
    if len(parts) != 3:
        return False
    pkg, kind, name = parts
    for share in _share_dirs():
        path = share / pkg / kind / f"{name}.msg"
        if path.exists():
            try:
                types = get_types_from_msg(path.read_text(), msgtype)
                store.register(types)
            except Exception:
                return False
            # dependencies of the new type
            for dep in _field_types(path.read_text(), pkg):
                ensure_type(dep)
            return msgtype in store.types
    return False


def _field_types(text: str, pkg: str) -> list[str]:
    out = []
    builtin = {
        "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
        "int32", "uint32", "int64", "uint64", "string", "wstring", "time", "duration",
    }  # fmt: skip
    for line in text.splitlines():
        line = line.split("#", 1)[0].strip()
        if not line or "=" in line.split()[0]:
            continue
        typ = re.sub(r"\[.*\]", "", line.split()[0])
        typ = typ.split("<=")[0]
        if typ in builtin:
            continue
        if "/" in typ:
            p, n = typ.split("/")[0], typ.split("/")[-1]
        else:
            p, n = pkg, typ
        out.append(f"{p}/msg/{n}")
    return out


def message_definition(msgtype: str) -> tuple[str, str]:
    """(concatenated ros2msg definition, RIHS01 type hash) for ``msgtype``."""
    if not ensure_type(msgtype):
        raise BagError(f"unknown message type {msgtype!r}: no definition in the typestore")
    store = typestore()
    msgdef, _ = store.generate_msgdef(msgtype, ros_version=2)
    return msgdef, store.hash_rihs01(msgtype)


def deserialize(raw: bytes, msgtype: str):
    """CDR bytes -> rosbags message object (attribute access like the ROS message)."""
    ensure_type(msgtype)
    return typestore().deserialize_cdr(raw, msgtype)


def serialize(msg, msgtype: str) -> bytes:
    return bytes(typestore().serialize_cdr(msg, msgtype))


# ---------------------------------------------------------------------------------------
# Metadata
# ---------------------------------------------------------------------------------------
@dataclass
class TopicRecord:
    name: str
    msgtype: str
    offered_qos: list = field(default_factory=list)
    type_hash: str = ""
    serialization_format: str = "cdr"
    count: int = 0


@dataclass
class FileRecord:
    path: str
    start_ns: int = 0
    end_ns: int = 0
    count: int = 0


def build_metadata(
    topics: Iterable[TopicRecord],
    files: Iterable[FileRecord],
    custom_data: dict | None,
    ros_distro: str = ROS_DISTRO,
) -> dict:
    """The ``rosbag2_bagfile_information`` mapping (rosbag2 metadata version 9)."""
    topics = list(topics)
    files = list(files)
    counted = [f for f in files if f.count]
    count = sum(f.count for f in files)
    start = min((f.start_ns for f in counted), default=0)
    end = max((f.end_ns for f in counted), default=0)
    return {
        "version": ROSBAG2_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": int(end - start) if count else 0},
        "starting_time": {"nanoseconds_since_epoch": int(start)},
        "message_count": int(count),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": t.name,
                    "type": t.msgtype,
                    "serialization_format": t.serialization_format,
                    "offered_qos_profiles": list(t.offered_qos),
                    "type_description_hash": t.type_hash,
                },
                "message_count": int(t.count),
            }
            for t in topics
        ],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [f.path for f in files],
        "files": [
            {
                "path": f.path,
                "starting_time": {"nanoseconds_since_epoch": int(f.start_ns if f.count else 0)},
                "duration": {"nanoseconds": int(f.end_ns - f.start_ns) if f.count else 0},
                "message_count": int(f.count),
            }
            for f in files
        ],
        "custom_data": {str(k): str(v) for k, v in (custom_data or {}).items()} or None,
        "ros_distro": ros_distro,
    }


def dump_yaml(obj) -> str:
    return yaml.safe_dump(obj, default_flow_style=False, sort_keys=False, allow_unicode=True)


def write_metadata_file(bag_dir: Path, info: dict) -> None:
    """Write ``metadata.yaml`` atomically (temp file + rename)."""
    path = Path(bag_dir) / METADATA_FILE
    tmp = path.with_suffix(".yaml.tmp")
    tmp.write_text(dump_yaml({"rosbag2_bagfile_information": info}), encoding="utf-8")
    os.replace(tmp, path)


def read_metadata(bag_dir) -> dict:
    """``rosbag2_bagfile_information`` of a bag directory (BagError when missing/bad)."""
    path = Path(bag_dir) / METADATA_FILE
    if not path.exists():
        raise BagError(f"{bag_dir}: no {METADATA_FILE} (try `morvarid bag repair {bag_dir}`)")
    try:
        doc = yaml.safe_load(path.read_text(encoding="utf-8"))
        return doc["rosbag2_bagfile_information"]
    except Exception as exc:
        raise BagError(f"{path}: not a rosbag2 metadata file ({exc})") from exc


def parse_datum(custom: dict) -> tuple[float, float, float] | None:
    """The ``morvarid.datum`` label (``LAT,LON``: what ``morvarid ingest`` chose) of a
    bag's custom_data as (lat, lon, 0.0), or None when it has none (or a bad one)."""
    v = custom.get(DATUM_KEY)
    if not v:
        return None
    try:  # LAT,LON; LAT;LON in a replay's recording (its recorder's list splits at ",")
        lat, lon = (float(p) for p in re.split(r"[,;]", str(v))[:2])
    except ValueError:
        return None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        return None
    return lat, lon, 0.0


def bag_datum(path) -> tuple[float, float, float] | None:
    """``parse_datum`` of the bag at ``path`` (a directory or one of its files)."""
    try:
        return parse_datum(read_metadata(bag_dir(path)).get("custom_data") or {})
    except BagError:
        return None


def _custom_from_mcap_records(records: dict[str, dict]) -> dict:
    custom = {}
    ser = records.get("rosbag2", {}).get("serialized_metadata")
    if ser:
        try:
            info = yaml.safe_load(ser) or {}
            info = info.get("rosbag2_bagfile_information", info)
            custom.update(info.get("custom_data") or {})
        except yaml.YAMLError:
            pass
    custom.update(records.get(CUSTOM_RECORD, {}))
    return custom


# ---------------------------------------------------------------------------------------
# Writer
# ---------------------------------------------------------------------------------------
_MESSAGE_INDEX = Opcode.MESSAGE_INDEX
_MESSAGE = struct.Struct("<BQHIQQ")  # an MCAP Message record's opcode, length, header


class _MessageIndex(_McapMessageIndex):
    """mcap's MessageIndex, its entries packed in one call (mcap packs two per entry)."""

    def write(self, stream) -> None:
        stream.start_record(_MESSAGE_INDEX)
        stream.write2(self.channel_id)
        stream.write4(len(self.records) * 16)
        stream.write(np.asarray(self.records, dtype="<u8").tobytes())
        stream.finish_record()


class _McapFile:
    """One open ``.mcap`` of a bag, with its own ids and statistics."""

    def __init__(self, path: Path, chunk_size: int, compression: str):
        from mcap.writer import CompressionType, Writer

        comp = {
            "zstd": CompressionType.ZSTD,
            "lz4": CompressionType.LZ4,
            "none": CompressionType.NONE,
        }[compression]
        self.path = path
        self.stream = open(path, "xb")  # noqa: SIM115 - closed in finish()
        self.writer = Writer(self.stream, chunk_size=chunk_size, compression=comp)
        from importlib.metadata import version

        self.writer.start(profile="ros2", library=f"morvarid_bag/mcap-{version('mcap')}")
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}
        self.record = FileRecord(path.name)
        self.chunk_first_ns: int | None = None
        self.pending = 0

    def size(self) -> int:
        return self.stream.tell()

    def finish(self) -> None:
        self.writer.finish()
        self.stream.flush()
        os.fsync(self.stream.fileno())
        self.stream.close()


class BagWriter:
    """Write a rosbag2 directory: ``metadata.yaml`` plus ``<name>_<n>.mcap`` files.

    ``write()`` takes already serialised CDR bytes and a log time in ns (the recorder's
    ROS clock). A chunk is closed (compressed, written and flushed to the OS) when its
    log-time span would reach ``chunk_interval`` seconds, when it holds ``chunk_size``
    bytes, and on every ``flush()`` (the recorder calls it from a timer), so a process
    killed with SIGKILL leaves every closed chunk readable for ``repair``. With
    ``split_size`` (bytes) or ``split_duration`` (s) > 0, a new file is started when the
    current one reaches either limit.

    With ``resume`` (a recorder the launcher restarted, ``on_exit: restart``), an
    existing bag directory is not refused: the files in it are left as they are and
    this writer starts at the next file index (a new split, nothing overwritten), with a
    ``morvarid.resume`` MCAP metadata record saying why (``resume_note``).
    ``repair_earlier()`` rewrites the earlier files that were cut short (the killed
    recorder's last one) in a child process at low priority, so the recording is not
    held up, then waits: once ``close()`` has finished this writer's file (every file
    of the bag whole) it rebuilds ``metadata.yaml`` over all of them, with the gap
    between the last message before the restart and the first after it in
    ``custom_data`` ``morvarid.gaps`` (``repair.gaps_of``); ``morvarid bag info`` shows
    it. ``close()`` itself does no more than for a new bag (the launcher's SIGINT grace
    is short); if the recorder is killed again, ``morvarid bag repair`` does the same.
    """

    def __init__(
        self,
        path,
        *,
        chunk_interval: float = 1.0,
        chunk_size: int = 1 << 20,
        compression: str = "zstd",
        split_size: int = 0,
        split_duration: float = 0.0,
        custom_data: dict | None = None,
        ros_distro: str = ROS_DISTRO,
        resume: bool = False,
        resume_note: str = "recorder restarted",
    ):
        self.path = Path(path)
        earlier = sorted(self.path.glob("*.mcap"), key=lambda m: _mcap_index(m.name))
        self.resumed_after = earlier[-1].name if resume and earlier else ""
        self.first_index = _mcap_index(earlier[-1].name) + 1 if self.resumed_after else 0
        self.resume_note = resume_note
        if self.path.exists() and any(self.path.iterdir()) and not self.resumed_after:
            raise BagError(f"{self.path} exists and is not empty: not overwriting a bag")
        if compression not in ("zstd", "lz4", "none"):
            raise BagError(f"compression must be zstd, lz4 or none, not {compression!r}")
        if chunk_interval <= 0:
            raise BagError("chunk_interval must be > 0")
        self.path.mkdir(parents=True, exist_ok=True)
        self.chunk_interval_ns = int(chunk_interval * 1e9)
        self.chunk_size = int(chunk_size)
        self.compression = compression
        self.split_size = int(split_size)
        self.split_duration_ns = int(split_duration * 1e9)
        self.ros_distro = ros_distro
        self.custom_data: dict[str, str] = {str(k): str(v) for k, v in (custom_data or {}).items()}
        self.topics: dict[str, TopicRecord] = {}
        self._defs: dict[str, tuple[str, str]] = {}
        self.files: list[FileRecord] = []
        self._file: _McapFile | None = None
        self.closed = False
        self.chunks_closed = 0
        self._repairer = None
        self._open_file()
        if self.resumed_after:
            # the earlier channels first, in their order: rosbags reads a split bag's
            # channels by id, so a topic must keep its id in every file
            for name, msgtype, qos in topic_order(earlier[-1]):
                try:
                    self.add_topic(name, msgtype, qos)
                except BagError:
                    self.add_topic(name, msgtype, qos, msgdef="", type_hash="")

    # -- files -----------------------------------------------------------------------
    def _open_file(self) -> None:
        index = self.first_index + len(self.files)
        path = self.path / f"{self.path.name}_{index}.mcap"
        self._file = _McapFile(path, self.chunk_size, self.compression)
        self.files.append(self._file.record)
        self._write_rosbag2_record()
        if self.resumed_after and len(self.files) == 1:
            self._file.writer.add_metadata(
                RESUME_RECORD, {"after": self.resumed_after, "why": self.resume_note}
            )
        if self.custom_data:
            self._file.writer.add_metadata(CUSTOM_RECORD, dict(self.custom_data))
        for topic in self.topics.values():
            self._register(topic)
        if self.topics:
            self._write_topics_record()
        self._file.stream.flush()

    def _write_rosbag2_record(self) -> None:
        info = build_metadata(self.topics.values(), self.files, self.custom_data, self.ros_distro)
        self._file.writer.add_metadata("rosbag2", {"serialized_metadata": dump_yaml(info)})

    def _register(self, topic: TopicRecord) -> None:
        f = self._file
        msgdef, _ = self._defs[topic.msgtype]
        if topic.msgtype not in f.schemas:
            f.schemas[topic.msgtype] = f.writer.register_schema(
                topic.msgtype, "ros2msg", msgdef.encode()
            )
        f.channels[topic.name] = f.writer.register_channel(
            topic.name,
            topic.serialization_format,
            f.schemas[topic.msgtype],
            {
                "offered_qos_profiles": dump_yaml(list(topic.offered_qos)).strip()
                if topic.offered_qos
                else "",
                "topic_type_hash": topic.type_hash,
            },
        )

    def _split_due(self, log_ns: int) -> bool:
        f = self._file
        if self.split_size and f.size() >= self.split_size and f.record.count:
            return True
        return bool(
            self.split_duration_ns
            and f.record.count
            and log_ns - f.record.start_ns >= self.split_duration_ns
        )

    def _split(self) -> None:
        self._finish_file()
        self._open_file()
        write_metadata_file(self.path, self.metadata())

    def _finish_file(self) -> None:
        f = self._file
        self._write_rosbag2_record()
        if f.pending:
            self.chunks_closed += 1
        f.finish()
        self._file = None

    # -- topics and messages ---------------------------------------------------------
    def add_topic(
        self,
        name: str,
        msgtype: str,
        offered_qos: list | None = None,
        msgdef: str | None = None,
        type_hash: str | None = None,
    ) -> TopicRecord:
        """Declare a topic (a channel in the current and every later file)."""
        if self.closed:
            raise BagError("bag is closed")
        if name in self.topics:
            return self.topics[name]
        if msgtype not in self._defs:
            if msgdef is None or type_hash is None:
                msgdef, type_hash = message_definition(msgtype)
            self._defs[msgtype] = (msgdef, type_hash)
        topic = TopicRecord(name, msgtype, list(offered_qos or []), self._defs[msgtype][1])
        self.topics[name] = topic
        self._register(topic)
        self._write_topics_record()
        return topic

    def _write_topics_record(self) -> None:
        order = [[t.name, t.msgtype, t.offered_qos] for t in self.topics.values()]
        self._file.writer.add_metadata(TOPICS_RECORD, {"order": json.dumps(order)})

    def has_topic(self, name: str) -> bool:
        return name in self.topics

    def write(self, topic: str, log_ns: int, data: bytes, publish_ns: int | None = None) -> None:
        """Append one serialised message with log time ``log_ns`` (ns)."""
        if self.closed:
            raise BagError("bag is closed")
        rec = self.topics.get(topic)
        if rec is None:
            raise BagError(f"topic {topic!r} was not added")
        log_ns = int(log_ns)
        if self._split_due(log_ns):
            self._split()
        f = self._file
        if f.chunk_first_ns is not None and log_ns - f.chunk_first_ns >= self.chunk_interval_ns:
            self.flush()
        f.writer.add_message(
            f.channels[topic],
            log_time=log_ns,
            data=bytes(data),
            publish_time=int(publish_ns if publish_ns is not None else log_ns),
            sequence=rec.count & 0xFFFFFFFF,
        )
        if f.chunk_first_ns is None:
            f.chunk_first_ns = log_ns
        f.pending += 1
        r = f.record
        if r.count == 0:
            r.start_ns = r.end_ns = log_ns
        else:
            r.start_ns = min(r.start_ns, log_ns)
            r.end_ns = max(r.end_ns, log_ns)
        r.count += 1
        rec.count += 1

    def write_many(self, entries) -> None:
        """Append serialised messages ``[(topic, log_ns, data), ...]`` in their order.

        The same file, byte for byte, as ``write()`` for each (test_bag_write_many), but
        without the ``mcap`` writer's per-message record objects (8 us a message; the
        ingest writes millions): the message records go straight into mcap's chunk
        builder with one precompiled struct, and mcap closes the chunks. mcap 1.6 has no
        batch API, so this uses its writer's private chunk builder and statistics
        (pinned in requirements.lock). A writer that splits files takes ``write()``.
        """
        if self.closed:
            raise BagError("bag is closed")
        if self.split_size or self.split_duration_ns:
            for topic, log_ns, data in entries:
                self.write(topic, log_ns, data)
            return
        f = self._file
        w = f.writer
        cb = w._Writer__chunk_builder  # noqa: SLF001 - see the docstring
        stats = w._Writer__statistics  # noqa: SLF001
        finalize = w._Writer__maybe_finalize_chunk  # noqa: SLF001
        limit = w._Writer__chunk_size  # noqa: SLF001
        indices = cb.message_indices
        counts = stats.channel_message_counts
        channels = f.channels
        topics = self.topics
        interval = self.chunk_interval_ns
        r = f.record
        pack = _MESSAGE.pack
        # the counters live in locals and are put back before mcap closes a chunk
        buf = cb.record_writer._buffer  # noqa: SLF001
        pos = buf.tell()
        n_cb, cb_lo, cb_hi = cb.num_messages, cb.message_start_time, cb.message_end_time
        n_all, lo, hi = stats.message_count, stats.message_start_time, stats.message_end_time
        first, pending = f.chunk_first_ns, f.pending

        def put_back():
            f.pending = pending
            cb.num_messages, cb.message_start_time, cb.message_end_time = n_cb, cb_lo, cb_hi
            stats.message_count, stats.message_start_time = n_all, lo
            stats.message_end_time = hi
            f.chunk_first_ns = first

        for topic, log_ns, data in entries:
            rec = topics.get(topic)
            if rec is None:
                put_back()
                raise BagError(f"topic {topic!r} was not added")
            if first is not None and log_ns - first >= interval:
                put_back()
                self.flush()
                buf = cb.record_writer._buffer  # noqa: SLF001 - a new one after a chunk
                pos, n_cb, cb_lo, cb_hi, first, pending = 0, 0, 0, 0, None, 0
            ch = channels[topic]
            if n_all == 0 or log_ns < lo:
                lo = log_ns
            if log_ns > hi:
                hi = log_ns
            counts[ch] += 1
            n_all += 1
            if n_cb == 0 or log_ns < cb_lo:
                cb_lo = log_ns
            if log_ns > cb_hi:
                cb_hi = log_ns
            index = indices.get(ch)
            if index is None:
                index = indices[ch] = _MessageIndex(channel_id=ch, records=[])
            index.records.append((log_ns, pos))
            n_cb += 1
            n = len(data)
            buf.write(pack(5, 22 + n, ch, rec.count & 0xFFFFFFFF, log_ns, log_ns))
            buf.write(data)
            pos += 31 + n
            if pos > limit:
                put_back()
                finalize()
                buf = cb.record_writer._buffer  # noqa: SLF001
                pos, n_cb, cb_lo, cb_hi = 0, 0, 0, 0
            if first is None:
                first = log_ns
            if r.count == 0:
                r.start_ns = r.end_ns = log_ns
            elif log_ns < r.start_ns:
                r.start_ns = log_ns
            elif log_ns > r.end_ns:
                r.end_ns = log_ns
            r.count += 1
            rec.count += 1
            pending += 1
        put_back()

    def flush(self) -> None:
        """Close the pending chunk and hand everything written so far to the OS."""
        f = self._file
        if f is None:
            return
        if f.pending:
            f.writer.flush()
            self.chunks_closed += 1
        else:
            f.stream.flush()
        f.pending = 0
        f.chunk_first_ns = None

    def set_custom_data(self, key: str, value: str) -> None:
        """Set one ``custom_data`` label; written into the open file at once."""
        key, value = str(key), str(value)
        if self.custom_data.get(key) == value:
            return
        self.custom_data[key] = value
        if self._file is not None:
            self._file.writer.add_metadata(CUSTOM_RECORD, dict(self.custom_data))
            self._file.stream.flush()

    @property
    def message_count(self) -> int:
        return sum(f.count for f in self.files)

    @property
    def pending(self) -> int:
        return self._file.pending if self._file else 0

    def metadata(self) -> dict:
        return build_metadata(self.topics.values(), self.files, self.custom_data, self.ros_distro)

    def close(self) -> None:
        """Finish the last file (summary, footer) and write ``metadata.yaml``."""
        if self.closed:
            return
        self._finish_file()
        write_metadata_file(self.path, self.metadata())
        self.closed = True
        # a resumed writer: its repair child rebuilds metadata.yaml over every file,
        # with the gap, now that this file is whole (repair.merge_when_whole)

    def repair_earlier(self) -> list[str]:
        """Rewrite the earlier cut-short files in a child process (nice 10), which then
        rebuilds the metadata when this writer is closed; their names. The child is in
        a session of its own, so the SIGINT that stops the recorder's process group
        does not cut it short."""
        if not self.resumed_after:
            return []
        names = [
            m.name
            for m in sorted(self.path.glob("*.mcap"), key=lambda m: _mcap_index(m.name))
            if _mcap_index(m.name) < self.first_index and not mcap_is_complete(m)
        ]
        if names:
            import subprocess

            cmd = [sys.executable, "-m", "morvarid_bag.repair", str(self.path)]
            for n in names:
                cmd += ["--only", n]
            cmd += ["--merge-when-whole", str(os.getpid())]
            # not part of the run (it may finish the metadata after the recorder exits)
            env = {k: v for k, v in os.environ.items() if not k.startswith("MORVARID_RUN")}
            self._repairer = subprocess.Popen(
                cmd,
                stdin=subprocess.DEVNULL,
                stdout=subprocess.DEVNULL,
                env=env,
                start_new_session=True,
                preexec_fn=lambda: os.nice(10),
            )
        return names

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def topic_order(path) -> list[tuple[str, str, list]]:
    """The channels of an ``.mcap`` this module wrote, in id order (its last
    ``morvarid.topics`` record), read from the top-level records only: chunks are
    skipped unread, and a file cut short gives what it had up to the cut."""
    import io

    from mcap.data_stream import ReadDataStream
    from mcap.records import Metadata

    last = None
    try:
        with open(path, "rb") as f:
            if f.read(8) != b"\x89MCAP0\r\n":
                return []
            while True:
                head = f.read(9)
                if len(head) < 9:
                    break
                op, length = head[0], int.from_bytes(head[1:], "little")
                if op != 0x0C:  # not a metadata record
                    f.seek(length, os.SEEK_CUR)
                    continue
                body = f.read(length)
                if len(body) < length:
                    break
                md = Metadata.read(ReadDataStream(io.BytesIO(body)))
                if md.name == TOPICS_RECORD:
                    last = md.metadata.get("order")
    except OSError:
        return []
    try:
        return [(str(n), str(t), list(q or [])) for n, t, q in json.loads(last or "[]")]
    except (ValueError, TypeError):
        return []


def _mcap_index(name: str) -> int:
    m = re.search(r"_(\d+)\.mcap$", name)
    return int(m.group(1)) if m else 0


# ---------------------------------------------------------------------------------------
# Reader
# ---------------------------------------------------------------------------------------
def bag_dir(path) -> Path:
    """A bag directory from a directory or one of its ``.mcap`` files."""
    p = Path(path)
    if p.is_file() and p.suffix == ".mcap":
        p = p.parent
    if not p.is_dir():
        raise BagError(f"{path}: not a bag directory")
    return p


class BagReader:
    """A recorded bag: topics, labels and raw messages, read with rosbags.

    ``messages(topics)`` yields ``(topic, log_ns, raw_cdr)`` in log-time order for the
    given topic names only (the MCAP message index lets rosbags skip the others);
    ``decode(topic, raw)`` turns the bytes into a message object with the typestore.
    """

    def __init__(self, path):
        from rosbags.rosbag2 import Reader
        from rosbags.rosbag2.errors import ReaderError

        self.path = bag_dir(path)
        self.info = read_metadata(self.path)
        try:
            self._reader = Reader(self.path)
            self._reader.open()
        except (ReaderError, FileNotFoundError) as exc:
            raise BagError(
                f"{self.path}: cannot open ({exc}); if the recorder was killed, run "
                f"`morvarid bag repair {self.path}`"
            ) from exc
        self.types: dict[str, str] = {c.topic: c.msgtype for c in self._reader.connections}
        self.counts: dict[str, int] = {}
        for c in self._reader.connections:
            self.counts[c.topic] = self.counts.get(c.topic, 0) + c.msgcount
        self.custom_data: dict = dict(self.info.get("custom_data") or {})
        for c in self._reader.connections:
            if c.msgdef.data and c.msgtype not in typestore().types:
                self._register(c)

    @staticmethod
    def _register(conn) -> None:
        from rosbags.typesys import get_types_from_msg

        try:
            typestore().register(get_types_from_msg(conn.msgdef.data, conn.msgtype))
        except Exception:
            ensure_type(conn.msgtype)

    @property
    def start_ns(self) -> int:
        return int(self.info["starting_time"]["nanoseconds_since_epoch"])

    @property
    def duration_ns(self) -> int:
        return int(self.info["duration"]["nanoseconds"])

    @property
    def simulated(self) -> bool:
        return is_simulated(self.custom_data, self.types)

    def find(self, rel: str) -> str | None:
        """The recorded topic for relative name ``rel`` (``/rel`` first, else a suffix)."""
        if "/" + rel in self.types:
            return "/" + rel
        hits = sorted(t for t in self.types if topic_matches(t, rel))
        return hits[0] if hits else None

    def messages(self, topics: Iterable[str] | None = None) -> Iterator[tuple[str, int, bytes]]:
        wanted = None if topics is None else set(topics)
        conns = [c for c in self._reader.connections if wanted is None or c.topic in wanted]
        if wanted is not None and not conns:
            return
        for conn, t, raw in self._reader.messages(connections=conns):
            yield conn.topic, t, raw

    def decode(self, topic: str, raw: bytes):
        return typestore().deserialize_cdr(raw, self.types[topic])

    def offered_qos(self, topic: str) -> list[dict]:
        for t in self.info.get("topics_with_message_count", []):
            md = t["topic_metadata"]
            if md["name"] == topic:
                q = md.get("offered_qos_profiles") or []
                if isinstance(q, str):  # version <= 8: a YAML string with int enums
                    q = _v8_qos(q)
                return list(q)
        return []

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
            self._reader = None

    def __enter__(self) -> BagReader:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


_V8_NAMES = {
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all", 3: "unknown"},
    "reliability": {0: "system_default", 1: "reliable", 2: "best_effort", 3: "unknown"},
    "durability": {0: "system_default", 1: "transient_local", 2: "volatile", 3: "unknown"},
    "liveliness": {0: "system_default", 1: "automatic", 3: "manual_by_topic", 4: "unknown"},
}


def _v8_qos(text: str) -> list[dict]:
    out = []
    for item in yaml.safe_load(text) or []:
        item = dict(item)
        for key, names in _V8_NAMES.items():
            if isinstance(item.get(key), int):
                item[key] = names.get(item[key], "unknown")
        out.append(item)
    return out


def is_simulated(custom_data: dict, topics: Iterable[str] = ()) -> bool:
    """A run is simulated when its labels say so or it carries sim/ground_truth."""
    if str(custom_data.get(SOURCE_KEY, "")).lower() == "simulated":
        return True
    return any(topic_matches(t, contract.SIM_GROUND_TRUTH) for t in topics)


# ---------------------------------------------------------------------------------------
# `morvarid bag info BAG`
# ---------------------------------------------------------------------------------------
def _fmt_time(ns: int) -> str:
    sec, nsec = divmod(int(ns), 1_000_000_000)
    t = _dt.datetime.fromtimestamp(sec, tz=_dt.UTC)
    return f"{t:%b %d %Y %H:%M:%S}.{nsec:09d} ({sec}.{nsec:09d})"


def _human_size(n: float) -> str:
    for unit in ("B", "KiB", "MiB", "GiB"):
        if n < 1024 or unit == "GiB":
            return f"{n:.1f} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024.0
    return f"{n:.1f} GiB"


def bag_health(path) -> list[str]:
    """Problems that need ``morvarid bag repair`` (empty list: the bag is whole)."""
    p = bag_dir(path)
    problems = []
    mcaps = sorted(p.glob("*.mcap"))
    if not (p / METADATA_FILE).exists():
        problems.append(f"no {METADATA_FILE}")
        listed = set()
    else:
        try:
            info = read_metadata(p)
            listed = set(info.get("relative_file_paths") or [])
        except BagError as exc:
            problems.append(str(exc))
            listed = set()
        for name in sorted(listed):
            if not (p / name).exists():
                problems.append(f"{name} listed in {METADATA_FILE} is missing")
    for m in mcaps:
        if listed and m.name not in listed:
            problems.append(f"{m.name} is not listed in {METADATA_FILE}")
        if not mcap_is_complete(m):
            problems.append(f"{m.name} has no MCAP summary/footer (recording cut short)")
    return problems


def mcap_is_complete(path) -> bool:
    """True when the file ends with a valid footer and magic (a finished MCAP)."""
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            if size < 8 + 37:
                return False
            f.seek(size - 37)
            tail = f.read(37)
    except OSError:
        return False
    return tail[-8:] == b"\x89MCAP0\r\n" and tail[0] == 0x02


def gap_lines(custom: dict) -> list[str]:
    """``morvarid bag info`` lines for the gaps in ``custom_data`` (recorder restarts)."""
    try:
        gaps = json.loads(custom.get(GAPS_KEY) or "[]")
    except ValueError:
        return [f"Gaps:              unreadable {GAPS_KEY}: {custom.get(GAPS_KEY)!r}"]
    out = []
    for i, g in enumerate(gaps):
        prefix = "Gaps:              " if i == 0 else "                   "
        out.append(
            f"{prefix}{float(g['seconds']):.3f} s from {_fmt_time(int(g['from_ns']))} to "
            f"{_fmt_time(int(g['to_ns']))} before {g['file']} ({g['why']})"
        )
        for topic, tg in sorted((g.get("topics") or {}).items()):
            out.append(
                f"                     {topic}: {float(tg['seconds']):.3f} s from "
                f"{_fmt_time(int(tg['from_ns']))} to {_fmt_time(int(tg['to_ns']))}"
            )
    return out


def info_main(argv=None) -> int:
    """``morvarid bag info BAG``: what ``ros2 bag info`` prints, plus the labels."""
    ap = argparse.ArgumentParser(prog="morvarid bag info", description=info_main.__doc__)
    ap.add_argument("bag", help="bag directory (or one of its .mcap files)")
    ap.add_argument("--json", action="store_true", help="print metadata.yaml's content as JSON")
    args = ap.parse_args(argv)
    try:
        p = bag_dir(args.bag)
        problems = bag_health(p)
        if problems:
            print(f"{p}: this bag needs repair:", file=sys.stderr)
            for prob in problems:
                print(f"  - {prob}", file=sys.stderr)
            print(f"run: morvarid bag repair {p}", file=sys.stderr)
            return 1
        info = read_metadata(p)
    except BagError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    if args.json:
        print(json.dumps(info, indent=2))
        return 0
    files = info.get("relative_file_paths") or []
    size = sum((p / f).stat().st_size for f in files if (p / f).exists())
    start = int(info["starting_time"]["nanoseconds_since_epoch"])
    dur = int(info["duration"]["nanoseconds"])
    # an empty bag has no start: rosbag2 writes INT64_MAX (year 2262) or 0 there
    has_time = int(info.get("message_count") or 0) > 0 and 0 < start < 2**63 - 1
    topics = info.get("topics_with_message_count") or []
    custom = info.get("custom_data") or {}
    simulated = is_simulated(custom, [t["topic_metadata"]["name"] for t in topics])
    source = "simulated" if simulated else custom.get(SOURCE_KEY, "unlabelled")
    lines = [
        f"Files:             {files[0] if files else ''}",
        *[f"                   {f}" for f in files[1:]],
        f"Bag size:          {_human_size(size)}",
        f"Storage id:        {info.get('storage_identifier')}",
        f"ROS Distro:        {info.get('ros_distro')}",
        f"Duration:          {dur / 1e9:.9f}s",
        f"Start:             {_fmt_time(start) if has_time else 'none (no messages)'}",
        f"End:               {_fmt_time(start + dur) if has_time else 'none (no messages)'}",
        f"Messages:          {info.get('message_count')}",
        f"Source:            {source}",
        *gap_lines(custom),
    ]
    for i, t in enumerate(topics):
        md = t["topic_metadata"]
        prefix = "Topic information: " if i == 0 else "                   "
        lines.append(
            f"{prefix}Topic: {md['name']} | Type: {md['type']} | Count: {t['message_count']}"
            f" | Serialization Format: {md['serialization_format']}"
        )
    for k, v in sorted(custom.items()):
        lines.append(f"Custom data:       {k}: {v}")
    print("\n".join(lines))
    return 0
