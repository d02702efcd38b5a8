"""Independent jobs run serially, on local processes, or on a Dask cluster, with results in job order.

One mechanism for every embarrassingly parallel piece of orbits (the rows of a chart, the starts of a
census): ``fn(job)`` for each job, results returned in the order of ``jobs`` whatever the order of
completion, so every execution path gives the same answer.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from .progress import progress_bar


def run_jobs(fn: Callable[[Any], Any], jobs: Sequence[Any], *, workers: int | None = None, scheduler: str | None = None,
             progress: bool | None = None, desc: str = "jobs", unit: str = "job",
             weights: Sequence[int] | None = None) -> list[Any]:
    """``[fn(job) for job in jobs]``, computed as asked.

    Parameters
    ----------
    fn : a picklable callable (module-level function or ``functools.partial`` of one).
    jobs : the arguments, one per call.
    workers : 1 runs serially in this process; None (all cores) or > 1 a local process pool.
    scheduler : ``"tcp://host:port"`` of an existing Dask scheduler (``dask.distributed``); overrides ``workers``.
    progress : a bar (None: only on a terminal); ``weights`` are the bar steps of each job (default 1).

    Returns
    -------
    list
        ``fn(jobs[i])`` at position i.
    """
    weights = list(weights) if weights is not None else [1] * len(jobs)
    results: list[Any] = [None] * len(jobs)
    bar = progress_bar(progress, sum(weights), desc, unit)
    try:
        if scheduler is not None:
            from dask.distributed import Client
            from dask.distributed import as_completed as dask_completed

            with Client(scheduler) as client:
                futures = {client.submit(fn, job, pure=False): i for i, job in enumerate(jobs)}
                for fut in dask_completed(futures):
                    results[futures[fut]] = fut.result()
                    bar.update(weights[futures[fut]])
        elif workers == 1 or len(jobs) <= 1:
            for i, job in enumerate(jobs):
                results[i] = fn(job)
                bar.update(weights[i])
        else:
            with ProcessPoolExecutor(max_workers=workers or os.cpu_count()) as pool:
                futures = {pool.submit(fn, job): i for i, job in enumerate(jobs)}
                for fut in as_completed(futures):
                    results[futures[fut]] = fut.result()
                    bar.update(weights[futures[fut]])
    finally:
        bar.close()
    return results
