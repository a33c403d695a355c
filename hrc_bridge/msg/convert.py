"""Messages to and from plain data: genpy's ``fill_message_args`` (rostopic pub / rosservice call
YAML arguments) and a dict form for JSON/YAML export.

``fill_message_args(msg, args, keys)`` follows genpy exactly: ``args`` is the list of YAML values from
the command line; a single dict fills fields by name, a list fills them in order; a string where a
message or time is expected is looked up in ``keys`` (``{'now': ..., 'auto': ...}``); an integer for a
time is nanoseconds. Errors are :class:`~hrc_bridge.msg.errors.MessageError` naming the field.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from hrc_bridge.msg.errors import MessageError
from hrc_bridge.msg.message import Message
from hrc_bridge.msg.rostime import Duration, Time, TVal
from hrc_bridge.msg.spec import BUILTIN_TYPES, split_type


def _slots(msg: Message | TVal) -> tuple[str, ...]:
    # subclasses of Time (rospy.Time) may declare empty __slots__: the fields are always these
    return ("secs", "nsecs") if isinstance(msg, TVal) else tuple(msg.__slots__)


def _fill_value(msg: Message | TVal, name: str, value: Any, keys: Mapping[str, Any], prefix: str) -> None:
    if name not in _slots(msg):
        raise MessageError(f"No field name [{prefix}{name}]")
    current = getattr(msg, name)
    if isinstance(current, (Message, TVal)):
        if isinstance(value, str):
            if value not in keys:
                raise MessageError(f"No key named [{value}] (field {prefix}{name})")
            setattr(msg, name, keys[value])
        elif isinstance(current, TVal) and isinstance(value, int) and not isinstance(value, bool):
            setattr(msg, name, type(current).from_sec(value / 1e9))
        else:
            _fill(current, value, keys, f"{prefix}{name}.")
        return
    if isinstance(current, list):
        if not isinstance(value, (list, tuple)):
            raise MessageError(f"Field [{prefix}{name}] must be a list or tuple instead of: "
                               f"{type(value).__name__}")
        type_ = msg._slot_types[msg.__slots__.index(name)]
        base, _, length = split_type(type_)
        if length is not None and len(value) != length:
            raise MessageError(f"Field [{prefix}{name}] has incorrect number of elements: "
                               f"{len(value)} != {length}")
        if base in BUILTIN_TYPES and base not in ("time", "duration"):
            setattr(msg, name, list(value))
            return
        assert isinstance(msg, Message)  # a TVal has no list fields
        items: list[Any] = []
        item: Message | TVal
        for element in value:
            if base in ("time", "duration"):
                kind = Time if base == "time" else Duration
                if isinstance(element, int) and not isinstance(element, bool):
                    items.append(kind.from_sec(element / 1e9))
                else:
                    item = kind()
                    _fill(item, element, keys, f"{prefix}{name}.")
                    items.append(item)
                continue
            item = type(msg)._field_classes[name]()
            _fill(item, element, keys, f"{prefix}{name}.")
            items.append(item)
        setattr(msg, name, items)
        return
    setattr(msg, name, value)


def _fill(msg: Message | TVal, args: Any, keys: Mapping[str, Any], prefix: str) -> None:
    if not isinstance(msg, (Message, TVal)):
        raise ValueError(f"msg must be a Message instance: {msg!r}")
    if isinstance(args, dict):
        for name, value in args.items():
            _fill_value(msg, name, "" if value is None else value, keys, prefix)
    elif isinstance(args, list):
        slots = _slots(msg)
        if len(args) != len(slots):
            many = "Too many" if len(args) > len(slots) else "Not enough"
            raise MessageError(f"{many} arguments: given {args}, expected {list(slots)}")
        for name, value in zip(slots, args, strict=True):
            _fill_value(msg, name, value, keys, prefix)
    else:
        raise ValueError(f"invalid msg_args type: {args!r}")


def fill_message_args(msg: Message, msg_args: list[Any] | None,
                      keys: Mapping[str, Any] | None = None) -> None:
    """genpy's ``fill_message_args``: populate ``msg`` from command-line YAML values."""
    args = [] if msg_args is None else msg_args
    if len(args) == 1 and isinstance(args[0], dict):
        _fill(msg, args[0], keys or {}, "")
    else:
        _fill(msg, list(args), keys or {}, "")


def to_dict(value: Any) -> Any:
    """A message as plain data: dicts by field, times as ``{'secs', 'nsecs'}``, ``uint8[]`` as int lists.

    The inverse is ``fill_message_args(cls(), [data])``.
    """
    if isinstance(value, Message):
        return {name: to_dict(getattr(value, name)) for name in value.__slots__}
    if isinstance(value, TVal):
        return {"secs": value.secs, "nsecs": value.nsecs}
    if isinstance(value, (bytes, bytearray, memoryview)):
        return list(bytes(value))
    if isinstance(value, (list, tuple)):
        return [to_dict(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    return value
