"""The one import finder: virtual message modules, and rospy-world names under ``hrc-bridge exec``.

A single meta path finder (:data:`FINDER`) resolves

- always (registered when :mod:`hrc_bridge.msgs` is imported): ``hrc_bridge.msgs.<pkg>``,
  ``hrc_bridge.msgs.<pkg>.msg`` and ``hrc_bridge.msgs.<pkg>.srv`` for every known message package
  (the module objects :mod:`hrc_bridge.msg.modules` makes);
- after :func:`install` (what ``hrc-bridge exec`` runs first), also the top-level names rospy
  programs import, from the tables below:

  - :data:`MODULE_ALIASES`: ``rospy`` and every submodule (``rospy.impl.validators``...) to
    :mod:`hrc_bridge.rospy` (the very same module objects), ``rosgraph``, ``roslib``, and the
    pure-Python companions (``message_filters``, ``tf2_ros``, ``tf2_geometry_msgs``, ``cv_bridge``)
    to :mod:`hrc_bridge.companions`;
  - :data:`PACKAGE_PROXIES`: names that are both a client library and a message package
    (``actionlib``: its attributes are the library, ``actionlib.msg`` the messages);
  - :data:`PACKAGE_MODULES`: pure-Python modules that sit beside a message package's ``msg``
    (``sensor_msgs.point_cloud2``);
  - ``<pkg>``, ``<pkg>.msg``, ``<pkg>.srv`` for every known package (the modules of
    :mod:`hrc_bridge.msgs`, so classes are identical either way), with ``__all__`` listing every
    type, so ``from pkg.srv import *`` binds them;
  - ``genpy`` to a shim with ``Message``, ``Time``, ``Duration`` and the exception types.

``rosbag`` is deliberately not mapped (use ``hrc-bridge bag`` or rosbags). The types of the packages
on the package path are registered by ``hrc-bridge exec`` before it installs the mapping
(:mod:`hrc_bridge.launch.bootstrap`), so ``__all__`` lists them too.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import threading
import types
from collections.abc import Callable, Sequence

from hrc_bridge.msg.errors import DeserializationError, MessageError, SerializationError
from hrc_bridge.msg.message import Message
from hrc_bridge.msg.modules import PREFIX, known_packages, make_module
from hrc_bridge.msg.rostime import Duration, Time, TVal

#: top-level names (with all their submodules) mapped to hrc_bridge modules, imported on first use
MODULE_ALIASES = {
    "rospy": "hrc_bridge.rospy",
    "rosgraph": "hrc_bridge.rosgraph",
    "roslib": "hrc_bridge.roslib",
    "message_filters": "hrc_bridge.companions.message_filters",
    "tf2_ros": "hrc_bridge.companions.tf2_ros",
    "tf2_geometry_msgs": "hrc_bridge.companions.tf2_geometry_msgs",
    "cv_bridge": "hrc_bridge.companions.cv_bridge",
}
#: top-level names that are both a client library and a message package
PACKAGE_PROXIES = {"actionlib": "hrc_bridge.actionlib"}
#: pure-Python modules beside a message package's ``msg`` and ``srv``
PACKAGE_MODULES = {"sensor_msgs.point_cloud2": "hrc_bridge.companions.point_cloud2"}
NOT_MAPPED = frozenset({"rosbag"})
#: the runtime names of the ``genpy`` shim
_GENPY_NAMES: dict[str, object] = {
    "Message": Message, "Time": Time, "Duration": Duration, "TVal": TVal,
    "DeserializationError": DeserializationError, "SerializationError": SerializationError,
    "MessageException": MessageError,
}


def _genpy_module() -> types.ModuleType:
    module = types.ModuleType("genpy", "genpy shim (hrc_bridge): the runtime names scripts use.")
    for name, value in _GENPY_NAMES.items():
        setattr(module, name, value)
    return module


_SHIMS: dict[str, Callable[[], types.ModuleType]] = {"genpy": _genpy_module}


def _proxy_package(name: str, target: str) -> types.ModuleType:
    """A package ``name`` exposing ``target``'s attributes, whose ``.msg`` is the message package."""
    real = importlib.import_module(target)
    module = types.ModuleType(name, real.__doc__)
    module.__path__ = []
    # delegate every lookup (never a copy, so module-level state stays live)
    module.__dict__.update(__getattr__=lambda attr: getattr(real, attr), __dir__=lambda: dir(real))
    if hasattr(real, "__all__"):
        module.__dict__["__all__"] = real.__all__
    return module


