"""Two-parameter grid charts: one value per (x, y), computed serially, on the local cores, or on a Dask cluster.

``task(x, y)`` is any picklable callable (a module-level function, or a ``functools.partial`` of one)
returning a number; the grid is split into rows, each row is one job, and the chart is assembled in
grid order whatever the order of completion — so every execution path gives the same array.

Interrupted (Ctrl-C), :func:`chart` raises :class:`orbits.Interrupted` whose ``partial`` is the chart of the
rows finished (``rows_done``); ``chart(..., resume=that_chart)`` (or a saved one) computes only the rest.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np

from .errors import Interrupted, ModelError
from .files import atomic_write, read_saved, result_path
from .jobs import check_parallel, run_jobs

FORMAT = "orbits.chart/1"


@dataclass(frozen=True)
class Chart:
    """``values[j, i]`` = task(xs[i], ys[j]) over the grid of ``x_name`` × ``y_name``.

    ``rows_done``: the rows j computed, all of them unless the run was interrupted (then the others are NaN
    and :attr:`is_partial` is True).
    """

    x_name: str
    y_name: str
    xs: np.ndarray
    ys: np.ndarray
    values: np.ndarray
    label: str = ""
    rows_done: tuple[int, ...] | None = None

    def __post_init__(self):
        if self.rows_done is None:
            object.__setattr__(self, "rows_done", tuple(range(len(self.ys))))

    @property
    def is_partial(self) -> bool:
        """True for the chart of an interrupted run: some rows were not computed."""
        return len(self.rows_done) < len(self.ys)

    @property
    def frame(self):
        import pandas as pd

        X, Y = np.meshgrid(self.xs, self.ys)
        return pd.DataFrame({self.x_name: X.ravel(), self.y_name: Y.ravel(), self.label or "value": self.values.ravel()})

    def save(self, path: str | os.PathLike) -> tuple[Path, Path]:
        """``path``.json (grid and values) and ``path``.csv (long format), each written atomically; the name is
        kept whole (:func:`orbits.files.result_path`)."""
        js, csv = result_path(path, ".json"), result_path(path, ".csv")
        data = {"format": FORMAT, "x_name": self.x_name, "y_name": self.y_name, "label": self.label,
                "xs": self.xs.tolist(), "ys": self.ys.tolist(),
                "values": [[None if not np.isfinite(v) else float(v) for v in row] for row in self.values],
                "rows_done": list(self.rows_done)}
        atomic_write(js, json.dumps(data))
        atomic_write(csv, self.frame.to_csv(index=False))
        return js, csv

    @classmethod
    def load(cls, path: str | os.PathLike) -> Chart:
        js = result_path(path, ".json")
        data = read_saved(js, FORMAT, "chart")
        try:
            xs, ys = np.array(data["xs"], dtype=float), np.array(data["ys"], dtype=float)
            values = np.array([[np.nan if v is None else v for v in row] for row in data["values"]], dtype=float)
            names = str(data["x_name"]), str(data["y_name"]), str(data.get("label", ""))
            rows_done = tuple(sorted({int(j) for j in data.get("rows_done", range(len(ys)))}))
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"{js} is not a complete saved chart ({type(exc).__name__}: {exc})") from None
        if xs.ndim != 1 or ys.ndim != 1 or values.shape != (ys.size, xs.size):
            raise ModelError(f"{js}: values of shape {values.shape} do not fit the grid of {ys.size} × {xs.size} "
                             "points; the file is damaged")
        if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys))):
            raise ModelError(f"{js}: the grid holds non-finite parameter values; the file is damaged")
        if rows_done and not 0 <= rows_done[0] <= rows_done[-1] < ys.size:
            raise ModelError(f"{js}: rows_done {list(rows_done)} lie outside the grid of {ys.size} rows; the file is damaged")
        return cls(names[0], names[1], xs, ys, values, names[2], rows_done)

    def plot(self, ax=None, cmap: str = "viridis", colorbar: bool = True):
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(6, 4.5))[1]
        mesh = ax.pcolormesh(self.xs, self.ys, self.values, shading="nearest", cmap=cmap)
        if colorbar:
            plt.colorbar(mesh, ax=ax, label=self.label or "value")
        ax.set_xlabel(self.x_name)
        ax.set_ylabel(self.y_name)
        return ax


def _axis(axis, which: str) -> tuple[str, np.ndarray]:
    """(name, values) of one axis of a chart: a name and a non-empty 1-D sequence of finite numbers."""
    try:
        name, values = axis
        values = np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"chart's {which} axis must be (name, values), values a 1-D sequence of numbers; got "
                         f"{axis!r}") from None
    if not isinstance(name, str) or values.ndim != 1 or not values.size or not np.all(np.isfinite(values)):
        raise ModelError(f"chart's {which} axis must be (name, values): a name and a non-empty 1-D sequence of "
                         f"finite numbers; got {axis!r}")
    return name, values


def _row(task: Callable[[float, float], float], xs: Sequence[float], y: float) -> list[float]:
    return [float(task(x, y)) for x in xs]


def chart(task: Callable[[float, float], float], x: tuple[str, Sequence[float]], y: tuple[str, Sequence[float]], *,
          workers: int | None = None, scheduler: str | None = None, progress: bool | None = None,
          label: str = "", resume: Chart | None = None, timeout: float | None = None) -> Chart:
    """Evaluate ``task`` over the grid x × y.

    Parameters
    ----------
    task
        callable(x, y) -> float, picklable.
    x, y
        (name, values): the parameter of each axis and its 1-D grid.
    workers
        1 serially in this process; None (default, all cores) or > 1 a process pool on the local cores.
    scheduler
        ``"tcp://host:port"``: the rows go to an existing Dask cluster (``dask.distributed``).
    progress
        a bar over rows (None: only on a terminal).
    label
        what the values are (the colour bar's label).
    resume
        a partial chart of the same grid (an interrupted run's): its rows are kept, the rest computed.
    timeout
        seconds to reach the Dask scheduler and find a worker there (default
        :data:`orbits.jobs.CONNECT_TIMEOUT`).

    Returns
    -------
    Chart
        ``values[j, i] = task(x[i], y[j])``.

    Raises
    ------
    ModelError
        empty or non-1-D axes; a ``resume`` chart of another grid.
    ClusterError
        the scheduler cannot be reached or has no worker within ``timeout``.
    Interrupted
        Ctrl-C: ``partial`` is the chart of the rows finished.
    """
    check_parallel(workers, scheduler, progress, timeout)
    if not callable(task):
        raise ModelError(f"chart's task must be a callable task(x, y) -> float, got {task!r}")
    (x_name, xs), (y_name, ys) = _axis(x, "x"), _axis(y, "y")
    if x_name == y_name:
        raise ModelError(f"chart's two axes both vary {x_name!r}; give two different names")
    done = {}
    if resume is not None:
        if not isinstance(resume, Chart):
            raise ModelError(f"resume must be an orbits.Chart (a partial one, from an interrupted run), got {resume!r}")
        if (resume.x_name, resume.y_name) != (x_name, y_name) or resume.values.shape != (ys.size, xs.size) or not (
                np.array_equal(resume.xs, xs) and np.array_equal(resume.ys, ys)):
            raise ModelError(f"the chart to resume is of {resume.x_name} × {resume.y_name} on a {resume.values.shape[1]} × "
                             f"{resume.values.shape[0]} grid, not this one ({x_name} × {y_name}, {xs.size} × {ys.size}); "
                             "resume with the same axes")
        done = {j: list(resume.values[j]) for j in resume.rows_done}
    try:
        rows = run_jobs(partial(_row, task, xs), list(ys), workers=workers, scheduler=scheduler, progress=progress,
                        desc=f"{y_name} × {x_name}", unit="row", done=done, timeout=timeout)
    except Interrupted as exc:
        values = np.full((ys.size, xs.size), np.nan)
        for j, row in exc.partial.items():
            values[j] = row
        raise Interrupted(Chart(x_name, y_name, xs, ys, values, label, tuple(sorted(exc.partial))), str(exc)) from None
    return Chart(x_name, y_name, xs, ys, np.array(rows, dtype=float), label)
