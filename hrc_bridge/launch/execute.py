"""``hrc-bridge exec -- CMD ...``: run an unmodified rospy program on hrc_bridge.

The program runs in a Python interpreter whose imports are redirected by
:func:`hrc_bridge.msg.compat.install`: ``rospy`` is :mod:`hrc_bridge.rospy`, ``actionlib`` is
:mod:`hrc_bridge.actionlib` (``actionlib.msg`` the message package), ``<pkg>.msg`` and
``<pkg>.srv`` are the generated classes. ROS packages of your own (``<pkg>/msg/*.msg``,
``<pkg>/srv/*.srv``, ``<pkg>/action/*.action``) are registered first, from ``--package-path DIR``
and the whole package path (``$HRC_BRIDGE_PACKAGE_PATH`` and ``$ROS_PACKAGE_PATH``, found as
rospack finds packages), so ``from my_pkg.msg import FooAction`` works too; types hrc_bridge
already knows keep their bundled definitions. The packages' Python modules import as in a catkin
workspace (``<pkg>/src`` or ``<pkg>/<pkg>`` on ``sys.path``, see :func:`hrc_bridge.rospack.python_paths`).
This module is the parent side (it stays light: it only chooses the command and replaces itself);
:mod:`hrc_bridge.launch.bootstrap` is what the child runs first.

Accepted forms (everything after ``--``):

- ``python script.py ARGS``, ``python3 -u script.py``, ``python -m pkg.module``, ``python -c CODE``:
  run with *this* interpreter (the one hrc_bridge is installed in), whatever ``python`` names;
- ``script.py ARGS`` or any file whose ``#!`` line names python: the same;
- any other executable (a shell script that starts Python programs): run it with a
  ``sitecustomize`` on ``PYTHONPATH`` that installs the hook in every Python it starts.

The process is replaced (``exec``), so signals, the pid and the exit status are the program's own;
remapping arguments (``__name:=``, ``topic:=new``, ``_param:=``) pass through unchanged.
A missing program is a one-line error with exit code 127 (like a shell), a bad option exit code 2.
"""

from __future__ import annotations

import argparse
import hashlib
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path

from hrc_bridge.errors import HrcBridgeError

PROG = "hrc-bridge exec"
#: extra package folders (``--package-path``); the child registers them before the package path
PACKAGE_PATH_ENV = "HRC_BRIDGE_PACKAGE_PATH"

#: what the child interpreter runs first: the hook, the package path, then the program as ``__main__``
BOOTSTRAP = """\
import sys
from hrc_bridge.launch.bootstrap import bootstrap
bootstrap(sys.argv[1:])
"""

SITECUSTOMIZE = """\
# written by hrc-bridge exec: rospy-world imports resolve to hrc_bridge in every Python started here
try:
    from hrc_bridge.launch.bootstrap import install_hook
    install_hook()
except Exception as exc:  # a broken hook must not break unrelated Python programs
    import sys
    print(f"hrc-bridge exec: import hook not installed: {exc}", file=sys.stderr)
"""

_PYTHON_NAME = re.compile(r"^python(\d+(\.\d+)?)?$")
#: interpreter options that take no argument and may precede the script (passed on to our python)
_FLAG_OPTIONS = frozenset("bBdEhiIOqsSuvx")


class ExecError(HrcBridgeError):
    """A command that cannot be run: one line, with the exit code to use."""

    def __init__(self, message: str, code: int = 127) -> None:
        super().__init__(message)
        self.code = code


def _is_python_script(path: str) -> bool:
    if path.endswith(".py"):
        return True
    try:
        with open(path, "rb") as f:
            first = f.readline(200)
    except OSError:
        return False
    return first.startswith(b"#!") and b"python" in first


