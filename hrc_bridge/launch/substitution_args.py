"""roslaunch substitution args: ``$(arg)``, ``$(find)``, ``$(env)``, ``$(optenv)``, ``$(anon)``,
``$(dirname)`` and ``$(eval)`` (as roslaunch's ``substitution_args``).

:func:`resolve_args` expands every ``$(...)`` of a text in a :class:`SubstContext`: the file being
read (``$(dirname)``, error locations), its args, the launch's anonymous names and the package
finder. ``$(eval ...)`` is a Python expression over the args and the same functions, with
attributes, lambdas and dunder names refused.
"""

from __future__ import annotations

import ast
import os
import uuid
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hrc_bridge.launch.config import LaunchError

__all__ = ["SubstContext", "resolve_args"]


@dataclass
class SubstContext:
    """What substitutions see: the file, its args, anonymous names, and ``$(find)``'s finder."""

    path: Path
    args: dict[str, str | None] = field(default_factory=dict)
    anon: dict[str, str] = field(default_factory=dict)
    find: Callable[[str, SubstContext, int], Path] | None = None

    def error(self, message: str, line: int | None = None) -> LaunchError:
        return LaunchError(message, self.path, line)


def resolve_args(text: str, ctx: SubstContext, line: int) -> str:
    """Expand every ``$(...)`` of ``text``; ``$(eval ...)`` may contain parentheses.

    Raises:
        LaunchError: an unknown, malformed or failing substitution (``FILE:LINE: ...``).
    """
    if "$(" not in text:
        return text
    out, pos = [], 0
    while True:
        start = text.find("$(", pos)
        if start < 0:
            out.append(text[pos:])
            return "".join(out)
        out.append(text[pos:start])
        depth, end = 0, start + 1
        while end < len(text):
            depth += {"(": 1, ")": -1}.get(text[end], 0)
            if depth == 0:
                break
            end += 1
        if depth:
            raise ctx.error(f"unterminated substitution in {text!r}", line)
        body = text[start + 2 : end]
        if body.startswith("eval "):
            out.append(_eval(body[5:], ctx, line))
        elif "(" in body:
            raise ctx.error(f"nested substitution $({body}) is only allowed in $(eval ...)", line)
        else:
            out.append(_one(body.split(), ctx, line))
        pos = end + 1


def _find(pkg: str, ctx: SubstContext, line: int) -> str:
    if ctx.find is None:
        raise ctx.error(f"$(find {pkg}): no package finder", line)
    return str(ctx.find(pkg, ctx, line))


def _one(words: list[str], ctx: SubstContext, line: int) -> str:
    if not words:
        raise ctx.error("empty substitution $()", line)
    kind, rest = words[0], words[1:]
    if kind == "arg" and len(rest) == 1:
        return _arg(rest[0], ctx, line)
    if kind == "find" and len(rest) == 1:
        return _find(rest[0], ctx, line)
    if kind == "env" and len(rest) == 1:
        if rest[0] not in os.environ:
            raise ctx.error(f"environment variable {rest[0]!r} is not set", line)
        return os.environ[rest[0]]
    if kind == "optenv" and rest:
        return os.environ.get(rest[0], " ".join(rest[1:]))
    if kind == "anon" and len(rest) == 1:
        return ctx.anon.setdefault(rest[0], f"{rest[0]}_{uuid.uuid4().hex[:12]}")
    if kind == "dirname" and not rest:
        return str(ctx.path.parent)
    raise ctx.error(f"unknown or malformed substitution $({' '.join(words)})", line)


def _arg(name: str, ctx: SubstContext, line: int) -> str:
    if name not in ctx.args:
        raise ctx.error(f"arg {name!r} is not declared", line)
    value = ctx.args[name]
    if value is None:
        raise ctx.error(f"arg {name!r} is required: pass {name}:=VALUE", line)
    return value


def _eval(expr: str, ctx: SubstContext, line: int) -> str:
    # as in roslaunch, bare arg names are usable; "true"/"false" read as booleans
    names: dict[str, Any] = {
        k: {"true": True, "false": False}.get(v.lower(), v) for k, v in ctx.args.items() if v is not None
    }
    funcs = {
        "arg": lambda n: _arg(n, ctx, line),
        "env": lambda n: os.environ[n],
        "optenv": lambda n, d="": os.environ.get(n, d),
        "find": lambda p: _find(p, ctx, line),
        "anon": lambda n: ctx.anon.setdefault(n, f"{n}_{uuid.uuid4().hex[:12]}"),
        "dirname": lambda: str(ctx.path.parent),
        "true": True,
        "false": False,
        "True": True,
        "False": False,
        "int": int,
        "float": float,
        "str": str,
        "len": len,
        "min": min,
        "max": max,
        "abs": abs,
    }
    try:
        tree = ast.parse(expr.strip(), mode="eval")
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute | ast.Lambda) or (
                isinstance(node, ast.Name) and node.id.startswith("__")
            ):
                raise ValueError("attributes, lambdas and dunder names are not allowed")
        value = eval(compile(tree, "<eval>", "eval"), {"__builtins__": {}}, {**names, **funcs})
    except LaunchError:
        raise
    except Exception as exc:
        raise ctx.error(f"$(eval {expr.strip()}) failed: {exc}", line) from exc
    return str(value).lower() if isinstance(value, bool) else str(value)
