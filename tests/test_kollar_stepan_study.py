"""The Kollár–Stépán study's section 4 against references written here: where the cycle branch ends (the
linear stability boundary from the roots of the characteristic polynomial, a SciPy run of the last cycle),
where the slowest contact eigenvalue turns complex (the same roots), and the census basin fractions of the
border equilibrium and the cycle (every start re-run by SciPy on the three zone fields assembled here from
the sympy derivation). Also: the claims table never turns a branch that stopped into a boundary of
existence, and the sampled-data study's chaos verdict says what was computed."""

from functools import lru_cache

import numpy as np
import pandas as pd
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from orbits.models.kollar_stepan import LAB, P0, characteristic_coefficients, derivation, zone_of
from orbits.studies import kollar_stepan as study
from orbits.studies import kollar_stepan_sampled as sampled

R0 = LAB["r0"]
BORDER = np.array([0.0, R0, 0.0, 0.0])


# ---------------------------------------------------------------------- references
def roots(P, D) -> np.ndarray:
    """Roots of the characteristic polynomial of the system without backlash (sympy-derived coefficients)."""
    lam = np.roots([1.0, *characteristic_coefficients(P, D)])
    return lam[np.argsort(-lam.real)]


def linear_boundary_by_roots(D, lo, hi) -> float:
    return brentq(lambda P: roots(P, D).real.max(), lo, hi, xtol=1e-14, rtol=1e-15)


@lru_cache(maxsize=1)
def _jacobian():
    import sympy as sp

    sy, Delta_dd, phi_dd = derivation()
    P, D, s = sp.symbols("P D s")
    z = sp.symbols("phi Delta dphi dDelta")
    sub = {sy["R_s"]: s * z[1], sy["Q"]: P * z[0] + D * z[2], sy["phi"]: z[0], sy["dDelta"]: z[3]}
    J = sp.Matrix([z[2], z[3], phi_dd.subs(sub), Delta_dd.subs(sub)]).jacobian(list(z))
    J = J.subs({sy[k]: LAB[k] for k in ("M", "m", "l", "m_m", "r_m", "R_w", "r_w", "g", "K")})
    return sp.lambdify([P, D, s], J, "numpy")


def zone_fields(P, D):
    """ż in the three belt zones, from the derivation: A (z ∓ z*) with the belt engaged, A_slack z in the slack."""
    A = np.array(_jacobian()(P, D, LAB["s"]), float)
    A_slack = np.array(_jacobian()(P, D, 0.0), float)
    return {"right": lambda t, z: A @ (z - BORDER), "left": lambda t, z: A @ (z + BORDER),
            "free": lambda t, z: A_slack @ z}


def _guard(value, direction):
    def g(t, z):
        return value(z)
    g.terminal, g.direction = True, direction
    return g


EXITS = {"right": [(_guard(lambda z: z[1] - R0, -1), "free")], "left": [(_guard(lambda z: z[1] + R0, +1), "free")],
         "free": [(_guard(lambda z: z[1] - R0, +1), "right"), (_guard(lambda z: z[1] + R0, -1), "left")]}


def border_distance(z) -> float:
    """max-norm distance of z from the nearer border equilibrium ±z*."""
    return float(min(np.max(np.abs(z - BORDER)), np.max(np.abs(z + BORDER))))


def reference_run(P, D, z0, t_end, zone=None):
    """SciPy DOP853 zone by zone (from ``zone``, by default the zone of z0) with terminal events on Δ = ±r0;
    stops early when the state comes within 1e-10 × (its start's distance from z*) of ±z* (rest at a
    border equilibrium, to rounding). Returns (zone entries [(t, zone)], final time, final state)."""
    fields = zone_fields(P, D)
    z, zone, t = np.asarray(z0, float), zone or zone_of(z0[1]), 0.0
    size = float(np.max(np.abs(z - BORDER)))
    rest = _guard(lambda x: border_distance(x) - 1e-10 * size, -1)
    entries = [(0.0, zone)]
    while t < t_end:
        events = [g for g, _ in EXITS[zone]] + [rest]
        sol = solve_ivp(fields[zone], (t, t_end), z, method="DOP853", rtol=1e-11, atol=1e-16, events=events)
        t, z = sol.t[-1], sol.y[:, -1]
        hit = [k for k, te in enumerate(sol.t_events) if len(te)]
        if not hit or hit[0] == len(events) - 1:
            break
        zone = EXITS[zone][hit[0]][1]
        entries.append((t, zone))
    return entries, t, z


