"""The child side of ``hrc-bridge exec``: the import hook, the packages' types, then the program.

:func:`bootstrap` is what the interpreter started by ``hrc-bridge exec`` runs first: it installs the
hook (:func:`install_hook`) and runs the script, module or code as ``__main__``.
:func:`install_hook` is also what the ``sitecustomize`` of a non-Python command runs in every
Python that command starts. Packages' types are registered by :func:`register_packages`.
"""

from __future__ import annotations

import os
import runpy
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path

from hrc_bridge.actionlib import ActionException, load_action_file
from hrc_bridge.launch.execute import PACKAGE_PATH_ENV, PROG, ExecError
from hrc_bridge.msg import compat
from hrc_bridge.msg.spec import parse_msg, parse_srv
from hrc_bridge.msg.types import Registry, register_definition, registry
from hrc_bridge.rospack import RosPack, package_path, python_paths


def message_packages(extra: Sequence[str | os.PathLike[str]] = (),
                     env: Mapping[str, str] | None = None) -> dict[str, Path]:
    """The packages whose types :func:`register_packages` registers, name -> folder.

    First each ``extra`` folder and each ``$HRC_BRIDGE_PACKAGE_PATH`` entry that holds ``msg/``,
    ``srv/`` or ``action/`` itself, or whose subfolders do (named by their folder, package.xml or
    not); then every package rospack finds on the package path. The first of a name wins.
    """
    env = os.environ if env is None else env
    found: dict[str, Path] = {}
    entries = [Path(p) for p in extra] + [
        Path(p) for p in env.get(PACKAGE_PATH_ENV, "").split(os.pathsep) if p
    ]
    for root in entries:
        candidates = [root] if _has_types(root) else sorted(root.iterdir()) if root.is_dir() else []
        for folder in candidates:
            if _has_types(folder):
                found.setdefault(folder.name, folder)
    for name, folder in RosPack(package_path(env)).on_path().items():
        if _has_types(folder):
            found.setdefault(name, folder)
    return found


def _has_types(folder: Path) -> bool:
    return any((folder / kind).is_dir() for kind in ("msg", "srv", "action"))


def register_packages(extra: Sequence[str | os.PathLike[str]] = (),
                      env: Mapping[str, str] | None = None) -> list[str]:
    """Register the ``msg/``, ``srv/`` and ``action/`` files of :func:`message_packages`.

    Returns the names registered; a type already known (bundled, Noetic, or registered before) is
    left as it is.

    Raises:
        ExecError: a definition file is unreadable or malformed (code 2).
    """
    reg = registry()
    registered: list[str] = []
    for pkg, folder in message_packages(extra, env).items():
        try:
            texts = {f"{pkg}/{p.stem}": p.read_text() for p in sorted((folder / "msg").glob("*.msg"))}
            overlay = Registry(parent=reg)
            for name, text in texts.items():
                overlay.add_msg(parse_msg(text, name))
            for name in texts:
                if reg.find_msg(name) is None:
                    register_definition(name, overlay.full_text(name))
                    registered.append(name)
            for path in sorted((folder / "srv").glob("*.srv")):
                name = f"{pkg}/{path.stem}"
                if name not in reg.srvs:
                    reg.add_srv(parse_srv(path.read_text(), name))
                    registered.append(name)
            for path in sorted((folder / "action").glob("*.action")):
                if reg.find_msg(f"{pkg}/{path.stem}Action") is None:
                    load_action_file(path, pkg)
                    registered.append(f"{pkg}/{path.stem}")
        except (OSError, ValueError, ActionException) as exc:
            raise ExecError(f"package {pkg} ({folder}): {exc}", 2) from exc
    return registered


def install_hook(package_path: Sequence[str] | str | None = None) -> list[str]:
    """Install the compat import hook, register the packages' types and put their Python modules on
    ``sys.path`` (in this process); ``package_path`` adds folders to search first."""
    if isinstance(package_path, str):
        package_path = [p for p in package_path.split(os.pathsep) if p]
    registered = register_packages(package_path or ())
    for folder in python_paths(RosPack().on_path()):
        if str(folder) not in sys.path:
            sys.path.append(str(folder))
    compat.install()
    return registered


def bootstrap(argv: Sequence[str]) -> None:
    """Child side: ``argv`` is ``script ARGS`` or ``-m module ARGS`` or ``-c code ARGS``."""
    try:
        install_hook()
    except ExecError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        raise SystemExit(2) from exc
    argv = list(argv)
    if argv[0] == "-m":
        sys.argv = [argv[1], *argv[2:]]
        runpy.run_module(argv[1], run_name="__main__", alter_sys=True)
    elif argv[0] == "-c":
        sys.argv = ["-c", *argv[2:]]
        exec(compile(argv[1], "<string>", "exec"), {"__name__": "__main__", "__builtins__": __builtins__})
    else:
        script = argv[0]
        sys.argv = argv
        sys.path[0] = os.path.dirname(os.path.abspath(script))
        runpy.run_path(script, run_name="__main__")


