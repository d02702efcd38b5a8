"""Shen & Wang's servo: normalisation, return-map fixed points and the critical dead-zone, each
against the simulator's return map (independent of the shooting solver)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import orbits
from orbits.models.shen_wang import at_rest, shen_wang

ROOT = Path(__file__).resolve().parents[1]


def hunting(**params):
    s = shen_wang(**params)
    x0, mode = at_rest(s)
    return orbits.find_orbit(s, x0=x0, mode=mode)


def return_map(system, e0, params=None):
    """Impending motion at error e0 (Q = β + δ, ė = α) ↦ (error at the next one, c̈ when the output stopped)."""
    p = system.param_dict(params)
    x0 = [e0, p["alpha"], p["beta"] + p["delta"] - p["Td"] * p["alpha"] - e0]
    zone = "charge" if e0 > p["eta"] else "dead" if e0 >= -p["eta"] else "discharge"
    sim = orbits.simulate(system, x0, f"rest_{zone}", 500.0, params)
    stop = next(c for c in sim.crossings if c.event == "stop")
    nxt = next(c for c in sim.crossings if c.event == "break" and c.t > 1e-9)
    e, de, W = stop.state
    return nxt.state[0], p["Td"] * de + e + W - p["Kv"] * (p["alpha"] - de) - p["beta"]


def fixed_point(system, guess, params=None):
    return brentq(lambda e0: return_map(system, e0, params)[0] - e0, guess - 0.05, guess + 0.05, xtol=1e-14)


@pytest.mark.parametrize("alpha, eta", [(0.05, 0.1), (0.03, 0.2), (0.07, 0.05)])
def test_cycle_is_the_fixed_point_of_the_simulators_return_map(alpha, eta):
    o = hunting(alpha=alpha, eta=eta)
    k = next(i for i, seg in enumerate(o.signature) if seg.event == "break")
    e_orbit = o.end_states[k][0]
    e_map = fixed_point(o.system, e_orbit)
    assert e_map == pytest.approx(e_orbit, abs=1e-8)
    h = 1e-6
    slope = (return_map(o.system, e_map + h)[0] - return_map(o.system, e_map - h)[0]) / (2 * h)
    assert o.multipliers[0].real == pytest.approx(slope, abs=1e-6)
    assert abs(o.multipliers[1]) < 1e-10  # coming to rest forgets the velocity


def test_motion_depends_on_delta_only_through_alpha_and_eta_over_delta():
    a = hunting(alpha=0.05, eta=0.1)
    b = hunting(alpha=0.15, eta=0.3, delta=3.0)
    k = b.signature.offset(a.signature)
    assert k is not None and not any(m.startswith("back") for m in a.signature.modes)
    b = b.rotated(k)
    assert b.period == pytest.approx(a.period, abs=1e-10)
    np.testing.assert_allclose(b.durations, a.durations, atol=1e-10)
    np.testing.assert_allclose(b.states[:, 0], 3.0 * a.states[:, 0], atol=1e-10)  # the error scales with δ


def test_motion_depends_on_Kv_and_Td_only_through_their_sum():
    a = hunting(alpha=0.05, eta=0.1, Kv=1.0, Td=1.0)
    b = hunting(alpha=0.05, eta=0.1, Kv=1.7, Td=0.3)
    b = b.rotated(b.signature.offset(a.signature))
    assert b.period == pytest.approx(a.period, abs=1e-10)
    np.testing.assert_allclose(b.states[:, :2], a.states[:, :2], atol=1e-10)
    np.testing.assert_allclose(b.states[:, 2] - a.states[:, 2], (1.0 - 0.3) * 0.05, atol=1e-10)  # W shifts by Td α


def test_critical_dead_zone_against_the_return_map():
    """η_cr at α = 0.05: the grazing located by continuation, and independently the zero of the stop
    acceleration c̈(t_f) at the return map's fixed point, extrapolated from three η below it (past η_cr
    that fixed point no longer ends its slip by stopping, so there is nothing to bracket). Near a
    grazing c̈(t_f) ∝ √(η_cr − η), so it is c̈² that is extrapolated, quadratically, from η_cr − 1e-6 k
    (k = 1, 2, 3); the extrapolation error was 1.8e-5 with spacing 1e-3 and 1.9e-8 with 1e-5."""
    o = hunting(alpha=0.05, eta=0.1)
    branch = orbits.continuation(o, "eta", (0.0, 2.0), direction=+1, progress=False)
    graze = next(e for e in branch.events if e.kind == "grazing")
    assert graze.point.signature[graze.segment].event == "stop"
    at_graze = graze.orbit
    e0 = at_graze.end_states[next(i for i, s in enumerate(at_graze.signature) if s.event == "break")][0]
    etas = graze.value - 1e-6 * np.array([3.0, 2.0, 1.0])
    acc = []
    for eta in etas:
        for _ in range(40):  # the return map contracts (|μ| ≈ 0.1): iterate it to its fixed point
            e_next, c_ddot = return_map(o.system, e0, {"eta": eta})
            e0, done = e_next, abs(e_next - e0) < 1e-15
            if done:
                break
        acc.append(c_ddot)
    assert all(a < 0 for a in acc)
    roots = np.roots(np.polyfit(etas - graze.value, np.square(acc), 2))
    eta_ref = graze.value + roots[np.argmin(np.abs(roots))].real
    assert eta_ref == pytest.approx(graze.value, abs=1e-8)



def servo_reference(z0, motion, P, t_end=300.0):
    """The servo by solve_ivp, written for this test from the equations (15)–(24) alone: ``motion`` +1 slip (ċ > 0),
    −1 back (ċ < 0), 0 rest (ė = α while |Q| < β + δ); the dead zone sits in Ẇ, which is continuous in e. Returns the
    breakaway times, the final state and motion."""
    a, eta, Ti, Td, Kv, beta, delta = (P[k] for k in ("alpha", "eta", "Ti", "Td", "Kv", "beta", "delta"))

    def Q(z):
        return Td * z[1] + z[0] + z[2] - Kv * (a - z[1])

    def rhs(t, z, m):
        e = z[0]
        dz = e - eta if e > eta else e + eta if e < -eta else 0.0
        acc = -(Q(z) - beta) if m > 0 else -(Q(z) + beta) if m < 0 else 0.0
        return [z[1] if m else a, acc, dz / Ti]

    def stop(t, z, m):  # the output's velocity ċ = α − ė reaches 0
        return z[1] - a

    def brk(t, z, m):
        return Q(z) - beta - delta

    def brk_back(t, z, m):
        return -Q(z) - beta - delta
    stop.terminal = brk.terminal = brk_back.terminal = True
    brk.direction = brk_back.direction = 1
    t, z, m, breaks = 0.0, np.array(z0, float), motion, []
    while t < t_end:
        if m == 0:
            z[1] = a
        stop.direction = 1 if m > 0 else -1
        sol = solve_ivp(rhs, (t, t_end), z, method="DOP853", rtol=1e-12, atol=1e-13, args=(m,),
                        events=[brk, brk_back] if m == 0 else [stop])
        if sol.status != 1:
            return breaks, sol.y[:, -1], m
        hit = next(i for i, te in enumerate(sol.t_events) if te.size)
        t, z = sol.t_events[hit][0], sol.y_events[hit][0].copy()
        if m == 0:
            breaks.append(t)
            m = 1 if hit == 0 else -1
        elif m > 0:
            m = 0 if Q(z) + beta + delta >= 0 else -1
        else:
            m = 0 if beta + delta - Q(z) >= 0 else 1
    return breaks, z, m


def test_census_finds_the_servo_bistable_where_a_start_at_rest_does_not_hunt():
    """Issue 14: at α/δ = 0.1, η/δ = 0.01 (below η_cr ≈ 0.031) a start at rest with zero error follows the ramp, yet
    the hunting cycle exists. A census over box starts and starts at rest finds the cycle and the following segment
    (ė = 0, e + W = K_v α + β, |e| ≤ η); each start's fate, the cycle's period and each equilibrium reached are checked
    against the solve_ivp reference above."""
    s = shen_wang()
    P = s.param_dict({"alpha": 0.1, "eta": 0.01})
    box = orbits.Box((-0.6, -0.5, -0.2), (0.6, 0.3, 1.8), 10)
    starts = [(x.tolist(), s.mode_at(x, P)) for x in box.points()]
    starts += [at_rest(s, 0.0, 0.0, P), at_rest(s, 0.3, 1.0, P), at_rest(s, -0.4, 1.2, P)]
    census = orbits.census(s, starts, params=P, progress=False)
    assert len(census.cycles) == 1 and census.cycles[0].is_stable
    fates = []
    for (x0, mode), o in zip(starts, census.outcomes):
        breaks, final, motion = servo_reference(x0, {"slip": 1, "back": -1, "rest": 0}[mode.split("_")[0]], P)
        if o.kind == "cycle":
            assert len(breaks) > 10  # the reference hunts too, with the census's period
            assert breaks[-1] - breaks[-2] == pytest.approx(census.cycles[0].period, abs=1e-7)
        else:
            assert o.kind == "equilibrium" and motion == 1 and len(breaks) <= 1  # the reference follows the ramp
            assert abs(final[1]) < 1e-8 and abs(final[0]) <= P["eta"] + 1e-9
            assert final[0] + final[2] == pytest.approx(P["Kv"] * P["alpha"] + P["beta"], abs=1e-9)
            np.testing.assert_allclose(o.end, final, atol=1e-6)  # where this start came to rest
            assert census.equilibria[o.equilibrium].continuum  # one entry for the whole following segment
        fates.append(o.kind)
    assert "cycle" in fates and "equilibrium" in fates  # bistable
    assert fates[len(box.points())] == "equilibrium"  # the paper's start: at rest, zero error
