"""Ruderman: third-order integral control with a Coulomb relay (Commun. Nonlinear Sci. Numer. Simul.).

    y''' + a y'' + b y' + c y = −γ sign(y''),      sign set-valued at 0 (Filippov),

in the state x = (x1, x2, x3) = (y, y', y''), eq. (4)–(5). Units are the paper's: all parameters
normalised by the moving mass; y is the integral of the displacement error, x2 the displacement.

Modes ``plus`` (x3 > 0: the relay gives −γ) and ``minus`` (x3 < 0: +γ) meet on x3 = 0; the sliding
(stiction) mode ``stick`` and its events are built by :meth:`orbits.HybridSystem.add_sliding_mode`
from those two fields alone: it slides where |b x2 + c x1| < γ (Theorem 2, the region S0 of
eq. 20) with the equivalent dynamics x1' = x2, x2' = 0, x3' = 0 (eq. 25), and leaves S0 on the
lines b x2 + c x1 = ±γ.
"""

from __future__ import annotations

import numpy as np

from orbits import HybridSystem

PARAMETER_SETS = {
    1: dict(a=1.5, b=0.66, c=0.08, gamma=1.0),       # three real roots −0.2, −0.5, −0.8 (section 3.1)
    2: dict(a=6.4, b=3.0, c=4.0, gamma=1.0),         # one real and a dominant complex pair (3.2)
    3: dict(a=1.135, b=4.187, c=0.8, gamma=1.0),     # dominant real root (3.2)
    4: dict(a=10.0, b=1040.0, c=8000.0, gamma=100.0),  # lightly damped complex pair (3.3)
}

INITIAL_CONDITIONS = {
    1: [(0.0, 0.5, 0.0), (12.5, 0.5, 0.0), (0.0, 1.5152, 0.0), (0.0, 2.5, 0.0), (12.5, 2.5, 0.0), (6.25, 2.5, -4.5)],
    2: [(0.0, 0.2, 0.0), (0.0, 0.4, 0.0)],
    3: [(0.0, 0.3, 0.0), (1.0, 0.3, 0.0)],
    4: [(0.0, 0.05, 0.0), (0.0, 0.5, 0.0)],  # section 3.3 gives none; C1 = C3 = 0 as in its typical case
}
"""Table 1 (set 1) and section 3 (sets 2, 3); for set 4 the paper gives no values and these are ours."""


def ruderman(a: float = 1.5, b: float = 0.66, c: float = 0.08, gamma: float = 1.0, name: str = "ruderman") -> HybridSystem:
    """The relay-perturbed third-order system with its Filippov stiction mode ``stick``."""
    sys = HybridSystem(("x1", "x2", "x3"), {"a": a, "b": b, "c": c, "gamma": gamma}, name=name)
    x1, x2, x3 = sys.states
    p = sys.params
    linear = -p.c * x1 - p.b * x2 - p.a * x3
    sys.add_mode("plus", [x2, x3, linear - p.gamma], region=x3)  # regions (>= 0) for orbits.census and mode_at
    sys.add_mode("minus", [x2, x3, linear + p.gamma], region=-x3)
    sys.add_sliding_mode("stick", x3, below="minus", above="plus")
    return sys


def initial_mode(x0, a: float, b: float, c: float, gamma: float) -> str:
    """The mode a state starts in: by the sign of x3, and on x3 = 0 inside S0 the stiction mode,
    outside it the side the field points into."""
    x1, x2, x3 = x0
    if x3 > 0:
        return "plus"
    if x3 < 0:
        return "minus"
    s = b * x2 + c * x1
    if abs(s) < gamma:
        return "stick"
    return "minus" if s > 0 else "plus"


def stiction_lines(x2: np.ndarray, b: float, c: float, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """x1 on the two lines b x2 + c x1 = ±γ that bound S0 in the (x2, x1) plane."""
    return (gamma - b * x2) / c, (-gamma - b * x2) / c


_SHARED: dict = {}


def stick_slip_ratio(b: float, c: float, a: float = 1.5, gamma: float = 1.0) -> float:
    """ρ = x2 at the next entry into S0 divided by x2 when the last stick phase ended (NaN if the motion does
    not stick again). A stick phase ends on b x2 + c x1 = ±γ at a state fixed by x2 alone (eq. 26) and the
    slip after it is linear about (±γ/c, 0, 0), so ρ is the same for every stick–slip cycle: the successive
    |x2| at entry shrink by |ρ|. A module-level function of two numbers, so that grid charts can farm it
    out to worker processes."""
    import orbits

    if "system" not in _SHARED:
        _SHARED["system"] = ruderman()
    system = _SHARED["system"]
    params = {"a": a, "b": b, "c": c, "gamma": gamma}
    slowest = min(np.abs(np.roots([1.0, a, b, c]).real))
    x2 = 1e-3 * gamma / b  # small: the next entry lands in S0 whenever it can (the landing is linear in x2)
    x0 = [(gamma - b * x2) / c, x2, 0.0]  # leaving S0 on the line b x2 + c x1 = γ, into x3 < 0
    sim = orbits.simulate(system, x0, "minus", 30.0 / slowest, params, until=lambda e: True)
    if not sim.crossings or sim.crossings[0].to != "stick" or abs(sim.crossings[0].state[1]) < 1e-9 * x2:
        return float("nan")  # no further stick phase (what remains at 1e-9 is rounding at the equilibrium)
    return float(sim.crossings[0].state[1] / x2)
