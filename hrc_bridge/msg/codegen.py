"""Per-type Python serialization code, generated and exec'd once per type (as genpy generates it).

Walking field descriptions for every message is too slow for the transport's targets (30,000 small
messages/s, 300 MB/s of images), so each type gets straight-line code: consecutive fixed-size fields,
nested messages included, become one precompiled ``struct.Struct`` call; strings and ``uint8[]``
are length-prefixed byte appends with no per-byte Python work; arrays of messages are loops over the
inlined element code. Deserialization reads with ``unpack_from`` at an offset (no slicing except for
the string/bytes payloads themselves) and bounds-checks every variable-length part, so truncated or
garbage input fails with a clear error instead of genpy's silent short read.

Value semantics follow genpy: ``uint8[]``/``char[]`` are ``bytes``, other primitive arrays are lists,
``time``/``duration`` are :class:`~hrc_bridge.msg.rostime.Time`/``Duration`` canonicalised after
reading, ``bool`` reads as ``bool``, strings are UTF-8 (undecodable bytes kept with
``surrogateescape`` so a message re-serializes to the same bytes).
"""

from __future__ import annotations

import itertools
import struct
from collections.abc import Callable
from typing import Any

from hrc_bridge.msg.errors import DeserializationError
from hrc_bridge.msg.message import Message, raise_serialization_error
from hrc_bridge.msg.rostime import Duration, Time
from hrc_bridge.msg.spec import PRIMITIVE_CODES, Field, MsgSpec

#: struct codes when reading (bool reads as a Python bool, as genpy converts it)
_READ_CODES = {**PRIMITIVE_CODES, "bool": "?"}
_TIME_CODES = {"time": "II", "duration": "ii"}
_BYTE_TYPES = ("uint8", "char")
_MAX_EMPTY_ELEMENTS = 1 << 20

_S_I = struct.Struct("<I")


def _as_bytes(value: Any, what: str) -> bytes:
    """``uint8[]`` value -> bytes: bytes-likes and numpy arrays as-is, lists of ints packed."""
    if isinstance(value, (bytearray, memoryview)):
        return bytes(value)
    if hasattr(value, "tobytes") and hasattr(value, "dtype"):
        return value.astype("u1", copy=False).tobytes()
    if isinstance(value, str):
        raise TypeError(f"{what} is uint8[]: got str, expected bytes")
    try:
        return bytes(value)
    except (TypeError, ValueError) as exc:
        raise TypeError(f"{what} is uint8[]: {exc}") from exc


def _fixed_bytes(value: Any, length: int, what: str) -> bytes:
    data = value if value.__class__ is bytes else _as_bytes(value, what)
    if len(data) != length:
        raise ValueError(f"{what} needs exactly {length} bytes, got {len(data)}")
    return data


def _pack_array(code: str, value: Any) -> bytes:
    """A primitive array's elements (no length prefix); numpy arrays without a Python loop."""
    if value.__class__ is list:
        return struct.pack(f"<{len(value)}{code}", *value)
    if hasattr(value, "dtype") and hasattr(value, "tobytes"):
        return value.astype("<" + _NUMPY_CODES[code], copy=False).tobytes()
    return struct.pack(f"<{len(value)}{code}", *value)


_NUMPY_CODES = {"b": "i1", "B": "u1", "h": "i2", "H": "u2", "i": "i4", "I": "u4", "q": "i8", "Q": "u8",
                "f": "f4", "d": "f8", "?": "u1"}


def _truncated(type_name: str, what: str, need: int, pos: int, size: int) -> DeserializationError:
    return DeserializationError(
        f"{type_name}: truncated data: {what} needs {need} bytes at offset {pos}, "
        f"only {size - pos} of {size} left"
    )


