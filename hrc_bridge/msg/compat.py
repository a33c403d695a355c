"""Import hook for unmodified rospy programs: ``import rospy``, ``from std_msgs.msg import String``.

:func:`install` puts a meta path finder first on ``sys.meta_path`` that resolves

- ``<pkg>``, ``<pkg>.msg``, ``<pkg>.srv`` for every known message package to the virtual modules of
  :mod:`hrc_bridge.msgs` (the very same module objects, so classes are identical either way);
- ``rospy`` to :mod:`hrc_bridge.rospy` and ``actionlib`` to :mod:`hrc_bridge.transport.actionlib`
  (``actionlib.msg`` still gives the ``actionlib`` message package, as in ROS);
- ``roslib`` and ``roslib.message`` to a small shim (``load_manifest`` is a no-op,
  ``get_message_class``/``get_service_class`` return our classes), and ``genpy`` to a shim with
  ``Message``, ``Time``, ``Duration`` and the exception types, for scripts that import them.

``rosbag`` is deliberately not hijacked (use ``hrc-bridge bag`` or rosbags). ``hrc-bridge exec`` calls
:func:`install` before running a script.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import threading
import types
from collections.abc import Callable, Sequence

from hrc_bridge.msgs import PREFIX, known_packages

#: top-level names mapped to hrc_bridge modules (the modules are imported on first use)
MODULE_ALIASES = {"rospy": "hrc_bridge.rospy"}
#: top-level names that are both a client library and a message package
PACKAGE_PROXIES = {"actionlib": "hrc_bridge.actionlib"}
NOT_HIJACKED = frozenset({"rosbag"})


def _roslib_module() -> types.ModuleType:
    module = types.ModuleType("roslib", "roslib shim (hrc_bridge): manifests are not needed.")
    module.__path__ = []
    module.load_manifest = lambda package_name: None
    return module


def _roslib_message_module() -> types.ModuleType:
    from hrc_bridge import msg

    module = types.ModuleType("roslib.message", "roslib.message shim (hrc_bridge).")

    def get_message_class(message_type: str, reload_on_error: bool = False) -> type | None:
        try:
            return msg.get_message_class(message_type)
        except msg.UnknownTypeError:
            return None

    def get_service_class(service_type: str, reload_on_error: bool = False) -> type | None:
        try:
            return msg.get_service_class(service_type)
        except msg.UnknownTypeError:
            return None

    module.get_message_class = get_message_class
    module.get_service_class = get_service_class
    module.Message = msg.Message
    module.strify_message = msg.strify_message
    return module


def _genpy_module() -> types.ModuleType:
    from hrc_bridge import msg

    module = types.ModuleType("genpy", "genpy shim (hrc_bridge): the runtime names scripts use.")
    for name in ("Message", "Time", "Duration", "TVal", "DeserializationError", "SerializationError"):
        setattr(module, name, getattr(msg, name))
    module.MessageException = msg.MessageError
    return module


_SHIMS: dict[str, Callable[[], types.ModuleType]] = {
    "roslib": _roslib_module,
    "roslib.message": _roslib_message_module,
    "genpy": _genpy_module,
}


def _proxy_package(name: str, target: str) -> types.ModuleType:
    """A package ``name`` exposing ``target``'s attributes, whose ``.msg`` is the message package."""
    real = importlib.import_module(target)
    module = types.ModuleType(name, real.__doc__)
    module.__path__ = []
    # delegate every lookup (never a copy, so module-level state stays live)
    module.__getattr__ = lambda attr: getattr(real, attr)
    module.__dir__ = lambda: dir(real)
    if hasattr(real, "__all__"):
        module.__all__ = real.__all__
    return module


_CREATED: set[str] = set()


class _Loader(importlib.abc.Loader):
    def __init__(self, make: Callable[[], types.ModuleType]) -> None:
        self.make = make

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        module = self.make()
        _CREATED.add(spec.name)
        return module

    def exec_module(self, module: types.ModuleType) -> None:
        return None


class CompatFinder(importlib.abc.MetaPathFinder):
    """Resolves rospy-world top-level names to hrc_bridge (see the module docstring)."""

    def __init__(self) -> None:
        self._busy = threading.local()

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: types.ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        top = fullname.split(".")[0]
        if top in NOT_HIJACKED or getattr(self._busy, "active", False):
            return None
        self._busy.active = True  # resolving may import (rosbags...): never recurse into ourselves
        try:
            make = self._resolve(fullname)
        finally:
            self._busy.active = False
        if make is None:
            return None
        is_package = "." not in fullname
        return importlib.machinery.ModuleSpec(fullname, _Loader(make), is_package=is_package)

    def _resolve(self, fullname: str) -> Callable[[], types.ModuleType] | None:
        if fullname in _SHIMS:
            return _SHIMS[fullname]
        if fullname in MODULE_ALIASES:
            return lambda: importlib.import_module(MODULE_ALIASES[fullname])
        if fullname in PACKAGE_PROXIES:
            return lambda: _proxy_package(fullname, PACKAGE_PROXIES[fullname])
        parts = fullname.split(".")
        if len(parts) > 2 or (len(parts) == 2 and parts[1] not in ("msg", "srv")):
            return None
        if parts[0] in MODULE_ALIASES or parts[0] in _SHIMS or parts[0] not in known_packages():
            return None
        return lambda: importlib.import_module(PREFIX + fullname)


_FINDER = CompatFinder()


def install() -> None:
    """Make rospy-world imports resolve to hrc_bridge in this process (idempotent)."""
    if _FINDER not in sys.meta_path:
        known_packages()  # build the registry before the hook can see the imports that does
        sys.meta_path.insert(0, _FINDER)


def uninstall() -> None:
    """Remove the hook and the top-level modules it created (for tests)."""
    if _FINDER in sys.meta_path:
        sys.meta_path.remove(_FINDER)
    for name in sorted(_CREATED):
        sys.modules.pop(name, None)
    _CREATED.clear()


def is_installed() -> bool:
    return _FINDER in sys.meta_path
