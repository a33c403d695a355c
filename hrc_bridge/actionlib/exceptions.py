"""actionlib's error (``actionlib.exceptions.ActionException``)."""

from __future__ import annotations

from hrc_bridge.errors import HrcBridgeError


class ActionException(HrcBridgeError):
    """Not an action type, or an action used wrongly (actionlib's name)."""