def min_size(spec: MsgSpec, class_of: Callable[[str], type[Message]]) -> int:
    """The smallest serialization of the type (every array and string empty)."""
    size = 0
    for f in spec.fields:
        count = 1
        if f.array:
            if f.length is None:
                size += 4
                continue
            count = f.length
        if f.base in PRIMITIVE_CODES:
            size += count * struct.calcsize("<" + PRIMITIVE_CODES[f.base])
        elif f.base in _TIME_CODES:
            size += count * 8
        elif f.base == "string":
            size += count * 4
        else:
            size += count * class_of(f.base)._min_size
    return size


class _Writer:
    """Shared state of one generated function: lines, structs and classes it refers to."""

    def __init__(self, namespace: dict[str, Any], class_of: Callable[[str], type[Message]]) -> None:
        self.lines: list[str] = []
        self.ns = namespace
        self.class_of = class_of
        self.counter = itertools.count()

    def emit(self, depth: int, line: str) -> None:
        self.lines.append("    " * depth + line)

    def var(self, prefix: str) -> str:
        return f"{prefix}{next(self.counter)}"

    def struct(self, fmt: str) -> str:
        name = "_S_" + fmt.replace("?", "o")
        if name not in self.ns:
            self.ns[name] = struct.Struct("<" + fmt)
        return name

    def cls(self, type_name: str) -> str:
        cls = self.class_of(type_name)
        name = "_C_" + type_name.replace("/", "__")
        self.ns[name] = cls
        return name


def is_flat(spec: MsgSpec, class_of: Callable[[str], type[Message]]) -> bool:
    """True when the serializer needs no loop: every array is of a primitive type."""
    for f in spec.fields:
        if f.array:
            if f.base in PRIMITIVE_CODES:
                continue
            return False
        if not f.is_builtin and not is_flat(class_of(f.base)._spec, class_of):
            return False
    return True


