"""Reading ROS 1 bags (format 2.0): everything real ROS 1 writes, damaged bags included.

The reader follows ``rosbags.rosbag1.Reader`` (same record layer, same ``messages()`` triple of
connection, nanosecond stamp and raw bytes) and adds what users of real bags need:

* connections carry their full ROS 1 header (type as ``pkg/Type``, md5sum, the exact
  ``message_definition``, callerid, latching), so a player republishes them unchanged;
* ``recover=True`` reads unindexed (``.active``) and damaged bags by scanning the chunks, keeping
  every chunk that is intact and listing what was lost in ``problems``;
* every length is checked against the file before it is used, so bad input is a one-line
  :class:`BagError` naming the file, never a crash, hang or huge allocation;
* zero-copy reads of big messages: the file is memory-mapped, so the data of an uncompressed
  chunk is never read into a buffer first, and messages of :data:`VIEW_BYTES` or more (images,
  point clouds) come out as read-only ``memoryview`` slices of the mapping or of the decompressed
  chunk instead of copies (``bytes(data)`` makes one; smaller messages are ``bytes``). A view stays
  valid after the reader is closed (the mapping lives as long as its last view). As with any
  memory-mapped file, truncating the bag while it is being read is not supported (the OS then
  faults on the lost pages); bags are replaced by rename, never truncated, by every tool here.

Read order: ``order="time"`` (default) yields messages sorted by stamp over the whole bag, ties in
file order -- the order of the C++ ``rosbag play`` and of rosbags. (Python ``rosbag`` heap-merges
per-chunk-sorted indexes instead, so a connection whose stamps go backwards across chunks comes out
in file order there.) ``order="file"`` yields them as stored, which ``filter``/``compress`` use to
keep a bag's layout.
"""

from __future__ import annotations

import mmap
import os
import re
import struct
from collections import OrderedDict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rosbags.typesys.msg import normalize_msgtype

from .records import (
    MAGIC,
    U32,
    BagError,
    BagReadError,
    Op,
    RecordError,
    decompress,
    get_str,
    get_time,
    get_u32,
    get_u64,
    op_of,
    parse_header,
    read_record,
)

_IDX = struct.Struct("<IIi")  # sec, nsec, offset (offset is < 2**31 for any chunk we accept)
_HDR_FIRST = 4096 + 13  # first record after the padded bag header in files we write
# messages of at least this many bytes are handed out as memoryviews, not copied
VIEW_BYTES = 64 * 1024
_CACHE_CHUNKS = 8  # decompressed chunks kept for time-ordered reads
_CACHE_BYTES = 64 << 20


@dataclass(frozen=True, eq=False)
class Connection:
    """One connection of a bag: a topic as published by one publisher (ROS 1 ``ConnectionInfo``)."""

    id: int
    topic: str
    type: str
    md5sum: str
    definition: str
    callerid: str | None = None
    latching: bool = False
    header: dict[str, bytes] = field(default_factory=dict, repr=False)

    @property
    def msgtype(self) -> str:
        """The type in rosbags' normalized spelling (``pkg/msg/Type``)."""
        try:
            return normalize_msgtype(self.type)
        except Exception:  # rosbags rejects names it cannot normalize; keep ours then
            return self.type


@dataclass
class ChunkInfo:
    """A chunk: where it is, its compression and sizes, its time range and per-connection index."""

    pos: int
    compression: str
    size: int  # uncompressed
    data_pos: int
    data_len: int  # compressed
    start: int  # ns
    end: int  # ns
    counts: dict[int, int]
    # (time ns, offset in the uncompressed chunk, connection id), in file order
    entries: list[tuple[int, int, int]] = field(default_factory=list, repr=False)


@dataclass(frozen=True)
class TopicInfo:
    """Summary of one topic: its type and md5 (of the first connection), count and connections."""

    type: str
    md5sum: str
    count: int
    connections: list[Connection]


def _connection_from(conn_id: int, topic: str, fields: dict[str, bytes]) -> Connection:
    typ = get_str(fields, "type")
    md5 = get_str(fields, "md5sum")
    definition = fields.get("message_definition", b"").decode("utf-8", "replace")
    callerid = fields["callerid"].decode("utf-8", "replace") if "callerid" in fields else None
    latching = fields.get("latching", b"0").strip() not in (b"", b"0")
    topic = get_str(fields, "topic") if "topic" in fields else topic
    return Connection(conn_id, topic, typ, md5, definition, callerid, latching, dict(fields))


