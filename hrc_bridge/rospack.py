"""Find ROS packages as ``rospack`` does: folders holding a ``package.xml`` on the package path.

The package path is ``$HRC_BRIDGE_PACKAGE_PATH`` followed by ``$ROS_PACKAGE_PATH`` (each a
``os.pathsep``-separated list of folders). Every folder is searched recursively; a folder with a
``package.xml`` is a package (named by its ``<name>`` element, else by the folder) and is not
descended into, and a folder holding a ``CATKIN_IGNORE`` file is skipped, as rospack does. The first
package of a name found wins.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

from hrc_bridge.errors import HrcBridgeError

_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")


class PackageNotFoundError(HrcBridgeError):
    """A package that is on no folder of the package path."""


def package_path(env: dict[str, str] | None = None) -> list[Path]:
    """The folders searched for packages: ``HRC_BRIDGE_PACKAGE_PATH``, then ``ROS_PACKAGE_PATH``."""
    env = os.environ if env is None else env
    roots: list[Path] = []
    for var in ("HRC_BRIDGE_PACKAGE_PATH", "ROS_PACKAGE_PATH"):
        for entry in env.get(var, "").split(os.pathsep):
            if entry and Path(entry) not in roots:
                roots.append(Path(entry))
    return roots


def _package_name(folder: Path) -> str:
    try:
        match = _NAME.search((folder / "package.xml").read_text(encoding="utf-8", errors="replace"))
    except OSError:
        match = None
    return match.group(1) if match else folder.name


def find_packages(roots: list[Path] | None = None) -> dict[str, Path]:
    """Every package on ``roots`` (default: :func:`package_path`), name -> folder, first found wins."""
    found: dict[str, Path] = {}
    for root in package_path() if roots is None else roots:
        for folder, dirs, files in os.walk(root, followlinks=True):
            if "CATKIN_IGNORE" in files:
                dirs[:] = []
                continue
            if "package.xml" in files:
                found.setdefault(_package_name(Path(folder)), Path(folder))
                dirs[:] = []
                continue
            dirs[:] = sorted(d for d in dirs if not d.startswith("."))
    return found


def get_pkg_dir(name: str, roots: list[Path] | None = None) -> Path:
    """The folder of package ``name``.

    Raises:
        PackageNotFoundError: no folder of the package path holds it.
    """
    try:
        return find_packages(roots)[name]
    except KeyError:
        where = os.pathsep.join(map(str, package_path() if roots is None else roots)) or "(empty)"
        raise PackageNotFoundError(f"package {name!r} not found on the package path {where}") from None
