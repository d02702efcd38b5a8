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

from .errors import ModelError
from .guess import Guess
from .signature import Signature
from .system import HybridSystem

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
        den = np.trim_zeros(np.atleast_1d(np.asarray(den, float)), "f")
        num = np.trim_zeros(np.atleast_1d(np.asarray(num, float)), "f")
        a = den[1:] / den[0]
        b = np.concatenate([np.zeros(a.size - num.size), num / den[0]])
        # controller canonical form, as scipy.signal.tf2ss gives it (not imported: it costs 0.3 s of start-up)
        A = np.vstack([-a, np.eye(a.size)[:-1]])
        return cls(A, np.eye(a.size)[0], b)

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


# ---------------------------------------------------------------------- describing-function seeds
DF_KINDS = ("relay", "relay_hysteresis", "saturation")
"""The loops :func:`describing_function_seeds` knows: those built by :func:`relay_loop`,
:func:`relay_hysteresis_loop` and :func:`saturation_loop`."""

_DF_DEFAULTS = {"relay": {"d": 1.0}, "relay_hysteresis": {"d": 1.0, "eps": 0.1}, "saturation": {"limit": 1.0, "k": 1.0}}


@dataclass(frozen=True)
class HarmonicBalance:
    """One solution of G(jω) N(A) = −1: frequency ``omega``, amplitude ``amplitude`` of y ≈ A sin ωt,
    the describing function ``gain`` N(A) there (complex for the relay with hysteresis) and the period 2π/ω."""

    kind: str
    omega: float
    amplitude: float
    gain: complex

    @property
    def period(self) -> float:
        return 2.0 * np.pi / self.omega


def describing_function(kind: str, amplitude: float, **params: float) -> complex:
    """N(A) of the element ``kind`` for y = A sin ωt (the fundamental of N(y(t)) over A, as a phasor ratio).

    - ``relay`` (d): 4d/(πA);
    - ``relay_hysteresis`` (d, eps): 4d/(πA) e^{−j asin(ε/A)}, for A > ε;
    - ``saturation`` (limit, k): k for A ≤ a = limit/k, else (2k/π)(asin(a/A) + (a/A) √(1 − (a/A)²)).
    """
    kind = _df_kind(kind)
    p = {**_DF_DEFAULTS[kind], **params}
    A = float(amplitude)
    if not A > 0:
        raise ModelError(f"the describing function needs an amplitude A > 0, got {amplitude!r}")
    if kind == "relay":
        return complex(4.0 * p["d"] / (np.pi * A))
    if kind == "relay_hysteresis":
        if A <= p["eps"]:
            raise ModelError(f"the relay with hysteresis switches only for A > eps = {p['eps']:g}, got A = {A:g}")
        return 4.0 * p["d"] / (np.pi * A) * np.exp(-1j * np.arcsin(p["eps"] / A))
    a = p["limit"] / p["k"]
    if A <= a:
        return complex(p["k"])
    r = a / A
    return complex(2.0 * p["k"] / np.pi * (np.arcsin(r) + r * np.sqrt(1.0 - r * r)))


def harmonic_balance(loop: HybridSystem | Plant, kind: str | None = None, **params: float) -> list[HarmonicBalance]:
    """Every solution of the describing-function equation G(jω) N(A) = −1 of a loop, ω > 0, by frequency.

    ``loop`` is a system built by :func:`relay_loop`, :func:`relay_hysteresis_loop` or
    :func:`saturation_loop` (``kind`` then read from its modes and events, its parameter values used
    unless ``params`` override them), or a :class:`Plant` with ``kind`` and the element's parameters.
    The frequency equation is a polynomial one (Im of n(jω) conj d(jω), G = n/d), so all its roots are
    found, then polished on G(jω) = C (jωI − A)⁻¹ B: the relay's phase crossovers (Im G = 0, Re G < 0),
    the hysteresis relay's crossings of Im G = −πε/(4d), and for the saturation the phase crossovers with
    Re G < −1/k, each giving one amplitude A > limit/k. Stable and unstable intersections alike.
    """
    system, kind, p = _df_loop(loop, kind, params)
    A, B, C = _plant_of(system, kind, p)
    # G(s) = C (sI − A)⁻¹ B = (det(sI − A + B C) − det(sI − A)) / det(sI − A), as scipy.signal.ss2tf computes it
    den = np.poly(A)
    num, den = _trim(np.real(np.poly(A - np.outer(B, C)) - den)), _trim(np.real(den))
    target = -np.pi * p["eps"] / (4.0 * p["d"]) if kind == "relay_hysteresis" else 0.0

    def G(w: float) -> complex:
        return complex(C @ np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B))

    # Im G(jω) = target  ⇔  Im(n(jω) conj d(jω)) − target |d(jω)|² = 0, a real polynomial in ω
    n_j, d_j, d_c = _jw(num, 1), _jw(den, 1), _jw(den, -1)
    poly = np.polysub(np.polymul(n_j, d_c).imag, target * np.polymul(d_j, d_c).real)
    out = []
    scale = max(1.0, float(np.max(np.abs(np.linalg.eigvals(A)))))
    for r in np.roots(_trim(poly)) if np.any(poly) else []:
        if abs(r.imag) > 1e-6 * max(1.0, abs(r)) or r.real <= 1e-9 * scale:
            continue
        w = _polish(lambda w: G(w).imag - target, float(r.real))
        if w is None or abs(np.polyval(den, 1j * w)) <= 1e-12 * np.sum(np.abs(den) * max(1.0, w) ** np.arange(len(den))[::-1]):
            continue  # a pole on the imaginary axis (d(jω) = 0 is a root too), not a crossing
        g = G(w)
        if not np.isfinite(g) or g.real >= 0:
            continue
        if kind == "relay":
            amp = -4.0 * p["d"] * g.real / np.pi
        elif kind == "relay_hysteresis":
            amp = float(np.hypot(4.0 * p["d"] * g.real / np.pi, p["eps"]))
        else:
            if -1.0 / g.real >= p["k"]:
                continue  # needs N(A) > k: the loop's gain is below this crossover's, no oscillation here
            amp = _saturation_amplitude(-1.0 / g.real, p["limit"], p["k"])
        if any(abs(w - h.omega) <= 1e-9 * w for h in out):
            continue
        out.append(HarmonicBalance(kind, w, float(amp), describing_function(kind, amp, **p)))
    return sorted(out, key=lambda h: h.omega)


