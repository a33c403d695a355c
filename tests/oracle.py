"""Debian's real ROS 1 as a test oracle (``import oracle`` in any room's tests).

hrc_bridge never depends on ROS; tests compare against it when ``/usr/bin/python3 -c "import rospy"``
works, and skip with a reason otherwise (``@oracle.requires_ros1``).

- ``ROS1``: Debian ROS 1 importable with ``/usr/bin/python3``.
- ``genpy_path()``: a directory of genpy classes generated with Debian's own generators
  (``/usr/lib/genpy/genmsg_py.py`` / ``gensrv_py.py``, what catkin runs) for the bundled packages that
  Debian does not ship (human_robot_collaboration_msgs, baxter_core_msgs, aruco_msgs, svox_tts,
  ros_speech2text). Cached across sessions under the temp dir, keyed by the definitions' hash.
- ``share_path()``: ``package.xml`` shims with the bundled ``msg``/``srv`` folders, for
  ``ROS_PACKAGE_PATH`` (``rosmsg show`` needs a package.xml to find a package).
- ``run_py(code, env=None, timeout=60)``: run code under ``/usr/bin/python3`` with that PYTHONPATH
  and a loopback-only ROS environment.
- ``ros_env(tmp_path, port)``, ``roscore(tmp_path)``: a private master on 127.0.0.1.
"""

from __future__ import annotations

import contextlib
import hashlib
import os
import shutil
import signal
import socket
import subprocess
import tempfile
import time
from collections.abc import Iterator
from functools import lru_cache
from pathlib import Path

import pytest

SYSTEM_PYTHON = "/usr/bin/python3"
GENMSG_PY = "/usr/lib/genpy/genmsg_py.py"
GENSRV_PY = "/usr/lib/genpy/gensrv_py.py"
DEFINITIONS = Path(__file__).resolve().parents[1] / "hrc_bridge" / "msg" / "definitions"


def _probe() -> bool:
    if not os.path.exists(SYSTEM_PYTHON):
        return False
    try:
        result = subprocess.run([SYSTEM_PYTHON, "-c", "import rospy, genpy, genmsg"], capture_output=True,
                                timeout=30, env=_clean_env())
    except (OSError, subprocess.TimeoutExpired):
        return False
    return result.returncode == 0 and os.path.exists(GENMSG_PY)


def _clean_env() -> dict[str, str]:
    """The environment minus this interpreter's Python settings (pyenv must not leak into Debian's)."""
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "ROS_", "VIRTUAL_ENV"))}
    env["PATH"] = "/usr/bin:/bin:" + env.get("PATH", "")
    return env


ROS1: bool = _probe()
requires_ros1 = pytest.mark.skipif(not ROS1, reason="Debian ROS 1 not importable with /usr/bin/python3")


def _system_has(package: str) -> bool:
    result = subprocess.run([SYSTEM_PYTHON, "-c", f"import {package}.msg"], capture_output=True, timeout=30,
                            env=_clean_env())
    return result.returncode == 0


def _definitions_hash() -> str:
    digest = hashlib.sha1()
    for path in sorted(DEFINITIONS.rglob("*")):
        if path.is_file() and path.suffix in (".msg", ".srv", ".xml"):
            digest.update(str(path.relative_to(DEFINITIONS)).encode())
            digest.update(path.read_bytes())
    digest.update(Path(__file__).read_bytes())
    return digest.hexdigest()[:16]


def _cache_root() -> Path:
    return Path(tempfile.gettempdir()) / f"hrc_bridge_oracle_{os.getuid()}_{_definitions_hash()}"


_DRIVER = r"""
import runpy, sys
def run(script, argv):
    sys.argv = [script] + argv
    try:
        runpy.run_path(script, run_name='__main__')
    except SystemExit as exc:
        if exc.code:
            raise SystemExit('%s %s failed: %s' % (script, ' '.join(argv), exc.code))
for script, argv in JOBS:
    run(script, argv)
"""


def _generate(out: Path) -> None:
    """Run Debian's genmsg_py.py / gensrv_py.py (in one /usr/bin/python3) into ``out``."""
    packages = sorted(p.name for p in DEFINITIONS.iterdir() if p.is_dir())
    includes = []
    for pkg in packages:
        if (DEFINITIONS / pkg / "msg").is_dir():
            includes.append(f"-I{pkg}:{DEFINITIONS / pkg / 'msg'}")
    jobs: list[tuple[str, list[str]]] = []
    for pkg in packages:
        if _system_has(pkg):
            continue
        (out / pkg).mkdir(parents=True)
        (out / pkg / "__init__.py").write_text("")
        for kind, script in (("msg", GENMSG_PY), ("srv", GENSRV_PY)):
            files = sorted(str(f) for f in (DEFINITIONS / pkg / kind).glob(f"*.{kind}"))
            if not files:
                continue
            target = str(out / pkg / kind)
            jobs.append((script, ["-p", pkg, "-o", target, *includes, *files]))
            jobs.append((script, ["--initpy", "-p", pkg, "-o", target]))
    code = f"JOBS = {jobs!r}\n{_DRIVER}"
    result = subprocess.run([SYSTEM_PYTHON, "-c", code], capture_output=True, text=True, timeout=300,
                            env=_clean_env())
    if result.returncode != 0:
        raise RuntimeError(f"genpy generation failed: {result.stderr.strip()[-2000:]}")


