"""``roslib.message``: message and service classes by type name (``None`` when unknown)."""

from __future__ import annotations

from hrc_bridge import msg as _msg
from hrc_bridge.msg import Message, strify_message

__all__ = ["Message", "get_message_class", "get_service_class", "strify_message"]


def get_message_class(message_type: str, reload_on_error: bool = False) -> type | None:
    """The class of ``pkg/Type`` (``None`` when the type is unknown, as roslib answers)."""
    try:
        return _msg.get_message_class(message_type)
    except _msg.UnknownTypeError:
        return None


def get_service_class(service_type: str, reload_on_error: bool = False) -> type | None:
    """The service class of ``pkg/Srv`` (``None`` when unknown)."""
    try:
        return _msg.get_service_class(service_type)
    except _msg.UnknownTypeError:
        return None
