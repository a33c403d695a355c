"""Bag benchmarks: read throughput against rosbags and Debian's rosbag, play and record over the graph.

    python bench/bag.py              # everything
    python bench/bag.py --only read  # read | play | record

Read: a 100,000-message bag (baxter_core_msgs/EndpointState, 168 B) and a 300-image bag
(640x400 rgb8), warm cache, best of 3; hrc_bridge raw iteration vs ``rosbags.rosbag1.Reader``
iteration vs Debian's ``rosbag.Bag.read_messages(raw=True)`` (subprocess ``/usr/bin/python3``), and
decoded messages vs rosbags + ``deserialize_ros1`` vs Debian's decoded ``read_messages``.
Goals: >= 0.8x rosbags, >= 2x Debian.

Play: ``bag play --immediate`` of 100,000 small messages (goal 50,000 msgs/s), and the lateness of
each publication against the bag's schedule at rate 1 (goal p99 < 2 ms).
Record: ``bag record`` of 1 kHz small messages plus two 30 Hz 640x400 image streams for 10 s;
nothing may be dropped.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEBIAN = "/usr/bin/python3"


def make_bags(folder: Path) -> tuple[Path, Path]:
    from hrc_bridge.bag import Writer
    from hrc_bridge.msg import get_message_class, serialize

    small = folder / "small.bag"
    images = folder / "images.bag"
    ep = get_message_class("baxter_core_msgs/EndpointState")()
    ep.header.frame_id = "base"
    with Writer(small) as w:
        c = w.add_connection(
            "/robot/limb/left/endpoint_state", "baxter_core_msgs/EndpointState", callerid="/realtime_loop"
        )
        for i in range(100_000):
            ep.header.seq = i
            ep.pose.position.x = i * 1e-3
            w.write(c, 10**9 * 100 + i * 10**7, serialize(ep))
    img_cls = get_message_class("sensor_msgs/Image")
    import numpy as np

    pixels = (np.arange(640 * 400 * 3) % 251).astype(np.uint8).tobytes()
    with Writer(images) as w:
        c = w.add_connection("/cameras/left_hand_camera/image", "sensor_msgs/Image", callerid="/cam")
        for i in range(300):
            img = img_cls(height=400, width=640, encoding="rgb8", step=1920, data=pixels)
            img.header.seq = i
            w.write(c, 10**9 * 100 + i * 33_000_000, serialize(img))
    return small, images


def best(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def read_ours(path: Path, decode: bool) -> int:
    from hrc_bridge.bag import Decoder, Reader

    n = 0
    with Reader(path) as r:
        if decode:
            dec = Decoder()
            for conn, _, data in r.messages():
                dec.decode(conn, data)
                n += 1
        else:
            for _ in r.messages():
                n += 1
    return n


def read_rosbags(path: Path, decode: bool) -> int:
    from rosbags.rosbag1 import Reader

    from hrc_bridge.msg import typestore

    ts = typestore()
    n = 0
    with Reader(path) as r:
        for conn, _, data in r.messages():
            if decode:
                ts.deserialize_ros1(data, conn.msgtype)
            n += 1
    return n


_DEBIAN_READ = r"""
import json, sys, time, rosbag
path = sys.argv[1]
out = {}
for decode in (False, True):
    best = 1e9
    for _ in range(3):
        t0 = time.perf_counter(); n = 0
        with rosbag.Bag(path) as b:
            for _ in b.read_messages(raw=not decode):
                n += 1
        best = min(best, time.perf_counter() - t0)
    out["decoded" if decode else "raw"] = best
print(json.dumps(out))
"""


def read_debian(path: Path) -> dict[str, float] | None:
    if not os.path.exists(DEBIAN):
        return None
    env = {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/tmp")}
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        import oracle  # genpy classes for baxter_core_msgs

        env["PYTHONPATH"] = oracle._build_cache().joinpath("python").as_posix() if oracle.ROS1 else ""
    except Exception:
        pass
    result = subprocess.run(
        [DEBIAN, "-c", _DEBIAN_READ, str(path)], capture_output=True, text=True, timeout=600, env=env
    )
    if result.returncode != 0:
        print(f"  (Debian rosbag unavailable: {result.stderr.strip().splitlines()[-1:]})")
        return None
    return json.loads(result.stdout)


def bench_read(folder: Path) -> None:
    small, images = make_bags(folder)
    for name, path, count in (("100k EndpointState", small, 100_000), ("300 images 640x400", images, 300)):
        deb = read_debian(path)
        for decode in (False, True):
            kind = "decoded" if decode else "raw"
            ours = best(lambda p=path, d=decode: read_ours(p, d))
            rb = best(lambda p=path, d=decode: read_rosbags(p, d))
            line = (
                f"read {name:<20} {kind:<8} hrc_bridge {count / ours:>10,.0f} msg/s   "
                f"rosbags {count / rb:>10,.0f} msg/s   ratio {rb / ours:5.2f}x (goal >= 0.8)"
            )
            if deb:
                line += (f"   Debian rosbag {count / deb[kind]:>9,.0f} msg/s"
                         f"   ratio {deb[kind] / ours:5.2f}x (goal >= 2)")
            print(line, flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=["read", "play", "record"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if args.only in (None, "read"):
            bench_read(folder)
        if args.only in (None, "play"):
            from hrc_bridge.bag.benchmarks import bench_play

            bench_play(folder)
        if args.only in (None, "record"):
            from hrc_bridge.bag.benchmarks import bench_record

            bench_record(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
