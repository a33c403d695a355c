"""``hrc-bridge msg|srv``: rosmsg / rossrv over the bundled and Noetic definitions.

Same verbs, options and output as ROS 1's tools: ``show`` (alias ``info``; the expanded field tree,
``-r`` for the raw text with comments, ``-b BAG`` for a type as recorded in a bag), ``md5``, ``list``,
``package PKG``, ``packages``. Unlike rosmsg, an unknown type is one line on stderr and exit code 1
(rosmsg prints a traceback-like dump, and ``rosmsg md5`` exits 0).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from rosbags.rosbag1 import Reader, ReaderError

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.msg import (
    InvalidDefinitionError,
    MessageError,
    UnknownTypeError,
    message_types,
    normalize,
    register_definition,
    registry,
    service_types,
)
from hrc_bridge.msg.spec import BUILTIN_TYPES, MsgSpec
from hrc_bridge.subcommands import Parser


class CommandError(HrcBridgeError):
    """A user error: printed as one line on stderr, exit code 1."""


def spec_to_str(spec: MsgSpec, spec_of, indent: str = "") -> str:
    """rosmsg's ``spec_to_str``: constants, then fields, message fields expanded with 2-space indents."""
    lines = [f"{indent}{c.type_} {c.name}={c.text}\n" for c in spec.constants]
    for f in spec.fields:
        lines.append(f"{indent}{f.type_} {f.name}\n")
        if f.base not in BUILTIN_TYPES:
            lines.append(spec_to_str(spec_of(f.base), spec_of, indent + "  "))
    return "".join(lines)


def _check_name(arg: str, tool: str) -> str:
    if "::" in arg:
        raise CommandError(f"{tool} does not understand C++-style namespaces (i.e. '::'); "
                           "use 'package_name/Type'")
    if "." in arg:
        raise CommandError(f"invalid type '{arg}': use 'package_name/Type'")
    return arg


def _msg_text(name: str, raw: bool) -> str:
    reg = registry()
    spec = reg.msg_spec(name)
    if name in reg.service_halves or normalize(name) in reg.service_halves:
        raise UnknownTypeError(f"unknown message type '{name}'")
    return spec.text if raw else spec_to_str(spec, reg.msg_spec)


def _srv_text(name: str, raw: bool) -> str:
    reg = registry()
    srv = reg.srv_spec(name)
    if raw:
        return srv.text
    return spec_to_str(srv.request, reg.msg_spec) + "---\n" + spec_to_str(srv.response, reg.msg_spec)


def _bag_text(bag: str, name: str, raw: bool) -> str:
    path = Path(bag)
    if not path.exists():
        raise CommandError(f"bag file [{bag}] does not exist")
    wanted = normalize(name)
    try:
        with Reader(path) as reader:
            for conn in reader.connections:
                if normalize(conn.msgtype) == wanted:
                    definition = conn.msgdef.data
                    break
            else:
                raise CommandError(f"type {name} not found in {bag}")
    except ReaderError as exc:
        raise CommandError(f"cannot read {bag}: {exc}") from exc
    if raw:
        return definition
    cls = register_definition(wanted, definition)
    return spec_to_str(cls._spec, _class_spec_lookup(cls))


def _class_spec_lookup(cls: type) -> Callable[[str], MsgSpec]:
    """type name -> spec, following the classes a (possibly bag-specific) class is built from."""
    specs: dict[str, MsgSpec] = {}

    def walk(c: Any) -> None:
        specs[c._type] = c._spec
        for sub in c._field_classes.values():
            if sub._type not in specs:
                walk(sub)

    walk(cls)
    return specs.__getitem__


def _build_parser(mode: str) -> argparse.ArgumentParser:
    tool = "rosmsg" if mode == "msg" else "rossrv"
    kind = "message" if mode == "msg" else "service"
    parser = Parser(
        prog=f"hrc-bridge {mode}",
        description=f"{tool}: show information about ROS 1 {kind} types (bundled + Noetic).",
    )
    sub = parser.add_subparsers(dest="verb", metavar="VERB", required=True, parser_class=Parser)
    for verb in ("show", "info"):
        show = sub.add_parser(verb, help=f"show the fields of a {kind} type" + (" (alias of show)"
                                                                                if verb == "info" else ""))
        show.add_argument("type", metavar="TYPE", help=f"{kind} type, 'pkg/Type' or just 'Type' to search")
        show.add_argument("-r", "--raw", action="store_true", help="show raw text, including comments")
        if mode == "msg":
            show.add_argument("-b", "--bag", metavar="BAGFILE", help="show the type as recorded in a bag")
    md5 = sub.add_parser("md5", help=f"print the ROS 1 md5 of a {kind} type")
    md5.add_argument("type", metavar="TYPE")
    sub.add_parser("list", help=f"list every known {kind} type")
    package = sub.add_parser("package", help=f"list the {kind} types of one package")
    package.add_argument("package", metavar="PACKAGE")
    sub.add_parser("packages", help=f"list the packages that have {kind} types")
    return parser


def _types(mode: str, package: str | None = None) -> list[str]:
    if mode == "srv":
        return service_types(package)
    halves = registry().service_halves
    return [t for t in message_types(package) if t not in halves]


def _show(mode: str, args: argparse.Namespace) -> str:
    tool = "rosmsg" if mode == "msg" else "rossrv"
    arg = args.type
    if arg.endswith("." + mode):  # rosmsg accepts "std_msgs/String.msg"
        arg = arg[: -len(mode) - 1]
    arg = _check_name(arg, tool)
    text_of = _msg_text if mode == "msg" else _srv_text
    if getattr(args, "bag", None):
        return _bag_text(args.bag, arg, args.raw) + "\n"
    if "/" in arg:
        return text_of(arg, args.raw) + "\n"
    found = [t for t in _types(mode) if t.split("/")[1] == arg]
    if not found:
        raise CommandError(f"Could not find {mode} '{arg}'")
    return "".join(f"[{t}]:\n{text_of(t, args.raw)}\n" for t in found)


def _run(mode: str, argv: Sequence[str]) -> int:
    parser = _build_parser(mode)
    args = parser.parse_args(list(argv))
    prog = f"hrc-bridge {mode}"
    try:
        if args.verb in ("show", "info"):
            out = _show(mode, args)
        elif args.verb == "md5":
            name = _check_name(args.type, prog)
            reg = registry()
            if mode == "srv":
                reg.srv_spec(name)
            elif normalize(name) in reg.srvs:
                raise UnknownTypeError(f"unknown message type '{name}' (it is a service: use 'srv md5')")
            else:
                reg.msg_spec(name)
            out = reg.md5sum(name) + "\n"
        elif args.verb == "list":
            out = "".join(t + "\n" for t in _types(mode))
        elif args.verb == "package":
            names = _types(mode, args.package)
            if not names:
                raise CommandError(f"package '{args.package}' has no {mode} types")
            out = "".join(t + "\n" for t in names)
        else:
            out = "".join(p + "\n" for p in sorted({t.split("/")[0] for t in _types(mode)}))
    except (CommandError, UnknownTypeError, InvalidDefinitionError, MessageError) as exc:
        print(f"{prog}: {exc}", file=sys.stderr)
        return 1
    sys.stdout.write(out)
    return 0


def msg_main(argv: Sequence[str]) -> int:
    """``hrc-bridge msg ...`` (rosmsg)."""
    return _run("msg", argv)


def srv_main(argv: Sequence[str]) -> int:
    """``hrc-bridge srv ...`` (rossrv)."""
    return _run("srv", argv)
