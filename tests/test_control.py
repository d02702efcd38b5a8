"""python-control loops through orbits.from_control, and the describing function beside the exact cycles.

References: Åström's half-period condition for relay feedback, C (I + e^{Ah})⁻¹ ∫₀ʰ e^{As} ds B = 0 (the relay
switches where y = 0 and the cycle is symmetric, x(h) = −x(0)), solved here with SciPy's expm and brentq on a
realisation written by hand; the describing function's closed forms (ω = √2 and A = 4d/(6π) for the relay
around 1/(s(s+1)(s+2))); solve_ivp simulations of the relay with hysteresis and of the backlash, written here.
"""

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import orbits

control = pytest.importorskip("control")

# 1/(s(s+1)(s+2)) = 1/(s³ + 3s² + 2s), controller canonical form by hand
A3 = np.array([[-3.0, -2.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
B3 = np.array([1.0, 0.0, 0.0])
C3 = np.array([0.0, 0.0, 1.0])


def half_period_condition(A, B, C, h):
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    E = sla.expm(M * h)
    Phi, Gamma = E[:n, :n], E[:n, n]
    return C @ np.linalg.solve(np.eye(n) + Phi, Gamma)


def test_the_relay_around_a_type_1_plant_against_astroms_half_period_condition():
    H = control.tf([1], [1, 3, 2, 0])
    system = orbits.from_control(H, "relay", d=1.0)
    orbit = orbits.find_orbit(system)  # the default start
    h = brentq(lambda h: half_period_condition(A3, B3, C3, h), 1.5, 3.0, xtol=1e-15)
    assert orbit.period == pytest.approx(2 * h, rel=1e-11)
    assert orbit.is_stable
    check = orbits.describing_function_check(H, "relay", d=1.0, starts=16)
    row = check.frame.iloc[0]
    assert len(check.frame) == 1 and row.verdict == "confirmed"
    # python-control's refinement of the intersection (scipy.optimize.minimize) reaches about 3e-6
    assert row.df_frequency == pytest.approx(np.sqrt(2), rel=1e-5)  # phase crossover of 1/(jω(jω+1)(jω+2))
    assert row.df_amplitude == pytest.approx(4 / (6 * np.pi), rel=1e-5)  # |G(j√2)| = 1/6, N(A) = 4d/(πA)
    assert row.period == pytest.approx(2 * h, rel=1e-11)
    assert abs(row.df_period - row.period) / row.period > 0.01  # the describing function is off by about 2 %


def hysteresis_relay_period(A: np.ndarray, B: np.ndarray, d: float, eps: float) -> float:
    """solve_ivp of ẋ = A x + B u, y = x₁, under u = −d·(relay with hysteresis ε): the period from successive
    switchings once they repeat."""
    x, u, times = np.zeros(A.shape[0]), -d, []
    t = 0.0
    for _ in range(60):
        level, direction = (-eps, -1) if u < 0 else (eps, 1)

        def switch(_, x, level=level):
            return x[0] - level

        switch.terminal, switch.direction = True, direction
        r = solve_ivp(lambda _, x, u=u: A @ x + B * u, (0, 100), x, method="DOP853", rtol=1e-12, atol=1e-13,
                      events=switch)
        t += r.t_events[0][0]
        x, u = r.y_events[0][0], -u
        times.append(t)
    return times[-1] - times[-3]


def test_the_describing_function_misses_the_cycle_of_a_first_order_loop():
    """Relay with hysteresis (d = 1, ε = 0.5) around 1/(s+1): the Nyquist curve lies in Re G > 0 and −1/N(A) in
    Re ≤ 0, so the describing function predicts no cycle. Yet y settles towards ∓d in each mode and crosses ∓ε on
    the way, so the relay switches for ever: the cycle has half-period ln((d+ε)/(d−ε)) in closed form. The census
    finds it, and a simulation written here has its period."""
    H = control.tf([1], [1, 1])
    w = np.logspace(-3, 3, 10_000)
    assert np.all((1 / (1j * w + 1)).real > 0)
    check = orbits.describing_function_check(H, "relay_hysteresis", d=1.0, eps=0.5, starts=16)
    assert list(check.frame.verdict) == ["DF missed a cycle"]
    period = check.frame.period[0]
    assert period == pytest.approx(2 * np.log(3.0), rel=1e-12)
    assert period == pytest.approx(hysteresis_relay_period(np.array([[-1.0]]), np.array([1.0]), 1.0, 0.5), rel=1e-9)
    assert check.frame.is_stable[0]


@pytest.mark.slow  # a few seconds: the slow tier
def test_a_wide_hysteresis_around_a_second_order_plant_is_predicted_at_the_band_edge():
    """Around 1/(s+1)² with ε = 0.6 the line Im = −πε/4 = −0.471 meets the Nyquist curve (whose lowest point is
    −3√3/8 = −0.65) at Re ≈ −0.014, at an amplitude just past ε: found only because the amplitudes crowd there.
    The cycle is confirmed, the describing function 6 % off in period."""
    H = control.tf([1], [1, 2, 1])
    check = orbits.describing_function_check(H, "relay_hysteresis", d=1.0, eps=0.6, starts=16)
    assert list(check.frame.verdict) == ["confirmed"]
    A2, B2 = np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([0.0, 1.0])
    assert check.frame.period[0] == pytest.approx(hysteresis_relay_period(A2, B2, 1.0, 0.6), rel=1e-9)
    assert 0.6 < check.frame.df_amplitude[0] < 0.601


def test_pythons_controls_nonlinearity_objects_are_the_named_ones():
    H = control.tf([1], [1, 2, 1])
    named = orbits.find_orbit(orbits.from_control(H, "relay_hysteresis", d=1.5, eps=0.2))
    theirs = orbits.find_orbit(orbits.from_control(H, control.relay_hysteresis_nonlinearity(1.5, 0.2)))
    assert theirs.period == pytest.approx(named.period, rel=1e-12)
    A2, B2 = np.array([[0.0, 1.0], [-1.0, -2.0]]), np.array([0.0, 1.0])
    assert named.period == pytest.approx(hysteresis_relay_period(A2, B2, 1.5, 0.2), rel=1e-9)
    sat = orbits.from_control(control.tf([10], [1, 3, 2, 0]), control.saturation_nonlinearity(1.0))
    assert sat.param_dict(sat.param_values()) == {"limit": 1.0, "k": 1.0}


def test_the_backlash_loop_against_a_simulation():
    """u = −w, w the output of a play of width b driven by y: free while |y − w| < b/2, pushed (ẇ = ẏ) at contact
    until ẏ reverses. 1/(s(s+1)) in position feedback with gain 4, from y = 1: the block overshoots, the play
    turns it back. solve_ivp of the same logic, written here, to t = 15."""
    K, b = 4.0, 0.4
    H = control.tf([K], [1, 1, 0])
    system = orbits.from_control(H, "backlash", b=b)
    plant = orbits.lure.Plant.from_transfer_function([K], [1, 1, 0])  # orbits' realisation = control.ss(H)'s
    A, B, C = plant.A, plant.B, plant.C
    A_ss, _, C_ss = (np.asarray(m, float) for m in (control.ss(H).A, control.ss(H).B, control.ss(H).C))
    np.testing.assert_allclose(A_ss, A)
    x0 = np.linalg.lstsq(C.reshape(1, -1), [1.0], rcond=None)[0]
    sim = orbits.simulate(system, np.append(x0, 1.0), "free", 15.0)

    def field(z, pushed):
        x, w = z[:-1], z[-1]
        xdot = A @ x - B * w
        return np.append(xdot, C @ xdot if pushed else 0.0)

    z, t, mode = np.append(x0, 1.0), 0.0, "free"
    while t < 15.0:
        if mode == "free":
            def up(_, z):
                return C @ z[:-1] - z[-1] - b / 2

            def down(_, z):
                return C @ z[:-1] - z[-1] + b / 2
            up.terminal, up.direction, down.terminal, down.direction = True, 1, True, -1
            events = [up, down]
        else:
            def turn(_, z):
                return C @ (A @ z[:-1] - B * z[-1])
            turn.terminal, turn.direction = True, (-1 if mode == "push_up" else 1)
            events = [turn]
        r = solve_ivp(lambda _, z, pushed=mode != "free": field(z, pushed), (t, 15.0), z, method="DOP853", rtol=1e-12, atol=1e-13,
                      events=events)
        z, t = r.y[:, -1], r.t[-1]
        if r.status == 1:
            fired = next(i for i, te in enumerate(r.t_events) if te.size)
            mode = {("free", 0): "push_up", ("free", 1): "push_down"}.get((mode, fired), "free")
    np.testing.assert_allclose(sim.final_state, z, atol=1e-8)


@pytest.mark.parametrize("make, message", [
    (lambda: orbits.from_control(control.ss(np.eye(2), np.eye(2), np.eye(2), 0), "relay"), "single-input"),
    (lambda: orbits.from_control(control.tf([1, 1], [1, 2]), "relay"), "strictly proper"),
    (lambda: orbits.from_control(control.tf([1], [1, 2], dt=0.1), "relay"), "continuous-time"),
    (lambda: orbits.from_control(control.tf([1], [1, 2]), "magic"), "nonlinearity must be one of"),
    (lambda: orbits.from_control(control.tf([1], [1, 2]), "relay", eps=1.0), "unknown parameters"),
    (lambda: orbits.from_control(control.tf([1], [1, 2]), "relay", d=-1.0), "positive number"),
    (lambda: orbits.from_control("1/(s+1)", "relay"), "python-control LTI"),
])
def test_bad_loops_are_model_errors(make, message):
    with pytest.raises(orbits.ModelError, match=message):
        make()


def test_the_check_draws_the_nyquist_curve_with_the_predictions(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    check = orbits.describing_function_check(control.tf([1], [1, 3, 2, 0]), "relay", starts=8)
    ax = check.plot()
    assert ax.get_xlabel() == "Re" and ax.get_ylabel() == "Im"
    labels = ax.get_legend_handles_labels()[1]
    assert {"H(jω)", "−1/N(A)", "describing-function prediction"} <= set(labels)
    ax.figure.savefig(tmp_path / "df.png")
