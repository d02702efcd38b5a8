"""Independent jobs run serially, on local processes, or on a Dask cluster, with results in job order.

One mechanism for every embarrassingly parallel piece of orbits (the rows of a chart, the starts of a
census): ``fn(job)`` for each job, results returned in the order of ``jobs`` whatever the order of
completion, so every execution path gives the same answer.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from functools import partial
from typing import Any

from . import interrupts
from .errors import ClusterError, Interrupted, ModelError
from .extras import require
from .progress import progress_bar
from .settings import flag, integer, positive

CONNECT_TIMEOUT = 10.0
"""Seconds to reach a Dask scheduler and to find a worker there; a listener that is not Dask never answers."""


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], *, workers: int | None = None, scheduler: str | None = None,
             progress: bool | None = None, desc: str = "jobs", unit: str = "job",
             weights: Sequence[int] | None = None, timeout: float | None = None,
             done: Mapping[int, Any] | None = None) -> list[Any]:
    """``[fn(job) for job in jobs]``, computed as asked.

    Parameters
    ----------
    fn : a picklable callable (module-level function or ``functools.partial`` of one).
    jobs : the arguments, one per call.
    workers : 1 runs serially in this process; None (all cores) or > 1 a local process pool.
    scheduler : ``"tcp://host:port"`` of an existing Dask scheduler (``dask.distributed``); overrides ``workers``.
    progress : a bar (None: only on a terminal); ``weights`` are the bar steps of each job (default 1).
    timeout : seconds to reach the scheduler and find a worker there (default :data:`CONNECT_TIMEOUT`).
    done : {index: result} of jobs already computed (a resumed run): not run again.

    Returns
    -------
    list
        ``fn(jobs[i])`` at position i.

    Raises
    ------
    ModelError
        ``workers`` is not a positive integer or None; ``scheduler`` is not an address.
    ClusterError
        The scheduler cannot be reached, is not a Dask scheduler, or has no worker within ``timeout``.
    Interrupted
        Ctrl-C: the workers are stopped at once and ``partial`` is {index: result} of the jobs finished.
    """
    check_parallel(workers, scheduler, progress, timeout)
    weights = list(weights) if weights is not None else [1] * len(jobs)
    finished: dict[int, Any] = dict(done or {})
    todo = [i for i in range(len(jobs)) if i not in finished]
    bar = progress_bar(progress, sum(weights), desc, unit)
    bar.update(sum(weights[i] for i in finished))

    def record(i: int, result: Any) -> None:
        finished[i] = result
        bar.update(weights[i])

    try:
        if scheduler is not None:
            _on_dask(fn, jobs, todo, scheduler, timeout, record)
        elif workers == 1 or len(todo) <= 1:
            for i in todo:
                record(i, fn(jobs[i]))
        else:
            _on_processes(fn, jobs, todo, workers or os.cpu_count() or 1, record)
    except KeyboardInterrupt:
        raise Interrupted(finished, f"interrupted after {len(finished)} of {len(jobs)} {unit}s") from None
    finally:
        bar.close()
    return [finished[i] for i in range(len(jobs))]


def check_parallel(workers: int | None, scheduler: str | None, progress: bool | None, timeout: float | None) -> None:
    """Refuse (ModelError) options of parallel work that :func:`run_jobs` could not honour, before any work."""
    if workers is not None:
        integer(workers, "workers", least=1)
    if scheduler is not None and not isinstance(scheduler, str):
        raise ModelError(f"scheduler must be an address such as tcp://127.0.0.1:8786 or None, got {scheduler!r}")
    flag(progress, "progress", allow_none=True)
    positive(timeout, "timeout (seconds)", allow_none=True)


def _indexed(fn: Callable[[Any], Any], item: tuple[int, Any]) -> tuple[int, Any]:
    return item[0], fn(item[1])


def _on_processes(fn, jobs, todo, workers: int, record) -> None:
    """The jobs ``todo`` on a pool of ``workers`` processes that ignore SIGINT; on Ctrl-C (or any error) the
    pool is terminated at once rather than left to finish the jobs it holds."""
    import multiprocessing

    pool = multiprocessing.Pool(min(workers, len(todo)), initializer=interrupts.ignore_in_worker)
    try:
        for i, result in pool.imap_unordered(partial(_indexed, fn), [(i, jobs[i]) for i in todo]):
            record(i, result)
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def _on_dask(fn, jobs, todo, scheduler: str, timeout: float | None, record) -> None:
    dask_completed = require("dask.distributed", "dask", "a Dask scheduler").as_completed

    with connect(scheduler, timeout) as client:
        futures = {client.submit(fn, jobs[i], pure=False): i for i in todo}
        try:
            for fut in dask_completed(futures):
                record(futures[fut], fut.result())
        except BaseException:
            client.cancel(list(futures))
            raise


def connect(address: str, timeout: float | None = None):
    """A ``dask.distributed.Client`` on ``address`` with at least one worker, or a named error within ``timeout``.

    Dask's own connect timeout does not cover a listener that accepts and never speaks (the handshake
    waits forever), so the client is made on a daemon thread and abandoned when the deadline passes.
    """
    import threading

    Client = require("dask.distributed", "dask", "a Dask scheduler").Client

    limit = positive(timeout, "timeout", allow_none=True) or CONNECT_TIMEOUT
    if not isinstance(address, str) or "://" not in address and ":" not in address:
        raise ModelError(f"scheduler must be an address such as tcp://127.0.0.1:8786, got {address!r}")
    box: dict[str, Any] = {}

    def make():
        try:
            box["client"] = Client(address, timeout=limit)
        except BaseException as exc:  # handed to the caller below
            box["error"] = exc

    thread = threading.Thread(target=make, daemon=True)
    thread.start()
    thread.join(limit + 2.0)
    if "client" not in box:
        exc = box.get("error")
        if isinstance(exc, ValueError):
            raise ModelError(f"scheduler address {address!r} is not valid: {exc}") from None
        why = f"{type(exc).__name__}: {exc}" if exc is not None else "no Dask handshake (is it a Dask scheduler?)"
        raise ClusterError(f"could not connect to the Dask scheduler at {address} within {limit:g} s ({why})")
    client = box["client"]
    try:
        client.wait_for_workers(1, timeout=limit)
    except Exception:
        client.close()
        raise ClusterError(f"the Dask scheduler at {address} has no workers (none joined within {limit:g} s); start "
                           "some with dask worker ADDRESS") from None
    return client
