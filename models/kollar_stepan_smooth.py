"""Kollár & Stépán's balancing system with a *smoothed* backlash spring (what the paper's AUTO runs used).

The exact spring, eq. (4), is R_s(Δ) = s (Δ − r0) for Δ ≥ r0, 0 for |Δ| < r0, s (Δ + r0) for Δ ≤ −r0,
that is R_s = s [(Δ − r0)⁺ − (−Δ − r0)⁺] with u⁺ = max(u, 0). Its smoothing of width w replaces the
ramp u⁺ by w softplus(u/w), softplus(v) = log(1 + eᵛ):

    R_w(Δ) = s w [softplus((Δ − r0)/w) − softplus((−Δ − r0)/w)].

Why softplus: it is the standard C^∞ (analytic) ramp, its error is uniform, 0 < w softplus(u/w) − u⁺
≤ w log 2 (largest at the corners u = 0), so R_w → R_s uniformly as w → 0; R_w is odd and strictly
increasing, R_w' = s [σ((Δ − r0)/w) + σ((−Δ − r0)/w)] with σ the logistic function, so the stiffness
rises from s through the corners over a width of a few w. Inside the slack zone the belt is not
quite slack: R_w'(0) = 2 s σ(−r0/w) ≈ 2 s e^{−r0/w}, exponentially small in r0/w, and R_w(Δ) = 0 only
at Δ = 0, so the segment of equilibria {φ = 0, |Δ| ≤ r0} of the exact model becomes the single
equilibrium z = 0 (the equations are affine in (φ, R_s) with the exact model's non-singular
coefficients for P ≠ P0).

softplus is evaluated as max(v, 0) + log1p(e^{−|v|}), which neither overflows nor loses the small
tail; its CasADi derivative is exactly σ(v) on both sides.

The equations of motion are those of :func:`orbits.models.kollar_stepan.derivation` with R_s → R_w,
in one non-affine mode ``smooth`` (integrated with CVODES). Periodic orbits are found on the
Poincaré section φ = 0 crossed upwards: event ``section`` (guard φ, direction +1) with the identity
transition ``smooth → smooth``, so a simple cycle is the one-segment signature [("smooth", "section")].

A second family, :func:`kollar_stepan_corner`, smooths only the corners and keeps the dead zone exactly
flat: with t = u/w,

    ρ_w(u) = 0 (u ≤ −w),   w (1 + t)³ (3 − t) / 16 (|u| < w),   u (u ≥ w),
    R_w(Δ) = s [ρ_w(Δ − r0) − ρ_w(−Δ − r0)]          (w < r0).

The blend is the quartic Hermite interpolant that matches value, slope and curvature of the ramp at both
joints, ρ_w' = (1 + t)² (2 − t)/4 ∈ [0, 1] and ρ_w'' = 3 (1 − t²)/(4 w) ≥ 0, so R_w is C², odd,
non-decreasing and convex on Δ > 0, with 0 ≤ R_w − R_s ≤ 3 s w/16 (at Δ = ±r0). C² rather than C¹
because the solvers differentiate the CVODES flow maps twice (IPOPT's constraint Jacobian and the
continuation's parameter derivative take derivatives of the flow's own Jacobian): with the C¹ quadratic
blend s (u + w)²/(4w) the field's second derivative jumps by s/(2w) at the joints, the second-order
sensitivity equations get a discontinuous right-hand side there, and CVODES stalls (steps of 1e-18 s).

What it keeps: R_w = 0 exactly for |Δ| ≤ r0 − w, so the segment of equilibria survives as {φ = 0,
|Δ| ≤ r0 − w}, each with the exact model's free-zone eigenvalues (the blend starts with zero slope).
And a scaling law: Δ enters the equations only through R (they are linear in (φ, Δ̇, φ̇, R) with no
constant term), and s ρ_w(Δ − r0) = w s ρ_1((Δ − r0)/w); so where the left ramp is zero (Δ > −r0 + w
before the map and after it) the flow of the model of width w maps onto that of width λw by
z ↦ c + λ (z − c), c = (0, r0, 0, 0), with time unchanged. An orbit that stays near one corner would
exist for every width, with its amplitude ∝ w and its period and multipliers independent of w.
"""

