"""Ray executor: an embedded local Ray (loopback only) or an existing cluster, one warmed planner per actor.

:func:`start_ray` starts or joins Ray:

* embedded (``address=None``): a new local Ray of its own (never a cluster that ``ray start``
  left running on the machine) with ``workers`` CPUs, no dashboard, no usage
  statistics (``RAY_USAGE_STATS_ENABLED=0``) and every Ray server on 127.0.0.1: Ray uses the
  loopback address as the node IP only where ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` (set
  before Ray is imported; Ray otherwise advertises and binds the machine's address). The
  node IP is checked after start-up and a non-loopback one ends the run.
* ``address="host:port"`` (or ``"auto"``): joins the cluster started by ``ray start --head``;
  then the cluster's own network settings apply (docs/coverage.md). A loopback address
  (a head started with ``--node-ip-address 127.0.0.1`` and the variable above) gets the same
  loopback setting, without which Ray would look for the head on the machine's address.

:class:`RayExecutor` creates ``workers`` actors (``num_cpus=1`` each), each building one
:class:`~aclm_planner.coverage.job.ChunkPlanner` (scenario load and numba warm-up paid once
per actor), waits until all are warm, then keeps two chunks in flight per actor (one
running, one queued, so an actor never waits for the driver) and yields chunks as they finish.
"""
from __future__ import annotations

import ipaddress
import os
import time
from collections.abc import Iterator
from typing import Any

import numpy as np

from aclm_planner.coverage.job import ChunkPlanner, CoverageJob

__all__ = ["start_ray", "stop_ray", "RayExecutor", "RayStartError", "RayRunError", "IN_FLIGHT_PER_ACTOR"]

IN_FLIGHT_PER_ACTOR = 2
#: a small object store: chunks are a few kB (the default reserves 30 % of the machine's memory)
OBJECT_STORE_BYTES = 256 * 1024 * 1024


class RayStartError(RuntimeError):
    """Ray could not be started or joined, or came up on a non-loopback address."""


class RayRunError(RuntimeError):
    """An actor died or a task failed during the run (the chunks already stored are kept for --resume)."""


def _import_ray(local: bool) -> Any:
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if local:
        os.environ["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"  # loopback node IP (module docstring)
    import ray

    return ray


def _is_loopback(address: str) -> bool:
    """``address`` (HOST:PORT) names this machine's loopback (a cluster started with --node-ip-address 127.0.0.1)."""
    host = address.rsplit(":", 1)[0].strip("[]")
    try:
        return host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def start_ray(workers: int, address: str | None = None) -> tuple[Any, bool]:
    """Start the embedded local Ray (``workers`` CPUs) or join ``address``.

    Returns (the ray module, whether this call started it): a Ray session already running in
    this process (a test's) is used as it is and left running.
    """
    ray = _import_ray(local=address is None or _is_loopback(address))
    if ray.is_initialized():
        return ray, False
    env = {"RAY_USAGE_STATS_ENABLED": "0"}
    try:
        if address is None:
            env["RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER"] = "0"
            # address="local": always a new Ray of our own, never one a `ray start` left on this machine
            ray.init(address="local", num_cpus=workers, include_dashboard=False, log_to_driver=False,
                     configure_logging=False, object_store_memory=OBJECT_STORE_BYTES, runtime_env={"env_vars": env})
        else:
            ray.init(address=address, log_to_driver=False, configure_logging=False, runtime_env={"env_vars": env})
    except Exception as exc:  # noqa: BLE001 - reported as one clear line by the CLI
        raise RayStartError(f"cannot {'start' if address is None else 'join'} Ray: {exc}") from exc
    if address is None:
        ip = ray.util.get_node_ip_address()
        if not ipaddress.ip_address(ip).is_loopback:
            ray.shutdown()
            raise RayStartError(f"embedded Ray came up on {ip}, not on the loopback address: refused")
    return ray, True


def stop_ray() -> None:
    import ray

    if ray.is_initialized():
        ray.shutdown()


class _PlannerActor:
    """Ray actor body: one warmed ChunkPlanner."""

    def __init__(self, job: CoverageJob) -> None:
        self.planner = ChunkPlanner(job)

    def warm_s(self) -> float:
        return self.planner.warm_s

    def plan(self, chunk_id: int, columns: dict[str, np.ndarray]) -> tuple[int, dict]:
        return chunk_id, self.planner.plan_chunk(columns)


class RayExecutor:
    """``workers`` planner actors on the running Ray (module docstring)."""

    def __init__(self, ray: Any, job: CoverageJob, workers: int) -> None:
        self.ray = ray
        self.workers = workers
        actor_cls = ray.remote(num_cpus=1)(_PlannerActor)
        t0 = time.perf_counter()
        self.actors = [actor_cls.remote(job) for _ in range(workers)]
        try:
            ray.get([a.warm_s.remote() for a in self.actors])  # every actor warm before the clock starts
        except ray.exceptions.RayError as exc:
            self.close()
            raise RayStartError(f"a planner actor failed to start: {str(exc)[:500]}") from exc
        self.warm_s = time.perf_counter() - t0

    def run(self, chunks: list[tuple[int, dict[str, np.ndarray]]]) -> Iterator[tuple[int, dict]]:
        ray = self.ray
        queue = list(reversed(chunks))
        owner: dict[Any, Any] = {}
        for actor in self.actors:
            for _ in range(IN_FLIGHT_PER_ACTOR):
                if queue:
                    cid, cols = queue.pop()
                    owner[actor.plan.remote(cid, cols)] = actor
        while owner:
            ready, _ = ray.wait(list(owner), num_returns=1)
            ref = ready[0]
            actor = owner.pop(ref)
            try:
                done = ray.get(ref)
            except ray.exceptions.RayError as exc:
                raise RayRunError(f"a Ray task failed: {type(exc).__name__}: {str(exc)[:500]}") from exc
            if queue:
                cid, cols = queue.pop()
                owner[actor.plan.remote(cid, cols)] = actor
            yield done

    def close(self) -> None:
        for a in self.actors:
            self.ray.kill(a)
        self.actors = []
