"""Writing ROS 1 bags that real ROS 1 reads: ``rosbags.rosbag1.Writer`` with three fixes.

1. LZ4 chunks use the one frame layout ``roslz4`` accepts (independent blocks, content checksum,
   no content size). rosbags' default LZ4 frames make Debian's ``rosbag`` raise "malformed data to
   decompress" and the C++ ``rosbag play`` log ROSLZ4_DATA_ERROR.
2. ``message_definition`` defaults to genmsg's full text (``hrc_bridge.msg.full_text``), byte for
   byte, so ``rosbag check`` sees no migration; a connection may also carry a foreign definition
   unchanged (the publisher's, or the source bag's).
3. Each finished chunk is flushed to the OS at once, and :meth:`Writer.flush` closes the current
   chunk on demand (the recorder does it on a timer), so a recorder killed with SIGKILL leaves a
   ``.active`` file from which ``reindex`` recovers every chunk but the one being filled.

Connection headers are laid out like the C++ recorder's (``callerid, latching, md5sum,
message_definition, topic, type``) when a callerid is given, and like Python ``Bag.write``
(``topic, type, md5sum, message_definition``) otherwise.
"""

from __future__ import annotations

import os
import struct
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from rosbags.interfaces import Connection as RosbagsConnection
from rosbags.interfaces import ConnectionExtRosbag1, MessageDefinition, MessageDefinitionFormat
from rosbags.rosbag1 import Writer as RosbagsWriter
from rosbags.rosbag1 import WriterError

from hrc_bridge import msg as hmsg

from .reader import Connection
from .records import COMPRESSORS, U32, BagWriteError

_MSG_HDR = struct.Struct("<I I5sI I3sB I5sII")  # header len, conn field, op field, time field
DEFAULT_CHUNK = 768 * 1024  # the C++ recorder's default chunk threshold


def _field(name: str, value: bytes) -> bytes:
    kv = name.encode() + b"=" + value
    return U32.pack(len(kv)) + kv


