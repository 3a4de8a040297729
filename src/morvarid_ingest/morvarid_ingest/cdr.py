"""Messages -> CDR bytes for the bag writer, without rclpy.

``string_cdr(text)``: std_msgs/String in CDR (XCDR1, little endian) written directly:
the 4-byte encapsulation header ``00 01 00 00``, the uint32 length including the NUL,
the bytes and the NUL (the raw sentence topics are most of an ingested bag; building a
typestore object per line would cost more than the parsing).

Design notes: ``docs/design/ingest.md``, section ``morvarid_ingest.cdr``.
"""

from __future__ import annotations

import struct

import numpy as np

HEADER = b"\x00\x01\x00\x00"  # CDR encapsulation: XCDR1, little endian
_PRIMITIVE_ARRAYS = {
    "double": np.float64,
    "float": np.float32,
    "int8": np.int8,
    "uint8": np.uint8,
    "octet": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
}


def string_cdr(text: str) -> bytes:
    """std_msgs/msg/String ``data=text`` as CDR bytes (latin-1 text kept byte for byte)."""
    b = text.encode("utf-8", errors="replace")
    return HEADER + struct.pack("<I", len(b) + 1) + b + b"\x00"


def string_from_cdr(raw: bytes) -> str:
    """The ``data`` of a std_msgs/String in little-endian CDR (the inverse of the above)."""
    n = struct.unpack_from("<I", raw, 4)[0]
    return raw[8 : 8 + n - 1].decode("utf-8", errors="replace")


_PLANS: dict = {}  # ROS message class -> (msgtype, [(field, kind, dtype)])


def _plan(cls):
    plan = _PLANS.get(cls)
    if plan is None:
        mod = cls.__module__.split(".")  # sensor_msgs.msg._nav_sat_fix
        fields = []
        for name, typ in cls.get_fields_and_field_types().items():
            seq = "[" in typ or "sequence" in typ
            base = typ.split("<")[-1].split("[")[0].rstrip(">")
            if "/" in typ and not seq:
                fields.append((name, "msg", None))
            elif seq and base in _PRIMITIVE_ARRAYS:
                fields.append((name, "array", _PRIMITIVE_ARRAYS[base]))
            elif seq:
                fields.append((name, "list", None))
            else:
                fields.append((name, "value", None))
        plan = _PLANS[cls] = (f"{mod[0]}/msg/{cls.__name__}", fields)
    return plan


def _msgtype_of(msg) -> str:
    return _plan(type(msg))[0]


def to_typestore(msg, store):
    """A ROS Python message -> the typestore's dataclass instance of the same type."""
    msgtype, fields = _plan(type(msg))
    values = {}
    for name, kind, dtype in fields:
        v = getattr(msg, name)
        if kind == "value":
            values[name] = v
        elif kind == "msg":
            values[name] = to_typestore(v, store)
        elif kind == "array":
            values[name] = np.asarray(v, dtype=dtype)
        else:
            values[name] = [to_typestore(x, store) if hasattr(x, "get_fields_and_field_types")
                            else x for x in v]  # fmt: skip
    return store.types[msgtype](**values)


def ros_to_cdr_typestore(msg, msgtype: str) -> bytes:
    """``ros_to_cdr`` through rosbags' typestore (the reference the tests hold it to)."""
    from morvarid_bag import bag as bagmod

    store = bagmod.typestore()
    return bytes(store.serialize_cdr(to_typestore(msg, store), msgtype))


# ---- direct CDR: a plan per message class, the values packed by struct --------------
_PRIM = {"double": "d", "float": "f", "int8": "b", "uint8": "B", "octet": "B", "char": "B",
         "boolean": "?", "int16": "h", "uint16": "H", "int32": "i", "uint32": "I",
         "int64": "q", "uint64": "Q"}  # fmt: skip
_CDR_PLANS: dict = {}  # class -> [(field, kind, fmt or None, size, count)]


def _cdr_plan(cls):
    plan = _CDR_PLANS.get(cls)
    if plan is not None:
        return plan
    plan = []
    for name, typ in cls.get_fields_and_field_types().items():
        base, count = typ, None
        if typ.startswith("sequence<"):
            base, count = typ[9:].split(">")[0].split(",")[0], -1
        elif typ.endswith("]"):
            base, n = typ[:-1].split("[")
            count = int(n) if n else -1
        if base in _PRIM:
            fmt = _PRIM[base]
            plan.append((name, "prim", fmt, struct.calcsize(fmt), count))
        elif base == "string" or base.startswith("string<"):
            plan.append((name, "string", None, 4, count))
        else:
            plan.append((name, "msg", None, 0, count))
    _CDR_PLANS[cls] = plan
    return plan


def _pad(buf: bytearray, size: int) -> None:
    k = -len(buf) % size
    if k:
        buf += b"\x00" * k


def _put(buf: bytearray, msg) -> None:
    for name, kind, fmt, size, count in _cdr_plan(type(msg)):
        v = getattr(msg, name)
        if count == -1:  # a sequence: its length first
            _pad(buf, 4)
            buf += struct.pack("<I", len(v))
        if kind == "prim":
            if count is None:
                _pad(buf, size)
                buf += struct.pack("<" + fmt, v)
            elif len(v):
                _pad(buf, size)
                buf += (
                    np.asarray(v, dtype="<" + fmt).tobytes() if fmt != "?" else bytes(map(bool, v))
                )
        elif kind == "string":
            for text in [v] if count is None else v:
                b = text.encode("utf-8")
                _pad(buf, 4)
                buf += struct.pack("<I", len(b) + 1) + b + b"\x00"
        else:
            for sub in [v] if count is None else v:
                _put(buf, sub)


def ros_to_cdr(msg, msgtype: str | None = None) -> bytes:
    """A ROS Python message -> CDR (XCDR1, little endian), packed directly from its
    fields (each aligned to its size from the start after the 4-byte header): what
    rosbags' ``serialize_cdr`` writes, byte for byte (test_ingest_cdr), at a tenth of
    the cost of building its typestore object first (``msgtype`` is not needed)."""
    buf = bytearray()
    _put(buf, msg)
    return HEADER + bytes(buf)