def describing_function_seeds(loop: HybridSystem | Plant, kind: str | None = None, **params: float) -> list[Guess]:
    """Shooting guesses from every describing-function solution (:func:`harmonic_balance`) of a Lur'e loop.

    Each solution (ω, A) becomes a :class:`orbits.Guess` for the symmetric cycle it predicts: two
    switching segments for the relays (``plus`` then ``minus``), four for the saturation (``high``,
    ``linear``, ``low``, ``linear``). The states come from the fundamental harmonic,
    x(t) ≈ Re((jωI − A)⁻¹ B U e^{jωt}) with U = −N(A) Y the phasor of u for y = A sin ωt (Y = −jA), taken
    where y(t) crosses the switching levels (0; ±ε; ±limit/k); the durations split the period 2π/ω there.
    Stable and unstable predictions alike: give them to :func:`orbits.census` as ``seeds=``, which
    solves each exactly and reports what it verifies (a prediction with no cycle behind it is noted,
    not reported). With a :class:`Plant`, the guesses are in the states of the loop the builder of
    ``kind`` makes of it.
    """
    system, kind, p = _df_loop(loop, kind, params)
    A, B, _ = _plant_of(system, kind, p)
    sig = _df_signature(system, kind)
    seeds = []
    for h in harmonic_balance(system, kind, **p):
        w, amp = h.omega, h.amplitude
        X = np.linalg.solve(1j * w * np.eye(A.shape[0]) - A, B * (-h.gain * (-1j * amp)))
        if kind == "relay":
            phases, spans = [0.0, np.pi], [np.pi, np.pi]
        elif kind == "relay_hysteresis":
            th = float(np.arcsin(p["eps"] / amp))
            phases, spans = [th, np.pi + th], [np.pi, np.pi]
        else:
            th = float(np.arcsin(p["limit"] / p["k"] / amp))
            phases = [th, np.pi - th, np.pi + th, 2 * np.pi - th]
            spans = [np.pi - 2 * th, 2 * th, np.pi - 2 * th, 2 * th]
        states = np.array([np.real(X * np.exp(1j * ph)) for ph in phases])
        seeds.append(Guess(sig, states, np.array(spans) / w))
    return seeds


def _df_kind(kind: str) -> str:
    if kind not in DF_KINDS:
        raise ModelError(f"describing-function seeds know the loops {list(DF_KINDS)}, got {kind!r}")
    return kind


def _df_loop(loop, kind, params) -> tuple[HybridSystem, str, dict[str, float]]:
    """The system, its kind and the element's parameter values."""
    if isinstance(loop, Plant):
        if kind is None:
            raise ModelError(f"with a Plant, name the element: kind one of {list(DF_KINDS)}")
        kind = _df_kind(kind)
        p = {**_DF_DEFAULTS[kind], **params}
        unknown = set(p) - set(_DF_DEFAULTS[kind])
        if unknown:
            raise ModelError(f"unknown parameter(s) {sorted(unknown)} for a {kind} loop; it has {list(_DF_DEFAULTS[kind])}")
        build = {"relay": relay_loop, "relay_hysteresis": relay_hysteresis_loop, "saturation": saturation_loop}[kind]
        loop = build(loop, **p)
    if not isinstance(loop, HybridSystem):
        raise ModelError(f"describing-function seeds need a loop (HybridSystem) or a Plant, got {loop!r}")
    inferred = _kind_of(loop)
    if kind is not None and _df_kind(kind) != inferred:
        raise ModelError(f"system {loop.name!r} is a {inferred} loop, not a {kind} loop")
    values = loop.param_dict(params)
    return loop, inferred, {k: values[k] for k in _DF_DEFAULTS[inferred]}


