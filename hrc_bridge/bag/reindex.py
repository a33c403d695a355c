"""``bag reindex``: rebuild unindexed (``.active``) and damaged bags from their intact chunks.

The bag is scanned record by record (:class:`Reader` with ``recover=True``): every chunk that
decompresses and parses is kept, with its messages and connection records; a damaged chunk is
skipped (its loss reported), and a chunk cut off at the end of an uncompressed recording keeps its
complete messages. As ``rosbag reindex``, a bag is rewritten in place after a backup to
``NAME.orig.bag``; ``NAME.bag.active`` (a recorder that died) becomes ``NAME.bag`` beside it.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

from .reader import Reader
from .records import BagError
from .rewrite import copy_bag, warn


def target_for(path: Path, output_dir: Path | None) -> Path:
    name = path.name.removesuffix(".active") if path.name.endswith(".bag.active") else path.name
    return (output_dir or path.parent) / name


def reindex(
    path: str | os.PathLike[str], out: str | os.PathLike[str] | None = None, *, force: bool = False
) -> tuple[Path, int, list[str]]:
    """Rebuild ``path`` into ``out`` (default: as ``rosbag reindex``, see the module docstring).

    Returns (output path, messages recovered, problems met).
    """
    src = Path(path)
    dst = Path(out) if out is not None else target_for(src, None)
    with Reader(src, scan=True) as reader:
        if dst.resolve() == src.resolve():
            backup = src.with_name(src.name.removesuffix(".bag") + ".orig.bag")
            if backup.exists() and not force:
                raise BagError(f"{backup}: backup exists already (use -f to overwrite)")
            os.replace(src, backup)
            src = backup
        n = copy_bag(reader, dst, overwrite=force or dst == src, desc="reindexing")
        return dst, n, list(reader.problems)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(
        prog="hrc-bridge bag reindex",
        description="Reindex unindexed (NAME.bag.active) or damaged bags. A bag is rewritten in place "
        "after a backup to NAME.orig.bag; NAME.bag.active becomes NAME.bag.",
    )
    parser.add_argument("bags", nargs="+", metavar="BAGFILE")
    parser.add_argument("--output-dir", type=Path, help="write the reindexed bags to this directory")
    parser.add_argument("-f", "--force", action="store_true", help="overwrite existing output and backups")
    parser.add_argument("-q", "--quiet", action="store_true", help="suppress noncritical messages")
    args = parser.parse_args(argv)
    status = 0
    for name in args.bags:
        path = Path(name)
        try:
            dst, n, problems = reindex(path, target_for(path, args.output_dir), force=args.force)
        except BagError as exc:
            warn("reindex", str(exc))
            status = 1
            continue
        for problem in problems:
            if not problem.startswith("bag is unindexed"):  # expected for .active files: not news
                warn("reindex", f"{path}: {problem}")
        if not args.quiet:
            print(f"{path}: {n} messages reindexed into {dst}")
    return status
