"""The original controller's timer log (``timer-<user>.json``): one record per step, kept safe."""

from __future__ import annotations

import json
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

__all__ = ["Timer"]


class Timer:
    """``timer.py``: a list of ``{timestamp, elapsed, value}`` records, saved as JSON.

    ``clock`` returns the time in integer nanoseconds (``rospy.Time.now()``). Unlike the original,
    :meth:`save` is atomic and is called after every step and on abort, so a log is never lost.
    """

    def __init__(self, path: str | os.PathLike[str] | None, clock: Callable[[], int]):
        self.path = Path(path) if path else None
        self.clock = clock
        self.records: list[dict[str, Any]] = []
        self.t0 = 0

    def start(self) -> None:
        self.t0 = self.clock()
        self.log("started")

    def log(self, value: Any) -> None:
        now = self.clock()
        self.records.append({"timestamp": str(now), "elapsed": (now - self.t0) / 1e9, "value": value})

    def save(self) -> None:
        if self.path is None:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".tmp")
        tmp.write_text(json.dumps(self.records))
        os.replace(tmp, self.path)

