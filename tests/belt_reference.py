"""Independent references for the stick–slip block on a belt (models/belt.py), in NumPy/SciPy only.

The model: states x, v; parameters m, k, c, Fs ≥ Fk, vb > 0. In ``slip_slow`` (v < vb)
m v̇ = −k x − c v + Fk; in ``slip_fast`` (v > vb) m v̇ = −k x − c v − Fk; in ``stick`` (v = vb)
ẋ = vb while the held force |k x + c vb| ≤ Fs.

The stick–slip cycle (signature stick[break_back] → slip_slow[catch_up])
-------------------------------------------------------------------------
Stick ends at the breakaway, where k x + c vb reaches Fs:

    x_b = (Fs − c vb)/k,   v = vb.

Every orbit that sticks leaves stick at this one point, whatever it entered with: the cycle's
return map forgets the state (see :func:`return_map_multipliers`).

Slip_slow from (x_b, vb). With y = x − Fk/k the motion is the free damped oscillator
m ÿ + c ẏ + k y = 0, and so is the velocity: m v̈ + c v̇ + k v = 0, with

    v(0) = vb,   a0 := v̇(0) = (−k x_b − c vb + Fk)/m = −(Fs − Fk)/m < 0,
    j0 := v̈(0) = −(k vb + c a0)/m.

With σ = c/(2m), ω_d = √(k/m − σ²) (underdamped, c² < 4 k m):

    v(t) = e^{−σt} [vb cos ω_d t + (a0 + σ vb)/ω_d · sin ω_d t],
    a(t) = v̇(t) = e^{−σt} [a0 cos ω_d t + (j0 + σ a0)/ω_d · sin ω_d t].

a(t) = R e^{−σt} cos(ω_d t − ψ), ψ = atan2((j0 + σ a0)/ω_d, a0), so the velocity's extrema are at
ω_d t = ψ + π/2 + nπ. As a0 < 0 the velocity first falls: its first extremum (t_min, the first
positive zero of a) is the minimum, the next, t_m = t_min + π/ω_d, the maximum v_max = v(t_m).
(At t_m, a = 0 means k x + c vb = Fk: the held force at the top is Fk < Fs, so a block that
reaches the belt there sticks, for t_stick = (Fs − Fk)/(k vb).)

- v_max > vb: v crosses vb upwards before t_m (catch_up, transversal), the block sticks: the
  stick–slip cycle exists.
- v_max = vb: the slip phase's top touches vb tangentially: the grazing, vb = vb*.
- v_max < vb: the block never reaches the belt again (the envelope e^{−σt} only shrinks) and
  decays onto steady sliding (x, v) = (Fk/k, 0): no stick–slip cycle.

For small vb the velocity swing ≈ √(vb² + (Fs − Fk)²/(k m)) ≫ vb, so v_max > vb: the stick–slip
side is vb < vb* (checked by :func:`slip_velocity_maximum`, whose v_max − vb is positive below vb*
and negative above it). Undamped, v_max = √(vb² + (Fs − Fk)²/(k m)) > vb for every vb (no
grazing: vb* → ∞ as c → 0); with damping v_max/vb falls from ∞ (vb → 0) towards e^{−2πσ/ω_d} < 1
(vb → ∞, where the start's v̇ = −(Fs − Fk)/m no longer matters), and v_max − vb changes sign once (at m = k = Fs = 1, Fk = 0.5:
vb* = 0.83069390735261454 at c = 0.05, 0.54904631205793635 at c = 0.1, 0.41953185886375811 at
c = 0.15, checked with mpmath to 20 digits).

vb* is the root of g(vb) = v_max(vb) − vb, found by brentq; t_m itself by brentq on a(t) in a
window of half-width π/(2ω_d) about the closed-form zero (the two agree to rounding).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

RTOL, ATOL = 1e-12, 1e-14


# ---------------------------------------------------------------------------------------------- closed form
def _oscillator(m, k, c, Fs, Fk, vb):
    """(σ, ω_d, x_b, a0, B) of the slip phase from the breakaway; a(t) = e^{−σt}(a0 cos + B sin)."""
    sigma = c / (2.0 * m)
    wd2 = k / m - sigma ** 2
    if wd2 <= 0:
        raise ValueError(f"the slip phase is not underdamped (c = {c} ≥ 2√(km)): no velocity maximum")
    wd = np.sqrt(wd2)
    xb = (Fs - c * vb) / k
    a0 = (-k * xb - c * vb + Fk) / m  # = −(Fs − Fk)/m
    j0 = -(k * vb + c * a0) / m
    B = (j0 + sigma * a0) / wd
    return sigma, wd, xb, a0, B


def slip_state(t, vb, m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5):
    """(x(t), v(t), a(t)) of slip_slow started at the breakaway (x_b, vb), in closed form."""
    sigma, wd, xb, a0, B = _oscillator(m, k, c, Fs, Fk, vb)
    t = np.asarray(t, float)
    e, cs, sn = np.exp(-sigma * t), np.cos(wd * t), np.sin(wd * t)
    y0 = xb - Fk / k
    y = e * (y0 * cs + (vb + sigma * y0) / wd * sn)
    v = e * (vb * cs + (a0 + sigma * vb) / wd * sn)
    a = e * (a0 * cs + B * sn)
    return y + Fk / k, v, a


def slip_velocity_maximum(vb, m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5):
    """(t_m, v_max): the first velocity maximum of slip_slow from the breakaway at belt speed vb.

    t_m is the second positive zero of a(t) = v̇(t) (the first is the minimum), refined by brentq in
    a window of half-width π/(2ω_d) about the closed-form zero (ψ + π/2 + nπ)/ω_d. v_max − vb > 0:
    the slip phase reaches the belt again (stick–slip); < 0: it does not.
    """
    sigma, wd, _, a0, B = _oscillator(m, k, c, Fs, Fk, vb)
    psi = np.arctan2(B, a0)
    theta1 = psi + np.pi / 2
    while theta1 <= 0:
        theta1 += np.pi
    while theta1 - np.pi > 0:
        theta1 -= np.pi
    theta2 = theta1 + np.pi  # ω_d t_m, closed form
    lo, hi = (theta2 - np.pi / 2) / wd, (theta2 + np.pi / 2) / wd

    def acc(t):
        return slip_state(t, vb, m, k, c, Fs, Fk)[2]

    tm = brentq(acc, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200)
    # the zero found is a maximum: a goes from + to −
    assert acc(lo) > 0 > acc(hi), "t_m is not a velocity maximum"
    return float(tm), float(slip_state(tm, vb, m, k, c, Fs, Fk)[1])


def grazing_belt_speed(m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5, bracket=None):
    """vb*: the belt speed where the slip phase's velocity maximum equals vb (tangential restick).

    Root of g(vb) = v_max(vb) − vb by brentq; g > 0 (stick–slip) for vb < vb*, g < 0 above.
    ``bracket`` defaults to a scan of g on a log grid from 1e-3 to 1e2 · (Fs − Fk)/√(k m) for the
    first sign change from + to −.
    """
    def g(vb):
        return slip_velocity_maximum(vb, m, k, c, Fs, Fk)[1] - vb

    if bracket is None:
        scale = (Fs - Fk) / np.sqrt(k * m)
        grid = scale * np.logspace(-3, 2, 401)
        vals = np.array([g(v) for v in grid])
        idx = np.flatnonzero((vals[:-1] > 0) & (vals[1:] <= 0))
        if idx.size == 0:
            raise ValueError("v_max − vb does not change sign from + to − on the scanned range")
        bracket = (grid[idx[0]], grid[idx[0] + 1])
    return float(brentq(g, *bracket, xtol=1e-15, rtol=4 * np.finfo(float).eps, maxiter=200))


def grazing_curve_c(c_values, m=1.0, k=1.0, Fs=1.0, Fk=0.5):
    """vb*(c) for each damping in ``c_values``: the codim-2 grazing curve in the (vb, c) plane."""
    return np.array([grazing_belt_speed(m, k, float(c), Fs, Fk) for c in c_values])


# ---------------------------------------------------------------------------------------------- simulation
# An independent hybrid simulator: solve_ivp (DOP853, rtol 1e-12) with event location, restarted in
# the next mode at each event. SciPy looks for events only by sign changes between its steps, so a
# catch-up just short of the grazing (v − vb > 0 for a moment shorter than a step) would be missed:
# in slip_slow the velocity maxima (a = v̇ falling through 0) are watched too, and a maximum with
# v ≥ vb and no catch-up before it is searched for its crossing on the dense output (brentq).

def _rhs(mode, m, k, c, Fk, vb):
    if mode == "stick":
        return lambda t, s: [vb, 0.0]
    sign = +1.0 if mode == "slip_slow" else -1.0
    return lambda t, s: [s[1], (-k * s[0] - c * s[1] + sign * Fk) / m]


def _ev(fun, direction, terminal=True):
    fun.terminal, fun.direction = terminal, direction
    return fun


def _segment(mode, state, t0, t_end, m, k, c, Fs, Fk, vb, v_section=None):
    """Run ``mode`` from ``state`` at t0 until its first event or t_end.

    Returns (kind, t, state) with kind one of catch_up, fall_back, break_back, break_forward,
    section (v falls through v_section in slip_slow; only if v_section is given) or end.
    """
    f = _rhs(mode, m, k, c, Fk, vb)
    acc = lambda t, s: (-k * s[0] - c * s[1] + (Fk if mode == "slip_slow" else -Fk)) / m  # noqa: E731
    if mode == "stick":
        names = ["break_back", "break_forward"]
        events = [_ev(lambda t, s: k * s[0] + c * vb - Fs, +1), _ev(lambda t, s: -(k * s[0] + c * vb) - Fs, +1)]
    elif mode == "slip_slow":
        names = ["catch_up", "top", "bottom"] + (["section"] if v_section is not None else [])
        # (separate function objects: _ev sets the direction on the function itself)
        events = [_ev(lambda t, s: s[1] - vb, +1, False), _ev(lambda t, s: acc(t, s), -1, False),
                  _ev(lambda t, s: acc(t, s), +1, False)]
        if v_section is not None:
            events.append(_ev(lambda t, s: s[1] - v_section, -1))
    else:
        names = ["fall_back"]
        events = [_ev(lambda t, s: s[1] - vb, -1)]
    sol = solve_ivp(f, (t0, t_end), np.asarray(state, float), method="DOP853", rtol=RTOL, atol=ATOL,
                    events=events, dense_output=True)
    hits = {n: np.asarray(te) for n, te in zip(names, sol.t_events)}
    if mode == "slip_slow":
        t_stop = hits["section"][0] if v_section is not None and hits["section"].size else sol.t[-1]
        crossings = [t for t in hits["catch_up"] if t > t0]
        for top in hits["top"]:
            if sol.sol(top)[1] >= vb and not any(t <= top for t in crossings):
                below = [b for b in hits["bottom"] if b < top]
                lo = below[-1] if below else t0
                crossings.append(brentq(lambda t: sol.sol(t)[1] - vb, lo, top, xtol=1e-15,
                                        rtol=4 * np.finfo(float).eps))
        crossings = sorted(t for t in crossings if t <= t_stop)
        if crossings:
            tc = crossings[0]
            # the state there by integrating exactly to tc (not the interpolant)
            again = solve_ivp(f, (t0, tc), np.asarray(state, float), method="DOP853", rtol=RTOL, atol=ATOL)
            return "catch_up", tc, np.array([again.y[0, -1], vb])
        if v_section is not None and hits["section"].size:
            return "section", float(hits["section"][0]), np.array(sol.y_events[3][0], float)
        return "end", float(sol.t[-1]), sol.y[:, -1].copy()
    for n, i in zip(names, range(len(names))):
        if sol.t_events[i].size:
            return n, float(sol.t_events[i][0]), np.array(sol.y_events[i][0], float)
    return "end", float(sol.t[-1]), sol.y[:, -1].copy()


def _after(kind, state, m, k, c, Fs, Fk, vb):
    """The mode entered at an event (the model's transitions, conditions included) and the state."""
    if kind == "break_back":
        return "slip_slow", state
    if kind == "break_forward":
        return "slip_fast", state
    held = k * state[0] + c * vb
    if abs(held) <= Fs:
        return "stick", np.array([state[0], vb])
    return ("slip_slow" if held - Fs > 0 else "slip_fast"), state


def hybrid_motion(state, mode, t_end, m, k, c, Fs, Fk, vb, v_section=None, max_events=100):
    """The hybrid motion from (state, mode) at t = 0 until t_end or (with v_section) the first
    downward crossing of v = v_section in slip_slow. Returns (t, state, log of (mode, event, time))."""
    t, state, log = 0.0, np.asarray(state, float), []
    for _ in range(max_events):
        kind, t, s = _segment(mode, state, t, t_end, m, k, c, Fs, Fk, vb, v_section)
        log.append((mode, kind, t))
        if kind in ("end", "section"):
            return t, s, log
        mode, state = _after(kind, s, m, k, c, Fs, Fk, vb)
    raise RuntimeError(f"more than {max_events} events")


def simulate_to_section(x0, v_section, m, k, c, Fs, Fk, vb, t_max=200.0):
    """The Poincaré map on Σ = {v = v_section, v̇ < 0, slip_slow}: start in slip_slow at
    (x0, v_section), run to the velocity minimum (before which neither a catch-up nor a return to Σ
    can happen, v̇ < 0 all the way), then on to the next downward crossing of Σ. Returns
    (x on return, log). Σ is transversal to the cycle's slip phase for any v_section strictly
    between its velocity minimum and vb.
    """
    bottom = _ev(lambda t, s: -k * s[0] - c * s[1] + Fk, +1)
    sol = solve_ivp(_rhs("slip_slow", m, k, c, Fk, vb), (0.0, t_max), [x0, v_section], method="DOP853", rtol=RTOL,
                    atol=ATOL, events=[bottom])
    if not sol.t_events[0].size:
        raise RuntimeError("no velocity minimum in the first slip phase")
    t1, s1 = float(sol.t_events[0][0]), np.array(sol.y_events[0][0], float)
    t, s, log = hybrid_motion(s1, "slip_slow", t_max, m, k, c, Fs, Fk, vb, v_section)
    if log[-1][1] != "section":
        raise RuntimeError("no return to the section within t_max")
    return float(s[0]), [("slip_slow", "bottom", t1)] + [(md, kd, t1 + tt) for md, kd, tt in log]


def return_map_multipliers(m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5, vb=0.3, h=1e-6, v_section=None):
    """The non-trivial Floquet multiplier of the stick–slip cycle from a simulated Poincaré map.

    Section Σ = {v = v_section, v̇ < 0} in the slip phase (default: midway between the slip phase's
    velocity minimum and vb), coordinate x. The fixed point x* is the cycle's crossing of Σ
    (one return from the closed-form breakaway motion), and the multiplier is estimated by central,
    left and right differences of P(x) with step h. Returns a dict:

    ``x_star``, ``fixed_point_defect`` = P(x*) − x*, ``central``, ``left``, ``right`` (difference
    quotients), ``P`` = (P(x* − h), P(x*), P(x* + h)), ``sticks`` (did each of the three motions
    reach stick?) and ``v_section``.

    Why the answer is 0. The cycle passes through stick, and stick ends where k x + c vb = Fs at
    v = vb: one point, whatever the state on entry (the reset v := vb and the fixed breakaway guard
    remove both directions). So P is constant on the set of x whose motion sticks: P'(x*) = 0, the
    non-trivial multiplier is exactly 0 (the monodromy matrix is rank one: eigenvalues 1, 0).

    In the saltation matrix at catch_up, S = G_x + (f_stick − G_x f_slip) h_xᵀ/(h_x f_slip) with
    G_x = diag(1, 0), h_x = (0, 1): f_stick − G_x f_slip = (vb − v, 0) = 0 at the event, so
    S = diag(1, 0) at every catch-up, however small h_x f_slip = v̇ is. At the grazing (v̇ = 0) the
    formula is 0/0; its value (and the limit along the branch) is still diag(1, 0), and the
    multiplier still 0: a correct code reports μ = 0, |μ| < 1, stable — not NaN.

    At vb = vb* exactly the map is only one-sided: x on one side of x* sticks (P = x*, slope 0);
    on the other the top falls short of vb, the block slips on, and P jumps (a discontinuous map,
    the orbit is then not continued). ``left``/``right`` show this; near but below vb* the central
    difference is 0 as long as h is smaller than the distance to the grazing along Σ.
    """
    tmin_closed, vmin = _slip_minimum(vb, m, k, c, Fs, Fk)
    if v_section is None:
        v_section = 0.5 * (vmin + vb)
    # the cycle's crossing of Σ: the first downward crossing after the breakaway, in closed form + brentq
    ts = brentq(lambda t: slip_state(t, vb, m, k, c, Fs, Fk)[1] - v_section, 0.0, tmin_closed, xtol=1e-15,
                rtol=4 * np.finfo(float).eps)
    x_star = float(slip_state(ts, vb, m, k, c, Fs, Fk)[0])

    def P(x):
        xr, log = simulate_to_section(x, v_section, m, k, c, Fs, Fk, vb)
        return xr, any(mode == "stick" for mode, _, _ in log)

    p0, s0 = P(x_star)
    pp, sp = P(x_star + h)
    pm, sm = P(x_star - h)
    return {"x_star": x_star, "fixed_point_defect": p0 - x_star, "central": (pp - pm) / (2 * h),
            "left": (p0 - pm) / h, "right": (pp - p0) / h, "sticks": (sm, s0, sp), "P": (pm, p0, pp),
            "v_section": v_section}


def _slip_minimum(vb, m, k, c, Fs, Fk):
    """(t_min, v_min): the slip phase's first velocity extremum, the minimum."""
    tm, _ = slip_velocity_maximum(vb, m, k, c, Fs, Fk)
    _, wd, _, _, _ = _oscillator(m, k, c, Fs, Fk, vb)
    tmin = tm - np.pi / wd
    return tmin, float(slip_state(tmin, vb, m, k, c, Fs, Fk)[1])


def monodromy_fd(m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5, vb=0.3, h=1e-6):
    """Central differences of the time-T map at a slip-phase point of the cycle: a 2×2 matrix whose
    eigenvalues should be {1 (trivial, along the flow), 0 (non-trivial)}. T = t_slip + t_stick.

    The start is on the cycle at time t_min/2 after the breakaway (well inside slip_slow).
    """
    tmin, _ = _slip_minimum(vb, m, k, c, Fs, Fk)
    # the cycle's slip duration: the upward crossing of vb before t_m
    tm, vmax = slip_velocity_maximum(vb, m, k, c, Fs, Fk)
    if vmax <= vb:
        raise ValueError(f"no stick–slip cycle at vb = {vb} (v_max = {vmax} ≤ vb)")
    t_slip = brentq(lambda t: slip_state(t, vb, m, k, c, Fs, Fk)[1] - vb, tmin, tm, xtol=1e-15,
                    rtol=4 * np.finfo(float).eps)
    x_c = slip_state(t_slip, vb, m, k, c, Fs, Fk)[0]
    t_stick = ((Fs - c * vb) / k - x_c) / vb
    T = t_slip + t_stick
    s0 = 0.5 * tmin
    x0 = np.array(slip_state(s0, vb, m, k, c, Fs, Fk)[:2], float)

    def flow(z):
        return _flow_for(z, T, m, k, c, Fs, Fk, vb)

    J = np.empty((2, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        J[:, i] = (flow(x0 + e) - flow(x0 - e)) / (2 * h)
    return J, float(T), np.linalg.eigvals(J)


def _flow_for(z, T, m, k, c, Fs, Fk, vb):
    """The hybrid motion from slip_slow at z for time T."""
    return hybrid_motion(z, "slip_slow", T, m, k, c, Fs, Fk, vb)[1]


def cycle_durations(m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5, vb=0.3):
    """(t_slip, t_stick) of the stick–slip cycle: t_slip the upward crossing of v = vb before t_m
    (= t_m at the grazing), t_stick = (x_b − x(t_slip))/vb."""
    tm, vmax = slip_velocity_maximum(vb, m, k, c, Fs, Fk)
    if vmax < vb:
        raise ValueError(f"no stick–slip cycle at vb = {vb} (v_max − vb = {vmax - vb:.3g} < 0)")
    tmin, _ = _slip_minimum(vb, m, k, c, Fs, Fk)
    g = lambda t: slip_state(t, vb, m, k, c, Fs, Fk)[1] - vb  # noqa: E731
    t_slip = tm if g(tm) <= 0 else brentq(g, tmin, tm, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    x_c = float(slip_state(t_slip, vb, m, k, c, Fs, Fk)[0])
    return float(t_slip), ((Fs - c * vb) / k - x_c) / vb


def monodromy_closed_form(m=1.0, k=1.0, c=0.1, Fs=1.0, Fk=0.5, vb=0.3):
    """M = S_b Φ_stick S_c Φ_slip from the breakaway (the start of slip_slow), exactly:
    Φ_slip = expm(A t_slip), A = [[0, 1], [−k/m, −c/m]]; S_c = diag(1, 0) (catch-up with the reset
    v := vb; the (f_stick − G_x f_slip) term vanishes identically, so this holds at the grazing too);
    Φ_stick = I; S_b = I + (f_slip − f_stick) h_xᵀ/(h_x f_stick) = [[1, 0], [a0/vb, 1]] with
    h_x = (k, 0), f_stick = (vb, 0), f_slip = (vb, a0). Returns (M, eigenvalues): {1, 0}."""
    from scipy.linalg import expm

    t_slip, _ = cycle_durations(m, k, c, Fs, Fk, vb)
    A = np.array([[0.0, 1.0], [-k / m, -c / m]])
    a0 = -(Fs - Fk) / m
    Sc = np.diag([1.0, 0.0])
    Sb = np.array([[1.0, 0.0], [a0 / vb, 1.0]])
    M = Sb @ Sc @ expm(A * t_slip)
    return M, np.linalg.eigvals(M)
