"""Issue 14, "What it must show", item 1: each class of answer against an independent reference.

The references share nothing with orbits' solver: a SciPy Filippov simulation of the relay loop (sliding by
the equivalent control), exact affine flows (expm) and brentq for the half-return maps of the symmetric
Liénard systems (period, and multiplier from the divergence integral exp ∮ −F'(x1) dt), SciPy simulations
for basins and for Chua's Lyapunov exponent (Benettin), and closed forms (the relay centre's period, the
circle criterion). The systems are in ``tests/census_systems.py``.
"""

from __future__ import annotations

import re
import warnings

import numpy as np
import pytest
from census_systems import (
    CHUA_X0,
    FOCUS_BAND,
    NESTED_BANDS,
    RELAY_D,
    RELAY_X0,
    SATURATED,
    chua,
    chua_field,
    focus_band,
    lienard_F,
    nested_bands,
    relay_centre,
    relay_plant,
    saturated_loop,
    sliding_relay,
)
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq
from scipy.stats import qmc

import orbits

census = orbits.census

DISHONEST = ("no periodic orbit", "no cycle exists", "does not exist", "no limit cycle")


def assert_honest(err: orbits.NoCycleFound) -> None:
    """A NoCycleFound from find_orbit speaks about its start and never claims that no cycle exists."""
    text = str(err).lower()
    assert "this start" in text, str(err)
    assert not any(phrase in text for phrase in DISHONEST), str(err)


def no_cycle(system, x0, mode, **kw) -> orbits.NoCycleFound:
    """find_orbit from (x0, mode) must raise NoCycleFound, without any warning reaching the caller."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        with pytest.raises(orbits.NoCycleFound) as info:
            orbits.find_orbit(system, x0=x0, mode=mode, **kw)
    assert not caught, [f"{w.category.__name__}: {w.message}" for w in caught]
    assert_honest(info.value)
    return info.value


def run_census(system, starts, **kw):
    """orbits.census with workers=1, asserting that no warning reaches the caller."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = census(system, starts, workers=1, **kw)
    assert not caught, [f"{w.category.__name__}: {w.message}" for w in caught]
    return result


# ====================================================================== references
def relay_reference(A, b, c, d, x0, t_end, rtol=1e-12, atol=1e-14):
    """Filippov simulation of ẋ = A x + b u, u = −d sign(c x), in SciPy (DOP853, terminal events).

    Off the surface u = ∓d; reaching y = 0 the motion slides if |u_eq| < d, u_eq = −(c A x)/(c b), with
    ẋ = A x + b u_eq, and leaves the surface into ``plus`` (y > 0) when u_eq falls to −d, into ``minus``
    when it rises to +d. Returns the switches [(t, from, to, x)].
    """
    cb = float(c @ b)
    assert cb > 0
    S = A - np.outer(b, c @ A) / cb

    def u_eq(z):
        return -float(c @ A @ z) / cb

    x, t, log = np.asarray(x0, dtype=float), 0.0, []
    region = "plus" if c @ x > 0 else "minus"
    while t < t_end:
        if region == "slide":
            x = x - c * (c @ x) / (c @ c)  # back onto y = 0 (removes integration drift)

            def leave_up(_t, z):
                return u_eq(z) + d

            def leave_down(_t, z):
                return u_eq(z) - d

            leave_up.terminal, leave_up.direction = True, -1
            leave_down.terminal, leave_down.direction = True, +1
            events, targets = [leave_up, leave_down], ["plus", "minus"]

            def rhs(_t, z):
                return S @ z
        else:
            u = -d if region == "plus" else d

            def reach(_t, z):
                return c @ z

            reach.terminal, reach.direction = True, (-1 if region == "plus" else +1)
            events, targets = [reach], [None]

            def rhs(_t, z, u=u):
                return A @ z + b * u
        sol = solve_ivp(rhs, (t, t_end), x, method="DOP853", rtol=rtol, atol=atol, events=events)
        if sol.status != 1:
            break
        k = next(i for i, te in enumerate(sol.t_events) if te.size)
        t, x = float(sol.t_events[k][0]), sol.y_events[k][0]
        to = targets[k] or ("slide" if abs(u_eq(x)) < d else ("minus" if region == "plus" else "plus"))
        log.append((t, region, to, x.copy()))
        region = to
    return log


