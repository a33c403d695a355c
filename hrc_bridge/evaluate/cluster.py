"""Evaluation episodes and sessions on an existing Dask cluster (``--scheduler ADDRESS``).

``evaluate multitask|preference`` spread a cell's episodes over local worker processes
(:func:`hrc_bridge.planner.evaluation.run_job`); :func:`run_job` here sends them to the workers of
a ``dask.distributed`` scheduler instead. The warmed-up planner is built once here and scattered;
each episode runs from a copy of it, reseeded per episode, exactly as a local worker does, so the
cell's figures are identical to a local run for the same seeds. ``dask.distributed`` is an optional
dependency, imported only when a scheduler is given.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict
from typing import Any

from hrc_bridge.planner import evaluation as ev
from hrc_bridge.planner.pomcp import POMCP
from hrc_bridge.planner.search import Search

__all__ = ["connect", "run_job"]


def connect(address: str) -> Any:
    """A ``dask.distributed.Client`` for the scheduler at ``address`` (one-line errors)."""
    try:
        from dask.distributed import Client
    except ImportError as exc:
        raise ValueError("--scheduler needs dask.distributed (pip install distributed)") from exc
    try:
        return Client(address, timeout=30)
    except (OSError, TimeoutError) as exc:
        raise ValueError(f"cannot reach the Dask scheduler at {address}: {exc}") from exc


def _episode(episode: int, job: ev.Job, planner: Search | None, episode_seed: int) -> dict[str, Any]:
    return asdict(ev.run_episode(job, episode, planner, episode_seed))


def run_job(client: Any, job: ev.Job, episodes: int, episode_seed: int = ev.EPISODE_SEED,
            progress: Callable[[int], None] | None = None) -> dict[str, Any]:
    """All episodes of one cell on the cluster; the same summary as ``evaluation.run_job``."""
    from dask.distributed import as_completed

    planner = None
    warm_cpu = 0.0
    if job.policy == "pomcp":
        assert job.config is not None
        planner = POMCP(job.model, job.config)
        t0 = time.process_time()
        planner.search(job.config.warmup)
        warm_cpu = time.process_time() - t0
    shared_job, shared_planner = client.scatter([job, planner], broadcast=True)
    futures = client.map(_episode, range(episodes), job=shared_job, planner=shared_planner,
                         episode_seed=episode_seed, pure=False)
    results = []
    for future in as_completed(futures):
        results.append(future.result())
        if progress:
            progress(1)
    results.sort(key=lambda r: r["episode"])
    return ev.summarize(job, results, warm_cpu)
