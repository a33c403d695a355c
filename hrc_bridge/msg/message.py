"""The base of every generated message class (genpy's ``Message`` API) and ``AnyMsg``.

Generated classes (see :mod:`hrc_bridge.msg.codegen`) add ``__init__``, ``_serialize`` (bytes) and
``_deserialize_into``; everything that is the same for all types lives here: ``serialize(buff)``,
``deserialize(data)``, equality, genpy's YAML-ish ``str``/``repr`` (what ``rostopic echo`` prints),
pickling, and the slow-path type checker that turns a failed write into an error naming the field.
"""

from __future__ import annotations

import numbers
import struct
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any, ClassVar

import numpy

from hrc_bridge.msg.errors import DeserializationError, SerializationError
from hrc_bridge.msg.rostime import Duration, Time, TVal
from hrc_bridge.msg.spec import PRIMITIVE_CODES, split_type

_BYTES_TYPES = (bytes, bytearray, memoryview)


if TYPE_CHECKING:
    class _MessageType(type):
        """To the type checker, generated classes' constants (``PointField.FLOAT32``) are ``Any``."""

        def __getattr__(cls, name: str) -> Any: ...
else:
    _MessageType = type  # at run time messages are plain classes


class Message(metaclass=_MessageType):
    """Base class of ROS 1 messages with genpy's interface."""

    __slots__ = ("_connection_header",)
    _type: ClassVar[str] = ""
    _md5sum: ClassVar[str] = ""
    _full_text: ClassVar[str] = ""
    _has_header: ClassVar[bool] = False
    _slot_types: ClassVar[list[str]] = []
    #: message-typed fields -> their classes (used by the type checker and tools)
    _field_classes: ClassVar[dict[str, type[Message]]] = {}

    if TYPE_CHECKING:
        # Generated classes add their fields and a keyword ``__init__`` at run time; to the type
        # checker every field is ``Any``. Nothing here exists at run time (``__slots__`` unchanged).
        _min_size: ClassVar[int]  # set by hrc_bridge.msg.codegen

        def __init__(self, *args: Any, **kwargs: Any) -> None: ...

        def __getattr__(self, name: str) -> Any: ...

        def __setattr__(self, name: str, value: Any) -> None: ...

    def _serialize(self) -> bytes:  # replaced in every generated class
        return b""

    def _deserialize_into(self, data: bytes | bytearray | memoryview) -> int:  # generated per class
        return 0

    def serialize(self, buff: Any) -> None:
        """Write the ROS 1 serialization (no length prefix) to ``buff`` (anything with ``write``)."""
        buff.write(self._serialize())

    def deserialize(self, data: bytes | bytearray | memoryview) -> Message:
        """Fill this message from ``data`` and return it (genpy's in-place API)."""
        deserialize_into(self, data)
        return self

    def serialize_numpy(self, buff: Any, numpy: Any = None) -> None:
        """genpy's numpy variant (``rospy.numpy_msg``): numpy arrays are accepted by ``serialize`` too."""
        buff.write(self._serialize())

    def deserialize_numpy(self, data: bytes | bytearray | memoryview, numpy: Any = None) -> Message:
        """genpy's numpy variant: like ``deserialize``, with primitive arrays as numpy arrays."""
        deserialize_into(self, data)
        _arrays_to_numpy(self)
        return self

    def _get_types(self) -> list[str]:
        return self._slot_types

    def _check_types(self, exc: BaseException | None = None) -> None:
        """genpy's API: raise :class:`SerializationError` naming the first field that cannot be written."""
        problem = find_type_error(self)
        if problem:
            raise SerializationError(f"{self._type}: {problem}")
        if exc is not None:
            raise SerializationError(f"{self._type}: {exc}")

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Message) or other._type != self._type:
            return False
        return all(_values_equal(getattr(self, s), getattr(other, s)) for s in self.__slots__)

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    __hash__ = None  # type: ignore[assignment]  # mutable, like genpy messages

    def __repr__(self) -> str:
        return strify_message(self)

    __str__ = __repr__

    def __getstate__(self) -> list[Any]:
        return [getattr(self, s) for s in self.__slots__]

    def __setstate__(self, state: list[Any]) -> None:
        for s, value in zip(self.__slots__, state, strict=True):
            setattr(self, s, value)

    def __copy__(self) -> Message:
        clone = self.__class__.__new__(self.__class__)
        for s in self.__slots__:
            setattr(clone, s, getattr(self, s))
        return clone


