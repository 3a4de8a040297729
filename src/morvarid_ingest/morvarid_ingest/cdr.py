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


def ros_to_cdr(msg, msgtype: str) -> bytes:
    from morvarid_bag import bag as bagmod

    store = bagmod.typestore()
    return bytes(store.serialize_cdr(to_typestore(msg, store), msgtype))
