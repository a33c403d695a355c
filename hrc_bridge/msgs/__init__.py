"""Virtual message modules: ``from hrc_bridge.msgs.std_msgs.msg import String``.

``hrc_bridge.msgs.<pkg>`` exists for every known message package, with submodules ``msg`` and
``srv`` whose attributes are generated on first access (PEP 562 ``__getattr__``), so importing one type
builds only that type. A meta path finder (installed when this package is imported) creates them.
:mod:`hrc_bridge.msg.compat` reuses the same modules under the top-level names rospy code uses.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import types
from collections.abc import Sequence
from typing import Any

PREFIX = __name__ + "."


def known_packages() -> set[str]:
    """Packages that have messages or services (bundled, Noetic or registered)."""
    from hrc_bridge.msg import registry

    return registry().packages()


def _type_module_getattr(package: str, kind: str):
    def __getattr__(name: str) -> Any:
        from hrc_bridge.msg import UnknownTypeError, registry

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
        except UnknownTypeError:
            raise AttributeError(f"module '{package}.{kind}' has no {kind} type '{name}'") from None
        setattr(sys.modules[f"{PREFIX}{package}.{kind}"], name, value)
        return value

    return __getattr__


def _type_names(package: str, kind: str) -> list[str]:
    from hrc_bridge.msg import registry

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
    module.__getattr__ = _type_module_getattr(package, kind)
    module.__dir__ = lambda: _type_names(package, kind)
    module.__all__ = _type_names(package, kind)
    return module


class _Loader(importlib.abc.Loader):
    def __init__(self, package: str, kind: str | None) -> None:
        self.package = package
        self.kind = kind

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        return make_module(spec.name, self.package, self.kind)

    def exec_module(self, module: types.ModuleType) -> None:
        return None


def split_name(fullname: str, prefix: str) -> tuple[str, str | None] | None:
    """``<prefix>pkg`` -> ``(pkg, None)``, ``<prefix>pkg.msg`` -> ``(pkg, 'msg')``; else None."""
    if not fullname.startswith(prefix):
        return None
    parts = fullname[len(prefix):].split(".")
    if len(parts) == 1 and parts[0]:
        return parts[0], None
    if len(parts) == 2 and parts[1] in ("msg", "srv"):
        return parts[0], parts[1]
    return None


class MsgsFinder(importlib.abc.MetaPathFinder):
    """Finds ``hrc_bridge.msgs.<pkg>[.msg|.srv]`` for every known package."""

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: types.ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        parts = split_name(fullname, PREFIX)
        if parts is None or parts[0] not in known_packages():
            return None
        package, kind = parts
        return importlib.machinery.ModuleSpec(fullname, _Loader(package, kind), is_package=kind is None)


if not any(isinstance(f, MsgsFinder) for f in sys.meta_path):
    sys.meta_path.append(MsgsFinder())
