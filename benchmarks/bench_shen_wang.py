"""Shen & Wang: the critical dead-zone, by continuation beside the brute-force route.

Brute force (what the paper did, and what a user would script): simulate the servo with
``solve_ivp`` and event location from rest with zero error, decide whether it keeps hunting, and
bisect η on that. Ours: the grazing of the stop event located by continuation in η (η_cr at one
ramp rate), and the codim-2 grazing curve corrected onto 200 ramp rates (the whole curve).
"""

from __future__ import annotations

import time

import numpy as np
from common import Row
from scipy.integrate import solve_ivp

from orbits.studies import shen_wang as study

P = dict(Ti=2.5, Td=1.0, Kv=1.0, beta=1.0, delta=1.0)


def hunts_solve_ivp(alpha: float, eta: float, cycles: int = 12) -> bool:
    """solve_ivp simulation from rest with zero error: does the output keep stopping and breaking away?"""
    Ti, Td, Kv, beta, delta = (P[k] for k in ("Ti", "Td", "Kv", "beta", "delta"))
    K = Kv + Td

    def dz(e):
        return e - eta if e > eta else e + eta if e < -eta else 0.0

    def Q(x):
        return K * x[1] + x[0] + x[2] - Kv * alpha

    e, W, stops = 0.0, 0.0, 0
    while stops < cycles:
        # rest: e grows at rate alpha, W integrates; breakaway when Q = beta + delta
        def rest(t, x):
            return [alpha, 0.0, dz(x[0]) / Ti]

        def breakaway(t, x):
            return Q([x[0], alpha, x[2]]) - beta - delta
        breakaway.terminal, breakaway.direction = True, 1
        r = solve_ivp(rest, (0, 1e4), [e, alpha, W], events=breakaway, rtol=1e-10, atol=1e-12, max_step=1.0)
        if not r.t_events[0].size:
            return False
        x = r.y_events[0][0]

        def slip(t, x):
            return [x[1], -(Q(x) - beta), dz(x[0]) / Ti]

        def stop(t, x):
            return x[1] - alpha
        stop.terminal, stop.direction = True, 1
        r = solve_ivp(slip, (0, 200.0), x, events=stop, rtol=1e-10, atol=1e-12, max_step=0.5)
        if not r.t_events[0].size:
            return False  # slips on for ever: the output follows the ramp, no hunting
        e, _, W = r.y_events[0][0]
        stops += 1
    return True


def brute_eta_cr(alpha: float, tol: float = 1e-6) -> float:
    lo, hi = 0.0, 1.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if hunts_solve_ivp(alpha, mid) else (lo, mid)
    return 0.5 * (lo + hi)


def run() -> list[Row]:
    alpha = 0.05
    study.hunting(alpha, 0.01)  # build and cache the Functions
    study.grazing_of_stop(study.hunting(alpha, 0.01))
    t0 = time.perf_counter()
    n = 5
    for _ in range(n):
        ours_value = study.grazing_of_stop(study.hunting(alpha, 0.01)).value
    ours = (time.perf_counter() - t0) / n
    t0 = time.perf_counter()
    brute_value = brute_eta_cr(alpha)
    brute = time.perf_counter() - t0
    rows = [Row("Shen & Wang: eta_cr at one ramp rate", ours, brute, "solve_ivp simulation + bisection in eta (to 1e-6)",
                target=0.02, note=f"ours eta_cr = {ours_value:.12f}, brute force {brute_value:.7f}")]

    alphas = np.linspace(0.005, 0.105, 200)
    t0 = time.perf_counter()
    cc = study.critical_curve()
    curve = study.eta_critical_at(cc, alphas)
    ours_curve = time.perf_counter() - t0
    sample = alphas[::40]
    t0 = time.perf_counter()
    brute_sample = [brute_eta_cr(a, tol=1e-4) for a in sample]
    brute_curve = (time.perf_counter() - t0) / len(sample) * len(alphas)
    gap = np.nanmax(np.abs(np.array(brute_sample) - curve[::40]))
    rows.append(Row("Shen & Wang: eta_cr curve at 200 ramp rates", ours_curve, brute_curve,
                    f"brute force at {len(sample)} rates (to 1e-4), scaled to 200", target=200 * 0.5e-3,
                    note=f"{np.isfinite(curve).sum()} of 200 values; brute force differs by up to {gap:.2g} "
                    "(a basin edge, not existence)"))
    return rows
