"""``hrc-bridge ros1-bridge``: mirror a live ROS 1 graph and hrc_bridge both ways."""

from __future__ import annotations

import argparse
import signal
import sys
import threading

from hrc_bridge.ros1_bridge.bridge import DEFAULT_SERVICE_DENY, Bridge, BridgeConfig
from hrc_bridge.ros1_bridge.master import MasterError


def _positive(text: str) -> float:
    try:
        value = float(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from exc
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0: {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hrc-bridge ros1-bridge",
        description="Bridge a live ROS 1 graph (ROS_MASTER_URI) and hrc_bridge both ways: topics and "
        "services as raw bytes in the zenoh-bridge-ros1 key format, with types, md5s, message "
        "definitions and latching carried across. The bridge is a ROS 1 node by protocol (XML-RPC and "
        "TCPROS on $ROS_IP / $ROS_HOSTNAME, default 127.0.0.1): no ROS install is needed. "
        "The hrc_bridge side is configured by HRC_BRIDGE_ZENOH_PORT / HRC_BRIDGE_ZENOH_CONFIG like "
        "every hrc_bridge process.")
    p.add_argument("--master", metavar="URI", help="ROS master URI (default: $ROS_MASTER_URI)")
    p.add_argument("--name", default="hrc_ros1_bridge",
                   help="node name of the bridge on both sides (default: %(default)s)")
    p.add_argument("--bridge-ns", "--bridge_namespace", dest="bridge_ns", metavar="NS",
                   help="bridge namespace chunk of the zenoh keys of what the bridge publishes "
                   "(default: $HRC_BRIDGE_NS or '*')")
    p.add_argument("--interval", type=_positive, default=0.25, metavar="SECONDS",
                   help="ROS master polling interval (default: %(default)s)")
    p.add_argument("--allow", default=".*", metavar="REGEX",
                   help="bridge only topics whose whole name matches (default: all)")
    p.add_argument("--deny", default="", metavar="REGEX", help="never bridge topics whose whole name matches")
    p.add_argument("--allow-services", default=".*", metavar="REGEX",
                   help="bridge only services whose whole name matches (default: all)")
    p.add_argument("--deny-services", default=DEFAULT_SERVICE_DENY, metavar="REGEX",
                   help="never bridge services whose whole name matches (default: %(default)s, the "
                   "logger services every ROS node has; '' bridges them too)")
    direction = p.add_mutually_exclusive_group()
    direction.add_argument("--ros-to-zenoh-only", action="store_true",
                           help="only mirror ROS publishers and services into hrc_bridge")
    direction.add_argument("--zenoh-to-ros-only", action="store_true",
                           help="only mirror hrc_bridge publishers and services into ROS")
    p.add_argument("--service-timeout", type=_positive, default=300.0, metavar="SECONDS",
                   help="bound of one bridged service call (default: %(default)s)")
    p.add_argument("--master-timeout", type=_positive, default=None, metavar="SECONDS",
                   help="give up when the master does not answer at start (default: keep waiting)")
    p.add_argument("--queue-size", type=int, default=None, metavar="N",
                   help="queue of the ROS-side publishers, written by a thread each, oldest dropped "
                   "when full (default: none, publish synchronously)")
    p.add_argument("--no-params", action="store_true",
                   help="do not serve the ROS master's parameters to the hrc_bridge side (by default the "
                   "bridge does, unless a parameter server already answers there)")
    p.add_argument("-q", "--quiet", action="store_true", help="do not print what is being bridged")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the bridge until SIGINT/SIGTERM (or the master's shutdown); exit 2 when the master is missing."""
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    config = BridgeConfig(
        name=args.name, master_uri=args.master, bridge_ns=args.bridge_ns, interval=args.interval,
        allow=args.allow, deny=args.deny, allow_services=args.allow_services,
        deny_services=args.deny_services, to_zenoh=not args.zenoh_to_ros_only,
        to_ros=not args.ros_to_zenoh_only, service_timeout=args.service_timeout,
        master_timeout=args.master_timeout, queue_size=args.queue_size, params=not args.no_params,
        quiet=args.quiet)
    try:
        bridge = Bridge(config)
    except ValueError as exc:
        print(f"hrc-bridge ros1-bridge: {exc}", file=sys.stderr)
        return 2
    stop = threading.Event()

    def on_signal(signum: int, frame: object) -> None:
        stop.set()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        try:
            bridge.start(stop)
        except MasterError as exc:
            if stop.is_set():
                return 0
            print(f"hrc-bridge ros1-bridge: {exc}", file=sys.stderr)
            return 2
        except Exception as exc:  # bad name or namespace, zenoh config: one line, not a traceback
            print(f"hrc-bridge ros1-bridge: cannot start: {type(exc).__name__}: {exc}", file=sys.stderr)
            return 2
        bridge.run(stop)
    finally:
        bridge.close()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return 0
