"""`find_orbit`: from a model (and a signature, a guess, or just a starting state) to a verified orbit.

The pipeline: a guess (a settled simulation, a followed signature, or states and durations given)
→ the signature's shooting problem → IPOPT with admissibility constraints (``Shooting.method ==
"ipopt"``) → Newton polish to a relative residual ≤ tol (each equation over its natural scale, see
:class:`orbits.shooting.Scales`) → dense admissibility check by the simulator → `Orbit`.
Every failure raises an :class:`~orbits.errors.OrbitNotFound` that names its cause.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence

import numpy as np

from . import settings
from .admissibility import violations
from .errors import AdmissibilityError, ModelError, NoCycleFound, OrbitNotFound, OrbitsError
from .functions import functions_of
from .guess import Guess, follow
from .motion import CENSUS_HINT, settle
from .orbit import Orbit
from .shooting import Shooting, ShootingProblem, nodes_for, shooting_problem
from .signature import Signature, transitions_of
from .simulate import Stepper
from .system import HybridSystem


def find_orbit(system: HybridSystem, signature: Sequence | None = None, x0=None, mode: str | None = None,
               params: Mapping[str, float] | None = None, *, states=None, durations=None,
               solver: Shooting | None = None, t_max: float | None = None) -> Orbit:
    """Find a periodic orbit of ``system``.

    - No ``signature``: simulate from ``x0`` in ``mode`` (neither given: the system's ``default_start``) until
      the motion settles onto a cycle (:func:`orbits.guess.settle`, up to ``t_max``) and take signature and
      guess from it.
    - A ``signature`` and ``x0``: follow the signature once from x0 (the start of segment 1).
    - A ``signature`` with ``states`` (N, n) and ``durations`` (N,): use them as the guess.

    Then solve the shooting equations (see :mod:`orbits.shooting`) with ``solver`` (default
    :class:`Shooting`), polish to ``solver.tol`` and verify admissibility densely.
    """
    solver = solver or Shooting()
    if not isinstance(solver, Shooting):
        raise ModelError(f"solver must be an orbits.Shooting, got {solver!r}")
    if t_max is not None:
        settings.positive(t_max, "t_max")
    p = system.param_values(params)
    if signature is None and x0 is None and mode is None and system.default_start is not None:
        x0, mode = system.default_start
    if signature is None and x0 is not None and mode is not None:
        early = early_orbit(system, x0, mode, p, solver, t_max)
        if early is not None:
            return early
    guess = _guess(system, signature, x0, mode, p, states, durations, t_max)
    refuse_centre(system, guess, p)
    return solve_settled(system, guess, p, solver) if signature is None else solve_guess(system, guess, p, solver)


EARLY_RTOL = 3e-2
"""The first-return tolerance at which :func:`early_orbit` stops settling and tries Newton: a guess within a few
per cent of a stable cycle is well inside Newton's basin (quadratic convergence from there, then the
verification); where it is not, or the signature seen so early is not the cycle's, Newton fails or lands on a
cycle that is not stable, and settling goes on to 1e-7."""


def early_orbit(system: HybridSystem, x0, mode: str, p: np.ndarray, solver: Shooting, t_max: float | None) -> Orbit | None:
    """The cycle the motion from (x0, mode) settles onto, found as soon as its returns agree to :data:`EARLY_RTOL`:
    Newton from there, verified; None (and the caller settles to 1e-7) unless that gives a *stable* cycle within
    10 % of the guessed period (not a cycle of twice or half that period).

    Settling to 1e-7 costs most of a cold :func:`find_orbit` (a cycle that contracts by a factor ρ per period
    takes ln(1e-7)/ln ρ periods); Newton converges from a few per cent as it does from 1e-7. Only a stable cycle is
    taken: a motion that passes near a saddle cycle while settling elsewhere, or near a centre, gives an
    unstable or neutral one, and the careful path decides. A motion whose returns do not agree even to EARLY_RTOL
    within ``t_max`` raises :class:`NoCycleFound` here (they would not to 1e-7 either); any other failure is the
    careful path's to report.
    """
    try:
        guess = settle(system, x0, mode, p, t_max=t_max, rtol=EARLY_RTOL)
    except NoCycleFound:
        raise  # no return even to EARLY_RTOL within t_max, so none to 1e-7: the careful path's answer, sooner
    except OrbitsError:
        return None
    if np.any(guess.durations <= 0):
        return None
    try:
        orbit = solve_guess(system, guess, p, solver.replace(method="newton"))
    except OrbitsError:
        return None
    settled = float(np.sum(guess.durations))
    try:
        stable = orbit.is_stable
    except ValueError:  # the solution collapsed onto a rest point: the careful path says what the motion does
        return None
    if not stable or abs(orbit.period - settled) > 0.1 * settled:
        return None
    return orbit.primitive()


def solve_settled(system: HybridSystem, guess: Guess, p: np.ndarray, solver: Shooting) -> Orbit:
    """:func:`solve_guess` for a guess a simulation settled onto, kept on that cycle and traversed once.

    The guess recurs to 1e-7, yet IPOPT can move it to another solution (its bound push lifts very short
    durations off zero); when the period moves by more than 1e-3, Newton from the guess itself decides.
    """
    orbit = solve_guess(system, guess, p, solver)
    settled_period = float(np.sum(guess.durations))
    if solver.method == "ipopt" and abs(orbit.period - settled_period) > 1e-3 * settled_period:
        try:
            return solve_guess(system, guess, p, solver.replace(method="newton")).primitive()
        except OrbitNotFound:
            pass
    return orbit.primitive()


CENTRE_TOL = 1e-8
"""A guess whose return map has a multiplier within this of 1, besides the trivial one, lies on a continuum of
cycles. Guesses from settling recur to 1e-7, so isolated cycles with |μ − 1| > 1e-8 are not mistaken for one
unless they attract slower than 1e-8 per period (they would not have settled)."""


def refuse_centre(system: HybridSystem, guess: Guess, p: np.ndarray) -> None:
    """Raise :class:`NoCycleFound` (status ``"centre"``) when the guess's cycle belongs to a continuum.

    On a centre every nearby start is periodic too: the return map has a multiplier μ = 1 besides
    the trivial one (an extra null direction of the shooting Jacobian), so no cycle there is isolated
    and the shooting equations do not determine one. The multipliers are those of the guess's own
    monodromy matrix (saltation included).
    """
    if np.any(guess.durations <= 0):
        return
    try:
        mu = Orbit(system, guess.signature, guess.states, guess.durations, p, np.nan).multipliers
    except ValueError:  # the field vanishes at the first state: the equilibrium checks deal with it
        return
    near = mu[np.abs(mu - 1.0) <= CENTRE_TOL]
    if near.size:
        period = float(np.sum(guess.durations))
        raise NoCycleFound(
            f"the motion from this start lies on a centre, a continuum of cycles: the cycle through it (period "
            f"{period:.9g}, {len(guess.signature)} segments) has a multiplier {near[0].real:.12g} = 1 besides the "
            "trivial one, so neighbouring starts are periodic too and no cycle here is isolated; orbits.census "
            "names the starts that lie on it",
            status="centre", details={"period": period, "signature": guess.signature.as_list(),
                                      "states": guess.states.tolist(), "durations": guess.durations.tolist()})


def solve_guess(system: HybridSystem, guess: Guess, p: np.ndarray, solver: Shooting) -> Orbit:
    """Shooting, polish and verification of one guess (the part of :func:`find_orbit` after the guess)."""
    deadline = time.perf_counter() + solver.time_limit
    problem = shooting_problem(system, guess.signature, nodes_for(system, guess.signature, guess.durations, p))
    z = problem.pack(guess.states, guess.durations, p)
    # the guess sets the units of both solvers: measured at a solution that has collapsed (onto an equilibrium,
    # a point) the amplitudes would vanish and the collapse could not be recognised as a solution
    scales = problem.scales(z, p)
    if solver.method == "ipopt":
        z = problem.solve_ipopt(z, p, solver, scales=scales)
    tol = problem.polish_tolerance(solver.tol)
    result = problem.newton(z, p, tol=tol, max_iter=solver.max_newton, deadline=deadline, scales=scales)
    if result.timed_out:
        raise OrbitNotFound(f"the time limit of {solver.time_limit:g} s (Shooting.time_limit) ran out during the Newton "
                            f"polish, at relative residual {result.residual:.3e} after {result.iterations} iterations; "
                            "raise it or start from a better guess", status="time limit")
    if not result.converged:
        F, J = problem.residual(result.z, p)
        worst = int(np.argmax(np.abs(F) / scales.F))
        cond = np.linalg.cond(J * (scales.z[None, :] / scales.F[:, None]))
        raise OrbitNotFound(
            f"Newton polish stopped at relative residual {result.residual:.3e} > tol {tol:.1e} after {result.iterations} "
            f"iterations (largest: {problem.describe_row(worst)}; cond(J) = {cond:.2e} in scaled variables); the orbit "
            "may be degenerate here or the guess too far", status="newton")
    return verified_orbit(problem, result.z, p)


def verified_orbit(problem: ShootingProblem, z: np.ndarray, p: np.ndarray) -> Orbit:
    """The :class:`Orbit` of a solution z of ``problem``'s equations, once it is shown to be one.

    Its ``residual`` is measured here, relative (:meth:`ShootingProblem.relative_residual`), whatever solver found
    z.

    Raises
    ------
    NoCycleFound
        The solution is an equilibrium, or has collapsed onto a point (the limit of a Zeno motion).
    AdmissibilityError
        A segment crosses a guard it should stop at, a duration is negative, a condition fails.
    """
    system, signature = problem.system, problem.signature
    states, durations = problem.unpack(z)
    arcs = problem.node_states(z)
    _refuse_equilibrium(problem, z, p)
    problems = violations(Stepper(system, p), signature, problem.transitions, states, durations, arcs=arcs)
    if problems:
        raise AdmissibilityError("the shooting solution is not an orbit of the system: " + "; ".join(problems),
                                 status="inadmissible", details={"violations": problems})
    _refuse_collapse(system, signature, states, durations, p)
    return Orbit(system, signature, states, durations, p, problem.relative_residual(z, p), arcs)


EQUILIBRIUM_TOL = 1e-9
"""A solution is at rest when over the system's time scale the field would move every segment start by less than
this fraction of the solution's size (see :func:`_refuse_equilibrium`): zero to rounding, in any units."""


