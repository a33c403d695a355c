"""ROS 1 bags: read, write, record, play, inspect and repair, compatible with real ROS 1.

Two layers, both on ``rosbags.rosbag1``:

* ``Reader`` / ``Writer``: raw access in rosbags' style (connections, nanosecond stamps, bytes),
  with the fixes real ROS 1 needs (LZ4 frames roslz4 reads, byte-exact definitions, C++-recorder
  connection headers) and robust reading of damaged and unindexed bags (``recover=True``);
* ``Bag``: the ``rosbag.Bag`` API users of ROS 1 know (``read_messages``, ``write``,
  ``get_message_count``, ``get_type_and_topic_info``, ...), with decoded message objects.

The command line (``hrc-bridge bag info|play|record|filter|check|reindex|compress|decompress|
echo|export``) is in :mod:`hrc_bridge.bag.cli`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Iterable, Iterator, Mapping
from typing import Any, NamedTuple

from hrc_bridge import msg as hmsg

from .decode import Decoder
from .info import topic_frequencies
from .reader import ChunkInfo, Connection, Reader, TopicInfo
from .records import BagError, BagReadError, BagWriteError
from .writer import DEFAULT_CHUNK, Writer

__all__ = [
    "Bag",
    "BagError",
    "BagMessage",
    "BagReadError",
    "BagWriteError",
    "ChunkInfo",
    "Connection",
    "Decoder",
    "Reader",
    "TopicInfo",
    "Writer",
]


class BagMessage(NamedTuple):
    """What ``Bag.read_messages`` yields, as rosbag's (plus the connection header on request)."""

    topic: str
    message: Any
    timestamp: Any


class TopicTuple(NamedTuple):
    msg_type: str
    message_count: int
    connections: int
    frequency: float | None


class TypesAndTopicsTuple(NamedTuple):
    msg_types: dict[str, str]
    topics: dict[str, TopicTuple]


def _ns(t: Any) -> int:
    """Nanoseconds of a stamp given as ns (int), a ``Time`` or seconds (float)."""
    if isinstance(t, int):
        return t
    if hasattr(t, "to_nsec"):
        return int(t.to_nsec())
    return round(float(t) * 1e9)


