"""TCPROS: the connection-header codec, and service calls with raw bodies and a bound on every step.

A connection header is a little-endian ``uint32`` length, then fields, each a ``uint32`` length and
``key=value`` bytes (what ``rosgraph.network`` reads and writes). rospy's ``ServiceProxy`` cannot
bound a call (``receive_once`` switches the socket to blocking mode, so a hung server would hang
the bridge's worker forever), so the bridge calls services itself:

- probe: header ``probe=1, md5sum=*`` -> the server's header names the service ``type`` and ``md5sum``;
- call: header ``service, md5sum, callerid`` -> server header; then ``len + request`` ->
  ``ok byte + len + response`` (``ok == 0``: the body is rospy's error text).
"""

from __future__ import annotations

import socket
import struct
from urllib.parse import urlparse

from hrc_bridge.errors import HrcBridgeError

# a connection header larger than this is garbage (rospy's own limit is 1 GB; real ones are < 64 KB)
MAX_HEADER = 1 << 24


class TcprosError(HrcBridgeError):
    """A TCPROS connection failed: closed, timed out, or a malformed header."""


class ServiceCallError(HrcBridgeError, RuntimeError):
    """The ROS service answered with an error, or the call failed; ``str()`` is the reason.

    ``unreachable`` is True when nothing was sent (no connection): the call may be retried.
    """

    def __init__(self, message: str, unreachable: bool = False) -> None:
        super().__init__(message)
        self.unreachable = unreachable


def parse_rosrpc(uri: str) -> tuple[str, int]:
    """``rosrpc://host:port`` -> ``(host, port)``."""
    parsed = urlparse(uri)
    if parsed.scheme != "rosrpc" or not parsed.hostname or not parsed.port:
        raise ServiceCallError(f"invalid service URI [{uri}]")
    return parsed.hostname, parsed.port


def recv_exact(sock: socket.socket, n: int) -> bytes:
    """Exactly ``n`` bytes (``TcprosError`` if the peer closes first; socket timeouts propagate)."""
    buf = bytearray(n)
    view = memoryview(buf)
    have = 0
    while have < n:
        got = sock.recv_into(view[have:])
        if not got:
            raise TcprosError("connection closed by the peer")
        have += got
    return bytes(buf)


def encode_header(fields: dict[str, str]) -> bytes:
    """A connection header's bytes (length prefix included)."""
    parts = [f"{k}={v}".encode() for k, v in fields.items()]
    body = b"".join(struct.pack("<I", len(p)) + p for p in parts)
    return struct.pack("<I", len(body)) + body


def decode_header(body: bytes) -> dict[str, str]:
    """The fields of a connection header's body (``TcprosError`` if malformed)."""
    fields: dict[str, str] = {}
    pos = 0
    while pos < len(body):
        if pos + 4 > len(body):
            raise TcprosError("malformed connection header")
        (n,) = struct.unpack_from("<I", body, pos)
        pos += 4
        field = body[pos:pos + n]
        if len(field) != n or b"=" not in field:
            raise TcprosError("malformed connection header field")
        key, _, value = field.decode("utf-8", errors="replace").partition("=")
        fields[key] = value
        pos += n
    return fields


def write_header(sock: socket.socket, fields: dict[str, str]) -> None:
    sock.sendall(encode_header(fields))


def read_header(sock: socket.socket) -> dict[str, str]:
    """Read one connection header (``TcprosError`` on a closed socket or a malformed header)."""
    (size,) = struct.unpack("<I", recv_exact(sock, 4))
    if size > MAX_HEADER:
        raise TcprosError(f"connection header of {size} bytes")
    return decode_header(recv_exact(sock, size))


class TcprosClient:
    """Raw TCPROS service client of the caller ``callerid``."""

    def __init__(self, callerid: str) -> None:
        self.callerid = callerid

    def _connect(self, uri: str, header: dict[str, str], timeout: float) -> tuple[socket.socket, dict]:
        host, port = parse_rosrpc(uri)
        try:
            sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise ServiceCallError(f"unable to connect to service {uri}: {exc}", unreachable=True) from exc
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            write_header(sock, header)
            reply = read_header(sock)
        except (OSError, TcprosError) as exc:  # timeout, reset, malformed header
            sock.close()
            raise ServiceCallError(f"service {uri}: handshake failed: {exc}") from exc
        if "error" in reply:
            sock.close()
            raise ServiceCallError(f"service {uri}: {reply['error']}")
        return sock, reply

    def probe(self, uri: str, service: str, timeout: float = 2.0) -> dict[str, str]:
        """The server's connection header (``type``, ``md5sum``, ``callerid``, ...)."""
        sock, reply = self._connect(uri, {"probe": "1", "md5sum": "*", "callerid": self.callerid,
                                          "service": service}, timeout)
        sock.close()
        return reply

    def call(self, uri: str, service: str, md5sum: str, request: bytes, timeout: float) -> bytes:
        """One call with the raw request body; the raw response body (``ServiceCallError`` otherwise)."""
        sock, _ = self._connect(uri, {"service": service, "md5sum": md5sum, "callerid": self.callerid},
                                min(timeout, 10.0))
        try:
            sock.settimeout(timeout)
            sock.sendall(struct.pack("<I", len(request)) + request)
            ok, size = struct.unpack("<BI", recv_exact(sock, 5))
            body = recv_exact(sock, size)
        except TimeoutError as exc:
            raise ServiceCallError(f"service [{service}] did not respond within {timeout:g} s") from exc
        except TcprosError as exc:
            raise ServiceCallError(f"service [{service}]: connection closed by the service") from exc
        except OSError as exc:
            raise ServiceCallError(f"service [{service}]: transport error: {exc}") from exc
        finally:
            sock.close()
        if not ok:
            raise ServiceCallError(body.decode(errors="replace"))
        return body