def _message_module(fullname: str) -> types.ModuleType:
    """The virtual module ``hrc_bridge.msgs.<fullname>`` (``pkg``, ``pkg.msg`` or ``pkg.srv``)."""
    parts = fullname.split(".")
    return make_module(PREFIX + fullname, parts[0], parts[1] if len(parts) == 2 else None)


_CREATED: set[str] = set()


class _Loader(importlib.abc.Loader):
    """Creates a module with ``make`` (an existing module object is handed out as it is)."""

    def __init__(self, make: Callable[[], types.ModuleType], record: bool) -> None:
        self.make = make
        self.record = record

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> types.ModuleType:
        module = self.make()
        if self.record:
            _CREATED.add(spec.name)
        return module

    def exec_module(self, module: types.ModuleType) -> None:
        return None


class ImportFinder(importlib.abc.MetaPathFinder):
    """Resolves the virtual message modules, and the rospy world once ``mapping`` is on."""

    def __init__(self) -> None:
        self.mapping = False
        self._busy = threading.local()

    def find_spec(self, fullname: str, path: Sequence[str] | None = None,
                  target: types.ModuleType | None = None) -> importlib.machinery.ModuleSpec | None:
        if getattr(self._busy, "active", False):
            return None  # resolving imports modules (rosbags...): never recurse into ourselves
        if fullname.startswith(PREFIX):
            name = fullname[len(PREFIX):]
            if name in PACKAGE_MODULES:  # ``from sensor_msgs import point_cloud2`` asks for this name
                return self._module_spec(fullname, PACKAGE_MODULES[name])
            return self._message_spec(name, record=False)
        if not self.mapping or fullname.split(".")[0] in NOT_MAPPED:
            return None
        return self._mapped_spec(fullname)

    def _is_package(self, name: str) -> bool:
        self._busy.active = True
        try:
            return name in known_packages()
        finally:
            self._busy.active = False

    def _message_spec(self, name: str, record: bool) -> importlib.machinery.ModuleSpec | None:
        parts = name.split(".")
        if len(parts) > 2 or (len(parts) == 2 and parts[1] not in ("msg", "srv")):
            return None
        if not parts[0] or not self._is_package(parts[0]):
            return None
        def make() -> types.ModuleType:
            if record:  # the top-level name is the very module object of hrc_bridge.msgs
                return importlib.import_module(PREFIX + name)
            return _message_module(name)

        return importlib.machinery.ModuleSpec(PREFIX + name if not record else name, _Loader(make, record),
                                              is_package=len(parts) == 1)

    def _mapped_spec(self, fullname: str) -> importlib.machinery.ModuleSpec | None:
        top, _, rest = fullname.partition(".")
        if fullname in _SHIMS:
            return importlib.machinery.ModuleSpec(fullname, _Loader(_SHIMS[fullname], True))
        if top in MODULE_ALIASES:
            target = MODULE_ALIASES[top] + ("." + rest if rest else "")
            spec = importlib.util.find_spec(target)
            if spec is None:
                return None
            return importlib.machinery.ModuleSpec(
                fullname, _Loader(lambda: importlib.import_module(target), True),
                is_package=spec.submodule_search_locations is not None)
        if fullname in PACKAGE_PROXIES:
            return importlib.machinery.ModuleSpec(
                fullname, _Loader(lambda: _proxy_package(fullname, PACKAGE_PROXIES[fullname]), True),
                is_package=True)
        if fullname in PACKAGE_MODULES:
            return self._module_spec(fullname, PACKAGE_MODULES[fullname])
        return self._message_spec(fullname, record=True)

    def _module_spec(self, fullname: str, target: str) -> importlib.machinery.ModuleSpec:
        make = _Loader(lambda: importlib.import_module(target), True)
        return importlib.machinery.ModuleSpec(fullname, make)


#: the process's one finder
FINDER = ImportFinder()


def register() -> None:
    """Put :data:`FINDER` on ``sys.meta_path`` for the virtual message modules (idempotent)."""
    if FINDER not in sys.meta_path:
        sys.meta_path.append(FINDER)


def install() -> None:
    """Map the rospy world's imports to hrc_bridge in this process (idempotent)."""
    known_packages()  # build the registry before the finder can see the imports that does
    FINDER.mapping = True
    if sys.meta_path[:1] != [FINDER]:
        if FINDER in sys.meta_path:
            sys.meta_path.remove(FINDER)
        sys.meta_path.insert(0, FINDER)  # before the path finders: Debian's rospy must not win


def uninstall() -> None:
    """Stop mapping and forget the top-level modules the mapping created (for tests)."""
    FINDER.mapping = False
    for name in sorted(_CREATED):
        sys.modules.pop(name, None)
    _CREATED.clear()


def is_installed() -> bool:
    return FINDER.mapping
