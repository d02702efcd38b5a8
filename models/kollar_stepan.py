"""Kollár & Stépán: an inverted pendulum on a cart, balanced through an elastic toothed belt with backlash.

Units: SI (kg, m, s, N, N·m). The paper's eq. (2) reached us damaged and without parameter values, so
the equations of motion are derived here (:func:`derivation`, Lagrange's equations with sympy) and a
laboratory parameter set is chosen (:data:`LAB`).

Mechanism. Cart of mass M (position x) carrying a uniform rod of mass m and length l hinged at its
lower end (angle φ from the upright); a motor rotor, a uniform disc of mass m_m and radius r_m (angle
ψ), drives a wheel of radius R_w through a toothed belt on a pulley of radius r_w fixed to the wheel.
The belt's elongation is Δ = r_m ψ − (r_w/R_w) x and its force R_s(Δ) (eq. 4, the backlash spring):
0 for |Δ| < r0, s (Δ ∓ r0) outside. The motor torque is the PD control Q = P φ + D φ̇ (eq. 1; the
cart's velocity feedback cancels the motor damping, as in the paper). With

    T = ½ (M + m) ẋ² + ½ m l ẋ φ̇ cos φ + ½ (m l²/3) φ̇² + ½ (½ m_m r_m²) ψ̇²,   V = ½ m g l cos φ,

and generalised forces −R_s ∂Δ/∂q plus Q on ψ, the equations linearised in φ involve x only through
Δ: the motion is that of z = (φ, Δ, φ̇, Δ̇), eq. (6), affine in each of the three belt zones.

Check (test): the constant coefficient of the characteristic polynomial vanishes at
P0 = (m + M + ½ m_m r_w²/R_w²) g r_m R_w / r_w, eq. (3).
"""

from __future__ import annotations

from functools import lru_cache

import casadi as ca
import numpy as np

from orbits import HybridSystem

LAB = dict(M=1.0, m=0.1, l=1.0, m_m=0.3, r_m=0.005, R_w=0.03, r_w=0.015, g=9.81, s=2.0e4, K=0.01, r0=0.001)
"""A laboratory-sized set: a 1 kg cart, a 0.1 kg rod 1 m long, a 0.3 kg motor rotor of 5 mm radius (rotor
inertia 3.75e-6 kg m², a small DC motor's), 3 cm wheels with a 1.5 cm pulley, a toothed belt of stiffness
20 kN/m, motor damping 0.01 N m s, and 1 mm of backlash. P0 = 0.1116 N·m. Both example points of the
paper, (P, D) = (0.2, 0.05) and (5, 0.5) N·m, N·m·s, lie inside the linear stability domain, and also
inside the domain of the sampled controller with τ = 5 ms (spectral radii 0.981 and 0.971) — chosen,
from a search over plausible values, so that the paper's section-4 examples are stable motions too."""

PHYSICAL = ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "s", "K", "r0")

UNITS = {"phi": "rad", "Delta": "m", "dphi": "rad/s", "dDelta": "m/s", "u": "N·m", "q": "N·m", "theta": "s",
         "P": "N·m/rad", "D": "N·m·s/rad", "M": "kg", "m": "kg", "l": "m", "m_m": "kg", "r_m": "m", "R_w": "m",
         "r_w": "m", "g": "m/s²", "s": "N/m", "K": "N·m·s", "r0": "m", "Q": "N·m", "tau": "s", "width": "m"}
"""SI units of the states and parameters (time in s), for figures' axis labels."""


def units_of(states, params) -> dict[str, str]:
    """The entries of :data:`UNITS` for these state and parameter names."""
    names = set(states) | set(params)
    return {k: v for k, v in UNITS.items() if k in names}


