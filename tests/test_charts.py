"""Parameter-grid charts: the serial path, local processes and a Dask cluster give the same chart, point
for point; the values are checked against an independent solve_ivp computation."""

from __future__ import annotations

import functools
import socket
import time

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import orbits
from orbits.models.ruderman import stick_slip_ratio

A, GAMMA = 1.5, 1.0


def reference_ratio(b: float, c: float) -> float:
    """ρ by solve_ivp: leave S0 on b x2 + c x1 = γ into x3 < 0 (field x3' = −c x1 − b x2 − a x3 + γ), stop at
    the next upward zero of x3; ρ = x2 there / x2 at the start if the state is inside S0 (|b x2 + c x1| < γ) and
    not at the equilibrium (|x2| below 1e-9 of the start is the rounding left after exponential convergence)."""
    x2 = 1e-3 * GAMMA / b
    x0 = [(GAMMA - b * x2) / c, x2, 0.0]

    def f(t, x):
        return [x[1], x[2], -c * x[0] - b * x[1] - A * x[2] + GAMMA]

    def up(t, x):
        return x[2]

    up.terminal, up.direction = True, 1
    horizon = 30.0 / min(np.abs(np.roots([1.0, A, b, c]).real))
    sol = solve_ivp(f, (0.0, horizon), x0, events=up, rtol=1e-12, atol=1e-15, method="DOP853")
    if not sol.t_events[0].size:
        return np.nan
    x = sol.y_events[0][0]
    return x[1] / x2 if abs(b * x[1] + c * x[0]) < GAMMA and abs(x[1]) >= 1e-9 * x2 else np.nan


def test_chart_values_match_an_independent_integration():
    bs, cs = np.array([0.66, 1.2, 3.0]), np.array([0.08, 0.6, 1.9])
    got = orbits.chart(stick_slip_ratio, ("b", bs), ("c", cs), workers=1).values
    ref = np.array([[reference_ratio(b, c) for b in bs] for c in cs])
    assert np.array_equal(np.isnan(got), np.isnan(ref)), (got, ref)
    assert np.isfinite(ref).sum() >= 3  # the grid has points that stick again and points that do not
    assert np.nanmax(np.abs(got - ref)) < 1e-7


def test_local_processes_equal_serial():
    axes = (("b", np.linspace(0.1, 3.0, 12)), ("c", np.linspace(0.02, 3.0, 9)))
    task = functools.partial(stick_slip_ratio, a=A, gamma=GAMMA)
    serial = orbits.chart(task, *axes, workers=1)
    pooled = orbits.chart(task, *axes, workers=2)
    assert np.array_equal(serial.values, pooled.values, equal_nan=True)


@pytest.mark.slow  # about 40 s: starting a local Dask cluster and 10 000 points twice
def test_a_100_by_100_chart_on_a_dask_cluster_equals_the_serial_run(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    axes = (("b", np.linspace(0.1, 3.0, 100)), ("c", np.linspace(0.02, 3.0, 100)))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        on_dask = orbits.chart(stick_slip_ratio, *axes, scheduler=cluster.scheduler_address, label="ρ")
    serial = orbits.chart(stick_slip_ratio, *axes, workers=1, label="ρ")
    assert on_dask.values.shape == (100, 100)
    assert np.array_equal(on_dask.values, serial.values, equal_nan=True)
    finite = np.isfinite(serial.values)
    assert 1000 < finite.sum() < 9000  # both kinds of point are on the grid
    serial.save(tmp_path / "chart")
    back = orbits.Chart.load(tmp_path / "chart")
    assert np.array_equal(back.values, serial.values, equal_nan=True)


def test_a_scheduler_with_no_workers_is_a_cluster_error_within_the_timeout():
    distributed = pytest.importorskip("dask.distributed")
    from orbits.jobs import run_jobs

    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None) as cluster:
        started = time.perf_counter()
        with pytest.raises(orbits.ClusterError, match="has no workers"):
            run_jobs(abs, [1, 2], scheduler=cluster.scheduler_address, timeout=1.0)
        assert time.perf_counter() - started < 30  # a hang check: the timeout is 1 s


def test_a_listener_that_is_not_dask_is_a_cluster_error_within_the_timeout():
    pytest.importorskip("dask.distributed")
    from orbits.jobs import run_jobs

    with socket.socket() as server:  # accepts connections and never answers
        server.bind(("127.0.0.1", 0))
        server.listen()
        port = server.getsockname()[1]
        started = time.perf_counter()
        with pytest.raises(orbits.ClusterError, match="could not connect"):
            run_jobs(abs, [1, 2], scheduler=f"tcp://127.0.0.1:{port}", timeout=1.0)
        assert time.perf_counter() - started < 30


def test_the_connect_timeout_is_validated():
    from orbits.jobs import run_jobs

    with pytest.raises(orbits.ModelError, match="timeout"):
        run_jobs(abs, [1], scheduler="tcp://127.0.0.1:1", timeout=-1.0)
