"""ROS 1 bridge benchmark: latency, throughput and the robot's load, bridged and direct in the same run.

    python bench/ros1_bridge.py                      # everything (about 2 minutes on a quiet machine)
    python bench/ros1_bridge.py --only small --only image --count 20000

Needs Debian's ROS 1 (``/usr/bin/python3`` with rospy, ``rosmaster``). Starts a private master on a
free port, ``hrc-bridge ros1-bridge`` and small nodes, all on loopback:

- latency: a rospy node publishes ``std_msgs/String`` pings and times the round trip to the pong
  (``queue_size=None``: synchronous publishing, rospy's fastest). Direct: a rospy echo node.
  Bridged: an hrc_bridge echo node, so each round trip crosses the bridge twice (ROS -> zenoh on
  the ping, zenoh -> ROS on the pong). p50/p99 in ms.
- throughput (``small``: 100-byte Strings; ``image``: 640x400 rgb8 ``sensor_msgs/Image``): one
  publisher sends as fast as it can once its receiver is connected, one ``AnyMsg`` subscriber
  counts. Direct rospy -> rospy; bridged rospy -> hrc_bridge and hrc_bridge -> rospy. Rate from
  the first sent to the last received (one host clock), the number lost, and the bridge's CPU time
  per message over the run (from ``/proc``, idle polling included): on a shared machine the wall
  rate follows the load, the CPU per message much less.
- robot load (``mix``): 20 String topics at 100 Hz and two 640x400 rgb8 streams at 30 Hz, each
  message stamped at sending, received at once by a direct subscriber and across the bridge
  (from rospy: rospy direct, hrc_bridge bridged; from hrc_bridge: hrc_bridge direct, rospy
  bridged); counts and latency percentiles of both, and the bridged p99 minus the direct one.

The bridge runs throughout but is told to leave the direct topics alone (``--deny``): otherwise
it would subscribe to them too and a rospy publisher would write every message twice.
Ratios are bridged / direct, measured in the same run (the machine is shared: expect noise; the
load average at the start is printed).
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEBIAN = "/usr/bin/python3"

PINGER = r"""
import json, sys, threading, time, rospy
from std_msgs.msg import String
n, size, ns = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rospy.init_node("bench_pinger")
got = threading.Event()
box = []
def on_pong(m):
    box.append(m.data)
    got.set()
sub = rospy.Subscriber(ns + "/pong", String, on_pong)
pub = rospy.Publisher(ns + "/ping", String, queue_size=None)
payload = "x" * size
deadline = time.time() + 30
while time.time() < deadline:  # warm up until the echo path is complete
    got.clear()
    pub.publish(String("warm"))
    if got.wait(0.2):
        break
else:
    print(json.dumps({"error": "no pong within 30 s"})); sys.exit(1)
time.sleep(0.3)
rtts = []
for i in range(n):
    got.clear()
    t0 = time.perf_counter()
    pub.publish(String(payload))
    if not got.wait(2.0):
        print(json.dumps({"error": "pong %d lost" % i})); sys.exit(1)
    rtts.append(time.perf_counter() - t0)
print(json.dumps({"rtts": rtts}), flush=True)
"""

ROS_ECHO = r"""
import rospy
from std_msgs.msg import String
rospy.init_node("bench_echo")
pub = rospy.Publisher("/bench/direct/pong", String, queue_size=None)
rospy.Subscriber("/bench/direct/ping", String, pub.publish)
rospy.spin()
"""

HRC_ECHO = r"""
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
rospy.init_node("bench_echo_hrc")
pub = rospy.Publisher("/bench/pong", String, queue_size=10)
rospy.Subscriber("/bench/ping", String, pub.publish)
rospy.spin()
"""

SENDER = r"""
import json, os, sys, time
n, kind, topic, settle, side = int(sys.argv[1]), sys.argv[2], sys.argv[3], float(sys.argv[4]), sys.argv[5]
if side == "hrc":
    from hrc_bridge import rospy
    from hrc_bridge.msgs.std_msgs.msg import String
    from hrc_bridge.msgs.sensor_msgs.msg import Image
else:
    import rospy
    from std_msgs.msg import String
    from sensor_msgs.msg import Image
rospy.init_node("bench_sender")
if kind == "image":
    cls = Image
    msg = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(640 * 400 * 3))