def lienard_run(x0, slopes, breaks, t_min=0.0, dt=0.02):
    """Exact flow of the Liénard system from x0, band by band, to the first x1 = 0 (falling) after t_min.

    In each band F = c0 + k x1 is affine: the flow is exp(M t) on (x1, x2, 1), the exit time the first
    sign change of a band-edge (or x1 = 0) guard on a grid of ``dt``, refined by brentq. Returns the
    state there, the time and the time spent in the bands of each slope.
    """
    edges = [-b for b in reversed(breaks)] + list(breaks)
    m = len(breaks)
    band = int(np.searchsorted(edges, x0[0]))
    z, t_now = np.array([x0[0], x0[1], 1.0]), 0.0
    times = np.zeros(len(slopes))
    while True:
        lo = edges[band - 1] if band > 0 else -np.inf
        hi = edges[band] if band < len(edges) else np.inf
        anchor = lo if lo >= 0 else (hi if hi <= 0 else 0.0)
        k = slopes[abs(band - m)]
        c0 = lienard_F(anchor, slopes, breaks) - k * anchor
        M = np.array([[-k, 1.0, -c0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        guards = [(lambda w, lo=lo: w[0] - lo, -1)] if np.isfinite(lo) else []
        guards += [(lambda w, hi=hi: hi - w[0], +1)] if np.isfinite(hi) else []
        if band == m:  # x1 = 0 falling: the section
            guards += [(lambda w: w[0], 0)]
        E, t, w = expm(M * dt), 0.0, z
        while True:
            w1 = E @ w
            fired = [i for i, (g, _) in enumerate(guards) if g(w1) < 0 < g(w)]
            if fired:
                break
            w, t = w1, t + dt
            assert t < 100, "no exit from the band"
        roots = [brentq(lambda tt, g=guards[i][0], M=M, z=z: g(expm(M * tt) @ z), t, t + dt, xtol=1e-15) for i in fired]
        tau, hit = min(zip(roots, fired))  # the first of the guards crossed within the step
        move = guards[hit][1]
        z = expm(M * tau) @ z
        times[abs(band - m)] += tau
        t_now += tau
        if move == 0:
            z[0] = 0.0
            if t_now >= t_min:
                return z[:2], t_now, times
        else:
            z[0] = lo if move < 0 else hi
            band += move


def half_return(s, slopes, breaks):
    """The half-return map H(s) = −x2 at the first x1 = 0 (falling) from (0, s), s > 0, and the band times."""
    x, _, times = lienard_run((0.0, s), slopes, breaks)
    return -x[1], times


def symmetric_cycle(slopes, breaks, bracket):
    """The symmetric cycle through (0, s*) with H(s*) = s*: (s*, period, nontrivial multiplier).

    Period 2 Σ t_i; multiplier exp ∮ div f dt = exp(−2 Σ k_i t_i) (the field is continuous, so no saltation).
    """
    s = brentq(lambda v: half_return(v, slopes, breaks)[0] - v, *bracket, xtol=1e-14)
    _, times = half_return(s, slopes, breaks)
    return s, 2 * float(times.sum()), float(np.exp(-2 * np.dot(slopes, times)))


# ====================================================================== 1. a cycle of 28 segments
def section_index(modes: list[str]) -> list[int]:
    """Indices of the segments that start a ``plus`` half: mode plus, the previous non-sliding mode minus."""
    out = []
    for k, m in enumerate(modes):
        if m != "plus":
            continue
        j = k - 1
        while modes[j % len(modes)] == "slide":
            j -= 1
        if modes[j % len(modes)] == "minus":
            out.append(k)
    return out


@pytest.fixture(scope="module")
def relay_ref():
    """The reference cycle of the sliding relay loop: period, state at the section, segments per period."""
    A, B, C = relay_plant()
    log = relay_reference(A, B, C, RELAY_D, RELAY_X0, 200.0)
    to = [e[2] for e in log]
    sec = section_index(to)
    sec = [k for k in sec if k > 0]
    periods = np.diff([log[k][0] for k in sec])
    assert abs(periods[-1] - periods[-2]) <= 1e-10 * periods[-1]  # the reference has settled
    n_seg = sec[-1] - sec[-2]
    sliding = sum(1 for m in to[sec[-2]:sec[-1]] if m == "slide")
    return dict(period=periods[-1], state=log[sec[-1]][3], segments=n_seg, sliding=sliding)


def test_long_sliding_cycle_found_by_settling(relay_ref):
    """28 segments (14 sliding, (plus, slide) × 7 per half-period): more than the 24 events the old settling saw."""
    assert relay_ref["segments"] == 28 and relay_ref["sliding"] == 14
    assert relay_ref["period"] == pytest.approx(27.9015239448, rel=1e-9)
    system = sliding_relay()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        orbit = orbits.find_orbit(system, x0=list(RELAY_X0), mode="plus")
    assert not caught, [str(w.message) for w in caught]
    modes = [seg.mode for seg in orbit.signature]
    assert len(modes) > 24
    assert len(modes) == relay_ref["segments"] and modes.count("slide") == relay_ref["sliding"]
    assert orbit.period == pytest.approx(relay_ref["period"], rel=1e-7)
    (k,) = section_index(modes)
    scale = np.max(np.abs(orbit.states))
    assert np.max(np.abs(orbit.states[k] - relay_ref["state"])) <= 1e-7 * scale
    assert orbit.is_stable


# ====================================================================== 2. an unstable cycle around a stable focus
FOCUS_REF = symmetric_cycle(**FOCUS_BAND, bracket=(2.0, 3.0))
"""(s*, T, μ) = (2.49551055765, 6.32707887673, 3.31008453889) by half-return map."""


def test_focus_band_reference():
    s, T, mu = FOCUS_REF
    assert (s, T, mu) == pytest.approx((2.49551055765, 6.32707887673, 3.31008453889), rel=1e-9)
    h = 1e-6  # the multiplier again, as H'(s*)² by central differences
    dH = (half_return(s + h, **FOCUS_BAND)[0] - half_return(s - h, **FOCUS_BAND)[0]) / (2 * h)
    assert dH**2 == pytest.approx(mu, rel=1e-6)


def test_focus_band_from_one_start_speaks_of_that_start():
    """Inside the cycle the motion rests at the focus, outside it is unbounded: neither says no cycle exists,
    and the diverging start lets no NumPy warning (overflow) through."""
    system = focus_band()
    inside = no_cycle(system, [0.5, 0.5], "middle")
    assert inside.status == "equilibrium"
    outside = no_cycle(system, [3.0, 0.0], "right")
    assert outside.status == "unbounded"


def test_unstable_cycle_found_by_census():
    system = focus_band()
    points = [(0.5, 0.5), (-0.8, 1.0), (1.5, -1.0), (0.0, 2.0), (3.0, 0.0), (-3.5, 2.0)]
    starts = [(np.array(x), system.mode_at(x)) for x in points]
    result = run_census(system, starts)
    assert len(result.cycles) == 1
    (orbit,) = result.cycles
    s, T, mu = FOCUS_REF
    assert not orbit.is_stable
    assert orbit.period == pytest.approx(T, rel=1e-8)
    assert np.max(np.abs(orbit.multipliers)) == pytest.approx(mu, rel=1e-6)
    assert "reverse" in result.sources[0]
    assert result.attracting == ()
    assert len(result.equilibria) == 1 and result.equilibria[0].is_stable
    assert np.allclose(result.equilibria[0].state, 0.0, atol=1e-9)
    assert [o.kind for o in result.outcomes] == focus_fates(points)


def focus_fates(points, t_min: float = 60.0) -> list[str]:
    """Per start (x1, x2, ...), by the exact band-by-band flow to the first x1 = 0 after t_min: "equilibrium"
    when |x2| < 1e-3 there, "unbounded" when |x2| > 1e3 (inside the cycle the focus contracts like
    e^(−0.2 t), outside the motion grows like e^(0.2 t))."""
    out = []
    for x0 in points:
        x, _, _ = lienard_run(x0[:2], **FOCUS_BAND, t_min=t_min)
        assert abs(x[1]) < 1e-3 or abs(x[1]) > 1e3, (x0, x)
        out.append("equilibrium" if abs(x[1]) < 1e-3 else "unbounded")
    return out


# ====================================================================== 3. a saddle cycle
def test_saddle_cycle_by_signature():
    """The focus band times z' = −z: multipliers μ (outside the unit circle) and e^(−T) (inside)."""
    system = focus_band(stable_z=True)
    sig = [("middle", "up1"), ("right", "down1"), ("middle", "down0"), ("left", "up0")]
    orbit = orbits.find_orbit(system, sig, x0=[0.0, 2.5, 0.1])
    _, T, mu = FOCUS_REF
    assert orbit.period == pytest.approx(T, rel=1e-9)
    assert np.sort(np.abs(orbit.multipliers)) == pytest.approx([np.exp(-T), mu], rel=1e-7)
    assert not orbit.is_stable


def test_saddle_cycle_found_by_census():
    """No simulation settles on a saddle, forwards or backwards (z grows in reverse): the census must find it
    from the signature its transients show."""
    system = focus_band(stable_z=True)
    points = [(0.5, 0.5, 0.5), (1.5, -1.0, -0.5), (3.0, 0.0, 0.5), (-3.5, 2.0, -0.5)]
    starts = [(np.array(x), system.mode_at(x)) for x in points]
    result = run_census(system, starts)
    assert len(result.cycles) == 1
    (orbit,) = result.cycles
    _, T, mu = FOCUS_REF
    assert orbit.period == pytest.approx(T, rel=1e-8)
    mods = np.sort(np.abs(orbit.multipliers))
    assert mods == pytest.approx([np.exp(-T), mu], rel=1e-6)
    assert mods[0] < 1 < mods[1] and not orbit.is_stable
    assert [o.kind for o in result.outcomes] == focus_fates(points)


# ====================================================================== 4. bistability
NESTED_UNSTABLE = symmetric_cycle(**NESTED_BANDS, bracket=(1.5, 2.0))
"""(1.86878337648, 6.43710550904, 18.3796429939)"""
NESTED_STABLE = symmetric_cycle(**NESTED_BANDS, bracket=(6.0, 8.0))
"""(7.40822793878, 6.34012939085, 0.232764804017)"""


def nested_starts(n: int = 16) -> np.ndarray:
    """Scrambled Sobol points in [−4, 4]² (seed 14), drawn here so the reference uses the very same starts."""
    return qmc.scale(qmc.Sobol(2, scramble=True, seed=14).random(n), [-4.0, -4.0], [4.0, 4.0])


def basin_reference(points, t_min: float = 80.0) -> list[str]:
    """Per start, by the exact band-by-band flow (:func:`lienard_run`) to the first x1 = 0 after t_min:
    "equilibrium" when |x2| there is below 1e-4, "stable cycle" when it is within 1e-4 of the stable
    cycle's s* (anything else fails: the start was not decided by t_min)."""
    s_stable = NESTED_STABLE[0]
    out = []
    for x0 in points:
        x, _, _ = lienard_run(x0, **NESTED_BANDS, t_min=t_min)
        if abs(x[1]) < 1e-4:
            out.append("equilibrium")
        else:
            assert abs(abs(x[1]) - s_stable) < 1e-4, (x0, x)
            out.append("stable cycle")
    return out


@pytest.fixture(scope="module")
def nested_ref():
    points = nested_starts()
    return points, basin_reference(points)


def test_nested_bands_reference(nested_ref):
    assert NESTED_UNSTABLE == pytest.approx((1.86878337648, 6.43710550904, 18.3796429939), rel=1e-9)
    assert NESTED_STABLE == pytest.approx((7.40822793878, 6.34012939085, 0.232764804017), rel=1e-9)
    _, ref = nested_ref
    assert 0 < ref.count("equilibrium") < len(ref)  # both basins are sampled


def test_bistability_with_basin_fractions(nested_ref):
    system = nested_bands()
    points, ref = nested_ref
    result = run_census(system, [(x, system.mode_at(x)) for x in points])
    assert len(result.cycles) == 2
    stable = [i for i, o in enumerate(result.cycles) if o.is_stable]
    unstable = [i for i, o in enumerate(result.cycles) if not o.is_stable]
    assert len(stable) == 1 and len(unstable) == 1 and result.attracting == tuple(stable)
    for i, (_, T, mu) in ((stable[0], NESTED_STABLE), (unstable[0], NESTED_UNSTABLE)):
        assert result.cycles[i].period == pytest.approx(T, rel=1e-8)
        assert np.max(np.abs(result.cycles[i].multipliers)) == pytest.approx(mu, rel=1e-6)
    (eq,) = [i for i, e in enumerate(result.equilibria) if np.allclose(e.state, 0.0, atol=1e-9)]
    got = []
    for o in result.outcomes:
        if o.kind == "cycle" and o.cycle == stable[0]:
            got.append("stable cycle")
        elif o.kind == "equilibrium" and o.equilibrium == eq:
            got.append("equilibrium")
        else:
            got.append(o.kind)
    assert got == ref
    n = len(points)
    fractions = result.basin_fractions
    assert fractions[f"cycle {stable[0]}"] == pytest.approx(ref.count("stable cycle") / n, abs=1e-12)
    assert fractions[f"equilibrium {eq}"] == pytest.approx(ref.count("equilibrium") / n, abs=1e-12)
    assert fractions.get(f"cycle {unstable[0]}", 0.0) == 0.0


# ====================================================================== 5. bounded chaos
CHUA_T = 300.0


@pytest.fixture(scope="module")
def chua_ref():
    """Chua's double scroll by SciPy from CHUA_X0 over t ≤ CHUA_T: ‖x‖∞ over the whole run and over its second
    half, and the largest Lyapunov exponent by Benettin (two trajectories 1e-8 apart, renormalised every
    time unit, after a transient of 50)."""
    def pair(_t, w):
        return np.concatenate([chua_field(w[:3]), chua_field(w[3:])])

    sol = solve_ivp(lambda _t, x: chua_field(x), (0, 50), CHUA_X0, method="DOP853", rtol=1e-10, atol=1e-12)
    x, bound, late = sol.y[:, -1], float(np.max(np.abs(sol.y))), 0.0
    d0, logs = 1e-8, []
    y = x + np.array([d0, 0.0, 0.0])
    for step in range(int(CHUA_T) - 50):
        run = solve_ivp(pair, (0, 1), np.concatenate([x, y]), method="DOP853", rtol=1e-10, atol=1e-13)
        x, y = run.y[:3, -1], run.y[3:, -1]
        bound = max(bound, float(np.max(np.abs(run.y[:3]))))
        if 50 + step >= CHUA_T / 2:
            late = max(late, float(np.max(np.abs(run.y[:3]))))
        dist = np.linalg.norm(y - x)
        logs.append(np.log(dist / d0))
        y = x + (y - x) * d0 / dist
    return dict(bound=bound, late=late, lyapunov=float(np.mean(logs)))


def test_chua_reference(chua_ref):
    """Bounded (‖x‖∞ < 4, the z excursions reach about 3.6) and chaotic (λ ≈ 0.45 per time unit)."""
    assert 3.0 < chua_ref["late"] <= chua_ref["bound"] < 4.0
    assert chua_ref["lyapunov"] == pytest.approx(0.45, abs=0.05)


def test_chaos_is_not_divergence(chua_ref):
    err = no_cycle(chua(), list(CHUA_X0), "middle", t_max=CHUA_T)
    assert err.status == "aperiodic"
    text = str(err).lower()
    assert "diverg" not in text and "unbounded" not in text
    claimed = re.search(r"‖x‖∞ ≤ ([0-9.eE+-]+)", str(err))
    if claimed:  # a bound the message states must hold for the motion, not only at its events
        assert float(claimed.group(1)) >= chua_ref["late"], (str(err), chua_ref)
    lyap = err.details.get("lyapunov")
    if lyap is not None:
        lam = lyap[0] if isinstance(lyap, (tuple, list)) else lyap
        assert lam == pytest.approx(chua_ref["lyapunov"], abs=0.15)


def test_chaos_in_census():
    """One start on the attractor, forward only and without deflation (the unstable cycles embedded in the
    attractor that its transient seeds reach cost many long shootings)."""
    result = run_census(chua(), [(np.array(CHUA_X0), "middle")], t_max=100.0, reverse=False, deflation=False)
    (outcome,) = result.outcomes
    assert outcome.kind == "aperiodic"
    assert "diverg" not in outcome.message.lower() and "unbounded" not in outcome.message.lower()
    assert result.basin_fractions.get("unbounded", 0.0) == 0.0
    assert result.attracting == ()  # whatever unstable cycles the census verifies inside the attractor


# ====================================================================== 6. a centre
@pytest.mark.parametrize("amplitude", [0.5, 2.0])
def test_centre_named(amplitude):
    """x'' = −sign(x): every orbit periodic, T = 4 √(2A) from (A, 0)."""
    err = no_cycle(relay_centre(), [amplitude, 0.0], "plus")
    assert err.status == "centre"
    assert "centre" in str(err) and "continuum" in str(err)
    if "period" in err.details:
        assert err.details["period"] == pytest.approx(4 * np.sqrt(2 * amplitude), rel=1e-8)


def test_centre_in_census():
    system = relay_centre()
    starts = [(np.array([a, 0.0]), "plus") for a in (0.5, 1.0)] + [(np.array([-1.0, 0.5]), "minus")]
    result = run_census(system, starts, reverse=False)
    assert result.cycles == ()
    assert [o.kind for o in result.outcomes] == ["centre"] * 3
    text = result.summary()
    assert "centre" in text
    assert "no periodic orbit" not in text.lower(), text  # every start was periodic: none isolated, not none


# ====================================================================== 7. a census that finds nothing
def test_saturated_loop_has_no_cycle_by_circle_criterion():
    """G(s) = 1/(s + 1)²: min Re G(jω) = −1/8 (at ω² = 3) > −1/k, so the sector [0, k] is absolutely stable."""
    w = np.linspace(0, 50, 200_001)
    re_G = np.real(1 / (1j * w + 1) ** 2)
    assert re_G.min() == pytest.approx(-1 / 8, rel=1e-8)
    assert re_G.min() > -1 / SATURATED["k"]


def test_census_finding_nothing_says_what_was_searched():
    system = saturated_loop()
    box = orbits.Box([-3.0, -3.0], [3.0, 3.0], 12)
    result = run_census(system, box, t_max=200.0)
    assert result.cycles == ()
    assert len(result.outcomes) == 12
    assert all(o.kind == "equilibrium" for o in result.outcomes)
    for o in result.outcomes:  # the same starts by SciPy: all go to rest
        def rhs(_t, x):
            return [x[1], -x[0] - 2 * x[1] - np.clip(SATURATED["k"] * x[0], -SATURATED["limit"], SATURATED["limit"])]
        end = solve_ivp(rhs, (0, 60), np.asarray(o.start, dtype=float), rtol=1e-9, atol=1e-12).y[:, -1]
        assert np.linalg.norm(end) < 1e-6
    text = result.summary()
    assert "12" in text and "200" in text, text  # how many starts, the horizon
    assert re.search(r"box.*-3.*3", text, re.IGNORECASE), text  # where they were drawn
    assert re.search(r"(not|cannot|never) (exclude|rule out)|outside", text, re.IGNORECASE), text