def _refuse_equilibrium(problem: ShootingProblem, z: np.ndarray, p: np.ndarray) -> None:
    """A solution whose every segment starts at rest (f = 0) is an equilibrium, which satisfies any
    signature's equations with arbitrary durations: it is not a cycle.

    Rest is judged in the system's own units: with τ = 1/ρ its time scale there (ρ the largest spectral radius of
    J = ∂f/∂x at the segment starts; the period when ρ = 0, as for pure integrators), every segment start x has
    ‖f(x)‖∞ τ ≤ :data:`EQUILIBRIUM_TOL` max(‖x‖∞, ‖|J| |x| + |f − J x|‖∞ τ): the field is negligible against where
    the state is and against the terms that cancel in it (for an affine mode |A| |x| + |b|). Both sides change
    alike when the unit of time or the unit of all states changes, unlike the absolute 1e-9 (1 + ‖x‖) this
    replaces. Not the period alone: on an equilibrium the durations are arbitrary (Newton may leave one at 1e3 τ).
    """
    system, signature = problem.system, problem.signature
    states, durations = problem.unpack(z)
    rho = problem.rate(z, p)
    period = float(np.sum(np.maximum(durations, 0.0)))
    tau = 1.0 / rho if rho > 0 else (period if period > 0 else 1.0)
    size = float(np.max(np.abs(states)))
    fns = functions_of(system)
    speeds, rest = [], True
    for seg, x in zip(signature, states):
        f = fns.rhs(seg.mode)(x, p)[0]
        J = np.atleast_2d(fns.jacobian(seg.mode)(x, p)[0])
        terms = np.abs(J) @ np.abs(x) + np.abs(f - J @ x)
        speeds.append(float(np.max(np.abs(f))))
        rest = rest and speeds[-1] * tau <= EQUILIBRIUM_TOL * max(size, float(np.max(terms)) * tau)
    if rest:
        raise NoCycleFound(
            f"the shooting solution collapsed onto an equilibrium (x = {np.round(states[0], 10).tolist()}, |f| ≤ "
            f"{max(speeds):.1e} at every segment start): no cycle with the signature {signature} near this guess; "
            f"{CENSUS_HINT}",
            status="equilibrium", details={"state": states[0].tolist(), "mode": signature[0].mode})


