"""Ruderman's relay-perturbed integrator loop: Filippov stiction from the generic helper, the stick
phase against eq. (26), the linear return map against the matrix exponential, Appendix B, and the
answer to 'is there a stick–slip cycle?'."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import orbits
from orbits.functions import functions_of
from orbits.models.ruderman import INITIAL_CONDITIONS, PARAMETER_SETS, initial_mode, ruderman
from orbits.studies import ruderman as study

SYSTEM = ruderman()


def test_stiction_mode_is_the_equivalent_dynamics_of_eq_25():
    P = PARAMETER_SETS[2]
    f = functions_of(SYSTEM).rhs("stick")
    x = np.array([0.03, -0.07, 0.0])
    np.testing.assert_allclose(f(x, SYSTEM.param_values(P))[0], [x[1], 0.0, 0.0], atol=1e-15)
    assert SYSTEM.mode("stick").affine


@pytest.mark.parametrize("x2", [0.3, -0.2])
def test_a_stick_phase_ends_on_the_line_of_eq_26(x2):
    """Entering S0 with displacement x2, the state leaves it at x1 = (γ/|x2| − b) x2 / c, x2 unchanged,
    after t = (x1c − x1s)/x2."""
    P = PARAMETER_SETS[1]
    x1s = -P["b"] * x2 / P["c"]  # on x3 = 0 inside S0
    sim = orbits.simulate(SYSTEM, [x1s, x2, 0.0], "stick", 200.0, P, until=lambda c: True)
    exit_ = sim.crossings[0]
    x1c = (P["gamma"] / abs(x2) - P["b"]) * x2 / P["c"]
    assert exit_.state[0] == pytest.approx(x1c, abs=1e-12)
    assert exit_.state[1] == pytest.approx(x2, abs=1e-15)
    assert exit_.t == pytest.approx((x1c - x1s) / x2, abs=1e-12)
    assert exit_.event == ("stick.exit_down" if x2 > 0 else "stick.exit_up")


@pytest.mark.parametrize("k", [2, 4])
def test_return_map_is_linear_with_the_ratio_of_the_scaled_exit_map(k):
    P = PARAMETER_SETS[k]
    w, q = study.scaled_exit_map(P["a"], P["b"], P["c"], P["gamma"])
    assert q < 0  # the next entry lands in S0 for every small x2
    for x2 in (0.01, 0.001) if k == 2 else (1e-3, 1e-4):
        assert study.return_map(P, x2) / x2 == pytest.approx(w[1], abs=1e-9)


def test_appendix_b_corrected_against_the_exact_flow():
    t = np.linspace(0, 15, 61)
    for k in (2, 3):
        P = PARAMETER_SETS[k]
        r = np.roots([1, P["a"], P["b"], P["c"]])
        l1, pair = -r[np.isreal(r)].real[0], r[~np.isreal(r)][0]
        w0, dl = abs(pair), -pair.real / abs(pair)
        flow = functions_of(SYSTEM).flow_numeric("minus")  # x3 < 0: Γ = −γ
        C = (1.0, 0.3, -0.2)
        exact = np.array([flow(C, ti, SYSTEM.param_values(P))[0][0] for ti in t])
        corrected = study.appendix_b_complex(t, C, -P["gamma"], l1, w0, dl, printed=False)
        printed = study.appendix_b_complex(t, C, -P["gamma"], l1, w0, dl, printed=True)
        assert np.max(np.abs(corrected - exact)) < 1e-12
        assert np.max(np.abs(printed - exact)) > 1e-2
    P = PARAMETER_SETS[1]
    lam = -np.sort(np.roots([1, P["a"], P["b"], P["c"]]).real)
    flow = functions_of(SYSTEM).flow_numeric("plus")  # x3 > 0: Γ = +γ
    C = (12.5, 2.5, 0.4)
    exact = np.array([flow(C, ti, SYSTEM.param_values(P))[0][0] for ti in t])
    assert np.max(np.abs(study.appendix_b_real(t, C, P["gamma"], lam) - exact)) < 1e-12


@pytest.mark.parametrize("k", [1, 2, 4])
def test_find_orbit_answers_that_no_stick_slip_cycle_exists(k):
    P = PARAMETER_SETS[k]
    x0 = INITIAL_CONDITIONS[k][1 if k == 1 else 0]
    sim = orbits.simulate(SYSTEM, x0, initial_mode(x0, **P), 50.0, P, until=lambda c: c.to == "stick")
    start = sim.crossings[-1].state_after
    for sig in study.stick_slip_signatures(start[1]).values():
        with pytest.raises(orbits.OrbitsError) as info:
            orbits.find_orbit(SYSTEM, sig, x0=start, params=P)
        assert isinstance(info.value, (orbits.OrbitNotFound, orbits.SignatureError))



def relay_reference(x, P, t_end=4000.0, stick_phases=200):
    """y''' + a y'' + b y' + c y = −γ sign(y'') by hand: slips by solve_ivp until x3 = 0; there, inside S0
    (|b x2 + c x1| < γ), the stick phase in closed form (x2 fixed, x1 linear, until b x2 + c x1 = ±γ), else the relay
    switches. Returns the final state (at rest near ±γ/c or at t_end)."""
    a, b, c, g = P["a"], P["b"], P["c"], P["gamma"]
    x, t = np.array(x, float), 0.0
    sign = np.sign(x[2]) if x[2] != 0 else None
    lift = 0.0  # after a stick phase x3 leaves 0 tangentially (x3' = 0, x3'' = −c x2): no event in the first instant
    for _ in range(stick_phases):
        if sign is None:  # on x3 = 0: stick inside S0, else the relay side the field points into
            s = b * x[1] + c * x[0]
            if abs(s) >= g:
                sign = -np.sign(s)
                continue
            if abs(x[1]) < 1e-12:
                return x
            level = g if x[1] * c > 0 else -g
            x = np.array([(level - b * x[1]) / c, x[1], 0.0])
            t += (x[0] - (s - b * x[1]) / c) / x[1]
            sign, lift = (-1.0 if level > 0 else 1.0), 1e-4  # s = +γ: into x3 < 0
            continue

        def rhs(_, z, sg=sign):
            return [z[1], z[2], -c * z[0] - b * z[1] - a * z[2] - sg * g]

        def back(_, z):
            return z[2]
        back.terminal, back.direction = True, -sign
        if lift:
            x = solve_ivp(rhs, (0, lift), x, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]
            t, lift = t + lift, 0.0
        sol = solve_ivp(rhs, (0, max(t_end - t, 1e-9)), x, method="DOP853", rtol=1e-12, atol=1e-14, events=back)
        if sol.status != 1:
            return sol.y[:, -1]
        t, x, sign = t + sol.t_events[0][0], sol.y_events[0][0].copy(), None
        x[2] = 0.0
    return x


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_a_census_over_a_box_finds_no_cycle_and_says_what_it_searched(k):
    P = PARAMETER_SETS[k]
    starts, box = study.census_starts(k, 6, 3)
    census = orbits.census(SYSTEM, starts, params=P, progress=False)
    assert census.cycles == ()
    summary = census.summary()
    assert f"{len(starts)} given starts" in summary and "no isolated periodic orbit" in summary
    assert "does not exclude" in summary and "sliding mode 'stick'" in summary
    if k in (1, 3):  # stick–slip ends after a few phases: the reference reaches rest where the census says
        for (x0, _), o in zip(starts, census.outcomes):
            final = relay_reference(x0, P)
            rest = np.array([np.sign(final[0]) * P["gamma"] / P["c"], 0.0, 0.0])
            np.testing.assert_allclose(final, rest, atol=1e-6 * P["gamma"] / P["c"])
            if o.kind == "equilibrium":
                np.testing.assert_allclose(census.equilibria[o.equilibrium].state, rest, atol=1e-6 * P["gamma"] / P["c"])