def reference_fate(P, D, z0, t_end=8.0):
    """'equilibrium' (rest at ±z* to 1e-10 of the start's distance from z*) or 'cycle' (both spring zones
    entered over the second half, with the period from the last entries into the right zone), else 'undecided'."""
    entries, t, z = reference_run(P, D, z0, t_end)
    size = float(np.max(np.abs(np.asarray(z0) - BORDER)))
    if border_distance(z) <= 1.01e-10 * size:
        return "equilibrium", np.nan
    late = [(te, zn) for te, zn in entries if te > t_end / 2]
    if {"left", "right"} <= {zn for _, zn in late}:
        right = [te for te, zn in late if zn == "right"]
        return "cycle", float(np.mean(np.diff(right[-4:])))
    return "undecided", np.nan


def reference_scale_free(P, D, y0, t_end=60.0):
    """The motion of y = z − z* on the linear zone fields (no offset in the guard y_Δ = 0), renormalised to unit
    size after every segment: 'converges' once its true size is below 1e-30 of the start's, 'leaves' when y_Δ
    reaches −2 r0 (the other border), else 'undecided'."""
    A = np.array(_jacobian()(P, D, LAB["s"]), float)
    A_slack = np.array(_jacobian()(P, D, 0.0), float)
    y, t = np.asarray(y0, float), 0.0
    size0 = log_size = np.log(np.max(np.abs(y)))
    y = y / np.max(np.abs(y))
    engaged = y[1] > 0
    while t < t_end:
        def cross(t, z):
            return z[1]
        cross.terminal, cross.direction = True, (-1 if engaged else +1)

        size = np.exp(log_size)

        def far(t, z, size=size):
            return z[1] * size + 2 * R0
        far.terminal, far.direction = True, -1
        M = A if engaged else A_slack
        sol = solve_ivp(lambda t, z, M=M: M @ z, (t, min(t_end, t + 0.5)), y, method="DOP853", rtol=1e-12, atol=1e-15,
                        events=[cross] + ([] if engaged else [far]))
        t, y = sol.t[-1], sol.y[:, -1]
        if not engaged and len(sol.t_events[1]):
            return "leaves"
        if len(sol.t_events[0]):
            engaged = not engaged
        scale = np.max(np.abs(y))
        y, log_size = y / scale, log_size + np.log(scale)
        if log_size < size0 + np.log(1e-30):
            return "converges"
    return "undecided"


# ---------------------------------------------------------------------- 4: the upper end of the branch
def test_slowest_contact_eigenvalue_turns_complex_at_P_c():
    for D in (0.2, 0.5):
        P_c = study.contact_complex_P(D)
        lam = roots(P_c, D)
        real = lam[np.abs(lam.imag) < 1e-9 * np.abs(lam)]
        pair = lam[np.abs(lam.imag) >= 1e-9 * np.abs(lam)]
        assert real.real.max() == pytest.approx(pair.real.max(), rel=1e-9)  # a real root and a pair level
        for P, real_leads in ((0.99 * P_c, True), (1.01 * P_c, False)):
            lead = roots(P, D)[0]
            assert (abs(lead.imag) < 1e-9 * abs(lead)) == real_leads
    np.testing.assert_allclose(np.sort_complex(study.contact_eigenvalues(2.0, 0.2)), np.sort_complex(roots(2.0, 0.2)),
                               rtol=1e-10)


@pytest.fixture(scope="module")
def upper_end():
    P_lin = linear_boundary_by_roots(0.2, 5.0, 20.0)
    branch, info = study.follow_to_end(study.symmetric_cycle(5.0, 0.2), P_lin)
    return P_lin, branch, info


