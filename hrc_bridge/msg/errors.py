"""Exceptions of the message layer, named after genpy's where genpy has one."""

from __future__ import annotations

from hrc_bridge.errors import HrcBridgeError


class MessageError(HrcBridgeError):
    """Base class of every error raised by :mod:`hrc_bridge.msg`."""


class UnknownTypeError(MessageError, ValueError):
    """A message or service type that no bundled definition, Noetic type or registration provides."""


class InvalidDefinitionError(MessageError, ValueError):
    """A ``.msg``/``.srv`` text that genmsg would reject (bad field line, bad constant, ...)."""


class SerializationError(MessageError, TypeError, ValueError):
    """A field value that cannot be written as its ROS type (message names the field and type).

    It is both a ``TypeError`` and a ``ValueError`` so that callers catching either (as rospy code
    catching genpy's wrapped errors does) see it.
    """


class DeserializationError(MessageError, ValueError):
    """Bytes that are not a valid serialization of the type (truncated, trailing garbage, ...)."""
