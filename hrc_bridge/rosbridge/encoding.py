"""Outgoing frames of one message in rosbridge's forms: JSON, ``png``, ``cbor``, ``cbor-raw``, fragments.

* ``png``: the JSON text as the pixels of a square-ish RGB PNG padded with ``\\n``, base64, in
  ``{"op": "png", "data": ...}`` (what roslibjs's ``decompressPng`` undoes);
* ``cbor``: one binary frame, the message dict CBOR-encoded with typed arrays;
* ``cbor-raw``: one binary frame ``{"op": "publish", "topic", "msg": {"secs", "nsecs", "bytes"}}``
  carrying the ROS 1 serialized body (what Foxglove's Rosbridge connection decodes itself);
* fragments: a text frame longer than ``fragment_size`` is split into
  ``{"op": "fragment", "id", "data", "num", "total"}`` frames (``num`` from 0).

Also :class:`Defragmenter`, which joins a client's incoming ``fragment`` ops.
"""

from __future__ import annotations

import base64
import io
import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import cbor2
from PIL import Image

from hrc_bridge.errors import HrcBridgeError

Frame = str | bytes


class EncodingError(HrcBridgeError):
    """A fragment that does not fit its message (a bad ``num``/``total``, a foreign ``id``)."""


def publish_json(topic: str, values_json: str) -> str:
    """The ``publish`` frame around an already JSON-encoded message."""
    return f'{{"op": "publish", "topic": {json.dumps(topic)}, "msg": {values_json}}}'


def png_frame(text: str) -> str:
    """rosbridge's ``png`` compression of a JSON frame."""
    data = text.encode("utf-8")
    width = max(1, math.floor(math.sqrt(len(data) / 3.0)))
    height = max(1, math.ceil((len(data) / 3.0) / width))
    padded = data + b"\n" * (width * height * 3 - len(data))
    buf = io.BytesIO()
    Image.frombytes("RGB", (width, height), padded).save(buf, "png")
    return json.dumps({"op": "png", "data": base64.b64encode(buf.getvalue()).decode("ascii")})


def png_decode(data: str) -> str:
    """The JSON text inside a ``png`` frame's ``data`` (the inverse of :func:`png_frame`)."""
    image = Image.open(io.BytesIO(base64.b64decode(data)))
    return image.tobytes().decode("utf-8").rstrip("\n")


def cbor_frame(topic: str, values: dict[str, Any]) -> bytes:
    return cbor2.dumps({"op": "publish", "topic": topic, "msg": values})


def cbor_raw_frame(topic: str, body: bytes, stamp: float) -> bytes:
    secs = int(stamp)
    return cbor2.dumps({"op": "publish", "topic": topic,
                        "msg": {"secs": secs, "nsecs": int((stamp - secs) * 1e9), "bytes": body}})


def fragments(text: str, size: int, mid: str | None) -> list[str]:
    """``text`` split into ``fragment`` frames of at most ``size`` characters of data each."""
    size = max(1, int(size))
    parts = [text[i:i + size] for i in range(0, len(text), size)]
    return [json.dumps({"op": "fragment", "id": mid, "data": part, "num": n, "total": len(parts)})
            for n, part in enumerate(parts)]


@dataclass
class _Partial:
    total: int
    parts: dict[int, str] = field(default_factory=dict)
    started: float = field(default_factory=time.monotonic)


class Defragmenter:
    """Joins incoming ``fragment`` ops by ``id``; fragments older than ``timeout`` s are dropped."""

    def __init__(self, timeout: float = 600.0) -> None:
        self.timeout = timeout
        self._partial: dict[Any, _Partial] = {}

    def add(self, msg: dict[str, Any]) -> str | None:
        """Take one ``fragment`` op; returns the whole message's text once its last part arrived."""
        mid, data, num, total = msg.get("id"), msg.get("data"), msg.get("num"), msg.get("total")
        if not isinstance(data, str) or not isinstance(num, int) or not isinstance(total, int):
            raise EncodingError("fragment needs 'data' (string), 'num' and 'total' (integers)")
        if total < 1 or not 0 <= num < total:
            raise EncodingError(f"fragment {num} of {total} is out of range")
        now = time.monotonic()
        for key in [k for k, p in self._partial.items() if now - p.started > self.timeout]:
            del self._partial[key]
        partial = self._partial.setdefault(mid, _Partial(total))
        if partial.total != total:
            del self._partial[mid]
            raise EncodingError(f"fragment {num} of message {mid!r} says total {total}, "
                                f"earlier ones said {partial.total}")
        partial.parts[num] = data
        if len(partial.parts) < total:
            return None
        del self._partial[mid]
        return "".join(partial.parts[i] for i in range(total))

    def clear(self) -> None:
        self._partial.clear()
