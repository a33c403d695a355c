"""The type registry: bundled definitions + ROS 1 Noetic, one rosbags type store, classes by name.

Sources, in order of precedence:

1. the bundled ``definitions/<pkg>/{msg,srv}`` files (original texts, comments kept: their full texts
   are byte-identical to what ROS 1 writes into bags);
2. the rosbags ``ROS1_NOETIC`` store for every other Noetic type (its texts have comments stripped,
   which is all that is left of them);
3. :func:`register_definition`: types known only from a ``message_definition`` (bags, foreign
   publishers), like ``genpy.dynamic.generate_dynamic``.

md5 sums and full texts follow genmsg's rules (:mod:`hrc_bridge.msg.spec`); services get md5s too.
Classes are generated on first use and cached.
"""

from __future__ import annotations

import threading
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from hrc_bridge.msg.codegen import generate_class
from hrc_bridge.msg.errors import InvalidDefinitionError, UnknownTypeError
from hrc_bridge.msg.message import Message
from hrc_bridge.msg.spec import (
    HEADER,
    MsgSpec,
    SrvSpec,
    md5_of_texts,
    md5_text,
    parse_msg,
    parse_srv,
    split_full_text,
)
from hrc_bridge.msg.spec import full_text as genmsg_full_text

if TYPE_CHECKING:
    from rosbags.typesys.store import Typestore

DEFINITIONS = Path(__file__).parent / "definitions"
_LOCK = threading.RLock()
#: rosbags packages that are ROS 2 artefacts of its ROS 1 store, not ROS 1 message packages
_NOT_ROS1 = frozenset({"builtin_interfaces"})


def normalize(name: str) -> str:
    """``pkg/msg/Type``, ``pkg/srv/Type``, ``/pkg/Type`` -> ``pkg/Type``; ``Header`` -> its std_msgs type."""
    parts = [p for p in name.strip().split("/") if p]
    if len(parts) == 3 and parts[1] in ("msg", "srv"):
        parts = [parts[0], parts[2]]
    if parts == ["Header"]:
        return HEADER
    return "/".join(parts)


class ServiceDefinition:
    """Base of generated service classes (genpy's ``DoAction`` with ``_request_class`` ...)."""

    _type: str = ""
    _md5sum: str = ""
    _request_class: type[Message]
    _response_class: type[Message]


