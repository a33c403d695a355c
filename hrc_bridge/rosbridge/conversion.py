"""ROS messages to and from rosbridge's JSON values, as ``rosbridge_library``'s ``message_conversion``.

To JSON (:func:`extract_values`): a message is a dict by field; ``uint8[]``/``char[]`` (also fixed
size) are base64 strings; ``time``/``duration`` are ``{"secs", "nsecs"}``; NaN and infinities are
``None`` (JSON has neither). :func:`extract_cbor_values` is the ``cbor`` compression's form: bytes
stay bytes and numeric arrays are RFC 8746 typed arrays (CBOR tags 69-86, little endian).

From JSON (:func:`populate_instance`): fields missing from the dict keep the class's defaults; a
``std_msgs/Header`` given as a dict gets the current time first (its fields then override); ``time``
may be ``"now"``; ``uint8[]`` takes a base64 string or a list of ints. Unknown fields and values of
the wrong JSON type raise :class:`ConversionError` with rosbridge's wording, naming the field.
"""

from __future__ import annotations

import base64
import binascii
import math
import struct
import time
from collections.abc import Callable
from typing import Any

import cbor2

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import Duration, Message, Time, TVal

_INTS = frozenset(("byte", "char", "int8", "uint8", "int16", "uint16", "int32", "uint32", "int64", "uint64"))
_FLOATS = frozenset(("float32", "float64"))
_PRIMITIVES = _INTS | _FLOATS | {"bool", "string"}
_TIMES = frozenset(("time", "duration"))
_BINARY = frozenset(("uint8", "char"))
_HEADERS = frozenset(("std_msgs/Header", "Header", "roslib/Header"))
_INT_RANGES = {
    "byte": (-128, 127), "int8": (-128, 127), "char": (0, 255), "uint8": (0, 255),
    "int16": (-(1 << 15), (1 << 15) - 1), "uint16": (0, (1 << 16) - 1),
    "int32": (-(1 << 31), (1 << 31) - 1), "uint32": (0, (1 << 32) - 1),
    "int64": (-(1 << 63), (1 << 63) - 1), "uint64": (0, (1 << 64) - 1),
}
#: the cbor compression's typed arrays: element type -> (CBOR tag, struct format char)
TAGGED_ARRAYS = {
    "uint16": (69, "H"), "uint32": (70, "I"), "uint64": (71, "Q"), "byte": (72, "b"), "int8": (72, "b"),
    "int16": (77, "h"), "int32": (78, "i"), "int64": (79, "q"), "float32": (85, "f"), "float64": (86, "d"),
}


class ConversionError(HrcBridgeError, ValueError):
    """A JSON value does not fit the message type (an unknown field, or a value of the wrong type)."""


def _json_type(value: Any) -> str:
    """The Python type name rosbridge's messages print (``<type 'str'>`` style kept short)."""
    return type(value).__name__


def split_array(type_: str) -> tuple[str, int | None]:
    """``("float64", 3)`` for ``float64[3]``, ``(base, 0)`` for ``base[]``, ``(type, None)`` otherwise."""
    if not type_.endswith("]"):
        return type_, None
    base, _, size = type_[:-1].partition("[")
    return base, int(size) if size else 0


# --- to JSON ------------------------------------------------------------------------------------
def _float(value: float) -> float | None:
    return None if math.isnan(value) or math.isinf(value) else value


def _from_field(value: Any, type_: str) -> Any:
    base, array = split_array(type_)
    if array is not None:
        if base in _BINARY:
            return base64.b64encode(bytes(value)).decode("ascii")
        if hasattr(value, "tolist"):
            value = value.tolist()
        if base in _FLOATS:
            return [_float(v) for v in value]
        if base in _PRIMITIVES:
            return list(value)
        if base in _TIMES:
            return [{"secs": v.secs, "nsecs": v.nsecs} for v in value]
        return [extract_values(v) for v in value]
    if base in _FLOATS:
        return _float(value)
    if base in _PRIMITIVES:
        return value
    if base in _TIMES:
        return {"secs": value.secs, "nsecs": value.nsecs}
    return extract_values(value)


def extract_values(msg: Message) -> dict[str, Any]:
    """A message as rosbridge's JSON values (see the module docstring)."""
    return {name: _from_field(getattr(msg, name), type_)
            for name, type_ in zip(msg.__slots__, msg._slot_types, strict=True)}


def _cbor_field(value: Any, type_: str) -> Any:
    base, array = split_array(type_)
    if array is not None:
        if base in _BINARY:
            return bytes(value)
        if hasattr(value, "tolist"):
            value = value.tolist()
        if base in TAGGED_ARRAYS:
            tag, code = TAGGED_ARRAYS[base]
            return cbor2.CBORTag(tag, struct.pack(f"<{len(value)}{code}", *value))
        if base == "bool":
            return [bool(v) for v in value]
        if base == "string":
            return [str(v) for v in value]
        if base in _TIMES:
            return [{"secs": int(v.secs), "nsecs": int(v.nsecs)} for v in value]
        return [extract_cbor_values(v) for v in value]
    if base in _INTS:
        return int(value)
    if base in _FLOATS:
        return float(value)
    if base == "bool":
        return bool(value)
    if base == "string":
        return str(value)
    if base in _TIMES:
        return {"secs": int(value.secs), "nsecs": int(value.nsecs)}
    return extract_cbor_values(value)


def extract_cbor_values(msg: Message) -> dict[str, Any]:
    """A message as the ``cbor`` compression's values (``rosbridge_library``'s ``cbor_conversion``)."""
    return {name: _cbor_field(getattr(msg, name), type_)
            for name, type_ in zip(msg.__slots__, msg._slot_types, strict=True)}


