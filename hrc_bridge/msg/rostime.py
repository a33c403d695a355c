"""ROS 1 ``time`` and ``duration`` values with genpy's semantics (``genpy.rostime``).

Same fields (``secs``, ``nsecs``), canonicalisation (``nsecs`` folded into ``[0, 1e9)``, so negative
nanoseconds borrow from ``secs`` exactly like genpy), arithmetic, comparisons and reprs, so rospy
code that does ``msg.header.stamp.to_sec()`` or ``rospy.Time(1, 5) + rospy.Duration(0.5)`` behaves
the same. ``hrc_bridge.rospy.Time`` subclasses :class:`Time` (adding ``now()``); arithmetic keeps the
subclass, as genpy does.
"""

from __future__ import annotations

import numbers

_NS = 1_000_000_000


def _canon(secs: int, nsecs: int) -> tuple[int, int]:
    over = nsecs // _NS
    return secs + over, nsecs - over * _NS


class TVal:
    """Base of :class:`Time` and :class:`Duration`: seconds plus nanoseconds."""

    __slots__ = ("nsecs", "secs")
    _slot_types = ["int32", "int32"]

    def __init__(self, secs: float = 0, nsecs: int = 0) -> None:
        if not isinstance(secs, numbers.Integral):
            if nsecs != 0:
                raise ValueError("if secs is a float, nsecs cannot be set")
            float_secs = secs
            secs = int(float_secs)
            nsecs = int((float_secs - secs) * _NS)
        else:
            secs = int(secs)
            nsecs = int(nsecs)
        self.secs, self.nsecs = _canon(secs, nsecs)

    @classmethod
    def from_sec(cls, float_secs: float):
        """Build from float seconds (``time.time()`` style)."""
        secs = int(float_secs)
        return cls(secs, int((float_secs - secs) * _NS))

    @classmethod
    def from_nsec(cls, nsec: int):
        """Build from integer nanoseconds (the rosbags / bag-file representation)."""
        return cls(0, int(nsec))

    def is_zero(self) -> bool:
        return self.secs == 0 and self.nsecs == 0

    def set(self, secs: int, nsecs: int) -> None:
        self.secs = secs
        self.nsecs = nsecs

    def canon(self) -> None:
        """Fold ``nsecs`` into ``[0, 1e9)`` (used after deserialisation, as genpy does)."""
        self.secs, self.nsecs = _canon(self.secs, self.nsecs)

    def to_sec(self) -> float:
        return float(self.secs) + float(self.nsecs) / 1e9

    def to_nsec(self) -> int:
        return self.secs * _NS + self.nsecs

    def __hash__(self) -> int:
        return hash((self.secs, self.nsecs))

    def __str__(self) -> str:
        return str(self.to_nsec())

    def __repr__(self) -> str:
        return f"genpy.TVal[{self.to_nsec()}]"

    def __bool__(self) -> bool:
        return self.secs != 0 or self.nsecs != 0

    def _cmp_key(self, other: object) -> tuple[int, int]:
        if not isinstance(other, self._kind()):
            raise TypeError(f"cannot compare {type(self).__name__} to {type(other).__name__}")
        return self.to_nsec(), other.to_nsec()

    def _kind(self) -> type[TVal]:
        return TVal

    def __lt__(self, other: object) -> bool:
        try:
            a, b = self._cmp_key(other)
        except TypeError:
            return NotImplemented
        return a < b

    def __le__(self, other: object) -> bool:
        try:
            a, b = self._cmp_key(other)
        except TypeError:
            return NotImplemented
        return a <= b

    def __gt__(self, other: object) -> bool:
        try:
            a, b = self._cmp_key(other)
        except TypeError:
            return NotImplemented
        return a > b

    def __ge__(self, other: object) -> bool:
        try:
            a, b = self._cmp_key(other)
        except TypeError:
            return NotImplemented
        return a >= b

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, self._kind()):
            return False
        return self.secs == other.secs and self.nsecs == other.nsecs

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    def __getstate__(self) -> list[int]:
        return [self.secs, self.nsecs]

    def __setstate__(self, state: list[int]) -> None:
        self.secs, self.nsecs = state


class Time(TVal):
    """ROS ``time``: non-negative seconds and nanoseconds since the epoch."""

    __slots__ = ("secs", "nsecs")  # noqa: RUF023 - genpy order (positional fill order)

    def __init__(self, secs: float = 0, nsecs: int = 0) -> None:
        super().__init__(secs, nsecs)
        if self.secs < 0:
            raise TypeError("time values must be positive")

    def _kind(self) -> type[TVal]:
        return Time

    def to_time(self) -> float:
        return self.to_sec()

    def __hash__(self) -> int:
        return super().__hash__()

    def __repr__(self) -> str:
        return f"genpy.Time[{self.to_nsec()}]"

    def __add__(self, other: object):
        if not isinstance(other, Duration):
            return NotImplemented
        return self.__class__(self.secs + other.secs, self.nsecs + other.nsecs)

    __radd__ = __add__

    def __sub__(self, other: object):
        if isinstance(other, Time):
            return Duration(self.secs - other.secs, self.nsecs - other.nsecs)
        if isinstance(other, Duration):
            return self.__class__(self.secs - other.secs, self.nsecs - other.nsecs)
        return NotImplemented


class Duration(TVal):
    """ROS ``duration``: signed seconds and nanoseconds (canonical form has ``0 <= nsecs < 1e9``)."""

    __slots__ = ("secs", "nsecs")  # noqa: RUF023 - genpy order (positional fill order)

    def _kind(self) -> type[TVal]:
        return Duration

    def __hash__(self) -> int:
        return super().__hash__()

    def __repr__(self) -> str:
        return f"genpy.Duration[{self.to_nsec()}]"

    def __neg__(self):
        return self.__class__(-self.secs, -self.nsecs)

    def __abs__(self):
        return self if self.secs >= 0 else self.__neg__()

    def __add__(self, other: object):
        if isinstance(other, Duration):
            return self.__class__(self.secs + other.secs, self.nsecs + other.nsecs)
        return NotImplemented

    __radd__ = __add__

    def __sub__(self, other: object):
        if not isinstance(other, Duration):
            return NotImplemented
        return self.__class__(self.secs - other.secs, self.nsecs - other.nsecs)

    def __mul__(self, val: object):
        if isinstance(val, numbers.Integral):
            return self.__class__(self.secs * int(val), self.nsecs * int(val))
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() * float(val))
        return NotImplemented

    __rmul__ = __mul__

    def __floordiv__(self, val: object):
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() // float(val))
        if isinstance(val, Duration):
            return int(self.to_sec() // val.to_sec())
        return NotImplemented

    def __truediv__(self, val: object):
        if isinstance(val, numbers.Real):
            return self.__class__.from_sec(self.to_sec() / float(val))
        if isinstance(val, Duration):
            return self.to_sec() / val.to_sec()
        return NotImplemented

    def __mod__(self, val: object):
        if isinstance(val, Duration):
            return self.__class__.from_sec(self.to_sec() % val.to_sec())
        return NotImplemented

    def __divmod__(self, val: object):
        if isinstance(val, Duration):
            quotient, remainder = divmod(self.to_sec(), val.to_sec())
            return int(quotient), self.__class__.from_sec(remainder)
        return NotImplemented
