"""Progress bars for long bag operations: tqdm on stderr when it is a terminal, silent otherwise."""

from __future__ import annotations

import sys
from typing import Any

from tqdm import tqdm


class _Silent:
    """The no-op bar used when stderr is not a terminal (pipes, logs, tests)."""

    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def progress(total: int | None, desc: str, unit: str = "msg") -> Any:
    """A bar with ``update(n)`` and ``close()``; shown only when stderr is a TTY and total is big."""
    if not sys.stderr.isatty() or (total is not None and total < 1000):
        return _Silent()
    return tqdm(
        total=total, desc=desc, unit=unit, unit_scale=True, leave=False, file=sys.stderr, mininterval=0.2
    )
