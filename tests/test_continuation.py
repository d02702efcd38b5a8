"""Continuation: every event type located against a reference computed independently in the test."""

import casadi as ca
import numpy as np
import pytest
import scipy.linalg as sla
from clocked import clocked_map, orbit_at
from scipy.optimize import brentq, fsolve, minimize_scalar

import orbits
from orbits.admissibility import violations
from orbits.models.belt import coulomb_belt
from orbits.models.lure import Plant, relay_hysteresis_loop, relay_loop
from orbits.simulate import Stepper

QUIET = dict(progress=False)


def kinds(branch):
    return [e.kind for e in branch.events]


def only(branch, kind):
    found = [e for e in branch.events if e.kind == kind]
    assert len(found) == 1, f"expected one {kind}, got {kinds(branch)}"
    return found[0]


# ---------------------------------------------------------------- bifurcations of maps (closed forms)
def test_fold_of_x_squared_plus_lambda():
    """x ↦ x² + λ: fixed points x² − x + λ = 0 meet at λ = 1/4 (multiplier 2x = 1)."""
    s = clocked_map(("x",), {"lam": 0.0}, lambda x, p: [x[0] ** 2 + p.lam])
    b = orbits.continuation(orbit_at(s, [0.0], {"lam": 0.0}), "lam", (-1.0, 1.0), **QUIET)
    e = only(b, "fold")
    assert e.value == pytest.approx(0.25, abs=1e-10)
    assert e.point.states[0, 0] == pytest.approx(0.5, abs=1e-5)
    assert e.orbit.multipliers[0].real == pytest.approx(1.0, abs=1e-5)


def test_period_doubling_of_lambda_minus_x_squared():
    """x ↦ λ − x²: the fixed point's multiplier −2x* passes −1 at x* = 1/2, λ = 3/4."""
    s = clocked_map(("x",), {"lam": 0.5}, lambda x, p: [p.lam - x[0] ** 2])
    b = orbits.continuation(orbit_at(s, [0.4], {"lam": 0.5}), "lam", (0.0, 1.0), **QUIET)
    e = only(b, "period_doubling")
    assert e.value == pytest.approx(0.75, abs=1e-10)
    assert e.orbit.multipliers[0].real == pytest.approx(-1.0, abs=1e-8)


def test_neimark_sacker_of_the_delayed_logistic_map():
    """(x, y) ↦ (λ x (1 − y), x): at x* = y* = 1 − 1/λ the multipliers satisfy μ² − μ + λ − 1 = 0, a complex
    pair of modulus √(λ − 1) that leaves the unit circle at λ = 2."""
    s = clocked_map(("x", "y"), {"lam": 1.5}, lambda x, p: [p.lam * x[0] * (1 - x[1]), x[0]])
    b = orbits.continuation(orbit_at(s, [0.3, 0.3], {"lam": 1.5}), "lam", (1.4, 2.5), **QUIET)
    e = only(b, "neimark_sacker")
    assert e.value == pytest.approx(2.0, abs=1e-10)
    assert np.abs(e.orbit.multipliers) == pytest.approx([1.0, 1.0], abs=1e-8)


def test_branch_point_of_the_logistic_map():
    """x ↦ λ x (1 − x): the branches x = 0 and x = 1 − 1/λ cross at λ = 1 (transcritical)."""
    s = clocked_map(("x",), {"lam": 0.5}, lambda x, p: [p.lam * x[0] * (1 - x[0])])
    b = orbits.continuation(orbit_at(s, [0.0], {"lam": 0.5}), "lam", (0.0, 2.0), **QUIET)
    e = only(b, "branch_point")
    assert e.value == pytest.approx(1.0, abs=1e-10)


# ---------------------------------------------------------------- continuous-time references
def hysteresis_eps(plant: Plant, h: float, d: float = 1.0) -> float:
    """ε of the symmetric hysteresis-relay orbit with half period h: C (I + e^{Ah})^{-1} A^{-1} (e^{Ah} − I) B d."""
    A, B, C = plant.A, plant.B, plant.C
    E, I = sla.expm(A * h), np.eye(plant.n)
    return float(C @ np.linalg.solve(I + E, np.linalg.solve(A, (E - I) @ B * d)))


def test_fold_of_the_hysteresis_relay_cycle():
    plant = Plant.from_transfer_function([1.0], np.polymul([1, 1], [1, 0.2, 1]))
    s = relay_hysteresis_loop(plant, eps=1.0)
    b = orbits.continuation(orbits.find_orbit(s, x0=[0, 0, 0], mode="plus"), "eps", (0.5, 6.0), **QUIET)
    ref = minimize_scalar(lambda h: -hysteresis_eps(plant, h), bounds=(2.5, 4.0), method="bounded",
                          options={"xatol": 1e-12})
    e = only(b, "fold")
    assert e.value == pytest.approx(-ref.fun, abs=1e-8)
    assert e.point.period == pytest.approx(2 * ref.x, abs=1e-4)