def _kind_of(system: HybridSystem) -> str:
    modes, events = set(system.modes), set(system.events)
    if {"low", "linear", "high"} <= modes and {"limit", "k"} <= set(system.params.names):
        return "saturation"
    if {"plus", "minus"} <= modes and {"rise", "fall"} <= events and {"d", "eps"} <= set(system.params.names):
        return "relay_hysteresis"
    if {"plus", "minus"} <= modes and "d" in system.params.names:
        return "relay"
    raise ModelError(f"system {system.name!r} is not a loop built by relay_loop, relay_hysteresis_loop or "
                     "saturation_loop (modes plus/minus or low/linear/high); describing-function seeds need one")


def _plant_of(system: HybridSystem, kind: str, p: dict[str, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A, B, C of the loop in the system's own states: A from an outer mode's field, B from the difference
    of the two outer fields (u = ∓d or ∓limit there), C from the gradient of the switching guard."""
    pv = system.param_values(p)

    def affine(mode: str) -> tuple[np.ndarray, np.ndarray]:
        rhs = system.mode(mode).rhs
        f = ca.Function("f", [system.x, system.p], [ca.jacobian(rhs, system.x), ca.substitute(rhs, system.x, 0 * system.x)])
        J, b = f(np.zeros(system.n), pv)
        return np.array(J, dtype=float), np.array(b, dtype=float).reshape(-1)

    lo, hi, size = ("minus", "plus", p["d"]) if kind != "saturation" else ("low", "high", p["limit"])
    A, b_lo = affine(lo)
    _, b_hi = affine(hi)
    B = (b_lo - b_hi) / (2.0 * size)
    event = _event_between(system, hi, "minus" if kind != "saturation" else "linear")
    grad = ca.Function("g", [system.x, system.p], [ca.jacobian(system.event(event).guard, system.x)])
    C = np.array(grad(np.zeros(system.n), pv), dtype=float).reshape(-1)
    return A, B, C


def _event_between(system: HybridSystem, mode: str, to: str) -> str:
    events = [t.event for t in system.transitions if t.mode == mode and t.to == to]
    if len(set(events)) != 1:
        raise ModelError(f"system {system.name!r} has {len(set(events))} events from {mode!r} to {to!r}; expected one")
    return events[0]


def _df_signature(system: HybridSystem, kind: str) -> Signature:
    if kind == "saturation":
        path = ("high", "linear", "low", "linear")
    else:
        path = ("plus", "minus")
    return Signature([(m, _event_between(system, m, path[(i + 1) % len(path)])) for i, m in enumerate(path)])


def _trim(coeffs: np.ndarray) -> np.ndarray:
    """Polynomial coefficients without leading ones that are rounding noise (below 1e-12 of the largest)."""
    c = np.asarray(coeffs, dtype=float)
    big = np.abs(c) > 1e-12 * np.max(np.abs(c), initial=0.0)
    return c[np.argmax(big):] if big.any() else c[-1:]


def _jw(coeffs: np.ndarray, sign: int) -> np.ndarray:
    """Coefficients (highest power first) in ω of the polynomial c(sign · jω)."""
    deg = len(coeffs) - 1
    return np.array([c * (sign * 1j) ** (deg - i) for i, c in enumerate(coeffs)], dtype=complex)


def _polish(f: Callable[[float], float], w0: float) -> float | None:
    from scipy.optimize import newton

    try:
        w = float(newton(f, w0, tol=1e-14 * max(1.0, w0), maxiter=50))
    except (RuntimeError, OverflowError, ZeroDivisionError):
        return None
    return w if w > 0 and abs(w - w0) <= 1e-3 * max(1.0, w0) else None


def _saturation_amplitude(N: float, limit: float, k: float) -> float:
    """The amplitude A > limit/k with describing function N(A) = N (0 < N < k; N(A) falls from k to 0)."""
    from scipy.optimize import brentq

    a = limit / k
    hi = 2.0 * a
    while describing_function("saturation", hi, limit=limit, k=k).real > N:
        hi *= 2.0
    return float(brentq(lambda A: describing_function("saturation", A, limit=limit, k=k).real - N, a, hi,
                        xtol=1e-15 * hi, rtol=4 * np.finfo(float).eps))
