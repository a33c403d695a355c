"""ROS 1 bridge benchmark: bridged latency and throughput against direct rospy in the same run.

    python bench/ros1_bridge.py                 # 1000 pings, 5000 messages, 100-byte strings
    python bench/ros1_bridge.py --size 10000 --pings 500 --count 2000

Needs Debian's ROS 1 (``/usr/bin/python3`` with rospy, ``rosmaster``). Starts a private master on a
free port, ``hrc-bridge ros1-bridge`` and small nodes, all on loopback:

- latency: a rospy node publishes ``std_msgs/String`` pings and times the round trip to the pong
  (``queue_size=None``: synchronous publishing, rospy's fastest). Direct: a rospy echo node.
  Bridged: an hrc_bridge echo node, so each round trip crosses the bridge twice (ROS -> zenoh on
  the ping, zenoh -> ROS on the pong). p50/p99 in ms.
- throughput: one publisher sends ``--count`` messages as fast as it can, one subscriber counts
  them. Direct rospy -> rospy; bridged rospy -> hrc_bridge and hrc_bridge -> rospy. Messages/s
  from the first sent to the last received (wall clock of the one host) and the number lost.

The bridge runs throughout but is told to leave the direct topics alone (``--deny``): otherwise
it would subscribe to them too and a rospy publisher would write every message twice.
Ratios are bridged / direct, measured in the same run (the machine is shared: expect noise).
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

ROS_SENDER = r"""
import json, sys, time, rospy
from std_msgs.msg import String
n, size, topic = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rospy.init_node("bench_sender")
pub = rospy.Publisher(topic, String, queue_size=None)
deadline = time.time() + 30
while pub.get_num_connections() == 0 and time.time() < deadline:
    time.sleep(0.05)
time.sleep(float(sys.argv[4]))
payload = "x" * size
t0 = time.time()
for _ in range(n):
    pub.publish(String(payload))
print(json.dumps({"start": t0, "send_s": time.time() - t0}), flush=True)
time.sleep(2.0)
"""

HRC_SENDER = r"""
import json, sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
n, size, topic = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
rospy.init_node("bench_sender_hrc")
pub = rospy.Publisher(topic, String, queue_size=None)
deadline = time.time() + 30
while pub.get_num_connections() == 0 and time.time() < deadline:
    time.sleep(0.05)
time.sleep(float(sys.argv[4]))
msg = String("x" * size)
t0 = time.time()
for _ in range(n):
    pub.publish(msg)
print(json.dumps({"start": t0, "send_s": time.time() - t0}), flush=True)
time.sleep(2.0)
"""

COUNTER = r"""
import json, sys, threading, time
n, topic = int(sys.argv[1]), sys.argv[2]
if sys.argv[3] == "hrc":
    from hrc_bridge import rospy
    from hrc_bridge.msgs.std_msgs.msg import String
else:
    import rospy
    from std_msgs.msg import String
rospy.init_node("bench_counter", disable_signals=True)
stamps = []
done = threading.Event()
def cb(m):
    stamps.append(time.time())
    if len(stamps) >= n:
        done.set()
rospy.Subscriber(topic, String, cb, queue_size=None)
print("ready", flush=True)
last = 0
deadline = time.time() + 120
while not done.wait(3.0) and time.time() < deadline:
    if stamps and len(stamps) == last:
        break  # nothing new for 3 s: the rest is lost
    last = len(stamps)
print(json.dumps({"received": len(stamps), "last": stamps[-1] if stamps else 0.0}), flush=True)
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


def _json(proc: subprocess.Popen, timeout: float = 180) -> dict:
    out, _ = proc.communicate(timeout=timeout)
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


def throughput(run: Run, sender: str, receiver: str, count: int, size: int, topic: str) -> dict:
    counter = run.spawn([DEBIAN if receiver == "ros" else sys.executable, "-u", "-c", COUNTER, str(count),
                         topic, receiver], hrc=receiver == "hrc")
    assert counter.stdout is not None
    counter.stdout.readline()  # ready
    settle = 1.0 if sender == receiver else 2.0
    send = _json(run.ros(ROS_SENDER, count, size, topic, settle) if sender == "ros"
                 else run.hrc(HRC_SENDER, count, size, topic, settle))
    got = _json(counter)
    span = got["last"] - send["start"]  # first sent to last received, one host clock
    rate = got["received"] / span if span > 0 else 0.0
    return {"msgs_per_s": rate, "lost": count - got["received"], "send_s": send["send_s"]}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--pings", type=int, default=1000)
    p.add_argument("--count", type=int, default=5000)
    p.add_argument("--size", type=int, default=100, help="string payload bytes")
    args = p.parse_args(argv)
    if not os.path.exists(DEBIAN) or subprocess.run([DEBIAN, "-c", "import rospy"],
                                                    capture_output=True).returncode:
        print("bench/ros1_bridge.py: needs Debian's ROS 1 (/usr/bin/python3 with rospy)", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="bench_ros1_bridge_") as tmp:
        run = Run(Path(tmp))
        try:
            run.start()
            direct = latency(run, "ros", args.pings, args.size)
            bridged = latency(run, "hrc", args.pings, args.size)
            t_direct = throughput(run, "ros", "ros", args.count, args.size, "/bench/direct/flood")
            t_r2z = throughput(run, "ros", "hrc", args.count, args.size, "/bench/ros_to_hrc")
            t_z2r = throughput(run, "hrc", "ros", args.count, args.size, "/bench/hrc_to_ros")
        finally:
            run.close()
    print(f"ROS 1 bridge, {args.size}-byte std_msgs/String ({args.pings} pings, {args.count} messages)")
    print(f"  round trip  direct rospy<->rospy      p50 {direct['p50_ms']:7.3f} ms  "
          f"p99 {direct['p99_ms']:7.3f} ms")
    print(f"  round trip  bridged rospy<->hrc (x2)  p50 {bridged['p50_ms']:7.3f} ms  "
          f"p99 {bridged['p99_ms']:7.3f} ms  ratio p50 {bridged['p50_ms'] / direct['p50_ms']:.2f}x")
    for label, t in (("direct rospy->rospy", t_direct), ("bridged rospy->hrc", t_r2z),
                     ("bridged hrc->rospy", t_z2r)):
        ratio = t["msgs_per_s"] / t_direct["msgs_per_s"] if t_direct["msgs_per_s"] else 0.0
        print(f"  throughput  {label:<22} {t['msgs_per_s']:9.0f} msg/s  lost {t['lost']:5d}  "
              f"ratio {ratio:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
