"""``roslib`` on hrc_bridge: ``load_manifest`` (a no-op: no manifests to load), ``roslib.names``,
``roslib.packages`` over the package path and ``roslib.message``'s class lookups.
"""

from __future__ import annotations

from hrc_bridge.roslib import message, names, packages

__all__ = ["is_interactive", "load_manifest", "message", "names", "packages", "set_interactive"]

_interactive = False


def load_manifest(package_name: str, bootstrap_version: str = "0.7") -> None:
    """Accepted for old scripts (``roslib.load_manifest('pkg')``): imports resolve without it."""


def is_interactive() -> bool:
    return _interactive


def set_interactive(interactive: bool) -> None:
    global _interactive
    _interactive = bool(interactive)
