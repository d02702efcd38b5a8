"""Test systems for the census (issue 14), built with the public orbits API only.

Each has an answer computed independently of the solver in ``tests/test_census.py``:

- :func:`sliding_relay`: a third-order relay loop with a Filippov sliding mode whose attracting cycle has
  28 segments per period, 14 of them sliding;
- :func:`lienard`: planar continuous piecewise-linear Liénard systems x1' = x2 − F(x1), x2' = −x1 with F odd
  and piecewise linear; :func:`focus_band` (stable focus inside |x1| < 1, unstable outside: one repelling
  cycle) and :func:`nested_bands` (stable, unstable, stable: a stable equilibrium, an unstable cycle and a
  stable cycle);
- :func:`focus_band` with ``stable_z=True``: the same times a decoupled z' = −z, a saddle cycle;
- :func:`chua`: Chua's piecewise-linear circuit, the double scroll (bounded and chaotic);
- :func:`relay_centre`: x'' = −d sign(x), a centre (every orbit periodic);
- :func:`saturated_loop`: y'' + 2y' + y = −sat(k y), globally asymptotically stable (no cycle anywhere).
"""

from __future__ import annotations

import numpy as np

import orbits
from orbits.models.lure import Plant, relay_loop

# ---------------------------------------------------------------- 1. relay loop with a 28-segment cycle
RELAY_NUM = (1.0, -0.12, 0.04)
"""Zeros s² − 0.12 s + 0.04: ω_z = 0.2, ζ_z = −0.3 (non-minimum phase, so the sliding motion spirals out)."""
RELAY_DEN = tuple(np.polymul([1.0, 0.3], [1.0, 0.4, 100.0]))
"""Poles −0.3 and the lightly damped pair s² + 0.4 s + 100 (ω = 10, ζ = 0.02)."""
RELAY_D = 1.0
RELAY_X0 = (0.3, 0.3, 0.3)
"""A start (y = C x0 = 0.276 > 0, mode ``plus``) from which the motion settles onto the 28-segment cycle."""


def companion(num, den) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The controllable canonical realisation (A, B, C) of num(s)/den(s), den monic, deg num < deg den."""
    den = np.asarray(den, dtype=float)
    n = den.size - 1
    num = np.concatenate([np.zeros(n - len(num)), np.asarray(num, dtype=float)])
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros(n)
    B[0] = 1.0
    return A, B, num.copy()


def relay_plant() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, C) of the relay loop's plant G(s) = (s² − 0.12 s + 0.04) / ((s + 0.3)(s² + 0.4 s + 100)); C B = 1."""
    return companion(RELAY_NUM, RELAY_DEN)


def sliding_relay() -> orbits.HybridSystem:
    """ẋ = A x + B u, y = C x, u = −d sign(y) with the sliding mode ``slide`` on y = 0 (modes plus, minus)."""
    A, B, C = relay_plant()
    return relay_loop(Plant(A, B, C), d=RELAY_D, name="relay28")


# ---------------------------------------------------------------- 2-4. Liénard bands
FOCUS_BAND = dict(slopes=(0.4, -0.4), breaks=(1.0,))
"""F(x) = 0.4 x for |x| ≤ 1, 0.8 − 0.4 x beyond: a stable focus inside (trace −0.4), an unstable one outside."""
NESTED_BANDS = dict(slopes=(0.5, -1.0, 0.5), breaks=(1.0, 3.0))
"""F' = 0.5 on |x| < 1, −1 on 1 < |x| < 3, 0.5 beyond: stable equilibrium, unstable cycle, stable cycle."""


def lienard_F(x: float, slopes, breaks) -> float:
    """The odd continuous piecewise-linear F with F'(x) = slopes[i] between breaks[i−1] and breaks[i] (|x|)."""
    s = abs(x)
    value, lo = 0.0, 0.0
    for k, hi in zip(slopes, list(breaks) + [np.inf]):
        value += k * (min(s, hi) - lo)
        if s <= hi:
            break
        lo = hi
    return float(np.sign(x) * value)


def band_names(bands: int) -> list[str]:
    """Mode names from the left to the right: ("left", "middle", "right") for three bands,
    ("outer_left", "left", "middle", "right", "outer_right") for five."""
    if bands == 3:
        return ["left", "middle", "right"]
    if bands == 5:
        return ["outer_left", "left", "middle", "right", "outer_right"]
    return [f"band{i}" for i in range(bands)]


def lienard(slopes, breaks, *, stable_z: bool = False, name: str = "lienard") -> orbits.HybridSystem:
    """x1' = x2 − F(x1), x2' = −x1 (and z' = −z with ``stable_z``), one affine mode per band of F.

    Band edges at ±breaks; event ``up{j}`` / ``down{j}`` when x1 rises / falls through edge j (edges
    numbered from the left). Each mode declares its band as its region. The field is continuous, so
    every crossing is transversal away from the points where x1' = 0 and no sliding occurs.
    """
    states = ("x1", "x2", "z") if stable_z else ("x1", "x2")
    s = orbits.HybridSystem(states, name=name)
    x1, x2 = s.states[0], s.states[1]
    edges = [-b for b in reversed(breaks)] + list(breaks)
    names = band_names(len(edges) + 1)
    for i, mode in enumerate(names):
        lo = edges[i - 1] if i > 0 else -np.inf
        hi = edges[i] if i < len(edges) else np.inf
        anchor = lo if np.isfinite(lo) and lo >= 0 else (hi if np.isfinite(hi) and hi <= 0 else 0.0)
        slope = slopes[_band_index(i, len(breaks))]
        F = lienard_F(anchor, slopes, breaks) + slope * (x1 - anchor)
        rhs = [x2 - F, -x1] + ([-s.states[2]] if stable_z else [])
        region = ([x1 - lo] if np.isfinite(lo) else []) + ([hi - x1] if np.isfinite(hi) else [])
        s.add_mode(mode, rhs, region=region)
    for j, c in enumerate(edges):
        s.add_event(f"up{j}", x1 - c, +1)
        s.add_event(f"down{j}", x1 - c, -1)
        s.add_transition(names[j], f"up{j}", names[j + 1])
        s.add_transition(names[j + 1], f"down{j}", names[j])
    return s