COLLAPSE_RATIO = 1e-4
"""An orbit whose period is below this fraction of its modes' fastest time scale has collapsed onto a point.
Measured on the relay around 1/(s+1)²: Newton and IPOPT land on such arcs with Tρ = 6e-8 and 8e-6."""


def _refuse_collapse(system: HybridSystem, signature: Signature, states: np.ndarray, durations: np.ndarray,
                     p: np.ndarray) -> None:
    """Refuse an orbit whose period T is negligible against its modes' fastest time scale 1/ρ,
    ρ = max over segments of the spectral radius of ∂f/∂x at the segment's start: T ρ < COLLAPSE_RATIO.

    Such a solution is the limit point of a Zeno motion (a relay around a plant of relative degree two
    switches ever faster into the origin, and there every short symmetric arc nearly closes) or of an
    equilibrium on a switching surface: its equations hold to rounding because the event crossings are
    nearly tangent, not because a cycle exists."""
    fns = functions_of(system)
    rate = max(float(np.max(np.abs(np.linalg.eigvals(fns.jacobian(seg.mode)(x, p)[0])), initial=0.0))
               for seg, x in zip(signature, states))
    period = float(np.sum(durations))
    if rate > 0 and period * rate < COLLAPSE_RATIO:
        raise NoCycleFound(
            f"the shooting solution collapsed onto a point: its period {period:.3e} is {period * rate:.1e} of the "
            f"fastest time scale of its modes (1/|λ|max = {1 / rate:.3g}); it is the limit of a Zeno motion or of an "
            f"equilibrium on a switching surface, not a cycle (x ≈ {np.round(states[0], 12).tolist()}); {CENSUS_HINT}",
            status="collapsed")


