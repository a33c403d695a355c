"""``rospy.impl.validators``: parameter validators of rospy's API functions."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hrc_bridge.errors import HrcBridgeError

__all__ = ["ParameterInvalid", "non_empty"]


class ParameterInvalid(HrcBridgeError):
    """A parameter failed validation (rospy's class: not a ``ROSException``)."""

    def __init__(self, message: str) -> None:
        super().__init__(message)


def non_empty(param_name: str) -> Callable[[Any, str], Any]:
    """A validator that rejects empty values of ``param_name``."""

    def validator(param: Any, context: str) -> Any:
        if not param:
            raise ParameterInvalid(f"ERROR: parameter [{param_name}] must be specified and non-empty")
        return param

    return validator