def _values_equal(a: Any, b: Any) -> bool:
    if a is b:
        return True
    # genpy yields tuples, we yield lists; numpy arrays compare element-wise
    if isinstance(a, (list, tuple)) or isinstance(b, (list, tuple)) or hasattr(a, "tolist"):
        try:
            la, lb = list(a), list(b)
        except TypeError:
            return False
        return len(la) == len(lb) and all(_values_equal(x, y) for x, y in zip(la, lb, strict=True))
    if isinstance(a, _BYTES_TYPES) and isinstance(b, _BYTES_TYPES):
        return bytes(a) == bytes(b)
    return bool(a == b)


_NUMPY_DTYPES = {"bool": "bool", "int8": "i1", "byte": "i1", "int16": "<i2", "uint16": "<u2",
                 "int32": "<i4", "uint32": "<u4", "int64": "<i8", "uint64": "<u8", "float32": "<f4",
                 "float64": "<f8", "uint8": "u1", "char": "u1"}


def _arrays_to_numpy(msg: Message) -> None:
    for name, type_ in zip(msg.__slots__, msg._slot_types, strict=True):
        base, array, _ = split_type(type_)
        value = getattr(msg, name)
        if array and base in _NUMPY_DTYPES:
            if isinstance(value, _BYTES_TYPES):
                value = numpy.frombuffer(value, dtype=numpy.uint8)
            setattr(msg, name, numpy.asarray(value, dtype=_NUMPY_DTYPES[base]))
        elif isinstance(value, Message):
            _arrays_to_numpy(value)
        elif array and value and isinstance(value[0], Message):
            for item in value:
                _arrays_to_numpy(item)


def deserialize_into(msg: Message, data: bytes | bytearray | memoryview) -> None:
    """Run the generated deserializer; turn any failure into a :class:`DeserializationError`."""
    if not isinstance(data, _BYTES_TYPES):
        raise DeserializationError(f"{msg._type}: expected bytes to deserialize, got {type(data).__name__}")
    try:
        end = msg._deserialize_into(data)
    except DeserializationError:
        raise
    except (struct.error, ValueError, IndexError, TypeError, MemoryError, OverflowError) as exc:
        raise DeserializationError(
            f"{msg._type}: cannot deserialize {len(data)} bytes (truncated or not this type): {exc}"
        ) from exc
    if end != len(data):
        raise DeserializationError(
            f"{msg._type}: {len(data) - end} trailing bytes after a complete message "
            f"of {end} bytes (wrong type or md5?)"
        )


def raise_serialization_error(msg: Message, exc: BaseException) -> None:
    """Called by generated ``_serialize`` on failure: find the field at fault and name it."""
    problem = find_type_error(msg)
    detail = problem or f"{type(exc).__name__}: {exc}"
    raise SerializationError(f"cannot serialize {msg._type}: {detail}") from exc


# --- diagnosis (slow path, only after a failed write) ---------------------------------------------

_INT_WIDTHS = {"int8": 8, "byte": 8, "int16": 16, "int32": 32, "int64": 64,
               "uint8": 8, "char": 8, "uint16": 16, "uint32": 32, "uint64": 64}


def _describe(value: Any) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text[:40] + '...' if len(text) > 40 else text}"