@lru_cache(maxsize=1)
def derivation():
    """Lagrange's equations, linearised in φ and solved for the accelerations.

    Returns ``(symbols, Delta_dd, phi_dd)`` with sympy expressions Δ̈(φ, Δ̇, R_s, Q) and φ̈(φ, R_s) and the
    sympy symbols used (``M m l m_m r_m R_w r_w g K`` and ``R_s Q phi dDelta``)."""
    import sympy as sp

    t = sp.symbols("t")
    M, m, l, mm, rm, Rw, rw, g = sp.symbols("M m l m_m r_m R_w r_w g", positive=True)
    Rs, Q, ph, K, dD = sp.symbols("R_s Q phi K dDelta")
    x, phi, psi = (sp.Function(n)(t) for n in ("x", "phi", "psi"))
    T = (sp.Rational(1, 2) * (M + m) * x.diff(t) ** 2 + sp.Rational(1, 2) * m * l * x.diff(t) * phi.diff(t) * sp.cos(phi)
         + sp.Rational(1, 2) * (m * l**2 / 3) * phi.diff(t) ** 2 + sp.Rational(1, 2) * (mm * rm**2 / 2) * psi.diff(t) ** 2)
    V = m * g * l / 2 * sp.cos(phi)
    Delta = rm * psi - rw / Rw * x
    # the motor's viscous damping K acts, once the cart-velocity feedback has cancelled its ẋ part, on the
    # belt's elongation rate: torque −(K/r_m) Δ̇ on the rotor (the damping term of eq. 2)
    forces = {x: -Rs * sp.diff(Delta, x), phi: 0, psi: Q - K / rm * dD - Rs * sp.diff(Delta, psi)}
    acc = sp.symbols("xdd phidd psidd")
    linear = []
    for q in (x, phi, psi):
        e = sp.diff(sp.diff(T - V, q.diff(t)), t) - sp.diff(T - V, q) - forces[q]
        e = e.subs({x.diff(t, 2): acc[0], phi.diff(t, 2): acc[1], psi.diff(t, 2): acc[2]})
        e = e.subs({sp.cos(phi): 1, sp.sin(phi): phi}).subs(phi.diff(t) ** 2, 0).subs(phi, ph)
        linear.append(sp.expand(e))
    sol = sp.solve(linear, acc, dict=True)[0]
    symbols = dict(M=M, m=m, l=l, m_m=mm, r_m=rm, R_w=Rw, r_w=rw, g=g, K=K, R_s=Rs, Q=Q, phi=ph, dDelta=dD)
    return symbols, sp.simplify(rm * sol[acc[2]] - rw / Rw * sol[acc[0]]), sp.simplify(sol[acc[1]])


def sympy_to_casadi(expr, symbols, values):
    """A SymPy expression of the named ``symbols`` as a CasADi expression of ``values`` ({name: SX})."""
    import sympy as sp

    names = list(values)
    f = sp.lambdify([symbols[n] for n in names], expr, modules=[{"cos": ca.cos, "sin": ca.sin}, "math"])
    return f(*[values[n] for n in names])


def kollar_stepan(P: float = 1.0, D: float = 0.2, backlash: bool = True, name: str = "kollar_stepan",
                  control: str = "continuous", tau: float = 0.005, **physical) -> HybridSystem:
    """The balancing system with parameters P, D and the physical ones of :data:`LAB`.

    ``backlash=True``: modes ``left`` (Δ ≤ −r0), ``free`` (|Δ| < r0), ``right`` (Δ ≥ r0) with events
    ``enter_right``/``leave_right`` (Δ crossing r0) and ``enter_left``/``leave_left`` (Δ crossing −r0).
    ``backlash=False``: a single mode ``linear`` with R_s = s Δ (and no events).

    ``control``: ``"continuous"`` (state z = (φ, Δ, φ̇, Δ̇), Q = P φ + D φ̇, eq. 1); ``"input"`` (the
    torque is the parameter ``Q``: the plant, for discretisation); ``"sampled"`` (digital control with
    sampling period ``tau`` and a one-step delay, eq. 12, exactly: the state is (z, u, q, θ) with the
    held torque u, the stored sample q = P φ_n + D φ̇_n and the clock θ; at the event ``tick`` (θ = τ)
    u ← q, q ← P φ + D φ̇, θ ← 0; the sample is not called s, the belt stiffness. Between ticks the belt may
    change zone: those events stay exact.)
    """
    values = {**LAB, **physical}
    if control not in ("continuous", "input", "sampled"):
        raise ValueError(f"control must be 'continuous', 'input' or 'sampled', got {control!r}")
    names = ("phi", "Delta", "dphi", "dDelta") + (("u", "q", "theta") if control == "sampled" else ())
    extra = {"Q": 0.0} if control == "input" else {"tau": tau} if control == "sampled" else {}
    params = {"P": P, "D": D, **values, **extra}
    sys = HybridSystem(names, params, name=name, units=units_of(names, params), time_unit="s")
    phi, Delta, dphi, dDelta = (sys.states[i] for i in range(4))
    p = sys.params
    symbols, Delta_dd, phi_dd = derivation()
    Q = p.P * phi + p.D * dphi if control == "continuous" else p.Q if control == "input" else sys.states.u
    zones = {"left": p.s * (Delta + p.r0), "free": 0, "right": p.s * (Delta - p.r0)} if backlash else {"linear": p.s * Delta}
    held = [0, 0, 1] if control == "sampled" else []
    for zone, Rs in zones.items():
        subs = {k: p[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "K")} | \
            {"R_s": Rs, "Q": Q, "phi": phi, "dDelta": dDelta}
        sys.add_mode(zone, [dphi, dDelta, sympy_to_casadi(phi_dd, symbols, subs),
                            sympy_to_casadi(Delta_dd, symbols, subs)] + held)
    if backlash:
        sys.add_event("enter_right", Delta - p.r0, +1)
        sys.add_event("leave_right", Delta - p.r0, -1)
        sys.add_event("enter_left", Delta + p.r0, -1)
        sys.add_event("leave_left", Delta + p.r0, +1)
        sys.add_transition("free", "enter_right", "right")
        sys.add_transition("right", "leave_right", "free")
        sys.add_transition("free", "enter_left", "left")
        sys.add_transition("left", "leave_left", "free")
    if control == "sampled":
        sys.add_event("tick", sys.states.theta - p.tau, +1)
        for zone in zones:
            sys.add_transition(zone, "tick", zone, reset={"u": sys.states.q, "q": p.P * phi + p.D * dphi, "theta": 0})
    return sys


