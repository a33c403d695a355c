"""``bag compress`` / ``bag decompress``: rewrite bags with bz2, LZ4 or no chunk compression.

As ``rosbag compress``: in place after a backup to ``NAME.orig.bag`` (or into ``--output-dir``),
bz2 by default, ``--lz4`` for LZ4. Our LZ4 frames are the layout ``roslz4`` reads, so the result
opens in real ROS 1 (rosbags' own LZ4 output does not). Bags already in the wanted compression are
left alone.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from .reader import Reader
from .records import BagError
from .rewrite import copy_bag, warn


def recompress(
    path: str | os.PathLike[str],
    compression: str,
    out: str | os.PathLike[str] | None = None,
    *,
    force: bool = False,
) -> tuple[Path, int] | None:
    """Rewrite ``path`` with ``compression`` ("none", "bz2", "lz4"); None when nothing to do."""
    src = Path(path)
    dst = Path(out) if out is not None else src
    with Reader(src) as reader:
        if all(c.compression == compression for c in reader.chunks) and dst.resolve() == src.resolve():
            return None
        if dst.resolve() == src.resolve():
            backup = src.with_name(src.name.removesuffix(".bag") + ".orig.bag")
            if backup.exists() and not force:
                raise BagError(f"{backup}: backup exists already (use -f to overwrite)")
            os.replace(src, backup)
        n = copy_bag(
            reader, dst, compression=compression, overwrite=force, desc=f"compressing ({compression})"
        )
        return dst, n


def _run(argv: list[str], verb: str) -> int:
    parser = argparse.ArgumentParser(
        prog=f"hrc-bridge bag {verb}",
        description=(
            "Compress bags (bz2 by default, as rosbag)." if verb == "compress" else "Decompress bags."
        )
        + " Bags are rewritten in place after a backup to NAME.orig.bag, unless --output-dir is given.",
    )
    parser.add_argument("bags", nargs="+", metavar="BAGFILE")
    parser.add_argument("--output-dir", type=Path, help="write to this directory instead of in place")
    parser.add_argument("-f", "--force", action="store_true", help="overwrite existing outputs and backups")
    parser.add_argument("-q", "--quiet", action="store_true", help="suppress noncritical messages")
    if verb == "compress":
        kind = parser.add_mutually_exclusive_group()
        kind.add_argument(
            "-j", "--bz2", dest="lz4", action="store_false", help="use bz2 compression (default)"
        )
        kind.add_argument("--lz4", action="store_true", help="use LZ4 compression")
        parser.set_defaults(lz4=False)
    args = parser.parse_args(argv)
    compression = ("lz4" if args.lz4 else "bz2") if verb == "compress" else "none"
    status = 0
    for name in args.bags:
        path = Path(name)
        out = args.output_dir / path.name if args.output_dir else None
        try:
            done = recompress(path, compression, out, force=args.force)
        except BagError as exc:
            warn(verb, str(exc))
            status = 1
            continue
        if not args.quiet:
            print(
                f"{path}: already {compression}"
                if done is None
                else f"{path}: {done[1]} messages -> {done[0]}"
            )
    return status


def compress_main(argv: list[str]) -> int:
    return _run(argv, "compress")


def decompress_main(argv: list[str]) -> int:
    return _run(argv, "decompress")
