"""Turning a bag's raw messages into message objects, known types or not.

A connection whose type and md5 match a bundled type decodes with that class
(``hrc_bridge.msg.get_message_class``); any other (a type we do not ship, or an older version of
one we do) decodes with a class built from the bag's own ``message_definition``
(``hrc_bridge.msg.register_definition``, like ``genpy.dynamic``), so every bag real ROS 1 wrote can
be echoed, filtered and exported.
"""

from __future__ import annotations

import base64
import math
from typing import Any

from .reader import Connection
from .records import BagError


class Decoder:
    """Caches one message class per (type, md5) seen in a bag."""

    def __init__(self) -> None:
        self._classes: dict[tuple[str, str], type] = {}

    def message_class(self, conn: Connection) -> type:
        key = (conn.type, conn.md5sum)
        cls = self._classes.get(key)
        if cls is None:
            cls = self._classes[key] = _class_for(conn)
        return cls

    def decode(self, conn: Connection, data: bytes) -> Any:
        from hrc_bridge import msg as hmsg

        cls = self.message_class(conn)
        try:
            return hmsg.deserialize(cls, data)
        except Exception as exc:  # DeserializationError and anything a damaged payload triggers
            raise BagError(f"message on {conn.topic} does not decode as {conn.type}: {exc}") from None


def _class_for(conn: Connection) -> type:
    from hrc_bridge import msg as hmsg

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
        ) from None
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