class Reader:
    """Read a ROS 1 bag; use as a context manager.

    ``Reader(path)`` refuses unindexed or damaged bags with a BagError (like ``rosbag``);
    ``Reader(path, recover=True)`` reads whatever is intact and lists the rest in ``problems``;
    ``scan=True`` ignores the index and rebuilds it from the chunks (what reindex does).
    """

    def __init__(self, path: str | os.PathLike[str], *, recover: bool = False, scan: bool = False) -> None:
        self.path = Path(path)
        self.recover = recover or scan
        self.scan = scan  # ignore the index, rebuild it from the chunks (reindex)
        self.version = "2.0"
        self.size = 0
        self.indexed = False
        self.connections: list[Connection] = []
        self.chunks: list[ChunkInfo] = []
        self.problems: list[str] = []
        self._by_id: dict[int, Connection] = {}
        self._f: Any = None
        self._map: mmap.mmap | None = None  # the whole file, read-only (None: plain reads)
        # decompressed chunks, most recent last: time order over overlapping chunks (stamps going
        # backwards, interleaved publishers) revisits a few chunks, which must not be re-read each time
        self._cache: OrderedDict[int, bytes] = OrderedDict()

    # context management -------------------------------------------------------------------
    def __enter__(self) -> Reader:
        self.open()
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def open(self) -> None:
        """Open the file and read its index (or, with ``recover``, scan its chunks)."""
        try:
            self._f = open(self.path, "rb")
        except FileNotFoundError as exc:
            raise BagReadError(f"{self.path}: no such file") from exc
        except IsADirectoryError as exc:
            raise BagReadError(f"{self.path}: is a directory, not a bag file") from exc
        except OSError as exc:
            raise BagReadError(f"{self.path}: cannot open: {exc.strerror}") from exc
        try:
            self._open()
        except BaseException:
            self.close()
            raise

    def close(self) -> None:
        if self._map is not None:
            try:
                self._map.close()
            except BufferError:  # message views are still held: the mapping goes with the last one
                pass
            self._map = None
        if self._f is not None:
            self._f.close()
            self._f = None
        self._cache.clear()

    def _source(self) -> Any:
        """What records are read from: the mapping (no system call per record) or the file."""
        return self._map if self._map is not None else self._f

    def _err(self, problem: str) -> BagError:
        return BagReadError(f"{self.path}: {problem}")

    def _open(self) -> None:
        f = self._f
        self.size = os.fstat(f.fileno()).st_size
        if self.size == 0:
            raise self._err("file is empty, not a bag")
        try:
            self._map = mmap.mmap(f.fileno(), self.size, access=mmap.ACCESS_READ)
        except (OSError, ValueError):  # not mappable (a special file, some FUSE mounts): plain reads
            self._map = None
        magic = f.read(13)
        if magic != MAGIC:
            m = re.match(rb"#ROSBAG V(\d+)\.(\d+)", magic)
            if m:
                raise self._err(f"bag format {m[1].decode()}.{m[2].decode()} is not supported (only 2.0)")
            raise self._err("not a bag file (no '#ROSBAG V2.0' magic)")
        try:
            fields, data_pos, dlen, _ = read_record(f, 13, self.size, with_data=False)
            if op_of(fields) != Op.BAGHEADER:
                raise RecordError("first record is not a bag header")
            index_pos = get_u64(fields, "index_pos")
            conn_count = get_u32(fields, "conn_count")
            chunk_count = get_u32(fields, "chunk_count")
            if fields.get("encryptor"):
                raise RecordError(
                    f"encrypted bags ({fields['encryptor'].decode(errors='replace')}) are not supported"
                )
        except RecordError as exc:
            if not self.recover:
                raise self._err(f"bag header is damaged: {exc}") from exc
            self.problems.append(f"bag header is damaged: {exc}")
            self._scan(_HDR_FIRST)
            return
        first = data_pos + dlen
        if self.scan:
            self._scan(first)
            return
        if index_pos == 0:
            if chunk_count == 0 and conn_count == 0 and self.size <= first:
                self.indexed = True  # a closed empty bag: nothing to read
                return
            if not self.recover:
                raise self._err("bag unindexed (recording did not finish); run 'hrc-bridge bag reindex'")
            self.problems.append("bag is unindexed (recording did not finish)")
            self._scan(first)
            return
        try:
            self._read_index(index_pos, conn_count, chunk_count)
            self.indexed = True
        except RecordError as exc:
            if not self.recover:
                raise self._err(f"bag index is damaged: {exc}; run 'hrc-bridge bag reindex'") from exc
            self.problems.append(f"bag index is damaged ({exc}); scanned the chunks instead")
            self.connections, self.chunks, self._by_id = [], [], {}
            self._scan(first)

    # indexed bags -------------------------------------------------------------------------
    def _read_index(self, index_pos: int, conn_count: int, chunk_count: int) -> None:
        f, size = self._source(), self.size
        if index_pos > size or (index_pos == size and conn_count + chunk_count):
            raise RecordError(f"index position {index_pos} is past the end of the file ({size})")
        # each record takes at least 8 bytes: bound the counts before looping over them
        if (conn_count + chunk_count) * 8 > size - index_pos:
            raise RecordError(f"{conn_count} connections and {chunk_count} chunks cannot fit in the index")
        pos = index_pos
        for _ in range(conn_count):
            fields, data_pos, dlen, data = read_record(f, pos, size)
            if op_of(fields) != Op.CONNECTION:
                raise RecordError(f"expected a connection record at offset {pos}")
            conn = _connection_from(get_u32(fields, "conn"), get_str(fields, "topic"), parse_header(data))
            self._add_connection(conn)
            pos = data_pos + dlen
        for _ in range(chunk_count):
            fields, data_pos, dlen, data = read_record(f, pos, size)
            if op_of(fields) != Op.CHUNK_INFO:
                raise RecordError(f"expected a chunk info record at offset {pos}")
            if get_u32(fields, "ver") != 1:
                raise RecordError(f"chunk info version {get_u32(fields, 'ver')} at offset {pos}")
            count = get_u32(fields, "count")
            if dlen != count * 8:
                raise RecordError(f"chunk info at offset {pos} has {dlen} bytes for {count} connections")
            counts = dict(struct.iter_unpack("<II", data))
            self.chunks.append(
                ChunkInfo(
                    get_u64(fields, "chunk_pos"),
                    "",
                    0,
                    0,
                    0,
                    get_time(fields, "start_time"),
                    get_time(fields, "end_time"),
                    counts,
                )
            )
            pos = data_pos + dlen
        for chunk in self.chunks:
            self._read_chunk_index(chunk)

    def _read_chunk_index(self, chunk: ChunkInfo) -> None:
        f, size = self._source(), self.size
        fields, data_pos, dlen, _ = read_record(f, chunk.pos, size, with_data=False)
        if op_of(fields) != Op.CHUNK:
            raise RecordError(f"expected a chunk at offset {chunk.pos}")
        chunk.compression = get_str(fields, "compression")
        chunk.size = get_u32(fields, "size")
        chunk.data_pos, chunk.data_len = data_pos, dlen
        pos = data_pos + dlen
        entries: list[tuple[int, int, int]] = []
        for _ in range(len(chunk.counts)):
            ifields, idata_pos, idlen, idata = read_record(f, pos, size)
            if op_of(ifields) != Op.IDXDATA:
                raise RecordError(f"expected index data at offset {pos}")
            if get_u32(ifields, "ver") != 1:
                raise RecordError(f"index data version {get_u32(ifields, 'ver')} at offset {pos}")
            conn = get_u32(ifields, "conn")
            count = get_u32(ifields, "count")
            if idlen != count * 12 or chunk.counts.get(conn) != count:
                raise RecordError(f"index data at offset {pos} disagrees with its chunk info")
            if conn not in self._by_id:
                raise RecordError(f"index data at offset {pos} names unknown connection {conn}")
            entries.extend((s * 1_000_000_000 + ns, off, conn) for s, ns, off in _IDX.iter_unpack(idata))
            pos = idata_pos + idlen
        entries.sort(key=lambda e: e[1])
        chunk.entries = entries

    def _add_connection(self, conn: Connection) -> None:
        if conn.id not in self._by_id:
            self._by_id[conn.id] = conn
            self.connections.append(conn)

    # unindexed / damaged bags -------------------------------------------------------------
    def _scan(self, pos: int) -> None:
        """Walk the records from ``pos``, rebuilding the index from the chunks' own contents."""
        f, size = self._source(), self.size
        while pos < size:
            try:
                fields, data_pos, dlen, _ = read_record(f, pos, size, with_data=False)
                op = op_of(fields)
            except RecordError as exc:
                self._scan_cut_chunk(pos)
                self.problems.append(f"stopped at offset {pos}: {exc}")
                break
            nxt = data_pos + dlen
            if op == Op.CHUNK:
                try:
                    chunk = ChunkInfo(
                        pos, get_str(fields, "compression"), get_u32(fields, "size"), data_pos, dlen, 0, 0, {}
                    )
                    f.seek(data_pos)
                    raw = decompress(chunk.compression, f.read(dlen), chunk.size)
                except RecordError as exc:
                    self.problems.append(f"chunk at offset {pos} skipped: {exc}")
                    pos = nxt
                    continue
                self._index_chunk(chunk, raw)
            elif op == Op.CONNECTION:
                try:
                    f.seek(data_pos)
                    conn = _connection_from(
                        get_u32(fields, "conn"), get_str(fields, "topic"), parse_header(f.read(dlen))
                    )
                    self._add_connection(conn)
                except RecordError as exc:
                    self.problems.append(f"connection record at offset {pos} skipped: {exc}")
            elif op not in (Op.IDXDATA, Op.CHUNK_INFO, Op.BAGHEADER):
                self.problems.append(f"stopped at offset {pos}: unexpected record op {op}")
                break
            pos = nxt

    def _scan_cut_chunk(self, pos: int) -> None:
        """Keep the complete messages of an uncompressed chunk cut off by the end of the file."""
        f, size = self._source(), self.size
        try:
            f.seek(pos)
            (hlen,) = U32.unpack(f.read(4))
            if hlen > size - pos - 8:
                return
            fields = parse_header(f.read(hlen))
            if op_of(fields) != Op.CHUNK or get_str(fields, "compression") != "none":
                return
            f.seek(pos + 8 + hlen)
            raw = f.read(size - pos - 8 - hlen)
            self._index_chunk(
                ChunkInfo(pos, "none", len(raw), pos + 8 + hlen, len(raw), 0, 0, {}), raw, cut=True
            )
        except (RecordError, struct.error):
            return

    def _index_chunk(self, chunk: ChunkInfo, raw: bytes, cut: bool = False) -> None:
        """Index the records of one decompressed chunk; keep it if it holds any message."""
        pos, end = 0, len(raw)
        entries: list[tuple[int, int, int]] = []
        while pos < end:
            try:
                if pos + 4 > end:
                    raise RecordError("record cut off")
                (hlen,) = U32.unpack_from(raw, pos)
                if hlen > end - pos - 8:
                    raise RecordError("record header overruns the chunk")
                fields = parse_header(memoryview(raw)[pos + 4 : pos + 4 + hlen])
                (dlen,) = U32.unpack_from(raw, pos + 4 + hlen)
                dpos = pos + 8 + hlen
                if dlen > end - dpos:
                    raise RecordError("record data overruns the chunk")
                op = op_of(fields)
                if op == Op.CONNECTION:
                    self._add_connection(
                        _connection_from(
                            get_u32(fields, "conn"),
                            get_str(fields, "topic"),
                            parse_header(raw[dpos : dpos + dlen]),
                        )
                    )
                elif op == Op.MSGDATA:
                    conn = get_u32(fields, "conn")
                    if conn not in self._by_id:
                        raise RecordError(f"message of unknown connection {conn}")
                    entries.append((get_time(fields, "time"), pos, conn))
                else:
                    raise RecordError(f"unexpected record op {op}")
            except RecordError as exc:
                if not cut:
                    self.problems.append(
                        f"chunk at offset {chunk.pos}: {exc} at chunk offset {pos}; "
                        f"kept {len(entries)} messages before it"
                    )
                break
            pos = dpos + dlen
        if entries:
            if cut:  # keep only the complete records: the chunk ends where the last one does
                last = entries[-1][1]
                (hlen,) = U32.unpack_from(raw, last)
                (dlen,) = U32.unpack_from(raw, last + 4 + hlen)
                chunk.size = chunk.data_len = last + 8 + hlen + dlen
                self.problems.append(
                    f"chunk at offset {chunk.pos} is cut off; kept its {len(entries)} complete messages"
                )
            chunk.entries = entries
            chunk.start = min(e[0] for e in entries)
            chunk.end = max(e[0] for e in entries)
            for _, _, conn in entries:
                chunk.counts[conn] = chunk.counts.get(conn, 0) + 1
            self.chunks.append(chunk)

    # summaries ----------------------------------------------------------------------------
    @property
    def start_time(self) -> int:
        """Start of the bag in ns, as ``rosbag info`` reports it: the first chunk's start."""
        return self.chunks[0].start if self.chunks else 0

    @property
    def end_time(self) -> int:
        """End of the bag in ns, as ``rosbag info`` reports it: the last chunk's end."""
        return self.chunks[-1].end if self.chunks else 0

    @property
    def duration(self) -> int:
        return self.end_time - self.start_time

    @property
    def message_count(self) -> int:
        return sum(sum(c.counts.values()) for c in self.chunks)

    def connection_counts(self) -> dict[int, int]:
        counts: dict[int, int] = dict.fromkeys(self._by_id, 0)
        for chunk in self.chunks:
            for cid, n in chunk.counts.items():
                counts[cid] = counts.get(cid, 0) + n
        return counts

    @property
    def topics(self) -> dict[str, TopicInfo]:
        """Per topic (sorted by name): type and md5 of its first connection, message count, connections."""
        counts = self.connection_counts()
        by_topic: dict[str, list[Connection]] = {}
        for conn in self.connections:
            by_topic.setdefault(conn.topic, []).append(conn)
        return {
            topic: TopicInfo(conns[0].type, conns[0].md5sum, sum(counts.get(c.id, 0) for c in conns), conns)
            for topic, conns in sorted(by_topic.items())
        }

    def connection(self, conn_id: int) -> Connection:
        return self._by_id[conn_id]

    # messages -----------------------------------------------------------------------------
    def _select(
        self, connections: Iterable[Connection] | None, topics: Iterable[str] | None
    ) -> set[int] | None:
        if connections is None and topics is None:
            return None
        ids = {c.id for c in connections} if connections is not None else set(self._by_id)
        if topics is not None:
            wanted = set(topics)
            ids = {i for i in ids if self._by_id[i].topic in wanted}
        return ids

    def entries(
        self,
        connections: Iterable[Connection] | None = None,
        topics: Iterable[str] | None = None,
        start: int | None = None,
        stop: int | None = None,
        order: str = "time",
    ) -> list[tuple[int, int, int, int]]:
        """Index entries (time ns, chunk number, offset, connection id) selected and ordered."""
        ids = self._select(connections, topics)
        out: list[tuple[int, int, int, int]] = []
        for n, chunk in enumerate(self.chunks):
            if start is not None and chunk.end < start:
                continue
            if stop is not None and chunk.start >= stop:
                continue
            out.extend(
                (t, n, off, cid)
                for t, off, cid in chunk.entries
                if (ids is None or cid in ids)
                and (start is None or t >= start)
                and (stop is None or t < stop)
            )
        if order == "time":
            # (time, chunk, offset) tuples: stable for equal stamps in file order
            if any(out[i][0] > out[i + 1][0] for i in range(len(out) - 1)):
                out.sort()
        elif order != "file":
            raise ValueError(f"order must be 'time' or 'file', not {order!r}")
        return out

    def _chunk_data(self, n: int) -> bytes:
        raw = self._cache.get(n)
        if raw is not None:
            self._cache.move_to_end(n)
            return raw
        chunk = self.chunks[n]
        if self._f is None:
            raise self._err("bag is closed")
        data: Any
        if self._map is not None:  # decompress straight from the mapping: no read buffer
            data = memoryview(self._map)[chunk.data_pos : chunk.data_pos + chunk.data_len]
        else:
            self._f.seek(chunk.data_pos)
            data = self._f.read(chunk.data_len)
        try:
            if len(data) != chunk.data_len:
                raise RecordError("cut off")
            raw = decompress(chunk.compression, data, chunk.size)
        except RecordError as exc:
            raise self._err(f"chunk at offset {chunk.pos} is corrupt: {exc}") from exc
        finally:
            if isinstance(data, memoryview):
                data.release()
        self._cache[n] = raw
        while len(self._cache) > _CACHE_CHUNKS or (
            len(self._cache) > 1 and sum(map(len, self._cache.values())) > _CACHE_BYTES
        ):
            self._cache.popitem(last=False)
        return raw

    def messages(
        self,
        connections: Iterable[Connection] | None = None,
        start: int | None = None,
        stop: int | None = None,
        *,
        topics: Iterable[str] | None = None,
        order: str = "time",
    ) -> Iterator[tuple[Connection, int, bytes | memoryview]]:
        """Yield (connection, stamp in ns, raw message data) in ``[start, stop)``.

        The data is ``bytes``, or a read-only ``memoryview`` for messages of :data:`VIEW_BYTES`
        or more (no copy of an image is made; see the module docstring).

        A chunk that turns out corrupt raises BagError, or with ``recover`` is skipped and noted
        in ``problems``.
        """
        by_id = self._by_id
        unpack = U32.unpack_from
        bad: set[int] = set()
        current = -1
        buf: Any = b""  # the chunk's bytes, or the file's mapping for an uncompressed chunk
        view = memoryview(b"")
        base = end = 0  # where the chunk's data lies in ``buf``
        for t, n, off, cid in self.entries(connections, topics, start, stop, order):
            if n != current:
                if n in bad:
                    continue
                if current >= 0 and buf is self._map:
                    self._release(current)
                try:
                    buf, base = self._chunk_buffer(n)
                except BagError as exc:
                    if not self.recover:
                        raise
                    self.problems.append(str(exc).removeprefix(f"{self.path}: "))
                    bad.add(n)
                    continue
                current, end, view = n, base + self.chunks[n].size, memoryview(buf)
            pos = base + off
            while True:
                # message data record: header length, header (op=0x02), data length, data
                try:
                    if pos < base:
                        raise struct.error
                    (hlen,) = unpack(buf, pos)
                    hend = pos + 4 + hlen
                    (dlen,) = unpack(buf, hend)
                except struct.error:
                    hend, dlen = end, end
                if hend + 4 + dlen > end:
                    raise self._err(
                        f"chunk at offset {self.chunks[n].pos}: message record at {pos - base} overruns it"
                    )
                if buf.find(b"op=\x02", pos + 4, hend) >= 0:
                    break
                if buf.find(b"op=\x07", pos + 4, hend) < 0:
                    raise self._err(
                        f"chunk at offset {self.chunks[n].pos}: index points at {pos - base}, not a message"
                    )
                pos = hend + 4 + dlen  # a connection record just before the message
            dpos = hend + 4
            if dlen >= VIEW_BYTES:
                yield by_id[cid], t, view[dpos : dpos + dlen]
            else:
                yield by_id[cid], t, buf[dpos : dpos + dlen]
        if current >= 0 and buf is self._map:
            self._release(current)

    def _release(self, n: int) -> None:
        """Drop the mapped pages of chunk ``n`` from the process's resident set once it is read.

        They are the file's own pages (a read-only shared mapping): a view still held is read
        again from the page cache on access, so streaming a bag keeps the RSS of one chunk.
        """
        if self._map is None or not hasattr(mmap, "MADV_DONTNEED"):
            return
        chunk = self.chunks[n]
        first = chunk.data_pos - chunk.data_pos % mmap.PAGESIZE
        try:
            self._map.madvise(mmap.MADV_DONTNEED, first, chunk.data_pos + chunk.size - first)
        except (OSError, ValueError):  # a closed map, or a range past its end: nothing to drop
            pass

    def _chunk_buffer(self, n: int) -> tuple[Any, int]:
        """(buffer, offset of the chunk's data in it): the file mapping for an uncompressed chunk."""
        chunk = self.chunks[n]
        if self._f is None:
            raise self._err("bag is closed")
        if chunk.compression == "none" and self._map is not None:
            if chunk.data_len != chunk.size or chunk.data_pos + chunk.data_len > len(self._map):
                raise self._err(
                    f"chunk at offset {chunk.pos} is corrupt: it holds {chunk.data_len} bytes of "
                    f"{chunk.size} (file of {len(self._map)})"
                )
            return self._map, chunk.data_pos
        return self._chunk_data(n), 0
