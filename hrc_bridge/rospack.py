"""Find ROS packages as ``rospack`` does: folders holding a ``package.xml`` on the package path.

The package path is ``$HRC_BRIDGE_PACKAGE_PATH`` followed by ``$ROS_PACKAGE_PATH`` (each a
``os.pathsep``-separated list of folders). Every folder is searched recursively; a folder with a
``package.xml`` is a package (named by its ``<name>`` element, else by the folder) and is not
descended into, and a folder holding a ``CATKIN_IGNORE`` file is skipped, as rospack does. The first
package of a name found wins. As rospack does, a crawl is cached (one file per package path, in the
temporary folder) for ``$ROS_CACHE_TIMEOUT`` seconds (default 60), and a name missing from the
cache is looked for by crawling again.

:class:`RosPack` adds what hrc_bridge itself provides: ``hrc_bridge`` (the folder holding
``launch_scripts/``: the checkout in an editable install, the installed package otherwise) and the
stand-ins of the packages the original system's launch files include (``rosbridge_server``,
``svox_tts``, ...: package data under ``hrc_bridge/launch/packages/``). A real package on the
package path wins over a stand-in. :func:`find_node` finds a package's executables as ``rosrun``
and roslaunch do.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.resources import launch_dir

_NAME = re.compile(r"<name>\s*([^<\s]+)\s*</name>")
#: the stand-in packages hrc_bridge ships (package data)
STAND_INS = Path(__file__).resolve().parent / "launch" / "packages"
#: sources of a :class:`Package`
ON_PATH, OWN, STAND_IN = "package path", "hrc_bridge", "stand-in"


class PackageNotFoundError(HrcBridgeError):
    """A package that is on no folder of the package path."""


def package_path(env: Mapping[str, str] | None = None) -> list[Path]:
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
    except KeyError as exc:
        where = os.pathsep.join(map(str, package_path() if roots is None else roots)) or "(empty)"
        raise PackageNotFoundError(f"package {name!r} not found on the package path {where}") from exc


@dataclass(frozen=True)
class Package:
    """A resolved package: its ``name``, folder, and where it came from (``source``)."""

    name: str
    path: Path
    source: str  # ON_PATH, OWN or STAND_IN

    @property
    def on_path(self) -> bool:
        return self.source == ON_PATH

    def describe(self) -> str:
        """One line: which folder is used, and why."""
        if self.source == STAND_IN:
            return f"{self.name}: hrc_bridge's stand-in {self.path} (no {self.name} on the package path)"
        if self.source == OWN:
            return f"{self.name}: {self.path}"
        if (STAND_INS / self.name / "package.xml").is_file():
            return f"{self.name}: {self.path} (package path; wins over hrc_bridge's stand-in)"
        return f"{self.name}: {self.path} (package path)"


def own_root() -> Path:
    """``$(find hrc_bridge)``: the folder holding ``launch_scripts/`` (and ``bags/``)."""
    return launch_dir().parent


def _cache_file(roots: list[Path]) -> Path:
    key = hashlib.sha1(os.pathsep.join(str(r.resolve()) for r in roots).encode()).hexdigest()[:16]
    return Path(tempfile.gettempdir()) / f"hrc-bridge-rospack-{os.getuid()}" / f"{key}.json"


def _cache_timeout(env: Mapping[str, str]) -> float:
    try:
        return float(env.get("ROS_CACHE_TIMEOUT", "60"))
    except ValueError:
        return 60.0


class RosPack:
    """The packages of one package path plus hrc_bridge's own (like ``rospkg.RosPack``).

    The package path is crawled at most once per instance, and not at all while the crawl cache
    of that path is fresh (see the module docstring).

    Args:
        roots: the folders to search (default: :func:`package_path` of ``env``).
        env: the environment whose package path and ``ROS_CACHE_TIMEOUT`` are used (default:
            ``os.environ``).
    """

    def __init__(self, roots: list[Path] | None = None, env: Mapping[str, str] | None = None) -> None:
        env = os.environ if env is None else env
        self.roots = package_path(env) if roots is None else list(roots)
        self.timeout = _cache_timeout(env)
        self._found: dict[str, Path] | None = None
        self._crawled = False

    def on_path(self) -> dict[str, Path]:
        """The packages on the package path, name -> folder."""
        if self._found is None:
            self._found = self._cached()
        if self._found is None:
            self._crawl()
        return self._found  # type: ignore[return-value]

    def _crawl(self) -> None:
        self._found = find_packages(self.roots)
        self._crawled = True
        if not self.roots or self.timeout <= 0:
            return
        path = _cache_file(self.roots)
        try:
            path.parent.mkdir(mode=0o700, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{os.getpid()}")
            tmp.write_text(json.dumps({k: str(v) for k, v in self._found.items()}))
            os.replace(tmp, path)  # atomic: a concurrent reader sees the old cache or the new one
        except OSError:
            pass  # a cache that cannot be written only costs the next crawl

    def _cached(self) -> dict[str, Path] | None:
        if not self.roots or self.timeout <= 0:
            return None
        path = _cache_file(self.roots)
        try:
            if time.time() - path.stat().st_mtime > self.timeout:
                return None
            found = {k: Path(v) for k, v in json.loads(path.read_text()).items()}
        except (OSError, ValueError, AttributeError):
            return None
        if not all((folder / "package.xml").is_file() for folder in found.values()):
            return None  # a package moved or vanished: crawl again
        return found

    def find(self, name: str) -> Package:
        """Resolve ``name``: ``hrc_bridge`` itself, the package path, then hrc_bridge's stand-ins.

        Raises:
            PackageNotFoundError: none of them has it.
        """
        if name == "hrc_bridge":
            return Package(name, own_root(), OWN)
        if name not in self.on_path() and not self._crawled:
            self._crawl()  # as rospack: a name the cache lacks may be a package added since
        if name in self.on_path():
            return Package(name, self.on_path()[name], ON_PATH)
        if (STAND_INS / name / "package.xml").is_file():
            return Package(name, STAND_INS / name, STAND_IN)
        where = os.pathsep.join(map(str, self.roots)) or "empty: set ROS_PACKAGE_PATH"
        raise PackageNotFoundError(f"package {name!r} not found (package path: {where})")


def stand_ins() -> list[str]:
    """The names of the stand-in packages hrc_bridge ships."""
    return sorted(p.name for p in STAND_INS.iterdir() if (p / "package.xml").is_file())


def find_node(package_dir: Path, name: str) -> list[Path]:
    """The executable files called ``name`` below ``package_dir`` (as roslib's ``find_node``).

    Hidden folders are skipped; the list is sorted, so a caller can report an ambiguity.
    """
    found: list[Path] = []
    for folder, dirs, files in os.walk(package_dir, followlinks=True):
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        if name in files:
            path = Path(folder) / name
            if path.is_file() and os.access(path, os.X_OK):
                found.append(path)
    return sorted(found)


def python_paths(packages: Mapping[str, Path]) -> list[Path]:
    """The folders to put on ``sys.path`` so packages' Python modules import as under catkin.

    A catkin package's ``setup.py`` installs ``src/<module>`` or ``<module>`` (beside
    ``package.xml``) into the workspace's Python path; this gives ``<pkg>/src`` when it holds a
    Python package, and ``<pkg>`` when ``<pkg>/<pkg>/__init__.py`` exists.
    """
    out: list[Path] = []
    for name, folder in packages.items():
        src = folder / "src"
        if src.is_dir() and any((child / "__init__.py").is_file() for child in src.iterdir()):
            out.append(src)
        if (folder / name / "__init__.py").is_file():
            out.append(folder)
    return out