class _SerializeGen(_Writer):
    """Writes ``_serialize(self) -> bytes`` from packed groups and byte strings.

    A type without loops (most small messages: strings, scalars, ``uint8[]``) keeps every part in
    a local and returns one ``b''.join`` of them (or the part itself); others append to a list.
    Either way the payload bytes are copied once, into the result.
    """

    def __init__(self, namespace: dict[str, Any], class_of: Callable[[str], type[Message]]) -> None:
        super().__init__(namespace, class_of)
        self.codes: list[str] = []
        self.args: list[str] = []
        self.parts: list[str] | None = None  # the locals of a flat serializer, else None

    def write(self, depth: int, expr: str) -> None:
        """Emit one part of the output."""
        if self.parts is None:
            self.emit(depth, f"_w({expr})")
            return
        name = self.var("_p")
        self.emit(depth, f"{name} = {expr}")
        self.parts.append(name)

    def flush(self, depth: int) -> None:
        if self.codes:
            name = self.struct("".join(self.codes))
            self.write(depth, f"{name}.pack({', '.join(self.args)})")
            self.codes, self.args = [], []

    def string(self, depth: int, expr: str, what: str) -> None:
        self.emit(depth, f"_x = {expr}")
        self.emit(depth, "if _x.__class__ is not bytes:")
        # the argument-free strict encode is the fast path; only a str holding surrogates (read
        # from invalid UTF-8) needs the error handler, and gets the same bytes from it
        self.emit(depth + 1, "try:")
        self.emit(depth + 2, "_x = _x.encode()")
        self.emit(depth + 1, "except UnicodeEncodeError:")
        self.emit(depth + 2, "_x = _x.encode('utf-8', 'surrogateescape')")
        self.codes.append("I")
        self.args.append("len(_x)")
        self.flush(depth)
        self.write(depth, "_x")

    def message(self, spec: MsgSpec, expr: str, depth: int) -> None:
        for f in spec.fields:
            self.field(f, f"{expr}.{f.name}", depth, f"{spec.full_name}.{f.name}")

    def field(self, f: Field, expr: str, depth: int, what: str) -> None:
        if not f.array:
            if f.base in PRIMITIVE_CODES:
                self.codes.append(PRIMITIVE_CODES[f.base])
                self.args.append(expr)
            elif f.base in _TIME_CODES:
                self.codes.append(_TIME_CODES[f.base])
                self.args += [f"{expr}.secs", f"{expr}.nsecs"]
            elif f.base == "string":
                self.string(depth, expr, what)
            else:
                self.message(self.class_of(f.base)._spec, expr, depth)
            return
        if f.base in _BYTE_TYPES:
            if f.length is not None:
                self.codes.append(f"{f.length}s")
                self.args.append(f"_fixed_bytes({expr}, {f.length}, {what!r})")
                return
            self.emit(depth, f"_x = {expr}")
            self.emit(depth, "if _x.__class__ is not bytes:")
            self.emit(depth + 1, f"_x = _as_bytes(_x, {what!r})")
            self.codes.append("I")
            self.args.append("len(_x)")
            self.flush(depth)
            self.write(depth, "_x")
            return
        if f.base in PRIMITIVE_CODES and f.length is not None:
            self.codes.append(f"{f.length}{PRIMITIVE_CODES[f.base]}")
            self.args.append(f"*{expr}")
            return
        seq = self.var("_a")
        self.emit(depth, f"{seq} = {expr}")
        if f.length is None:  # the count joins the pending fixed-size group
            self.codes.append("I")
            self.args.append(f"len({seq})")
        self.flush(depth)
        if f.length is not None:
            self.emit(depth, f"if len({seq}) != {f.length}:")
            self.emit(depth + 1, f"raise ValueError('{what} needs {f.length} elements, got %d' % len({seq}))")
        if f.base in PRIMITIVE_CODES:
            self.write(depth, f"_pack_array({PRIMITIVE_CODES[f.base]!r}, {seq})")
            return
        item = self.var("_e")
        self.emit(depth, f"for {item} in {seq}:")
        if f.base in _TIME_CODES:
            self.emit(depth + 1, f"_w({self.struct(_TIME_CODES[f.base])}.pack({item}.secs, {item}.nsecs))")
        elif f.base == "string":
            self.string(depth + 1, item, what)
        else:
            before = len(self.lines)
            self.message(self.class_of(f.base)._spec, item, depth + 1)
            self.flush(depth + 1)
            if len(self.lines) == before:  # elements with no fields (std_msgs/Empty[])
                self.emit(depth + 1, "pass")

    def build(self, spec: MsgSpec) -> str:
        self.emit(0, "def _serialize(self):")
        if is_flat(spec, self.class_of):
            self.parts = []
        else:
            self.emit(1, "_parts = []")
            self.emit(1, "_w = _parts.append")
        self.emit(1, "try:")
        self.emit(2, "pass")
        self.message(spec, "self", 2)
        self.flush(2)
        self.emit(1, "except Exception as exc:")
        self.emit(2, "_fail(self, exc)")
        if self.parts is None:
            self.emit(1, "return b''.join(_parts)")
        elif len(self.parts) <= 2:
            self.emit(1, f"return {' + '.join(self.parts) or repr(b'')}")
        else:
            self.emit(1, f"return b''.join(({', '.join(self.parts)}))")
        return "\n".join(self.lines)