class Registry:
    """Specs and classes of one namespace of types (the global one, or a bag's own definitions)."""

    def __init__(self, parent: Registry | None = None, module_prefix: str = "hrc_bridge.msgs") -> None:
        self.parent = parent
        self.module_prefix = module_prefix
        self.msgs: dict[str, MsgSpec] = {}
        self.srvs: dict[str, SrvSpec] = {}
        self.service_halves: dict[str, str] = {}  # "pkg/DoActionRequest" -> "pkg/DoAction"
        self.full_texts: dict[str, str] = {}  # verbatim full texts of registered definitions
        self._md5: dict[str, str] = {}
        self._classes: dict[str, type[Message]] = {}
        self._srv_classes: dict[str, type[ServiceDefinition]] = {}
        self._packages: frozenset[str] | None = None

    # --- specs ---------------------------------------------------------------------------------
    def add_msg(self, spec: MsgSpec) -> None:
        self.msgs[spec.full_name] = spec
        self._packages = None

    def add_srv(self, spec: SrvSpec) -> None:
        self.srvs[spec.full_name] = spec
        for half in (spec.request, spec.response):
            self.msgs[half.full_name] = half
            self.service_halves[half.full_name] = spec.full_name
        self._packages = None

    def find_msg(self, name: str) -> MsgSpec | None:
        spec = self.msgs.get(name)
        if spec is None:
            spec = self._lazy_msg(name)
        if spec is None and self.parent is not None:
            return self.parent.find_msg(name)
        return spec

    def _lazy_msg(self, name: str) -> MsgSpec | None:
        return None

    def msg_spec(self, name: str) -> MsgSpec:
        spec = self.find_msg(normalize(name))
        if spec is None:
            raise UnknownTypeError(f"unknown message type '{name}'")
        return spec

    def srv_spec(self, name: str) -> SrvSpec:
        key = normalize(name)
        registry: Registry | None = self
        while registry is not None:
            if key in registry.srvs:
                return registry.srvs[key]
            registry = registry.parent
        raise UnknownTypeError(f"unknown service type '{name}'")

    def owner(self, name: str) -> Registry:
        """The registry (self or an ancestor) that defines message type ``name``."""
        registry: Registry | None = self
        while registry is not None:
            if name in registry.msgs or registry._lazy_msg(name) is not None:
                return registry
            registry = registry.parent
        raise UnknownTypeError(f"unknown message type '{name}'")

    # --- md5 and full text -----------------------------------------------------------------------
    def md5sum(self, name: str) -> str:
        key = normalize(name)
        if key not in self.msgs and self._lazy_msg(key) is None:
            if self.parent is not None and self.parent.find_msg(key) is not None:
                return self.parent.md5sum(key)
            try:
                srv = self.srv_spec(key)
            except UnknownTypeError as exc:
                raise UnknownTypeError(f"unknown message or service type '{name}'") from exc
            return md5_of_texts(md5_text(srv.request, self.md5sum), md5_text(srv.response, self.md5sum))
        cached = self._md5.get(key)
        if cached is None:
            cached = md5_of_texts(md5_text(self.msg_spec(key), self.md5sum))
            self._md5[key] = cached
        return cached

    def full_text(self, name: str) -> str:
        key = normalize(name)
        if key in self.full_texts:
            return self.full_texts[key]
        spec = self.find_msg(key)
        if spec is None:
            # a service: its full text is the .srv file (what rosservice/rossrv show)
            try:
                return self.srv_spec(key).text
            except UnknownTypeError as exc:
                raise UnknownTypeError(f"unknown message or service type '{name}'") from exc
        return genmsg_full_text(spec, self.msg_spec)

    # --- classes -----------------------------------------------------------------------------
    def message_class(self, name: str) -> type[Message]:
        key = normalize(name)
        owner = self.owner(key) if self.find_msg(key) is not None else None
        if owner is None:
            raise UnknownTypeError(f"unknown message type '{name}'")
        if owner is not self:
            return owner.message_class(key)
        cls = self._classes.get(key)
        if cls is not None:
            return cls
        with _LOCK:
            cls = self._classes.get(key)
            if cls is None:
                cls = self._build(key)
                self._classes[key] = cls
        return cls

    def _build(self, key: str) -> type[Message]:
        spec = self.msg_spec(key)
        srv = self.service_halves.get(key)
        pkg = spec.package
        module = f"{self.module_prefix}.{pkg}.{'srv' if srv else 'msg'}"
        return generate_class(
            spec,
            md5sum=self.md5sum(key),
            full_text=self.full_text(key),
            class_of=self.message_class,
            module=module,
        )

    def service_class(self, name: str) -> type[ServiceDefinition]:
        key = normalize(name)
        cls = self._srv_classes.get(key)
        if cls is None:
            srv = self.srv_spec(key)
            with _LOCK:
                cls = type(
                    key.split("/")[1],
                    (ServiceDefinition,),
                    {
                        "__module__": f"{self.module_prefix}.{srv.full_name.split('/')[0]}.srv",
                        "__doc__": f"ROS 1 service {key} (generated by hrc_bridge.msg).",
                        "_type": key,
                        "_md5sum": self.md5sum(key),
                        "_request_class": self.message_class(srv.request.full_name),
                        "_response_class": self.message_class(srv.response.full_name),
                    },
                )
                self._srv_classes[key] = cls
        return cls

    # --- listing -----------------------------------------------------------------------------
    def message_names(self) -> Iterator[str]:
        yield from self.msgs

    def packages(self) -> frozenset[str]:
        """Packages with at least one message or service (cached until a type is added)."""
        packages = self._packages
        if packages is None:
            names = [*self.message_names(), *self.srvs]
            packages = self._packages = frozenset(n.split("/")[0] for n in names)
        return packages


class GlobalRegistry(Registry):
    """The process-wide registry: bundled files, then the rosbags Noetic store on demand."""

    def __init__(self) -> None:
        super().__init__()
        self.bundled: set[str] = set()
        for pkg_dir in sorted(p for p in DEFINITIONS.iterdir() if p.is_dir()):
            for path in sorted((pkg_dir / "msg").glob("*.msg")):
                spec = parse_msg(path.read_text(), f"{pkg_dir.name}/{path.stem}")
                self.add_msg(spec)
                self.bundled.add(spec.full_name)
            for path in sorted((pkg_dir / "srv").glob("*.srv")):
                srv = parse_srv(path.read_text(), f"{pkg_dir.name}/{path.stem}")
                self.add_srv(srv)
                self.bundled.add(srv.full_name)
        self._noetic_names: frozenset[str] | None = None

    @property
    def _noetic(self) -> frozenset[str]:
        """Names of the Noetic store's types, listed on first need: loading rosbags' store costs
        ~0.3 s, and a node that only uses bundled types (``rosgraph_msgs/Log``...) never needs it."""
        names = self._noetic_names
        if names is None:
            with _LOCK:
                names = self._noetic_names
                if names is None:
                    names = self._noetic_names = frozenset(
                        normalize(name) for name in _noetic_store().fielddefs
                        if name.split("/")[0] not in _NOT_ROS1)
        return names

    def _lazy_msg(self, name: str) -> MsgSpec | None:
        if name in self.msgs:
            return self.msgs[name]
        if name not in self._noetic:
            return None
        with _LOCK:
            if name not in self.msgs:
                pkg, short = name.split("/")
                text, _ = _noetic_store().generate_msgdef(f"{pkg}/msg/{short}")
                own = split_full_text(text, name)[name]
                own = own.rstrip("\n")
                self.msgs[name] = parse_msg(own + "\n" if own else "", name)
        return self.msgs[name]

    def message_names(self) -> Iterator[str]:
        yield from sorted(set(self.msgs) | self._noetic)

    def service_names(self) -> list[str]:
        return sorted(self.srvs)


