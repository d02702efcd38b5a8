"""Lur'e systems: a linear plant in negative feedback with a static piecewise-linear element.

    ẋ = A x + B u,    y = C x,    u = −N(y),

with N one of: an ideal relay N = d sign(y); a relay with hysteresis (switches to +d when y rises
through +ε, to −d when it falls through −ε); a dead-zone; a saturation; or the general element of
Shen & Wang, eq. (1): N(y) = k_i + γ_i y on the i-th interval c_{i−1} ≤ y ≤ c_i.

Each interval is a mode with the affine field f_i = A x − B (k_i + γ_i C x); neighbouring modes meet on
the surface y = c_i. Where N jumps there and the plant has relative degree one (C B ≠ 0), the
surface can attract from both sides and the builder adds the Filippov sliding mode with
:meth:`orbits.HybridSystem.add_sliding_mode`; elsewhere the motion simply crosses.

Units follow the plant: t in the plant's time unit, y and u in its output and input units.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy import signal

from orbits import HybridSystem, ModelError

Value = float | str | Callable


@dataclass(frozen=True)
class Plant:
    """A single-input single-output linear plant ẋ = A x + B u, y = C x."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray

    def __post_init__(self):
        A = np.atleast_2d(np.asarray(self.A, dtype=float))
        B = np.asarray(self.B, dtype=float).reshape(-1)
        C = np.asarray(self.C, dtype=float).reshape(-1)
        n = A.shape[0]
        if A.shape != (n, n) or B.size != n or C.size != n:
            raise ModelError(f"plant matrices do not fit: A is {A.shape}, B has {B.size} entries, C has {C.size}")
        if not (np.all(np.isfinite(A)) and np.all(np.isfinite(B)) and np.all(np.isfinite(C))):
            raise ModelError("plant matrices must be finite")
        object.__setattr__(self, "A", A)
        object.__setattr__(self, "B", B)
        object.__setattr__(self, "C", C)

    @classmethod
    def from_transfer_function(cls, num: Sequence[float], den: Sequence[float]) -> Plant:
        """The controllable canonical realisation of G(s) = num(s)/den(s) (strictly proper)."""
        if len(np.trim_zeros(np.atleast_1d(num), "f")) >= len(np.trim_zeros(np.atleast_1d(den), "f")):
            raise ModelError("the transfer function must be strictly proper (degree of num < degree of den)")
        A, B, C, D = signal.tf2ss(num, den)
        return cls(A, B, C)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    @property
    def relative_degree_one(self) -> bool:
        return abs(float(self.C @ self.B)) > 1e-12


def pwl_loop(plant: Plant, breakpoints: Sequence[Value], gains: Sequence[Value], offsets: Sequence[Value], *,
             params: dict[str, float] | None = None, regions: Sequence[str] | None = None,
             name: str = "lure") -> HybridSystem:
    """The loop with the general piecewise-linear element N(y) = offsets[i] + gains[i] y.

    ``breakpoints`` c_1 < … < c_{I−1} separate I intervals. Each entry of the three lists is a
    number, the name of a parameter in ``params``, or a callable taking ``system.params`` and
    returning an expression (``lambda p: -p.d``).
    """
    I = len(breakpoints) + 1
    if len(gains) != I or len(offsets) != I:
        raise ModelError(f"{len(breakpoints)} breakpoints need {I} gains and {I} offsets; got {len(gains)} and {len(offsets)}")
    regions = list(regions) if regions is not None else [f"r{i}" for i in range(I)]
    if len(regions) != I:
        raise ModelError(f"{I} intervals need {I} region names, got {len(regions)}")
    states = [f"x{i + 1}" for i in range(plant.n)]
    sys = HybridSystem(states, params or {}, name=name)
    x = sys.x
    y = ca.mtimes(ca.DM(plant.C).T, x)
    value = _resolver(sys)
    c = [value(v) for v in breakpoints]
    k = [value(v) for v in offsets]
    g = [value(v) for v in gains]
    for i in range(I):
        region = ([y - c[i - 1]] if i > 0 else []) + ([c[i] - y] if i < I - 1 else [])
        sys.add_mode(regions[i], ca.mtimes(ca.DM(plant.A), x) - ca.DM(plant.B) * (k[i] + g[i] * y), region=region or None)
    level = ca.Function("level", [sys.p], [ca.vertcat(*[(k[i] + g[i] * c[i - 1]) - (k[i - 1] + g[i - 1] * c[i - 1])
                                                            for i in range(1, I)] or [0])])
    jumps = np.array(level(sys.param_values())).ravel()
    for i in range(1, I):
        below, above, h = regions[i - 1], regions[i], y - c[i - 1]
        if plant.relative_degree_one and abs(jumps[i - 1]) > 0:
            sys.add_sliding_mode("slide" if I == 2 else f"slide{i}", h, below, above)
        else:
            up, down = ("up", "down") if I == 2 else (f"up{i}", f"down{i}")
            sys.add_event(up, h, +1)
            sys.add_event(down, h, -1)
            sys.add_transition(below, up, above)
            sys.add_transition(above, down, below)
    return sys