def zone_of(Delta: float, r0: float = LAB["r0"]) -> str:
    """The backlash zone of an elongation."""
    return "right" if Delta >= r0 else "left" if Delta <= -r0 else "free"


def P0(**physical) -> float:
    """Eq. (3): the proportional gain below which no (P, D) stabilises the upright."""
    v = {**LAB, **physical}
    return (v["m"] + v["M"] + 0.5 * v["m_m"] * v["r_w"] ** 2 / v["R_w"] ** 2) * v["g"] * v["r_m"] * v["R_w"] / v["r_w"]


def linear_matrix(P: float, D: float, **physical) -> np.ndarray:
    """A of ż = A z for the system without backlash (R_s = s Δ), numerically."""
    sys = kollar_stepan(P, D, backlash=False, **physical)
    A, _ = sys.affine_parts("linear")
    return A


@lru_cache(maxsize=1)
def characteristic_polynomial():
    """The characteristic polynomial of the system without backlash, λ⁴ + c3 λ³ + c2 λ² + c1 λ + c0,
    as a function of (P, D, physical parameters), from the derivation."""
    import sympy as sp

    sy, Delta_dd, phi_dd = derivation()
    P, D, s, lam = sp.symbols("P D s lambda")
    z = sp.symbols("phi Delta dphi dDelta")
    sub = {sy["R_s"]: s * z[1], sy["Q"]: P * z[0] + D * z[2], sy["phi"]: z[0], sy["dDelta"]: z[3]}
    f = sp.Matrix([z[2], z[3], phi_dd.subs(sub), Delta_dd.subs(sub)])
    A = f.jacobian(list(z))
    coeffs = sp.Poly(sp.expand((lam * sp.eye(4) - A).det()), lam).all_coeffs()[1:]
    args = [P, D, s] + [sy[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "K")]
    return sp.lambdify(args, coeffs, "numpy")


def characteristic_coefficients(P, D, **physical) -> tuple:
    """(c3, c2, c1, c0) of det(λI − A) for the system without backlash (arrays broadcast)."""
    v = {**LAB, **physical}
    return tuple(characteristic_polynomial()(P, D, v["s"], *(v[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w",
                                                                           "g", "K"))))


def hurwitz_stable(P, D, **physical):
    """Routh–Hurwitz for the quartic: c3 > 0, c0 > 0 (P > P0) and H3 = c3 c2 c1 − c1² − c3² c0 > 0."""
    c3, c2, c1, c0 = characteristic_coefficients(P, D, **physical)
    return (c3 > 0) & (c0 > 0) & (c3 * c2 - c1 > 0) & (c3 * c2 * c1 - c1**2 - c3**2 * c0 > 0)


def linear_boundary(P, **physical) -> tuple[float, float] | None:
    """The D interval (D_low, D_high) in which the linear system is stable at gain P (None if empty).

    c1 is affine in D and c0 affine in P, so H3 = 0 is the quadratic c1² − c3 c2 c1 + c3² c0 = 0 in c1
    (the parabola of the paper's Fig. 2); P = P0 is the line c0 = 0."""
    c3, c2, c1_at0, c0 = characteristic_coefficients(P, 0.0, **physical)
    slope = characteristic_coefficients(P, 1.0, **physical)[2] - c1_at0
    disc = (c3 * c2) ** 2 - 4 * c3**2 * c0
    if c0 <= 0 or disc < 0:
        return None
    roots = sorted(((c3 * c2 - np.sqrt(disc)) / 2, (c3 * c2 + np.sqrt(disc)) / 2))
    return tuple(float((r - c1_at0) / slope) for r in roots)
