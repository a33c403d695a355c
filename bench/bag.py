"""Bag benchmarks: read throughput against rosbags and Debian's rosbag, play and record over the graph.

    python bench/bag.py              # everything
    python bench/bag.py --only read  # read | play | record

Read: a 100,000-message bag (baxter_core_msgs/EndpointState, 168 B) and a 300-image bag
(640x400 rgb8), warm cache, best of 3; hrc_bridge raw iteration vs ``rosbags.rosbag1.Reader``
iteration vs Debian's ``rosbag.Bag.read_messages(raw=True)`` (subprocess ``/usr/bin/python3``), and
decoded messages vs rosbags + ``deserialize_ros1`` vs Debian's decoded ``read_messages``. Every
reader touches every message alike (its length and one byte of its data; ``msg.data`` when
decoded) and the checksums must agree. Goals: >= 0.8x rosbags, >= 2x Debian.

Play, like for like: ``hrc-bridge bag play`` and Debian's ``rosbag play`` (the C++ player, with its
own ``rosmaster`` started beforehand) each play the same bag (100,000 EndpointState messages; 300
640x400 rgb8 images) with ``--immediate --wait-for-subscribers -d 0 -q`` to one subscriber in
another process: an hrc_bridge ``RawSubscriber`` for ours, a rospy ``AnyMsg`` subscriber (Debian's
``/usr/bin/python3``) for the C++ player (with ``--queue 1000000``, so that its outgoing queue of
100 drops nothing the slower rospy subscriber has not taken yet). Both are timed on CLOCK_MONOTONIC
from just before the command starts to the last message received ("wall"), and from the first to the
last message received ("own": the player's time without start-up and discovery); best of 3, the
ratio is C++ time over ours (goal >= 1x on both). Then the lateness of each publication against the
bag's schedule at rate 1 (goal p99 < 2 ms): when ``publish`` returned in the player, and when the
message arrived at a subscriber in another process (both on the system-wide monotonic clock).
Millisecond timing needs a quiet machine: the load average and nice value are printed beside it, and
how long the player thread waited for a CPU (run queue) during the timed play; ``nice -n -5`` helps
on a shared machine. Where permitted (root, CAP_SYS_NICE or an rtprio limit) the timed play is run a
second time with the player under SCHED_FIFO priority 1, which isolates the player's own timing from
the other processes.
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


def best(fn, repeat: int = 3) -> tuple[float, object]:
    """Best time of ``repeat`` runs, and what the last run returned."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return min(times), result


