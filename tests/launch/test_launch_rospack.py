"""rospack: packages on the package path, the crawl cache, executables (no processes)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from hrc_bridge.resources import launch_dir
from hrc_bridge.rospack import ON_PATH, OWN, PackageNotFoundError, RosPack, find_node, own_root, python_paths


def _pkg(root: Path, folder: str, name: str | None = None) -> Path:
    path = root / folder
    path.mkdir(parents=True)
    body = f"<package format='2'><name>{name}</name></package>" if name else "<package format='2'/>"
    (path / "package.xml").write_text(body)
    return path


def test_crawl_as_rospack(tmp_path):
    a = _pkg(tmp_path, "src/a_dir", "alpha")
    _pkg(tmp_path, "src/a_dir/nested", "hidden_in_a")  # not descended into a package
    _pkg(tmp_path, "src/ignored/c", "gamma")
    (tmp_path / "src/ignored/CATKIN_IGNORE").write_text("")
    b = _pkg(tmp_path, "src/beta")
    _pkg(tmp_path, "other/alpha_again", "alpha")
    rospack = RosPack([tmp_path / "src", tmp_path / "other"], env={"ROS_CACHE_TIMEOUT": "0"})
    assert rospack.on_path() == {"alpha": a, "beta": b}  # first of a name wins
    assert rospack.find("alpha").source == ON_PATH
    own = rospack.find("hrc_bridge")
    assert own.source == OWN and own.path == own_root() == launch_dir().parent
    with pytest.raises(PackageNotFoundError, match="package 'gamma' not found"):
        rospack.find("gamma")


def test_crawl_cache_recrawls_on_a_miss_and_drops_vanished_packages(tmp_path):
    root = tmp_path / "src"
    a = _pkg(root, "a", "a")
    assert RosPack([root]).find("a").path == a
    b = _pkg(root, "b", "b")
    assert RosPack([root]).find("b").path == b  # not in the cache: crawled again
    shutil.rmtree(a)
    assert RosPack([root]).on_path() == {"b": b}  # a cached package vanished: crawled again


def test_find_node_and_python_paths(tmp_path):
    pkg = _pkg(tmp_path, "p", "p")
    (pkg / "scripts").mkdir()
    run = pkg / "scripts" / "run.py"
    run.write_text("print(1)\n")
    assert find_node(pkg, "run.py") == []  # not executable
    run.chmod(0o755)
    (pkg / ".git").mkdir()
    hidden = pkg / ".git" / "run.py"
    hidden.write_text("")
    hidden.chmod(0o755)
    assert find_node(pkg, "run.py") == [run]
    (pkg / "p").mkdir()
    (pkg / "p" / "__init__.py").write_text("")
    (pkg / "src" / "mod").mkdir(parents=True)
    (pkg / "src" / "mod" / "__init__.py").write_text("")
    assert python_paths({"p": pkg}) == [pkg / "src", pkg]
