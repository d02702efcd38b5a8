"""The smoothed-spring Kollár–Stépán model against independent references: the closed form of eq. (4), the
exact piecewise-linear model away from the borders, Routh–Hurwitz for its equilibrium, and SciPy's Radau
for a cycle and its multipliers."""

import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import orbits
from orbits.functions import functions_of
from orbits.models.kollar_stepan import LAB, P0, kollar_stepan, linear_boundary, zone_of
from orbits.models.kollar_stepan_smooth import SIGNATURE, kollar_stepan_smooth, smoothed_force

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "studies"))
import kollar_stepan_smoothed as study  # noqa: E402

S, R0, D = LAB["s"], LAB["r0"], 0.2


def eq4(Delta):
    """Eq. (4) of the paper, the exact backlash spring."""
    return np.where(Delta >= R0, S * (Delta - R0), np.where(Delta <= -R0, S * (Delta + R0), 0.0))


def force(Delta, w):
    return np.array(ca.DM(smoothed_force(ca.DM(Delta), S, R0, w))).ravel()


@pytest.mark.parametrize("w", [0.3 * R0, 0.03 * R0, 1e-3 * R0])
def test_smoothed_force_tends_to_eq4_uniformly(w):
    """0 < w softplus(u/w) − u⁺ ≤ w log 2, attained at the corner: |R_w − R_s| ≤ s w log 2 with equality
    (up to the other ramp's tail s w log(1 + e^{−2 r0/w})) at Δ = ±r0; R_w is odd and increasing."""
    Delta = np.linspace(-3 * R0, 3 * R0, 6001)
    err = np.abs(force(Delta, w) - eq4(Delta))
    assert err.max() <= S * w * np.log(2) * (1 + 1e-12)
    corner = force(np.array([R0]), w)[0]
    assert corner == pytest.approx(S * w * (np.log(2) - np.log1p(np.exp(-2 * R0 / w))), rel=1e-10)
    np.testing.assert_allclose(force(-Delta, w), -force(Delta, w), atol=1e-12 * S * R0)
    # non-decreasing with the sign of Δ (in the slack zone it is e^{−r0/w}-small, 0 in floating point for w ≪ r0)
    R = force(Delta, w)
    assert np.all(np.diff(R) >= 0) and np.all(R * Delta >= 0)


def test_rhs_equals_the_exact_model_away_from_the_borders():
    """Where |Δ| stays 0.1 r0 or more from ±r0 the smoothed field is the exact model's zone field to
    O(s w e^{−0.1 r0/w}): at w = 0.005 r0 that is below rounding."""
    smooth, exact = kollar_stepan_smooth(width=0.005 * R0), kollar_stepan()
    fs, fe = functions_of(smooth), functions_of(exact)
    rng = np.random.default_rng(7)
    checked = 0
    for P in (0.5, 1.0, 3.0):
        ps, pe = smooth.param_values({"P": P, "D": D}), exact.param_values({"P": P, "D": D})
        for _ in range(40):
            x = np.array([rng.uniform(-0.05, 0.05), rng.uniform(-3, 3) * R0, rng.uniform(-0.5, 0.5), rng.uniform(-0.05, 0.05)])
            if min(abs(abs(x[1]) - R0), abs(x[1])) < 0.1 * R0:
                continue
            a = fs.rhs("smooth")(x, ps)[0]
            b = fe.rhs(zone_of(x[1]))(x, pe)[0]
            # rtol 1e-9, not rounding: w·((Δ − r0)/w) rounds differently from Δ − r0, and in Δ̈ the belt force
            # (stiffness 2e4 N/m on a 3.75e-6 kg·m² rotor) largely cancels against the control torque
            np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * np.max(np.abs(b)))
            checked += 1
    assert checked > 60


def d_low_excess(P, k):
    """D_low(P) − D for the linear model of stiffness k (> 0: unstable; 1 where no D is stable)."""
    b = linear_boundary(P, s=k)
    return 1.0 if b is None else b[0] - D


