"""ROS 1 ``.msg``/``.srv`` text -> specs, with genmsg's exact rules for md5 and full text.

rosbags parses message text too, but it drops comments and normalises constant values, and it has no
``.srv`` support; byte-exact ``message_definition`` texts (what ``rosbag check`` compares) and service
md5s need genmsg's own rules, so this module re-implements the small part of genmsg 0.6
(``msg_loader.load_msg_from_string``, ``load_srv_from_string``, ``gentools.compute_md5_text``,
``compute_full_text``) that defines them.
"""

from __future__ import annotations

import ast
import hashlib
import re
from collections.abc import Callable
from dataclasses import dataclass, field

from hrc_bridge.msg.errors import InvalidDefinitionError

#: ROS 1 primitive types -> struct code used when *writing* (genpy's choices: bool is 'B').
PRIMITIVE_CODES: dict[str, str] = {
    "bool": "B",
    "int8": "b",
    "uint8": "B",
    "byte": "b",
    "char": "B",
    "int16": "h",
    "uint16": "H",
    "int32": "i",
    "uint32": "I",
    "int64": "q",
    "uint64": "Q",
    "float32": "f",
    "float64": "d",
}
#: Types genmsg treats as builtin (no package, never a dependency).
BUILTIN_TYPES = frozenset([*PRIMITIVE_CODES, "string", "time", "duration"])
HEADER = "std_msgs/Header"
SEPARATOR = "=" * 80 + "\n"

_FIELD_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")
_TYPE_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*(/[A-Za-z][A-Za-z0-9_]*)?(\[[0-9]*\])?$")
_INT_BITS = {"int8": 8, "uint8": 8, "byte": 8, "char": 8, "int16": 16, "uint16": 16, "int32": 32,
             "uint32": 32, "int64": 64, "uint64": 64}


@dataclass(frozen=True)
class Field:
    """One field: ``type_`` as written after resolution (``pkg/Type[N]``), split into its parts."""

    name: str
    type_: str
    base: str
    array: bool
    length: int | None

    @property
    def is_builtin(self) -> bool:
        return self.base in BUILTIN_TYPES


@dataclass(frozen=True)
class Constant:
    """A constant: ROS type, name, converted Python value and genmsg's ``val_text`` (for md5)."""

    type_: str
    name: str
    value: object
    text: str


@dataclass
class MsgSpec:
    """A parsed message: fields, constants and the original text (comments kept)."""

    full_name: str
    fields: list[Field]
    constants: list[Constant]
    text: str

    @property
    def package(self) -> str:
        return self.full_name.split("/")[0]

    @property
    def short_name(self) -> str:
        return self.full_name.split("/")[1]

    @property
    def has_header(self) -> bool:
        """genmsg's rule: the first field is ``Header header``."""
        return bool(self.fields) and self.fields[0].type_ == HEADER and self.fields[0].name == "header"

    def dependencies(self) -> list[str]:
        """First-order message dependencies in field order (duplicates kept, as genmsg does)."""
        return [f.base for f in self.fields if not f.is_builtin]


@dataclass
class SrvSpec:
    """A parsed service: request and response halves and the original ``.srv`` text."""

    full_name: str
    request: MsgSpec
    response: MsgSpec
    text: str = field(repr=False)


def split_type(type_: str) -> tuple[str, bool, int | None]:
    """``"float64[3]"`` -> ``("float64", True, 3)``; ``"string"`` -> ``("string", False, None)``."""
    if type_.endswith("]"):
        base, _, rest = type_.partition("[")
        size = rest[:-1]
        return base, True, int(size) if size else None
    return type_, False, None


def resolve_type(base: str, package: str) -> str:
    """genmsg's resolution: ``Header`` -> ``std_msgs/Header``, bare names -> the own package."""
    if "/" in base or base in BUILTIN_TYPES:
        return base
    if base == "Header":
        return HEADER
    return f"{package}/{base}"


def _strip_comment(line: str) -> str:
    return line.split("#")[0].strip()


def _convert_constant(type_: str, value: str) -> object:
    if type_ in ("float32", "float64"):
        return float(value)
    if type_ == "string":
        return value.strip()
    if type_ == "bool":
        return bool(ast.literal_eval(value.strip()))
    bits = _INT_BITS[type_]
    if type_.startswith("u") or type_ == "char":
        lower, upper = 0, (1 << bits) - 1
    else:
        lower, upper = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    number = int(value)
    if not lower <= number <= upper:
        raise InvalidDefinitionError(f"cannot coerce [{number}] to {type_} (out of bounds)")
    return number


