"""Ruderman's relay-perturbed integral loop one order higher: a mass with Coulomb friction under PI²D control.

    y'''' + a3 y''' + a2 y'' + a1 y' + a0 y = −γ sign(y'''),      sign set-valued at 0 (Filippov),

the direct extension of eq. (1) of the paper, in the state x = (x1, x2, x3, x4) = (y, y', y'', y'''):
x4 is the velocity, x3 the displacement, x2 and x1 its single and double integrals.

Modes ``plus`` (x4 > 0: the relay gives −γ) and ``minus`` (x4 < 0: +γ) meet on x4 = 0; the stiction
mode ``stick`` and its events come from :meth:`orbits.HybridSystem.add_sliding_mode`. With
s = a2 x3 + a1 x2 + a0 x1 the fields on x4 = 0 give σ± = −s ∓ γ, so the surface attracts where
|s| < γ (the stiction region S0, now a slab in the 3-space x4 = 0) and the equivalent dynamics there are

    x1' = x2,   x2' = x3,   x3' = 0,   x4' = 0:

the displacement x3 is frozen while its integrals keep integrating, x2(t) = x2e + x3e t and
x1(t) = x1e + x2e t + x3e t²/2. So s(t) is quadratic in t, and the stick phase ends on s = +γ
(``stick.exit_down``, into ``minus``) or s = −γ (``stick.exit_up``, into ``plus``). Unlike order three
(eq. 26, where the exit is fixed by x2 alone) the exit state depends on the whole entry state.

The slip modes are linear about the equilibria x = (∓γ/a0, 0, 0, 0) of ``plus``/``minus``. The system is
odd: x ↦ −x exchanges ``plus`` and ``minus`` and maps S0 onto itself.
"""

from __future__ import annotations

import numpy as np

from orbits import HybridSystem

PARAMETER_SETS_4 = {
    # (s + 0.2)(s + 0.5)(s + 0.8)(s + 1): four real roots
    "real": dict(a3=2.5, a2=2.16, a1=0.74, a0=0.08, gamma=1.0),
    # (s² + 0.32 s + 0.64)(s + 2)(s + 3): a lightly damped complex pair (ω0 = 0.8, δ = 0.2) dominates
    "pair": dict(a3=5.32, a2=8.24, a1=5.12, a0=3.84, gamma=1.0),
    # (s + 0.3)(s + 0.5)(s² + 1.2 s + 4): a real pair dominates, the complex pair (ω0 = 2, δ = 0.3) is fast
    "real pair": dict(a3=2.0, a2=5.11, a1=3.38, a0=0.6, gamma=1.0),
}
"""Three placements of the roots of s⁴ + a3 s³ + a2 s² + a1 s + a0, each Hurwitz (see :func:`hurwitz`)."""


def ruderman4(a3: float = 2.5, a2: float = 2.16, a1: float = 0.74, a0: float = 0.08, gamma: float = 1.0,
              name: str = "ruderman4") -> HybridSystem:
    """The relay-perturbed fourth-order system with its Filippov stiction mode ``stick`` on x4 = 0."""
    sys = HybridSystem(("x1", "x2", "x3", "x4"), {"a3": a3, "a2": a2, "a1": a1, "a0": a0, "gamma": gamma}, name=name)
    x1, x2, x3, x4 = sys.states
    p = sys.params
    linear = -p.a0 * x1 - p.a1 * x2 - p.a2 * x3 - p.a3 * x4
    sys.add_mode("plus", [x2, x3, x4, linear - p.gamma], region=x4)  # regions (>= 0) for orbits.census and mode_at
    sys.add_mode("minus", [x2, x3, x4, linear + p.gamma], region=-x4)
    sys.add_sliding_mode("stick", x4, below="minus", above="plus")
    return sys


def stiction_function(x, a3: float, a2: float, a1: float, a0: float, gamma: float) -> float:
    """s = a2 x3 + a1 x2 + a0 x1: the relay holds the mass at rest on x4 = 0 while |s| < γ."""
    return a2 * x[2] + a1 * x[1] + a0 * x[0]


def initial_mode(x0, a3: float, a2: float, a1: float, a0: float, gamma: float) -> str:
    """The mode a state starts in: by the sign of x4, and on x4 = 0 inside S0 the stiction mode,
    outside it the side the field points into."""
    if x0[3] > 0:
        return "plus"
    if x0[3] < 0:
        return "minus"
    s = stiction_function(x0, a3, a2, a1, a0, gamma)
    if abs(s) < gamma:
        return "stick"
    return "minus" if s > 0 else "plus"


def hurwitz(a3: float, a2: float, a1: float, a0: float) -> bool:
    """Routh–Hurwitz for s⁴ + a3 s³ + a2 s² + a1 s + a0: all coefficients positive, a3 a2 > a1 and
    a3 a2 a1 > a1² + a3² a0."""
    return min(a3, a2, a1, a0) > 0 and a3 * a2 > a1 and a3 * a2 * a1 > a1 * a1 + a3 * a3 * a0


def roots(a3: float, a2: float, a1: float, a0: float) -> np.ndarray:
    """The roots of s⁴ + a3 s³ + a2 s² + a1 s + a0, slowest first."""
    r = np.roots([1.0, a3, a2, a1, a0])
    return r[np.argsort(-r.real)]
