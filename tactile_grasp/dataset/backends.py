"""Execution backends: render shards in this process, in local processes, or on Ray.

Every backend takes a list of ``(plan, samples)`` tasks and yields
``(plan, ShardArrays)`` as shards complete (in completion order; the caller writes
them). Workers only render; the calling process writes files and the manifest, so a
Ray cluster needs no shared file system and the store has a single writer.

- ``"process"`` (default): ``workers == 1`` renders in this process; more workers use
  :class:`concurrent.futures.ProcessPoolExecutor` with the ``spawn`` start method
  (safe with threads, CUDA and macOS; the source is pickled to each task). A worker
  ends when the process that started it dies (a generator killed with SIGKILL leaves
  no workers behind).
- ``"ray"``: ``ray.remote`` tasks. Ray is imported lazily; without it
  :class:`~tactile_grasp.exceptions.OptionalDependencyError` names the ``ray`` extra.
  An already initialised Ray is used as is (and left running); otherwise
  ``ray.init(address=...)`` connects to a cluster (``ray_address``, ``RAY_ADDRESS``,
  or the one ``ray start`` started on this machine, as Ray itself finds it), or
  starts a local one with ``num_cpus=workers``, and disconnects (or shuts the local
  one down) at the end.

At most ``2 × workers`` shards are in flight, which bounds memory. When a task
fails, pending tasks are cancelled and :class:`~tactile_grasp.exceptions.DataError`
names the shard; shards already yielded stay valid.
"""

from __future__ import annotations

import multiprocessing
import os
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

from .._checks import check_name
from ..exceptions import DataError, InputError, OptionalDependencyError
from .spec import SampleSpec, ShardPlan
from .store import ShardArrays
from .worker import Tables, render_shard

__all__ = ["BACKENDS", "run_tasks", "import_ray", "make_process_pool"]

BACKENDS = ("process", "ray")

Task = tuple[ShardPlan, Sequence[SampleSpec]]


def _worker_init() -> None:
    """One BLAS thread per worker process (the workers are the parallelism), and the
    worker ends with its parent (:func:`_exit_with_parent`)."""
    _exit_with_parent()
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # pragma: no cover - optional
        pass


def _exit_with_parent() -> None:
    """End this worker process when the process that started it dies.

    A pool's workers wait on its call queue, which they hold both ends of, so they never
    see the queue close: a generator killed with SIGKILL (or by the OOM killer) left its
    workers (and their memory) behind for good, idle. ``parent_process().sentinel``
    becomes ready when the parent is gone; a daemon thread waits on it and exits.
    """
    parent = multiprocessing.parent_process()
    sentinel = getattr(parent, "sentinel", None)
    if sentinel is None:  # pragma: no cover - not started by multiprocessing
        return

    def watch() -> None:
        from multiprocessing.connection import wait as wait_ready

        wait_ready([sentinel])
        os._exit(1)  # nobody is left to take the shard this worker renders

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _serial(source, tasks: Sequence[Task], tables: Tables) -> Iterator:
    for plan, samples in tasks:
        try:
            arrays = render_shard(source, samples, tables)
        except Exception as exc:
            raise DataError(f"shard {plan.name} failed: {type(exc).__name__}: {exc}") from exc
        yield plan, arrays


def _process(source, tasks: Sequence[Task], tables: Tables, workers: int, executor=None):
    if executor is not None:
        yield from _pool(executor, source, tasks, tables, workers)
        return
    ctx = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init) as ex:
        yield from _pool(ex, source, tasks, tables, workers)


def _pool(ex, source, tasks: Sequence[Task], tables: Tables, workers: int) -> Iterator:
    queue = list(tasks)[::-1]
    pending = {}
    try:
        while queue or pending:
            while queue and len(pending) < 2 * workers:
                plan, samples = queue.pop()
                pending[ex.submit(render_shard, source, list(samples), tables)] = plan
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for fut in sorted(done, key=lambda f: pending[f].name):
                plan = pending.pop(fut)
                try:
                    arrays = fut.result()
                except Exception as exc:
                    raise DataError(
                        f"shard {plan.name} failed: {type(exc).__name__}: {exc}"
                    ) from exc
                yield plan, arrays
    finally:
        for fut in pending:
            fut.cancel()