def _constant_line(line: str, full_name: str) -> Constant:
    clean = _strip_comment(line)
    parts = clean.split()
    type_ = parts[0]
    if type_ not in PRIMITIVE_CODES and type_ != "string":
        raise InvalidDefinitionError(f"{full_name}: {type_} is not a legal constant type")
    if type_ == "string":
        # genmsg: a string constant is everything right of '=', comment characters included
        idx = line.find("=")
        name = line[line.find(" ") + 1 : idx].strip()
        value = line[idx + 1 :]
    else:
        pieces = [p.strip() for p in " ".join(parts[1:]).split("=")]
        if len(pieces) != 2:
            raise InvalidDefinitionError(f"{full_name}: invalid constant declaration: {line!r}")
        name, value = pieces
    try:
        converted = _convert_constant(type_, value)
    except (ValueError, KeyError, SyntaxError) as exc:
        raise InvalidDefinitionError(f"{full_name}: invalid constant value in {line!r}: {exc}") from exc
    return Constant(type_, name, converted, value.strip())


def parse_msg(text: str, full_name: str) -> MsgSpec:
    """Parse ``.msg`` text for type ``pkg/Name`` exactly as genmsg's ``load_msg_from_string``."""
    package = full_name.split("/")[0]
    fields: list[Field] = []
    constants: list[Constant] = []
    for line in text.split("\n"):
        clean = _strip_comment(line)
        if not clean:
            continue
        if "=" in clean:
            constants.append(_constant_line(line, full_name))
            continue
        parts = clean.split()
        if len(parts) != 2:
            raise InvalidDefinitionError(f"{full_name}: invalid declaration: {line.strip()!r}")
        type_, name = parts
        if not _FIELD_NAME.match(name):
            raise InvalidDefinitionError(f"{full_name}: {name!r} is not a legal field name")
        if not _TYPE_NAME.match(type_):
            raise InvalidDefinitionError(f"{full_name}: {type_!r} is not a legal field type")
        base, array, length = split_type(type_)
        base = resolve_type(base, package)
        suffix = type_[type_.index("[") :] if array else ""
        fields.append(Field(name, base + suffix, base, array, length))
    return MsgSpec(full_name, fields, constants, text)


def parse_srv(text: str, full_name: str) -> SrvSpec:
    """Parse ``.srv`` text as genmsg's ``load_srv_from_string`` (halves named ``NameRequest``)."""
    halves: list[list[str]] = [[], []]
    current = 0
    for line in text.split("\n"):
        if line.startswith("---"):
            current = 1
        else:
            halves[current].append(line + "\n")
    request = parse_msg("".join(halves[0]), f"{full_name}Request")
    response = parse_msg("".join(halves[1]), f"{full_name}Response")
    return SrvSpec(full_name, request, response, text)


def split_full_text(full_text: str, full_name: str) -> dict[str, str]:
    """A ``message_definition`` (genmsg full text) -> ``{type: its own text}``, top type first."""
    texts: dict[str, str] = {}
    name, lines = full_name, list[str]()
    for line in full_text.split("\n"):
        if re.fullmatch(r"={10,}", line.strip()):
            texts[name] = "\n".join(lines)
            name, lines = "", []
        elif not name and line.startswith("MSG: "):
            name = line[5:].strip()
        else:
            lines.append(line)
    texts[name] = "\n".join(lines)
    texts.pop("", None)
    return texts


def md5_text(spec: MsgSpec, md5_of: Callable[[str], str]) -> str:
    """genmsg's ``compute_md5_text``: constants, then fields with nested types by md5."""
    lines = [f"{c.type_} {c.name}={c.text}" for c in spec.constants]
    for f in spec.fields:
        if f.is_builtin:
            lines.append(f"{f.type_} {f.name}")
        else:
            lines.append(f"{md5_of(f.base)} {f.name}")
    return "\n".join(lines).strip()


def md5_of_texts(*texts: str) -> str:
    digest = hashlib.md5()
    for text in texts:
        digest.update(text.encode())
    return digest.hexdigest()


def full_text(spec: MsgSpec, spec_of: Callable[[str], MsgSpec]) -> str:
    """genmsg's ``compute_full_text``: own text, then every dependency (depth first, unique)."""
    order: list[str] = []

    def walk(s: MsgSpec) -> None:
        for dep in s.dependencies():
            order.append(dep)
            walk(spec_of(dep))

    walk(spec)
    parts = [spec.text, "\n"]
    seen: set[str] = set()
    for dep in order:
        if dep in seen:
            continue
        seen.add(dep)
        parts += [SEPARATOR, f"MSG: {dep}\n", spec_of(dep).text, "\n"]
    return "".join(parts)[:-1]
