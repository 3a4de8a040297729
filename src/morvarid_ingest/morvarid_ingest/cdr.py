"""Messages -> CDR bytes for the bag writer, without rclpy.

``string_cdr(text)``: std_msgs/String in CDR (XCDR1, little endian) written directly:
the 4-byte encapsulation header ``00 01 00 00``, the uint32 length including the NUL,
the bytes and the NUL (the raw sentence topics are most of an ingested bag; building a
typestore object per line would cost more than the parsing).

``ros_to_cdr(msg, msgtype)``: a ROS Python message (what ``morvarid_drivers.ros_convert``
builds, the messages the live drivers publish) -> rosbags' typestore object, field by
field from the message's own ``get_fields_and_field_types()``, -> CDR with rosbags.
rclpy's ``serialize_message`` would need rclpy; this keeps the package rclpy-free.
"""

from __future__ import annotations

import struct

import numpy as np

_HEADER = b"\x00\x01\x00\x00"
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
    return _HEADER + struct.pack("<I", len(b) + 1) + b + b"\x00"


def string_from_cdr(raw: bytes) -> str:
    """The ``data`` of a std_msgs/String in little-endian CDR (the inverse of the above)."""
    n = struct.unpack_from("<I", raw, 4)[0]
    return raw[8 : 8 + n - 1].decode("utf-8", errors="replace")


def _msgtype_of(msg) -> str:
    mod = type(msg).__module__.split(".")  # sensor_msgs.msg._nav_sat_fix
    return f"{mod[0]}/msg/{type(msg).__name__}"


def to_typestore(msg, store):
    """A ROS Python message -> the typestore's dataclass instance of the same type."""
    cls = store.types[_msgtype_of(msg)]
    values = {}
    for name, typ in msg.get_fields_and_field_types().items():
        v = getattr(msg, name)
        if "/" in typ and "sequence" not in typ and "[" not in typ:
            values[name] = to_typestore(v, store)
            continue
        base = typ.split("<")[-1].split("[")[0].rstrip(">")
        if ("[" in typ or "sequence" in typ) and base in _PRIMITIVE_ARRAYS:
            values[name] = np.asarray(v, dtype=_PRIMITIVE_ARRAYS[base])
        elif "[" in typ or "sequence" in typ:
            values[name] = [to_typestore(x, store) if hasattr(x, "get_fields_and_field_types")
                            else x for x in v]  # fmt: skip
        else:
            values[name] = v
    return cls(**values)


def ros_to_cdr(msg, msgtype: str) -> bytes:
    from morvarid_bringup import bag as bagmod

    store = bagmod.typestore()
    return bytes(store.serialize_cdr(to_typestore(msg, store), msgtype))
