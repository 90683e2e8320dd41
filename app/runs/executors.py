"""Where a sweep's runs execute: this process, a spawned process pool, or Ray (a local
instance or a cluster); a new backend is one class plus one branch in make_executor."""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import itertools
import logging
import multiprocessing
import os
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from typing import Any, Protocol

from proactive.config import ScenarioError
from proactive.threads import THREAD_VARS

EXECUTORS = ("local", "ray")
"""Executor kinds :func:`make_executor` knows."""




class Executor(Protocol):
    """Runs ``fn`` over ``tasks`` and yields each result as soon as it is done (any order)."""

    workers: int

    def map_unordered(self, fn: Callable[[Any], Any], tasks: Iterable[Any]) -> Iterator[Any]:
        ...


class SerialExecutor:
    """In this process, one task after another (``--workers 1``)."""

    workers = 1

    def map_unordered(self, fn, tasks):
        for t in tasks:
            yield fn(t)


@contextlib.contextmanager
def _single_threaded_env():
    """THREAD_VARS = 1 while worker processes are started (they read it at import)."""
    old = {k: os.environ.get(k) for k in THREAD_VARS}
    os.environ.update({k: "1" for k in THREAD_VARS})
    try:
        yield
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


def _init_worker() -> None:
    os.environ.update({k: "1" for k in THREAD_VARS})
    parent = os.getppid()

    def watch() -> None:  # a killed sweep must not leave its workers running
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)

    threading.Thread(target=watch, daemon=True, name="sweep-parent-watch").start()


class LocalExecutor:
    """A ``ProcessPoolExecutor`` of ``workers`` fresh (spawned) processes on this machine,
    each with one BLAS / OpenMP thread."""

    def __init__(self, workers: int):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        ctx = multiprocessing.get_context("spawn")
        with _single_threaded_env():  # workers spawn during submit
            pool = cf.ProcessPoolExecutor(min(self.workers, len(tasks)), mp_context=ctx,
                                          initializer=_init_worker)
            futures = [pool.submit(fn, t) for t in tasks]
        ok = False
        try:
            for f in cf.as_completed(futures):
                yield f.result()
            ok = True
        finally:
            pool.shutdown(wait=ok, cancel_futures=True)


RAY_MISSING = "Ray is not installed: pip install '.[ray]'"


def _import_ray():
    """``import ray``, or ScenarioError("executor", "ray", RAY_MISSING)."""
    try:
        import ray
    except ImportError as err:
        raise ScenarioError("executor", "ray", RAY_MISSING) from err
    return ray


@contextlib.contextmanager
def _loopback_only():
    """While a local Ray instance starts: its node address (and so every server it
    starts) is 127.0.0.1 rather than this machine's network address.  Ray offers no
    public switch for this; the constant below is the one its own single-machine mode
    (macOS, Windows) uses.  Best effort: without it the instance binds the node address."""
    try:
        from ray._private import ray_constants
    except ImportError:
        yield
        return
    old = getattr(ray_constants, "ENABLE_RAY_CLUSTER", None)
    ray_constants.ENABLE_RAY_CLUSTER = False
    try:
        yield
    finally:
        if old is not None:
            ray_constants.ENABLE_RAY_CLUSTER = old


class RayExecutor:
    """Runs as Ray tasks (one CPU each, one BLAS / OpenMP thread) on a Ray cluster.

    ``address`` None: a fresh local instance of ``workers`` CPUs on 127.0.0.1 (no
    dashboard, worker output not forwarded), started when a sweep has runs to do and shut
    down when they are done, failed or interrupted.  ``address`` given ("auto" from a
    node of a cluster, "host:6379", or "ray://host:10001" for Ray Client): connects there
    and disconnects afterwards, leaving the cluster up; ``workers`` caps the runs in
    flight (so pass the CPUs to use).  Where Ray is already initialised in this process
    (``ray.init`` by the caller) that instance is used and left running.

    Results come back as they finish (``ray.wait``); a new run is submitted as each one
    finishes, so at most ``workers`` runs are in flight and none is lost but those.
    Without Ray installed the constructor raises ScenarioError (``executor``)."""

    def __init__(self, workers: int, address: str | None = None):
        if workers < 1:
            raise ValueError(f"workers must be >= 1, got {workers}")
        self.workers = int(workers)
        self.address = address or None
        self._ray = _import_ray()

    def _connect(self) -> bool:
        """ray.init unless Ray is initialised already; True when we called it."""
        ray = self._ray
        if ray.is_initialized():
            return False
        if self.address is not None:
            try:
                ray.init(address=self.address)
            except (ConnectionError, ValueError, RuntimeError, ImportError) as err:
                raise ScenarioError("address", self.address,
                                    f"cannot connect to the Ray cluster: {err}") from err
            return True
        with _loopback_only():
            ray.init(address="local", num_cpus=self.workers, num_gpus=0,
                     include_dashboard=False, log_to_driver=False,
                     logging_level=logging.WARNING)
        return True

    def map_unordered(self, fn, tasks):
        tasks = list(tasks)
        if not tasks:
            return
        ray = self._ray
        started = self._connect()
        pending: list = []
        try:
            remote = ray.remote(fn).options(
                num_cpus=1, runtime_env={"env_vars": {k: "1" for k in THREAD_VARS}})
            todo = iter(tasks)
            pending = [remote.remote(t) for t in itertools.islice(todo, self.workers)]
            while pending:
                ready, pending = ray.wait(pending, num_returns=1, timeout=1.0)
                for ref in ready:
                    pending.extend(remote.remote(t) for t in itertools.islice(todo, 1))
                    yield ray.get(ref)
        finally:
            for ref in pending:  # an error or interrupt: stop what is still in flight
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if started:
                ray.shutdown()


def make_executor(kind: str = "local", workers: int = 1, address: str | None = None
                  ) -> Executor:
    """The executor for ``kind``, ``workers`` and ``address``
    (``address`` only for ``ray``)."""
    if kind == "local":
        if address is not None:
            raise ScenarioError("address", address, "needs executor='ray'")
        return SerialExecutor() if workers == 1 else LocalExecutor(workers)
    if kind == "ray":
        return RayExecutor(workers, address)
    raise ValueError(f"unknown executor {kind!r} (known: {', '.join(EXECUTORS)})")
