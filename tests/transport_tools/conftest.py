"""Transport-tools tests: ``hrc-bridge exec``, actionlib and the rostopic/rosservice/rosparam/rosnode
tools, all as real processes on one isolated graph per test (``ros_graph``)."""

from __future__ import annotations

import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from hrc_bridge.testing.graph import RosGraph, ros_graph, ros_graph_nocore  # noqa: F401

DATA = Path(__file__).parent / "data"


@dataclass
class Result:
    argv: list[str]
    rc: int
    out: str
    err: str

    def __str__(self) -> str:
        return f"{' '.join(self.argv)} -> rc={self.rc}\n--- stdout\n{self.out}\n--- stderr\n{self.err}"


def hrc(*args: str) -> list[str]:
    """argv of ``hrc-bridge ARGS`` with this interpreter (no console-script shim)."""
    return [sys.executable, "-m", "hrc_bridge", *args]


class Cli:
    """Runs ``hrc-bridge`` commands on a graph, several at once (each start costs ~1 s of CPU)."""

    data = DATA

    def __init__(self, graph: RosGraph) -> None:
        self.graph = graph

    @staticmethod
    def argv(*args: str) -> list[str]:
        return hrc(*args)

    def run_many(self, *commands: list[str], timeout: float = 40.0) -> list[Result]:
        procs = [(argv, subprocess.Popen(hrc(*argv), env=self.graph.env, cwd=self.graph.tmp_path,
                                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                         stdin=subprocess.DEVNULL))
                 for argv in commands]
        results = []
        deadline = time.monotonic() + timeout
        for argv, p in procs:
            try:
                out, err = p.communicate(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                p.kill()
                out, err = p.communicate()
                raise AssertionError(f"hrc-bridge {' '.join(argv)} hung\n{out}\n{err}") from None
            results.append(Result(list(argv), p.returncode, out, err))
        return results

    def run(self, *argv: str, timeout: float = 40.0) -> Result:
        return self.run_many(list(argv), timeout=timeout)[0]

    def inproc(self, argv: list[str]) -> Result:
        """Run one tool in the test process: it joins the test's graph (and leaves its session open)."""
        import contextlib
        import io

        from hrc_bridge.tools import rosnode, rosparam, rosservice, rostopic

        main = {"topic": rostopic.main, "service": rosservice.main, "param": rosparam.main,
                "node": rosnode.main}[argv[0]]
        out, err = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(argv[1:])
            except SystemExit as exc:  # argparse usage errors
                rc = exc.code
        return Result(list(argv), rc, out.getvalue(), err.getvalue())

    def exec_script(self, script: str, *args: str, name: str | None = None, package_path: bool = False):
        """Spawn ``hrc-bridge exec -- python DATA/script ARGS`` on the graph (killed at teardown)."""
        extra = ["--package-path", str(DATA)] if package_path else []
        return self.graph.spawn(hrc("exec", *extra, "--", "python", str(DATA / script), *args),
                                name=name or Path(script).stem)


@pytest.fixture
def cli(ros_graph: RosGraph) -> Cli:  # noqa: F811 (the fixture imported above)
    return Cli(ros_graph)


@pytest.fixture
def cli_nocore(ros_graph_nocore: RosGraph) -> Cli:  # noqa: F811 (the fixture imported above)
    return Cli(ros_graph_nocore)