def _band_index(i: int, m: int) -> int:
    """Slope index of band i of 2m + 1 (the middle band is slope 0, then outwards)."""
    return abs(i - m)


def focus_band(stable_z: bool = False) -> orbits.HybridSystem:
    """Stable focus for |x1| < 1, unstable outside (:data:`FOCUS_BAND`); with ``stable_z`` also z' = −z."""
    return lienard(**FOCUS_BAND, stable_z=stable_z, name="saddle_band" if stable_z else "focus_band")


def nested_bands() -> orbits.HybridSystem:
    """Stable, unstable, stable focus bands (:data:`NESTED_BANDS`): a bistable planar system."""
    return lienard(**NESTED_BANDS, name="nested_bands")


# ---------------------------------------------------------------- 5. Chua's circuit
CHUA = dict(alpha=15.6, beta=28.0, m0=-8.0 / 7.0, m1=-5.0 / 7.0)
"""The classic double-scroll parameters (dimensionless Chua circuit)."""
CHUA_X0 = (0.7, 0.0, 0.0)


def chua_field(x, alpha=CHUA["alpha"], beta=CHUA["beta"], m0=CHUA["m0"], m1=CHUA["m1"]) -> np.ndarray:
    """The right-hand side of Chua's circuit in NumPy (for the reference)."""
    X, Y, Z = x
    h = m1 * X + 0.5 * (m0 - m1) * (abs(X + 1.0) - abs(X - 1.0))
    return np.array([alpha * (Y - X - h), X - Y + Z, -beta * Y])


def chua() -> orbits.HybridSystem:
    """x' = α (y − x − h(x)), y' = x − y + z, z' = −β y, h(x) = m1 x + (m0 − m1) sat(x); modes left, middle, right."""
    s = orbits.HybridSystem(("x", "y", "z"), dict(CHUA), name="chua")
    x, y, z = s.states
    p = s.params
    for mode, h, region in (("left", p.m1 * x - (p.m0 - p.m1), [-1 - x]),
                            ("middle", p.m0 * x, [1 - x, x + 1]),
                            ("right", p.m1 * x + (p.m0 - p.m1), [x - 1])):
        s.add_mode(mode, [p.alpha * (y - x - h), x - y + z, -p.beta * y], region=region)
    s.add_event("up_left", x + 1, +1)
    s.add_event("down_left", x + 1, -1)
    s.add_event("up_right", x - 1, +1)
    s.add_event("down_right", x - 1, -1)
    s.add_transition("left", "up_left", "middle")
    s.add_transition("middle", "down_left", "left")
    s.add_transition("middle", "up_right", "right")
    s.add_transition("right", "down_right", "middle")
    return s


# ---------------------------------------------------------------- 6. a centre
def relay_centre(d: float = 1.0) -> orbits.HybridSystem:
    """x1' = x2, x2' = −d sign(x1): every orbit is periodic, period 4 √(2A/d) from x1(0) = A, x2(0) = 0."""
    s = orbits.HybridSystem(("x1", "x2"), {"d": d}, name="relay_centre")
    x1, x2 = s.states
    s.add_mode("plus", [x2, -s.params.d], region=[x1])
    s.add_mode("minus", [x2, s.params.d], region=[-x1])
    s.add_event("down", x1, -1)
    s.add_event("up", x1, +1)
    s.add_transition("plus", "down", "minus")
    s.add_transition("minus", "up", "plus")
    return s


# ---------------------------------------------------------------- 7. no cycle anywhere
SATURATED = dict(k=4.0, limit=0.5)


def saturated_loop(k: float = SATURATED["k"], limit: float = SATURATED["limit"]) -> orbits.HybridSystem:
    """y'' + 2 y' + y = −sat_L(k y) (plant 1/(s + 1)²): modes low, linear, high at k y = ∓L.

    By the circle criterion (min Re G(jω) = −1/8 > −1/k for k < 8) the origin attracts every start: no cycle.
    """
    s = orbits.HybridSystem(("y", "v"), {"k": k, "limit": limit}, name="saturated")
    y, v = s.states
    p = s.params
    edge = p.limit / p.k
    s.add_mode("low", [v, -y - 2 * v + p.limit], region=[-edge - y])
    s.add_mode("linear", [v, -y - 2 * v - p.k * y], region=[edge - y, y + edge])
    s.add_mode("high", [v, -y - 2 * v - p.limit], region=[y - edge])
    s.add_event("up_low", y + edge, +1)
    s.add_event("down_low", y + edge, -1)
    s.add_event("up_high", y - edge, +1)
    s.add_event("down_high", y - edge, -1)
    s.add_transition("low", "up_low", "linear")
    s.add_transition("linear", "down_low", "low")
    s.add_transition("linear", "up_high", "high")
    s.add_transition("high", "down_high", "linear")
    return s
