"""Copying a bag into a new one: the one mechanism under filter, compress, decompress and reindex.

Messages are copied as raw bytes in file order with their connection headers verbatim (type,
md5sum, the source's ``message_definition``, callerid, latching), so nothing is re-serialized and
a type we do not know survives unchanged. The output is written to a temporary name beside the
target and renamed into place only when complete: an interrupted run never leaves half a bag
under the final name.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from pathlib import Path

from .progress import progress
from .reader import Connection, Reader
from .records import BagError
from .writer import DEFAULT_CHUNK, Writer

Select = Callable[[Connection, int, bytes | memoryview], bool]


def copy_bag(
    reader: Reader,
    out: str | os.PathLike[str],
    *,
    compression: str | None = None,
    select: Select | None = None,
    chunk_threshold: int = DEFAULT_CHUNK,
    overwrite: bool = False,
    desc: str = "copying",
    order: str = "file",
) -> int:
    """Write the selected messages of an open ``reader`` to ``out``; returns how many were written.

    ``compression`` None keeps the source's (that of its first chunk). ``order`` is the reader's:
    ``"file"`` (compress, reindex) or ``"time"`` (filter, as rosbag's).
    """
    out = Path(out)
    if compression is None:
        compression = reader.chunks[0].compression if reader.chunks else "none"
    if not out.parent.is_dir():
        raise BagError(f"{out.parent}: no such directory")
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    if tmp.exists():
        tmp.unlink()
    if out.exists() and not overwrite:
        raise BagError(f"{out}: exists already (use -f to overwrite)")
    written = 0
    mapping: dict[int, Connection] = {}
    try:
        with Writer(tmp, compression=compression, chunk_threshold=chunk_threshold) as writer:
            bar = progress(reader.message_count, desc)
            for conn, stamp, data in reader.messages(order=order):
                bar.update(1)
                if select is not None and not select(conn, stamp, data):
                    continue
                dst = mapping.get(conn.id)
                if dst is None:
                    dst = mapping[conn.id] = writer.add_connection(
                        conn.topic,
                        conn.type,
                        md5sum=conn.md5sum,
                        definition=conn.definition,
                        header=conn.header or None,
                    )
                writer.write(dst, stamp, data)
                written += 1
            bar.close()
        os.replace(tmp, out)
    finally:
        if tmp.exists():
            tmp.unlink()
    return written


def warn(verb: str, message: str) -> None:
    print(f"hrc-bridge bag {verb}: {message}", file=sys.stderr)