def _python_argv(args: list[str]) -> list[str]:
    """``[opts..., script|-m mod|-c code, args...]`` of a python command -> our interpreter's argv."""
    opts: list[str] = []
    i = 0
    while i < len(args):
        a = args[i]
        if a in ("-m", "-c"):
            if i + 1 >= len(args):
                raise ExecError(f"argument expected for the {a} option", 2)
            return [sys.executable, *opts, "-c", BOOTSTRAP, a, *args[i + 1 :]]
        if a in ("-W", "-X"):
            opts += args[i : i + 2]
            i += 2
            continue
        if a.startswith("-") and len(a) > 1 and set(a[1:]) <= _FLAG_OPTIONS:
            opts.append(a)
            i += 1
            continue
        if a.startswith("-"):
            raise ExecError(f"unsupported python option {a}", 2)
        if not os.path.isfile(a):
            raise ExecError(f"can't open file '{a}': No such file or directory")
        return [sys.executable, *opts, "-c", BOOTSTRAP, *args[i:]]
    raise ExecError("no script given to python (use 'python script.py', '-m module' or '-c code')", 2)


def command_argv(command: Sequence[str]) -> tuple[list[str], bool]:
    """The argv to exec for ``command`` and whether it needs the ``sitecustomize`` environment."""
    command = list(command)
    if not command:
        raise ExecError("no command given (usage: hrc-bridge exec [--package-path DIR] -- CMD [ARGS...])", 2)
    head = command[0]
    if _PYTHON_NAME.match(os.path.basename(head)):
        return _python_argv(command[1:]), False
    if os.path.sep in head or os.path.isfile(head):
        if not os.path.isfile(head):
            raise ExecError(f"{head}: No such file or directory")
        if _is_python_script(head):
            return [sys.executable, "-c", BOOTSTRAP, *command], False
        if not os.access(head, os.X_OK):
            raise ExecError(f"{head}: Permission denied (not executable and not a Python script)", 126)
        return command, True
    found = shutil.which(head)
    if found is None:
        raise ExecError(f"{head}: command not found")
    if _is_python_script(found):
        return [sys.executable, "-c", BOOTSTRAP, found, *command[1:]], False
    return [found, *command[1:]], True


def _site_dir() -> str:
    """A directory holding our ``sitecustomize.py``: one per user and content, reused by every exec."""
    digest = hashlib.sha1(SITECUSTOMIZE.encode()).hexdigest()[:12]
    path = Path(tempfile.gettempdir()) / f"hrc-bridge-exec-{os.getuid()}-{digest}"
    target = path / "sitecustomize.py"
    if not target.is_file() or target.read_text() != SITECUSTOMIZE:
        path.mkdir(mode=0o700, exist_ok=True)
        tmp = path / f".sitecustomize.{os.getpid()}"
        tmp.write_text(SITECUSTOMIZE)
        os.replace(tmp, target)  # atomic: a concurrent exec sees the old file or the new one
    return str(path)


def main(argv: list[str]) -> int:
    """``hrc-bridge exec [--package-path DIR]... -- CMD [ARGS...]``; does not return on success."""
    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Run an unmodified rospy program (rospy, actionlib, <pkg>.msg/.srv) on hrc_bridge.",
        epilog="examples: hrc-bridge exec -- python talker.py __name:=talker2; hrc-bridge exec -- ./node.py",
    )
    parser.add_argument(
        "--package-path",
        action="append",
        default=[],
        metavar="DIR",
        help="ROS package (or folder of packages) whose msg/, srv/ and action/ files to register, "
        f"before those of every package on ${PACKAGE_PATH_ENV} and $ROS_PACKAGE_PATH (repeatable)",
    )
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the program and its arguments, after --")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    env = dict(os.environ)
    path = [os.path.abspath(p) for p in args.package_path]
    for p in path:
        if not os.path.isdir(p):
            print(f"{PROG}: package path {p} is not a directory", file=sys.stderr)
            return 2
    if path:
        env[PACKAGE_PATH_ENV] = os.pathsep.join([*path, *filter(None, [env.get(PACKAGE_PATH_ENV)])])
    try:
        exec_argv, needs_site = command_argv(command)
    except ExecError as exc:
        print(f"{PROG}: {exc}", file=sys.stderr)
        return exc.code
    if needs_site:
        env["PYTHONPATH"] = os.pathsep.join(filter(None, [_site_dir(), env.get("PYTHONPATH")]))
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execve(exec_argv[0], exec_argv, env)
    except OSError as exc:
        print(f"{PROG}: {exec_argv[0]}: {exc.strerror}", file=sys.stderr)
        return 126
    return 0  # not reached: execve replaced the process