def test_hopf_point_against_routh_hurwitz():
    """Near z = 0, R_w(Δ) = R_w'(0) Δ + O(Δ³) with R_w'(0) = 2 s σ(−r0/w): the equilibrium's Jacobian is the
    linear model's with s → R_w'(0). Its loss of stability in P at D = 0.2 is where the lower branch
    D_low(P) of the Routh–Hurwitz parabola (closed form, eq. 3's H-determinant) reaches D; the study's
    P_hopf (CasADi Jacobian, Brent's method) must agree, and numpy's eigenvalues of a central-difference
    Jacobian of the smoothed field must show a purely imaginary pair there."""
    for f in (0.3, 0.5, 1.0):
        w = f * R0
        k0 = 2 * S / (1 + np.exp(R0 / w))
        P_rh = brentq(d_low_excess, P0() * 1.01, 50.0, args=(k0,), xtol=1e-14)
        assert study.hopf_point(w) == pytest.approx(P_rh, rel=1e-9)
        system = kollar_stepan_smooth(P_rh, D, w)
        rhs, p = functions_of(system).rhs("smooth"), system.param_values()
        h = 1e-9
        J = np.column_stack([(rhs(h * e, p)[0] - rhs(-h * e, p)[0]) / (2 * h) for e in np.eye(4)])
        lam = np.linalg.eigvals(J)
        pair = lam[np.argmax(lam.imag)]
        assert abs(pair.real) < 1e-5 * abs(pair.imag)
        assert np.max(lam.real) < 1e-5 * abs(pair.imag)
    # below w ≈ 0.19 r0 the stiffness is too small: z = 0 is unstable for every P (the study's NaN)
    assert np.isnan(study.hopf_point(0.1 * R0))
    assert linear_boundary(1.0, s=2 * S / (1 + np.exp(10.0))) is None


def radau(system, x0, p, t_end, events=None):
    f = functions_of(system).rhs("smooth")
    return solve_ivp(lambda t, x: f(x, p)[0], (0.0, t_end), x0, method="Radau", rtol=1e-11, atol=1e-14, events=events)


def test_cycle_near_the_hopf_point_against_radau():
    """The cycle just right of the Hopf point (w = 0.3 r0): one Radau period returns to the start, the
    return time on φ = 0 is the period, and the multipliers are the eigenvalues of a central-difference
    Jacobian of the Radau return map on the section (three coordinates Δ, φ̇, Δ̇). The Hopf point is
    supercritical: the cycle is stable, and just left of it no cycle is found."""
    w = 0.3 * R0
    P_hopf = study.hopf_point(w)
    orbit = study.hopf_cycle(w, P_hopf, +1)
    assert orbit is not None and orbit.signature.modes == ("smooth",)
    system, p = orbit.system, orbit.p
    x0 = orbit.states[0]
    end = radau(system, x0, p, orbit.period).y[:, -1]
    assert np.max(np.abs(end - x0)) < 1e-7 * (1 + np.max(np.abs(x0))) + 1e-9

    def section(t, x):
        return x[0]
    section.direction, section.terminal = 1, True

    def return_map(y):
        """Half a period off the section (it starts on it), then on to φ = 0 rising: (Δ, φ̇, Δ̇) and the time."""
        half = 0.5 * orbit.period
        mid = radau(system, np.concatenate([[0.0], y]), p, half).y[:, -1]
        sol = radau(system, mid, p, 2 * orbit.period, events=section)
        return sol.y_events[0][0][1:], half + sol.t_events[0][0]

    y0, T = return_map(x0[1:])
    assert T == pytest.approx(orbit.period, rel=1e-7)
    np.testing.assert_allclose(y0, x0[1:], atol=1e-9, rtol=1e-7)
    scale = np.abs(x0[1:]) + 1e-6
    cols = []
    for i in range(3):
        e = np.zeros(3)
        e[i] = 1e-4 * scale[i]
        cols.append((return_map(x0[1:] + e)[0] - return_map(x0[1:] - e)[0]) / (2 * e[i]))
    fd = np.sort(np.abs(np.linalg.eigvals(np.column_stack(cols))))[::-1]
    mu = np.sort(np.abs(orbit.multipliers))[::-1]
    np.testing.assert_allclose(fd[:2], mu[:2], atol=2e-4)
    assert orbit.is_stable and 0.9 < mu[0] < 1.0
    assert study.hopf_cycle(w, P_hopf, -1) is None


def test_smoothed_cycle_tends_to_the_exact_cycle():
    """At P = 1 the exact piecewise-linear cycle is the guess for w = 0.01 r0; the smoothed cycle found
    is close to it (peak-to-peak Δ and φ within 1 %, period within 5 %) and is a Radau orbit."""
    exact = orbits.find_orbit(kollar_stepan(), x0=[0.01, 0.0, 0.0, 0.0], mode="free", params={"P": 1.0, "D": D})
    w = 0.01 * R0
    smooth = kollar_stepan_smooth(1.0, D, w)
    o = orbits.find_orbit(smooth, SIGNATURE, states=[study.section_state(exact)], durations=[exact.period])
    me, ms = study.measures(exact), study.measures(o)
    assert ms["amplitude_Delta"] == pytest.approx(me["amplitude_Delta"], rel=1e-2)
    assert ms["amplitude_phi"] == pytest.approx(me["amplitude_phi"], rel=1e-2)
    assert ms["period"] == pytest.approx(me["period"], rel=5e-2)
    end = radau(smooth, o.states[0], o.p, o.period).y[:, -1]
    assert np.max(np.abs(end - o.states[0])) < 1e-7
