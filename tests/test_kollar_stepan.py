"""Kollár & Stépán: the derived equations against eq. (3), the linear chart against eigenvalues, the
symmetric cycle's symmetry (eqs. 8–9) and multipliers, and the long-period cycles near the homoclinic
point checked by the simulator."""

from pathlib import Path

import numpy as np
import pytest

import orbits
from helpers import fd_monodromy, sorted_eigs
from orbits.models.kollar_stepan import LAB, P0, derivation, hurwitz_stable, kollar_stepan, linear_matrix

ROOT = Path(__file__).resolve().parents[1]
SYSTEM = kollar_stepan()


def test_derived_equations_give_eq_3():
    import sympy as sp

    from orbits.models.kollar_stepan import characteristic_polynomial  # noqa: F401  (builds from the derivation)
    sy, Delta_dd, phi_dd = derivation()
    P, D, s, lam = sp.symbols("P D s lambda")
    z = sp.symbols("phi Delta dphi dDelta")
    sub = {sy["R_s"]: s * z[1], sy["Q"]: P * z[0] + D * z[2], sy["phi"]: z[0], sy["dDelta"]: z[3]}
    A = sp.Matrix([z[2], z[3], phi_dd.subs(sub), Delta_dd.subs(sub)]).jacobian(list(z))
    c0 = sp.Poly(sp.expand((lam * sp.eye(4) - A).det()), lam).all_coeffs()[-1]
    eq3 = (sy["m"] + sy["M"] + sy["m_m"] * sy["r_w"] ** 2 / (2 * sy["R_w"] ** 2)) * sy["g"] * sy["r_m"] * sy["R_w"] / sy["r_w"]
    (root,) = sp.solve(sp.Eq(c0, 0), P)
    assert sp.simplify(root - eq3) == 0
    assert P0() == pytest.approx(float(eq3.subs({sy[k]: LAB[k] for k in ("m", "M", "m_m", "r_w", "R_w", "g", "r_m")})))


def test_routh_hurwitz_region_matches_the_eigenvalues():
    rng = np.random.default_rng(3)
    checked = 0
    for P, D in zip(rng.uniform(0, 15, 80), rng.uniform(0, 2.6, 80)):
        re = np.max(np.linalg.eigvals(linear_matrix(P, D)).real)
        if abs(re) > 1e-3:
            assert bool(hurwitz_stable(P, D)) == (re < 0)
            checked += 1
    assert checked > 60
    assert all(hurwitz_stable(P, D) for P, D in [(0.2, 0.05), (5.0, 0.5)])  # the paper's example points
    assert not hurwitz_stable(0.9 * P0(), 0.5)


@pytest.fixture(scope="module")
def cycle():
    return orbits.find_orbit(SYSTEM, x0=[0.01, 0, 0, 0], mode="free", params={"P": 1.0, "D": 0.2})


def test_symmetric_cycle_satisfies_eqs_8_and_9(cycle):
    right, left = cycle.signature.modes.index("right"), cycle.signature.modes.index("left")
    np.testing.assert_allclose(cycle.states[right], -cycle.states[left], atol=1e-12)
    assert cycle.states[right][1] == pytest.approx(LAB["r0"], abs=1e-15)  # Δ = r0 entering the right zone
    free = [k for k, m in enumerate(cycle.signature.modes) if m == "free"]
    assert cycle.durations[free[0]] == pytest.approx(cycle.durations[free[1]], abs=1e-12)


def test_cycle_multipliers_with_saltation_against_finite_differences(cycle):
    J = fd_monodromy(SYSTEM, cycle, h=1e-8)
    np.testing.assert_allclose(sorted_eigs(np.linalg.eigvals(J)), sorted_eigs(cycle.monodromy_eigenvalues), atol=1e-5)
    assert cycle.is_stable


@pytest.mark.slow  # about 50 s: a continuation to period 200
def test_long_period_cycles_near_the_homoclinic_point_are_real(cycle):
    branch = orbits.continuation(cycle, "P", (0.126, 1.0), direction=-1, period_limit=200.0, progress=False)
    h = next(e for e in branch.events if e.kind == "homoclinic")
    assert h.point.period > 10 * cycle.period
    # the first point with four times the first period: the simulator closes it in one period. (Further on,
    # a free segment of T seconds amplifies rounding by e^{5.8 T} in any simulation, 3e8 at T = 3.4 s.)
    p = min((p for p in branch.points if p.period > 4 * cycle.period), key=lambda q: q.period)
    assert p.nodes is not None and max(p.nodes) > 1  # long segments were split into sub-arcs
    sim = orbits.simulate(SYSTEM, p.states[0], p.signature[0].mode, p.period, p.orbit(SYSTEM).params)
    np.testing.assert_allclose(sim.final_state, p.states[0], atol=1e-8)
    assert 0 < p.value - h.value < 1e-2
    # every point is admissible when checked sub-arc by sub-arc
    from orbits.admissibility import violations
    from orbits.simulate import Stepper
    for q in branch.points[::10]:
        o = q.orbit(SYSTEM)
        assert violations(Stepper(SYSTEM, q.p), q.signature, o.transitions, q.states, q.durations, arcs=o.arcs) == []

