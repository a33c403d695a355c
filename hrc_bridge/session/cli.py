"""The command lines of recorded sessions: ``hrc-bridge regress`` and ``hrc-bridge replay-peer``.

``regress BAG`` re-plans a session bag offline (:mod:`hrc_bridge.session.regress`) and prints
"identical" (exit 0) or the first differing decision (exit 1); ``replay-peer BAG`` serves the
recorded robot and human to a live planner (:mod:`hrc_bridge.session.replay_peer`). Both take a
bare bag name (``session_A.bag``) that is not a file as one of the bags shipped with the package.
Bad input gives one line on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys

from hrc_bridge import rospy
from hrc_bridge.bag import BagError
from hrc_bridge.planner.record import RecordError, parse_overrides
from hrc_bridge.resources import bags_dir
from hrc_bridge.session.recording import SESSION_TOPICS, SessionError, resolve_bag, slim_session
from hrc_bridge.session.regress import regress
from hrc_bridge.session.replay_peer import ReplayPeer, load_recording

__all__ = ["peer_main", "regress_main"]

_BAG_HELP = ("a session bag (from supportive.launch / hrc-bridge demo); a bare name that is not a file, "
             "e.g. session_A.bag, is one of the bags shipped with hrc_bridge")


def regress_main(argv: list[str] | None = None) -> int:
    """``hrc-bridge regress BAG [--set NAME=VALUE ...] [--tolerance T] [--json] [--slim OUT]``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge regress",
        description="Re-run the planner on a recorded session bag (recorded seed, parameters and "
        "observations) and report the first differing decision (exit 1) or 'identical' (exit 0). "
        f"Shipped bags: {bags_dir()}.",
    )
    parser.add_argument("bag", help=_BAG_HELP)
    parser.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="change a planner parameter (JSON value, checked against the parameter's type); repeatable",
    )
    parser.add_argument("--tolerance", type=float, default=1e-6, help="allowed p_H difference (default 1e-6)")
    parser.add_argument("--json", action="store_true", help="print the result as JSON")
    parser.add_argument(
        "--slim",
        metavar="OUT",
        help="also write the planner-relevant topics of BAG to OUT "
        "(what regress and replay-peer need; for regression bags kept in a repository)",
    )
    opts = parser.parse_args(argv)
    try:
        overrides = parse_overrides(opts.overrides)
        result = regress(opts.bag, overrides, opts.tolerance)
    except (SessionError, RecordError) as exc:
        print(f"hrc-bridge regress: {exc}", file=sys.stderr)
        return 2
    except (ValueError, TypeError, KeyError) as exc:
        print(f"hrc-bridge regress: cannot rebuild the planner: {exc}", file=sys.stderr)
        return 2
    if opts.slim:
        count = slim_session(opts.bag, opts.slim)
        print(f"{opts.slim}: {count} messages of {len(SESSION_TOPICS)} session topics", file=sys.stderr)
    if opts.json:
        diff = result.difference
        print(
            json.dumps(
                {
                    "bag": opts.bag,
                    "identical": result.identical,
                    "compared": result.compared,
                    "decisions": len(result.session.decisions),
                    "difference": None
                    if diff is None
                    else {
                        "step": diff.step,
                        "field": diff.field,
                        "recorded": diff.recorded,
                        "replanned": diff.replanned,
                    },
                }
            )
        )
    else:
        print(f"{opts.bag}: {result.summary()}")
    return 0 if result.identical else 1


def peer_main(argv: list[str] | None = None) -> int:
    """``hrc-bridge replay-peer BAG [--speed S] [--idle-exit S] [--duration S]``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge replay-peer",
        description="Serve the recorded robot (DoAction, TTS) and human (cuff presses, speech) of a "
        "session bag to a live planner process, with a /clock of its own. Exit 0 if every call of the "
        "planner matched the recording.",
    )
    parser.add_argument("bag", help=_BAG_HELP)
    parser.add_argument("--speed", type=float, default=10.0, help="sim seconds per wall second (default 10)")
    parser.add_argument(
        "--idle-exit",
        type=float,
        default=None,
        metavar="S",
        help="exit S wall seconds after the last recorded call was served",
    )
    parser.add_argument("--duration", type=float, default=None, metavar="S", help="exit after S wall seconds")
    parser.add_argument(
        "--keep-going",
        action="store_true",
        help="keep serving after the planner departed from the recording (default: exit 1)",
    )
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = [a for a in argv if ":=" in a]
    opts = parser.parse_args([a for a in argv if ":=" not in a])
    if opts.speed <= 0:
        print("hrc-bridge replay-peer: --speed must be > 0", file=sys.stderr)
        return 2
    try:
        recording = load_recording(opts.bag)
    except (BagError, OSError) as exc:
        print(f"hrc-bridge replay-peer: {exc}", file=sys.stderr)
        return 2
    calls = sum(len(a) for a in recording.anchors.values())
    if not calls:
        print(
            f"hrc-bridge replay-peer: {resolve_bag(opts.bag)}: no recorded service calls "
            "(not a session bag?)",
            file=sys.stderr,
        )
        return 2
    rospy.init_node("replay_peer", argv=["replay_peer", *ros_args], disable_signals=True)
    peer = ReplayPeer(
        recording, rospy, opts.speed, log=lambda s: print(s, flush=True), keep_going=opts.keep_going
    )
    signal.signal(signal.SIGINT, lambda *_: peer.stop())
    signal.signal(signal.SIGTERM, lambda *_: peer.stop())
    print(f"replay-peer: serving {calls} recorded calls of {opts.bag} at {opts.speed:g}x", flush=True)
    try:
        code = peer.run(opts.duration, opts.idle_exit)
    finally:
        rospy.signal_shutdown("replay finished")
    served = peer.calls
    print(
        f"replay-peer: {served}/{calls} calls served, "
        f"{'no divergence' if not peer.mismatches else 'diverged: ' + peer.mismatches[0]}",
        flush=True,
    )
    return code
