"""Randomised cross-validation: random stable plants of order 2–5 in feedback with a relay, a relay with
hysteresis, a dead-zone or a saturation (models/lure.py), against an independent SciPy simulation
(tests/lure_reference.py).

- Where the reference settles onto a cycle, find_orbit from the same start returns that cycle (period
  to 1e-8 relative, the state at the section to 1e-7), stable, and admissible when the orbits simulator
  runs it from its own initial state.
- Where the reference settles to an equilibrium, find_orbit reports no stable cycle.
- Along random branches every accepted point is periodic and has its signature under the reference.

Seeded; the "ci" profile runs a few dozen systems, ``--hypothesis-profile=long`` several hundred. The
tally of what happened is printed (``-s``) and written to out/reliability_<test>.json.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import lure_reference as ref
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.optimize import brentq

import orbits
from orbits.models.lure import Plant, deadzone_loop, relay_hysteresis_loop, relay_loop, saturation_loop

MODES = {"relay": ("minus", "plus"), "deadzone": ("below", "dead", "above"), "saturation": ("low", "linear", "high"),
         "hysteresis": ("minus", "plus")}
SECTION_EVENT = {"relay": "up", "deadzone": "up1", "saturation": "up1", "hysteresis": "rise"}
TALLIES: dict[str, Counter] = {}


class Case:
    """A random loop: plant, element kind and parameters, start state."""

    def __init__(self, num, den, kind: str, params: dict[str, float], x0):
        self.num, self.den, self.kind, self.params = np.asarray(num), np.asarray(den), kind, dict(params)
        self.plant = Plant.from_transfer_function(num, den)
        self.x0 = np.asarray(x0, dtype=float)

    def system(self) -> orbits.HybridSystem:
        build = {"relay": relay_loop, "hysteresis": relay_hysteresis_loop, "deadzone": deadzone_loop,
                 "saturation": saturation_loop}[self.kind]
        return build(self.plant, **self.params)

    def element(self, params: dict[str, float] | None = None) -> ref.Element:
        """The element from its definition (not from the model's modes)."""
        p = {**self.params, **(params or {})}
        if self.kind == "relay":
            return ref.Element("pwl", (0.0,), (0.0, 0.0), (-p["d"], p["d"]))
        if self.kind == "deadzone":
            dz, k = p["delta"], p["k"]
            return ref.Element("pwl", (-dz, dz), (k, 0.0, k), (k * dz, 0.0, -k * dz))
        if self.kind == "saturation":
            L, k = p["limit"], p["k"]
            return ref.Element("pwl", (-L / k, L / k), (0.0, k, 0.0), (-L, 0.0, L))
        return ref.Element("hysteresis", d=p["d"], eps=p["eps"])

    @property
    def region(self) -> int:
        return self.element().region_of(float(self.plant.C @ self.x0))

    @property
    def mode(self) -> str:
        return MODES[self.kind][self.region]

    @property
    def horizon(self) -> float:
        return min(4000.0, 400.0 / min(abs(np.roots(self.den).real)))

    def __repr__(self) -> str:
        return f"Case(num={self.num.tolist()}, den={self.den.tolist()}, kind={self.kind!r}, params={self.params}, " \
               f"x0={self.x0.tolist()})"


def ultimate_gain(num, den) -> float:
    """1/|G(jω₁₈₀)| at the ω where arg G(jω) = −180°, G = num/den (∞ if the phase never gets there): the linear
    loop with gain k is stable for k below it (Nyquist, G stable and minimum phase). The phase is summed
    over the roots, arg G(jω) = Σ arg(jω − z) − Σ arg(jω − p), so it is continuous and decreasing in ω."""
    zeros, poles = np.roots(num), np.roots(den)

    def phase(w: float) -> float:
        return float(np.sum(np.angle(1j * w - zeros)) - np.sum(np.angle(1j * w - poles)))

    if phase(1e4) > -np.pi:
        return np.inf
    w180 = brentq(lambda w: phase(w) + np.pi, 1e-9, 1e4, xtol=1e-14)
    return float(abs(np.polyval(den, 1j * w180) / np.polyval(num, 1j * w180)))


@st.composite
def cases(draw, kinds=("relay", "hysteresis", "deadzone", "saturation")) -> Case:
    n = draw(st.integers(2, 5))
    poles: list[complex] = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            sigma, omega = draw(st.floats(0.1, 2.0)), draw(st.floats(0.2, 3.0))
            poles += [complex(-sigma, omega), complex(-sigma, -omega)]
        else:
            poles.append(complex(-draw(st.floats(0.2, 3.0)), 0.0))
    den = np.real(np.poly(poles))
    kind = draw(st.sampled_from(kinds))
    # an ideal relay around a plant of relative degree one slides: the reference does not model sliding
    zero = draw(st.booleans()) and n - 1 >= (2 if kind == "relay" else 1)
    dc = draw(st.floats(0.5, 5.0))
    num = dc * den[-1] * (np.array([1.0 / draw(st.floats(0.2, 5.0)), 1.0]) if zero else np.array([1.0]))  # zero < 0
    # the gains of the dead-zone and the saturation relative to the loop's ultimate gain k_u, so that both
    # sides of it (no cycle / a cycle, or divergence) are drawn; k_u = ∞ (phase above −180°): absolute gains
    k_u = ultimate_gain(num, den)
    gain = draw(st.floats(0.3, 4.0)) * k_u if np.isfinite(k_u) else draw(st.floats(1.0, 20.0))
    params = {"relay": lambda: {"d": 1.0},
              "hysteresis": lambda: {"d": 1.0, "eps": dc * draw(st.floats(0.01, 0.3))},
              "deadzone": lambda: {"delta": draw(st.floats(0.05, 0.5)), "k": gain},
              "saturation": lambda: {"limit": 1.0, "k": gain}}[kind]()
    x0 = draw(st.lists(st.floats(-2.0, 2.0), min_size=n, max_size=n))
    case = Case(num, den, kind, params, x0)
    # a start on a switching surface has no unique solution where the fields are tangent to it (at x = 0
    # a relay around a plant of relative degree r meets y = 0 with r − 1 vanishing derivatives): the two
    # simulators may then legitimately part ways, so such starts are not drawn
    assume(np.min(np.abs(float(case.plant.C @ case.x0) - case.element().levels), initial=np.inf) > 1e-3)
    return case


def tally(test: str, outcome: str, count: int = 1) -> None:
    counter = TALLIES.setdefault(test, Counter())
    counter[outcome] += count
    out = Path("out")
    out.mkdir(exist_ok=True)
    (out / f"reliability_{test}.json").write_text(json.dumps(dict(counter), indent=1))


@pytest.fixture(scope="module", autouse=True)
def report_tallies():
    yield
    for test, counter in TALLIES.items():
        print(f"\n{test}: {sum(counter.values())} systems")
        for outcome, n in counter.most_common():
            print(f"  {n:5d}  {outcome}")


def section_states(orbit: orbits.Orbit, kind: str) -> np.ndarray:
    """The orbit's states just after each crossing of the section event."""
    N = len(orbit.signature)
    return np.array([orbit.states[(k + 1) % N] for k, seg in enumerate(orbit.signature)
                     if seg.event == SECTION_EVENT[kind] and seg.mode == MODES[kind][0]])


def simulator_admits(orbit: orbits.Orbit) -> None:
    """orbits.simulate from the orbit's own first state follows its signature and closes after one period."""
    N = len(orbit.signature)
    count = {"n": 0}

    def enough(_crossing) -> bool:
        count["n"] += 1
        return count["n"] >= N

    sim = orbits.simulate(orbit.system, orbit.states[0], orbit.signature[0].mode, 2 * orbit.period, orbit.params,
                          until=enough)
    labels = [(c.mode, c.event) for c in sim.crossings]
    assert labels == [(s.mode, s.event) for s in orbit.signature], (labels, orbit.signature)
    scale = 1 + np.max(np.abs(orbit.states))
    assert np.max(np.abs(sim.crossings[-1].state_after - orbit.states[0])) <= 1e-8 * scale
    assert sim.crossings[-1].t == pytest.approx(orbit.period, rel=1e-9)


@given(cases())
def test_find_orbit_agrees_with_an_independent_long_simulation(case: Case):
    name = "find_orbit_vs_simulation"
    P = case.plant
    settled, run = ref.settle(P.A, P.B, P.C, case.element(), case.x0, case.region, case.horizon, (0, 1))
    system = case.system()
    if settled is not None:
        try:
            orbit = orbits.find_orbit(system, x0=case.x0, mode=case.mode)
        except orbits.OrbitsError as exc:
            tally(name, f"DISAGREE: the reference settles, find_orbit says {type(exc).__name__}")
            raise AssertionError(f"{case}: reference period {settled.period}, find_orbit: {exc}") from exc
        assert orbit.period == pytest.approx(settled.period, rel=1e-8), case
        gaps = np.max(np.abs(section_states(orbit, case.kind) - settled.state), axis=1)
        assert gaps.size and gaps.min() <= 1e-7 * (1 + np.max(np.abs(settled.state))), (case, gaps)
        assert orbit.is_stable, (case, orbit.multipliers)
        simulator_admits(orbit)
        tally(name, f"cycle: same period, state and stability ({case.kind}, {settled.returns} section return(s))")
        return
    M, v = ref.field_of(P.A, P.B, P.C, case.element(), run.final_region)
    size = np.linalg.norm(run.final_state)
    resting = np.linalg.norm(M @ run.final_state + v) <= 1e-8 * (1 + size)
    # resting on an unstable equilibrium (a start within 1e-100 of it grows too slowly to leave within the
    # horizon) is not settling: a stable cycle elsewhere is then a right answer
    at_rest = resting and np.max(np.linalg.eigvals(M).real) < 0
    if resting and not at_rest:
        orbit = orbits.find_orbit(system, x0=case.x0, mode=case.mode)
        simulator_admits(orbit)
        tally(name, f"reference stays on an unstable equilibrium ({case.kind}): find_orbit's cycle is admissible")
        return
    # the last hundred of the reference's 1500 switches within a millionth of the run: Zeno (no sliding model)
    zeno = len(run.crossings) >= 1500 and run.crossings[-1].t - run.crossings[-100].t < 1e-6 * run.crossings[-1].t
    diverging = size > 1e4 * (1 + np.linalg.norm(case.x0))
    if not (at_rest or zeno or diverging):
        tally(name, f"reference undecided by its horizon ({case.kind}): skipped")
        return
    what = ("switching ever faster (Zeno)" if zeno else "rest" if at_rest else "divergence (|x| > 1e4 |x0|)")
    try:
        orbit = orbits.find_orbit(system, x0=case.x0, mode=case.mode)
    except orbits.OrbitsError as exc:
        tally(name, f"{what} ({case.kind}): find_orbit says {type(exc).__name__}")
        return
    assert not orbit.is_stable, (case, orbit.multipliers)
    simulator_admits(orbit)
    tally(name, f"{what} ({case.kind}): find_orbit returns an unstable cycle, admissible")


@given(cases(kinds=("hysteresis", "saturation")), st.sampled_from((0.7, 0.85, 1.2, 1.4)))
def test_every_point_of_a_random_branch_is_periodic_under_the_reference(case: Case, stretch: float):
    name = "continuation_points"
    P = case.plant
    settled, _ = ref.settle(P.A, P.B, P.C, case.element(), case.x0, case.region, case.horizon, (0, 1))
    if settled is None:
        tally(name, "no cycle to continue: skipped")
        return
    system = case.system()
    parameter = {"hysteresis": "eps", "deadzone": "k", "saturation": "k"}[case.kind]
    here = case.params[parameter]
    orbit = orbits.find_orbit(system, x0=case.x0, mode=case.mode)
    branch = orbits.continuation(orbit, parameter, tuple(sorted((here, here * stretch))), max_points=40,
                                 direction=1 if stretch > 1 else -1, progress=False)
    # the located end points are bifurcations (a collapse has segments of zero duration, where the
    # reference cannot follow): they are checked against the independent Nyquist value instead
    ends = [e for e in branch.events if e.kind == "collapse"]
    if case.kind == "saturation":
        # the cycle ends where the saturated segments vanish: the linear loop's stability limit k = k_u
        for e in ends:
            assert e.value == pytest.approx(ultimate_gain(case.num, case.den), rel=1e-8), (case, e)
    checked = 0
    for q in branch.points:
        if any(np.isclose(q.value, e.value, rtol=1e-12, atol=0) for e in branch.events):
            continue
        checked += 1
        o = q.orbit(system)
        modes = MODES[case.kind]
        region = modes.index(o.signature[0].mode)
        run = ref.simulate(P.A, P.B, P.C, case.element(o.params), o.states[0], region, o.period * (1 + 1e-7))
        assert len(run.crossings) == len(o.signature), (case, q.value, len(run.crossings))
        visited = [modes[c.went_to] for c in run.crossings]
        assert visited == [o.signature[(k + 1) % len(o.signature)].mode for k in range(len(o.signature))]
        scale = 1 + np.max(np.abs(o.states))
        assert np.max(np.abs(run.crossings[-1].x - o.states[0])) <= 1e-8 * scale, (case, q.value)
        assert run.crossings[-1].t == pytest.approx(o.period, rel=1e-9)
    tally(name, f"branch: every point periodic with its signature under the reference ({case.kind})")
    tally(name, "points re-checked by the reference (all branches)", checked)
    if ends and case.kind == "saturation":
        tally(name, "saturation branch ends in a collapse at the Nyquist gain k_u (to 1e-8)")