def _check_primitive(path: str, type_: str, value: Any) -> str | None:
    if type_ == "bool":
        if isinstance(value, (bool, numbers.Integral)) and 0 <= int(value) <= 255:
            return None
        return f"field '{path}' ({type_}) got {_describe(value)}"
    if type_ in ("float32", "float64"):
        if isinstance(value, numbers.Real):
            return None
        return f"field '{path}' ({type_}) must be a float, got {_describe(value)}"
    if not isinstance(value, numbers.Integral):
        return f"field '{path}' ({type_}) must be an integer, got {_describe(value)}"
    bits = _INT_WIDTHS[type_]
    if type_.startswith("u") or type_ == "char":
        lo, hi = 0, (1 << bits) - 1
    else:
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    if not lo <= int(value) <= hi:
        return f"field '{path}' ({type_}) value {int(value)} is out of range [{lo}, {hi}]"
    return None


def _check_value(path: str, type_: str, value: Any, field_class: type[Message] | None) -> str | None:
    base, array, length = split_type(type_)
    if array:
        if base in ("uint8", "char") and isinstance(value, _BYTES_TYPES):
            if length is not None and len(value) != length:
                return f"field '{path}' ({type_}) needs {length} bytes, got {len(value)}"
            return None
        if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, numpy.ndarray)):
            return f"field '{path}' ({type_}) must be a list, got {_describe(value)}"
        if length is not None and len(value) != length:
            return f"field '{path}' ({type_}) needs {length} elements, got {len(value)}"
        for i, item in enumerate(value):
            problem = _check_value(f"{path}[{i}]", base, item, field_class)
            if problem:
                return problem
        return None
    if base in PRIMITIVE_CODES:
        return _check_primitive(path, base, value)
    if base == "string":
        if isinstance(value, (str, bytes)):
            return None
        return f"field '{path}' (string) must be a str, got {_describe(value)}"
    if base in ("time", "duration"):
        kind = Time if base == "time" else Duration
        if not isinstance(value, TVal):
            return f"field '{path}' ({base}) must be a {kind.__name__}, got {_describe(value)}"
        for part in ("secs", "nsecs"):
            sub = "uint32" if base == "time" else "int32"
            problem = _check_primitive(f"{path}.{part}", sub, getattr(value, part, None))
            if problem:
                return problem
        return None
    if not isinstance(value, Message) or (field_class is not None and value._type != field_class._type):
        expected = field_class._type if field_class is not None else base
        return f"field '{path}' ({base}) must be a {expected} message, got {_describe(value)}"
    return find_type_error(value, path + ".")


def find_type_error(msg: Message, prefix: str = "") -> str | None:
    """The first field of ``msg`` whose value cannot be written as its ROS type, described."""
    classes = type(msg)._field_classes
    for name, type_ in zip(msg.__slots__, msg._slot_types, strict=True):
        try:
            value = getattr(msg, name)
        except AttributeError:
            return f"field '{prefix}{name}' ({type_}) is not set"
        problem = _check_value(prefix + name, type_, value, classes.get(name))
        if problem:
            return problem
    return None


# --- genpy's YAML-ish text form ---------------------------------------------------------------------


def _yaml(value: Any, **options: Any) -> str:
    import yaml  # only the text form needs it: rospy processes that never print one start without it

    return yaml.dump(value, **options).rstrip("\n")


def _yaml_str(value: str) -> str:
    return _yaml(value, default_style='"')


