"""Memory: peak RSS of the session's processes and of the bag tools on a 2 GB bag; growth over time.

    python bench/memory.py                    # 30-minute session, 2 GB bag, 60 s record
    python bench/memory.py --minutes 5 --bag-gb 0.5 --record-seconds 20 --only bag

Parts (each a real process; peak RSS is the kernel's high-water mark of that process, ``VmHWM``
while it runs or ``ru_maxrss`` from ``wait4`` when it ends):

- ``session``: ``hrc-bridge demo`` (supportive.launch: the robot process ``action-provider``, the
  planner ``supportive-controller``, the builder), run again and again for ``--minutes`` (default
  30). Every ``--sample`` seconds (default 60) the RSS of each process is read; per process: peak,
  the first sample after ``--warmup`` seconds, the last one, and growth last / first (goal < 5 %).
- ``bag``: a bag of ``--bag-gb`` GB (default 2: 640x400 rgb8 images and 100-byte strings, 100
  strings per image) is written in a temporary directory (deleted at the end), then ``bag info``,
  ``bag play --immediate`` and ``bag filter`` (the strings only) run on it (goal: peak RSS < 300 MB).
- ``record``: ``bag record`` of a 1 kHz string topic and two 640x400 rgb8 streams at 30 Hz for
  ``--record-seconds`` (default 60), RSS sampled every 5 s (peak, and growth from the 10 s sample to
  the last). Every message carries its publisher's sequence number (in the string, in the image's
  ``header.seq``): the bag is read back and, per topic, the messages missing between the first and
  the last one recorded are counted (goal: none), beside the recorder's own ``dropped`` count and
  its CPU time.

The free space of the temporary directory is checked before the bag is written.
"""

from __future__ import annotations

import argparse
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from hrc_bridge.msgs.sensor_msgs.msg import Image
from hrc_bridge.msgs.std_msgs.msg import String

from hrc_bridge.bag import Bag, Reader
from hrc_bridge.transport.clock import Time

GOAL_BAG_MB = 300.0
GOAL_GROWTH = 0.05

PUBLISHER = r"""
import sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.sensor_msgs.msg import Image
rospy.init_node("memory_load")
fast = rospy.Publisher("/load/fast", String, queue_size=None)
cams = [rospy.Publisher("/load/camera%d" % i, Image, queue_size=None) for i in range(2)]
image = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(640 * 400 * 3))
pad = "x" * 90
print("ready", flush=True)
t0 = time.time()
tick = frame = 0
while not rospy.is_shutdown():
    fast.publish(String("%010d" % tick + pad))  # 100 bytes, numbered
    if tick % 100 in (0, 33, 66):  # 30 Hz
        image.header.seq = frame
        for p in cams:
            p.publish(image)
        frame += 1
    tick += 1
    delay = t0 + tick * 0.001 - time.time()
    if delay > 0:
        time.sleep(delay)
"""


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def hrc(*args: str) -> list[str]:
    return [sys.executable, "-m", "hrc_bridge", *args]


def rss_mb(pid: int) -> tuple[float, float]:
    """``(VmRSS, VmHWM)`` of a live process in MB (``(0, 0)`` once it is gone)."""
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return 0.0, 0.0
    values = {}
    for line in text.splitlines():
        key, _, rest = line.partition(":")
        if key in ("VmRSS", "VmHWM"):
            values[key] = int(rest.split()[0]) / 1024
    return values.get("VmRSS", 0.0), values.get("VmHWM", 0.0)


