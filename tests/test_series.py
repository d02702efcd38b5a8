"""Shen & Wang's resolvent series (orbits.series) against independent references.

References: NumPy's characteristic polynomial from eigenvalues (np.poly), the paper's own equations
(B2, B5, B6, C4–C9) written out here, the closed-form resolvent from the roots, SciPy's and mpmath's
matrix exponentials, and solve_ivp on the paper's eq. (21).
"""

import math

import casadi as ca
import mpmath
import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import quad, solve_ivp

import orbits
from orbits import series
from orbits.functions import functions_of
from orbits.models.shen_wang import at_rest, shen_wang

U = np.finfo(float).eps
PAPER = {"alpha": 0.05, "eta": 0.1, "Ti": 3.0, "Td": 1.6, "Kv": 0.7, "beta": 1.0, "delta": 1.0}
"""Shen–Wang parameters with K_v ≠ T_d (so that only K = K_v + T_d may enter the kernel)."""


def augmented(A, b):
    n = len(b)
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    return M


def exact(A, b, x0, t):
    return (sla.expm(augmented(A, b) * t) @ np.append(x0, 1.0))[:-1]


def model_parts(system, mode, params):
    A, b = functions_of(system).affine_parts(mode)(system.param_values(params))
    return np.array(A), np.array(b)


def random_stable(seed, n, shift=0.3):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + shift) * np.eye(n)
    return A, rng.standard_normal(n), rng.standard_normal(n)


# ------------------------------------------------------------------ the recursions
@pytest.mark.parametrize("n", [1, 2, 3, 5, 7])
def test_kernel_is_the_characteristic_polynomial(n):
    A = np.random.default_rng(n).standard_normal((n, n))
    kernel, horner = series.kernel_coefficients(A)
    ref = np.poly(A)[1:]  # from the eigenvalues
    assert np.allclose(kernel, ref, rtol=1e-11, atol=1e-11)
    # the Horner matrices end in Cayley–Hamilton: A H_{n−1} + A_{n−1} I = χ(A) = 0
    assert np.max(np.abs(A @ horner[-1] + kernel[-1] * np.eye(n))) < 1e-11 * max(1.0, np.linalg.norm(A, 1)) ** n


def test_resolvent_recursion_is_appendix_B2():
    A0, A1, A2 = 2.3, 1.0, 0.4
    B = list(zip(range(12), series.resolvent_coefficients([A0, A1, A2])))
    B = [v for _, v in B]
    assert B[0] == pytest.approx(-A0, rel=1e-15)  # A0 + B0 = 0
    assert B[1] == pytest.approx(-A1 - A0 * B[0], rel=1e-15)  # A1 + B1 + A0 B0 = 0
    assert B[2] == pytest.approx(-A2 - A0 * B[1] - A1 * B[0], rel=1e-15)
    for m in range(3, 12):  # B_m + A0 B_{m−1} + A1 B_{m−2} + A2 B_{m−3} = 0
        assert B[m] + A0 * B[m - 1] + A1 * B[m - 2] + A2 * B[m - 3] == pytest.approx(0.0, abs=1e-12 * abs(B[m]))


def test_resolvent_against_the_roots_and_the_integral_equation():
    """L̂(p) = pⁿ/χ(p) − 1, so L(s) = Σ λ_i^n e^{λ_i s}/χ'(λ_i); and L + K + K∗L = 0 (A3) by quadrature."""
    kernel = [2.0, 1.0, 1.0 / 2.5]  # eq. C2/C4 with K_v + T_d = 2, T_i = 2.5
    B = [b for b, _ in zip(series.resolvent_coefficients(kernel), range(80))]

    def L(s):
        return math.fsum(b * s**m / math.factorial(m) for m, b in enumerate(B))

    def K(s):
        return kernel[0] + kernel[1] * s + kernel[2] * s**2 / 2

    chi = np.array([1.0, *kernel])
    lam = np.roots(chi)
    for s in (0.0, 0.3, 1.0, 2.5):
        closed = np.sum(lam**3 * np.exp(lam * s) / np.polyval(np.polyder(chi), lam)).real
        assert L(s) == pytest.approx(closed, rel=1e-12, abs=1e-13)
        conv = quad(lambda r, s=s: K(s - r) * L(r), 0.0, s, epsabs=1e-14, epsrel=1e-13)[0]
        assert L(s) + K(s) + conv == pytest.approx(0.0, abs=1e-11)


