"""rosbridge benchmark: roslibpy through ``hrc-bridge rosbridge`` vs direct hrc_bridge, one run.

    python bench/rosbridge.py [--calls N] [--small N] [--images N]

* round trip: a service call (``DoAction``, answered by an hrc_bridge rospy service in this
  process) through the server, p50/p99 over ``--calls``, from roslibpy and from a bare
  ``websockets`` client sending the same rosbridge JSON (``call_service``, waiting for its
  ``service_response``); baseline: the same call from an hrc_bridge ``ServiceProxy``. Each client's
  own floor is measured too: the same calls against a bare ``websockets`` server (another process)
  that answers every ``call_service`` at once, with no graph behind it. What the server adds is a
  client's row minus its floor;
* throughput: a child process publishes ``--small`` 100-byte ``std_msgs/String`` messages (then
  ``--images`` 640x400 rgb8 ``sensor_msgs/Image``s) as fast as it can; received by a roslibpy
  subscriber through the server (JSON; images as base64) vs an hrc_bridge subscriber directly.
  Rates are messages (MB) over the span from the first to the last message received.

Everything runs on a private loopback graph (a free rendezvous port) and a free server port. The
table ends with the ratios and the issue's goals (>= 10k small msgs/s, p50 < 1 ms) and `uptime`.
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

from websockets.sync.client import connect

ROOT = Path(__file__).resolve().parents[1]

PUBLISHER = r"""
import sys, time
from hrc_bridge import rospy
from hrc_bridge.msgs.std_msgs.msg import String
from hrc_bridge.msgs.sensor_msgs.msg import Image
kind, n = sys.argv[1], int(sys.argv[2])
rospy.init_node("bench_publisher", anonymous=True, disable_signals=True)
if kind == "small":
    pub = rospy.Publisher("/bench_small", String, queue_size=None)
    msg = String("x" * 96)
else:
    pub = rospy.Publisher("/bench_image", Image, queue_size=None)
    msg = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(640 * 400 * 3))
deadline = time.monotonic() + 60
while pub.get_num_connections() == 0 and time.monotonic() < deadline:
    time.sleep(0.05)
time.sleep(1.0)
print("go", flush=True)
for _ in range(n):
    pub.publish(msg)
time.sleep(1.0)
"""


ECHO_SERVER = r"""
import asyncio, json
from websockets.asyncio.server import serve

async def handler(ws):
    async for data in ws:
        msg = json.loads(data)
        if msg.get("op") == "call_service":
            args = msg.get("args") or {}
            await ws.send(json.dumps({"op": "service_response", "service": msg["service"],
                                      "id": msg.get("id"), "result": True,
                                      "values": {"success": True, "response": args.get("action", "")}}))

async def main():
    async with serve(handler, "127.0.0.1", 0, compression=None) as server:
        print("started", server.sockets[0].getsockname()[1], flush=True)
        await asyncio.Future()

asyncio.run(main())
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def uptime() -> str:
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=5).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "uptime unavailable"


class Counter:
    def __init__(self, n: int) -> None:
        self.n = n
        self.count = 0
        self.first = self.last = 0.0
        self.nbytes = 0
        self.done = threading.Event()

    def hit(self, size: int) -> None:
        now = time.perf_counter()
        if self.count == 0:
            self.first = now
        self.count += 1
        self.nbytes += size
        self.last = now
        if self.count >= self.n:
            self.done.set()

    def rate(self) -> tuple[float, float]:
        span = max(self.last - self.first, 1e-9)
        return (self.count - 1) / span, self.nbytes / span / 1e6


def roslibpy_calls(roslibpy, port: int, n: int) -> list[float]:
    """Round trips (s) of ``n`` ``DoAction`` calls from roslibpy to the rosbridge server on ``port``."""
    ros = roslibpy.Ros(host="127.0.0.1", port=port)
    ros.run(timeout=30)
    try:
        service = roslibpy.Service(ros, "/bench_echo", "human_robot_collaboration_msgs/DoAction")
        for _ in range(20):
            service.call(roslibpy.ServiceRequest({"action": "warm", "objects": []}), timeout=30)
        times = []
        for i in range(n):
            t0 = time.perf_counter()
            service.call(roslibpy.ServiceRequest({"action": "get", "objects": [i]}), timeout=30)
            times.append(time.perf_counter() - t0)
        return times
    finally:
        ros.close()


