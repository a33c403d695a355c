"""The hand cameras' renderer in a process of its own, so that rendering runs beside the physics.

pybullet's TinyRenderer holds the GIL for the whole of a 640x400 frame, so in the robot process the
published camera frames cost the simulation thread about as much as everything else together, while
the machine's other core waits (figures: ``docs/decisions.md``, "Rendering the hand cameras in a
process of their own"). ``RenderWorker`` starts ``python -m
hrc_bridge.baxter.render_worker``, which builds the same visual-only scene (``world.Renderer``) and
renders what it is asked (``Renderer.image``: the simulation's camera model, supersampled over the
markers). Each request carries the camera, its pose and every object's pose, so a frame is
exactly the one the robot process would render itself (tests/baxter compares them
pixel for pixel); only the time it takes moves to the other core. Replies are BGR, the encoding of
the camera topics.

Protocol, on the worker's stdin and stdout: pickled ``(tag, camera, T_world_camera, poses)``
requests, answered in order by pickled ``(tag, bgr)``. The worker exits at end of input, i.e. when
the robot process closes it or dies.
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import threading
from typing import Any

import numpy as np

from hrc_bridge.baxter.world import Renderer
from hrc_bridge.errors import HrcBridgeError
from hrc_bridge.vision.camera import PinholeCamera

__all__ = ["RenderWorker", "RenderWorkerError"]


class RenderWorkerError(HrcBridgeError, RuntimeError):
    """The render worker died or did not answer in time."""


class RenderWorker:
    """A child process rendering hand-camera frames of the scene with objects ``names``.

    ``submit`` queues a frame and returns at once; ``result`` (non-blocking) or ``wait`` collects
    it by its tag. Frames are rendered one after the other, in the order submitted.
    """

    def __init__(self, names: list[str], start_timeout: float = 60.0) -> None:
        self._proc = subprocess.Popen(
            [sys.executable, "-m", "hrc_bridge.baxter.render_worker", *names],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=None,
        )
        self._done: dict[Any, np.ndarray] = {}
        self._cond = threading.Condition()
        self._error = ""
        self._start_timeout = start_timeout
        self._ready = False
        self._reader = threading.Thread(target=self._read, daemon=True, name="render-worker")
        self._reader.start()

    def _read(self) -> None:
        out = self._proc.stdout
        assert out is not None
        try:
            if out.readline() != b"ready\n":
                raise EOFError("no start-up line")
            with self._cond:
                self._ready = True
                self._cond.notify_all()
            while True:
                tag, bgr = pickle.load(out)
                with self._cond:
                    self._done[tag] = bgr
                    self._cond.notify_all()
        except (EOFError, OSError, pickle.UnpicklingError, ValueError) as exc:
            with self._cond:
                self._error = self._error or f"render worker stopped ({type(exc).__name__}: {exc})"
                self._cond.notify_all()

    @property
    def error(self) -> str:
        """Why the worker stopped ("" while it works)."""
        return self._error

    def submit(self, tag: Any, camera: PinholeCamera, T_world_camera: np.ndarray, poses: dict) -> None:
        """Queue a frame of ``camera`` at ``T_world_camera`` with the objects at ``poses``."""
        if self._error:
            raise RenderWorkerError(self._error)
        with self._cond:
            if not self._cond.wait_for(lambda: self._ready or self._error, self._start_timeout):
                self._error = f"render worker not ready within {self._start_timeout:g} s"
            if self._error:
                raise RenderWorkerError(self._error)
        stdin = self._proc.stdin
        assert stdin is not None
        try:
            pickle.dump((tag, camera, np.asarray(T_world_camera), poses), stdin, protocol=5)
            stdin.flush()
        except (OSError, ValueError) as exc:
            self._error = f"render worker gone ({exc})"
            raise RenderWorkerError(self._error) from exc

    def result(self, tag: Any) -> np.ndarray | None:
        """The BGR frame of ``tag`` if it is ready (once), else None; raises if the worker died."""
        with self._cond:
            frame = self._done.pop(tag, None)
            if frame is None and self._error:
                raise RenderWorkerError(self._error)
            return frame

    def wait(self, tag: Any, timeout: float) -> np.ndarray:
        """Block until the frame of ``tag`` is ready (at most ``timeout`` wall seconds)."""
        with self._cond:
            if not self._cond.wait_for(lambda: tag in self._done or self._error, timeout):
                self._error = f"render worker gave no frame within {timeout:g} s"
            frame = self._done.pop(tag, None)
            if frame is None:
                raise RenderWorkerError(self._error)
            return frame

    def close(self, timeout: float = 2.0) -> None:
        """End the worker (end of its input; killed if it does not exit within ``timeout``)."""
        self._error = self._error or "closed"
        try:
            if self._proc.stdin is not None:
                self._proc.stdin.close()
        except OSError:
            pass
        try:
            self._proc.wait(timeout)
        except subprocess.TimeoutExpired:
            self._proc.kill()
            self._proc.wait(timeout)


def _serve(names: list[str]) -> int:
    # the protocol owns the real stdout; pybullet's own prints (its build time, warnings) go to stderr
    out = os.fdopen(os.dup(1), "wb")
    os.dup2(2, 1)
    renderer = Renderer(names)
    out.write(b"ready\n")
    out.flush()
    stdin = sys.stdin.buffer
    while True:
        try:
            tag, camera, T, poses = pickle.load(stdin)
        except (EOFError, OSError):
            return 0
        renderer.set_poses(poses)
        bgr = np.ascontiguousarray(renderer.image(camera, T)[:, :, ::-1])
        try:
            pickle.dump((tag, bgr), out, protocol=5)
            out.flush()
        except (BrokenPipeError, OSError):
            return 0


if __name__ == "__main__":
    try:
        code = _serve(sys.argv[1:])
    except KeyboardInterrupt:
        code = 0
    # nothing to tear down (the renderer's pybullet client goes with the process): exit at once, so
    # that close() sees the exit within its timeout even on a loaded machine
    sys.stderr.flush()
    os._exit(code)
