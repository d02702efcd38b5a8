"""The pieces under the census: mode regions, Box starts, time reversal, saving, the chart measure, the CLI.

References: SciPy's solve_ivp run backwards in time for the reversed flow; the Sobol points of
``scipy.stats.qmc`` directly; closed forms of a planar linear focus.
"""

from __future__ import annotations

import pickle

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.stats import qmc

import orbits
from orbits.cli import main
from orbits.models.belt import coulomb_belt
from orbits.models.lure import Plant, relay_loop


def banded_focus(a_in: float = -0.2, a_out: float = 0.2) -> orbits.HybridSystem:
    """ẋ = a x + y, ẏ = −x + a y with a = a_in for |x| < 1 and a = a_out outside (three modes, regions declared)."""
    s = orbits.HybridSystem(("x", "y"), {"a": a_in, "b": a_out}, name="banded")
    x, y = s.states
    p = s.params
    s.add_mode("left", [p.b * x + y, -x + p.b * y], region=-1 - x)
    s.add_mode("mid", [p.a * x + y, -x + p.a * y], region=[x + 1, 1 - x])
    s.add_mode("right", [p.b * x + y, -x + p.b * y], region=x - 1)
    s.add_event("r_in", x - 1, -1)
    s.add_event("r_out", x - 1, +1)
    s.add_event("l_in", x + 1, +1)
    s.add_event("l_out", x + 1, -1)
    s.add_transition("mid", "r_out", "right")
    s.add_transition("right", "r_in", "mid")
    s.add_transition("mid", "l_out", "left")
    s.add_transition("left", "l_in", "mid")
    return s


def banded_field(a_in: float, a_out: float):
    def f(t, z):
        a = a_in if abs(z[0]) < 1 else a_out
        return [a * z[0] + z[1], -z[0] + a * z[1]]
    return f


def test_mode_at_picks_the_region_and_names_what_is_wrong():
    s = banded_focus()
    assert s.mode_at([0.5, 3.0]) == "mid" and s.mode_at([-1.5, 0.0]) == "left" and s.mode_at([2.0, -1.0]) == "right"
    with pytest.raises(orbits.ModelError, match="regions of \\['mid', 'right'\\]"):
        s.mode_at([1.0, 0.0])
    with pytest.raises(orbits.ModelError, match="2 states"):
        s.mode_at([0.0])
    bare = coulomb_belt()
    with pytest.raises(orbits.ModelError, match="declares a region"):
        bare.mode_at([0.0, 0.0])
    with pytest.raises(orbits.ModelError, match="empty list"):
        orbits.HybridSystem(("x",)).add_mode("m", [0.0], region=[])


def test_box_is_the_seeded_sobol_set_and_checks_its_sides():
    box = orbits.Box([-1, 0], [1, 4], 10, seed=3)
    with pytest.warns(UserWarning):  # the reference draws a non-power-of-two Sobol set too
        u = qmc.Sobol(2, scramble=True, seed=3).random(10)
    assert np.array_equal(box.points(), np.array([-1.0, 0.0]) + u * np.array([2.0, 4.0]))
    for bad in (dict(lo=[0, 0], hi=[1], n=4), dict(lo=[1], hi=[0], n=4), dict(lo=[0], hi=[1], n=0),
                dict(lo=[0], hi=[np.nan], n=3), dict(lo=[0], hi=[1], n=2.5)):
        with pytest.raises(orbits.ModelError):
            orbits.Box(**bad)


def test_the_reversed_system_runs_the_motion_backwards():
    """The reversed system's simulation over τ equals the forward field integrated from 0 to −τ by SciPy,
    across the band's switching lines."""
    s = banded_focus(-0.2, 0.2)
    r = s.reversed()
    assert r.reversal.skipped == () and set(r.modes) == set(s.modes)
    x0, tau = np.array([0.3, 1.6]), 7.0
    mine = orbits.simulate(r, x0, r.mode_at(x0), tau).final_state
    ref = solve_ivp(banded_field(-0.2, 0.2), (0.0, -tau), x0, rtol=1e-12, atol=1e-13, method="DOP853",
                    max_step=0.01).y[:, -1]
    assert np.allclose(mine, ref, atol=1e-7)


def test_what_cannot_be_reversed_is_said():
    relay = relay_loop(Plant([[0.0, 1.0], [-1.0, -1.0]], [1.0, 1.0], [1.0, 0.0]))  # C B ≠ 0: a sliding mode
    assert any("sliding mode 'slide'" in note for note in relay.reversed().reversal.skipped)
    belt = coulomb_belt()  # sticking resets the velocity to the belt's: no inverse
    notes = belt.reversed().reversal.skipped
    assert notes and all("no inverse" in n or "sliding" in n for n in notes)


def test_systems_pickle_with_their_expressions():
    s = banded_focus()
    twin = pickle.loads(pickle.dumps(s))
    x0 = [0.4, 2.5]
    a = orbits.simulate(s, x0, "mid", 5.0).final_state
    b = orbits.simulate(twin, x0, "mid", 5.0).final_state
    assert np.array_equal(a, b)


def test_a_census_round_trips_through_its_file_and_refuses_another_system(tmp_path):
    s = banded_focus()
    c = orbits.census(s, orbits.Box([-2.5, -2.5], [2.5, 2.5], 8))
    path = c.save(tmp_path / "banded.v1")
    assert path.name == "banded.v1.json"
    back = orbits.Census.load(tmp_path / "banded.v1", s)
    assert [o.kind for o in back.outcomes] == [o.kind for o in c.outcomes]
    assert [round(k.period, 12) for k in back.cycles] == [round(k.period, 12) for k in c.cycles]
    assert back.summary() == c.summary()
    with pytest.raises(orbits.ModelError, match="another system"):
        orbits.Census.load(path, coulomb_belt())
    path.write_text("{")
    with pytest.raises(orbits.ModelError, match="corrupt"):
        orbits.Census.load(path, s)