def make_process_pool(workers: int) -> ProcessPoolExecutor:
    """A ``spawn`` process pool set up like the one the process backend creates
    (one BLAS thread per worker); pass it as ``executor`` to reuse it across runs."""
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers", workers, "an integer >= 1")
    ctx = multiprocessing.get_context("spawn")
    return ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_worker_init)


def import_ray():
    """The ``ray`` module, or :class:`OptionalDependencyError` naming the extra."""
    try:
        import ray
    except ImportError as exc:
        raise OptionalDependencyError("ray backend", "ray", extra="ray") from exc
    return ray


def started_cluster() -> str | None:
    """The address of the Ray cluster ``ray.init()`` without an address would join:
    ``RAY_ADDRESS``, else the one the latest ``ray start`` on this machine left its
    address for (Ray's own lookup); None: none, a local Ray is to be started."""
    try:
        from ray._private.services import canonicalize_bootstrap_address
    except ImportError:  # pragma: no cover - another Ray's layout: RAY_ADDRESS alone
        return os.environ.get("RAY_ADDRESS") or None
    return canonicalize_bootstrap_address(None)


def _ray(ray, source, tasks: Sequence[Task], tables: Tables, workers: int, address) -> Iterator:
    started = not ray.is_initialized()
    if started:
        # a cluster of `ray start` (the README's recipe): ray.init(num_cpus=...) joins
        # it too, and refuses the num_cpus ("When connecting to an existing cluster,
        # num_cpus and num_gpus must not be provided"), a traceback
        address = address or started_cluster()
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    remote = ray.remote(render_shard)
    source_ref = ray.put(source)
    tables_ref = ray.put(tables)
    queue = list(tasks)[::-1]
    pending: dict = {}
    try:
        while queue or pending:
            while queue and len(pending) < 2 * workers:
                plan, samples = queue.pop()
                pending[remote.remote(source_ref, list(samples), tables_ref)] = plan
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                plan = pending.pop(ref)
                try:
                    arrays = ray.get(ref)
                except Exception as exc:
                    raise DataError(
                        f"shard {plan.name} failed on ray: {type(exc).__name__}: {exc}"
                    ) from exc
                yield plan, arrays
    finally:
        for ref in pending:
            try:
                ray.cancel(ref)
            except Exception:  # pragma: no cover - best effort
                pass
        if started:  # we started it, we stop it (a caller's Ray is left running)
            ray.shutdown()


def run_tasks(
    source,
    tasks: Sequence[Task],
    tables: Tables,
    *,
    backend: str = "process",
    workers: int = 1,
    ray_address: str | None = None,
    executor=None,
) -> Iterator[tuple[ShardPlan, ShardArrays]]:
    """Render ``tasks`` with ``backend`` on ``workers`` workers (see module doc).

    Args:
        source: a picklable frame source.
        tasks: ``(plan, samples)`` pairs.
        tables: name/index tables of the data set.
        backend: ``"process"`` or ``"ray"``.
        workers: number of worker processes / Ray CPUs (>= 1).
        ray_address: Ray cluster address (``None``: ``RAY_ADDRESS``, else the cluster
            ``ray start`` started on this machine, else a local Ray of ``workers`` CPUs).
        executor: an existing :class:`concurrent.futures.Executor` for the process
            backend (e.g. :func:`make_process_pool`, kept across runs); ``workers``
            then only bounds the shards in flight (``2 × workers``).
    """
    check_name("backend", backend, BACKENDS)
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise InputError("workers", workers, "an integer >= 1")
    if backend == "ray":
        return _ray(import_ray(), source, tasks, tables, workers, ray_address)
    if executor is not None:
        return _process(source, tasks, tables, workers, executor)
    if workers == 1:
        return _serial(source, tasks, tables)
    return _process(source, tasks, tables, workers)
