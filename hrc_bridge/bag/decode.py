"""Turning a bag's raw messages into message objects, known types or not.

A connection whose type and md5 match a bundled type decodes with that class
(``hrc_bridge.msg.get_message_class``); any other (a type we do not ship, or an older version of
one we do) decodes with a class built from the bag's own ``message_definition``
(``hrc_bridge.msg.register_definition``, like ``genpy.dynamic``), so every bag real ROS 1 wrote can
be echoed, filtered and exported.

Zero-copy payloads: for the messages the reader hands out as views (:data:`~.reader.VIEW_BYTES`
and more: images, point clouds), each top-level ``uint8[]``/``char[]`` field of that size becomes a
read-only ``memoryview`` of the bag data instead of a copy (as rosbags hands out numpy views):
the rest of the message is decoded by its class from the bytes around those fields. ``bytes(x)``
or ``numpy.frombuffer(x, numpy.uint8)`` give the usual types. ``Decoder(views=False)`` (what the
rosbag-style :class:`~hrc_bridge.bag.Bag` uses) decodes as genpy does, every ``uint8[]`` as bytes.
"""

from __future__ import annotations

import base64
import functools
import math
import struct
from typing import Any

from hrc_bridge import msg as hmsg
from hrc_bridge.msg.spec import PRIMITIVE_CODES

from .reader import VIEW_BYTES, Connection
from .records import BagError

_U32 = struct.Struct("<I")
_BYTE_TYPES = ("uint8", "char")
_MAX_EMPTY_ELEMENTS = 1 << 20  # elements of an empty message type accepted in one array


@functools.cache
def _sizes() -> dict[str, int]:
    """Serialized size of each fixed-size builtin type."""
    return {name: struct.calcsize("<" + code) for name, code in PRIMITIVE_CODES.items()} | {
        "time": 8,
        "duration": 8,
    }


class Decoder:
    """Caches one message class per (type, md5) seen in a bag; ``views``: see the module docstring."""

    def __init__(self, views: bool = True) -> None:
        self._classes: dict[tuple[str, str], type] = {}
        self.views = views
        self._has_bytes: dict[type, bool] = {}  # class -> has a top-level variable uint8[]/char[]

    def message_class(self, conn: Connection) -> type:
        key = (conn.type, conn.md5sum)
        cls = self._classes.get(key)
        if cls is None:
            cls = self._classes[key] = _class_for(conn)
        return cls

    def decode(self, conn: Connection, data: bytes | memoryview) -> Any:
        cls = self.message_class(conn)
        if self.views and data.__class__ is memoryview and len(data) >= VIEW_BYTES:
            has = self._has_bytes.get(cls)
            if has is None:
                spec = getattr(cls, "_spec", None)
                has = self._has_bytes[cls] = spec is not None and any(
                    f.array and f.length is None and f.base in _BYTE_TYPES for f in spec.fields
                )
            if has:
                try:
                    msg = _decode_with_views(cls, data)
                except Exception:  # damaged: the plain decode below names the problem
                    msg = None
                if msg is not None:
                    return msg
        try:
            return hmsg.deserialize(cls, data)
        except Exception as exc:  # DeserializationError and anything a damaged payload triggers
            raise BagError(f"message on {conn.topic} does not decode as {conn.type}: {exc}") from exc


def _decode_with_views(cls: Any, data: memoryview) -> Any:
    """``cls`` from ``data`` with its big top-level byte arrays as views (None: it has none)."""
    pieces: list[Any] = []
    views: list[tuple[str, memoryview]] = []
    pos = last = 0
    for f in cls._spec.fields:
        if f.array and f.length is None and f.base in _BYTE_TYPES:
            (n,) = _U32.unpack_from(data, pos)
            end = pos + 4 + n
            if n >= VIEW_BYTES // 2 and end <= len(data):
                pieces += (data[last:pos], b"\0\0\0\0")  # the field, emptied
                views.append((f.name, data[pos + 4 : end]))
                pos = last = end
                continue
        pos = _skip(cls, (f,), data, pos)
    if not views:
        return None
    pieces.append(data[last:])
    msg = hmsg.deserialize(cls, b"".join(pieces))
    for name, view in views:
        setattr(msg, name, view)
    return msg


