"""The ``hrc-bridge`` command: one dispatcher over the rooms' own command modules.

Each subcommand lives beside the code it drives (``hrc_bridge/<room>/...:main``) and takes its own
``argv``; the table is :data:`hrc_bridge.commands.COMMANDS`, and this module only finds the entry
and imports it when it runs, so that ``hrc-bridge bag`` never loads pybullet and a broken room cannot
break the others. Nothing imports this module.
``HRC_BRIDGE_DEBUG=1`` shows tracebacks instead of one-line errors.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence

from hrc_bridge import __version__, subcommands
from hrc_bridge.commands import COMMANDS


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``hrc-bridge`` as a process: returns the exit code, or exits (see ``_finish``)."""
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in {"-h", "--help", "help"}:
        sys.stdout.write(subcommands.usage("hrc-bridge <command> [args ...]", COMMANDS))
        return 0
    if args[0] == "--version":
        print(f"hrc-bridge {__version__}")
        return 0
    name, rest = args[0], args[1:]
    if name not in COMMANDS:
        print(f"hrc-bridge: unknown command '{name}' (see 'hrc-bridge --help')", file=sys.stderr)
        return 2
    try:
        func = subcommands.load(COMMANDS, name)
    except (ImportError, AttributeError) as exc:
        print(f"hrc-bridge {name}: not available: {exc}", file=sys.stderr)
        return 2
    try:
        code = int(func(rest) or 0)
    except KeyboardInterrupt:
        code = 130
    except BrokenPipeError:
        code = 0
    except Exception as exc:  # the last line of defence: one line, never a traceback
        if os.environ.get("HRC_BRIDGE_DEBUG"):
            raise
        print(f"hrc-bridge {name}: error: {exc}", file=sys.stderr)
        code = 1
    return _finish(code)


def _finish(code: int) -> int:
    """The exit code, or for a process that used the transport its exit (see
    :func:`hrc_bridge.transport.session.exit_process`)."""
    session = sys.modules.get("hrc_bridge.transport.session")
    if session is None:  # never import the transport just to exit
        return code
    session.exit_process(code)
    return code  # not reached: exit_process exits
