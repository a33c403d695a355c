"""``hrc-bridge launch`` (roslaunch) and ``hrc-bridge rosrun`` (rosrun): the command lines.

``launch`` loads a launch file (:mod:`hrc_bridge.launch.xmlloader`) and runs it
(:class:`hrc_bridge.launch.nodeprocess.Launcher`); ``rosrun PKG EXECUTABLE [ARGS]`` runs one
executable of a package as rosrun does (Python scripts under ``hrc-bridge exec``), or the
hrc_bridge counterpart of a node type of the original system that has no executable here.
Errors are one line on stderr and a non-zero exit.
"""

from __future__ import annotations

import argparse
import os
import shlex
import signal
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from hrc_bridge.launch.config import LaunchError, node_command, subcommand_available
from hrc_bridge.launch.nodeprocess import Launcher
from hrc_bridge.launch.xmlloader import find_launch_file, load_launch, parse_cli_args
from hrc_bridge.rospack import PackageNotFoundError, RosPack

__all__ = ["main", "rosrun_main"]


def _dump_params(params: Mapping[str, Any]) -> str:
    return yaml.safe_dump(dict(sorted(params.items())), default_flow_style=False, sort_keys=False)


def main(argv: list[str] | None = None) -> int:
    """``hrc-bridge launch [options] FILE|PKG FILE [arg:=value ...]``."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge launch",
        description="Start the processes of a roslaunch XML file (a subset of roslaunch). Its parameters "
        "go to the parameter server running on the graph, or to one this launcher serves when none "
        "runs. Ctrl-C stops every process.",
        epilog="packages ($(find pkg), 'launch PKG FILE', node pkg=) are found on HRC_BRIDGE_PACKAGE_PATH "
        "and ROS_PACKAGE_PATH, then among hrc_bridge's stand-ins (rosbridge_server, svox_tts, "
        "ros_speech2text); see docs/launch.md",
    )
    parser.add_argument(
        "words",
        nargs="+",
        metavar="FILE [arg:=value ...]",
        help="a launch file path, a file of hrc_bridge's launch_scripts/, or 'PKG FILE', then args",
    )
    graph = parser.add_mutually_exclusive_group()
    graph.add_argument(
        "--isolated", action="store_true", help="run on a graph of its own (a free loopback port)"
    )
    graph.add_argument(
        "--port", type=int, help="Zenoh rendezvous port on 127.0.0.1 (sets HRC_BRIDGE_ZENOH_PORT)"
    )
    graph.add_argument("--zenoh-config", metavar="FILE", help="Zenoh JSON5 config for every process")
    parser.add_argument(
        "--no-core",
        action="store_true",
        help="never serve parameters from this launcher: load them into the running server, fail if none",
    )
    parser.add_argument("--screen", action="store_true", help="show every node's output (roslaunch --screen)")
    parser.add_argument("--nodes", action="store_true", help="print the names of the nodes and exit")
    parser.add_argument(
        "--args", metavar="NODE", dest="node_args", help="print the command line of NODE and exit"
    )
    parser.add_argument("--dump-params", action="store_true", help="print the parameters as YAML and exit")
    parser.add_argument("--log-dir", metavar="DIR", help="also write each node's output to DIR/<node>.log")
    parser.add_argument(
        "--sigint-timeout",
        type=float,
        default=15.0,
        metavar="S",
        help="seconds to wait after SIGINT before SIGTERM (default 15)",
    )
    opts = parser.parse_intermixed_args(argv)
    try:
        path, rest = find_launch_file(opts.words)
        config = load_launch(path, parse_cli_args(rest))
    except LaunchError as exc:
        print(f"hrc-bridge launch: {exc}", file=sys.stderr)
        return 1
    if opts.nodes:
        print("\n".join(n.name for n in config.nodes))
        return 0
    if opts.node_args:
        try:
            print(shlex.join(config.node(opts.node_args).argv))
        except KeyError:
            print(f"hrc-bridge launch: no node {opts.node_args!r} in {path}", file=sys.stderr)
            return 1
        return 0
    if opts.dump_params:
        sys.stdout.write(_dump_params(config.params))
        return 0
    env = dict(os.environ)
    if opts.port is not None:
        env["HRC_BRIDGE_ZENOH_PORT"] = str(opts.port)
    if opts.zenoh_config:
        if not Path(opts.zenoh_config).is_file():
            print(f"hrc-bridge launch: zenoh config {opts.zenoh_config} does not exist", file=sys.stderr)
            return 1
        env["HRC_BRIDGE_ZENOH_CONFIG"] = str(Path(opts.zenoh_config).resolve())
    launcher = Launcher(
        config,
        env=env,
        isolated=opts.isolated,
        param_server="running" if opts.no_core else "auto",
        screen=opts.screen,
        log_dir=opts.log_dir,
        sigint_timeout=opts.sigint_timeout,
    )

    def on_signal(signum: int, _frame: object) -> None:
        launcher.exit_reason = f"{signal.Signals(signum).name} received"
        launcher.exit_code = 130 if signum == signal.SIGINT else 143
        launcher.stop()

    previous = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        launcher.start()
        launcher.spin()
    except LaunchError as exc:
        print(f"hrc-bridge launch: {exc}", file=sys.stderr)
        launcher.exit_code = 1
    except Exception as exc:  # the core failed to start, a port is taken, ...
        print(f"hrc-bridge launch: {type(exc).__name__}: {exc}".splitlines()[0], file=sys.stderr)
        launcher.exit_code = 1
    finally:
        launcher.say(f"[launch] shutting down: {launcher.exit_reason or 'error'}")
        launcher.shutdown()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    return launcher.exit_code


def rosrun_main(argv: list[str] | None = None) -> int:
    """``hrc-bridge rosrun PKG EXECUTABLE [ARGS...]``; does not return when the program starts."""
    parser = argparse.ArgumentParser(
        prog="hrc-bridge rosrun",
        description="Run an executable of a ROS package, as rosrun does: an executable file of that "
        "name below the package's folder (Python scripts run under 'hrc-bridge exec'), else the "
        "hrc_bridge counterpart of an original node type (e.g. human_robot_collaboration "
        "modular_action_provider).",
        epilog="packages are found on HRC_BRIDGE_PACKAGE_PATH and ROS_PACKAGE_PATH (see docs/launch.md)",
    )
    parser.add_argument("package", metavar="PKG")
    parser.add_argument("executable", metavar="EXECUTABLE")
    parser.add_argument("args", nargs=argparse.REMAINDER, metavar="ARGS", help="passed to the program")
    opts = parser.parse_args(argv)
    rospack = RosPack()
    try:
        package = rospack.find(opts.package)
    except PackageNotFoundError as exc:
        package = None
        missing = str(exc)
    try:
        command = node_command(
            opts.package,
            opts.executable,
            package,
            sys.executable,
            subcommand_available,
            executables_first=True,
        )
    except LaunchError as exc:
        print(f"hrc-bridge rosrun: {missing if package is None else exc}", file=sys.stderr)
        return 1
    if command.skipped:
        print(f"hrc-bridge rosrun: {opts.package}/{opts.executable}: {command.note}", file=sys.stderr)
        return 1
    argv_ = [*command.argv, *opts.args]
    sys.stdout.flush()
    sys.stderr.flush()
    try:
        os.execv(argv_[0], argv_)
    except OSError as exc:
        print(f"hrc-bridge rosrun: {argv_[0]}: {exc.strerror}", file=sys.stderr)
        return 126
    return 0  # not reached: execv replaced the process