def test_the_cycle_branch_ends_at_the_linear_stability_boundary(upper_end):
    P_lin, branch, info = upper_end
    assert all(p.value < P_lin for p in branch.points)
    assert info["a_last"] > 1000  # Δ_pp more than a thousand slack widths
    assert info["P_end"] == pytest.approx(P_lin, rel=1e-7)
    assert info["mu_end"] == pytest.approx(1.0, abs=1e-6)
    omega = roots(P_lin, 0.2).imag.max()
    assert info["T_end"] == pytest.approx(2 * np.pi / omega, rel=1e-8)
    assert study.linear_end(0.2, 5.0)[0] == pytest.approx(P_lin, rel=1e-12)
    assert study.linear_end(0.2, 5.0)[1] == pytest.approx(P_lin, rel=1e-12)


def test_the_last_cycle_of_the_branch_is_a_cycle_of_the_reference(upper_end):
    P_lin, branch, info = upper_end
    p = branch.points[-1]
    x0 = p.states[0]
    modes = [seg.mode for seg in p.signature]
    entries, t, z = reference_run(p.value, 0.2, x0, p.period, zone=modes[0])
    np.testing.assert_allclose(z, x0, atol=1e-8 * np.max(np.abs(x0)))
    assert [zone for _, zone in entries][:len(modes)] == modes


def test_a_stopped_branch_is_never_called_an_end_of_existence():
    row = {"D": 0.2, "P_homoclinic": 0.72, "P_end": np.nan, "P_linear_rh": 10.257, "P_linear_eig": 10.257,
           "stop_high": "step fell below ds_min = 1e-09: the corrector did not converge"}
    computed, verdict = study.end_verdict(pd.DataFrame([row]))
    assert "not followed" in computed and "corrector" in computed
    assert not verdict.startswith("confirmed")
    short = {**row, "P_end": 9.882, "mu_end": 0.9, "T_end": 0.17, "T_linear": 0.165, "P_last": 9.88, "a_last": 25.0,
             "mu_last": 0.9, "by_growth": True}  # an amplitude limit met far from P_lin
    assert not study.end_verdict(pd.DataFrame([short]))[1].startswith("confirmed")
    solver = {**short, "P_end": 10.257, "mu_end": 1.0, "by_growth": False}  # the right numbers, but a solver stopped it
    computed, verdict = study.end_verdict(pd.DataFrame([solver]))
    assert not verdict.startswith("confirmed") and "stopped before its amplitude limit" in computed
    assert study.end_verdict(pd.DataFrame([{**solver, "by_growth": True}]))[1].startswith("confirmed")


# ---------------------------------------------------------------------- 4c: two attractors
@pytest.mark.slow  # a few seconds: the slow tier
@pytest.mark.parametrize("P, D, n, n_tilt, both", [(2.0, 0.2, 16, 4, True), (3.0, 0.2, 8, 0, False)])
def test_census_basin_fractions_against_scipy(P, D, n, n_tilt, both):
    census, box, row = study.basin_census(P, D, n, n_tilt)
    X = box.points()
    assert np.all(X[:, 1] > R0)  # the box lies on the contact side
    assert len(census.outcomes) == n + n_tilt
    fates = [reference_fate(P, D, o.start) for o in census.outcomes]
    for o, (fate, period) in zip(census.outcomes, fates):
        assert o.kind == fate
        if fate == "cycle":
            assert census.cycles[o.cycle].period == pytest.approx(period, rel=1e-6)
            assert census.cycles[o.cycle].is_stable
    np.testing.assert_array_equal([o.start for o in census.outcomes[:n]], X)
    to_eq = np.mean([f == "equilibrium" for f, _ in fates[:n]])
    assert row["to_border_equilibrium"] == pytest.approx(to_eq)
    assert row["to_cycle"] == pytest.approx(1 - to_eq)
    assert row["unstable_cycles"] == 0
    if n_tilt:  # generic starts: at rest in the slack, slightly tilted
        assert all(f == "cycle" for f, _ in fates[n:]) and row["tilt_to_cycle"] == 1.0
    if both:  # below P_c: both attractors take an open share of the box
        assert 0 < to_eq < 1
    else:  # above P_c: no start stays at the equilibrium
        assert to_eq == 0


