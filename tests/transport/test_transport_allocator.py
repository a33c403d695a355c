"""The allocator setting a session applies (``session.tune_allocator``), checked in fresh processes.

With glibc's defaults the first 768 KB buffer (one 640x400 rgb8 image) is ``mmap``ed outside the
heap; once a session has tuned the allocator it comes from the heap, whose pages are reused.
"""

from __future__ import annotations

import ctypes
import os
import subprocess
import sys

import pytest

PROBE = r"""
import sys
tune = sys.argv[1]
if tune == "session":
    from hrc_bridge.transport.session import get_session
    get_session()
elif tune == "call":
    from hrc_bridge.transport.session import tune_allocator
    print("applied" if tune_allocator() else "skipped")
buf = bytes(768 * 1024)
address = id(buf)
for line in open("/proc/self/maps"):
    if line.rstrip().endswith("[heap]"):
        lo, hi = (int(x, 16) for x in line.split()[0].split("-"))
        if lo <= address < hi:
            print("heap")
            break
else:
    print("mapped")
"""


def _glibc() -> bool:
    try:
        ctypes.CDLL(None).mallopt  # noqa: B018 - the attribute lookup is the check
    except (OSError, AttributeError):
        return False
    return os.path.exists("/proc/self/maps")


pytestmark = pytest.mark.skipif(not _glibc(), reason="needs glibc (mallopt) and /proc")


def _probe(tune: str, **env: str) -> list[str]:
    clean = {k: v for k, v in os.environ.items() if not k.startswith("MALLOC_")}
    out = subprocess.run([sys.executable, "-c", PROBE, tune], env={**clean, **env}, capture_output=True,
                         text=True, timeout=60, check=True)
    return out.stdout.split()


def test_an_image_sized_buffer_comes_from_the_heap_once_a_session_opened(free_port_env):
    assert _probe("none", **free_port_env) == ["mapped"]
    assert _probe("session", **free_port_env) == ["heap"]


def test_glibc_settings_of_the_user_are_left_alone():
    assert _probe("call") == ["applied", "heap"]
    assert _probe("call", MALLOC_MMAP_THRESHOLD_="131072") == ["skipped", "mapped"]


@pytest.fixture
def free_port_env() -> dict[str, str]:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return {"HRC_BRIDGE_ZENOH_PORT": str(s.getsockname()[1])}
