"""Direct service connections: a persistent proxy's calls over a Unix socket to a server on the same host.

A Zenoh ``get`` round trip wakes several threads in two Zenoh runtimes; rospy's persistent proxy
is one TCPROS connection (``bench/transport.py`` prints both). So a ``Service`` also listens on a
Linux abstract Unix socket named after its session id (no file, nothing to clean up; other
hosts cannot reach it) and announces the address in its node's metadata (``socket`` of the
endpoint). A ``ServiceProxy(..., persistent=True)`` connects to it once and sends every call
over it, answered by the server's connection thread (no hop through Zenoh's threads), as rospy
does with its persistent TCPROS connection. Everything else (non-persistent proxies, servers on
other hosts or behind zenoh-bridge-ros1, no abstract sockets) uses the Zenoh queryable, which is
always declared: the wire format seen by the bridge is unchanged.

Protocol, after connecting: the client sends ``<service name>\\n<srv md5>`` framed as below and
the server answers ``OK`` (or closes the connection: wrong service or md5). Then each request is
``uint32 length + request body``; each answer is ``status byte (1 ok, 0 error) + uint32 length +
response body or UTF-8 error text``, the error texts a queryable sends with ``reply_err``.
"""

from __future__ import annotations

import os
import socket
import struct
import sys
import threading
from collections.abc import Callable

from hrc_bridge.errors import HrcBridgeError

_LEN = struct.Struct("<I")
_ANSWER = struct.Struct("<BI")
HANDSHAKE_TIMEOUT = 2.0

class NotSent(HrcBridgeError, OSError):
    """The request could not be written: the server had closed the connection, nothing was asked."""


#: ``answer(request body) -> (ok, response body or error text)``
Answer = Callable[[bytes], tuple[bool, bytes]]


def supported() -> bool:
    """Abstract Unix sockets exist on Linux only."""
    return sys.platform.startswith("linux") and hasattr(socket, "AF_UNIX")


def _read_exact(sock: socket.socket, size: int) -> bytes | None:
    """``size`` bytes, or ``None`` when the peer closed the connection first."""
    chunks = []
    while size > 0:
        chunk = sock.recv(size)
        if not chunk:
            return None
        chunks.append(chunk)
        size -= len(chunk)
    return b"".join(chunks)


def _read_message(sock: socket.socket, head: struct.Struct) -> tuple[tuple, bytes] | None:
    """One ``head`` + body message (the last field of ``head`` is the body size), usually one ``recv``.

    Calls alternate strictly (one request, one answer), so a read never takes the next message.
    """
    data = sock.recv(65536)
    if len(data) < head.size:
        if not data:
            return None
        rest = _read_exact(sock, head.size - len(data))
        if rest is None:
            return None
        data += rest
    fields = head.unpack_from(data)
    missing = head.size + fields[-1] - len(data)
    if missing > 0:
        rest = _read_exact(sock, missing)
        if rest is None:
            return None
        data += rest
    return fields, data[head.size:]


def _set_timeout(sock: socket.socket, timeout: float) -> None:
    """Kernel send/receive timeouts on a blocking socket (Python's ``settimeout`` would poll first)."""
    secs = min(int(timeout), 2**31 - 1)
    value = struct.pack("ll", secs, int((timeout - secs) * 1e6) if secs < 2**31 - 1 else 0)
    sock.settimeout(None)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVTIMEO, value)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_SNDTIMEO, value)


class DirectServer:
    """Listens for persistent proxies of one service; one daemon thread per connection."""

    def __init__(self, name: str, md5sum: str, session_id: str, answer: Answer) -> None:
        self.name, self.md5sum, self.answer = name, md5sum, answer
        self.address = f"\0hrc_bridge/{session_id}/{os.getpid()}/{id(self):x}"
        self._listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._listener.bind(self.address)
        self._listener.listen(16)
        self._conns: set[socket.socket] = set()
        self._lock = threading.Lock()
        self._closed = False
        threading.Thread(target=self._accept, name=f"hrc-direct{name}", daemon=True).start()

    @property
    def public_address(self) -> str:
        """The address as announced in metadata (``@`` for the leading NUL, as ``ss`` prints it)."""
        return "@" + self.address[1:]

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self._listener.accept()
            except OSError:  # closed
                return
            with self._lock:
                if self._closed:
                    conn.close()
                    return
                self._conns.add(conn)
            threading.Thread(target=self._serve, args=(conn,), name=f"hrc-direct{self.name}",
                             daemon=True).start()

    def _serve(self, conn: socket.socket) -> None:
        try:
            conn.settimeout(HANDSHAKE_TIMEOUT)
            hello = _read_message(conn, _LEN)
            if hello is None or hello[1] != f"{self.name}\n{self.md5sum}".encode():
                return
            conn.settimeout(None)
            conn.sendall(b"OK")
            answer, pack, read = self.answer, _ANSWER.pack, _read_message
            while True:
                message = read(conn, _LEN)
                if message is None:
                    return
                ok, payload = answer(message[1])
                conn.sendall(pack(ok, len(payload)) + payload)
        except OSError:  # the client went away, or shutdown closed the connection
            return
        finally:
            with self._lock:
                self._conns.discard(conn)
            conn.close()

    def close(self) -> None:
        """Stop listening and end every connection (their proxies fall back to Zenoh)."""
        with self._lock:
            self._closed = True
            conns, self._conns = list(self._conns), set()
        for sock in (self._listener, *conns):
            try:
                sock.shutdown(socket.SHUT_RDWR)
            except OSError:  # never connected / already closed
                pass
            sock.close()


class DirectClient:
    """One persistent connection to a ``DirectServer``; ``call`` is for one thread at a time."""

    def __init__(self, public_address: str, name: str, md5sum: str, timeout: float) -> None:
        if not public_address.startswith("@"):
            raise OSError(f"not an abstract socket address: {public_address!r}")
        self.address = public_address
        self.lock = threading.Lock()
        self._sock = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._sock.settimeout(HANDSHAKE_TIMEOUT)
            self._sock.connect("\0" + public_address[1:])
            hello = f"{name}\n{md5sum}".encode()
            self._sock.sendall(_LEN.pack(len(hello)) + hello)
            if _read_exact(self._sock, 2) != b"OK":
                raise OSError(f"{public_address} does not serve {name} [{md5sum}]")
            _set_timeout(self._sock, timeout)
        except BaseException:
            self._sock.close()
            raise

    def call(self, request: bytes) -> tuple[bool, bytes] | None:
        """``(ok, payload)``; ``None`` when the server closed the connection during the call.

        ``NotSent`` when the server had closed it before (a Unix socket knows at once: nothing was
        asked); ``TimeoutError`` when a read waits longer than the proxy's timeout, after which the
        connection is out of step (close it).
        """
        sock = self._sock
        try:
            sock.sendall(_LEN.pack(len(request)) + request)
        except OSError as exc:
            raise NotSent(str(exc)) from exc
        try:
            answer = _read_message(sock, _ANSWER)
        except BlockingIOError as exc:  # SO_RCVTIMEO expired
            raise TimeoutError("no answer within the timeout") from exc
        if answer is None:
            return None
        return bool(answer[0][0]), answer[1]

    def close(self) -> None:
        try:
            self._sock.shutdown(socket.SHUT_RDWR)
        except OSError:  # already closed by the server
            pass
        self._sock.close()
