"""Message text for the tools: YAML arguments into messages, messages into rostopic's YAML and CSV.

``rostopic pub`` and ``rosservice call`` take field values as YAML (:func:`yaml_args`, :func:`fill`);
``rostopic echo`` prints genpy's ``strify_message`` text (:func:`strify`, with ``--nostr``/``--noarr``
field filters) or ``-p`` CSV (:func:`plot_header`, :func:`plot_row`). :class:`Decoder` turns the bytes
of a connection into a message, with the publisher's own definition for a type we do not bundle.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import yaml

from hrc_bridge import msg as _msg
from hrc_bridge.msgs.std_msgs.msg import Header
from hrc_bridge.tools.base import ToolError, one_line

#: rostopic's field filter: the names of the fields of a message to print
FieldFilter = Callable[[Any], Iterator[str]] | None


def yaml_args(values: Sequence[str]) -> list[Any]:
    """Command-line arguments as YAML values (rostopic pub / rosservice call)."""
    out = []
    for value in values:
        try:
            out.append(yaml.safe_load(value) if value != "" else "")
        except yaml.YAMLError as exc:
            raise ToolError(f"Argument error: {one_line(exc)}") from exc
    return out


def fill(msg: Any, args: list[Any], now: Any) -> None:
    """Set ``msg``'s fields from YAML values (rostopic's ``now``/``auto`` stamps are ``now``).

    Raises:
        ToolError: the values do not fit the message's fields (the error names them).
    """
    keys = {"now": now, "auto": Header(stamp=now)}
    try:
        _msg.fill_message_args(msg, args, keys)
    except (_msg.MessageError, ValueError, TypeError, AttributeError) as exc:
        raise ToolError(f"{one_line(exc)} (fields of {msg._type}: {' '.join(msg.__slots__)})") from exc
    problem = _msg.message.find_type_error(msg)
    if problem:
        raise ToolError(f"{problem} (in {msg._type})")


def make_field_filter(nostr: bool, noarr: bool) -> Callable[[Any], Iterator[str]] | None:
    if not (nostr or noarr):
        return None

    def fields(val: Any) -> Iterator[str]:
        for name, type_ in zip(val.__slots__, val._slot_types, strict=True):
            if nostr and "string" in type_:
                continue
            if noarr and "[" in type_:
                continue
            yield name

    return fields


def strify(
    val: Any,
    indent: str = "",
    time_offset: Any = None,
    field_filter: FieldFilter = None,
) -> str:
    """genpy's ``strify_message`` with rostopic's field filter (``--nostr``/``--noarr``)."""
    if field_filter is None or not isinstance(val, _msg.Message):
        return _msg.strify_message(val, indent, time_offset)
    inner = "  " + indent
    lines = []
    for name in field_filter(val):
        value = getattr(val, name)
        if isinstance(value, _msg.Message):
            text = strify(value, inner, time_offset, field_filter)
        else:
            text = _msg.strify_message(value, inner, time_offset)
        lines.append(f"{indent}{name}: {text}")
    body = "\n".join(lines)
    return "\n" + body if indent else body


def _plain(val: Any) -> Any:
    """uint8[]/char[] (``bytes``) and numpy arrays as lists, as rostopic's ``_convert_getattr``."""
    if isinstance(val, (bytes, bytearray)):
        return list(val)
    if hasattr(val, "tolist") and not isinstance(val, _msg.Message):
        return val.tolist()
    return val


def _fields_of(val: Any, field_filter: FieldFilter) -> list[str]:
    wanted = set(field_filter(val)) if field_filter is not None else None
    return [f for f in val.__slots__ if wanted is None or f in wanted]