def relay_loop(plant: Plant, d: float = 1.0, name: str = "relay") -> HybridSystem:
    """The ideal relay, N(y) = d sign(y): modes ``minus`` (y < 0, u = +d) and ``plus`` (y > 0, u = −d),
    and a sliding mode ``slide`` on y = 0 when C B ≠ 0."""
    return pwl_loop(plant, [0.0], [0.0, 0.0], [lambda p: -p.d, "d"], params={"d": d},
                    regions=("minus", "plus"), name=name)


def relay_hysteresis_loop(plant: Plant, d: float = 1.0, eps: float = 0.1, name: str = "relay_hysteresis") -> HybridSystem:
    """The relay with hysteresis: in mode ``plus`` N = +d until y falls through −ε (event ``fall``), in
    mode ``minus`` N = −d until y rises through +ε (event ``rise``)."""
    states = [f"x{i + 1}" for i in range(plant.n)]
    sys = HybridSystem(states, {"d": d, "eps": eps}, name=name)
    x, p = sys.x, sys.params
    y = ca.mtimes(ca.DM(plant.C).T, x)
    Ax = ca.mtimes(ca.DM(plant.A), x)
    sys.add_mode("plus", Ax - ca.DM(plant.B) * p.d, region=y + p.eps)  # the band |y| < ε belongs to both:
    sys.add_mode("minus", Ax + ca.DM(plant.B) * p.d, region=p.eps - y)  # there the relay's memory decides
    sys.add_event("fall", y + p.eps, -1)
    sys.add_event("rise", y - p.eps, +1)
    sys.add_transition("plus", "fall", "minus")
    sys.add_transition("minus", "rise", "plus")
    return sys


def deadzone_loop(plant: Plant, delta: float = 0.5, k: float = 1.0, name: str = "deadzone") -> HybridSystem:
    """The dead-zone N(y) = k (y − δ) for y > δ, 0 for |y| ≤ δ, k (y + δ) for y < −δ."""
    return pwl_loop(plant, [lambda p: -p.delta, "delta"], ["k", 0.0, "k"],
                    [lambda p: p.k * p.delta, 0.0, lambda p: -p.k * p.delta],
                    params={"delta": delta, "k": k}, regions=("below", "dead", "above"), name=name)


def saturation_loop(plant: Plant, limit: float = 1.0, k: float = 1.0, name: str = "saturation") -> HybridSystem:
    """The saturation N(y) = clip(k y, −L, L): modes ``low``, ``linear``, ``high``."""
    return pwl_loop(plant, [lambda p: -p.limit / p.k, lambda p: p.limit / p.k], [0.0, "k", 0.0],
                    [lambda p: -p.limit, 0.0, "limit"], params={"limit": limit, "k": k},
                    regions=("low", "linear", "high"), name=name)


def _resolver(sys: HybridSystem) -> Callable[[Value], ca.SX]:
    def value(v: Value) -> ca.SX:
        if callable(v):
            return ca.SX(v(sys.params))
        if isinstance(v, str):
            return sys.params[v]
        return ca.SX(float(v))
    return value