class _DeserializeGen(_Writer):
    """Writes ``_deserialize_into(_m, data) -> end offset`` with ``unpack_from`` and bounds checks."""

    def __init__(self, namespace: dict[str, Any], class_of: Callable[[str], type[Message]],
                 type_name: str) -> None:
        super().__init__(namespace, class_of)
        self.type_name = type_name
        self.codes: list[str] = []
        self.targets: list[str] = []
        self.after: list[str] = []
        self.size = 0
        #: the read offset while it is known when generating (up to the first variable-length
        #: part): groups read at a constant offset and ``pos`` is not kept; None afterwards
        self.static: int | None = 0

    def add(self, code: str, target: str) -> None:
        self.codes.append(code)
        self.targets.append(target)

    def dynamic(self, depth: int) -> None:
        """From here on the offset lives in ``pos`` (and the size in ``_len``)."""
        if self.static is not None:
            self.emit(depth, f"pos = {self.static}")
            self.emit(depth, "_len = len(data)")
            self.static = None

    def flush(self, depth: int) -> None:
        if not self.codes:
            return
        fmt = "".join(self.codes)
        name = self.struct(fmt)
        targets = ", ".join(self.targets)
        size = struct.calcsize("<" + fmt)
        if self.static is not None:
            at = f", {self.static}" if self.static else ""
            self.emit(depth, f"({targets},) = {name}.unpack_from(data{at})")
            self.static += size
        else:
            self.emit(depth, f"({targets},) = {name}.unpack_from(data, pos)")
            self.emit(depth, f"pos += {size}")
        for line in self.after:
            self.emit(depth, line)
        self.codes, self.targets, self.after = [], [], []

    def length_prefixed(self, depth: int, what: str) -> None:
        """Read a uint32 count into ``_n`` (joined to the pending fixed-size group) and flush."""
        self.add("I", "_n")
        self.flush(depth)
        self.dynamic(depth)

    def check_bytes(self, depth: int, need: str, what: str) -> None:
        self.dynamic(depth)
        self.emit(depth, f"if pos + {need} > _len:")
        self.emit(depth + 1, f"raise _truncated({self.type_name!r}, {what!r}, {need}, pos, _len)")

    def new_time(self, depth: int, target: str, kind: str) -> None:
        var = self.var("_t")
        cls = "_Time" if kind == "time" else "_Duration"
        self.emit(depth, f"{var} = {target} = _new({cls})")
        self.add(_TIME_CODES[kind][0], f"{var}.secs")
        self.add(_TIME_CODES[kind][1], f"{var}.nsecs")
        self.after.append(f"if not 0 <= {var}.nsecs < 1000000000: {var}.canon()")

    def message(self, spec: MsgSpec, obj: str, depth: int) -> None:
        for f in spec.fields:
            self.field(f, f"{obj}.{f.name}", depth, f"{spec.full_name}.{f.name}")

    def decode(self, depth: int, assign: str) -> None:
        """``assign`` (a format with one ``{}``) the string of ``_n`` bytes at ``pos``.

        ``bytes.decode()`` without arguments is the fast path; invalid UTF-8 (kept with
        ``surrogateescape``) and ``memoryview`` data (no ``decode``) take ``str(...)``.
        """
        self.emit(depth, "try:")
        self.emit(depth + 1, assign.format("data[pos:pos + _n].decode()"))
        self.emit(depth, "except Exception:")
        self.emit(depth + 1, assign.format("str(data[pos:pos + _n], 'utf-8', 'surrogateescape')"))

    def string(self, depth: int, target: str, what: str) -> None:
        self.length_prefixed(depth, what)
        self.check_bytes(depth, "_n", what)
        self.decode(depth, f"{target} = {{}}")
        self.emit(depth, "pos += _n")

    def field(self, f: Field, target: str, depth: int, what: str) -> None:
        if not f.array:
            if f.base in _READ_CODES:
                self.add(_READ_CODES[f.base], target)
            elif f.base in _TIME_CODES:
                self.new_time(depth, target, f.base)
            elif f.base == "string":
                self.string(depth, target, what)
            else:
                obj = self.var("_m")
                self.emit(depth, f"{obj} = {target} = _new({self.cls(f.base)})")
                self.message(self.class_of(f.base)._spec, obj, depth)
            return
        if f.base in _BYTE_TYPES:
            if f.length is not None:
                self.add(f"{f.length}s", target)
                return
            self.length_prefixed(depth, what)
            self.check_bytes(depth, "_n", what)
            self.emit(depth, f"{target} = bytes(data[pos:pos + _n])")
            self.emit(depth, "pos += _n")
            return
        if f.base in _READ_CODES:
            code = _READ_CODES[f.base]
            if f.length is not None:
                self.flush(depth)
                self.dynamic(depth)
                name = self.struct(f"{f.length}{code}")
                self.emit(depth, f"{target} = list({name}.unpack_from(data, pos))")
                self.emit(depth, f"pos += {struct.calcsize('<' + str(f.length) + code)}")
                return
            self.length_prefixed(depth, what)
            size = struct.calcsize("<" + code)
            self.check_bytes(depth, f"_n * {size}", what)
            self.emit(depth, f"{target} = list(_unpack_from('<%d{code}' % _n, data, pos))")
            self.emit(depth, f"pos += _n * {size}")
            return
        # arrays of strings, times and messages: a loop over the inlined element code
        if f.length is None:
            self.length_prefixed(depth, what)
            count = self.var("_k")
            self.emit(depth, f"{count} = _n")
            element = self.element_min_size(f)
            if element:
                self.check_bytes(depth, f"{count} * {element}", what)
            else:
                self.emit(depth, f"if {count} > {_MAX_EMPTY_ELEMENTS}:")
                self.emit(depth + 1, f"raise ValueError('{what}: implausible length %d' % {count})")
        else:
            self.flush(depth)
            self.dynamic(depth)
            count = str(f.length)
        items = self.var("_l")
        self.emit(depth, f"{items} = []")
        self.emit(depth, f"for _ in range({count}):")
        inner = depth + 1
        if f.base in _TIME_CODES:
            var = self.var("_t")
            cls = "_Time" if f.base == "time" else "_Duration"
            self.emit(inner, f"{var} = _new({cls})")
            self.add(_TIME_CODES[f.base][0], f"{var}.secs")
            self.add(_TIME_CODES[f.base][1], f"{var}.nsecs")
            self.after.append(f"if not 0 <= {var}.nsecs < 1000000000: {var}.canon()")
            self.flush(inner)
            self.emit(inner, f"{items}.append({var})")
        elif f.base == "string":
            self.length_prefixed(inner, what)
            self.check_bytes(inner, "_n", what)
            self.decode(inner, f"{items}.append({{}})")
            self.emit(inner, "pos += _n")
        else:
            obj = self.var("_m")
            self.emit(inner, f"{obj} = _new({self.cls(f.base)})")
            self.message(self.class_of(f.base)._spec, obj, inner)
            self.flush(inner)
            self.emit(inner, f"{items}.append({obj})")
        self.emit(depth, f"{target} = {items}")

    def element_min_size(self, f: Field) -> int:
        if f.base in _TIME_CODES:
            return 8
        if f.base == "string":
            return 4
        return self.class_of(f.base)._min_size

    def build(self, spec: MsgSpec) -> str:
        self.emit(0, "def _deserialize_into(_m, data):")
        self.message(spec, "_m", 1)
        self.flush(1)
        self.emit(1, "return pos" if self.static is None else f"return {self.static}")
        return "\n".join(self.lines)


