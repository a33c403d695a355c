"""Transport benchmark: hrc_bridge vs raw Zenoh (same payloads) vs Debian rospy (TCPROS), one run.

    python bench/transport.py [--small N] [--images N] [--calls N] [--repeat N] [--no-rospy]

Every figure is measured between two separate processes on loopback, started by this script:
pub/sub throughput of 100-byte messages (std_msgs/String, msgs/s at the subscriber, deserialized
for hrc_bridge and rospy), 640x400 rgb8 sensor_msgs/Image (MB/s), and service round trips of
``human_robot_collaboration_msgs/DoAction`` (p50/p99 over N sequential calls; rospy both with a
persistent proxy and with the default one, which opens a connection per call). rospy runs under
``/usr/bin/python3`` with a private rosmaster on a free port (skipped when not installed).
The table ends with the ratios hrc_bridge/raw zenoh and hrc_bridge/rospy and the issue's goals.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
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


def worker(args: argparse.Namespace) -> None:
    mode, n = args.worker, args.n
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
        elif mode == "hrc-cli":
            rospy.wait_for_service("/bench_srv", timeout=30)
            proxy = rospy.ServiceProxy("/bench_srv", DoAction)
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

    String, Image, DoAction, DoActionResponse = _hrc_classes()
    sess = get_session()
    kind = Image if "image" in mode else String
    key = keys.data_key(kind._type, kind._md5sum, "/bench")
    if mode in ("raw-sub-small", "raw-sub-image"):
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
        pub = sess.declare_publisher(key, congestion_control=zenoh.CongestionControl.BLOCK)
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
        querier = sess.declare_querier(skey, timeout=10)
        req = serialize(DoAction._request_class("hold", [1]))
        lat = []
        for _ in range(n + 50):
            t = time.perf_counter()
            for reply in querier.get(payload=req):
                reply.ok.payload.to_bytes()
                break
            lat.append(time.perf_counter() - t)
        Path(args.out).write_text(json.dumps({"lat": lat[50:]}))


ROSPY_WORKER = r'''
import json, sys, time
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
    Path(ready).write_text("ready")
    time.sleep(300)
else:
    rospy.wait_for_service("/bench_srv", timeout=30)
    proxy = rospy.ServiceProxy("/bench_srv", DoAction, persistent=(mode == "cli-persistent"))
    lat = []
    for i in range(n + 50):
        t = time.perf_counter()
        proxy("hold", [i % 100])
        lat.append(time.perf_counter() - t)
    Path(out).write_text(json.dumps({"lat": lat[50:]}))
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
        procs.append(subprocess.Popen([*second_cmd, outs[1], unused + ".ready"], env=env,
                                      stdout=subprocess.DEVNULL, stderr=err))
        _wait_file(out, procs, timeout)
        time.sleep(0.05)
        result = json.loads(out.read_text())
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
    parser.add_argument("--only", choices=["small", "image", "service"], action="append",
                        help="run only these sections (repeatable; default: all)")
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

    def pubsub(impl: str, recv: list[str], send: list[str], env_of, kind: str, n: int) -> None:
        rates, mbs = [], []
        for rep in range(args.repeat):
            res = _pair(recv, send, env_of(), tmp, f"{impl}-{kind}-{rep}")
            rate, mbps = _throughput(res)
            secs = res["last"] - res.get("start", res["last"])
            print(f"  {impl:<14} {kind}: received {res['count']} of {n} in {secs:.2f} s", flush=True)
            rates.append(rate)
            mbs.append(mbps)
        if kind == "small":
            record(impl, "small msgs/s", statistics.median(rates))
        else:
            record(impl, "image MB/s", statistics.median(mbs))

    def service(impl: str, srv: list[str], cli: list[str], env_of, label: str = "") -> None:
        p50s, p99s = [], []
        for rep in range(args.repeat):
            res = _pair(srv, cli, env_of(), tmp, f"{impl}-srv{label}-{rep}", result_from_second=True)
            p50, p99 = _percentiles(res["lat"])
            p50s.append(p50)
            p99s.append(p99)
        p50, p99 = statistics.median(p50s), statistics.median(p99s)
        record(impl, f"service{label} p50 ms", p50)
        record(impl, f"service{label} p99 ms", p99)
        if impl == "hrc_bridge":  # one code path for persistent and default proxies: no connection set-up
            for metric, value in ((" (new conn) p50 ms", p50), (" (new conn) p99 ms", p99)):
                results.setdefault(f"service{metric}", {})[impl] = value

    print(f"transport bench: {args.small} small msgs, {args.images} images, {args.calls} calls, "
          f"median of {args.repeat} runs each", flush=True)
    only = set(args.only or ["small", "image", "service"])
    for impl, prefix in (("hrc_bridge", "hrc"), ("raw zenoh", "raw")):
        if "small" in only:
            pubsub(impl, _own(f"{prefix}-sub-small", args.small), _own(f"{prefix}-pub-small", args.small),
                   zenv, "small", args.small)
        if "image" in only:
            pubsub(impl, _own(f"{prefix}-sub-image", args.images), _own(f"{prefix}-pub-image", args.images),
                   zenv, "image", args.images)
        if "service" in only:
            service(impl, _own(f"{prefix}-srv", 0), _own(f"{prefix}-cli", args.calls), zenv)

    if not args.no_rospy and _rospy_available():
        sys.path.insert(0, str(ROOT / "tests"))
        import oracle

        with oracle.roscore(tmp) as ros_env:

            def env() -> dict[str, str]:
                return ros_env

            small = min(args.small, 50_000)
            if "small" in only:
                pubsub("rospy", _ros("sub-small", small), _ros("pub-small", small), env, "small", small)
            if "image" in only:
                pubsub("rospy", _ros("sub-image", args.images), _ros("pub-image", args.images), env, "image",
                       args.images)
            if "service" in only:
                service("rospy", _ros("srv", 0), _ros("cli-persistent", args.calls), env)
                service("rospy", _ros("srv", 0), _ros("cli-default", min(args.calls, 1000)), env,
                        " (new conn)")
    else:
        print("  rospy baseline skipped (Debian rospy not available or --no-rospy)")

    impls = ["hrc_bridge", "raw zenoh", "rospy"]
    print("\n" + f"{'metric':<30}" + "".join(f"{i:>14}" for i in impls) + f"{'vs zenoh':>10}{'vs rospy':>10}")
    lower_better = ("p50", "p99")
    for metric, row in results.items():
        cells = "".join(f"{row[i]:14.3f}" if i in row else f"{'-':>14}" for i in impls)
        ratios = ""
        ours = row.get("hrc_bridge")
        for base in ("raw zenoh", "rospy"):
            if ours and base in row and row[base]:
                r = (row[base] / ours) if any(k in metric for k in lower_better) else (ours / row[base])
                ratios += f"{r:9.2f}x"
            else:
                ratios += f"{'-':>10}"
        print(f"{metric:<30}{cells}{ratios}")
    print("(ratios: how many times better hrc_bridge is; < 1 means slower. 'service' compares with rospy's"
          " persistent proxy, 'service (new conn)' with its default proxy, which connects per call; an"
          " hrc_bridge proxy is the same either way)")
    hrc = {m: r.get("hrc_bridge", 0.0) for m, r in results.items()}
    print("\ngoals: service p50 < 0.5 ms: {}; >= 30,000 small msgs/s: {}; >= 300 MB/s images: {}".format(
        "met" if hrc.get("service p50 ms", 9) < 0.5 else "NOT met",
        "met" if hrc.get("small msgs/s", 0) >= 30_000 else "NOT met",
        "met" if hrc.get("image MB/s", 0) >= 300 else "NOT met"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