def bare_calls(port: int, n: int) -> list[float]:
    """The same calls as rosbridge JSON from a bare ``websockets`` client (one connection)."""
    times = []
    with connect(f"ws://127.0.0.1:{port}", max_size=None, compression=None) as conn:
        for i in range(-20, n):
            request = {"op": "call_service", "id": f"call:{i}", "service": "/bench_echo",
                       "type": "human_robot_collaboration_msgs/DoAction",
                       "args": {"action": "get", "objects": [max(i, 0)]}}
            t0 = time.perf_counter()
            conn.send(json.dumps(request))
            while True:
                reply = json.loads(conn.recv(timeout=30))
                if reply.get("op") == "service_response" and reply.get("id") == request["id"]:
                    break
            if i >= 0:
                times.append(time.perf_counter() - t0)
    return times


def run_publisher(env: dict[str, str], kind: str, n: int) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-c", PUBLISHER, kind, str(n)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)


def throughput(env: dict[str, str], kind: str, n: int, subscribe) -> tuple[float, float, int]:
    counter = Counter(n)
    unsubscribe = subscribe(counter)
    proc = run_publisher(env, kind, n)
    try:
        counter.done.wait(120 + n / 500)
    finally:
        unsubscribe()
        proc.terminate()
        proc.wait(10)
    rate, mbs = counter.rate()
    return rate, mbs, counter.count


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=500)
    ap.add_argument("--small", type=int, default=20000)
    ap.add_argument("--images", type=int, default=100)
    args = ap.parse_args()

    env = dict(os.environ, HRC_BRIDGE_ZENOH_PORT=str(free_port()), PYTHONUNBUFFERED="1")
    env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
    os.environ.update(HRC_BRIDGE_ZENOH_PORT=env["HRC_BRIDGE_ZENOH_PORT"])
    os.environ.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
    import roslibpy
    from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
    from hrc_bridge.msgs.sensor_msgs.msg import Image
    from hrc_bridge.msgs.std_msgs.msg import String

    from hrc_bridge import rospy

    port = free_port()
    exe = Path(sys.executable).parent / "hrc-bridge"
    server = subprocess.Popen([str(exe) if exe.exists() else "hrc-bridge", "rosbridge", "--port", str(port)],
                              env=env, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    rows: list[tuple[str, str, str]] = []
    floors: list[str] = []
    try:
        line = server.stdout.readline() if server.stdout else ""
        if "started" not in line:
            print(f"bench/rosbridge.py: the server did not start: {line!r}", file=sys.stderr)
            return 1
        rospy.init_node("bench_rosbridge", disable_signals=True)
        rospy.Service("/bench_echo", DoAction, lambda req: DoActionResponse(True, req.action))
        ros = roslibpy.Ros(host="127.0.0.1", port=port)
        ros.run(timeout=30)

        # round trip
        proxy = rospy.ServiceProxy("/bench_echo", DoAction)
        proxy("warm", [])
        direct = []
        for i in range(args.calls):
            t0 = time.perf_counter()
            proxy("get", [i])
            direct.append(time.perf_counter() - t0)
        via = roslibpy_calls(roslibpy, port, args.calls)
        bare = bare_calls(port, args.calls)
        echo = subprocess.Popen([sys.executable, "-c", ECHO_SERVER], stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True)
        try:
            echo_port = int((echo.stdout.readline() if echo.stdout else "").split()[1])
            floor_roslibpy = roslibpy_calls(roslibpy, echo_port, args.calls)
            floor_bare = bare_calls(echo_port, args.calls)
        finally:
            echo.terminate()
            echo.wait(10)

        def q(xs: list[float], p: int) -> float:
            return statistics.quantiles(xs, n=100)[p - 1] * 1e3

        for client, times, floor in (("roslibpy", via, floor_roslibpy), ("bare websocket", bare, floor_bare)):
            for p in (50, 99):
                rows.append((f"service round trip p{p} (ms), {client}", f"{q(times, p):.2f}",
                             f"{q(direct, p):.2f}"))
            added = q(times, 50) - q(floor, 50)
            floors.append(f"{client} against a bare echo server (no graph): p50 {q(floor, 50):.2f} ms, "
                          f"p99 {q(floor, 99):.2f} ms; the server adds p50 {added:.2f} ms")

        # throughput
        def bare_sub(topic: str, type_: str, size: int):
            """A bare ``websockets`` client on its own thread (the server's ceiling without roslibpy)."""
            def subscribe(counter: Counter):
                conn = connect(f"ws://127.0.0.1:{port}", max_size=None, compression=None).__enter__()
                conn.send(json.dumps({"op": "subscribe", "topic": topic, "type": type_}))
                stop = threading.Event()

                def loop() -> None:
                    while not stop.is_set():
                        try:
                            conn.recv(timeout=0.5)
                        except TimeoutError:
                            continue
                        except Exception:  # closed
                            return
                        counter.hit(size)

                thread = threading.Thread(target=loop, daemon=True)
                thread.start()

                def unsubscribe() -> None:
                    stop.set()
                    thread.join(5)
                    conn.close()
                return unsubscribe
            return subscribe

        def direct_sub(topic: str, cls: type):
            def subscribe(counter: Counter):
                sub = rospy.Subscriber(topic, cls, lambda m: counter.hit(len(m.data)), queue_size=None)
                return sub.unregister
            return subscribe

        def bridge_sub(topic: str, type_: str, size: int):
            def subscribe(counter: Counter):
                t = roslibpy.Topic(ros, topic, type_, queue_length=0)
                t.subscribe(lambda m: counter.hit(size))
                return t.unsubscribe
            return subscribe

        for label, kind, n, topic, cls, type_, size in (
                ("100-byte msgs", "small", args.small, "/bench_small", String, "std_msgs/String", 100),
                ("640x400 rgb8 images", "image", args.images, "/bench_image", Image, "sensor_msgs/Image",
                 768000)):
            r_dir, mb_dir, got_dir = throughput(env, kind, n, direct_sub(topic, cls))
            unit = "msgs/s" if kind == "small" else "MB/s"
            v_dir = r_dir if kind == "small" else mb_dir
            for client, sub in (("roslibpy", bridge_sub), ("bare websocket", bare_sub)):
                r_via, mb_via, got_via = throughput(env, kind, n, sub(topic, type_, size))
                v_via = r_via if kind == "small" else mb_via
                rows.append((f"{label}, {client} ({unit}; received {got_via}/{n} | {got_dir}/{n})",
                             f"{v_via:,.0f}", f"{v_dir:,.0f}"))
        ros.close()
    finally:
        server.terminate()
        server.wait(10)
        node_shutdown = getattr(rospy, "signal_shutdown", None)
        if node_shutdown:
            node_shutdown("bench done")

    width = max(len(r[0]) for r in rows)
    print(f"{'':{width}}  {'via rosbridge':>14}  {'direct':>10}  {'ratio':>6}")
    for name, a, b in rows:
        try:
            ratio = float(a.replace(",", "")) / float(b.replace(",", ""))
            text = f"{ratio:6.2f}"
        except ValueError:
            text = ""
        print(f"{name:{width}}  {a:>14}  {b:>10}  {text}")
    for line in floors:
        print(line)
    small = max(float(r[1].replace(",", "")) for r in rows if r[0].startswith("100-byte"))
    p50 = {r[0].rsplit(", ", 1)[1]: float(r[1]) for r in rows if r[0].startswith("service round trip p50")}
    print(f"goals: >= 10k small msgs/s through the server: {'met' if small >= 10000 else 'NOT met'} "
          f"({small:,.0f}); p50 < 1 ms: "
          + "; ".join(f"{client} {'met' if v < 1 else 'NOT met'} ({v:.2f} ms)" for client, v in p50.items()))
    print(f"load: {uptime()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
