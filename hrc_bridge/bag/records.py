"""The ROS 1 bag v2.0 record layer: bounded parsing of record headers, chunk (de)compression.

Every length read from a file is checked against what is actually left before anything is
allocated, so a damaged or hostile file gives a :class:`BagError` naming the file and offset, never
a huge allocation, a crash or a hang. Compression follows what real ROS 1 reads and writes: bz2,
and LZ4 in the one frame layout ``roslz4`` accepts (independent blocks, content checksum, no
content size: ``04 22 4d 18 64 60 85``); rosbags' own LZ4 writer emits frames roslz4 rejects.
"""

from __future__ import annotations

import bz2
import struct
from collections.abc import Callable
from enum import IntEnum

import lz4.frame
from rosbags.rosbag1 import ReaderError, WriterError

from hrc_bridge.errors import HrcBridgeError

U32 = struct.Struct("<I")
U64 = struct.Struct("<Q")
TIME = struct.Struct("<II")
MAGIC = b"#ROSBAG V2.0\n"
# Largest decompressed chunk we accept: the C++ recorder's chunks are 768 KB, a single image
# message can make one bigger; anything above this is a corrupt size field, not data.
MAX_CHUNK = 1 << 31


class BagError(HrcBridgeError):
    """A bag could not be read or written; the message names the file and the problem."""


class BagReadError(BagError, ReaderError):
    """Reading a bag failed (also rosbags' ``ReaderError``, for code written against rosbags)."""


class BagWriteError(BagError, WriterError):
    """Writing a bag failed (also rosbags' ``WriterError``, for code written against rosbags)."""


class Op(IntEnum):
    """Record types of bag format 2.0."""

    MSGDATA = 2
    BAGHEADER = 3
    IDXDATA = 4
    CHUNK = 5
    CHUNK_INFO = 6
    CONNECTION = 7


class RecordError(HrcBridgeError, ValueError):
    """Malformed record; the caller turns it into a BagError naming the file."""


def parse_header(buf: bytes | memoryview) -> dict[str, bytes]:
    """Split a record header (``len name=value`` fields) into a dict of raw values."""
    fields: dict[str, bytes] = {}
    pos, end = 0, len(buf)
    while pos < end:
        if pos + 4 > end:
            raise RecordError("header field length cut off")
        (size,) = U32.unpack_from(buf, pos)
        pos += 4
        if size > end - pos:
            raise RecordError(f"header field of {size} bytes overruns its header")
        field = bytes(buf[pos : pos + size])
        name, sep, value = field.partition(b"=")
        if not sep:
            raise RecordError("header field without '='")
        try:
            fields[name.decode()] = value
        except UnicodeDecodeError as exc:
            raise RecordError("header field name is not text") from exc
        pos += size
    return fields


def op_of(fields: dict[str, bytes]) -> int:
    op = fields.get("op")
    if op is None or len(op) != 1:
        raise RecordError("record header has no op field")
    return op[0]


def get_u32(fields: dict[str, bytes], name: str) -> int:
    value = fields.get(name)
    if value is None or len(value) != 4:
        raise RecordError(f"record header field {name!r} missing or malformed")
    return U32.unpack(value)[0]


def get_u64(fields: dict[str, bytes], name: str) -> int:
    value = fields.get(name)
    if value is None or len(value) != 8:
        raise RecordError(f"record header field {name!r} missing or malformed")
    return U64.unpack(value)[0]


def get_time(fields: dict[str, bytes], name: str) -> int:
    value = fields.get(name)
    if value is None or len(value) != 8:
        raise RecordError(f"record header field {name!r} missing or malformed")
    sec, nsec = TIME.unpack(value)
    return sec * 1_000_000_000 + nsec


def get_str(fields: dict[str, bytes], name: str) -> str:
    value = fields.get(name)
    if value is None:
        raise RecordError(f"record header field {name!r} missing")
    try:
        return value.decode()
    except UnicodeDecodeError as exc:
        raise RecordError(f"record header field {name!r} is not UTF-8") from exc


def read_record(
    f, pos: int, file_size: int, with_data: bool = True
) -> tuple[dict[str, bytes], int, int, bytes]:
    """Read the record at ``pos`` of an open file.

    Returns (header fields, data position, data length, data or b'' when not ``with_data``).
    Raises RecordError when the record does not fit in the file.
    """
    if pos + 4 > file_size:
        raise RecordError(f"record at offset {pos} cut off (file ends at {file_size})")
    f.seek(pos)
    (hlen,) = U32.unpack(f.read(4))
    if hlen > file_size - pos - 8:
        raise RecordError(f"record header at offset {pos} claims {hlen} bytes, past the end of the file")
    fields = parse_header(f.read(hlen))
    (dlen,) = U32.unpack(f.read(4))
    data_pos = pos + 8 + hlen
    if dlen > file_size - data_pos:
        raise RecordError(
            f"record at offset {pos} claims {dlen} data bytes, only {file_size - data_pos} left in the file"
        )
    data = f.read(dlen) if with_data else b""
    if with_data and len(data) != dlen:
        raise RecordError(f"record at offset {pos} cut off")
    return fields, data_pos, dlen, data


def _lz4_compress(data: bytes) -> bytes:
    return lz4.frame.compress(
        data,
        compression_level=0,
        block_size=lz4.frame.BLOCKSIZE_MAX1MB,
        block_linked=False,
        content_checksum=True,
        store_size=False,
    )


def _bz2_compress(data: bytes) -> bytes:
    return bz2.compress(data, 9)


COMPRESSORS: dict[str, Callable[[bytes], bytes]] = {
    "none": lambda data: data,
    "bz2": _bz2_compress,
    "lz4": _lz4_compress,
}


def decompress(compression: str, data: bytes, size: int) -> bytes:
    """Decompress chunk data, producing at most ``size`` bytes (the chunk header's size field)."""
    if size > MAX_CHUNK:
        raise RecordError(f"chunk claims {size} uncompressed bytes")
    if compression == "none":
        out = data
    elif compression == "lz4":
        try:
            dec = lz4.frame.LZ4FrameDecompressor()
            out = dec.decompress(data, max_length=size + 1)
        except RuntimeError as exc:
            raise RecordError(f"lz4 data corrupt ({exc})") from exc
        if not dec.eof and len(out) <= size:
            raise RecordError("lz4 data truncated")
    elif compression == "bz2":
        try:
            dec = bz2.BZ2Decompressor()
            out = dec.decompress(data, max_length=size + 1)
        except (OSError, ValueError, EOFError) as exc:
            raise RecordError(f"bz2 data corrupt ({exc})") from exc
        if not dec.eof and len(out) <= size:
            raise RecordError("bz2 data truncated")
    else:
        raise RecordError(f"unsupported compression {compression!r}")
    if len(out) != size:
        raise RecordError(f"chunk decompresses to {len(out)} bytes, its header says {size}")
    return out
