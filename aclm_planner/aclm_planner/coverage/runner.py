"""Plan every sample, in this process or on Ray, and stream the chunks to the store.

``run_samples(samples, job, store, executor)`` cuts the samples into chunks of consecutive
indices (``chunk_size``, default 16: ~1 s of planning against a few ms of scheduling), skips
the chunks the store already holds (``--resume``), hands the others to the executor and
writes each one to the store as it comes back, feeding a tqdm bar with the samples of every
completed chunk. Executors:

* :class:`SerialExecutor` - one :class:`~aclm_planner.coverage.job.ChunkPlanner` in this
  process (the reference a Ray run must equal);
* :class:`aclm_planner.coverage.ray_pool.RayExecutor` - one warmed planner per Ray actor.

Both return the same rows for the same chunk; the store sorts the final table by sample.
"""
from __future__ import annotations

import time
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from aclm_planner.coverage.job import ChunkPlanner, CoverageJob
from aclm_planner.coverage.sampler import Samples
from aclm_planner.coverage.store import ChunkStore

__all__ = ["RunStats", "SerialExecutor", "chunk_columns", "run_samples", "DEFAULT_CHUNK"]

DEFAULT_CHUNK = 16


@dataclass
class RunStats:
    """What a run did: samples planned here (not resumed), wall time of the planning (s), workers."""

    planned: int
    resumed: int
    wall_s: float
    workers: int
    warm_s: float

    @property
    def plans_per_s(self) -> float:
        return self.planned / self.wall_s if self.wall_s > 0 else float("nan")


def chunk_columns(samples: Samples, chunk_size: int) -> list[dict[str, np.ndarray]]:
    """The samples' columns (with ``sample``, the index) cut into consecutive chunks."""
    cols = {"sample": np.arange(len(samples), dtype=np.int64), **samples.columns()}
    return [{k: v[i:i + chunk_size] for k, v in cols.items()} for i in range(0, len(samples), chunk_size)]


class SerialExecutor:
    """Plans the chunks one by one in this process."""

    workers = 1

    def __init__(self, job: CoverageJob, scenario=None) -> None:
        self.planner = ChunkPlanner(job, scenario)
        self.warm_s = self.planner.warm_s

    def run(self, chunks: list[tuple[int, dict[str, np.ndarray]]]) -> Iterator[tuple[int, dict]]:
        for cid, cols in chunks:
            yield cid, self.planner.plan_chunk(cols)


def run_samples(samples: Samples, store: ChunkStore, executor, chunk_size: int = DEFAULT_CHUNK,
                progress: bool = True, desc: str = "aclm-coverage") -> RunStats:
    """Plan the chunks the store lacks with ``executor``; every finished chunk is written at once."""
    from tqdm import tqdm

    chunks = chunk_columns(samples, chunk_size)
    done = store.done_chunks()
    todo = [(cid, c) for cid, c in enumerate(chunks) if cid not in done]
    resumed = sum(len(chunks[cid]["sample"]) for cid in done if cid < len(chunks))
    bar = tqdm(total=len(samples), initial=resumed, desc=desc, unit="plan", disable=not progress)
    t0 = time.perf_counter()
    planned = 0
    try:
        for cid, result in executor.run(todo):
            cols = chunks[cid]
            store.write_chunk(cid, {**cols, **result})
            planned += len(cols["sample"])
            bar.update(len(cols["sample"]))
    finally:
        bar.close()
    return RunStats(planned, resumed, time.perf_counter() - t0, executor.workers, executor.warm_s)