def _default_expr(f: Field, cls_name: Callable[[str], str]) -> str:
    """genpy's default value of a field, as a Python expression evaluated per instance."""
    if f.base in PRIMITIVE_CODES:
        one = "False" if f.base == "bool" else "0.0" if f.base.startswith("float") else "0"
    elif f.base == "string":
        one = "''"
    elif f.base == "time":
        one = "_Time()"
    elif f.base == "duration":
        one = "_Duration()"
    else:
        one = f"{cls_name(f.base)}()"
    if not f.array:
        return one
    if f.base in _BYTE_TYPES:
        return "b''" if f.length is None else f"b'\\x00' * {f.length}"
    if f.length is None:
        return "[]"
    if f.base in PRIMITIVE_CODES or f.base == "string":
        return f"[{one}] * {f.length}"
    return f"[{one} for _ in range({f.length})]"


def _init_source(spec: MsgSpec, cls_name: Callable[[str], str]) -> str:
    # locals are prefixed so that no field name ("args", "kwds", "self") can shadow them
    names = [f.name for f in spec.fields]
    local = [f"_f_{n}" for n in names]
    defaults = [_default_expr(f, cls_name) for f in spec.fields]
    lines = ["def __init__(_self, *_args, **_kwds):"]
    if not names:
        lines += ["    if _args or _kwds:", "        _bad_args(_self, _args, _kwds)"]
        return "\n".join(lines)
    unpack = ", ".join(local) + ("," if len(local) == 1 else "")
    lines += [
        "    if _args or _kwds:",
        "        if _args:",
        f"            if _kwds or len(_args) != {len(names)}:",
        "                _bad_args(_self, _args, _kwds)",
        f"            {unpack} = _args",
        "        else:",
    ]
    lines += [f"            {v} = _kwds.pop({n!r}, None)" for n, v in zip(names, local, strict=True)]
    lines += ["            if _kwds:", "                _bad_args(_self, _args, _kwds)"]
    lines += [f"        _self.{n} = {d} if {v} is None else {v}"
              for n, v, d in zip(names, local, defaults, strict=True)]
    lines += ["    else:"]
    lines += [f"        _self.{n} = {d}" for n, d in zip(names, defaults, strict=True)]
    return "\n".join(lines)


