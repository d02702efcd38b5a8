"""Census speed: starts per second on the bundled relay loop, serially, on local processes and on a Dask
cluster, beside the same starts run through ``solve_ivp``.

The relay around G(s) = 1/(s+1)³ (``orbits.models.load("relay")``) has one cycle, attracting. The starts
are a Sobol set in a box around it (twice its extent in every state). A census does for each start what
the baseline does (simulate until the returns repeat) and more: the reverse-time run, the transient
near-recurrences, the exact shooting solve and verification with multipliers, deflation on the signature
found. Each figure is the best of two runs (a process pool is started in each; the Dask cluster once, its
workers importing orbits in the first run). The baseline is what a user would write without orbits: for
each start, SciPy's ``solve_ivp`` (DOP853) with a terminal event on y = 0, switching the relay's sign
region by region until the state at a crossing repeats the one a period earlier to 1e-7 (the census's
first-return tolerance); it finds only the attracting cycle, to the accuracy of the integration. Seconds
are per start, so the ratio is the census's starts per second over the baseline's.
"""

from __future__ import annotations

import time

import numpy as np
from common import Row
from scipy.integrate import solve_ivp

import orbits
from orbits.models import load
from orbits.models.lure import Plant

N_STARTS = 128
RTOL = 1e-7  # the first-return tolerance, the same for both


def settle_relay_ivp(A: np.ndarray, B: np.ndarray, C: np.ndarray, d: float, x0: np.ndarray, *,
                     t_max: float = 4000.0, rtol: float = 1e-10) -> tuple[float, np.ndarray]:
    """The baseline for one start: (period, state at a downward crossing of y = 0) once the returns repeat."""
    x = np.asarray(x0, float)
    u = -d if C @ x > 0 else d  # y > 0: mode plus, u = −d, y falls to the switch
    t, crossings = 0.0, []
    while t < t_max:
        def cross(_, x):
            return C @ x
        cross.terminal, cross.direction = True, (-1 if u < 0 else 1)
        r = solve_ivp(lambda _, x, u=u: A @ x + B * u, (t, t_max), x, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                      events=cross)
        if not r.t_events[0].size:
            break
        t, x, u = float(r.t_events[0][0]), r.y_events[0][0], -u
        crossings.append((t, x, u))
        if len(crossings) >= 3:
            t_old, x_old, u_old = crossings[-3]
            if u_old == u and np.max(np.abs(x - x_old)) <= RTOL * max(1.0, float(np.max(np.abs(x)))):
                return t - t_old, x
    raise RuntimeError(f"the baseline did not settle from {x0} within t = {t_max}")


def _box(orbit: orbits.Orbit, n: int) -> orbits.Box:
    """A box centred on the origin, twice the cycle's extent in every state."""
    _, X = orbit.sample(400)
    half = 2.0 * np.max(np.abs(X), axis=0)
    return orbits.Box(tuple(-half), tuple(half), n, seed=1)


def _timed(fn, repeat: int = 2) -> tuple[float, object]:
    """Best wall time over ``repeat`` calls of fn(), and the last result."""
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run() -> list[Row]:
    bundled = load("relay")
    system = bundled.build()
    orbit = orbits.find_orbit(system, x0=bundled.x0, mode=bundled.mode)
    box = _box(orbit, N_STARTS)
    starts = box.points()

    # the baseline, with the plant matrices the loop is built from (controllable canonical form)
    plant = Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0])
    d = float(system.param_dict(system.param_values())["d"])
    seconds, periods = _timed(lambda: [settle_relay_ivp(plant.A, plant.B, plant.C, d, x)[0] for x in starts])
    baseline = seconds / N_STARTS
    ivp_error = float(np.max(np.abs(np.array(periods) - orbit.period)))
    base_name = f"solve_ivp + events, region by region until the returns repeat ({1 / baseline:.0f} starts/s)"

    def census(**kw):
        return orbits.census(system, box, progress=False, **kw)

    census(workers=1)  # builds and caches the Functions in this process
    cases = [("serial", dict(workers=1)), ("serial, forward only", dict(workers=1, reverse=False, deflation=False)),
             ("2 processes", dict(workers=2))]
    rows = []
    for label, kw in cases:
        seconds, c = _timed(lambda kw=kw: census(**kw))
        rows.append(_row(label, seconds, c, baseline, base_name, orbit, ivp_error))

    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        seconds, c = _timed(lambda: census(scheduler=cluster.scheduler_address))
    rows.append(_row("Dask, 2 workers x 1 thread", seconds, c, baseline, base_name, orbit, ivp_error))
    return rows


def _row(label: str, seconds: float, c: orbits.Census, baseline: float, base_name: str, orbit: orbits.Orbit,
         ivp_error: float) -> Row:
    n = len(c.outcomes)
    assert len(c.cycles) == 1 and c.cycles[0].is_stable and abs(c.cycles[0].period - orbit.period) < 1e-9, c.summary()
    assert c.basin_fractions.get("cycle 0") == 1.0, c.basin_fractions
    return Row(f"census relay loop, {n} starts: {label}", seconds / n, baseline, base_name,
               target=1e-3 if "processes" in label else None,
               note=f"{n / seconds:.0f} starts/s; 1 stable cycle, residual {c.cycles[0].residual:.1e}, sources "
               f"{', '.join(c.sources[0])}; baseline period error {ivp_error:.1e}")