from __future__ import annotations

import casadi as ca

from orbits import HybridSystem
from orbits.models.kollar_stepan import LAB, derivation, sympy_to_casadi, units_of

SIGNATURE = [("smooth", "section")]
"""The signature of a cycle that crosses φ = 0 upwards once per period."""


def softplus(v):
    """log(1 + eᵛ) for a CasADi expression, written as max(v, 0) + log1p(e^{−|v|}) (no overflow)."""
    return ca.fmax(v, 0) + ca.log1p(ca.exp(-ca.fabs(v)))


def smoothed_force(Delta, s, r0, width):
    """R_w(Δ) = s w [softplus((Δ − r0)/w) − softplus((−Δ − r0)/w)] (CasADi or numbers)."""
    return s * width * (softplus((Delta - r0) / width) - softplus((-Delta - r0) / width))


def kollar_stepan_smooth(P: float = 1.0, D: float = 0.2, width: float = 1e-4, name: str = "kollar_stepan_smooth",
                         **physical) -> HybridSystem:
    """The balancing system with the smoothed spring R_w (module docstring) of width ``width`` [m].

    State z = (φ, Δ, φ̇, Δ̇); parameters P, D and ``width``; the physical constants are those of
    :data:`~orbits.models.kollar_stepan.LAB` (overridden by ``physical``), fixed numbers in the
    expressions. Continuous PD control Q = P φ + D φ̇ (eq. 1). One mode ``smooth``; the event ``section``
    (φ rising through 0) maps it to itself with no reset.
    """
    values = {**LAB, **physical}
    # Only P, D and the width are parameters: with CVODES flows the parameter sensitivity ∂F/∂p that
    # continuation needs is taken over all parameters at once, and with more parameters than shooting
    # equations CasADi takes it by adjoint (backward) integration, which this stiff system (the motor
    # damping gives an eigenvalue near −2.7e3 s⁻¹) does not survive; three parameters keep it forward.
    sys = HybridSystem(("phi", "Delta", "dphi", "dDelta"), {"P": P, "D": D, "width": width}, name=name,
                       units=units_of(("phi", "Delta", "dphi", "dDelta"), ("P", "D", "width")), time_unit="s")
    phi, Delta, dphi, dDelta = sys.states
    p = sys.params
    symbols, Delta_dd, phi_dd = derivation()
    subs = {k: values[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "K")} | \
        {"R_s": smoothed_force(Delta, values["s"], values["r0"], p.width), "Q": p.P * phi + p.D * dphi, "phi": phi,
         "dDelta": dDelta}
    sys.add_mode("smooth", [dphi, dDelta, sympy_to_casadi(phi_dd, symbols, subs), sympy_to_casadi(Delta_dd, symbols, subs)])
    sys.add_event("section", phi, +1)
    sys.add_transition("smooth", "section", "smooth")
    return sys


# ---------------------------------------------------------------------------------------------- corners
CORNER_ZONES = ("left", "blend_left", "free", "blend_right", "right")
"""The modes of :func:`kollar_stepan_corner`, in increasing Δ; their borders are Δ = ∓(r0 ± w)."""


def corner_blend(u, width):
    """ρ_w(u) = w (1 + u/w)³ (3 − u/w) / 16, the blend of the ramp u⁺ on |u| < w (CasADi or numbers)."""
    t = u / width
    return width * (1 + t) ** 3 * (3 - t) / 16


def corner_ramp(u, width):
    """ρ_w(u): 0 for u ≤ −w, :func:`corner_blend` for |u| < w, u for u ≥ w (a CasADi expression)."""
    return ca.if_else(u <= -width, 0, ca.if_else(u >= width, u, corner_blend(u, width)))