def test_period_to_infinity_of_the_hysteresis_relay():
    """For G = 1/(s+1)^2 the symmetric cycle exists for ε < d G(0) = 1 and its period grows without bound."""
    s = relay_hysteresis_loop(Plant.from_transfer_function([1.0], [1.0, 2.0, 1.0]), eps=0.1)
    b = orbits.continuation(orbits.find_orbit(s, x0=[0, 0], mode="plus"), "eps", (0.01, 2.0), direction=+1, **QUIET)
    e = only(b, "homoclinic")
    assert e.value == pytest.approx(1.0, abs=1e-8)
    assert e.point.period > 50 * b.points[0].period


def test_amplitude_to_zero_of_the_relay_cycle():
    """The relay cycle scales with d: it shrinks to the origin at d = 0."""
    s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
    b = orbits.continuation(orbits.find_orbit(s, x0=[0.1, 0, 0], mode="plus"), "d", (-1.0, 2.0), direction=-1, **QUIET)
    e = only(b, "amplitude_zero")
    assert e.value == pytest.approx(0.0, abs=1e-8)


def belt_critical_speed(c: float, m=1.0, k=1.0, Fs=1.5, Fk=1.0) -> float:
    """The belt speed at which the slip phase's velocity maximum just reaches the belt speed.

    Slip from breakaway: u = x − Fk/k obeys m ü + c u̇ + k u = 0 from u0 = (Fs − Fk − c vb)/k, u̇0 = vb."""
    a = c / (2 * m)
    w = np.sqrt(k / m - a * a)

    def vmax(vb):
        u0, du0 = (Fs - Fk - c * vb) / k, vb
        A, B = u0, (du0 + a * u0) / w

        def du(t):
            return np.exp(-a * t) * (-a * (A * np.cos(w * t) + B * np.sin(w * t)) + w * (-A * np.sin(w * t) + B * np.cos(w * t)))

        def ddu(t):
            return -(k * (np.exp(-a * t) * (A * np.cos(w * t) + B * np.sin(w * t))) + c * du(t)) / m

        # the velocity falls first (ü0 = −(Fs − Fk)/m), reaches a minimum, then a maximum: the second zero of ü
        grid = np.linspace(1e-9, 2 * np.pi / w, 4001)
        z = np.flatnonzero(np.diff(np.sign(ddu(grid))) != 0)
        t_max = brentq(ddu, grid[z[1]], grid[z[1] + 1], xtol=1e-15)
        return du(t_max)

    return brentq(lambda vb: vmax(vb) - vb, 0.05, 1.0, xtol=1e-15)


def test_grazing_of_the_damped_belt_cycle_at_the_critical_speed():
    c = 0.2
    s = coulomb_belt(c=c, Fs=1.5, Fk=1.0, vb=0.2)
    b = orbits.continuation(orbits.find_orbit(s, x0=[0, 0.2], mode="stick"), "vb", (0.05, 3.0), **QUIET)
    e = only(b, "grazing")
    assert e.value == pytest.approx(belt_critical_speed(c), abs=1e-8)
    assert e.point.signature[e.segment].event == "catch_up"


def test_interior_grazing_of_a_guard_the_relay_cycle_never_reaches():
    """Relay loop with an extra guard y = L in mode plus: the cycle, which scales with d, first touches it
    when d · max y(d = 1) = L."""
    plant = Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0])
    s = relay_loop(plant)
    s.add_mode("stopped", [0, 0, 0])
    s.add_event("limit", s.states[2] - 0.5, +1)
    s.add_transition("plus", "limit", "stopped")
    orbit = orbits.find_orbit(s, x0=[0.1, 0, 0], mode="plus")
    b = orbits.continuation(orbit, "d", (0.5, 6.0), direction=+1, **QUIET)
    # reference: the maximum of y over the plus half of the d = 1 cycle, from Åström's closed form
    A, B, C = plant.A, plant.B, plant.C
    I = np.eye(3)

    def start(h):
        E = sla.expm(A * h)
        return np.linalg.solve(I + E, np.linalg.solve(A, (E - I) @ B))

    h = brentq(lambda h: C @ start(h), 0.5, 3.0, xtol=1e-15)
    x0 = start(h)  # y rises through 0 here and the relay gives u = −1

    def x(t):
        E = sla.expm(A * t)
        return E @ x0 - np.linalg.solve(A, (E - I) @ B)

    ts = np.linspace(0, h, 2001)
    j = int(np.argmax([C @ x(t) for t in ts]))
    t_star = brentq(lambda t: C @ A @ x(t) - C @ B, ts[j - 1], ts[j + 1], xtol=1e-15)
    e = only(b, "interior_grazing")
    assert e.value == pytest.approx(0.5 / (C @ x(t_star)), abs=1e-8)
    assert e.guard == "limit"