# Every reader touches each message the same way: its length plus one byte from the middle of its
# data (of ``msg.data`` for decoded images, whose pixels are the payload), so a reader that hands out
# views is not credited for data it never looked at; the sums must agree between readers.
def touch_raw(data) -> int:
    return len(data) + int(data[len(data) // 2])


def touch_msg(msg) -> int:
    data = getattr(msg, "data", None)
    if data is None:  # EndpointState: the header is what every consumer reads first
        return msg.header.seq
    return len(data) + int(data[len(data) // 2])


def read_ours(path: Path, decode: bool) -> int:
    from hrc_bridge.bag import Decoder, Reader

    acc = 0
    with Reader(path) as r:
        if decode:
            dec = Decoder()
            for conn, _, data in r.messages():
                acc += touch_msg(dec.decode(conn, data))
        else:
            for _, _, data in r.messages():
                acc += touch_raw(data)
    return acc


def read_rosbags(path: Path, decode: bool) -> int:
    from rosbags.rosbag1 import Reader

    from hrc_bridge.msg import typestore

    ts = typestore()
    acc = 0
    with Reader(path) as r:
        for conn, _, data in r.messages():
            if decode:
                acc += touch_msg(ts.deserialize_ros1(data, conn.msgtype))
            else:
                acc += touch_raw(data)
    return acc


_DEBIAN_READ = r"""
import json, sys, time, rosbag
def touch_raw(data):
    return len(data) + int(data[len(data) // 2])
def touch_msg(msg):
    data = getattr(msg, "data", None)
    if data is None:
        return msg.header.seq
    return len(data) + int(data[len(data) // 2])
path = sys.argv[1]
out = {}
for decode in (False, True):
    best = 1e9
    for _ in range(3):
        t0 = time.perf_counter(); acc = 0
        with rosbag.Bag(path) as b:
            for _, m, _ in b.read_messages(raw=not decode):
                acc += touch_msg(m) if decode else touch_raw(m[1])
        best = min(best, time.perf_counter() - t0)
    out["decoded" if decode else "raw"] = best
    out["sum_decoded" if decode else "sum_raw"] = acc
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
            ours, sum_ours = best(lambda p=path, d=decode: read_ours(p, d))
            rb, sum_rb = best(lambda p=path, d=decode: read_rosbags(p, d))
            sums = {sum_ours, sum_rb} | ({deb[f"sum_{kind}"]} if deb else set())
            if len(sums) != 1:
                raise SystemExit(f"readers disagree on {name} {kind}: checksums {sums}")
            line = (
                f"read {name:<20} {kind:<8} hrc_bridge {count / ours:>10,.0f} msg/s   "
                f"rosbags {count / rb:>10,.0f} msg/s   ratio {rb / ours:5.2f}x (goal >= 0.8)"
            )
            if deb:
                line += (
                    f"   Debian rosbag {count / deb[kind]:>9,.0f} msg/s"
                    f"   ratio {deb[kind] / ours:5.2f}x (goal >= 2)"
                )
            print(line, flush=True)


def _graph_env() -> dict[str, str]:
    import socket

    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port = sock.getsockname()[1]
    os.environ["HRC_BRIDGE_ZENOH_PORT"] = str(port)
    return dict(os.environ, PYTHONUNBUFFERED="1")


_ARRIVALS = r"""
import json, sys, time
from hrc_bridge import rospy
from hrc_bridge.transport.topics import RawSubscriber
rospy.init_node("arrivals", anonymous=True)
expect = int(sys.argv[2])
arrived = [None] * expect
last = [time.perf_counter()]
def cb(data, info):
    now = time.perf_counter()  # CLOCK_MONOTONIC: the player's clock too
    i = int.from_bytes(data, "little")
    if 0 <= i < expect:
        arrived[i] = now
    last[0] = now
RawSubscriber(sys.argv[1], cb)
print("ready", flush=True)
deadline = time.perf_counter() + 120
while None in arrived and time.perf_counter() < deadline and time.perf_counter() - last[0] < 5:
    time.sleep(0.01)
print(json.dumps(arrived), flush=True)
"""


def _run_queue_seconds() -> float:
    """Time this thread has spent runnable but not running (Linux schedstat; 0 elsewhere).

    Lateness that matches it is the machine's, not the player's: on a shared machine the OS can
    hold a runnable thread off the CPU for tens of ms, whatever the player does.
    """
    try:
        with open("/proc/thread-self/schedstat") as f:
            return int(f.read().split()[1]) / 1e9
    except (OSError, IndexError, ValueError):
        return 0.0


def _percentiles(values: list[float]) -> str:
    late = sorted(values)
    p50, p99, worst = late[len(late) // 2], late[int(len(late) * 0.99)], late[-1]
    return f"p50 {p50 * 1e3:.3f} ms, p99 {p99 * 1e3:.3f} ms (goal < 2 ms), max {worst * 1e3:.3f} ms"


def _small_bag(path: Path, n: int, hz: float, topic: str = "/small") -> Path:
    from hrc_bridge.bag import Writer

    with Writer(path, overwrite=True) as w:
        c = w.add_connection(topic, "std_msgs/Int32", callerid="/bench")
        step = round(1e9 / hz)
        for i in range(n):
            w.write(c, 10**9 * 100 + i * step, i.to_bytes(4, "little"))
    return path


def _listener(script: str, topic: str, n: int, env: dict[str, str]) -> subprocess.Popen:
    """A subscriber script in its own process, returned once it printed its ready line."""
    proc = subprocess.Popen(
        [sys.executable, "-c", script, topic, str(n)],
        env=env,
        stdout=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    assert proc.stdout is not None
    proc.stdout.readline()
    return proc


_LAST_OURS = r"""
import json, sys, time
from hrc_bridge import rospy
from hrc_bridge.transport.topics import RawSubscriber
rospy.init_node("last", anonymous=True)
n, first, last = [0], [None], [None]
def cb(data, info):
    now = time.clock_gettime(time.CLOCK_MONOTONIC)
    if first[0] is None:
        first[0] = now
    n[0] += 1
    last[0] = now
RawSubscriber(sys.argv[1], cb, queue_size=None)
print("ready", flush=True)
expect, deadline = int(sys.argv[2]), time.monotonic() + 300
while n[0] < expect and time.monotonic() < deadline and (last[0] is None or time.monotonic() - last[0] < 30):
    time.sleep(0.001)
print(json.dumps({"n": n[0], "first": first[0], "last": last[0]}), flush=True)
"""

_LAST_ROSPY = r"""
import json, sys, time
import rospy
rospy.init_node("last", anonymous=True, disable_signals=True)
n, first, last = [0], [None], [None]
def cb(msg):
    now = time.clock_gettime(time.CLOCK_MONOTONIC)
    if first[0] is None:
        first[0] = now
    n[0] += 1
    last[0] = now
rospy.Subscriber(sys.argv[1], rospy.AnyMsg, cb, queue_size=None, tcp_nodelay=True)
print("ready", flush=True)
expect, deadline = int(sys.argv[2]), time.monotonic() + 300
while n[0] < expect and time.monotonic() < deadline and (last[0] is None or time.monotonic() - last[0] < 30):
    time.sleep(0.001)
print(json.dumps({"n": n[0], "first": first[0], "last": last[0]}), flush=True)
"""

PLAY_FLAGS = ["--immediate", "--wait-for-subscribers", "-d", "0", "-q"]


def _one_play(player: list[str], subscriber: list[str], topic: str, n: int, env: dict[str, str]) -> dict:
    """One timed run: the subscriber ready first, then the player command; wall and own seconds."""
    sub = subprocess.Popen([*subscriber, topic, str(n)], env=env, stdout=subprocess.PIPE, text=True,
                           start_new_session=True)
    try:
        assert sub.stdout is not None
        sub.stdout.readline()  # ready
        t0 = time.clock_gettime(time.CLOCK_MONOTONIC)
        play = subprocess.run([*player, *PLAY_FLAGS], env=env, capture_output=True, text=True, timeout=600)
        result = json.loads(sub.stdout.readline() or "{}")
    finally:
        sub.kill()
        sub.wait(timeout=10)
    if play.returncode != 0 or not result.get("last"):
        return {"n": result.get("n", 0), "error": (play.stderr or "no message received").strip()[-300:]}
    return {"n": result["n"], "wall": result["last"] - t0, "own": result["last"] - result["first"]}


def _best(runs: list[dict]) -> dict:
    good = [r for r in runs if "wall" in r]
    if not good:
        return runs[-1]
    return {"n": min(r["n"] for r in good), "wall": min(r["wall"] for r in good),
            "own": min(r["own"] for r in good)}


def bench_play_like_for_like(folder: Path, repeat: int = 3) -> None:
    """Ours and the C++ player, the same bag to one subscriber process each (see the module doc)."""
    small, images = make_bags(folder)
    env = _graph_env()
    cases = [("100k small", small, "/robot/limb/left/endpoint_state", 100_000),
             ("300 images", images, "/cameras/left_hand_camera/image", 300)]
    try:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        import oracle
        ros1 = oracle.ROS1
    except ImportError:
        ros1 = False
    ours_cmd = [sys.executable, "-m", "hrc_bridge", "bag", "play"]
    load = os.getloadavg()[0]
    print(f"play like for like (load {load:.2f}; best of {repeat}; ratio = C++ / ours)", flush=True)
    print(f"  {'bag':<11} {'player':<26} {'received':>9} {'wall s':>8} {'own s':>8}", flush=True)
    for label, bag, topic, n in cases:
        ours = _best([_one_play([*ours_cmd, str(bag)], [sys.executable, "-c", _LAST_OURS], topic, n, env)
                      for _ in range(repeat)])
        rows = [("hrc-bridge bag play", ours)]
        cpp = None
        if ros1:
            with tempfile.TemporaryDirectory() as tmp:
                port = oracle.free_port()
                ros = oracle.ros_env(Path(tmp), port)
                master = subprocess.Popen(["/usr/bin/rosmaster", "--core", "-p", str(port)], env=ros,
                                          stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                          start_new_session=True)
                try:
                    time.sleep(1.5)
                    # --queue: the C++ player's outgoing queue (100) would drop what rospy is slow
                    # to take; ours never drops (back-pressure): both deliver everything
                    cpp_cmd = ["/usr/bin/rosbag", "play", "--queue", "1000000", str(bag)]
                    sub = [DEBIAN, "-c", _LAST_ROSPY]
                    cpp = _best([_one_play(cpp_cmd, sub, topic, n, ros) for _ in range(repeat)])
                finally:
                    os.killpg(master.pid, 15)
                    master.wait(timeout=10)
            rows.append(("rosbag play (C++), rospy", cpp))
        for name, r in rows:
            if "wall" in r:
                print(f"  {label:<11} {name:<26} {r['n']:>9,} {r['wall']:>8.3f} {r['own']:>8.3f}", flush=True)
            else:
                print(f"  {label:<11} {name:<26} {r['n']:>9,}  failed: {r['error']}", flush=True)
        if cpp is not None and "wall" in cpp and "wall" in ours:
            print(f"  {label:<11} {'ratio (goal >= 1x)':<26} {'':>9} {cpp['wall'] / ours['wall']:>7.2f}x "
                  f"{cpp['own'] / ours['own']:>7.2f}x", flush=True)
        elif not ros1:
            print(f"  {label:<11} Debian ROS 1 not installed: no C++ player to compare with", flush=True)


def bench_play(folder: Path) -> None:
    from hrc_bridge.bag.play import GraphSink

    bench_play_like_for_like(folder)
    env = _graph_env()
    sink = GraphSink()
    # timing at rate 1: 3 s of 1 kHz, at the publisher and at a subscriber in another process
    for realtime in (False, True):
        if realtime and not _realtime(True):
            print("play rate 1       (real-time priority not permitted: the SCHED_FIFO run is skipped)")
            break
        try:
            _timed_play(folder, env, sink, "SCHED_FIFO 1" if realtime else f"nice {os.nice(0)}")
        finally:
            if realtime:
                _realtime(False)
    sink.close()


def _realtime(on: bool) -> bool:
    """Put this thread under SCHED_FIFO priority 1 (``on``) or back to normal; False if not permitted.

    The player's threads then run whenever they are runnable, so the figure is the player's own
    timing, free of the other processes on a shared machine (rosbag play has no such mode).
    """
    try:
        if on:
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))
        else:
            os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
        return True
    except (AttributeError, OSError):
        return False


def _timed_play(folder: Path, env: dict[str, str], sink, how: str) -> None:
    """3 s of 1 kHz at rate 1: lateness at the publisher and at a subscriber in another process."""
    from hrc_bridge.bag.play import Player, PlayOptions

    n_timed = 3000
    timed = _small_bag(folder / "timed.bag", n_timed, 1000.0, topic="/timed")
    arrivals = _listener(_ARRIVALS, "/timed", n_timed, env)
    try:
        assert arrivals.stdout is not None
        player = Player([timed], PlayOptions(delay=0.5), sink)
        load = os.getloadavg()[0]
        waited = _run_queue_seconds()
        player.run()
        waited = _run_queue_seconds() - waited
        arrived = json.loads(arrivals.stdout.readline() or "[]")
    finally:
        arrivals.kill()
        arrivals.wait(timeout=10)
    print(
        f"play rate 1       {n_timed:,} msgs at 1 kHz (load {load:.2f}, {how}): publish lateness "
        f"{_percentiles(list(player.lateness))}; the player thread waited {waited * 1e3:.1f} ms in all "
        "for a CPU (run queue)",
        flush=True,
    )
    at_sub = [t - (player.started + i * 1e-3) for i, t in enumerate(arrived) if t is not None]
    if at_sub:
        print(
            f"play rate 1       arrival at a subscriber process ({len(at_sub):,}/{n_timed:,} received, "
            f"subscriber at normal priority): lateness {_percentiles(at_sub)}",
            flush=True,
        )
    missing = [i for i, t in enumerate(arrived) if t is None]
    if missing:
        print(f"play rate 1       not received: {len(missing)} messages, indices {missing[0]}..{missing[-1]}",
              flush=True)
    sink.close()


def bench_record(folder: Path) -> None:
    """Record 10 s of 1 kHz Int32 plus two 30 Hz 640x400 rgb8 streams (played from a bag at rate 1)."""
    import numpy as np

    from hrc_bridge.bag import Reader, Writer
    from hrc_bridge.msg import get_message_class, serialize

    env = _graph_env()
    src = folder / "rec_src.bag"
    image = get_message_class("sensor_msgs/Image")
    pixels = (np.arange(640 * 400 * 3) % 251).astype(np.uint8).tobytes()
    seconds = 10
    with Writer(src, overwrite=True) as w:
        small = w.add_connection("/small", "std_msgs/Int32", callerid="/bench")
        cams = [
            w.add_connection(f"/cameras/{s}_hand_camera/image", "sensor_msgs/Image", callerid="/cam")
            for s in ("left", "right")
        ]
        events = [(i * 1_000_000, 0, i) for i in range(seconds * 1000)]
        events += [
            (round(k * 1e9 / 30) + j * 7_000_000, 1 + j, k) for j in (0, 1) for k in range(seconds * 30)
        ]
        for t, which, k in sorted(events):
            if which == 0:
                w.write(small, 10**9 * 100 + t, k.to_bytes(4, "little"))
            else:
                img = image(height=400, width=640, encoding="rgb8", step=1920, data=pixels)
                img.header.seq = k
                w.write(cams[which - 1], 10**9 * 100 + t, serialize(img))
    with Reader(src) as r:
        total = r.message_count
    out = folder / "recorded"
    rec = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "hrc_bridge",
            "bag",
            "record",
            "-O",
            str(out),
            "/small",
            "/cameras/left_hand_camera/image",
            "/cameras/right_hand_camera/image",
        ],
        env=env,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        assert rec.stderr is not None
        while "Recording to" not in rec.stderr.readline():
            pass
        play = subprocess.run(
            [sys.executable, "-m", "hrc_bridge", "bag", "play", "-q", "-d", "1", str(src)],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        time.sleep(1.0)
        rec.send_signal(2)
        report = rec.communicate(timeout=60)[1].strip().splitlines()
    finally:
        if rec.poll() is None:
            rec.kill()
    with Reader(Path(str(out) + ".bag")) as r:
        got = r.message_count
        per_topic = {t: i.count for t, i in r.topics.items()}
    print(
        f"record            {seconds} s of 1 kHz small + 2 x 30 Hz 640x400 rgb8 ({total:,} msgs, "
        f"{2 * 30 * seconds * 768 / 1024:.0f} MB of images): recorded {got:,} = {got / total:.1%} "
        f"{per_topic}; play exit {play.returncode}; recorder: {report[-1] if report else '?'}",
        flush=True,
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=["read", "play", "record"])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        if args.only in (None, "read"):
            bench_read(folder)
        if args.only in (None, "play"):
            bench_play(folder)
        if args.only in (None, "record"):
            bench_record(folder)
    return 0


if __name__ == "__main__":
    sys.exit(main())
