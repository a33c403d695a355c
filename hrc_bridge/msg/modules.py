"""The virtual message modules: ``hrc_bridge.msgs.<pkg>``, ``hrc_bridge.msgs.<pkg>.msg`` and ``.srv``.

:func:`make_module` builds the module object the import finder of :mod:`hrc_bridge.msg.compat`
hands out. A ``msg`` or ``srv`` module generates its classes on first attribute access (PEP 562
``__getattr__``), so importing one type builds only that type, and its ``__all__`` (computed on each
use, so types registered later are listed too) names every type, so ``from pkg.msg import *`` binds
them. The package :mod:`hrc_bridge.msgs` is only the namespace these modules live in.
"""

from __future__ import annotations

import sys
import types
from collections.abc import Callable
from typing import Any

from hrc_bridge.msg.errors import UnknownTypeError
from hrc_bridge.msg.types import registry

__all__ = ["PREFIX", "known_packages", "make_module"]

#: where the virtual message modules live
PREFIX = "hrc_bridge.msgs."


def known_packages() -> frozenset[str]:
    """Packages that have messages or services (bundled, Noetic or registered)."""
    return registry().packages()


def _type_module_getattr(package: str, kind: str) -> Callable[[str], Any]:
    def __getattr__(name: str) -> Any:
        if name == "__all__":  # computed on each use: types registered later are listed too
            return _type_names(package, kind)
        if name.startswith("__"):
            raise AttributeError(name)
        reg = registry()
        full = f"{package}/{name}"
        try:
            if kind == "srv" and full in reg.srvs:
                value: Any = reg.service_class(full)
            elif kind == "srv" and full not in reg.service_halves:
                raise UnknownTypeError(full)
            elif kind == "msg" and (full in reg.service_halves or reg.find_msg(full) is None):
                raise UnknownTypeError(full)
            else:
                value = reg.message_class(full)
        except UnknownTypeError as exc:
            raise AttributeError(f"module '{package}.{kind}' has no {kind} type '{name}'") from exc
        setattr(sys.modules[f"{PREFIX}{package}.{kind}"], name, value)
        return value

    return __getattr__


def _type_names(package: str, kind: str) -> list[str]:
    reg = registry()
    if kind == "srv":
        names = [n for n in reg.srvs if n.startswith(package + "/")]
        names += [n for n in reg.service_halves if n.startswith(package + "/")]
    else:
        names = [n for n in reg.message_names()
                 if n.startswith(package + "/") and n not in reg.service_halves]
    return sorted(n.split("/")[1] for n in names)


def make_module(fullname: str, package: str, kind: str | None) -> types.ModuleType:
    """The module object for ``<prefix><package>[.<kind>]`` (``kind`` is ``msg``, ``srv`` or None)."""
    module = types.ModuleType(fullname)
    if kind is None:
        module.__path__ = []
        module.__doc__ = f"ROS 1 package {package} (virtual, hrc_bridge)."
        return module
    module.__doc__ = f"ROS 1 {kind} types of {package} (virtual, hrc_bridge)."
    # module-level __getattr__/__dir__ (PEP 562) are plain attributes of the module object
    module.__dict__.update(__getattr__=_type_module_getattr(package, kind),
                           __dir__=lambda: _type_names(package, kind))
    return module
