"""Transport benchmark: hrc_bridge vs raw Zenoh (same payloads) vs Debian rospy (TCPROS), one run.

    python bench/transport.py [--small N] [--images N] [--calls N] [--repeat N] [--no-rospy]

Every figure is measured between two separate processes on loopback, started by this script.
Each of the ``--repeat`` runs of a section runs every implementation once, in turn (so a change in
the machine's load hits them all alike), and the median run is reported.

- Pub/sub: every implementation sends the same N messages, and the figure counts only messages
  RECEIVED by the subscriber process, over one window (the publisher's first ``publish`` to the
  subscriber's last receipt, wall clock); lost messages are printed as drops. 100-byte messages are
  ``std_msgs/String`` (4-byte length + 96 chars), images 640x400 rgb8 ``sensor_msgs/Image``.
  hrc_bridge and rospy deserialize every message into a message object and run a Python callback;
  raw Zenoh (the ceiling: the same keys and serialized payloads with no rospy layer) only takes the
  payload bytes. Publisher queues are comparable and lossless: rospy ``queue_size=None``
  (synchronous publish), hrc_bridge ``queue_size=None`` (Zenoh ``CongestionControl.BLOCK``).
- Services: ``human_robot_collaboration_msgs/DoAction`` round trips, p50/p99 over N sequential
  calls, persistent proxies against each other (hrc_bridge: a direct Unix-socket connection to the
  same-host server; rospy: one TCPROS connection for every call, which the script checks and prints;
  raw Zenoh: a querier), then default proxies (hrc_bridge: a Zenoh querier; rospy: a new TCPROS
  connection per call). The floor of any Python IPC is printed too: a plain Python ping-pong of the
  same request/response bytes over a loopback TCP socket and a Unix socket (``TCP_NODELAY``,
  blocking ``recv``, two processes).
- Variants (``--only variants``, not in the default run): the raw Zenoh 100-byte case with one
  option changed each (the callerid encoding schema every hrc_bridge publisher sends, an
  ``express`` publisher, a subscriber callback run on Zenoh's own thread), as ratios to raw Zenoh
  in the same run: the evidence behind what ``hrc_bridge.transport.topics`` uses.

rospy runs under ``/usr/bin/python3`` with a private rosmaster on a free port (skipped when not
installed). The table ends with the ratios hrc_bridge/raw zenoh and hrc_bridge/rospy and the goals.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMALL = "x" * 96  # + 4-byte length prefix = 100-byte body
WIDTH, HEIGHT = 640, 400

# --- workers (run in child processes) -----------------------------------------------------------------


def _hrc_classes():
    from hrc_bridge.msgs.human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
    from hrc_bridge.msgs.sensor_msgs.msg import Image
    from hrc_bridge.msgs.std_msgs.msg import String

    return String, Image, DoAction, DoActionResponse


def _image(Image):
    return Image(height=HEIGHT, width=WIDTH, encoding="rgb8", step=WIDTH * 3,
                 data=bytes(range(256)) * (WIDTH * HEIGHT * 3 // 256))


def _finish(out: str, times: list[float], nbytes: int) -> None:
    """Receiver result: count and wall-clock time of the last message (compared with the sender's start)."""
    last = times[-1] if times else 0.0
    Path(out).write_text(json.dumps({"count": len(times), "last": last, "bytes": nbytes}))


def _started(out: str) -> None:
    """Sender: wall-clock time of the first publish."""
    Path(out).write_text(json.dumps({"start": time.time()}))


def _recv_loop(n: int, out: str, ready: str, stamp: list[float], size: list[int]) -> None:
    Path(ready).write_text("ready")
    deadline = time.monotonic() + 120
    last = len(stamp)
    idle = time.monotonic()
    while len(stamp) < n and time.monotonic() < deadline:
        time.sleep(0.01)
        if len(stamp) != last:
            last, idle = len(stamp), time.monotonic()
        elif stamp and time.monotonic() - idle > 3:
            break
    _finish(out, stamp, size[0] if size else 0)


def _write_atomic(path: str, text: str) -> None:
    tmp = Path(path + ".tmp")
    tmp.write_text(text)
    tmp.replace(path)


def _ipc(mode: str, n: int, out: str, ready: str) -> None:
    """The floor of Python IPC: DoAction request/response bytes ping-ponged over a plain socket.

    Framed as TCPROS frames a message (4-byte length + body); blocking ``recv`` on both sides, no
    threads, ``TCP_NODELAY``: what rospy's persistent proxy does, minus its rospy layer.
    """
    import socket
    import struct

    from hrc_bridge.msg import serialize

    _, _, DoAction, DoActionResponse = _hrc_classes()
    request = serialize(DoAction._request_class("hold", [1]))
    response = serialize(DoActionResponse(True, "hold"))
    tcp = mode.startswith("ipc-tcp")

    def read(conn: socket.socket, size: int) -> bool:
        got = 0
        while got < size:
            chunk = conn.recv(65536)
            if not chunk:
                return False
            got += len(chunk)
        return True

    if mode.endswith("-srv"):
        if tcp:
            server = socket.create_server(("127.0.0.1", 0))
            address = str(server.getsockname()[1])
        else:
            address = ready + ".sock"
            server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
            server.bind(address)
            server.listen(1)
        _write_atomic(ready, address)
        conn, _ = server.accept()
        if tcp:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        frame = struct.pack("<I", len(response)) + response
        while read(conn, 4 + len(request)):
            conn.sendall(frame)
        return
    address = Path(ready).read_text()
    if tcp:
        conn = socket.create_connection(("127.0.0.1", int(address)))
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    else:
        conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        conn.connect(address)
    frame = struct.pack("<I", len(request)) + request
    lat = []
    for _ in range(n + 50):
        t = time.perf_counter()
        conn.sendall(frame)
        read(conn, 4 + len(response))
        lat.append(time.perf_counter() - t)
    conn.close()
    Path(out).write_text(json.dumps({"lat": lat[50:]}))


def _message_work(n: int = 5000) -> float:
    """p50 (ms) of one DoAction call's message work in one process, no IPC: build and serialize the
    request, parse it, run the handler, serialize and parse the response (what any rospy-API
    implementation on these message classes adds to a bare socket round trip)."""
    from hrc_bridge import msg

    _, _, DoAction, DoActionResponse = _hrc_classes()
    request_class = DoAction._request_class

    def handler(req):
        return DoActionResponse(True, req.action)

    lat = []
    for i in range(n + 100):
        t = time.perf_counter()
        request = msg.deserialize(request_class, msg.serialize(request_class("hold", [i % 100])))
        msg.deserialize(DoActionResponse, msg.serialize(handler(request)))
        lat.append(time.perf_counter() - t)
    return _percentiles(lat[100:])[0]


def worker(args: argparse.Namespace) -> None:
    mode, n = args.worker, args.n
    if mode.startswith("ipc-"):
        _ipc(mode, n, args.out, args.ready)
        return
    if mode.startswith("hrc"):
        from hrc_bridge import rospy

        String, Image, DoAction, DoActionResponse = _hrc_classes()
        rospy.init_node(mode.replace("-", "_"), disable_signals=True)
        kind = Image if "image" in mode else String
        if mode in ("hrc-sub-small", "hrc-sub-image"):
            stamps: list[float] = []
            size: list[int] = []
            clock = time.time

            def cb(m) -> None:
                stamps.append(clock())
                if not size:
                    size.append(len(m.data))

            rospy.Subscriber("/bench", kind, cb, queue_size=None)
            _recv_loop(n, args.out, args.ready, stamps, size)
        elif mode in ("hrc-pub-small", "hrc-pub-image"):
            pub = rospy.Publisher("/bench", kind, queue_size=None)
            msg = _image(Image) if kind is Image else String(SMALL)
            while pub.get_num_connections() == 0:
                time.sleep(0.01)
            time.sleep(0.5)
            _started(args.out)
            for _ in range(n):
                pub.publish(msg)
            time.sleep(3)
        elif mode == "hrc-srv":
            rospy.Service("/bench_srv", DoAction, lambda req: DoActionResponse(True, req.action))
            Path(args.ready).write_text("ready")
            time.sleep(300)
        elif mode in ("hrc-cli", "hrc-cli-persistent"):
            rospy.wait_for_service("/bench_srv", timeout=30)
            proxy = rospy.ServiceProxy("/bench_srv", DoAction, persistent=mode.endswith("persistent"))
            lat = []
            for i in range(n + 50):
                t = time.perf_counter()
                proxy("hold", [i % 100])
                lat.append(time.perf_counter() - t)
            Path(args.out).write_text(json.dumps({"lat": lat[50:]}))
        return
    # raw zenoh with the same keys and payloads
    import zenoh

    from hrc_bridge.msg import serialize
    from hrc_bridge.transport import keys
    from hrc_bridge.transport.session import get_session
    from hrc_bridge.transport.topics import caller_encoding

    variant = ""  # the --only variants section: one Zenoh option changed (see _VARIANTS)
    for name in _VARIANTS:
        if mode.endswith("-" + name):
            mode, variant = mode[: -len(name) - 1], name
    String, Image, DoAction, DoActionResponse = _hrc_classes()
    sess = get_session()
    kind = Image if "image" in mode else String
    key = keys.data_key(kind._type, kind._md5sum, "/bench")
    if mode == "raw-sub-small" and variant == "direct":
        stamps, sizes = [], []

        def on_sample(s) -> None:  # on Zenoh's own thread
            data = s.payload.to_bytes()
            stamps.append(time.time())
            if not sizes:
                sizes.append(len(data))

        sub = sess.declare_subscriber(key, zenoh.handlers.Callback(on_sample, indirect=False))
        token = sess.liveliness().declare_token("@bench/sub")
        _recv_loop(n, args.out, args.ready, stamps, sizes)
        os._exit(0)  # (the callback holds the interpreter: no finalisation)
    elif mode in ("raw-sub-small", "raw-sub-image"):
        sub = sess.declare_subscriber(key, zenoh.handlers.FifoChannel(1 << 16))
        Path(args.ready).write_text("ready")
        stamps = []
        size = 0
        token = sess.liveliness().declare_token("@bench/sub")  # noqa: F841 - kept alive while receiving
        deadline = time.monotonic() + 120
        while len(stamps) < n and time.monotonic() < deadline:
            s = sub.try_recv()
            if s is None:
                if stamps and time.time() - stamps[-1] > 3:
                    break
                time.sleep(0.0005)
                continue
            size = len(s.payload.to_bytes())
            stamps.append(time.time())
        _finish(args.out, stamps, size)
    elif mode in ("raw-pub-small", "raw-pub-image"):
        options = ({"encoding": caller_encoding("/bench_pub")} if variant == "callerid" else
                   {"express": True} if variant == "express" else {})
        pub = sess.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK, **options)
        payload = serialize(_image(Image) if kind is Image else String(SMALL))
        while not list(sess.liveliness().get("@bench/sub", timeout=1)):
            time.sleep(0.05)
        time.sleep(0.5)
        _started(args.out)
        for _ in range(n):
            pub.put(payload)
        time.sleep(3)
    elif mode == "raw-srv":
        skey = keys.data_key(DoAction._type, DoAction._md5sum, "/bench_srv")
        resp = serialize(DoActionResponse(True, "hold"))
        q = sess.declare_queryable(skey, zenoh.handlers.FifoChannel(256))
        Path(args.ready).write_text("ready")
        while True:
            query = q.recv()
            query.reply(query.key_expr, resp)
            query.drop()
    elif mode == "raw-cli":
        skey = keys.data_key(DoAction._type, DoAction._md5sum, "/bench_srv")
        querier = sess.declare_querier(skey, timeout=10, consolidation=zenoh.ConsolidationMode.NONE)
        req = serialize(DoAction._request_class("hold", [1]))
        lat = []
        for _ in range(n + 50):
            t = time.perf_counter()
            for reply in querier.get(payload=req):
                reply.ok.payload.to_bytes()
                break
            lat.append(time.perf_counter() - t)
        Path(args.out).write_text(json.dumps({"lat": lat[50:]}))