def test_solution_coefficients_are_the_derivatives_at_zero():
    A, b, x0 = random_stable(4, 4)
    kernel, horner = series.kernel_coefficients(A)
    forcing = series.forcing_coefficients(horner, x0, b)
    C = [c for c, _ in zip(series.solution_coefficients(forcing, kernel), range(12))]
    assert np.allclose(C[0], x0, rtol=0, atol=1e-15)
    for j in range(1, 12):  # x^{(j)}(0) = A^j x0 + A^{j−1} b
        ref = np.linalg.matrix_power(A, j) @ x0 + np.linalg.matrix_power(A, j - 1) @ b
        assert np.max(np.abs(C[j] - ref)) <= 1e-12 * np.linalg.norm(A, 1) ** j * 10


def test_terms_for_is_the_smallest_count_meeting_the_tail_bound():
    for x, tol in ((0.25, U), (1.0, 1e-10), (5.0, 1e-10), (20.0, 1e-6)):
        N = series.terms_for(x, tol)

        def tail(N, x=x):
            return math.fsum(math.exp(j * math.log(x) - math.lgamma(j + 1)) for j in range(N + 1, N + 200))

        assert tail(N) <= tol * x
        assert tail(N - 2) > tol * x  # the bound is within one term of the true tail
    assert series.TERMS == series.terms_for(0.25)


# ------------------------------------------------------------------ the numeric evaluator
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("t", [0.0, 0.05, 0.7, 2.0, 5.0])
def test_series_solution_against_scipy_expm(seed, t):
    A, b, x0 = random_stable(seed, 4)
    r = series.series_solution(A, b, x0, t)
    ref = exact(A, b, x0, t)
    # the ten-digit truncation plus rounding of the largest term
    assert np.max(np.abs(r.value - ref)) <= 1e-10 * np.max(np.abs(ref)) + 20 * U * r.largest
    assert r.terms >= len(b)


def test_series_in_mpmath_against_mpmath_expm_where_float64_cancels():
    """At ρt ≈ 30 the terms reach ~e^{ρt}: float64 keeps only what u·largest allows, 40 digits keep all."""
    A, b, x0 = random_stable(7, 3, shift=1.0)
    t = 30.0 / np.max(np.abs(np.linalg.eigvals(A)))
    with mpmath.workdps(50):
        M = mpmath.matrix(augmented(A, b).tolist())
        ref = np.array([float(v) for v in (mpmath.expm(M * t) * mpmath.matrix([*x0, 1.0]))[:3]])
    with mpmath.workdps(40):
        as_mp = np.vectorize(mpmath.mpf, otypes=[object])
        r40 = series.series_solution(as_mp(A), as_mp(b), as_mp(x0), t, tol=1e-30)
        value40 = np.array([float(v) for v in r40.value])
    assert np.max(np.abs(value40 - ref)) <= 1e-15 * np.max(np.abs(ref))
    r64 = series.series_solution(A, b, x0, t)
    err = np.max(np.abs(r64.value - ref))
    assert r64.largest > 1e8 * np.max(np.abs(ref))  # the cancellation is real ...
    assert err <= 50 * U * r64.largest  # ... and the error is the rounding of the largest term


# ------------------------------------------------------------------ the paper's third-order example
@pytest.mark.parametrize("mode, x0, A2, b1, b2", [
    # region 1 (eq. 21): A2 = 1/T_i (C4); b1 = −W0 + K_v α + β − e0, b2 = −(e0 − η)/T_i (C5)
    ("slip_charge", [0.3, 0.02, 0.5], 1 / 3.0, -0.5 + 0.7 * 0.05 + 1.0 - 0.3, -(0.3 - 0.1) / 3.0),
    # region 2 (eq. 22): A2 = 0 (C6); b1 = −W − e + K_v α + β, b2 = 0 (C7)
    ("slip_dead", [0.1, -0.04, 0.6], 0.0, -0.6 + 0.7 * 0.05 + 1.0 - 0.1, 0.0),
    # region 3 (eq. 24) from e = −η: the kernel of C2; b1 = −W + K_v α + β + η, b2 = 0 (C9)
    ("slip_discharge", [-0.1, -0.03, 0.55], 1 / 3.0, -0.55 + 0.7 * 0.05 + 1.0 + 0.1, 0.0),
])
def test_appendix_C_kernel_forcing_and_solution(mode, x0, A2, b1, b2):
    system = shen_wang()
    K = PAPER["Kv"] + PAPER["Td"]
    t = 1.7
    r = series.mode_series(system, mode, x0, t, PAPER)
    assert np.allclose(r.kernel, [K, 1.0, A2], rtol=1e-15, atol=1e-16)  # C4, C6
    # the forcing of the error rate ė (state 1): b0 = ė0 (C5; C3 prints e0), b1, b2, and no t³ term
    assert [float(F[1]) for F in r.forcing] == pytest.approx([x0[1], b1, b2, 0.0], abs=1e-15)
    # B2, B5 and B6 written out: ė(t) and e(t) as the paper sums them
    B = [-K, -1.0 + K * K, None]
    B[2] = -A2 - K * B[1] - 1.0 * B[0]
    for m in range(3, 80):
        B.append(-K * B[m - 1] - 1.0 * B[m - 2] - A2 * B[m - 3])
    b0 = x0[1]
    de = (b0 * (1 + math.fsum(Bm * t ** (m + 1) / math.factorial(m + 1) for m, Bm in enumerate(B)))
          + b1 * (t + math.fsum(Bm * t ** (m + 2) / math.factorial(m + 2) for m, Bm in enumerate(B)))
          + b2 * (t**2 / 2 + math.fsum(Bm * t ** (m + 3) / math.factorial(m + 3) for m, Bm in enumerate(B))))
    Bx = [1.0, *B]  # B6 with B_{−1} = 1
    e = x0[0] + b0 * t + math.fsum((b0 * Bx[m + 1] + b1 * Bx[m] + (b2 * Bx[m - 1] if m else 0.0))
                                   * t ** (m + 2) / math.factorial(m + 2) for m in range(78))
    A, b = model_parts(system, mode, PAPER)
    ref = exact(A, b, np.array(x0), t)
    assert r.value[:2] == pytest.approx(ref[:2], abs=1e-12)
    assert [e, de] == pytest.approx(ref[:2], abs=1e-12)


