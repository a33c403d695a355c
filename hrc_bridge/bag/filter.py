"""``bag filter``: copy the messages for which a Python expression over ``topic, m, t`` is true.

As ``rosbag filter in.bag out.bag EXPR``: ``topic`` is the topic name, ``m`` the decoded message
and ``t`` its bag time (``hrc_bridge.msg.Time``); ``--print EXPR`` prints an expression for each
message. Messages are written raw (by :func:`rewrite.copy_bag`), in time order as rosbag's filter
does, with their connection headers unchanged. Messages are decoded only if the expressions use ``m``.
"""

from __future__ import annotations

import argparse
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hrc_bridge.msg import Time

from .decode import Decoder
from .reader import Connection, Reader
from .records import BagError
from .rewrite import copy_bag


def compile_expression(expr: str) -> tuple[Callable[[str, Any, Any], Any], bool]:
    """A function of (topic, m, t) evaluating ``expr``, and whether it needs the decoded message."""
    try:
        code = compile(expr, "<filter>", "eval")
    except SyntaxError as exc:
        raise BagError(f"invalid expression {expr!r}: {exc.msg}") from exc

    def evaluate(topic: str, m: Any, t: Any) -> Any:
        return eval(code, {"__builtins__": __builtins__}, {"topic": topic, "m": m, "t": t})

    return evaluate, "m" in code.co_names


def filter_bag(
    src: str | os.PathLike[str],
    dst: str | os.PathLike[str],
    expr: str,
    print_expr: str | None = None,
    overwrite: bool = True,
) -> tuple[int, int]:
    """Write the messages of ``src`` matching ``expr`` to ``dst``; returns (kept, total)."""
    keep, needs_m = compile_expression(expr)
    show, show_m = compile_expression(print_expr) if print_expr else (None, False)
    decoder = Decoder()
    total = 0

    def select(conn: Connection, stamp: int, data: bytes | memoryview) -> bool:
        nonlocal total
        total += 1
        m = decoder.decode(conn, data) if needs_m or show_m else None
        t = Time(stamp // 1_000_000_000, stamp % 1_000_000_000)
        try:
            if show is not None:
                print(show(conn.topic, m, t))
            return bool(keep(conn.topic, m, t))
        except Exception as exc:
            raise BagError(
                f"expression failed on {conn.topic} at {t.to_sec():.9f}: {type(exc).__name__}: {exc}"
            ) from exc

    with Reader(src) as reader:
        if Path(dst).resolve() == Path(src).resolve():
            raise BagError(f"{dst}: output must differ from the input")
        kept = copy_bag(reader, dst, select=select, overwrite=overwrite, desc="filtering", order="time")
    return kept, total


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag filter",
        description="Filter the contents of a bag with a Python expression over topic, m (the message) "
        "and t (its time), e.g. \"topic == '/tf' and m.transforms[0].header.frame_id == 'base'\".",
    )
    parser.add_argument("inbag", metavar="INBAG")
    parser.add_argument("outbag", metavar="OUTBAG")
    parser.add_argument("expression", metavar="EXPRESSION")
    parser.add_argument(
        "-p",
        "--print",
        dest="print_expr",
        metavar="PRINT-EXPRESSION",
        help="Python expression to print for each message",
    )
    args = parser.parse_args(argv)
    kept, total = filter_bag(args.inbag, args.outbag, args.expression, args.print_expr)
    print(f"{args.outbag}: kept {kept} of {total} messages")
    return 0