def corner_force(Delta, s, r0, width):
    """R_w(Δ) = s [ρ_w(Δ − r0) − ρ_w(−Δ − r0)] with the corner ramp (one global C² CasADi expression)."""
    return s * (corner_ramp(Delta - r0, width) - corner_ramp(-Delta - r0, width))


def corner_zone(Delta: float, width: float, r0: float = LAB["r0"]) -> str:
    """The mode of :func:`kollar_stepan_corner` for an elongation (its borders belong to the outer zone)."""
    borders = (-r0 - width, -r0 + width, r0 - width, r0 + width)
    return CORNER_ZONES[sum(Delta > b for b in borders[:2]) + sum(Delta >= b for b in borders[2:])]


def kollar_stepan_corner(P: float = 1.0, D: float = 0.2, width: float = 5e-5, name: str = "kollar_stepan_corner",
                         **physical) -> HybridSystem:
    """The balancing system with the corner-smoothed spring (module docstring) of width ``width`` [m] < r0,
    as a hybrid system of the five zones :data:`CORNER_ZONES`: ``free`` (|Δ| ≤ r0 − w, R = 0),
    ``blend_right`` and ``blend_left`` (r0 − w < ±Δ < r0 + w), ``right`` and ``left`` (±Δ ≥ r0 + w,
    R = s (Δ ∓ r0)).

    The field is C² across every border, so the zones only split an orbit where the formula of R changes:
    identity transitions and identity saltation. The free and spring zones are affine and flow exactly;
    the blend zones are integrated by CVODES and carry the global field :func:`corner_force`, which is
    the quartic inside them — so a trial duration of the solver that overshoots a blend zone (IPOPT
    pushes every duration up to at least 0.01 s at its start) stays on the true field instead of following
    the quartic, which turns over at u = 2w and diverges like −u⁴ beyond.

    Events, for the right corner: ``enter_blend_right`` / ``leave_blend_right`` (Δ crossing r0 − w up /
    down) and ``enter_right`` / ``leave_right`` (Δ crossing r0 + w up / down); for the left corner the
    same with −Δ: ``enter_blend_left`` / ``leave_blend_left``, ``enter_left`` / ``leave_left``. Parameters
    P, D and ``width``; the physical constants are fixed numbers as in :func:`kollar_stepan_smooth` (and
    for the same reason: three parameters keep CVODES's parameter sensitivities forward).
    """
    values = {**LAB, **physical}
    sys = HybridSystem(("phi", "Delta", "dphi", "dDelta"), {"P": P, "D": D, "width": width}, name=name,
                       units=units_of(("phi", "Delta", "dphi", "dDelta"), ("P", "D", "width")), time_unit="s")
    phi, Delta, dphi, dDelta = sys.states
    p = sys.params
    s, r0, w = values["s"], values["r0"], p.width
    symbols, Delta_dd, phi_dd = derivation()
    blend = corner_force(Delta, s, r0, w)
    forces = dict(zip(CORNER_ZONES, (s * (Delta + r0), blend, 0, blend, s * (Delta - r0))))
    for zone, R in forces.items():
        subs = {k: values[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "K")} | \
            {"R_s": R, "Q": p.P * phi + p.D * dphi, "phi": phi, "dDelta": dDelta}
        sys.add_mode(zone, [dphi, dDelta, sympy_to_casadi(phi_dd, symbols, subs), sympy_to_casadi(Delta_dd, symbols, subs)])
    for side, sign in (("right", 1), ("left", -1)):
        inner, outer = sign * Delta - (r0 - w), sign * Delta - (r0 + w)
        sys.add_event(f"enter_blend_{side}", inner, +1)
        sys.add_event(f"leave_blend_{side}", inner, -1)
        sys.add_event(f"enter_{side}", outer, +1)
        sys.add_event(f"leave_{side}", outer, -1)
        sys.add_transition("free", f"enter_blend_{side}", f"blend_{side}")
        sys.add_transition(f"blend_{side}", f"leave_blend_{side}", "free")
        sys.add_transition(f"blend_{side}", f"enter_{side}", side)
        sys.add_transition(side, f"leave_{side}", f"blend_{side}")
    return sys
