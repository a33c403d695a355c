"""Fuzz the bag reader: byte flips, truncations and length-field corruptions of real bags.

Every case must end in a clean :class:`hrc_bridge.bag.BagError` or a successful read: never another
exception, a hang (each case is timed) or an unbounded allocation (``--memory-limit`` caps the
address space, so a length field trusted before allocating shows up as a MemoryError).

    python bench/fuzz_bag.py --cases 20000            # the long run
    python bench/fuzz_bag.py --cases 1200 --quick     # what tests/bag runs (a few seconds)

Extra bags (e.g. written by Debian's rosbag) can be given as arguments; by default the script
writes small bags of its own in each compression.
"""

from __future__ import annotations

import argparse
import random
import resource
import sys
import tempfile
import time
import traceback
from pathlib import Path

from hrc_bridge.bag import BagError, Decoder, Reader
from hrc_bridge.bag.info import format_text, format_yaml


def small_bags(folder: Path) -> list[Path]:
    """Three small bags of ours (none, bz2, lz4) with a few chunks and connections each."""
    from hrc_bridge.bag import Writer
    from hrc_bridge.msg import get_message_class, serialize

    pose = get_message_class("geometry_msgs/PoseStamped")
    text = get_message_class("std_msgs/String")
    out = []
    for comp in ("none", "bz2", "lz4"):
        path = folder / f"fuzz_{comp}.bag"
        with Writer(path, compression=comp, chunk_threshold=700, overwrite=True) as w:
            a = w.add_connection("/chatter", "std_msgs/String", callerid="/talker")
            b = w.add_connection("/pose", "geometry_msgs/PoseStamped", callerid="/poser", latching=True)
            for i in range(24):
                w.write(a, 10**9 * 7 + i * 10**7, serialize(text(data=f"fuzz {i}")))
                if i % 3 == 0:
                    m = pose()
                    m.header.frame_id = "base"
                    m.pose.position.x = i
                    w.write(b, 10**9 * 7 + i * 10**7 + 1, serialize(m))
        out.append(path)
    # big messages in uncompressed chunks: the reader's message-by-message (pread) path
    path = folder / "fuzz_big.bag"
    with Writer(path, chunk_threshold=1 << 20, overwrite=True) as w:
        c = w.add_connection("/big", "std_msgs/String")
        for i in range(3):
            w.write(c, 10**9 + i, serialize(text(data=chr(65 + i) * 70_000)))
    out.append(path)
    return out


def mutate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    """One damaged copy of ``data`` and a description of the damage."""
    kind = rng.choice(["truncate", "flip", "flips", "length", "zero", "splice"])
    buf = bytearray(data)
    n = len(buf)
    if kind == "truncate":
        cut = rng.randrange(0, n)
        return f"truncate@{cut}", bytes(buf[:cut])
    if kind == "flip":
        pos = rng.randrange(n)
        buf[pos] ^= 1 << rng.randrange(8)
        return f"flip@{pos}", bytes(buf)
    if kind == "flips":
        spots = [rng.randrange(n) for _ in range(rng.randint(2, 16))]
        for pos in spots:
            buf[pos] = rng.randrange(256)
        return f"bytes@{spots}", bytes(buf)
    if kind == "length":  # a plausible 4-byte field set to a huge or off-by-a-little value
        pos = rng.randrange(max(1, n - 4))
        value = rng.choice([0xFFFFFFFF, 0x7FFFFFFF, 0x10000000, rng.randrange(1 << 20), 0])
        buf[pos : pos + 4] = value.to_bytes(4, "little")
        return f"u32@{pos}={value}", bytes(buf)
    if kind == "zero":
        pos = rng.randrange(n)
        size = rng.randint(1, 256)
        buf[pos : pos + size] = bytes(min(size, n - pos))
        return f"zero@{pos}+{size}", bytes(buf)
    pos, src = rng.randrange(n), rng.randrange(n)
    size = rng.randint(1, 128)
    buf[pos : pos + size] = data[src : src + size]
    return f"splice@{pos}<-{src}+{size}", bytes(buf)


def exercise(path: Path) -> str:
    """Read a (damaged) bag every way the tools do; 'ok' or 'error' (a clean BagError)."""
    outcome = "ok"
    for recover in (False, True):
        try:
            with Reader(path, recover=recover) as reader:
                format_text(reader, str(path), freq=True)
                format_yaml(reader, str(path))
                decoder = Decoder()
                for i, (conn, _, data) in enumerate(reader.messages()):
                    if i < 8:
                        try:
                            decoder.decode(conn, data)
                        except BagError:
                            pass
        except BagError as exc:
            if "\n" in str(exc) or not str(exc).startswith(str(path)):
                raise AssertionError(f"error is not one line naming the file: {exc!r}") from None
            outcome = "error"
    return outcome


def run(sources: list[Path], cases: int, seed: int, folder: Path, max_seconds: float = 2.0) -> int:
    rng = random.Random(seed)
    originals = [(p, p.read_bytes()) for p in sources]
    counts = {"ok": 0, "error": 0}
    failures: list[str] = []
    slowest = 0.0
    target = folder / "case.bag"
    start = time.perf_counter()
    for i in range(cases):
        src, data = originals[i % len(originals)]
        desc, damaged = mutate(data, rng)
        target.write_bytes(damaged)
        t0 = time.perf_counter()
        try:
            counts[exercise(target)] += 1
        except Exception as exc:  # everything but BagError is a bug
            failures.append(
                f"{src.name} {desc}: {type(exc).__name__}: {exc}\n{traceback.format_exc(limit=-3)}"
            )
        took = time.perf_counter() - t0
        slowest = max(slowest, took)
        if took > max_seconds:
            failures.append(f"{src.name} {desc}: took {took:.1f} s")
    elapsed = time.perf_counter() - start
    print(
        f"fuzz (seed {seed}): {cases} cases over {len(sources)} bags in {elapsed:.1f} s: "
        f"{counts['ok']} read, {counts['error']} clean errors, {len(failures)} failures; "
        f"slowest case {slowest * 1000:.0f} ms"
    )
    for failure in failures[:10]:
        print("FAIL", failure)
    return 1 if failures else 0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("bags", nargs="*", type=Path, help="bags to damage (default: small bags of ours)")
    parser.add_argument("--cases", type=int, default=20000)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="small bags only (the test-suite run)")
    parser.add_argument("--memory-limit", type=int, default=2048, help="address-space cap in MiB (0: none)")
    args = parser.parse_args()
    if args.memory_limit:
        cap = args.memory_limit << 20
        resource.setrlimit(resource.RLIMIT_AS, (cap, cap))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        sources = small_bags(folder) + list(args.bags)
        return run(sources, args.cases, args.seed, folder)


if __name__ == "__main__":
    sys.exit(main())