@lru_cache(maxsize=1)
def _noetic_store() -> Typestore:
    return get_typestore(Stores.ROS1_NOETIC)


_GLOBAL: GlobalRegistry | None = None


def registry() -> GlobalRegistry:
    """The process-wide registry (built on first use)."""
    global _GLOBAL
    if _GLOBAL is None:
        with _LOCK:
            if _GLOBAL is None:
                _GLOBAL = GlobalRegistry()
    return _GLOBAL


_TYPESTORE: Typestore | None = None


def typestore() -> Typestore:
    """The one rosbags ``Typestore``: ROS1_NOETIC + every bundled msg and service half (cached).

    Service halves are registered as messages ``pkg/msg/NameRequest``/``NameResponse`` (the type a
    bag connection of service traffic names). Later :func:`register_definition` calls add their
    types here too when they do not conflict.
    """
    global _TYPESTORE
    if _TYPESTORE is None:
        with _LOCK:
            if _TYPESTORE is None:
                store = get_typestore(Stores.ROS1_NOETIC)
                reg = registry()
                add: dict = {}
                for name in sorted(reg.msgs):
                    if name in reg.bundled or name in reg.service_halves:
                        pkg, short = name.split("/")
                        if f"{pkg}/msg/{short}" not in store.fielddefs:
                            add.update(get_types_from_msg(reg.msgs[name].text, f"{pkg}/msg/{short}"))
                store.register(add)
                _TYPESTORE = store
                # types registered from definitions before the store existed
                _add_to_typestore([reg.msgs[n] for n in sorted(reg.msgs) if n not in reg.bundled
                                   and n not in reg.service_halves])
    return _TYPESTORE


def _add_to_typestore(specs: list[MsgSpec]) -> None:
    if _TYPESTORE is None:
        return
    for spec in specs:
        pkg, short = spec.full_name.split("/")
        key = f"{pkg}/msg/{short}"
        if key in _TYPESTORE.fielddefs:
            continue
        try:
            _TYPESTORE.register(get_types_from_msg(spec.text, key))
        except (TypesysError, ValueError, KeyError):
            continue


def register_definition(type_name: str, full_text: str) -> type[Message]:
    """The class of ``type_name`` as defined by a ``message_definition`` (genmsg full text).

    When every type in the text is already known with the same md5, the known class is returned. Types
    not known yet are added to the global registry (so ``get_message_class`` and ``hrc_bridge.msgs``
    find them afterwards). When the text redefines a known type differently (an old bag), a separate
    class is built for that definition alone, so the bag decodes as recorded and the global classes
    stay intact. Its ``_full_text`` is ``full_text`` verbatim.
    """
    key = normalize(type_name)
    if key.count("/") != 1 or not all(key.split("/")):
        raise InvalidDefinitionError(f"definition of {type_name!r}: not a message type name (pkg/Type)")
    try:
        texts = split_full_text(full_text, key)
        specs = [parse_msg(text, name) for name, text in texts.items()]
    except InvalidDefinitionError as exc:
        raise InvalidDefinitionError(f"definition of {type_name}: {exc}") from exc
    if key not in texts:
        raise InvalidDefinitionError(f"definition of {type_name} does not contain that type")
    reg = registry()
    overlay = Registry(parent=reg, module_prefix="hrc_bridge.msg.dynamic")
    for spec in specs:
        overlay.add_msg(spec)
    for spec in specs:
        missing = [d for d in spec.dependencies() if overlay.find_msg(d) is None]
        if missing:
            raise InvalidDefinitionError(
                f"definition of {type_name}: {spec.full_name} needs {missing[0]}, which it does not contain"
            )
    conflicts = [s for s in specs if reg.find_msg(s.full_name) is not None
                 and reg.md5sum(s.full_name) != overlay.md5sum(s.full_name)]
    if conflicts:
        overlay.full_texts[key] = full_text
        return overlay.message_class(key)
    with _LOCK:
        new = [s for s in specs if reg.find_msg(s.full_name) is None]
        for spec in new:
            reg.add_msg(spec)
        if reg.find_msg(key) in new:
            reg.full_texts[key] = full_text
    _add_to_typestore(new)
    return reg.message_class(key)
