"""The fourth-order Ruderman plant y'''' + a3 y''' + a2 y'' + a1 y' + a0 y = −γ sign(y'''): the stick phase
against its closed form, the slip against solve_ivp, the degree-1 homogeneity of the same-side return map,
the square-root growth in a traverse, and find_orbit's answers checked by an independent integrator."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import orbits
from orbits.models.ruderman4 import PARAMETER_SETS_4, hurwitz, initial_mode, ruderman4
from orbits.studies import ruderman_fourth as study

SYSTEM = ruderman4()


def stick_closed_form(x, P):
    """The stick phase by hand: x3 frozen, x2 = x2e + x3e t, x1 = x1e + x2e t + x3e t²/2, until
    s = a2 x3 + a1 x2 + a0 x1 first reaches ±γ (the smallest positive root of two quadratics)."""
    x1, x2, x3, _ = x
    c2, c1, c0 = P["a0"] * x3 / 2, P["a1"] * x3 + P["a0"] * x2, P["a2"] * x3 + P["a1"] * x2 + P["a0"] * x1
    hits = [(r.real, level) for level in (P["gamma"], -P["gamma"]) for r in np.roots([c2, c1, c0 - level])
            if abs(r.imag) < 1e-12 * abs(r) and r.real > 0]
    t, level = min(hits)
    return t, np.array([x1 + x2 * t + x3 * t * t / 2, x2 + x3 * t, x3, 0.0]), level


def slip_solve_ivp(x, sign, P, t_max=1e4):
    """The slip with x4 of sign ``sign`` (relay −γ sign) until x4 returns to 0, by solve_ivp."""
    def rhs(t, z):
        return [z[1], z[2], z[3], -P["a0"] * z[0] - P["a1"] * z[1] - P["a2"] * z[2] - P["a3"] * z[3] - sign * P["gamma"]]

    def back(t, z):
        return z[3]
    back.terminal, back.direction = True, -sign
    sol = solve_ivp(rhs, (0, t_max), x, method="DOP853", rtol=1e-12, atol=1e-14, events=back)
    return sol.t_events[0][0], sol.y_events[0][0]


def test_parameter_sets_are_hurwitz_by_their_roots():
    for P in PARAMETER_SETS_4.values():
        assert hurwitz(P["a3"], P["a2"], P["a1"], P["a0"])
        assert np.all(np.roots([1, P["a3"], P["a2"], P["a1"], P["a0"]]).real < 0)
    assert not hurwitz(1.0, 1.0, 1.0, 1.0)  # s⁴ + s³ + s² + s + 1 has roots on the right (fifth roots of unity)
    assert np.any(np.roots([1, 1, 1, 1, 1]).real > 0)


def test_initial_mode_by_the_sign_of_x4_and_the_stiction_region():
    P = PARAMETER_SETS_4["pair"]
    assert initial_mode([0, 0, 0, 1.0], **P) == "plus"
    assert initial_mode([0, 0, 0, -1.0], **P) == "minus"
    assert initial_mode([0.1, 0, 0, 0], **P) == "stick"  # s = a0 x1 = 0.384 < γ
    assert initial_mode([1.0, 0, 0, 0], **P) == "minus"  # s = 3.84 > γ: x4' = −s + γ < 0


@pytest.mark.parametrize("x, event", [((0.0, 0.3, 0.2, 0.0), "stick.exit_down"),   # s rises to +γ
                                      ((12.0, 0.1, -0.05, 0.0), "stick.exit_up")])  # s falls through the whole of S0
def test_a_stick_phase_is_the_closed_form_equivalent_dynamics(x, event):
    P = PARAMETER_SETS_4["real"]
    sim = orbits.simulate(SYSTEM, x, "stick", 1e3, P, until=lambda c: True)
    t, y, level = stick_closed_form(np.array(x), P)
    exit_ = sim.crossings[0]
    assert exit_.event == event and level == (P["gamma"] if event == "stick.exit_down" else -P["gamma"])
    assert exit_.t == pytest.approx(t, rel=1e-12)
    np.testing.assert_allclose(exit_.state, y, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["real", "pair"])
def test_slip_to_the_next_entry_against_solve_ivp(name):
    P = PARAMETER_SETS_4[name]
    x0 = np.array([0.0, 0.0, 0.5, 0.0])
    sim = orbits.simulate(SYSTEM, x0, "minus", 1e3, P, until=lambda c: True)
    t, y = slip_solve_ivp(x0, -1, P)
    c = sim.crossings[0]
    assert (c.event, c.to) == ("stick.up", "stick")
    assert c.t == pytest.approx(t, rel=1e-11)
    np.testing.assert_allclose(c.state, y, rtol=0, atol=1e-11)


@pytest.mark.parametrize("name", list(PARAMETER_SETS_4))
def test_same_side_return_map_is_positively_homogeneous_of_degree_one(name):
    """ξ ↦ P(ξ) about (γ/a0, 0, 0, 0): stick flow, exit plane ŝ = 0 and slip are linear in ξ."""
    P = PARAMETER_SETS_4[name]
    xi = study.probe(P, 1.0, 1e-3 * P["gamma"] / P["a0"])
    image, side, same = study.return_map(P, xi, 1)
    assert same and side == 1
    for lam in (0.01, 30.0):
        scaled, side_l, same_l = study.return_map(P, lam * xi, 1)
        assert same_l and side_l == 1
        np.testing.assert_allclose(scaled / lam, image, rtol=0, atol=1e-9 * np.max(np.abs(image)))


def test_a_traverse_turns_an_entry_of_size_eps_into_one_of_size_sqrt_eps():
    """Entering near +γ/a0 with ξ = ε (a2/(2 a0), 0, −1, 0) (ŝ = −a2 ε/2) the relay holds the mass until s has
    fallen by 2γ, at t ≈ 2 (γ/(a0 ε))^½, so x2 = −ε t ≈ −2 (γ ε/a0)^½ at the exit: an O(ε^½) state."""
    P = PARAMETER_SETS_4["real pair"]
    ratios = []
    for eps in (1e-6, 1e-8):
        xi = study.probe(P, -1.0, eps)
        x = study.relative(xi, -1, P)
        sim = orbits.simulate(SYSTEM, x, "stick", 1e6, P, until=lambda c: True)
        assert sim.crossings[0].event == "stick.exit_up"
        ratios.append(sim.crossings[0].state[1] / (-2 * np.sqrt(P["gamma"] * eps / P["a0"])))
    assert ratios[0] == pytest.approx(1.0, abs=5e-3)  # the correction is O(ε^½)
    assert ratios[1] == pytest.approx(1.0, abs=5e-4)


def independent_period(x, P, stick_phases):
    """Follow stick–slip from an entry x by hand (closed-form stick, solve_ivp slip): the state after
    ``stick_phases`` stick phases and the time taken."""
    t = 0.0
    for _ in range(stick_phases):
        ts, x, level = stick_closed_form(x, P)
        tl, x = slip_solve_ivp(x, -1 if level > 0 else 1, P)
        t += ts + tl
    return x, t


@pytest.mark.parametrize("name", ["real", "real pair"])
def test_find_orbit_refuses_one_stick_phase_and_finds_the_symmetric_two_phase_cycle(name):
    P = PARAMETER_SETS_4[name]
    sim = orbits.simulate(SYSTEM, [0, 0, 0.5, 0], "minus", 1e3, P, until=lambda c: c.to == "stick")
    start = sim.crossings[-1].state_after
    sigs = study.stick_slip_signatures("stick.exit_down" if stick_closed_form(start, P)[2] > 0 else "stick.exit_up")
    with pytest.raises(orbits.OrbitsError) as info:
        orbits.find_orbit(SYSTEM, sigs["one stick phase per period"], x0=start, params=P)
    assert isinstance(info.value, orbits.NoCycleFound) and "equilibrium" in str(info.value)
    o = orbits.find_orbit(SYSTEM, sigs["two stick phases per period"], x0=start, params=P)
    assert o.is_stable and np.max(np.abs(o.multipliers)) < 0.1
    np.testing.assert_allclose(o.states[2], -o.states[0], atol=1e-10)  # the odd symmetry x ↦ −x
    x, t = independent_period(o.states[0], P, 2)
    assert t == pytest.approx(o.period, rel=1e-12)
    np.testing.assert_allclose(x, o.states[0], rtol=0, atol=1e-11)


def entries_by_hand(x, P, count):
    """The states at the first ``count`` entries into stiction from any start, by the closed-form stick phase and
    solve_ivp slips (after a stick phase x4 leaves 0 tangentially, so the slip is begun without events for 1e-4)."""
    x, seen = np.array(x, float), []
    sign = np.sign(x[3]) if x[3] != 0 else None

    def lifted(z, sg):
        def rhs(t, y):
            return [y[1], y[2], y[3], -P["a0"] * y[0] - P["a1"] * y[1] - P["a2"] * y[2] - P["a3"] * y[3] - sg * P["gamma"]]
        return solve_ivp(rhs, (0, 1e-4), z, method="DOP853", rtol=1e-12, atol=1e-14).y[:, -1]

    lift = False
    while len(seen) < count:
        if sign is None:  # on x4 = 0: stick inside S0, else into the side the field points
            s = P["a2"] * x[2] + P["a1"] * x[1] + P["a0"] * x[0]
            if abs(s) >= P["gamma"]:
                sign = -np.sign(s)
                continue
            seen.append(x.copy())
            _, x, level = stick_closed_form(x, P)
            sign, lift = (-1.0 if level > 0 else 1.0), True
            continue
        if lift:
            x, lift = lifted(x, sign), False
        _, x = slip_solve_ivp(x, sign, P)
        x, sign = np.array(x, float), None
        x[3] = 0.0
    return seen


def test_the_census_finds_the_stick_slip_cycle_and_every_start_reaches_it():
    """A census over box starts and starts at rest in S0, no signature given: one cycle, which the closed-form
    stick and solve_ivp slips close over one period, and from every start the hand-followed stick–slip motion
    reaches the cycle's |x3| at entry."""
    P = PARAMETER_SETS_4["real pair"]
    starts, _ = study.census_starts(P, 6, 3)
    census = orbits.census(SYSTEM, starts, params=P, progress=False)
    assert len(census.cycles) == 1
    o = census.cycles[0]
    assert o.is_stable and census.basin_fractions == {"cycle 0": 1.0}
    k = next(i for i, seg in enumerate(o.signature) if seg.mode == "stick")
    o = o.rotated(k)
    x, t = independent_period(o.states[0], P, 2)
    assert t == pytest.approx(o.period, rel=1e-12)
    np.testing.assert_allclose(x, o.states[0], rtol=0, atol=1e-11)
    for x0, _ in starts:
        last = entries_by_hand(x0, P, 24)[-1]
        assert abs(last[2]) == pytest.approx(abs(o.states[0][2]), rel=1e-8)
