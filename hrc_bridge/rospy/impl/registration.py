"""``rospy.impl.registration``: rospy's registration kinds and listener interface.

Endpoints register with the graph by existing (liveliness tokens, see
:mod:`hrc_bridge.transport.graph`); ``RegistrationListener`` objects added to the listeners are
told of this process's new and removed endpoints when the rospy layer creates them.
"""

from __future__ import annotations

__all__ = ["Registration", "RegistrationListener", "RegistrationListeners", "get_registration_listeners"]


class Registration:
    """Endpoint kinds (rospy's constants)."""

    PUB = "pub"
    SUB = "sub"
    SRV = "srv"


class RegistrationListener:
    """Told ``reg_added(resolved_name, data_type_or_uri, reg_type)`` and ``reg_removed(...)``."""

    def reg_added(self, resolved_name: str, data_type_or_uri: str, reg_type: str) -> None:
        """An endpoint was added."""

    def reg_removed(self, resolved_name: str, data_type_or_uri: str, reg_type: str) -> None:
        """An endpoint was removed."""


class RegistrationListeners:
    """The listeners of this process."""

    def __init__(self) -> None:
        self.listeners: list[RegistrationListener] = []

    def add_listener(self, l: RegistrationListener) -> None:  # noqa: E741 (rospy's parameter name)
        self.listeners.append(l)

    def notify_removed(self, resolved_name: str, data_type_or_uri: str, reg_type: str) -> None:
        for listener in list(self.listeners):
            listener.reg_removed(resolved_name, data_type_or_uri, reg_type)

    def notify_added(self, resolved_name: str, data_type: str, reg_type: str) -> None:
        for listener in list(self.listeners):
            listener.reg_added(resolved_name, data_type, reg_type)

    def clear(self) -> None:
        del self.listeners[:]


_listeners = RegistrationListeners()


def get_registration_listeners() -> RegistrationListeners:
    return _listeners
