"""The matrix exponential as a CasADi SX expression (the PyPI CasADi has no working ``expm``).

For a square X, exp(X) = (exp(X / 2^s))^(2^s). We evaluate F = exp(Y) − I for Y = X / 2^s by its
Taylor polynomial of degree q (Horner form), then square s times in the form

    F ← 2F + F²,          since (I + F)² = I + (2F + F²),

which keeps F, not I + F, and so keeps its full relative accuracy when X is small: a fixed, generous
number of squarings then costs accuracy nowhere, and one expression graph serves every ‖X‖ up to
2^s θ. With q = 14 and θ = ‖Y‖ ≤ 1/4 the truncation error is below θ^15/15! ≈ 8e-22.
"""

from __future__ import annotations

import casadi as ca

SQUARINGS = 40
"""Squarings of the fixed graph; exact to rounding for ‖X‖₁ ≤ 2^40 / 4 ≈ 2.7e11."""
TAYLOR_DEGREE = 14
THETA = 0.25
MAX_NORM = THETA * 2.0**SQUARINGS
"""The largest ‖X‖₁ the graph covers; callers check ‖A‖₁ T against it."""


def expm_minus_identity(X: ca.SX, squarings: int = SQUARINGS, degree: int = TAYLOR_DEGREE) -> ca.SX:
    """F = exp(X) − I as an SX expression, by Taylor degree ``degree`` and ``squarings`` squarings."""
    n = X.shape[0]
    if X.shape != (n, n):
        raise ValueError(f"expm needs a square matrix, got {X.shape}")
    Y = X / 2.0**squarings
    eye = ca.SX.eye(n)
    P = eye
    for k in range(degree, 1, -1):
        P = eye + ca.mtimes(Y, P) / k
    return squared_minus_identity(ca.mtimes(Y, P), squarings)


def squared_minus_identity(F: ca.SX, squarings: int = SQUARINGS) -> ca.SX:
    """exp(2^s Y) − I from F = exp(Y) − I, by F ← 2F + F² repeated s = ``squarings`` times."""
    for _ in range(squarings):
        F = 2 * F + ca.mtimes(F, F)
    return F


def expm(X: ca.SX, squarings: int = SQUARINGS, degree: int = TAYLOR_DEGREE) -> ca.SX:
    """exp(X) as an SX expression (see :func:`expm_minus_identity`)."""
    return ca.SX.eye(X.shape[0]) + expm_minus_identity(X, squarings, degree)