def _shims(share: Path) -> None:
    for pkg_dir in sorted(p for p in DEFINITIONS.iterdir() if p.is_dir()):
        target = share / pkg_dir.name
        target.mkdir(parents=True)
        (target / "package.xml").write_text(
            f'<?xml version="1.0"?>\n<package format="2">\n  <name>{pkg_dir.name}</name>\n'
            f"  <version>0.0.0</version>\n"
            f"  <description>{pkg_dir.name} (hrc_bridge test shim)</description>\n"
            '  <maintainer email="none@example.com">none</maintainer>\n  <license>BSD</license>\n'
            "</package>\n"
        )
        for kind in ("msg", "srv"):
            if (pkg_dir / kind).is_dir():
                (target / kind).symlink_to(pkg_dir / kind)


@lru_cache(maxsize=1)
def _build_cache() -> Path:
    root = _cache_root()
    if (root / "done").exists():
        return root
    staging = Path(tempfile.mkdtemp(prefix=root.name + ".", dir=root.parent))
    try:
        _generate(staging / "python")
        _shims(staging / "share")
        (staging / "done").write_text("ok\n")
        try:
            staging.rename(root)  # atomic: parallel test workers race here, the first one wins
        except OSError:
            if not (root / "done").exists():
                raise
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    return root


def genpy_path() -> str:
    """Directory of Debian-genpy classes for the bundled packages Debian lacks (cached)."""
    if not ROS1:
        pytest.skip("Debian ROS 1 not importable with /usr/bin/python3")
    return str(_build_cache() / "python")


def share_path() -> str:
    """Directory of package.xml shims (with the bundled msg/srv folders), for ROS_PACKAGE_PATH."""
    if not ROS1:
        pytest.skip("Debian ROS 1 not importable with /usr/bin/python3")
    return str(_build_cache() / "share")


def base_env(extra: dict[str, str] | None = None) -> dict[str, str]:
    """Environment for Debian ROS tools: genpy path, shims, loopback-only ROS settings."""
    env = _clean_env()
    env["PYTHONPATH"] = genpy_path()
    env["ROS_PACKAGE_PATH"] = share_path()
    env["ROS_HOSTNAME"] = "127.0.0.1"
    env["ROS_IP"] = "127.0.0.1"
    env.setdefault("ROS_HOME", tempfile.gettempdir())
    if extra:
        env.update(extra)
    return env


def run_py(code: str, env: dict[str, str] | None = None, timeout: float = 60,
           input: bytes | None = None) -> subprocess.CompletedProcess:
    """Run ``code`` under /usr/bin/python3 with the genpy path; output is bytes."""
    return subprocess.run([SYSTEM_PYTHON, "-c", code], capture_output=True, timeout=timeout,
                          env=base_env(env), input=input)


def free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def ros_env(tmp_path: Path, port: int) -> dict[str, str]:
    """A loopback ROS environment for a master on ``port`` with ROS_HOME in ``tmp_path``."""
    home = Path(tmp_path) / "ros_home"
    home.mkdir(parents=True, exist_ok=True)
    return base_env({"ROS_MASTER_URI": f"http://127.0.0.1:{port}", "ROS_HOME": str(home),
                     "ROS_LOG_DIR": str(home / "log")})


@contextlib.contextmanager
def roscore(tmp_path: Path, timeout: float = 20) -> Iterator[dict[str, str]]:
    """A private ``rosmaster --core`` on a free port; yields its env and kills it on exit."""
    if not ROS1:
        pytest.skip("Debian ROS 1 not importable with /usr/bin/python3")
    port = free_port()
    env = ros_env(tmp_path, port)
    log = open(Path(tmp_path) / f"rosmaster_{port}.log", "wb")  # closed in finally
    proc = subprocess.Popen(["/usr/bin/rosmaster", "--core", "-p", str(port)], env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        deadline = time.monotonic() + timeout
        while True:
            with socket.socket() as sock:
                if sock.connect_ex(("127.0.0.1", port)) == 0:
                    break
            if proc.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"rosmaster did not start on port {port} (see {log.name})")
            time.sleep(0.05)
        yield env
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(proc.pid, signal.SIGTERM)
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(timeout=5)
        log.close()
