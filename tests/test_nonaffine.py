"""A non-affine mode (CVODES flows) against SciPy's solve_ivp, and its orbit's multiplier in closed form."""

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

import orbits
from orbits.functions import functions_of

MU = 1.0


def vdp_system(mu=MU):
    """Van der Pol as a one-mode hybrid system: the event x1 rising through 0 (identity reset) marks the phase."""
    s = orbits.HybridSystem(("x1", "x2"), {"mu": mu}, name="vdp")
    x1, x2 = s.states
    s.add_mode("vdp", [x2, s.params.mu * (1 - x1**2) * x2 - x1])
    s.add_event("up", x1, +1)
    s.add_transition("vdp", "up", "vdp")
    return s


def vdp(t, x, mu=MU):
    return [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0]]


def test_mode_is_not_affine_and_its_flow_matches_solve_ivp():
    s = vdp_system()
    assert not s.mode("vdp").affine
    flow = functions_of(s).flow("vdp")
    x0, T = np.array([0.5, -1.0]), 3.7
    y, Phi, fy = (np.array(v) for v in flow(x0, T, [MU]))
    ref = solve_ivp(vdp, (0, T), x0, method="DOP853", rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(y.ravel(), ref.y[:, -1], atol=1e-9)
    np.testing.assert_allclose(fy.ravel(), vdp(0, ref.y[:, -1]), atol=1e-9)
    # Φ = ∂φ/∂x0 against central differences of solve_ivp
    h = 1e-6
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        col = (solve_ivp(vdp, (0, T), x0 + e, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]
               - solve_ivp(vdp, (0, T), x0 - e, method="DOP853", rtol=1e-13, atol=1e-13).y[:, -1]) / (2 * h)
        np.testing.assert_allclose(Phi[:, i], col, atol=1e-6)


def test_limit_cycle_period_and_multiplier():
    s = vdp_system()
    orbit = orbits.find_orbit(s, x0=[0.1, 0.0], mode="vdp")
    # independent reference: solve_ivp's own event location, after the transient
    up = lambda t, x: x[0]  # noqa: E731
    up.direction = 1
    ref = solve_ivp(vdp, (0, 200), [0.1, 0.0], method="DOP853", rtol=1e-13, atol=1e-13, events=up, dense_output=True)
    times = ref.t_events[0]
    T_ref = times[-1] - times[-2]
    assert orbit.period == pytest.approx(T_ref, abs=1e-8)
    assert orbit.period == pytest.approx(6.663286859323130, abs=1e-8)  # the published value for μ = 1
    # Liouville: the non-trivial multiplier of a planar cycle is exp(∮ div f dt), div f = μ (1 − x1²)
    integral = quad(lambda t: MU * (1 - ref.sol(t)[0] ** 2), times[-2], times[-1], limit=200, epsabs=1e-12)[0]
    assert orbit.multipliers[0].real == pytest.approx(np.exp(integral), rel=1e-6)
    assert orbit.is_stable


def test_non_affine_hysteresis_relay_against_a_solve_ivp_simulation():
    """A damped pendulum under a relay with hysteresis on its angle: two non-affine modes."""
    s = orbits.HybridSystem(("q", "w"), {"d": 0.5, "eps": 0.2}, name="pendulum_relay")
    q, w = s.states
    p = s.params
    s.add_mode("plus", [w, -ca.sin(q) - 0.2 * w - p.d])
    s.add_mode("minus", [w, -ca.sin(q) - 0.2 * w + p.d])
    s.add_event("fall", q + p.eps, -1)
    s.add_event("rise", q - p.eps, +1)
    s.add_transition("plus", "fall", "minus")
    s.add_transition("minus", "rise", "plus")
    orbit = orbits.find_orbit(s, x0=[0.3, 0.0], mode="plus")
    assert not s.mode("plus").affine

    def rhs(sign):
        return lambda t, x: [x[1], -np.sin(x[0]) - 0.2 * x[1] - sign * 0.5]

    def switch(sign):
        event = (lambda t, x: x[0] + 0.2) if sign > 0 else (lambda t, x: x[0] - 0.2)
        event.terminal, event.direction = True, -sign
        return event

    x, sign, t, events = np.array([0.3, 0.0]), 1, 0.0, []
    for _ in range(80):
        r = solve_ivp(rhs(sign), (0, 50), x, method="DOP853", rtol=1e-12, atol=1e-12, events=switch(sign))
        t += r.t_events[0][0]
        x, sign = r.y_events[0][0], -sign
        events.append(t)
    assert orbit.period == pytest.approx(events[-1] - events[-3], abs=1e-8)


def vdp_period(integrator: str, steps: int) -> float:
    s = vdp_system()
    s.integrator, s.integrator_steps = integrator, steps
    return orbits.find_orbit(s, x0=[0.0, 2.0], mode="vdp").period


T_VDP = 6.663286859323130  # the published period for μ = 1


def test_rk4_reaches_the_period_to_its_order():
    """RK4 over fixed steps, error ∝ h⁴: 1000 steps per segment give the period to 1e-9, twice as many about 16×
    closer (at least 8× here)."""
    coarse, fine = abs(vdp_period("rk", 1000) - T_VDP), abs(vdp_period("rk", 2000) - T_VDP)
    assert coarse < 1e-9 * T_VDP and fine < coarse / 8


def test_collocation_reaches_the_period():
    """CasADi's Legendre collocation (order 8 per step; its inner Newton solve limits it near 1e-11)."""
    assert abs(vdp_period("collocation", 100) - T_VDP) < 1e-10 * T_VDP


def test_the_integrator_setting_is_validated():
    with pytest.raises(orbits.ModelError, match="integrator must be one of"):
        orbits.HybridSystem(("x",), {}, integrator="euler")
    with pytest.raises(orbits.ModelError, match="integrator_steps"):
        orbits.HybridSystem(("x",), {}, integrator="rk", integrator_steps=0)
