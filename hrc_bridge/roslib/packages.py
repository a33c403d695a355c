"""``roslib.packages``: package folders on the package path.

The path is ``HRC_BRIDGE_PACKAGE_PATH`` then ``ROS_PACKAGE_PATH``; discovery is
:mod:`hrc_bridge.rospack`'s (folders with a ``package.xml``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

from hrc_bridge import rospack
from hrc_bridge.errors import HrcBridgeError

__all__ = [
    "MANIFEST_FILE",
    "PACKAGE_FILE",
    "ROS_PACKAGE_PATH",
    "InvalidROSPkgException",
    "ROSPkgException",
    "find_resource",
    "get_dir_pkg",
    "get_pkg_dir",
    "get_pkg_subdir",
    "list_pkgs_by_path",
]

MANIFEST_FILE = "manifest.xml"
PACKAGE_FILE = "package.xml"
ROS_PACKAGE_PATH = "ROS_PACKAGE_PATH"


class ROSPkgException(HrcBridgeError):
    """Base of roslib's package errors."""


class InvalidROSPkgException(ROSPkgException):
    """A package that is not on the package path (or a folder in none)."""


def get_pkg_dir(package: str, required: bool = True, ros_root: str | None = None,
                ros_package_path: str | None = None) -> str | None:
    """The folder of ``package`` (``InvalidROSPkgException`` when absent and ``required``)."""
    roots = None
    if ros_package_path is not None:
        roots = [Path(p) for p in ros_package_path.split(os.pathsep) if p]
    try:
        return str(rospack.get_pkg_dir(package, roots))
    except rospack.PackageNotFoundError as exc:
        if required:
            raise InvalidROSPkgException(str(exc)) from exc
        return None


def get_pkg_subdir(package: str, subdir: str, required: bool = True, env: dict | None = None) -> str | None:
    """``<package dir>/<subdir>``, created if ``required``."""
    pkg_dir = get_pkg_dir(package, required)
    if pkg_dir is None:
        return None
    path = os.path.join(pkg_dir, subdir)
    if required:
        os.makedirs(path, exist_ok=True)
    return path


def get_dir_pkg(d: str) -> tuple[str | None, str | None]:
    """``(package dir, package name)`` of the package folder that holds ``d``, or ``(None, None)``."""
    d = os.path.abspath(d)
    while d and d != os.path.dirname(d):
        if os.path.isfile(os.path.join(d, PACKAGE_FILE)) or os.path.isfile(os.path.join(d, MANIFEST_FILE)):
            return d, os.path.basename(d)
        d = os.path.dirname(d)
    return None, None


def list_pkgs_by_path(path: str, packages: list[str] | None = None, cache: dict | None = None,
                      env: dict | None = None) -> list[str]:
    """Names of the packages below ``path`` (appended to ``packages`` when given)."""
    found = packages if packages is not None else []
    for name in rospack.find_packages([Path(path)]):
        if name not in found:
            found.append(name)
    return found


def find_resource(pkg: str, resource_name: str, filter_fn: Any = None, rospack_: Any = None) -> list[str]:
    """Files named ``resource_name`` below ``pkg``'s folder (``InvalidROSPkgException`` if no ``pkg``)."""
    pkg_dir = get_pkg_dir(pkg)
    assert pkg_dir is not None  # required: get_pkg_dir raises instead
    matches = []
    for folder, dirs, files in os.walk(pkg_dir):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if resource_name in files:
            path = os.path.join(folder, resource_name)
            if filter_fn is None or filter_fn(path):
                matches.append(path)
    return matches