def test_region_one_against_solve_ivp_of_equation_21():
    """ë + (K_v + T_d) ė + e = −(1/T_i) ∫(e − η) − W0 + K_v α + β, integrated here from the paper's text."""
    P, x0, t = PAPER, np.array([0.3, 0.02, 0.5]), 2.2

    def rhs(_, z):
        e, de, w = z
        return [de, -(P["Kv"] + P["Td"]) * de - e - w + P["Kv"] * P["alpha"] + P["beta"], (e - P["eta"]) / P["Ti"]]

    sol = solve_ivp(rhs, (0.0, t), x0, method="DOP853", rtol=1e-13, atol=1e-14)
    r = series.mode_series(shen_wang(), "slip_charge", x0, t, P)
    assert r.value == pytest.approx(sol.y[:, -1], abs=1e-11)


# ------------------------------------------------------------------ the SX flow (affine_flow="series")
@pytest.fixture(scope="module")
def series_system():
    system = shen_wang()
    system.affine_flow = "series"
    return system


@pytest.mark.parametrize("T", [1e-9, 0.3, 3.0, 30.0, 300.0])
def test_series_flow_of_every_shen_wang_mode_against_scipy(series_system, T):
    fns = functions_of(series_system)
    p = series_system.param_values(PAPER)
    x0 = np.array([0.2, -0.05, 0.4])
    for mode in series_system.modes:
        y, Phi, fy = (np.array(v) for v in fns.flow(mode)(x0, T, p))
        A, b = model_parts(series_system, mode, PAPER)
        E = sla.expm(augmented(A, b) * T)
        ref = E[:3, :3] @ x0 + E[:3, 3]
        assert np.max(np.abs(y.ravel() - ref)) <= 1e-13 * max(1.0, np.max(np.abs(ref))), mode
        assert np.max(np.abs(Phi - E[:3, :3])) <= 1e-13 * max(1.0, np.max(np.abs(E))), mode
        assert np.max(np.abs(fy.ravel() - (A @ ref + b))) <= 1e-12 * max(1.0, np.max(np.abs(ref)))


@pytest.mark.parametrize("seed", range(3))
def test_series_flow_of_a_general_affine_system(seed):
    """Five states, a stiff direction, all entries of b nonzero: the hook is model-agnostic."""
    rng = np.random.default_rng(seed)
    Q = np.linalg.qr(rng.standard_normal((5, 5)))[0]
    A = Q @ np.diag([-50.0, -1.0, -0.3, -0.7, -2.0]) @ Q.T + 0.5 * rng.standard_normal((5, 5))
    b = rng.standard_normal(5)
    system = orbits.HybridSystem([f"x{i}" for i in range(5)], name="general", affine_flow="series")
    system.add_mode("m", ca.mtimes(ca.DM(A), system.x) + ca.DM(b))
    fns = functions_of(system)
    x0 = rng.standard_normal(5)
    for T in (1e-6, 0.5, 4.0, 40.0):
        y, Phi, _ = (np.array(v) for v in fns.flow("m")(x0, T, np.zeros(0)))
        E = sla.expm(augmented(A, b) * T)
        bound = max(1e-13, 50 * U * np.linalg.norm(A, 1) * T) * max(1.0, np.max(np.abs(E)))
        assert np.max(np.abs(y.ravel() - (E[:5, :5] @ x0 + E[:5, 5]))) <= bound
        assert np.max(np.abs(Phi - E[:5, :5])) <= bound
        X = np.array(fns.samples("m", 3)(x0, T, np.zeros(0)))
        for j in range(3):
            Ej = sla.expm(augmented(A, b) * T * (j + 1) / 4)
            assert np.max(np.abs(X[:, j] - (Ej[:5, :5] @ x0 + Ej[:5, 5]))) <= bound


