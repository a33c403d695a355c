"""``hrc-bridge bag <verb>``: rosbag's command line (info, play, record, filter, check, ...).

Each verb lives in its own module with its own argparse parser; this module registers them in the
one subcommand mechanism (:mod:`hrc_bridge.subcommands`, as ``hrc-bridge``'s own table) and turns
their errors into one line on stderr with a non-zero exit code.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence

from hrc_bridge import subcommands
from hrc_bridge.bag.records import BagError
from hrc_bridge.errors import HrcBridgeError

# verb -> ("module:function", one-line help)
VERBS: dict[str, tuple[str, str]] = {
    "info": ("hrc_bridge.bag.info:main", "summarize the contents of bag files"),
    "check": ("hrc_bridge.bag.check:main", "check bag types against the bundled definitions"),
    "play": ("hrc_bridge.bag.play:main", "play back the contents of bags onto the graph"),
    "record": ("hrc_bridge.bag.record:main", "record topics (and service calls) of the graph into a bag"),
    "filter": ("hrc_bridge.bag.filter:main", "write the messages of a bag that match a Python expression"),
    "compress": ("hrc_bridge.bag.compress:compress_main", "compress bags (bz2 by default, or --lz4)"),
    "decompress": ("hrc_bridge.bag.compress:decompress_main", "decompress bags"),
    "reindex": ("hrc_bridge.bag.reindex:main", "rebuild the index of unindexed (.active) or damaged bags"),
    "echo": ("hrc_bridge.bag.echo:main", "print the messages of a topic as YAML (rostopic echo -b)"),
    "export": ("hrc_bridge.bag.export:main", "export a topic to CSV or JSON Lines, images to PNG files"),
}

USAGE = "hrc-bridge bag <command> [options]"
LEFT_OUT = (
    "Left out on purpose: rosbag's fix (migration rules are rosbag_migration_rule Python plugins; "
    "'check' names the mismatched types) and encrypt/decrypt (no GPGME/AES encryptor plugins)."
)


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hrc-bridge bag``; returns the exit code."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in {"-h", "--help", "help"}:
        sys.stdout.write(subcommands.usage(USAGE, VERBS, LEFT_OUT))
        return 0 if args else 2
    verb, rest = args[0], args[1:]
    if verb not in VERBS:
        print(f"hrc-bridge bag: unknown command '{verb}' (see 'hrc-bridge bag --help')", file=sys.stderr)
        return 2
    func = subcommands.load(VERBS, verb)
    try:
        return int(func(rest) or 0)
    except (BagError, HrcBridgeError) as exc:
        print(f"hrc-bridge bag {verb}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