else:
    cls = String
    msg = String("x" * int(kind))
pub = rospy.Publisher(topic, cls, queue_size=None)
deadline = time.time() + 60
while not os.path.exists(sys.argv[6]) and time.time() < deadline:  # the receiver is connected
    time.sleep(0.02)
time.sleep(settle)
t0 = time.time()
for _ in range(n):
    pub.publish(msg)
print(json.dumps({"start": t0, "send_s": time.time() - t0}), flush=True)
deadline = time.time() + 120
while not os.path.exists(sys.argv[6] + ".done") and time.time() < deadline:
    time.sleep(0.05)  # queued messages still leave this process
"""

COUNTER = r"""
import json, sys, threading, time
n, topic = int(sys.argv[1]), sys.argv[2]
if sys.argv[3] == "hrc":
    from hrc_bridge import rospy
else:
    import rospy
rospy.init_node("bench_counter", disable_signals=True)
stamps = []
size = [0]
done = threading.Event()
def cb(m):
    stamps.append(time.time())
    if len(stamps) >= n:
        size[0] = len(m._buff)
        done.set()
sub = rospy.Subscriber(topic, rospy.AnyMsg, cb, queue_size=None)
print("ready", flush=True)
deadline = time.time() + 60
while sub.get_num_connections() == 0 and time.time() < deadline:
    time.sleep(0.02)
open(sys.argv[4], "w").close()
last = 0
deadline = time.time() + 120
while not done.wait(3.0) and time.time() < deadline:
    if stamps and len(stamps) == last:
        break  # nothing new for 3 s: the rest is lost
    last = len(stamps)
print(json.dumps({"received": len(stamps), "last": stamps[-1] if stamps else 0.0, "size": size[0]}),
      flush=True)
open(sys.argv[4] + ".done", "w").close()
"""

# the robot's load: TOPICS small topics at 100 Hz and two 640x400 rgb8 streams at 30 Hz, each
# message stamped with its send time (String data / Image header.stamp)
MIX_SENDER = r"""
import json, os, sys, time
seconds, prefix, side = float(sys.argv[1]), sys.argv[2], sys.argv[3]
topics = int(sys.argv[4])
if side == "hrc":
    from hrc_bridge import rospy
    from hrc_bridge.msgs.std_msgs.msg import String
    from hrc_bridge.msgs.sensor_msgs.msg import Image
else:
    import rospy
    from std_msgs.msg import String
    from sensor_msgs.msg import Image
rospy.init_node("bench_mix_sender")
small = [rospy.Publisher("%s/joint%d" % (prefix, i), String, queue_size=None) for i in range(topics)]
cams = [rospy.Publisher("%s/camera%d" % (prefix, i), Image, queue_size=None) for i in range(2)]
deadline = time.time() + 60
while time.time() < deadline and not all(os.path.exists(f) for f in sys.argv[5].split(",")):
    time.sleep(0.02)
time.sleep(1.0)
image = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(640 * 400 * 3))
sent = {"small": 0, "image": 0}
t0 = time.time()
tick = 0
while time.time() - t0 < seconds:
    for p in small:
        p.publish(String("%.9f" % time.time() + " " * 83))
        sent["small"] += 1
    if tick % 10 in (0, 3, 6):  # 30 Hz
        for p in cams:
            now = time.time()
            image.header.stamp.secs = int(now)
            image.header.stamp.nsecs = int((now - int(now)) * 1e9)
            p.publish(image)
            sent["image"] += 1
    tick += 1
    delay = t0 + tick * 0.01 - time.time()
    if delay > 0:
        time.sleep(delay)
print(json.dumps(sent), flush=True)
deadline = time.time() + 120
while time.time() < deadline and not all(os.path.exists(f + ".done") for f in sys.argv[5].split(",")):
    time.sleep(0.05)
"""

MIX_RECEIVER = r"""
import json, struct, sys, threading, time
seconds, prefix, side, topics = float(sys.argv[1]), sys.argv[2], sys.argv[3], int(sys.argv[4])
if side == "hrc":
    from hrc_bridge import rospy
else:
    import rospy
rospy.init_node("bench_mix_receiver", disable_signals=True)
lat = {"small": [], "image": []}
def on_small(m):
    now = time.time()
    lat["small"].append(now - float(m._buff[4:24]))
