"""TCPROS service calls with raw bodies and a bound on every step (probe and call).

rospy's ``ServiceProxy`` cannot bound a call: ``receive_once`` switches the socket to blocking
mode, so a hung server would hang the bridge's worker forever. The protocol is small, so the
bridge speaks it itself, with the connection-header codec of the real ``rosgraph.network``:

- probe: header ``probe=1, md5sum=*`` -> the server's header names the service ``type`` and ``md5sum``;
- call: header ``service, md5sum, callerid`` -> server header; then ``len + request`` ->
  ``ok byte + len + response`` (``ok == 0``: the body is rospy's error text).
"""

from __future__ import annotations

import io
import socket
import struct
from types import ModuleType
from urllib.parse import urlparse


class ServiceCallError(RuntimeError):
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


def _recv_exact(sock: socket.socket, n: int) -> bytes:
    chunks = []
    while n:
        chunk = sock.recv(min(n, 1 << 20))
        if not chunk:
            raise ServiceCallError("connection closed by the service")
        chunks.append(chunk)
        n -= len(chunk)
    return b"".join(chunks)


class TcprosClient:
    """Raw TCPROS service client; ``network`` is ``rosgraph.network`` of the real ROS install."""

    def __init__(self, network: ModuleType, callerid: str) -> None:
        self._net = network
        self.callerid = callerid

    def _connect(self, uri: str, header: dict[str, str], timeout: float) -> tuple[socket.socket, dict]:
        host, port = parse_rosrpc(uri)
        try:
            sock = socket.create_connection((host, port), timeout=timeout)
        except OSError as exc:
            raise ServiceCallError(f"unable to connect to service {uri}: {exc}", unreachable=True) from None
        try:
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            self._net.write_ros_handshake_header(sock, header)
            reply = self._net.read_ros_handshake_header(sock, io.BytesIO(), 65536)
        except Exception as exc:  # timeout, reset, malformed header
            sock.close()
            raise ServiceCallError(f"service {uri}: handshake failed: {exc}") from None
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
            ok, size = struct.unpack("<BI", _recv_exact(sock, 5))
            body = _recv_exact(sock, size)
        except TimeoutError:
            raise ServiceCallError(f"service [{service}] did not respond within {timeout:g} s") from None
        except OSError as exc:
            raise ServiceCallError(f"service [{service}]: transport error: {exc}") from None
        finally:
            sock.close()
        if not ok:
            raise ServiceCallError(body.decode(errors="replace"))
        return body
