"""Test functions of multipliers and guards: the numerical pieces behind :mod:`orbits.events`.

``multiplier_tests`` gives the period-doubling and Neimark–Sacker functions Π (1 + μ_i) and
Π_{i<j} (μ_i μ_j − 1) of the non-trivial multipliers; Neimark–Sacker's product also vanishes at
neutral saddles (real μ_i μ_j = 1), which ``is_neimark_sacker`` tells apart. ``interior_maximum``
finds the largest interior maximum of a guard along a segment from samples of h and ḣ.
"""

from __future__ import annotations

import numpy as np


def multiplier_tests(mu: np.ndarray) -> dict[str, float]:
    """Period-doubling and Neimark–Sacker test functions from the non-trivial multipliers."""
    mu = np.asarray(mu, dtype=complex)
    out = {"period_doubling": float(np.prod(1.0 + mu).real)}
    if mu.size >= 2:
        i, j = np.triu_indices(mu.size, 1)
        out["neimark_sacker"] = float(np.prod(mu[i] * mu[j] - 1.0).real)
    return out


def is_neimark_sacker(mu: np.ndarray, tol: float = 1e-6) -> bool:
    """True when a complex pair sits on the unit circle (not a neutral saddle)."""
    mu = np.asarray(mu, dtype=complex)
    return bool(np.any((np.abs(mu.imag) > tol) & (np.abs(np.abs(mu) - 1.0) < 1e-4)))


def interior_maximum(h: np.ndarray, hd: np.ndarray, t: np.ndarray, direction: int) -> tuple[float, float]:
    """The largest interior local maximum of d·h(t) (d = direction, or the sign that makes the
    guard's samples negative when d = 0) from samples of h and ḣ at times t, by the cubic Hermite
    interpolant on the interval where d·ḣ changes from + to −; (value, time), or (−inf, nan)."""
    d = direction if direction != 0 else (-1.0 if np.median(h) > 0 else 1.0)
    g, gd = d * h, d * hd
    best, where = -np.inf, np.nan
    # A maximum needs d·ḣ clearly positive before it: a guard leaving zero tangentially at the start
    # (after a sliding exit) has ḣ = 0 there up to rounding, which is no maximum.
    rising = gd > 1e-9 * max(float(np.max(np.abs(gd))), 1e-300)
    for j in np.flatnonzero(rising[:-1] & (gd[1:] <= 0)):
        dt = t[j + 1] - t[j]
        h0, h1, d0, d1 = g[j], g[j + 1], gd[j] * dt, gd[j + 1] * dt
        a2, a3 = -3 * h0 - 2 * d0 + 3 * h1 - d1, 2 * h0 + d0 - 2 * h1 + d1
        roots = np.roots([3 * a3, 2 * a2, d0]) if abs(a3) > 1e-14 * (abs(a2) + abs(d0)) else np.array([-d0 / (2 * a2)])
        for s in roots[np.isreal(roots)].real:
            if 0.0 <= s <= 1.0:
                value = h0 + s * (d0 + s * (a2 + s * a3))
                if value > best:
                    best, where = float(value), float(t[j] + s * dt)
    return best, where