def test_find_orbit_and_continuation_with_the_series_give_the_expm_cycle():
    params = {"alpha": 0.05, "eta": 0.1}
    results = {}
    for flow in ("expm", "series"):
        system = shen_wang()
        system.affine_flow = flow
        x0, mode = at_rest(system, params=params)
        orbit = orbits.find_orbit(system, x0=x0, mode=mode, params=params)
        branch = orbits.continuation(orbit, "eta", (0.0, 5.0), direction=+1, ds_max=1.0, progress=False)
        graze = [e.value for e in branch.events if e.kind == "grazing"]
        results[flow] = orbit, graze
    (o1, g1), (o2, g2) = results["expm"], results["series"]
    assert str(o1.signature) == str(o2.signature)
    assert abs(o1.period - o2.period) <= 1e-10 * o1.period
    assert np.max(np.abs(o1.durations - o2.durations)) <= 1e-10
    assert np.max(np.abs(o1.multipliers - o2.multipliers)) <= 1e-9
    assert len(g1) == len(g2) == 1 and abs(g1[0] - g2[0]) <= 1e-9  # η_cr of the stop-event grazing


def test_setting_affine_flow_rebuilds_the_functions():
    system = shen_wang()
    before = functions_of(system)
    system.affine_flow = "series"
    assert functions_of(system) is not before and system.affine_flow == "series"


def test_non_affine_modes_are_integrated_under_series():
    system = orbits.HybridSystem(["x", "v"], affine_flow="series")
    x, v = system.states
    system.add_mode("pendulum", [v, -ca.sin(x)])
    y = np.array(functions_of(system).flow("pendulum")([0.1, 0.0], 1.0, np.zeros(0))[0]).ravel()
    sol = solve_ivp(lambda _, z: [z[1], -np.sin(z[0])], (0, 1), [0.1, 0.0], rtol=1e-12, atol=1e-13)
    assert y == pytest.approx(sol.y[:, -1], abs=1e-9)


# ------------------------------------------------------------------ errors
def test_bad_input_raises_model_error():
    A, b, x0 = random_stable(0, 3)
    with pytest.raises(orbits.ModelError, match="affine_flow must be one of"):
        orbits.HybridSystem(["x"], affine_flow="pade")
    system = shen_wang()
    with pytest.raises(orbits.ModelError, match="affine_flow must be one of"):
        system.affine_flow = "taylor"
    pend = orbits.HybridSystem(["x", "v"])
    pend.add_mode("pendulum", [pend.states.v, -ca.sin(pend.states.x)])
    with pytest.raises(orbits.ModelError, match="not affine"):
        series.mode_series(pend, "pendulum", [0.1, 0.0], 1.0)
    with pytest.raises(orbits.ModelError, match="unknown mode"):
        series.mode_series(system, "sliding", [0, 0, 0], 1.0)
    with pytest.raises(orbits.ModelError, match="has 2 entries"):
        series.mode_series(system, "slip_charge", [0, 0], 1.0)
    with pytest.raises(orbits.ModelError, match="square"):
        series.series_solution(np.ones((2, 3)), b, x0, 1.0)
    with pytest.raises(orbits.ModelError, match="must have 3 entries"):
        series.series_solution(A, b[:2], x0, 1.0)
    with pytest.raises(orbits.ModelError, match="finite"):
        series.series_solution(A, b, [np.nan, 0, 0], 1.0)
    with pytest.raises(orbits.ModelError, match="real numbers"):
        series.series_solution(A + 1j, b, x0, 1.0)
    with pytest.raises(orbits.ModelError, match="t must be a finite"):
        series.series_solution(A, b, x0, np.inf)
    with pytest.raises(orbits.ModelError, match="tol must lie"):
        series.series_solution(A, b, x0, 1.0, tol=0.0)
    with pytest.raises(orbits.ModelError, match="within 5 terms"):
        series.series_solution(A, b, x0, 1.0, max_terms=5)
    rho = np.max(np.abs(np.linalg.eigvals(A)))
    with pytest.raises(orbits.ModelError, match="overflowed"):
        series.series_solution(A, b, x0, 1000.0 / rho)
    with pytest.raises(orbits.ModelError, match="needs A n×n"):
        series.series_minus_identity(ca.SX.sym("A", 2, 2), ca.SX.sym("b", 3), 1.0)
    with pytest.raises(orbits.ModelError, match="finite x"):
        series.terms_for(-1.0)
