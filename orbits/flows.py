"""Flow maps of one segment, y = φ_m(x0, T), with the derivatives shooting and Floquet need.

Every flow Function has the signature ``(x0[n], T, p[np]) -> (y[n], Φ[n×n], f(y)[n])`` with
Φ = ∂φ/∂x0 and, for an autonomous field, ∂φ/∂T = f_m(φ) (so the time derivative costs nothing).

*Affine modes*, f = A x + b, are exact: with the augmented matrix M = [[A, b], [0, 0]],

    exp(M T) = [[E₁₁, E₁₂], [0, 1]],      φ(x0, T) = E₁₁ x0 + E₁₂,      Φ = E₁₁,

the exponential being the SX graph of :mod:`orbits.expm` or, for a system built with
``affine_flow="series"``, Shen & Wang's resolvent series of :mod:`orbits.series` (see
:func:`transition_minus_identity`).

*Forced modes affine in their lifted state* w = (x, cos kωθ, sin kωθ, …) (:mod:`orbits.forcing`) are exact
the same way: the augmented matrix of the lift carries (lift(x0), 1) to (w(T), 1), and y is its first n
entries; Φ = ∂y/∂x0 by differentiating through the lift.

*Other modes* integrate ẋ = T f(x, p) over unit time, which turns the duration into a parameter, with
the system's ``integrator``: CasADi's CVODES (adaptive BDF, sensitivities by forward AD; the default), or
with ``integrator_steps`` fixed steps the classical RK4 unrolled into one SX graph (``"rk"``, :func:`rk4`) or
CasADi's Gauss–Legendre collocation of degree 4 (``"collocation"``, order 8). Fixed-step maps are smooth in
x0 and T, so Newton converges to rounding *of the discretised map*; its distance from the true flow is the
method's error, O(h⁴) or O(h⁸).
"""

from __future__ import annotations

import re

import casadi as ca

from .expm import expm_minus_identity
from .series import series_minus_identity
from .system import HybridSystem, Mode

INTEGRATOR_OPTIONS = {"abstol": 1e-13, "reltol": 1e-12, "max_num_steps": 200000,
                      # failures surface as one SimulationError (orbits.numeric), not as pages of C++ warnings
                      "show_eval_warnings": False, "disable_internal_warnings": True}
INTEGRATOR_RESIDUAL_FLOOR = 1e-10
"""The smallest shooting residual worth asking of CVODES flows: its adaptive steps make the flow map
noisy at about 1e-11 to 1e-10, so Newton polish cannot go below that (exact flows reach rounding)."""
COLLOCATION_OPTIONS = {"collocation_scheme": "legendre", "interpolation_order": 4}
"""CasADi options of the collocation integrator, besides ``number_of_finite_elements``."""


def function_name(*parts: str) -> str:
    """A CasADi-legal Function name built from model names: CasADi takes only ASCII letters, digits and single
    underscores, starting with a letter, so any other character (dots, dashes, non-ASCII letters) becomes an
    underscore and runs of underscores one. The name is a label only: Functions are cached by key, not name."""
    name = re.sub(r"_+", "_", re.sub(r"[^A-Za-z0-9]", "_", "_".join(parts))).strip("_")
    return name if name[:1].isalpha() else f"f_{name}"


def augmented(mode: Mode, n: int) -> ca.SX:
    """M(p) = [[A(p), b(p)], [0, 0]] of an affine mode."""
    return ca.vertcat(ca.horzcat(mode.A, mode.b), ca.SX.zeros(1, n + 1))


def transition_minus_identity(system: HybridSystem, mode: Mode, T: ca.SX) -> ca.SX:
    """exp(M T) − I of an affine mode, by ``system.affine_flow``: the matrix exponential ("expm") or the
    resolvent series ("series"): the same map, with independent kernels (Taylor–Horner in M, or the
    characteristic-polynomial recurrence of :mod:`orbits.series`) before the same squaring stage."""
    if system.affine_flow == "series":
        return series_minus_identity(mode.A, mode.b, T)
    return expm_minus_identity(augmented(mode, system.n) * T)