def on_image(m):
    now = time.time()
    secs, nsecs = struct.unpack_from("<II", m._buff, 4)
    lat["image"].append(now - (secs + nsecs * 1e-9))
subs = [rospy.Subscriber("%s/joint%d" % (prefix, i), rospy.AnyMsg, on_small, queue_size=None)
        for i in range(topics)]
subs += [rospy.Subscriber("%s/camera%d" % (prefix, i), rospy.AnyMsg, on_image, queue_size=None)
         for i in range(2)]
print("ready", flush=True)
deadline = time.time() + 60
while time.time() < deadline and min(s.get_num_connections() for s in subs) == 0:
    time.sleep(0.02)
open(sys.argv[5], "w").close()
deadline = time.time() + 60 + seconds
last = -1
while time.time() < deadline:
    time.sleep(2.0)
    total = len(lat["small"]) + len(lat["image"])
    if total and total == last:
        break
    last = total
print(json.dumps(lat), flush=True)
open(sys.argv[5] + ".done", "w").close()
"""


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


class Run:
    """The processes of one benchmark run (all stopped by ``close``)."""

    def __init__(self, tmp: Path) -> None:
        self.tmp = tmp
        self.master_port = free_port()
        self.ros_env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "ROS_"))}
        self.ros_env.update({"ROS_MASTER_URI": f"http://127.0.0.1:{self.master_port}",
                             "ROS_HOSTNAME": "127.0.0.1", "ROS_IP": "127.0.0.1", "ROS_HOME": str(tmp),
                             "PATH": "/usr/bin:/bin:" + os.environ.get("PATH", "")})
        self.hrc_env = dict(os.environ, **{k: v for k, v in self.ros_env.items() if k.startswith("ROS_")},
                            HRC_BRIDGE_ZENOH_PORT=str(free_port()), PYTHONUNBUFFERED="1")
        self.procs: list[subprocess.Popen] = []
        self.flags = 0

    def flag(self) -> str:
        """A fresh path a receiver creates once connected (its sender waits for it)."""
        self.flags += 1
        return str(self.tmp / f"connected_{self.flags}")

    def spawn(self, argv: list[str], hrc: bool) -> subprocess.Popen:
        proc = subprocess.Popen(argv, env=self.hrc_env if hrc else self.ros_env, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True, start_new_session=True)
        self.procs.append(proc)
        return proc

    def ros(self, code: str, *args: object) -> subprocess.Popen:
        return self.spawn([DEBIAN, "-u", "-c", code, *map(str, args)], hrc=False)

    def hrc(self, code: str, *args: object) -> subprocess.Popen:
        return self.spawn([sys.executable, "-u", "-c", code, *map(str, args)], hrc=True)

    def start(self) -> None:
        self.spawn(["/usr/bin/rosmaster", "--core", "-p", str(self.master_port)], hrc=False)
        deadline = time.monotonic() + 20
        while socket.socket().connect_ex(("127.0.0.1", self.master_port)) != 0:
            if time.monotonic() > deadline:
                raise SystemExit("rosmaster did not start")
            time.sleep(0.05)
        bridge = self.spawn([sys.executable, "-m", "hrc_bridge", "ros1-bridge", "--interval", "0.1", "-q",
                             "--deny", "/bench/direct/.*"],
                            hrc=True)
        self.bridge = bridge
        time.sleep(3.0)
        if bridge.poll() is not None:
            raise SystemExit("the bridge did not start")

    def stop(self, proc: subprocess.Popen) -> None:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            try:
                proc.wait(5)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait(5)

    def close(self) -> None:
        for proc in reversed(self.procs):
            self.stop(proc)


def cpu_seconds(pid: int) -> float:
    """User + system CPU time of process ``pid`` (all its threads) so far."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _json(proc: subprocess.Popen, timeout: float = 400) -> dict:
    try:
        out, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise SystemExit(f"a benchmark process did not finish within {timeout:g} s "
                         "(machine overloaded?)") from None
    for line in reversed(out.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    raise SystemExit(f"no result from a benchmark process (exit {proc.returncode})")


def latency(run: Run, echo: str, pings: int, size: int) -> dict:
    echo_proc = run.ros(ROS_ECHO) if echo == "ros" else run.hrc(HRC_ECHO)
    result = _json(run.ros(PINGER, pings, size, "/bench/direct" if echo == "ros" else "/bench"))
    run.stop(echo_proc)
    if "error" in result:
        raise SystemExit(f"latency ({echo} echo): {result['error']}")
    rtts = sorted(result["rtts"])
    return {"p50_ms": rtts[len(rtts) // 2] * 1e3, "p99_ms": rtts[int(len(rtts) * 0.99)] * 1e3}


def throughput(run: Run, sender: str, receiver: str, count: int, kind: str, topic: str) -> dict:
    """``count`` messages of ``kind`` (a String size, or ``image``) from ``sender`` to ``receiver``."""
    flag = run.flag()
    counter = run.spawn([DEBIAN if receiver == "ros" else sys.executable, "-u", "-c", COUNTER, str(count),
                         topic, receiver, flag], hrc=receiver == "hrc")
    assert counter.stdout is not None
    counter.stdout.readline()  # ready
    args = (SENDER, count, kind, topic, 0.5, sender, flag)
    cpu0 = cpu_seconds(run.bridge.pid)
    send = _json(run.ros(*args) if sender == "ros" else run.hrc(*args))
    got = _json(counter)
    bridge_cpu = cpu_seconds(run.bridge.pid) - cpu0
    span = got["last"] - send["start"]  # first sent to last received, one host clock
    rate = got["received"] / span if span > 0 else 0.0
    return {"msgs_per_s": rate, "mb_per_s": rate * got["size"] / 1e6, "lost": count - got["received"],
            "send_s": send["send_s"], "bridge_us": 1e6 * bridge_cpu / max(1, got["received"])}


def _pct(values: list[float], q: float) -> float:
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, int(len(ordered) * q))] * 1e3 if ordered else float("nan")


def mix(run: Run, sender: str, seconds: float, topics: int) -> dict:
    """The robot's load from ``sender``'s side: received directly and across the bridge at once."""
    prefix = "/bench/mix_" + sender
    flags = [run.flag(), run.flag()]
    receivers = {side: run.spawn([DEBIAN if side == "ros" else sys.executable, "-u", "-c", MIX_RECEIVER,
                                  str(seconds), prefix, side, str(topics), flag], hrc=side == "hrc")
                 for side, flag in zip(("ros", "hrc"), flags, strict=True)}
    for proc in receivers.values():
        assert proc.stdout is not None
        proc.stdout.readline()  # ready
    args = (MIX_SENDER, seconds, prefix, sender, topics, ",".join(flags))
    sent = _json(run.ros(*args) if sender == "ros" else run.hrc(*args), timeout=seconds + 400)
    out = {"sent": sent}
    for side, proc in receivers.items():
        lat = _json(proc, timeout=seconds + 400)
        out[side] = {kind: {"got": len(v), "p50": _pct(v, 0.5), "p99": _pct(v, 0.99), "max": _pct(v, 1.0)}
                     for kind, v in lat.items()}
    return out


def _bridge_cpu(label: str, t: dict) -> str:
    """The bridge's CPU per message and the rate one free core would give it (bridged rows)."""
    if not label.startswith("bridged") or not t["bridge_us"]:
        return ""
    return f"  bridge CPU {t['bridge_us']:7.1f} us/msg (one core: {1e6 / t['bridge_us']:8.0f} msg/s)"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pings", type=int, default=2000)
    p.add_argument("--count", type=int, default=50000, help="small messages per throughput run")
    p.add_argument("--images", type=int, default=300, help="640x400 rgb8 images per throughput run")
    p.add_argument("--size", type=int, default=100, help="string payload bytes")
    p.add_argument("--mix-seconds", type=float, default=10.0, help="duration of the robot-load run")
    p.add_argument("--topics", type=int, default=20, help="100 Hz topics of the robot-load run")
    p.add_argument("--only", choices=["latency", "small", "image", "mix"], action="append",
                   help="run only these parts (repeatable)")
    args = p.parse_args(argv)
    parts = set(args.only or ["latency", "small", "image", "mix"])
    if not os.path.exists(DEBIAN) or subprocess.run([DEBIAN, "-c", "import rospy"],
                                                    capture_output=True).returncode:
        print("bench/ros1_bridge.py: needs Debian's ROS 1 (/usr/bin/python3 with rospy)", file=sys.stderr)
        return 2
    load = os.getloadavg()
    results: dict = {}
    with tempfile.TemporaryDirectory(prefix="bench_ros1_bridge_") as tmp:
        run = Run(Path(tmp))
        try:
            run.start()
            if "latency" in parts:
                results["rtt"] = (latency(run, "ros", args.pings, args.size),
                                  latency(run, "hrc", args.pings, args.size))
            for part, count, kind in (("small", args.count, str(args.size)), ("image", args.images, "image")):
                if part in parts:
                    results[part] = [throughput(run, "ros", "ros", count, kind, f"/bench/direct/{part}"),
                                     throughput(run, "ros", "hrc", count, kind, f"/bench/{part}_ros_to_hrc"),
                                     throughput(run, "hrc", "ros", count, kind, f"/bench/{part}_hrc_to_ros")]
            if "mix" in parts:
                results["mix"] = [mix(run, "ros", args.mix_seconds, args.topics),
                                  mix(run, "hrc", args.mix_seconds, args.topics)]
        finally:
            run.close()
    print(f"ROS 1 bridge (load average at start {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}, "
          f"{os.cpu_count()} CPUs)")
    if "rtt" in results:
        direct, bridged = results["rtt"]
        print(f"  round trip, {args.size}-byte std_msgs/String, {args.pings} pings "
              "(goal: bridged p50 < 0.25 ms)")
        print(f"    direct rospy<->rospy             p50 {direct['p50_ms']:7.3f} ms  "
              f"p99 {direct['p99_ms']:7.3f} ms")
        print(f"    bridged rospy->hrc->rospy (x2)   p50 {bridged['p50_ms']:7.3f} ms  "
              f"p99 {bridged['p99_ms']:7.3f} ms  ratio p50 {bridged['p50_ms'] / direct['p50_ms']:.2f}x")
    labels = ("direct rospy->rospy", "bridged rospy->hrc", "bridged hrc->rospy")
    if "small" in results:
        print(f"  throughput, {args.count} x {args.size}-byte std_msgs/String "
              "(goal: >= 100000 msg/s both ways)")
        base = results["small"][0]["msgs_per_s"] or 1.0
        for label, t in zip(labels, results["small"], strict=True):
            print(f"    {label:<22} {t['msgs_per_s']:9.0f} msg/s  lost {t['lost']:6d}  "
                  f"ratio {t['msgs_per_s'] / base:.2f}x{_bridge_cpu(label, t)}")
    if "image" in results:
        print(f"  throughput, {args.images} x 640x400 rgb8 sensor_msgs/Image "
              "(goal: >= 300 MB/s both ways)")
        base = results["image"][0]["mb_per_s"] or 1.0
        for label, t in zip(labels, results["image"], strict=True):
            print(f"    {label:<22} {t['mb_per_s']:9.0f} MB/s  ({t['msgs_per_s']:5.0f} img/s)  "
                  f"lost {t['lost']:4d}  ratio {t['mb_per_s'] / base:.2f}x{_bridge_cpu(label, t)}")
    if "mix" in results:
        print(f"  robot load for {args.mix_seconds:g} s: {args.topics} String topics at 100 Hz + "
              "2 x 640x400 rgb8 at 30 Hz, each received directly and across the bridge at once")
        print("  (goal: nothing dropped, added latency p99 < 2 ms; latency = receipt - send stamp, "
              "one host clock)")
        roles = (("rospy", "ros", "hrc"), ("hrc", "hrc", "ros"))
        for res, (sender, direct_side, bridged_side) in zip(results["mix"], roles, strict=True):
            for kind in ("small", "image"):
                sent = res["sent"][kind]
                d, b = res[direct_side][kind], res[bridged_side][kind]
                print(f"    {sender:>5} {kind:<5} sent {sent:6d}  direct got {d['got']:6d} "
                      f"p50 {d['p50']:6.3f} p99 {d['p99']:6.3f} ms | bridged got {b['got']:6d} "
                      f"p50 {b['p50']:6.3f} p99 {b['p99']:6.3f} ms  added p99 {b['p99'] - d['p99']:+6.3f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
