"""``rospy.impl.init``: rospy's default ports and master URI (kept for code that reads them)."""

from __future__ import annotations

__all__ = ["DEFAULT_MASTER_PORT", "DEFAULT_MASTER_URI", "DEFAULT_NODE_PORT"]

DEFAULT_NODE_PORT = 0
DEFAULT_MASTER_PORT = 11311
DEFAULT_MASTER_URI = f"http://localhost:{DEFAULT_MASTER_PORT}/"