def _skip(cls: Any, fields: Any, data: memoryview, pos: int) -> int:
    """Where ``fields`` of ``cls`` serialized at ``pos`` end (ValueError/struct.error if they overrun)."""
    sizes = _sizes()
    for f in fields:
        count = 1
        if f.array:
            if f.length is None:
                (count,) = _U32.unpack_from(data, pos)
                pos += 4
            else:
                count = f.length
        size = sizes.get(f.base)
        if size is not None:
            pos += count * size
        elif f.base == "string":
            if count * 4 > len(data) - pos:
                raise ValueError("strings overrun the message")
            for _ in range(count):
                (n,) = _U32.unpack_from(data, pos)
                pos += 4 + n
        else:
            sub = cls._field_classes[f.name]
            least = sub._min_size
            if count * least > len(data) - pos or (least == 0 and count > _MAX_EMPTY_ELEMENTS):
                raise ValueError("array overruns the message")
            for _ in range(count):
                pos = _skip(sub, sub._spec.fields, data, pos)
        if pos > len(data):
            raise ValueError("field overruns the message")
    return pos


def _class_for(conn: Connection) -> type:
    try:
        cls = hmsg.get_message_class(conn.type)
        if cls._md5sum == conn.md5sum:
            return cls
    except Exception:  # UnknownTypeError, or a name the registry cannot even parse (damaged bag)
        pass
    if not conn.definition.strip() or conn.definition.strip() == "*":
        raise BagError(
            f"cannot decode {conn.type} on {conn.topic}: unknown type and the bag has no definition"
        )
    try:
        cls = hmsg.register_definition(conn.type, conn.definition)
    except Exception as exc:
        raise BagError(
            f"cannot decode {conn.type} on {conn.topic}: its definition does not parse: {exc}"
        ) from exc
    if cls._md5sum != conn.md5sum:
        raise BagError(
            f"cannot decode {conn.type} on {conn.topic}: its definition hashes to {cls._md5sum}, "
            f"the bag says {conn.md5sum}"
        )
    return cls


def to_plain(value: Any) -> Any:
    """A message as JSON-ready data: dicts by field, times as {secs, nsecs}, uint8[] as base64."""
    slots = getattr(type(value), "__slots__", None)
    if hasattr(value, "_type") and slots is not None and not isinstance(value, (str, bytes)):
        return {name: to_plain(getattr(value, name)) for name in slots}
    if hasattr(value, "secs") and hasattr(value, "nsecs"):
        return {"secs": value.secs, "nsecs": value.nsecs}
    if isinstance(value, (bytes, bytearray, memoryview)):
        return base64.b64encode(bytes(value)).decode()
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    if hasattr(value, "tolist"):
        return value.tolist()
    return value


def flatten(value: Any, prefix: str = "field") -> list[tuple[str, Any]]:
    """(column, value) pairs of a message as ``rostopic echo -p`` lays them out."""
    slots = getattr(type(value), "__slots__", None)
    if hasattr(value, "_type") and slots is not None:
        out: list[tuple[str, Any]] = []
        for name in slots:
            out += flatten(getattr(value, name), f"{prefix}.{name}")
        return out
    if hasattr(value, "secs") and hasattr(value, "nsecs"):
        return [(prefix, value.secs * 1_000_000_000 + value.nsecs)]
    if isinstance(value, (bytes, bytearray, list, tuple)):
        out = []
        for i, item in enumerate(value):
            out += flatten(item, f"{prefix}{i}")
        return out
    if hasattr(value, "tolist"):
        return flatten(value.tolist(), prefix)
    return [(prefix, value)]