class Writer(RosbagsWriter):
    """Write a bag; use as a context manager.

    ``Writer(path, compression="lz4", chunk_threshold=768 * 1024)``; ``add_connection`` returns a
    :class:`Connection`; ``write(conn, stamp_ns, raw_bytes)``. ``overwrite=True`` replaces an
    existing file (rosbags refuses to).
    """

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        compression: str = "none",
        chunk_threshold: int = DEFAULT_CHUNK,
        overwrite: bool = False,
    ) -> None:
        path = Path(path)
        if overwrite and path.exists():
            path.unlink()
        try:
            super().__init__(path)
        except WriterError as exc:
            raise BagWriteError(f"{path}: {exc}") from exc
        if compression not in COMPRESSORS:
            raise BagWriteError(f"{path}: unknown compression {compression!r} (none, bz2, lz4)")
        self.compression_format = compression
        self.compressor = COMPRESSORS[compression]
        self.chunk_threshold = chunk_threshold
        self.ours: list[Connection] = []
        self._rb: dict[int, RosbagsConnection] = {}
        self.message_count = 0

    def open(self) -> None:
        try:
            super().open()
        except (WriterError, OSError) as exc:
            raise BagWriteError(f"{self.path}: cannot create: {exc}") from exc

    def add_connection(  # type: ignore[override]
        self,
        topic: str,
        msgtype: str,
        *,
        md5sum: str | None = None,
        definition: str | None = None,
        callerid: str | None = None,
        latching: bool = False,
        header: Mapping[str, bytes | str] | None = None,
        **_rosbags: Any,
    ) -> Connection:
        """Add a connection; type in ROS 1 spelling (``pkg/Type``; ``pkg/msg/Type`` also works).

        Without ``md5sum``/``definition`` they come from the bundled definitions
        (``hrc_bridge.msg``). ``header`` gives the full connection header to store verbatim (a
        source bag's, or a subscriber's); topic, type and md5sum still win.
        """
        if not self.bio:
            raise BagWriteError(f"{self.path}: bag is not open")
        msgtype = _ros1_name(msgtype)
        if md5sum is None or definition is None:
            try:
                md5sum = md5sum or hmsg.md5sum(msgtype)
                definition = hmsg.full_text(msgtype) if definition is None else definition
            except ValueError as exc:  # a type we do not ship: the caller must say what it is
                raise BagWriteError(
                    f"{self.path}: {exc}; pass md5sum= and definition= for {msgtype}") from exc
        fields: dict[str, bytes] = {}
        if header:
            fields.update({k: v.encode() if isinstance(v, str) else bytes(v) for k, v in header.items()})
        else:
            fields["message_definition"] = definition.encode()
            if callerid is not None:
                fields["callerid"] = callerid.encode()
                fields["latching"] = b"1" if latching else b"0"
        fields["topic"] = topic.encode()
        fields["type"] = msgtype.encode()
        fields["md5sum"] = md5sum.encode()
        fields.setdefault("message_definition", definition.encode())
        if callerid is not None and "callerid" not in fields:
            fields["callerid"] = callerid.encode()
        if "latching" in fields:
            latching = fields["latching"].strip() not in (b"", b"0")
        if "callerid" in fields:
            callerid = fields["callerid"].decode("utf-8", "replace")
        if callerid is not None:
            order = sorted(fields)  # the C++ recorder's std::map order
        else:
            order = ["topic", "type", "md5sum", "message_definition"]
            order += sorted(k for k in fields if k not in order)
        fields = {k: fields[k] for k in order}
        conn = Connection(
            len(self.ours),
            topic,
            msgtype,
            md5sum,
            fields["message_definition"].decode("utf-8", "replace"),
            callerid,
            bool(latching),
            fields,
        )
        rb = RosbagsConnection(
            conn.id,
            topic,
            conn.msgtype,
            MessageDefinition(MessageDefinitionFormat.MSG, conn.definition),
            md5sum,
            -1,
            ConnectionExtRosbag1(callerid, int(latching) if callerid is not None else None),
            self,
        )
        self.ours.append(conn)
        self.connections.append(rb)
        self._rb[conn.id] = rb
        self.write_connection(rb, self.chunks[-1].data)
        return conn

    # rosbags declares it a staticmethod but calls it on the instance; ours needs the instance's headers
    def write_connection(self, connection: RosbagsConnection, bio: Any) -> None:  # type: ignore[override]
        """Write a connection record with the exact header fields of our connection."""
        fields = self.ours[connection.id].header
        rec = (
            _field("conn", U32.pack(connection.id)) + _field("op", b"\x07") + _field("topic", fields["topic"])
        )
        data = b"".join(_field(k, v) for k, v in fields.items())
        bio.write(U32.pack(len(rec)) + rec + U32.pack(len(data)) + data)

    def write(
        self, connection: Connection | RosbagsConnection, timestamp: int, data: bytes | memoryview
    ) -> None:
        """Append one message (stamp in ns, raw serialized bytes) to the current chunk."""
        if not self.bio:
            raise BagWriteError(f"{self.path}: bag is not open")
        cid = connection.id
        if self._rb.get(cid) is None or (
            self.ours[cid] is not connection and self._rb[cid] is not connection
        ):
            raise BagWriteError(f"{self.path}: connection {cid} was not added to this bag")
        chunk = self.chunks[-1]
        buf = chunk.data
        pos = buf.tell()
        chunk.connections[cid].append((timestamp, pos))
        if timestamp < chunk.start:
            chunk.start = timestamp
        if timestamp > chunk.end:
            chunk.end = timestamp
        sec, nsec = divmod(timestamp, 1_000_000_000)
        buf.write(_MSG_HDR.pack(38, 9, b"conn=", cid, 4, b"op=", 2, 13, b"time=", sec, nsec))
        buf.write(U32.pack(len(data)))
        buf.write(data)
        self.message_count += 1
        if buf.tell() > self.chunk_threshold:
            self.write_chunk(chunk)

    def write_chunk(self, chunk: Any) -> None:
        """Write a finished chunk and its index, then hand it to the OS (crash safety)."""
        super().write_chunk(chunk)
        if chunk.pos != -1:
            # only the counts are needed at close(): drop the per-message index of this chunk
            chunk.connections = {cid: range(len(items)) for cid, items in chunk.connections.items()}
            assert self.bio
            self.bio.flush()

    def flush(self) -> None:
        """Close the current chunk now if it holds anything (so little is lost on a crash)."""
        if self.bio and self.chunks[-1].data.tell() > 0 and self.chunks[-1].connections:
            self.write_chunk(self.chunks[-1])

    @property
    def bytes_written(self) -> int:
        """Size of the file so far plus the chunk being filled."""
        if not self.bio:
            return 0
        return self.bio.tell() + self.chunks[-1].data.tell()

    def close(self) -> None:
        if not self.bio:
            return
        last = self.chunks[-1]
        if not last.connections:  # only connection records: the index at the end has them anyway
            last.data.seek(0)
            last.data.truncate()
        try:
            super().close()
        except OSError as exc:
            raise BagWriteError(f"{self.path}: cannot finish writing: {exc}") from exc


def _ros1_name(msgtype: str) -> str:
    parts = msgtype.split("/")
    if len(parts) == 3 and parts[1] in ("msg", "srv"):
        return f"{parts[0]}/{parts[2]}"
    return msgtype
