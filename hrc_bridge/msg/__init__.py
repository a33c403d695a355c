"""ROS 1 message types for hrc_bridge: bundled definitions, one rosbags type store, genpy-style classes.

Public API (see the module docstrings for details)::

    from hrc_bridge.msg import (get_message_class, get_service_class, typestore, md5sum, full_text,
                                register_definition, serialize, deserialize, AnyMsg, Message,
                                Time, Duration, UnknownTypeError, DeserializationError,
                                SerializationError, fill_message_args, to_dict, strify_message)

Product code imports classes as ``from hrc_bridge.msgs.std_msgs.msg import String`` (virtual modules,
:mod:`hrc_bridge.msgs`) or with :func:`get_message_class`.
"""

from __future__ import annotations

from hrc_bridge.msg.convert import fill_message_args, to_dict
from hrc_bridge.msg.errors import (
    DeserializationError,
    InvalidDefinitionError,
    MessageError,
    SerializationError,
    UnknownTypeError,
)
from hrc_bridge.msg.message import AnyMsg, Message, any_msg_class, deserialize_into, strify_message
from hrc_bridge.msg.rostime import Duration, Time, TVal
from hrc_bridge.msg.types import (
    ServiceDefinition,
    normalize,
    register_definition,
    registry,
    typestore,
)

__all__ = [
    "AnyMsg",
    "DeserializationError",
    "Duration",
    "InvalidDefinitionError",
    "Message",
    "MessageError",
    "SerializationError",
    "ServiceDefinition",
    "TVal",
    "Time",
    "UnknownTypeError",
    "any_msg_class",
    "deserialize",
    "fill_message_args",
    "full_text",
    "get_message_class",
    "get_service_class",
    "is_service",
    "md5sum",
    "message_types",
    "normalize",
    "register_definition",
    "serialize",
    "service_types",
    "strify_message",
    "to_dict",
    "typestore",
]


def get_message_class(type_name: str) -> type[Message]:
    """The genpy-compatible class of ``pkg/Type`` (or ``pkg/msg/Type``); cached.

    Service halves (``pkg/DoActionRequest``) are messages too. Raises :class:`UnknownTypeError`.
    """
    return registry().message_class(type_name)


def get_service_class(type_name: str) -> type[ServiceDefinition]:
    """The service class of ``pkg/Srv``: ``_type``, ``_md5sum``, ``_request_class``, ``_response_class``."""
    return registry().service_class(type_name)


def md5sum(type_name: str) -> str:
    """ROS 1 md5 of a message or service type (genmsg's rule)."""
    return registry().md5sum(type_name)


def full_text(type_name: str) -> str:
    """genmsg full text of a message (the ``message_definition`` ROS 1 writes); a service's .srv text."""
    return registry().full_text(type_name)


def is_service(type_name: str) -> bool:
    """True if ``type_name`` names a service (not a message or a service half)."""
    return normalize(type_name) in registry().srvs


def message_types(package: str | None = None) -> list[str]:
    """Every known message type (``pkg/Type``), optionally of one package; sorted."""
    names = registry().message_names()
    return sorted(n for n in names if package is None or n.split("/")[0] == package)


def service_types(package: str | None = None) -> list[str]:
    """Every known service type (``pkg/Srv``), optionally of one package; sorted."""
    return [n for n in registry().service_names() if package is None or n.split("/")[0] == package]


def serialize(msg: Message) -> bytes:
    """The ROS 1 serialization of ``msg`` (no length prefix): the zenoh payload and the bag record."""
    return msg._serialize()


def deserialize(cls: type[Message], data: bytes | bytearray | memoryview) -> Message:
    """A new ``cls`` message read from ``data``; :class:`DeserializationError` names the type on bad input."""
    if cls._deserialize_into is not _UNREAD:  # generated reader: run it, checks only on failure
        msg = _new(cls)
        try:
            if msg._deserialize_into(data) == len(data):
                return msg
        except Exception:  # named by deserialize_into below
            pass
    if issubclass(cls, AnyMsg):
        return cls().deserialize(data)
    msg = cls.__new__(cls)
    deserialize_into(msg, data)
    return msg


_new = object.__new__
_UNREAD = Message._deserialize_into  # AnyMsg and the base class keep it: no generated reader