def _bad_args(msg: Message, args: tuple[Any, ...], kwds: dict[str, Any]) -> None:
    name = type(msg).__name__
    if args and kwds:
        raise TypeError(f"{name}: the constructor takes positional OR keyword arguments, not both")
    if args:
        raise TypeError(
            f"{name}: expected {len(msg.__slots__)} positional arguments "
            f"{list(msg.__slots__)}, got {len(args)}"
        )
    unknown = ", ".join(sorted(kwds))
    raise AttributeError(f"{unknown} is not an attribute of {name} (fields: {', '.join(msg.__slots__)})")


def generate_class(
    spec: MsgSpec,
    *,
    md5sum: str,
    full_text: str,
    class_of: Callable[[str], type[Message]],
    module: str,
    class_name: str | None = None,
) -> type[Message]:
    """Build the genpy-compatible class of ``spec``; ``class_of`` gives already-built dependencies."""
    namespace: dict[str, Any] = {
        "_new": object.__new__,
        "_Time": Time,
        "_Duration": Duration,
        "_S_I": _S_I,
        "_unpack_from": struct.unpack_from,
        "_as_bytes": _as_bytes,
        "_fixed_bytes": _fixed_bytes,
        "_pack_array": _pack_array,
        "_truncated": _truncated,
        "_fail": raise_serialization_error,
        "_bad_args": _bad_args,
    }
    helper = _Writer(namespace, class_of)
    sources = [
        _init_source(spec, helper.cls),
        _SerializeGen(namespace, class_of).build(spec),
        _DeserializeGen(namespace, class_of, spec.full_name).build(spec),
    ]
    source = "\n\n".join(sources) + "\n"
    code = compile(source, f"<hrc_bridge.msg generated {spec.full_name}>", "exec")
    exec(code, namespace)
    attrs: dict[str, Any] = {
        "__slots__": tuple(f.name for f in spec.fields),
        "__module__": module,
        "__doc__": f"ROS 1 message {spec.full_name} (generated by hrc_bridge.msg).",
        "_type": spec.full_name,
        "_md5sum": md5sum,
        "_full_text": full_text,
        "_has_header": spec.has_header,
        "_slot_types": [f.type_ for f in spec.fields],
        "_spec": spec,
        "_source": source,
        "_field_classes": {f.name: class_of(f.base) for f in spec.fields if not f.is_builtin},
        "__init__": namespace["__init__"],
        "_serialize": namespace["_serialize"],
        "_deserialize_into": namespace["_deserialize_into"],
    }
    for c in spec.constants:
        attrs[c.name] = c.value
    cls: type[Message] = type(class_name or spec.short_name, (Message,), attrs)
    cls._min_size = min_size(spec, class_of)
    return cls