def flow_function(system: HybridSystem, mode: Mode) -> ca.Function:
    """``(x0, T, p) -> (y, Φ, f(y))`` for one mode (exact if affine, by ``system.affine_flow``; CVODES otherwise)."""
    n, p = system.n, system.p
    name = function_name("flow", system.name, mode.name)
    if mode.affine:
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        E = ca.SX.eye(n + 1) + transition_minus_identity(system, mode, T)
        y = ca.mtimes(E[:n, :n], x0) + E[:n, n]
        return ca.Function(name, [x0, T, p], [y, E[:n, :n], ca.mtimes(mode.A, y) + mode.b], ["x0", "T", "p"], ["y", "Phi", "fy"])
    if mode.lift is not None:
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        y = lifted_flow(system, mode, x0, [T])[0]
        rhs = ca.Function("rhs", [system.x, p], [mode.rhs])
        return ca.Function(name, [x0, T, p], [y, ca.jacobian(y, x0), rhs(y, p)], ["x0", "T", "p"], ["y", "Phi", "fy"])
    if system.integrator == "rk":
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        y = rk4(system, mode, x0, T, system.integrator_steps)
        rhs = ca.Function("rhs", [system.x, p], [mode.rhs])
        return ca.Function(name, [x0, T, p], [y, ca.jacobian(y, x0), rhs(y, p)], ["x0", "T", "p"], ["y", "Phi", "fy"])
    integ = _integrator(system, mode, 1.0)
    rhs = ca.Function("rhs", [system.x, p], [mode.rhs])
    x0, T, pm = ca.MX.sym("x0", n), ca.MX.sym("T"), ca.MX.sym("p", p.numel())
    y = integ(x0=x0, p=ca.vertcat(T, pm))["xf"]
    return ca.Function(name, [x0, T, pm], [y, ca.jacobian(y, x0), rhs(y, pm)], ["x0", "T", "p"], ["y", "Phi", "fy"])


def rk4(system: HybridSystem, mode: Mode, x0: ca.SX, T: ca.SX, steps: int) -> ca.SX:
    """The classical Runge–Kutta method, ``steps`` steps of h = T/steps from x0, as one SX graph: its derivatives
    in x0, T and p are those of the discrete map, exact (AD), and it evaluates without CasADi's integrator
    machinery (a few µs per step for a small mode)."""
    f = ca.Function("f", [system.x, system.p], [mode.rhs])
    h, x = T / steps, x0
    for _ in range(steps):
        k1 = f(x, system.p)
        k2 = f(x + h / 2 * k1, system.p)
        k3 = f(x + h / 2 * k2, system.p)
        k4 = f(x + h * k3, system.p)
        x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


def sample_function(system: HybridSystem, mode: Mode, k: int) -> ca.Function:
    """``(x0, T, p) -> X[n×k]``: the states at the interior times T j/(k+1), j = 1..k."""
    n, p = system.n, system.p
    name = function_name("samples", system.name, mode.name, str(k))
    if mode.affine:
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        # One exponential over a step, then powers: exp(M T j/(k+1)) = exp(M T/(k+1))^j.
        step = ca.SX.eye(n + 1) + transition_minus_identity(system, mode, T / (k + 1))
        z, cols = ca.vertcat(x0, 1), []
        for _ in range(k):
            z = ca.mtimes(step, z)
            cols.append(z[:n])
        return ca.Function(name, [x0, T, p], [ca.horzcat(*cols)], ["x0", "T", "p"], ["X"])
    if mode.lift is not None:
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        X = lifted_flow(system, mode, x0, [T * j / (k + 1) for j in range(1, k + 1)])
        return ca.Function(name, [x0, T, p], [ca.horzcat(*X)], ["x0", "T", "p"], ["X"])
    if system.integrator == "rk":
        x0, T = ca.SX.sym("x0", n), ca.SX.sym("T")
        steps = max(1, -(-system.integrator_steps // (k + 1)))
        X, x = [], x0
        for _ in range(k):
            x = rk4(system, mode, x, T / (k + 1), steps)
            X.append(x)
        return ca.Function(name, [x0, T, p], [ca.horzcat(*X)], ["x0", "T", "p"], ["X"])
    grid = [j / (k + 1) for j in range(1, k + 1)]
    integ = _integrator(system, mode, grid)
    x0, T, pm = ca.MX.sym("x0", n), ca.MX.sym("T"), ca.MX.sym("p", p.numel())
    X = integ(x0=x0, p=ca.vertcat(T, pm))["xf"]
    return ca.Function(name, [x0, T, pm], [X], ["x0", "T", "p"], ["X"])


def lifted_flow(system: HybridSystem, mode: Mode, x0: ca.SX, times: list) -> list[ca.SX]:
    """φ(x0, t) of a lifted forced mode at each t of ``times`` (each its own exponential of the lift's
    augmented matrix, so that the durations stay independent symbols)."""
    n, lift = system.n, mode.lift
    w0 = ca.vertcat(lift.lift(x0, system.forcing), 1)
    K = lift.augmented()
    return [ca.mtimes(ca.SX.eye(K.shape[0]) + expm_minus_identity(K * t), w0)[:n] for t in times]


def _integrator(system: HybridSystem, mode: Mode, grid) -> ca.Function:
    T = ca.SX.sym("T")
    dae = {"x": system.x, "p": ca.vertcat(T, system.p), "ode": T * mode.rhs}
    name = function_name("integrator", system.name, mode.name)
    if system.integrator == "cvodes":
        return ca.integrator(name, "cvodes", dae, 0.0, grid, dict(INTEGRATOR_OPTIONS))
    # the steps are per unit time; on a sample grid, per interval of it
    intervals = 1 if not isinstance(grid, list) else len(grid)
    steps = max(1, -(-system.integrator_steps // intervals))
    return ca.integrator(name, "collocation", dae, 0.0, grid, {**COLLOCATION_OPTIONS, "number_of_finite_elements": steps})
