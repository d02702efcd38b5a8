"""Deflated Newton: solutions of the shooting equations other than the ones already known.

Farrell, Birkisson & Funke (SIAM J. Sci. Comput. 37, 2015): to find a root of F other than the known
z_1, …, z_k, apply Newton's method to

    G(z) = M(z) F(z),        M(z) = Π_i (‖z − z_i‖^(−q) + σ),

whose roots are F's roots other than the z_i (M blows up there, so Newton is repelled from them).
With ∇M = M Σ_i −q ‖z − z_i‖^(−q−2) (z − z_i) / (‖z − z_i‖^(−q) + σ), the Newton step solves

    (M J + F ∇Mᵀ) δ = −M F    ⇔    (J + F wᵀ) δ = −F,    w = ∇M / M,

a rank-one update of the ordinary step (q = 2, σ = 1 as in the paper). On a shooting problem the
known roots enter in every rotation that maps the signature onto itself, so that the same orbit
started at another segment is deflated too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .shooting import ShootingProblem

POWER = 2.0
SHIFT = 1.0
FAR = 1e100
"""Iterates this far from a known root have diverged: the run stops (before any arithmetic overflows)."""


@dataclass(frozen=True)
class DeflatedResult:
    """The end of a deflated Newton run: ``z``, its residual ‖F‖∞, iterations, whether ‖F‖∞ ≤ tol."""

    z: np.ndarray
    residual: float
    iterations: int
    converged: bool


def deflated_newton(problem: ShootingProblem, z0: np.ndarray, p: np.ndarray, known: list[np.ndarray], *,
                    tol: float = 1e-12, max_iter: int = 60, power: float = POWER, shift: float = SHIFT) -> DeflatedResult:
    """Newton's method on M(z) F(z) from z0, with the roots ``known`` deflated (see the module docstring).

    Parameters
    ----------
    problem : the shooting problem F(z, p) = 0 of one signature.
    z0 : starting point, shape (problem.nz,).
    p : parameter vector.
    known : roots to avoid, each of shape (problem.nz,).
    tol : ‖F‖∞ that counts as a root; max_iter : iteration budget.

    Returns
    -------
    DeflatedResult
        The iterate with the smallest ‖F‖∞ (``converged`` when it is ≤ tol).
    """
    z = np.array(z0, dtype=float)
    best = DeflatedResult(z.copy(), np.inf, 0, False)
    for it in range(max_iter + 1):
        F, J = problem.residual(z, p)
        if not np.all(np.isfinite(F)):
            break
        r = float(np.max(np.abs(F))) if F.size else 0.0
        if r <= tol and _near_known(z, known):  # a known root to rounding: deflation exists to avoid it
            break
        if r < best.residual:
            best = DeflatedResult(z.copy(), r, it, r <= tol)
        if r <= tol or it == max_iter:
            break
        w = np.zeros_like(z)
        for zi in known:
            d = z - zi
            dist = float(np.max(np.abs(d)))
            if dist == 0.0 or not np.isfinite(dist) or dist > FAR:
                return best
            dist = dist * float(np.linalg.norm(d / dist))  # the 2-norm without overflow
            # w_i = −q d ‖d‖^(−q−2) / (‖d‖^(−q) + σ), written to stay finite for ‖d‖ → 0
            w += -power * d / (dist ** 2 * (1.0 + shift * dist ** power))
        try:
            step = np.linalg.solve(J + np.outer(F, w), -F)
        except np.linalg.LinAlgError:
            step = np.linalg.lstsq(J + np.outer(F, w), -F, rcond=None)[0]
        if not np.all(np.isfinite(step)):
            break
        z = z + step
    return best


def _near_known(z: np.ndarray, known: list[np.ndarray], rtol: float = 1e-8) -> bool:
    size = max(1.0, float(np.max(np.abs(z))))
    return any(float(np.max(np.abs(z - zi))) <= rtol * size for zi in known)


def rotations(problem: ShootingProblem, states: np.ndarray, durations: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
    """The shooting vectors of one orbit (segment start states (N, n), durations (N,)) in every rotation
    k with ``signature.rotated(k) == signature``: the same orbit written from another first segment."""
    sig, N = problem.signature, problem.N
    out = []
    for k in range(N):
        if sig.rotated(k) == sig:
            order = np.roll(np.arange(N), -k)
            out.append(problem.pack(states[order], durations[order], p))
    return out