def run_peak(argv: list[str], env: dict[str, str], timeout: float) -> tuple[int, float, float, str]:
    """Run ``argv`` to its end: ``(exit code, peak RSS MB, wall s, last stderr line)``."""
    t0 = time.monotonic()
    proc = subprocess.Popen(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    timer = threading.Timer(timeout, proc.kill)
    timer.start()
    assert proc.stderr is not None
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    timer.cancel()
    proc.returncode = os.waitstatus_to_exitcode(status)
    last = (err.strip().splitlines() or [""])[-1]
    return proc.returncode, usage.ru_maxrss / 1024, time.monotonic() - t0, last


def children(pid: int) -> list[int]:
    """Every descendant of ``pid`` (from /proc)."""
    kids: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            ppid = int((entry / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        kids.setdefault(ppid, []).append(int(entry.name))
    out, todo = [], [pid]
    while todo:
        for kid in kids.get(todo.pop(), []):
            out.append(kid)
            todo.append(kid)
    return out


def role(pid: int) -> str | None:
    try:
        argv = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return None
    words = [a.decode(errors="replace") for a in argv]
    for name in ("action-provider", "supportive-controller", "builder"):
        if name in words or any(w.endswith(f"/{name}") for w in words):
            return name
    if "demo" in words:
        return "demo"
    return None


@dataclass
class Series:
    """RSS samples of one process instance."""

    name: str
    pid: int
    samples: list[tuple[float, float]] = field(default_factory=list)  # (seconds since its start, MB)
    peak: float = 0.0

    def growth(self, warmup: float) -> tuple[float, float, float] | None:
        """``(first after warm-up, last, growth)``; None with fewer than two samples after warm-up."""
        late = [mb for t, mb in self.samples if t >= warmup]
        if len(late) < 2:
            return None
        return late[0], late[-1], late[-1] / late[0] - 1.0


def session(minutes: float, sample: float, warmup: float, realtime: float, tmp: Path) -> list[Series]:
    """Sessions of ``hrc-bridge demo`` back to back for ``minutes``, each process sampled."""
    series: dict[int, Series] = {}
    started: dict[int, float] = {}
    end = time.monotonic() + minutes * 60
    runs = 0
    while time.monotonic() < end:
        runs += 1
        env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(free_port()), PYTHONUNBUFFERED="1")
        demo = subprocess.Popen(hrc("demo", "--condition", "both", "--realtime", str(realtime),
                                    "--out", str(tmp / f"session{runs}"),
                                    "--timeout", str(minutes * 60 + 600)),
                                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                start_new_session=True)
        next_sample = time.monotonic()
        while demo.poll() is None and time.monotonic() < end:
            now = time.monotonic()
            for pid in [demo.pid, *children(demo.pid)]:
                name = role(pid)
                if name is None:
                    continue
                rss, hwm = rss_mb(pid)
                if not rss:
                    continue
                s = series.setdefault(pid, Series(name, pid))
                started.setdefault(pid, now)
                s.peak = max(s.peak, hwm)
                if now >= next_sample:
                    s.samples.append((now - started[pid], rss))
            if now >= next_sample:
                next_sample = now + sample
            time.sleep(1.0)
        if demo.poll() is None:
            os.killpg(demo.pid, signal.SIGINT)
            try:
                demo.wait(30)
            except subprocess.TimeoutExpired:
                os.killpg(demo.pid, signal.SIGKILL)
                demo.wait(10)
    return list(series.values())


def write_bag(path: Path, gigabytes: float) -> tuple[int, float]:
    """A bag of about ``gigabytes`` GB: images and strings interleaved; ``(messages, seconds)``."""
    image = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(640 * 400 * 3))
    text = String("x" * 100)
    images = int(gigabytes * 1e9 / (len(image.data) + 100 * 150))
    t0 = time.monotonic()
    n = 0
    with Bag(str(path), "w") as bag:
        for i in range(images):
            stamp = Time(1_700_000_000 + i // 30, (i % 30) * 33_000_000)
            bag.write("/camera/image", image, stamp)
            for _ in range(100):
                bag.write("/strings", text, stamp)
            n += 101
    return n, time.monotonic() - t0


def bag_tools(gigabytes: float, tmp: Path) -> list[tuple[str, int, float, float, str]]:
    need = gigabytes * 1.2e9 + 0.1e9
    free = shutil.disk_usage(tmp).free
    if free < need:
        raise SystemExit(f"bench/memory.py: {tmp} has {free / 1e9:.1f} GB free, "
                         f"the bag needs {need / 1e9:.1f} GB")
    bag = tmp / "big.bag"
    count, seconds = write_bag(bag, gigabytes)
    size = bag.stat().st_size
    print(f"  generated {bag.name}: {size / 1e9:.2f} GB, {count} messages in {seconds:.1f} s")
    env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(free_port()))
    out = []
    for name, argv in (("bag info", hrc("bag", "info", str(bag))),
                       ("bag play --immediate", hrc("bag", "play", "--immediate", "-q", str(bag))),
                       ("bag filter (strings)", hrc("bag", "filter", str(bag), str(tmp / "strings.bag"),
                                                    "topic == '/strings'"))):
        code, peak, wall, err = run_peak(argv, env, timeout=3600)
        out.append((name, code, peak, wall, err))
    return out


@dataclass
class Recorded:
    """What ``bag record`` did: exit code, bag size, RSS series, wall and CPU time, what it wrote."""

    code: int
    mb: float
    series: Series
    wall: float
    cpu: float
    summary: str
    #: topic -> (messages in the bag, missing between the first and the last sequence number)
    topics: dict[str, tuple[int, int]]


def sequence_numbers(path: Path) -> dict[str, tuple[int, int]]:
    """Per topic of a bag of the record case: ``(messages, missing)``, from the numbers they carry.

    A string's number is its first 10 characters (after the uint32 length); an image's is its
    ``header.seq`` (the first uint32 of the message).
    """
    seen: dict[str, set[int]] = {}
    with Reader(path) as reader:
        for conn, _, data in reader.messages():
            if conn.topic == "/load/fast":
                number = int(data[4:14])
            else:
                number = int.from_bytes(data[:4], "little")
            seen.setdefault(conn.topic, set()).add(number)
    return {topic: (len(nums), max(nums) - min(nums) + 1 - len(nums)) for topic, nums in seen.items()}


def record(seconds: float, tmp: Path) -> Recorded:
    env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(free_port()), PYTHONUNBUFFERED="1")
    load = subprocess.Popen([sys.executable, "-c", PUBLISHER], env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, start_new_session=True)
    try:
        assert load.stdout is not None
        load.stdout.readline()
        out = tmp / "record.bag"
        rec = subprocess.Popen(hrc("bag", "record", "-O", str(out), "/load/fast", "/load/camera0",
                                   "/load/camera1"), env=env, stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
        series = Series("bag record", rec.pid)
        assert rec.stderr is not None
        lines = []
        for line in rec.stderr:  # timed from its first write ("Recording to ...")
            lines.append(line)
            if line.startswith("Recording to"):
                break
        t0 = time.monotonic()
        while time.monotonic() - t0 < seconds and rec.poll() is None:
            time.sleep(5.0)
            rss, _ = rss_mb(rec.pid)
            series.samples.append((time.monotonic() - t0, rss))
        rec.send_signal(signal.SIGINT)
        tail: list[str] = []
        reader = threading.Thread(target=lambda: tail.extend(rec.stderr or []), daemon=True)
        reader.start()  # its summary must not block it
        _, status, usage = os.wait4(rec.pid, 0)
        wall = time.monotonic() - t0
        reader.join(10)
        rec.returncode = os.waitstatus_to_exitcode(status)
        series.peak = usage.ru_maxrss / 1024
        size = out.stat().st_size if out.exists() else 0
        summary = next((line.strip() for line in tail if line.startswith("Recorded")), "no summary")
        topics = sequence_numbers(out) if out.exists() else {}
        return Recorded(rec.returncode, size / 1e6, series, wall, usage.ru_utime + usage.ru_stime,
                        summary, topics)
    finally:
        os.killpg(load.pid, signal.SIGINT)
        try:
            load.wait(10)
        except subprocess.TimeoutExpired:
            os.killpg(load.pid, signal.SIGKILL)


def verdict(ok: bool) -> str:
    return "met" if ok else "NOT met"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--minutes", type=float, default=30.0, help="session length to watch (default: 30)")
    p.add_argument("--sample", type=float, default=60.0, help="seconds between RSS samples (default: 60)")
    p.add_argument("--warmup", type=float, default=60.0,
                   help="seconds of a process's life before its growth baseline sample (default: 60)")
    p.add_argument("--realtime", type=float, default=1.0,
                   help="real-time factor of the sessions' robot simulation (default: 1, real time)")
    p.add_argument("--bag-gb", type=float, default=2.0, help="size of the generated bag (default: 2)")
    p.add_argument("--record-seconds", type=float, default=60.0, help="length of bag record (default: 60)")
    p.add_argument("--tmp", default=tempfile.gettempdir(), help="where the bags are written (deleted after)")
    p.add_argument("--only", choices=["session", "bag", "record"], action="append",
                   help="run only these parts (repeatable)")
    args = p.parse_args(argv)
    parts = set(args.only or ["session", "bag", "record"])
    load = os.getloadavg()
    print(f"memory benchmark (load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, "
          f"{os.cpu_count()} CPUs)")
    with tempfile.TemporaryDirectory(prefix="bench_memory_", dir=args.tmp) as tmpdir:
        tmp = Path(tmpdir)
        if "bag" in parts:
            print(f"bag tools on a generated {args.bag_gb:g} GB bag (goal: peak RSS < {GOAL_BAG_MB:.0f} MB)")
            for name, code, peak, wall, err in bag_tools(args.bag_gb, tmp):
                status = f"exit {code}" + (f" ({err})" if code else "")
                print(f"  {name:<22} peak RSS {peak:7.1f} MB  {wall:6.1f} s  {status:<8}  "
                      f"{verdict(peak < GOAL_BAG_MB and code == 0)}")
            for leftover in tmp.glob("*.bag"):
                leftover.unlink()
        if "record" in parts:
            r = record(args.record_seconds, tmp)
            print(f"bag record of 1 kHz strings + 2 x 640x400 rgb8 at 30 Hz for {r.wall:.0f} s "
                  f"(goal: peak RSS < {GOAL_BAG_MB:.0f} MB, growth < {GOAL_GROWTH:.0%}, nothing missing)")
            g = r.series.growth(10.0)
            grown = f"RSS {g[0]:.1f} -> {g[1]:.1f} MB ({g[2]:+.1%})" if g else "too short for growth"
            missing = sum(m for _, m in r.topics.values())
            ok = r.series.peak < GOAL_BAG_MB and (g is None or g[2] < GOAL_GROWTH) and not missing \
                and r.code == 0 and len(r.topics) == 3
            print(f"  bag record             peak RSS {r.series.peak:7.1f} MB  {grown}  bag {r.mb:.0f} MB  "
                  f"CPU {r.cpu:.1f} s  exit {r.code}  {verdict(ok)}")
            print("    RSS samples (s, MB): " + " ".join(f"{t:.0f}:{mb:.0f}" for t, mb in r.series.samples))
            for topic, (count, lost) in sorted(r.topics.items()):
                print(f"    {topic:<16} {count:7d} messages in the bag, {lost} missing between the first "
                      "and the last")
            print(f"    recorder: {r.summary}")
            for leftover in tmp.glob("*.bag"):
                leftover.unlink()
        if "session" in parts:
            print(f"session: hrc-bridge demo (conditions A and B, real-time factor {args.realtime:g}) "
                  f"back to back for {args.minutes:g} min, RSS every {args.sample:g} s "
                  f"(goal: growth < {GOAL_GROWTH:.0%} after {args.warmup:g} s of warm-up)")
            for s in sorted(session(args.minutes, args.sample, args.warmup, args.realtime, tmp),
                            key=lambda s: (s.name, s.pid)):
                g = s.growth(args.warmup)
                life = s.samples[-1][0] if s.samples else 0.0
                grown = (f"RSS {g[0]:6.1f} -> {g[1]:6.1f} MB ({g[2]:+.1%})  {verdict(g[2] < GOAL_GROWTH)}"
                         if g else "too short-lived for a growth figure")
                print(f"  {s.name:<22} pid {s.pid:<7} peak RSS {s.peak:7.1f} MB  "
                      f"sampled {len(s.samples):3d} times over {life / 60:5.1f} min  {grown}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