def strify_message(val: Any, indent: str = "", time_offset: Time | None = None) -> str:
    """genpy's ``strify_message``: the text ``rostopic echo`` prints for a value."""
    if isinstance(val, bool) or type(val) in (int, float):
        return str(val)
    if isinstance(val, str):
        return _yaml_str(val) if val else "''"
    if isinstance(val, TVal):
        if time_offset is not None and isinstance(val, Time):
            val = val - time_offset
        return f"\n{indent}secs: {val.secs}\n{indent}nsecs: {val.nsecs:9d}"
    if isinstance(val, _BYTES_TYPES):
        val = list(bytes(val))
    if hasattr(val, "tolist") and not isinstance(val, Message):
        val = val.tolist()
    if isinstance(val, (list, tuple)):
        if not val:
            return "[]"
        first = val[0]
        if isinstance(first, str):
            text = _yaml(list(val))
            if text[0] == "[":
                return text
            return "\n" + "\n".join(indent + line for line in text.splitlines())
        if isinstance(first, (int, float, bool)):
            return str(list(val))
        pref = indent + "- "
        sub = indent + "  "
        return "\n" + "\n".join(pref + strify_message(v, sub, time_offset) for v in val)
    if isinstance(val, Message):
        inner = "  " + indent
        lines = "\n".join(
            f"{indent}{name}: {strify_message(getattr(val, name), inner, time_offset)}"
            for name in val.__slots__
        )
        return "\n" + lines if indent else lines
    return str(val)


# --- AnyMsg -----------------------------------------------------------------------------------------


class AnyMsg(Message):
    """A message of any type kept as raw bytes (rospy's ``AnyMsg``).

    ``_type``, ``_md5sum`` and ``_full_text`` are per instance (class defaults ``'*'``, ``'*'``, ``''``)
    so bag play, the ROS 1 bridge and ``topic echo`` can carry types they do not know; ``serialize``
    writes ``_buff`` back unchanged. :func:`any_msg_class` gives a subclass fixed to one type, for
    publishers that need the type on the class.
    """

    __slots__ = ("__dict__", "_buff")
    _type = "*"
    _md5sum = "*"
    _full_text = ""

    def __init__(self, buff: bytes | None = None, msg_type: str | None = None, md5sum: str | None = None,
                 full_text: str | None = None) -> None:
        self._buff = buff
        # an AnyMsg instance carries the type of the connection it came from (so the class
        # attributes of Message are shadowed per instance, in ``__dict__``)
        if msg_type is not None:
            self._type = msg_type  # type: ignore[misc]
        if md5sum is not None:
            self._md5sum = md5sum  # type: ignore[misc]
        if full_text is not None:
            self._full_text = full_text  # type: ignore[misc]

    def _serialize(self) -> bytes:
        if self._buff is None:
            raise SerializationError(f"AnyMsg ({self._type}) has no data to serialize")
        return bytes(self._buff)

    def serialize(self, buff: Any) -> None:
        buff.write(self._serialize())

    def deserialize(self, data: bytes | bytearray | memoryview) -> AnyMsg:
        self._buff = bytes(data)
        return self

    def __eq__(self, other: object) -> bool:
        return isinstance(other, AnyMsg) and other._type == self._type and other._buff == self._buff

    __hash__ = None

    def __repr__(self) -> str:
        size = "no data" if self._buff is None else f"{len(self._buff)} bytes"
        return f"<AnyMsg {self._type} ({size})>"

    __str__ = __repr__

    def __getstate__(self) -> list[Any]:
        return [self._buff, self._type, self._md5sum, self._full_text]

    def __setstate__(self, state: list[Any]) -> None:
        self._buff, self._type, self._md5sum, self._full_text = state  # type: ignore[misc]


_ANY_CLASSES: dict[tuple[str, str, str], type[AnyMsg]] = {}


def any_msg_class(msg_type: str, md5sum: str, full_text: str = "") -> type[AnyMsg]:
    """An :class:`AnyMsg` subclass whose class attributes are this type, md5 and definition (cached)."""
    key = (msg_type, md5sum, full_text)
    cls = _ANY_CLASSES.get(key)
    if cls is None:
        name = msg_type.rsplit("/", 1)[-1] or "AnyMsg"
        cls = type(name, (AnyMsg,), {"__slots__": (), "_type": msg_type, "_md5sum": md5sum,
                                     "_full_text": full_text})
        _ANY_CLASSES[key] = cls
    return cls