# --- from JSON ----------------------------------------------------------------------------------
def _mismatch(root: str, stack: list[str], expected: str, value: Any) -> ConversionError:
    if not stack:
        return ConversionError(f"Expected a JSON object for type {root} but received a {_json_type(value)}")
    return ConversionError(f"{root} message requires a {expected} for field {'.'.join(stack)}, "
                           f"but got a {_json_type(value)}")


def _to_primitive(value: Any, type_: str, root: str, stack: list[str]) -> Any:
    if type_ == "string":
        if isinstance(value, str):
            return value
    elif type_ == "bool":
        if isinstance(value, bool):
            return value
    elif isinstance(value, bool):
        pass
    elif type_ in _INTS:
        if isinstance(value, int):
            low, high = _INT_RANGES[type_]
            if not low <= value <= high:
                raise ConversionError(f"{root} message field {'.'.join(stack)}: {value} is out of the "
                                      f"range of {type_} [{low}, {high}]")
            return value
    elif isinstance(value, (int, float)):
        return float(value)
    elif value is None:  # rosbridge sends NaN/inf as null: take it back as NaN
        return math.nan
    raise _mismatch(root, stack, type_, value)


def _to_binary(value: Any, root: str, stack: list[str]) -> bytes:
    if isinstance(value, str):
        try:
            return base64.b64decode(value, validate=True)
        except (binascii.Error, ValueError) as exc:
            raise ConversionError(f"{root} message field {'.'.join(stack)}: not a base64 string") from exc
    if isinstance(value, (bytes, bytearray)):
        return bytes(value)
    if isinstance(value, list):
        try:
            return bytes(value)
        except (TypeError, ValueError) as exc:
            raise ConversionError(f"{root} message field {'.'.join(stack)}: a uint8[] takes a base64 "
                                  f"string or a list of ints 0-255") from exc
    raise _mismatch(root, stack, "uint8[]", value)


def _to_time(value: Any, type_: str, root: str, stack: list[str], now: Callable[[], Time]) -> TVal:
    if type_ == "time" and value == "now":
        return now()
    if not isinstance(value, dict):
        raise _mismatch(root, stack, type_, value)
    inst: TVal = Time() if type_ == "time" else Duration()
    for field in ("secs", "nsecs"):
        if field in value:
            part = value[field]
            if isinstance(part, bool) or not isinstance(part, int):
                raise _mismatch(root, [*stack, field], "int32", part)
            setattr(inst, field, part)
    extra = set(value) - {"secs", "nsecs"}
    if extra:
        field = ".".join([*stack, sorted(extra)[0]])
        raise ConversionError(f"Message type {type_} does not have a field {field}")
    return inst


def _to_field(value: Any, type_: str, cls: type[Message] | None, root: str, stack: list[str],
              now: Callable[[], Time]) -> Any:
    base, array = split_array(type_)
    if array is not None:
        data: bytes | list[Any]
        if base in _BINARY:
            data = _to_binary(value, root, stack)
        else:
            if not isinstance(value, list):
                raise _mismatch(root, stack, type_, value)
            data = [_to_field(v, base, cls, root, stack, now) for v in value]
        if array and len(data) != array:
            raise ConversionError(f"{root} message field {'.'.join(stack)} needs {array} elements, "
                                  f"got {len(data)}")
        return data
    if base in _PRIMITIVES:
        return _to_primitive(value, base, root, stack)
    if base in _TIMES:
        return _to_time(value, base, root, stack, now)
    assert cls is not None
    return _to_message(value, cls(), root, stack, now)


def _to_message(value: Any, inst: Message, root: str, stack: list[str], now: Callable[[], Time]) -> Message:
    if not isinstance(value, dict):
        raise _mismatch(root, stack, inst._type, value)
    if inst._type in _HEADERS:
        stamp = now()
        inst.stamp = Time(stamp.secs, stamp.nsecs)
    types = dict(zip(inst.__slots__, inst._slot_types, strict=True))
    classes = type(inst)._field_classes
    for name, field_value in value.items():
        field_stack = [*stack, name]
        if name not in types:
            raise ConversionError(f"Message type {root} does not have a field {'.'.join(field_stack)}")
        setattr(inst, name, _to_field(field_value, types[name], classes.get(name), root, field_stack, now))
    return inst


def _wall_now() -> Time:
    return Time.from_sec(time.time())


def populate_instance(values: Any, inst: Message, now: Callable[[], Time] = _wall_now) -> Message:
    """Fill ``inst`` (a fresh message) from rosbridge JSON ``values``; returns ``inst``.

    Args:
        values: the JSON object (a dict); ``None`` counts as ``{}``.
        inst: the message to fill; fields absent from ``values`` keep their values.
        now: the clock for ``"now"`` and header stamps (the node's, so sim time is honoured).

    Raises:
        ConversionError: an unknown field, a value of the wrong type, a bad base64 string.
    """
    return _to_message({} if values is None else values, inst, inst._type, [], now)


def populate_args(args: Any, inst: Message, now: Callable[[], Time] = _wall_now) -> Message:
    """A service request from ``call_service``'s ``args``: a dict by field, or a list in field order."""
    if isinstance(args, list):
        if len(args) > len(inst.__slots__):
            raise ConversionError(f"{inst._type} takes {len(inst.__slots__)} arguments, got {len(args)}")
        args = dict(zip(inst.__slots__, args, strict=False))
    return populate_instance(args, inst, now)