def _guess(system, signature, x0, mode, p, states, durations, t_max) -> Guess:
    if signature is None:
        if states is not None or durations is not None:
            raise ModelError("states and durations make a guess only together with a signature")
        if x0 is None or mode is None:
            raise ModelError("without a signature, give x0 and mode: the simulation starts there and settles")
        return settle(system, x0, mode, p, t_max=t_max)
    sig = signature if isinstance(signature, Signature) else Signature(signature)
    transitions_of(system, sig)
    if states is not None or durations is not None:
        if states is None or durations is None:
            raise ModelError("give both states and durations as the guess, or x0 to follow the signature from")
        states, durations = numbers(states, "states"), numbers(durations, "durations")
        if states.shape != (len(sig), system.n) or durations.shape != (len(sig),):
            raise ModelError(f"the guess does not fit the signature of {len(sig)} segments and {system.n} states: states "
                             f"have shape {states.shape} (need {(len(sig), system.n)}), durations {durations.shape} "
                             f"(need {(len(sig),)})")
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(durations))):
            raise ModelError("the guess (states and durations) must be finite")
        return Guess(sig, states, durations)
    if x0 is None:
        raise ModelError("with a signature, give x0 (the state where segment 1 starts) or states and durations")
    if mode is not None and mode != sig[0].mode:
        raise ModelError(f"mode {mode!r} is not the first segment's mode {sig[0].mode!r}")
    return follow(system, sig, x0, p, t_max=t_max)


def numbers(values, what: str) -> np.ndarray:
    """``values`` as a float array, or a ModelError naming ``what``."""
    try:
        return np.asarray(values, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be numbers (an array), got {values!r}") from None