def _plot_labels(val: Any, label: str, field_filter: FieldFilter) -> str | None:
    val = _plain(val)
    if isinstance(val, (bool, int, float, str, _msg.TVal)):
        return label
    if isinstance(val, _msg.Message):
        fields = _fields_of(val, field_filter)
        subs = [x for x in (_plot_labels(getattr(val, f), f"{label}.{f}", field_filter) for f in fields)
                if x is not None]
        return ",".join(subs) if subs else None
    if isinstance(val, (list, tuple)) and val:
        if isinstance(val[0], _msg.Message):
            subs = [x for x in (_plot_labels(v, f"{label}{i}", field_filter) for i, v in enumerate(val)) if x]
            return ",".join(subs) if subs else None
        return ",".join(f"{label}{i}" for i in range(len(val)))
    return None


def plot_header(val: Any, field_filter: FieldFilter = None) -> str:
    """rostopic echo -p's first line (without the leading ``%``): ``time,field.a,field.b0,...``."""
    return "time," + (_plot_labels(val, "field", field_filter) or "")


def _plot_values(val: Any, time_offset: Any, field_filter: FieldFilter) -> str | None:
    val = _plain(val)
    if isinstance(val, bool):
        return "1" if val else "0"
    if isinstance(val, (int, float, _msg.TVal)):
        if time_offset is not None and isinstance(val, _msg.Time):
            return str(val - time_offset)
        return str(val)
    if isinstance(val, str):
        return val
    if isinstance(val, _msg.Message):
        fields = _fields_of(val, field_filter)
        subs = [x for x in (_plot_values(getattr(val, f), time_offset, field_filter) for f in fields)
                if x is not None]
        return ",".join(subs) if subs else None
    if isinstance(val, (list, tuple)) and val:
        if isinstance(val[0], _msg.Message):
            subs = [x for x in (_plot_values(v, time_offset, field_filter) for v in val) if x is not None]
            return ",".join(subs) if subs else None
        return ",".join(("1" if v else "0") if isinstance(v, bool) else str(v) for v in val)
    return None


def plot_row(val: Any, now: Any, time_offset: Any = None,
             field_filter: FieldFilter = None) -> str:
    """rostopic echo -p's line for one message: receipt (or header) time in ns, then the values."""
    stamp = val.header.stamp if getattr(val, "_has_header", False) else now
    offset = time_offset.to_nsec() if time_offset is not None else 0
    return f"{stamp.to_nsec() - offset},{_plot_values(val, time_offset, field_filter) or ''}"


class Decoder:
    """Bytes of a connection -> message, with the class for its type and md5 (ours or the publisher's)."""

    def __init__(self) -> None:
        self._classes: dict[tuple[str, str], type] = {}

    def __call__(self, data: bytes, type_: str, md5: str, definition: str) -> Any:
        cls = self._classes.get((type_, md5))
        if cls is None:
            cls = self._classes[(type_, md5)] = message_class(type_, md5, definition)
        return _msg.deserialize(cls, data)


def message_class(type_: str, md5: str, definition: str = "") -> type:
    """The class of ``type_`` with md5 ``md5``: the bundled one, else one built from ``definition``."""
    try:
        cls = _msg.get_message_class(type_)
        if md5 in ("*", cls._md5sum):
            return cls
    except _msg.UnknownTypeError:
        cls = None
    if definition:
        built = _msg.register_definition(type_, definition)
        if built._md5sum == md5:
            return built
    if cls is None:
        raise ToolError(f"unknown message type [{type_}] and its publisher sent no definition")
    raise ToolError(f"message type [{type_}] on the graph has md5 {md5}, ours is {cls._md5sum}")


def field_value(msg: Any, path: list[str], topic: str) -> Any:
    """The field of ``msg`` at ``path`` (rostopic's ``/topic/field/sub[2]``), or a ToolError naming it."""
    value = msg
    for part in path:
        m = re.fullmatch(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(-?\d+)\])?", part)
        if not m or not hasattr(value, "__slots__") or m.group(1) not in value.__slots__:
            raise ToolError(f"topic [{topic}] has no field [{'/'.join(path)}]")
        value = getattr(value, m.group(1))
        if m.group(2) is not None:
            try:
                value = value[int(m.group(2))]
            except (IndexError, TypeError) as exc:
                raise ToolError(f"field [{part}] of [{topic}] has no element {m.group(2)}") from exc
    return value