def test_scale_free_runs_against_scipy():
    """Below P_c some starts of the box converge to z*, above it none; SciPy on y = z − z* agrees start by start."""
    P_c = study.contact_complex_P(0.2)
    for ratio, converging in ((0.9, True), (1.05, False)):
        P = ratio * P_c
        X = study.basin_box(P, 0.2, 8).points()
        fates = [study.scale_free_fate(P, 0.2, x) for x in X]
        assert ("converges" in fates) == converging and "undecided" not in fates
        for x, fate in zip(X, fates):
            assert reference_scale_free(P, 0.2, x - BORDER) == fate


def test_bistability_is_claimed_only_where_the_census_shows_it():
    fig2 = pd.DataFrame([{"D": 0.2, "P_homoclinic": 0.722}])
    rows = [{"P": 2.0, "D": 0.2, "n": 32, "to_border_equilibrium": 0.8, "to_cycle": 0.2, "cycles": 1,
             "leading_contact_real": True},
            {"P": 3.0, "D": 0.2, "n": 16, "to_border_equilibrium": 0.0, "to_cycle": 1.0, "cycles": 1,
             "leading_contact_real": False}]
    computed, verdict = study.band_verdict(pd.DataFrame(rows), fig2)
    assert verdict.startswith("confirmed") and "n = 32" in computed and "box" in computed
    one_attractor = [{**rows[0], "to_border_equilibrium": 0.0, "to_cycle": 1.0}, rows[1]]
    assert not study.band_verdict(pd.DataFrame(one_attractor), fig2)[1].startswith("confirmed")
    leak_above = [rows[0], {**rows[1], "to_border_equilibrium": 0.1, "to_cycle": 0.9}]
    assert not study.band_verdict(pd.DataFrame(leak_above), fig2)[1].startswith("confirmed")
    cone_only = [{**rows[0], "to_border_equilibrium": 1.0, "to_cycle": 0.0, "n_tilt": 8, "tilt_to_cycle": 1.0}, rows[1]]
    assert study.band_verdict(pd.DataFrame(cone_only), fig2)[1].startswith("confirmed")  # the tilts find the cycle
    free = pd.DataFrame([{"D": 0.2, "P_over_P_c": 0.9, "converges": 0.8}, {"D": 0.2, "P_over_P_c": 1.05, "converges": 0.0}])
    assert study.band_verdict(pd.DataFrame(rows), fig2, free)[1].startswith("confirmed")
    beyond = free.assign(converges=[0.8, 0.2])  # a basin that outlives P_c
    assert not study.band_verdict(pd.DataFrame(rows), fig2, beyond)[1].startswith("confirmed")


# ---------------------------------------------------------------------- the sampled study's chaos verdict
def test_the_lyapunov_verdict_says_what_was_computed():
    quiet = pd.DataFrame([{"P": 0.2, "D": 0.05, "system": "paper's map", "steps": 4000, "lambda1": 0.0007,
                           "stderr1": 0.0037},
                          {"P": 0.2, "D": 0.05, "system": "exact sampled-data", "steps": 600, "lambda1": 0.0018,
                           "stderr1": 0.0051}])
    text = sampled.answer(quiet)
    assert "none is detected" in text and "4000 steps" in text and "600 steps" in text
    assert "not chaotic" not in text and "does not exclude chaos" in text
    assert sampled.upper_bound(quiet) == pytest.approx(0.0018 + 2 * 0.0051)
    loud = quiet.assign(lambda1=[0.05, 0.0018])
    assert "chaos is possible" in sampled.answer(loud)


def test_P_c_lies_between_P0_and_the_linear_boundary():
    for D in (0.2, 0.5):
        assert P0() < study.contact_complex_P(D) < linear_boundary_by_roots(D, 2.0, 40.0)