class Bag:
    """``rosbag.Bag`` work-alike: ``Bag(path)`` reads, ``Bag(path, "w", compression="lz4")`` writes.

    Message stamps are ``hrc_bridge.msg.Time``; ``read_messages(raw=True)`` gives rosbag's
    ``(datatype, data, md5sum, position, pytype)`` tuples instead of messages.
    """

    def __init__(
        self,
        f: str | os.PathLike[str],
        mode: str = "r",
        compression: str = "none",
        chunk_threshold: int = DEFAULT_CHUNK,
        allow_unindexed: bool = False,
    ) -> None:
        self.filename = os.fspath(f)
        self.mode = mode
        self._decoder = Decoder(views=False)  # uint8[] as bytes, as genpy
        self._reader: Reader | None = None
        self._writer: Writer | None = None
        self._conns: dict[tuple[str, str, str, tuple[tuple[str, bytes], ...]], Connection] = {}
        if mode == "r":
            self._reader = Reader(f, recover=allow_unindexed)
            self._reader.open()
        elif mode == "w":
            self._writer = Writer(f, compression=compression, chunk_threshold=chunk_threshold, overwrite=True)
            self._writer.open()
        else:
            raise ValueError(f"mode must be 'r' or 'w', not {mode!r} (appending is not supported)")

    def __enter__(self) -> Bag:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        if self._reader is not None:
            self._reader.close()
        if self._writer is not None:
            self._writer.close()

    @property
    def reader(self) -> Reader:
        if self._reader is None:
            raise BagError(f"{self.filename}: bag is open for writing")
        return self._reader

    @property
    def size(self) -> int:
        return self._writer.bytes_written if self._writer is not None else self.reader.size

    # reading --------------------------------------------------------------------------------
    def read_messages(
        self,
        topics: str | Iterable[str] | None = None,
        start_time: Any = None,
        end_time: Any = None,
        raw: bool = False,
        return_connection_header: bool = False,
    ) -> Iterator[Any]:
        """Messages in time order; ``end_time`` is inclusive, as in rosbag."""
        if isinstance(topics, str):
            topics = [topics]
        start = None if start_time is None else _ns(start_time)
        stop = None if end_time is None else _ns(end_time) + 1  # the reader's stop is exclusive
        for conn, stamp, data in self.reader.messages(topics=topics, start=start, stop=stop):
            t = hmsg.Time(stamp // 1_000_000_000, stamp % 1_000_000_000)
            if raw:
                # bytes, as rosbag hands out (the Reader gives views of big messages)
                msg: Any = (conn.type, bytes(data), conn.md5sum, stamp, self._pytype(conn))
            else:
                msg = self._decoder.decode(conn, data)
            if return_connection_header:
                header = {k: v.decode("utf-8", "replace") for k, v in conn.header.items()}
                yield (conn.topic, msg, t, header)
            else:
                yield BagMessage(conn.topic, msg, t)

    def _pytype(self, conn: Connection) -> Any:
        try:
            return self._decoder.message_class(conn)
        except BagError:
            return hmsg.any_msg_class(conn.type, conn.md5sum, conn.definition)

    def get_message_count(self, topic_filters: str | Iterable[str] | None = None) -> int:
        if topic_filters is None:
            return self.reader.message_count
        wanted = {topic_filters} if isinstance(topic_filters, str) else set(topic_filters)
        return sum(info.count for topic, info in self.reader.topics.items() if topic in wanted)

    def get_start_time(self) -> float:
        if not self.reader.chunks:
            raise BagError(f"{self.filename}: bag is empty")
        return self.reader.start_time / 1e9

    def get_end_time(self) -> float:
        if not self.reader.chunks:
            raise BagError(f"{self.filename}: bag is empty")
        return self.reader.end_time / 1e9

    def get_type_and_topic_info(
        self, topic_filters: str | Iterable[str] | None = None
    ) -> TypesAndTopicsTuple:
        wanted = (
            None
            if topic_filters is None
            else ({topic_filters} if isinstance(topic_filters, str) else set(topic_filters))
        )
        types: dict[str, str] = {}
        for conn in self.reader.connections:
            types.setdefault(conn.type, conn.md5sum)
        freqs = topic_frequencies(self.reader)
        topics = {
            topic: TopicTuple(info.type, info.count, len(info.connections), freqs.get(topic))
            for topic, info in self.reader.topics.items()
            if wanted is None or topic in wanted
        }
        return TypesAndTopicsTuple(types, topics)

    # writing --------------------------------------------------------------------------------
    def write(
        self,
        topic: str,
        msg: Any,
        t: Any = None,
        raw: bool = False,
        connection_header: Mapping[str, str] | None = None,
    ) -> None:
        """Write a message (or, with ``raw``, a ``(datatype, data, md5sum, pos, pytype)`` tuple)."""
        if self._writer is None:
            raise BagError(f"{self.filename}: bag is open for reading")
        if raw:
            msg_type, data, md5, _, pytype = msg
            definition = getattr(pytype, "_full_text", None)
        else:
            msg_type, md5, definition = msg._type, msg._md5sum, getattr(msg, "_full_text", None)
            data = hmsg.serialize(msg)
        header = tuple(sorted((k, str(v).encode()) for k, v in (connection_header or {}).items()))
        key = (topic, msg_type, md5, header)
        conn = self._conns.get(key)
        if conn is None:
            conn = self._conns[key] = self._writer.add_connection(
                topic, msg_type, md5sum=md5, definition=definition, header=dict(header) or None
            )
        stamp = _ns(t) if t is not None else time.time_ns()
        self._writer.write(conn, stamp, data)