#: raw Zenoh variants of the 100-byte case (``--only variants``): what each option costs against
#: the raw Zenoh ceiling, measured in the same run (why hrc_bridge's topics use what they use)
_VARIANTS = {
    "callerid": "publisher encoding with the callerid schema (what every hrc_bridge publisher sends)",
    "express": "express=True publisher (no batching)",
    "direct": "subscriber callback on Zenoh's thread (Callback indirect=False) instead of a channel",
}


ROSPY_WORKER = r'''
import json, os, sys, time
from pathlib import Path
import rospy
from std_msgs.msg import String
from sensor_msgs.msg import Image
from human_robot_collaboration_msgs.srv import DoAction, DoActionResponse
mode, n, out, ready = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4]
rospy.init_node(mode.replace("-", "_"), disable_signals=True)
kind = Image if "image" in mode else String
if mode.startswith("sub"):
    stamps, size = [], []
    def cb(m):
        stamps.append(time.time())
        if not size:
            size.append(len(m.data))
    rospy.Subscriber("/bench", kind, cb, queue_size=None)
    Path(ready).write_text("ready")
    deadline = time.monotonic() + 120
    while len(stamps) < n and time.monotonic() < deadline:
        time.sleep(0.01)
        if stamps and time.time() - stamps[-1] > 3:
            break
    Path(out).write_text(json.dumps({"count": len(stamps), "last": stamps[-1] if stamps else 0,
                                     "bytes": size[0] if size else 0}))
elif mode.startswith("pub"):
    pub = rospy.Publisher("/bench", kind, queue_size=None)
    if kind is Image:
        msg = Image(height=400, width=640, encoding="rgb8", step=1920, data=bytes(range(256)) * 3000)
    else:
        msg = String("x" * 96)
    while pub.get_num_connections() == 0:
        time.sleep(0.01)
    time.sleep(0.5)
    Path(out).write_text(json.dumps({"start": time.time()}))
    for _ in range(n):
        pub.publish(msg)
    time.sleep(3)
elif mode == "srv":
    rospy.Service("/bench_srv", DoAction, lambda req: DoActionResponse(True, req.action))
    Path(ready + ".tmp").write_text(str(os.getpid()))
    Path(ready + ".tmp").replace(ready)
    time.sleep(300)
else:
    rospy.wait_for_service("/bench_srv", timeout=30)
    proxy = rospy.ServiceProxy("/bench_srv", DoAction, persistent=(mode == "cli-persistent"))
    lat, ends = [], set()
    for i in range(n + 50):
        t = time.perf_counter()
        proxy("hold", [i % 100])
        lat.append(time.perf_counter() - t)
        if proxy.transport is not None:  # persistent: the connection the next call reuses
            sock = proxy.transport.socket
            peer = "%s:%d" % sock.getpeername()[:2]
            ends.add((type(proxy.transport).__name__, sock.getsockname()[1], peer))
    conn = {"pid": os.getpid(), "connections": sorted(ends)}
    Path(out).write_text(json.dumps({"lat": lat[50:], "conn": conn}))
'''

