"""``hrc-bridge bag <verb>``: rosbag's command line (info, play, record, filter, check, ...).

Each verb lives in its own module with its own argparse parser (``<module>.main(argv)``); this
module only dispatches and turns errors into one line on stderr with a non-zero exit code.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Sequence

VERBS: dict[str, tuple[str, str]] = {
    "info": ("info", "summarize the contents of bag files"),
    "check": ("check", "check bag types against the bundled definitions (md5, definition)"),
    "play": ("play", "play back the contents of bags onto the graph"),
    "record": ("record", "record topics (and service calls) of the graph into a bag"),
    "filter": ("filter", "write the messages of a bag that match a Python expression"),
    "compress": ("compress", "compress bags (lz4 by default, or --bz2)"),
    "decompress": ("compress", "decompress bags"),
    "reindex": ("reindex", "rebuild the index of unindexed (.active) or damaged bags"),
    "echo": ("echo", "print the messages of a topic as YAML (rostopic echo -b)"),
    "export": ("export", "export a topic to CSV or JSON Lines, images to PNG files"),
}


def usage() -> str:
    width = max(map(len, VERBS))
    rows = "\n".join(f"  {verb:<{width}}  {help_}" for verb, (_, help_) in VERBS.items())
    return f"usage: hrc-bridge bag <command> [options]\n\ncommands:\n{rows}\n"


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hrc-bridge bag``; returns the exit code."""
    from .records import BagError

    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in {"-h", "--help", "help"}:
        sys.stdout.write(usage())
        return 0 if args else 2
    verb, rest = args[0], args[1:]
    if verb not in VERBS:
        print(f"hrc-bridge bag: unknown command '{verb}' (see 'hrc-bridge bag --help')", file=sys.stderr)
        return 2
    module = importlib.import_module(f"hrc_bridge.bag.{VERBS[verb][0]}")
    func = getattr(module, f"{verb}_main", None) or module.main
    try:
        return int(func(rest) or 0)
    except BagError as exc:
        print(f"hrc-bridge bag {verb}: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:
        return 0