# ---------------------------------------------------------------- crossing ↔ sliding: collapse and signature change
def dbjv(sigma=0.2, zeta=0.2):
    """Relay feedback with G(s) = (s² − 2σ s + 1)/((s + 1)(s² + 2ζ s + 1)): C B = 1, so it can slide."""
    s = orbits.HybridSystem(("x1", "x2", "x3"), {"sigma": sigma, "zeta": zeta, "d": 1.0}, name="dbjv")
    x, p = s.x, s.params
    a = 2 * p.zeta + 1  # (s + 1)(s² + 2ζ s + 1) = s³ + a s² + a s + 1
    A = ca.vertcat(ca.horzcat(-a, -a, -1), ca.horzcat(1, 0, 0), ca.horzcat(0, 1, 0))
    B = ca.DM([1, 0, 0])
    y = ca.mtimes(ca.horzcat(1, -2 * p.sigma, 1), x)
    s.add_mode("minus", ca.mtimes(A, x) + B * p.d)
    s.add_mode("plus", ca.mtimes(A, x) - B * p.d)
    s.add_sliding_mode("slide", y, below="minus", above="plus")
    a = 2 * zeta + 1
    return s, np.array([[-a, -a, -1], [1, 0, 0], [0, 1, 0]]), np.array([1.0, 0, 0])


def sliding_onset(zeta=0.2):
    """σ* where the symmetric crossing cycle arrives tangentially to the field beyond the surface:
    Åström's conditions C x0 = 0 with x0 = (I + E)^{-1} A^{-1} (E − I) B, and σ⁺(x0) = C A x0 − C B = 0."""
    _, A, B = dbjv(0.4, zeta)
    I = np.eye(3)

    def eqs(v):
        h, sigma = v
        C = np.array([1, -2 * sigma, 1])
        E = sla.expm(A * h)
        x0 = np.linalg.solve(I + E, np.linalg.solve(A, (E - I) @ B))
        return [C @ x0, C @ A @ x0 - C @ B]

    h, sigma = fsolve(eqs, [3.4, 0.42], xtol=1e-13)
    return sigma


def test_sliding_segment_collapse_is_located():
    s, *_ = dbjv(0.3)
    orbit = orbits.find_orbit(s, x0=[0.1, 0.2, 0.3], mode="plus", t_max=500)
    assert "slide" in orbit.signature.modes
    b = orbits.continuation(orbit, "sigma", (0.2, 0.6), direction=+1, detect=("collapse",), signature_changes=True,
                            **QUIET)
    e = only(b, "collapse")
    assert e.value == pytest.approx(sliding_onset(), abs=1e-8)
    assert e.point.signature[e.segment].mode == "slide"
    change = only(b, "signature_change")  # the sliding segments are removed: a crossing cycle
    assert "slide" not in change.point.signature.modes and b.points[-1].value == pytest.approx(0.6)


def test_collapse_curve_in_two_parameters():
    s, *_ = dbjv(0.3)
    orbit = orbits.find_orbit(s, x0=[0.1, 0.2, 0.3], mode="plus", t_max=500)
    b = orbits.continuation(orbit, "sigma", (0.2, 0.6), direction=+1, detect=("collapse",), **QUIET)
    curve = orbits.continue_event(only(b, "collapse"), "zeta", (0.15, 0.3), **QUIET)
    frame = curve.frame
    assert frame["zeta"].min() == pytest.approx(0.15) and frame["zeta"].max() == pytest.approx(0.3)
    for zeta, sigma in list(zip(frame["zeta"], frame["sigma"]))[::3]:
        assert sigma == pytest.approx(sliding_onset(zeta), abs=1e-8)


def test_continuation_across_the_crossing_to_sliding_change():
    s, *_ = dbjv(0.6)
    orbit = orbits.find_orbit(s, x0=[0.1, 0.2, 0.3], mode="plus", t_max=500)
    assert "slide" not in orbit.signature.modes
    b = orbits.continuation(orbit, "sigma", (0.25, 0.6), direction=-1, signature_changes=True, **QUIET)
    e = only(b, "condition")
    assert e.value == pytest.approx(sliding_onset(), abs=1e-8)
    change = only(b, "signature_change")
    assert "slide" in change.point.signature.modes
    # every point past the change is an orbit of the system, checked densely by the simulator
    after = [p for p in b.points if p.value < e.value - 1e-6]
    assert len(after) >= 5 and all("slide" in p.signature.modes for p in after)
    for p in after[:: max(1, len(after) // 5)]:
        orbit = p.orbit(s)
        assert violations(Stepper(s, p.p), p.signature, orbit.transitions, p.states, p.durations) == []
        sim = orbits.simulate(s, p.states[0], p.signature[0].mode, p.period, params=orbit.params)
        np.testing.assert_allclose(sim.final_state, p.states[0], atol=1e-9)
