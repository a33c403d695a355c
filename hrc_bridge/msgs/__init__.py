"""Virtual message modules: ``from hrc_bridge.msgs.std_msgs.msg import String``.

``hrc_bridge.msgs.<pkg>`` exists for every known message package, with submodules ``msg`` and
``srv`` whose attributes are generated on first access (PEP 562 ``__getattr__``), so importing one type
builds only that type, and whose ``__all__`` lists every type (``from ... import *``). The import
finder of :mod:`hrc_bridge.msg.compat` (registered when this package is imported) creates them, and
hands out the same modules under the top-level names rospy code uses.
"""

from __future__ import annotations

import sys
import types
from typing import Any

from hrc_bridge.msg import compat as _compat

PREFIX = __name__ + "."


def known_packages() -> set[str]:
    """Packages that have messages or services (bundled, Noetic or registered)."""
    from hrc_bridge.msg import registry

    return registry().packages()


def _type_module_getattr(package: str, kind: str):
    def __getattr__(name: str) -> Any:
        from hrc_bridge.msg import UnknownTypeError, registry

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
    return module


# the one finder of hrc_bridge (:mod:`hrc_bridge.msg.compat`) creates these modules
_compat.register()