# --- orchestration --------------------------------------------------------------------------------------


def _free_port() -> int:
    import socket

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _wait_file(path: Path, procs: list[subprocess.Popen], timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while not path.exists():
        if time.monotonic() > deadline or any(p.poll() not in (None, 0) for p in procs):
            raise RuntimeError(f"worker did not produce {path.name}")
        time.sleep(0.02)


def _pair(first_cmd: list[str], second_cmd: list[str], env: dict[str, str], tmp: Path, tag: str,
          timeout: float = 180, result_from_second: bool = False) -> dict:
    """Start ``first`` (receiver / server), wait until ready, start ``second``; return the result."""
    out, ready = tmp / f"{tag}.json", tmp / f"{tag}.ready"
    unused = str(tmp / f"{tag}.unused")
    outs = (unused, str(out)) if result_from_second else (str(out), unused)
    procs: list[subprocess.Popen] = []
    try:
        procs.append(subprocess.Popen([*first_cmd, outs[0], str(ready)], env=env, stdout=subprocess.DEVNULL,
                                      stderr=open(tmp / f"{tag}.first.err", "wb")))
        _wait_file(ready, procs, 60)
        err = open(tmp / f"{tag}.second.err", "wb")
        procs.append(subprocess.Popen([*second_cmd, outs[1], str(ready)], env=env,
                                      stdout=subprocess.DEVNULL, stderr=err))
        _wait_file(out, procs, timeout)
        time.sleep(0.05)
        result = json.loads(out.read_text())
        result["ready"] = ready.read_text()
        if not result_from_second and Path(outs[1]).exists():
            result.update(json.loads(Path(outs[1]).read_text()))
        return result
    finally:
        for p in procs:
            p.kill()
            p.wait(5)


def _own(mode: str, n: int) -> list[str]:
    return [sys.executable, str(Path(__file__).resolve()), "--worker", mode, "--n", str(n), "--out"]


def _ros(mode: str, n: int) -> list[str]:
    return ["/usr/bin/python3", "-c", ROSPY_WORKER, mode, str(n)]


def _throughput(res: dict) -> tuple[float, float]:
    """End to end: messages received / (last receipt - first publish)."""
    n, secs = res["count"], res["last"] - res.get("start", res["last"])
    rate = n / secs if secs > 0 else 0.0
    return rate, rate * res["bytes"] / 1e6


def _percentiles(lat: list[float]) -> tuple[float, float]:
    lat = sorted(lat)
    return lat[len(lat) // 2] * 1e3, lat[min(len(lat) - 1, int(len(lat) * 0.99))] * 1e3


def _rospy_available() -> bool:
    try:
        r = subprocess.run(["/usr/bin/python3", "-c", "import rospy, sensor_msgs.msg"], capture_output=True,
                           timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return False
    return r.returncode == 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--small", type=int, default=100_000, help="100-byte messages per run")
    parser.add_argument("--images", type=int, default=300, help="640x400 rgb8 images per run")
    parser.add_argument("--calls", type=int, default=2000, help="service calls per run")
    parser.add_argument("--repeat", type=int, default=3, help="runs per figure; the median is reported")
    parser.add_argument("--no-rospy", action="store_true", help="skip the Debian rospy baseline")
    parser.add_argument("--only", choices=["small", "image", "service", "variants"], action="append",
                        help="run only these sections (repeatable; default: small, image, service; "
                             "'variants': raw Zenoh options of the 100-byte case, only when asked)")
    parser.add_argument("--worker", help=argparse.SUPPRESS)
    parser.add_argument("--n", type=int, default=0, help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    parser.add_argument("ready", nargs="?", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.worker:  # argv: --worker MODE --n N --out OUT READY
        worker(args)
        return 0

    tmp = Path(tempfile.mkdtemp(prefix="hrc_bench_transport_"))
    results: dict[str, dict[str, float]] = {}

    def zenv() -> dict[str, str]:
        env = dict(os.environ)
        env["HRC_BRIDGE_ZENOH_PORT"] = str(_free_port())
        env.pop("HRC_BRIDGE_ZENOH_CONFIG", None)
        return env

    def record(impl: str, metric: str, value: float) -> None:
        results.setdefault(metric, {})[impl] = value
        print(f"  {impl:<14} {metric:<28} {value:12.3f}", flush=True)

    # A case: (impl, metric label, first command, second command, env factory). Every repeat runs
    # every case of a section once, in turn, so a change in the machine's load hits all of them.
    Case = tuple[str, str, list[str], list[str], Callable[[], dict[str, str]]]

    def pubsub(kind: str, n: int, cases: list[Case]) -> dict[str, float]:
        rates: dict[str, list[float]] = {}
        lost: dict[str, int] = {}
        for rep in range(args.repeat):
            for impl, _, recv, send, env_of in cases:
                res = _pair(recv, send, env_of(), tmp, f"{impl}-{kind}-{rep}")
                rate, mbps = _throughput(res)
                secs = res["last"] - res.get("start", res["last"])
                lost[impl] = lost.get(impl, 0) + n - res["count"]
                print(f"  {impl:<14} {kind}: received {res['count']} of {n} in {secs:.3f} s "
                      f"({n - res['count']} dropped)", flush=True)
                rates.setdefault(impl, []).append(mbps if kind == "image" else rate)
        medians = {impl: statistics.median(values) for impl, values in rates.items()}
        if kind == "variants":  # printed on their own, not in the table
            for impl, value in medians.items():
                print(f"  {impl:<34} small msgs/s {value:12,.0f} = "
                      f"{value / medians['raw zenoh']:.2f}x raw zenoh ({lost[impl]} dropped)", flush=True)
            return medians
        for impl, value in medians.items():
            record(impl, "small msgs/s" if kind == "small" else "image MB/s", value)
            results.setdefault(f"{kind} dropped (all runs)", {})[impl] = lost[impl]
        return medians

    def service(cases: list[Case]) -> None:
        p50s: dict[tuple[str, str], list[float]] = {}
        p99s: dict[tuple[str, str], list[float]] = {}
        for rep in range(args.repeat):
            for impl, label, srv, cli, env_of in cases:
                res = _pair(srv, cli, env_of(), tmp, f"{impl}-srv{label}-{rep}", result_from_second=True)
                p50, p99 = _percentiles(res["lat"])
                p50s.setdefault((impl, label), []).append(p50)
                p99s.setdefault((impl, label), []).append(p99)
                if res.get("conn", {}).get("connections"):  # rospy: the persistent proxy is one connection
                    conn = res["conn"]
                    ends = ", ".join(f"{kind} local port {port} -> {peer}"
                                     for kind, port, peer in conn["connections"])
                    print(f"  {impl:<14} client pid {conn['pid']} -> server pid {res['ready']}: "
                          f"{len(conn['connections'])} connection(s) over {len(res['lat'])} calls ({ends})",
                          flush=True)
        for (impl, label), values in p50s.items():
            record(impl, f"service{label} p50 ms", statistics.median(values))
            record(impl, f"service{label} p99 ms", statistics.median(p99s[(impl, label)]))

    print(f"transport bench: {args.small} small msgs, {args.images} images, {args.calls} calls, "
          f"median of {args.repeat} runs each (the implementations take turns)", flush=True)
    only = set(args.only or ["small", "image", "service"])
    with contextlib.ExitStack() as stack:
        ros_env: dict[str, str] | None = None
        if not args.no_rospy and only - {"variants"} and _rospy_available():
            sys.path.insert(0, str(ROOT / "tests"))
            import oracle

            ros_env = stack.enter_context(oracle.roscore(tmp))
        else:
            print("  rospy baseline skipped (Debian rospy not available or --no-rospy)")

        def renv() -> dict[str, str]:
            return dict(ros_env or {})

        rospy_on = ros_env is not None
        if "small" in only:
            n = args.small
            pubsub("small", n, [
                ("hrc_bridge", "", _own("hrc-sub-small", n), _own("hrc-pub-small", n), zenv),
                ("raw zenoh", "", _own("raw-sub-small", n), _own("raw-pub-small", n), zenv),
                *([("rospy", "", _ros("sub-small", n), _ros("pub-small", n), renv)] if rospy_on else [])])
        if "image" in only:
            n = args.images
            pubsub("image", n, [
                ("hrc_bridge", "", _own("hrc-sub-image", n), _own("hrc-pub-image", n), zenv),
                ("raw zenoh", "", _own("raw-sub-image", n), _own("raw-pub-image", n), zenv),
                *([("rospy", "", _ros("sub-image", n), _ros("pub-image", n), renv)] if rospy_on else [])])
        if "variants" in only:
            n = args.small
            print("raw zenoh variants, 100-byte messages: "
                  + "; ".join(f"{k}: {v}" for k, v in _VARIANTS.items()))
            sub, pub = _own("raw-sub-small", n), _own("raw-pub-small", n)
            cases: list[Case] = [("raw zenoh", "", sub, pub, zenv)]
            for name in _VARIANTS:
                on_sub = name == "direct"
                cases.append((f"raw zenoh, {name}", "", _own(f"raw-sub-small-{name}", n) if on_sub else sub,
                              pub if on_sub else _own(f"raw-pub-small-{name}", n), zenv))
            pubsub("variants", n, cases)
        if "service" in only:
            n = args.calls
            service([
                ("hrc_bridge", "", _own("hrc-srv", 0), _own("hrc-cli-persistent", n), zenv),
                ("raw zenoh", "", _own("raw-srv", 0), _own("raw-cli", n), zenv),
                ("py tcp", "", _own("ipc-tcp-srv", 0), _own("ipc-tcp-cli", n), zenv),
                ("py unix", "", _own("ipc-unix-srv", 0), _own("ipc-unix-cli", n), zenv),
                *([("rospy", "", _ros("srv", 0), _ros("cli-persistent", n), renv)] if rospy_on else []),
                ("hrc_bridge", " (new conn)", _own("hrc-srv", 0), _own("hrc-cli", n), zenv),
                *([("rospy", " (new conn)", _ros("srv", 0), _ros("cli-default", min(n, 1000)), renv)]
                  if rospy_on else [])])
            record("hrc_bridge", "message work per call ms", _message_work())

    if results:
        _table(results)
    return 0


def _table(results: dict[str, dict[str, float]]) -> None:
    """The figures side by side, the ratios, the goals and what the IPC floor allows."""
    impls = ["hrc_bridge", "raw zenoh", "rospy", "py tcp", "py unix"]
    print("\n" + f"{'metric':<30}" + "".join(f"{i:>12}" for i in impls) + f"{'vs zenoh':>10}{'vs rospy':>10}")
    lower_better = ("p50", "p99", "dropped")
    for metric, row in results.items():
        cells = "".join(f"{row[i]:12.3f}" if i in row else f"{'-':>12}" for i in impls)
        ratios = ""
        ours = row.get("hrc_bridge")
        for base in ("raw zenoh", "rospy"):
            if ours and base in row and row[base]:
                r = (row[base] / ours) if any(k in metric for k in lower_better) else (ours / row[base])
                ratios += f"{r:9.2f}x"
            else:
                ratios += f"{'-':>10}"
        print(f"{metric:<30}{cells}{ratios}")
    print("(ratios: how many times better hrc_bridge is; < 1 means slower. 'service': persistent proxies"
          " (hrc_bridge: its direct Unix socket to a same-host server; rospy: one TCPROS connection; raw"
          " zenoh: a querier); 'service (new conn)': default proxies (hrc_bridge: a Zenoh querier, no"
          " connection set-up; rospy: a new TCPROS connection per call). py tcp / py unix: a bare Python"
          " socket ping-pong of the same bytes, the floor of any Python IPC)")
    hrc = {m: r.get("hrc_bridge", 0.0) for m, r in results.items()}
    rospy_rate = results.get("small msgs/s", {}).get("rospy")
    rospy_p50 = results.get("service p50 ms", {}).get("rospy")
    goals = [("service p50 ms", "service p50 < 0.5 ms", lambda v: v < 0.5),
             ("small msgs/s", ">= 30,000 small msgs/s", lambda v: v >= 30_000),
             ("image MB/s", ">= 300 MB/s images", lambda v: v >= 300)]
    print("\ngoals: " + "; ".join(f"{text}: {'met' if ok(hrc[metric]) else 'NOT met'}"
                                   for metric, text, ok in goals if metric in hrc))
    for metric, _, _ in goals:
        row = results.get(metric, {})
        if "hrc_bridge" in row and row.get("rospy"):
            ours, base = row["hrc_bridge"], row["rospy"]
            ratio = base / ours if metric.endswith(" ms") else ours / base
            print(f"  {metric}: {ratio:.2f}x rospy (goal 2x): {'met' if ratio >= 2 else 'NOT met'}")
    raw_rate = results.get("small msgs/s", {}).get("raw zenoh")
    if rospy_rate and raw_rate:
        print(f"small msgs: 2x rospy = {2 * rospy_rate:,.0f}/s; the raw zenoh ceiling (no rospy layer, no "
              f"deserialization) = {raw_rate:,.0f}/s = {raw_rate / rospy_rate:.2f}x rospy"
              + ("" if raw_rate >= 2 * rospy_rate else ": 2x rospy is above the ceiling"))
    floors = [results.get("service p50 ms", {}).get(i) for i in ("py tcp", "py unix")]
    floors = [f for f in floors if f]
    work = results.get("message work per call ms", {}).get("hrc_bridge")
    if rospy_p50 and floors and work:
        floor = min(floors)
        print(f"service: 2x rospy's persistent proxy = p50 {rospy_p50 / 2:.3f} ms; the floor of Python IPC "
              f"(bare socket ping-pong) = p50 {floor:.3f} ms "
              + ("(below it: NOT reachable by any Python IPC)" if floor > rospy_p50 / 2 else
                 f"+ the call's message work {work:.3f} ms = {floor + work:.3f} ms: "
                 + ("reachable only with no other per-call cost" if floor + work <= rospy_p50 / 2 else
                    "NOT reachable with these message classes")))


if __name__ == "__main__":
    sys.exit(main())
