"""``evaluate ... --scheduler``: episodes and sessions on a Dask cluster (a LocalCluster on loopback)
give the figures of a local run for the same seeds."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest
from oracle import free_port

distributed = pytest.importorskip("dask.distributed")

TIMING = ("cpu", "time", "wall", "per_s", "ms")


def _no_timing(value):
    """The figures of a result without its measured CPU and wall times."""
    if isinstance(value, dict):
        return {k: _no_timing(v) for k, v in value.items() if not any(t in k for t in TIMING)}
    if isinstance(value, list):
        return [_no_timing(v) for v in value]
    return value


@pytest.fixture(scope="module")
def cluster():
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, host="127.0.0.1", dashboard_address=None, processes=True
    ) as c:
        yield c


def _evaluate(tmp_path, name, *extra):
    out = tmp_path / name
    cmd = [sys.executable, "-m", "hrc_bridge", "evaluate", "preference", "--episodes", "3",
           "--iterations", "30", "--p-values", "0.7", "--policies", "pomcp,always-hold",
           "--jobs", "1", "--no-plot", "--out", str(out), *extra]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    return json.loads((out / "preference.json").read_text())


def test_preference_episodes_on_a_cluster_equal_a_local_run(tmp_path, cluster):
    local = _evaluate(tmp_path, "local")
    remote = _evaluate(tmp_path, "dask", "--scheduler", cluster.scheduler_address)
    assert _no_timing(local["cells"]) == _no_timing(remote["cells"])
    assert len(local["cells"]) == 2 and all(c["episodes"] == 3 for c in local["cells"])


def test_a_scheduler_nobody_runs_is_one_line(tmp_path):
    proc = subprocess.run(
        [sys.executable, "-m", "hrc_bridge", "evaluate", "preference", "--episodes", "1",
         "--scheduler", f"tcp://127.0.0.1:{free_port()}", "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=120,
    )
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the Dask scheduler" in lines[0], proc.stderr