def polar_return_map(r0: float, a_in: float, a_out: float) -> float:
    """The radius after one turn from (r0, 0), r0 > 1, of the banded focus, in closed form piece by piece.

    Every mode turns the plane at θ̇ = −1 and scales it at ṙ = a r, so one turn takes 2π exactly and
    ln r grows by a per unit time; the switching lines |x| = r |cos θ| = 1 are met where
    ln r(t) + ln|cos t| = 0, found by brentq on a fine grid."""
    from scipy.optimize import brentq

    t, lr, outside = 0.0, np.log(r0), True
    while True:
        a = a_out if outside else a_in

        def g(s, t=t, lr=lr, a=a):
            return lr + a * (s - t) + np.log(abs(np.cos(s)))
        grid = np.linspace(t + 1e-9, 2 * np.pi, 4001)
        vals = np.array([g(s) for s in grid])
        sign = np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:]))
        if not sign.size:
            return float(np.exp(lr + a * (2 * np.pi - t)))
        k = sign[0]
        s_hit = brentq(g, grid[k], grid[k + 1], xtol=1e-15)
        lr, t, outside = lr + a * (s_hit - t), s_hit, not outside


def test_the_unstable_cycle_between_the_foci_is_found_and_measured_on_a_chart():
    """The banded focus (stable inside |x| < 1, unstable outside) has one cycle, unstable: the fixed point r*
    of the closed-form return map on the positive x-axis, with multiplier P'(r*) > 1 and period 2π. A chart
    of the census measure counts one unstable and no attracting cycle at each grid point."""
    from scipy.optimize import brentq

    s = banded_focus()
    c = orbits.census(s, orbits.Box([-2.5, -2.5], [2.5, 2.5], 16))
    assert len(c.cycles) == 1 and not c.cycles[0].is_stable
    cyc = c.cycles[0]
    r_star = brentq(lambda r: polar_return_map(r, -0.2, 0.2) - r, 1.0001, 10.0, xtol=1e-14)
    h = 1e-6
    slope = (polar_return_map(r_star + h, -0.2, 0.2) - polar_return_map(r_star - h, -0.2, 0.2)) / (2 * h)
    assert abs(cyc.period - 2 * np.pi) < 1e-10
    assert abs(abs(cyc.multipliers[0]) - slope) < 1e-6 * slope and slope > 1
    ts = np.linspace(0, cyc.period, 4001)
    ys = cyc(ts)
    k = next(i for i in range(len(ts) - 1) if ys[i, 1] > 0 >= ys[i + 1, 1] and ys[i, 0] > 0)
    t0 = brentq(lambda t: cyc(t)[1], ts[k], ts[k + 1], xtol=1e-14)
    assert abs(cyc(t0)[0] - r_star) < 1e-9 * r_star
    measure = orbits.CensusMeasure(s, "a", "b", orbits.Box([-2.5, -2.5], [2.5, 2.5], 8), "unstable")
    chart = orbits.chart(pickle.loads(pickle.dumps(measure)), ("a", [-0.2, -0.3]), ("b", [0.2]), workers=1)
    assert chart.values.tolist() == [[1.0, 1.0]]
    assert orbits.chart(orbits.CensusMeasure(s, "a", "b", orbits.Box([-2.5, -2.5], [2.5, 2.5], 8)),
                        ("a", [-0.2]), ("b", [0.2]), workers=1).values.tolist() == [[0.0]]


def test_census_on_the_command_line(tmp_path, capsys):
    out = tmp_path / "relay.census"
    assert main(["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "4", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "cycle 0: period 3.67975067" in text and "does not exclude" in text
    assert (tmp_path / "relay.census.json").is_file()
    assert main(["census", "relay", "--lo=-1,-1", "--hi=1,1,1"]) == 2
    assert "same non-zero length" in capsys.readouterr().err


def test_find_orbit_stays_on_the_cycle_the_motion_settled_onto():
    """A saturation loop (found by the coexistence property test) whose settled cycle has segments of 9e-4: IPOPT's
    bound push moved that guess onto another, unstable cycle of period 0.5506. The reference is a SciPy simulation
    of the loop written here: from the cycle's first state it returns to itself after one period."""
    from scipy.linalg import matrix_balance

    from orbits.models.lure import saturation_loop

    P = Plant.from_transfer_function([10404.811914138882, 328181.0157998313, 2587018.321913216],
                                     [1.0, 242.84879886579705, 15294.172028300802, 82296.27905264625,
                                      153379.76785276804, 96096.09965861787])
    _, (sc, _) = matrix_balance(P.A, permute=False, separate=True)
    P = Plant(P.A * sc[None, :] / sc[:, None], P.B / sc, P.C * sc)
    limit, k = 398.09844021288745, 272.01356284820673
    system = saturation_loop(P, limit=limit, k=k)
    x0 = np.array([0.048914582786165006, 0.030686535646482604, 0.2116330179570074, 0.4549256432801485,
                   0.20067565305975954])
    orbit = orbits.find_orbit(system, x0=x0, mode=system.mode_at(x0))
    assert orbit.is_stable

    def field(_, x):
        return P.A @ x - P.B * np.clip(k * (P.C @ x), -limit, limit)

    x1 = orbit.states[0]
    end = solve_ivp(field, (0.0, orbit.period), x1, method="DOP853", rtol=1e-12, atol=1e-14, max_step=1e-4).y[:, -1]
    assert np.max(np.abs(end - x1)) <= 1e-6 * np.max(np.abs(x1))
