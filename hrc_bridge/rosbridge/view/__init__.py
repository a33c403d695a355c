"""The live view of a session: a web page served by the rosbridge server (``static/``).

The page talks the rosbridge protocol over the same port it was loaded from (plain JavaScript, no
bundled client library). :func:`static_file` maps a request path to a file of ``static/``.
"""

from __future__ import annotations

import mimetypes
from pathlib import Path

STATIC = Path(__file__).parent / "static"


def static_file(path: str) -> tuple[bytes, str] | None:
    """``(body, content type)`` of the file a request ``path`` names (``/`` is the page), or None."""
    name = path.split("?", 1)[0].lstrip("/") or "index.html"
    target = (STATIC / name).resolve()
    if STATIC.resolve() not in target.parents or not target.is_file():
        return None
    content_type = mimetypes.guess_type(target.name)[0] or "application/octet-stream"
    if content_type.startswith("text/") or content_type.endswith("javascript"):
        content_type += "; charset=utf-8"
    return target.read_bytes(), content_type
