"""Where an experiment's runs execute: a process pool on this machine, or Ray tasks on a cluster.

The engine decides only *where* a run executes, never what it computes: every run is seeded from the
configuration (adrl/rng.py), so a run folder is the same bytes whichever engine, node or worker ran which run
(docs/design.md, "Engines: a process pool or Ray").
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import os
import queue
import sys
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol, TypeVar

from ..errors import AdrlError

T = TypeVar("T")
R = TypeVar("R")

LOCAL_RAY = "ray"
"""``--cluster ray``: start a Ray on this machine for this command, and stop it after."""
CLUSTER_HELP = ("run every run as a Ray task: 'ray' starts a Ray on this machine for this command; auto, HOST:PORT "
                "or ray://HOST:PORT join a running cluster (each node needs this adrl installed; checkpoints need "
                "a folder every node sees). Without it: a process pool on this machine (--workers)")
TASK_RETRIES = 3
"""How often Ray runs a task again whose worker died (a run is seeded, so a retry gives the same rows)."""
OBJECT_STORE_BYTES = 256 * 1024**2
"""The object store of a Ray this command starts: a run's result is a few MB at most, and Ray's default
(30% of memory) would claim gigabytes of /dev/shm."""


class Engine(Protocol):
    """Runs a function over items in parallel, yielding the results as they finish."""

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]: ...


class SerialEngine:
    """Everything in this process, in order (``--workers 1``, or a single run)."""

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        return (fn(item) for item in items)


class ProcessPool:
    """``workers`` processes on this machine: this one and a pool of ``workers - 1`` spawned ones (spawn: no
    state is inherited by fork). This process starts on the runs at once, while the pool's processes start up
    (an interpreter, adrl's imports and the kernels: about a second each, docs/performance.md); each takes its
    next run only once it is idle, so a small experiment is done before they are, and pays nothing for them."""

    def __init__(self, workers: int) -> None:
        self.workers = workers

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        work = deque(items)
        lock = threading.Lock()
        done: queue.SimpleQueue[tuple[bool, Any]] = queue.SimpleQueue()
        """(True, a result) or (False, the error a pool process raised), as they come."""
        sent = 0
        """Runs given to the pool's processes; taken from ``work`` under ``lock`` together."""

        def take() -> tuple[bool, Any]:
            with lock:
                return (True, work.popleft()) if work else (False, None)

        processes = min(self.workers - 1, len(work))
        with multiprocessing.get_context("spawn").Pool(processes) as pool:

            def feed(_: object = None) -> None:
                """In the pool's result thread: a pool process is idle, give it the next run if one is left."""
                nonlocal sent
                with lock:
                    if not work:
                        return
                    item, sent = work.popleft(), sent + 1
                pool.apply_async(fn, (item,), callback=finished, error_callback=lambda error: done.put((False, error)))

            def finished(result: R) -> None:
                done.put((True, result))
                feed()

            for _ in range(processes):  # a probe per process: it returns once that process has started
                pool.apply_async(_idle, callback=feed)
            received = 0
            while True:
                found, item = take()
                if not found:
                    break
                yield fn(item)
                while not done.empty():
                    received += 1
                    yield _value(done.get())
            with lock:
                left = sent - received  # nothing is sent once ``work`` is empty
            for _ in range(left):
                yield _value(done.get())


def _value(outcome: tuple[bool, Any]) -> Any:
    """A pool process's result, or its error raised here."""
    ok, value = outcome
    if not ok:
        raise value
    return value


def _idle() -> None:
    """A pool process's first task: it returns once the process has started and is free."""


class RayEngine:
    """Ray tasks, one per item, on the cluster ``ray.init`` reaches. A task whose worker dies is run again by Ray
    (``TASK_RETRIES``); Ctrl-C cancels every task still pending. ``placements`` counts the tasks each Ray node
    ran, by the node's address (from Ray's own node records)."""

    def __init__(self, ray: Any) -> None:
        self.ray = ray
        self.placements: Counter[str] = Counter()
        self.seconds = 0.0
        """From the first task's submission to the last result."""

    def map_unordered(self, fn: Callable[[T], R], items: Iterable[T]) -> Iterator[R]:
        ray = self.ray
        remote = ray.remote(num_cpus=1, max_retries=TASK_RETRIES)(_placed)
        started = time.perf_counter()
        pending = {remote.remote(fn, item): item for item in items}
        nodes = {node["NodeID"]: node["NodeManagerAddress"] for node in ray.nodes()}
        try:
            while pending:
                ready, _ = ray.wait(list(pending), num_returns=1)
                item = pending.pop(ready[0])
                try:
                    result, node = ray.get(ready[0])
                except ray.exceptions.RayTaskError as err:
                    raise err.cause from None  # the run's own error (a bad map, say), as the pool would give it
                except ray.exceptions.WorkerCrashedError:
                    raise AdrlError(f"a Ray worker died {TASK_RETRIES + 1} times running {item!r}; "
                                    "see the Ray logs of its node") from None
                if node not in nodes:
                    nodes = {n["NodeID"]: n["NodeManagerAddress"] for n in ray.nodes()}
                self.placements[nodes.get(node, node)] += 1
                self.seconds = time.perf_counter() - started
                yield result
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)

    def report(self) -> str:
        """One line: how many tasks each node ran."""
        by_node = ", ".join(f"{address} {count}" for address, count in sorted(self.placements.items()))
        nodes = len(self.placements)
        return (f"Ray ran {sum(self.placements.values())} tasks in {self.seconds:.1f} s on {nodes} "
                f"node{'s' * (nodes != 1)}: {by_node}")


def _placed(fn: Callable[[T], R], item: T) -> tuple[R, str]:
    """A Ray task's body: the result, and the node that computed it."""
    import ray

    return fn(item), ray.get_runtime_context().get_node_id()


@contextlib.contextmanager
def ray_engine(cluster: str, workers: int) -> Iterator[RayEngine]:
    """Ray for one command: ``cluster`` 'ray' starts a local Ray with ``workers`` CPUs and stops it after;
    any other address is joined (``ray.init(address=...)``) and left running. Nothing imports Ray without
    ``--cluster``."""
    import ray

    started = cluster == LOCAL_RAY
    options: dict[str, Any] = {"address": "local", "include_dashboard": False, "num_cpus": workers,
                               "object_store_memory": OBJECT_STORE_BYTES} if started else {"address": cluster}
    # address "local": a Ray of its own even where one runs already (ray.init() would join that one)
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")  # no usage report leaves the machine
    try:
        ray.init(logging_level=logging.WARNING, log_to_driver=True, **options)
    except (ConnectionError, ValueError, RuntimeError) as err:
        raise AdrlError(f"--cluster {cluster}: Ray could not start or join it ({str(err).splitlines()[0]}); "
                        "accepted are 'ray' (a Ray on this machine), auto, HOST:PORT or ray://HOST:PORT") from None
    try:
        engine = RayEngine(ray)
        yield engine
        if engine.placements:
            from tqdm import tqdm

            tqdm.write(engine.report(), file=sys.stderr)  # below a progress bar still drawn
    finally:
        ray.shutdown()


@contextlib.contextmanager
def open_engine(cluster: str, workers: int, jobs: int) -> Iterator[Engine]:
    """The engine of one command: Ray when ``cluster`` is given, else a process pool of ``workers`` (serial for
    one worker or one job)."""
    if cluster:
        with ray_engine(cluster, workers) as engine:
            yield engine
    elif workers == 1 or jobs <= 1:
        yield SerialEngine()
    else:
        yield ProcessPool(workers)
