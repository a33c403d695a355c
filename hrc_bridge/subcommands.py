"""One registry mechanism for command lines with subcommands (``hrc-bridge <command>``, ``bag <verb>``).

A table maps each subcommand to ``("package.module:function", one-line help)``; the function takes
the remaining ``argv`` and returns an exit code. :func:`load` imports the target only when it runs,
so that ``hrc-bridge bag info`` never loads pybullet and a broken room cannot break the others;
:func:`usage` prints the table. :class:`Parser` is argparse with one-line usage errors, for the
subcommands' own parsers. This module imports nothing of hrc_bridge, so any command line may use it.
"""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable, Mapping

#: subcommand -> ("module:function", one-line help)
Table = Mapping[str, tuple[str, str]]


class Parser(argparse.ArgumentParser):
    """argparse with one-line usage errors (``prog: error: ... (see --help)``, exit code 2)."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


def usage(prog: str, table: Table, epilog: str = "") -> str:
    """The usage text of ``prog``: one row per subcommand with its help, then ``epilog``."""
    width = max(map(len, table))
    rows = "\n".join(f"  {name:<{width}}  {help_}" for name, (_, help_) in table.items())
    return f"usage: {prog}\n\ncommands:\n{rows}\n" + (f"\n{epilog}\n" if epilog else "")


def load(table: Table, name: str) -> Callable[[list[str]], int | None]:
    """The function registered for ``name``, imported now.

    Raises:
        KeyError: ``name`` is not in the table.
        ImportError, AttributeError: its module or function does not load.
    """
    module_name, func_name = table[name][0].split(":")
    return getattr(importlib.import_module(module_name), func_name)
