"""Randomised cross-validation: random stable plants of order 2–5 in feedback with a relay, a relay with
hysteresis, a dead-zone or a saturation (models/lure.py), against an independent SciPy simulation
(tests/lure_reference.py).

- Where the reference settles onto a cycle, find_orbit from the same start returns that cycle (period
  to 1e-8 relative, the state at the section to 1e-7), stable, and admissible when the orbits simulator
  runs it from its own initial state.
- Where the reference settles to an equilibrium, find_orbit reports no stable cycle.
- Along random branches every accepted point is periodic and has its signature under the reference.

The census (issue 14) against the same reference, which now slides (Filippov, by the equivalent
control) and recognises a cycle by the first return of any switch, then solves for it exactly by a
chord-Newton iteration on its own return map (DOP853 runs, finite-difference Jacobian) and calls it
settled only when every multiplier of that map lies inside the unit circle:

- *Relays with sliding* (:func:`sliding_loop`): plants of relative degree one, mostly with right-half-
  plane zeros, so that cycles contain sliding segments. Where the reference settles onto a cycle,
  find_orbit from the same start returns it (the same sequence of modes, period to 1e-8, every switching
  state to 1e-7 of the cycle's size, stable, leading multiplier to 1e-3 of the reference's), and the
  census from that start and three others contains it; where the reference comes to rest, find_orbit
  returns no stable cycle. The census is then checked as below.
- *Coexisting cycles* (:func:`coexistence_loop`): saturations and dead zones around conditionally
  stable plants, where the describing function predicts two or three cycles. A census over an
  :class:`orbits.Box` of starts, and the reference from each of them.

What is checked of a census (:func:`check_census_against_reference`), each failure tallied as a
disagreement:

1. every start from which the reference settles onto a cycle has that cycle as its census outcome
   (same modes, period to 1e-8, states to 1e-7), so every cycle the reference settles onto is in
   ``census.cycles``; every start from which it comes to rest has the census outcome ``equilibrium``
   at the same point (to 1e-6 of the starts' size); one it diverges from is ``unbounded``. The
   reference gets 0.8 of the census's horizon, so that a motion it decides late is one the census has
   time to decide too; starts the reference cannot decide are skipped (tallied);
2. every census cycle, stable or unstable, is periodic under the reference (re-run from its own state
   over its switches: the same sequence, closing to 1e-7, period to 1e-8), and the reference's return
   map has the same leading multiplier (to 1e-3) and so the same stability (compared where |μ| is not
   within 1e-3 of 1);
3. the rule for stable cycles: the census may report a stable cycle that no start's reference run
   reaches (found by a transient near-recurrence or by deflation, or reached by the census from a start
   the reference leaves undecided) only if it attracts the reference: started on the cycle, displaced
   by 1e-6 of its size within a switching surface, the reference settles back onto it (recurs to 1e-7,
   and its return map has a fixed point there with every multiplier inside the unit circle; the
   displacement is small because such cycles are often the slowly attracting ones, |μ| ≈ 0.96). So no
   stable cycle is reported that the reference does not reach from some start, its own neighbourhood
   counted as one;
4. every census equilibrium is the rest point of the reference's field in its mode (to 1e-6), with
   the same stability where the census states one, and no rest point is listed twice.

Seeded; the "ci" profile runs a few dozen systems, ``--hypothesis-profile=long`` several hundred (the
census properties 6 and 3 of them in the CI profile, 200 and 50 in the long one, each with one explicit
example besides: a 12-segment sliding cycle, and a loop with two attracting cycles). The
tally of what happened is printed (``-s``) and written to out/reliability_<test>.json.
"""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import lure_reference as ref
import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.linalg import matrix_balance
from scipy.optimize import brentq

import orbits
from orbits.models.lure import Plant, deadzone_loop, relay_hysteresis_loop, relay_loop, saturation_loop

# about 70 s in the "ci" profile: the slow tier (pytest -m slow); the long profile is
# pytest -m slow tests/test_properties.py --hypothesis-profile=long -s
pytestmark = pytest.mark.slow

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
        return element_of(self.kind, {**self.params, **(params or {})})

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


def element_of(kind: str, p: dict[str, float]) -> ref.Element:
    """The reference's element from its definition (not from the model's modes)."""
    if kind == "relay":
        return ref.Element("pwl", (0.0,), (0.0, 0.0), (-p["d"], p["d"]))
    if kind == "deadzone":
        dz, k = p["delta"], p["k"]
        return ref.Element("pwl", (-dz, dz), (k, 0.0, k), (k * dz, 0.0, -k * dz))
    if kind == "saturation":
        L, k = p["limit"], p["k"]
        return ref.Element("pwl", (-L / k, L / k), (0.0, k, 0.0), (-L, 0.0, L))
    return ref.Element("hysteresis", d=p["d"], eps=p["eps"])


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
    # an ideal relay around a plant of relative degree one slides: test_relay_with_sliding_agrees_... covers it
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
        print(f"\n{test}: {counter.get('systems', sum(counter.values()))} systems")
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


# ====================================================================== census against the reference (issue 14)
# Relays with sliding and loops with coexisting cycles. See the module docstring for the rules.
# a census costs seconds (a coexistence system with 10-16 starts and their DOP853 references, 5-20 s): the CI
# profile (24 examples) runs 6 and 3 drawn systems, the long one (400) 200 and 50, each with one explicit example
SLIDING_EXAMPLES = 6 if settings.default.max_examples <= 24 else settings.default.max_examples // 2
COEXISTENCE_EXAMPLES = 3 if settings.default.max_examples <= 24 else settings.default.max_examples // 8
REGION_NAMES = {"relay": ("minus", "plus", "slide"), "saturation": MODES["saturation"],
                "deadzone": MODES["deadzone"]}


class Loop:
    """A loop for the census properties: a balanced realisation of num/den, the element, the starts."""

    def __init__(self, seed: int, family: str, num, den, kind: str, params: dict[str, float], x0=None,
                 half=None, note: str = ""):
        self.seed, self.family, self.note = seed, family, note
        self.num, self.den, self.kind, self.params = np.asarray(num, float), np.asarray(den, float), kind, dict(params)
        self.plant = balanced(Plant.from_transfer_function(self.num, self.den))
        self.x0 = None if x0 is None else np.asarray(x0, dtype=float)
        self.half = None if half is None else np.asarray(half, dtype=float)

    def system(self) -> orbits.HybridSystem:
        build = {"relay": relay_loop, "deadzone": deadzone_loop, "saturation": saturation_loop}[self.kind]
        return build(self.plant, **self.params)

    def element(self) -> ref.Element:
        return element_of(self.kind, self.params)

    @property
    def names(self) -> tuple[str, ...]:
        return REGION_NAMES[self.kind]

    def region_of(self, x) -> int:
        return self.element().region_of(float(self.plant.C @ x))

    @property
    def horizon(self) -> float:
        return min(4000.0, (400.0 if self.family == "sliding" else 100.0) / min(abs(np.roots(self.den).real)))

    def __repr__(self) -> str:
        return (f"Loop(seed={self.seed}, family={self.family!r}, num={self.num.tolist()}, den={self.den.tolist()}, "
                f"kind={self.kind!r}, params={self.params}, x0={None if self.x0 is None else self.x0.tolist()}, "
                f"half={None if self.half is None else self.half.tolist()}, note={self.note!r})")


def balanced(plant: Plant) -> Plant:
    """The plant under the diagonal similarity that balances A (scipy.linalg.matrix_balance): the same
    transfer function, states of comparable size (the companion form of a plant with poles spread over
    two decades has entries from 1 to 1e5, and its switching states are then noisy at 1e-6 in DOP853)."""
    _, (scale, _) = matrix_balance(plant.A, permute=False, separate=True)
    return Plant(plant.A * scale[None, :] / scale[:, None], plant.B / scale, plant.C * scale)


def reference_cycle_matches(orbit: orbits.Orbit, cycle: ref.Cycle, names: tuple[str, ...]) -> float | None:
    """The largest state gap (relative to the cycle's size) between ``orbit`` and the reference's
    ``cycle`` at the best rotation with the same sequence of modes, or None when the sequences differ."""
    modes = [s.mode for s in orbit.signature]
    theirs = [names[r] for r in cycle.regions]
    N = len(modes)
    if N != len(theirs):
        return None
    gaps = [float(np.max(np.abs(orbit.states[np.roll(np.arange(N), -r)] - cycle.states))) / cycle.size
            for r in range(N) if modes[r:] + modes[:r] == theirs]
    return min(gaps) if gaps else None


def same_cycle(orbit: orbits.Orbit, cycle: ref.Cycle, names: tuple[str, ...]) -> bool:
    """The census's or find_orbit's orbit is the reference's cycle: period to 1e-8, the same sequence of
    modes, every switching state to 1e-7 of the cycle's size."""
    gap = reference_cycle_matches(orbit, cycle, names)
    return gap is not None and gap <= 1e-7 and abs(orbit.period - cycle.period) <= 1e-8 * cycle.period


def spectral_radius(mu) -> float:
    return float(np.max(np.abs(mu), initial=0.0))


def reference_view(loop: Loop, orbit: orbits.Orbit) -> tuple[float, float, float | None]:
    """The orbit re-run by the reference from a switch out of a region off the surfaces: (closing gap
    relative to its size, period gap relative; both ∞ when the reference leaves the orbit's switch
    sequence), and the spectral radius of the reference's return map (None when perturbed motions
    leave the sequence: a grazing orbit)."""
    names, el, P = loop.names, loop.element(), loop.plant
    regions = [names.index(s.mode) for s in orbit.signature]
    N = len(regions)
    k = next(m for m in range(N) if el.sliding(regions[m - 1]) is None)
    label = (regions[k - 1], regions[k])
    labels = tuple((regions[(k + i) % N], regions[(k + i + 1) % N]) for i in range(N))
    t, gap, seen = ref.periodic(P.A, P.B, P.C, el, orbit.states[k], regions[k], orbit.period, N)
    if seen != labels:
        return np.inf, np.inf, None
    try:
        _, J = ref.return_map(P.A, P.B, P.C, el, orbit.states[k], label, labels, orbit.period)
    except AssertionError:
        return gap, abs(t - orbit.period) / orbit.period, None
    return gap, abs(t - orbit.period) / orbit.period, spectral_radius(np.linalg.eigvals(J))


def check_census_against_reference(loop: Loop, census: orbits.Census, starts: list[np.ndarray], name: str) -> Counter:
    """The census properties (module docstring) for ``census`` run from ``starts``; a Counter of what was seen.
    A failing property is tallied as DISAGREE and raised."""
    seen: Counter = Counter()
    P, el, names = loop.plant, loop.element(), loop.names
    scale = float(np.max(np.abs(np.vstack(starts))))

    def disagree(what: str, detail) -> None:
        tally(name, f"DISAGREE: {what}")
        raise AssertionError(f"{loop}: {what}: {detail}")

    reached: set[int] = set()
    for x0, outcome in zip(starts, census.outcomes):
        cycle, run = ref.recur(P.A, P.B, P.C, el, x0, loop.region_of(x0), 0.8 * census.searched["t_max"])
        if cycle is not None:
            if outcome.kind != "cycle" or not same_cycle(census.cycles[outcome.cycle], cycle, names):
                disagree("a start the reference settles onto a cycle from has another census outcome",
                         (x0.tolist(), cycle.period, outcome.label, outcome.message))
            reached.add(outcome.cycle)
            seen["starts: cycle, same under both"] += 1
            continue
        x_rest = ref.at_rest(P.A, P.B, P.C, el, run, max(scale, float(np.max(np.abs(run.final_state)))))
        if x_rest is not None:
            e = census.equilibria[outcome.equilibrium] if outcome.kind == "equilibrium" else None
            if e is None or np.max(np.abs(e.state - x_rest)) > 1e-6 * max(scale, float(np.max(np.abs(x_rest)))):
                disagree("a start the reference comes to rest from has another census outcome",
                         (x0.tolist(), x_rest.tolist(), outcome.label, outcome.message))
            seen["starts: rest, same under both"] += 1
            continue
        if np.max(np.abs(run.final_state)) >= 1e6 * scale:
            if outcome.kind != "unbounded":
                disagree("a start the reference diverges from has another census outcome", (x0.tolist(), outcome.label))
            seen["starts: unbounded under both"] += 1
            continue
        seen[f"starts: reference undecided by 0.8 t_max (skipped; census outcome {outcome.kind})"] += 1
    # every census cycle is a cycle of the reference with the same stability; a stable one that no start's
    # reference run reaches must attract the reference from its own neighbourhood
    for i, orbit in enumerate(census.cycles):
        gap, dt, rho = reference_view(loop, orbit)
        if not (gap <= 1e-7 and dt <= 1e-8):
            disagree("a census cycle is not periodic under the reference", (i, orbit.period, gap, dt))
        if rho is None:
            seen["census cycles: periodic under the reference, grazing (its return map not differentiable)"] += 1
            continue
        rho_census = spectral_radius(orbit.multipliers)
        if abs(rho - 1) > 1e-3 and (rho < 1) != orbit.is_stable:
            disagree("a census cycle's stability differs from the reference's return map",
                     (i, orbit.period, rho, rho_census))
        if abs(rho - rho_census) > 1e-3 * max(1.0, rho):
            disagree("a census cycle's leading multiplier differs from the reference's", (i, rho, rho_census))
        seen[f"census cycles: {'stable' if orbit.is_stable else 'unstable'}, periodic with that stability under the "
             "reference"] += 1
        if orbit.is_stable and i not in reached:
            regions = [names.index(s.mode) for s in orbit.signature]
            k = next(m for m in range(len(regions)) if el.sliding(regions[m - 1]) is None)
            nudge = ref.surface_basis(P.C) @ np.full(P.A.shape[0] - 1, 1e-6 * float(np.max(np.abs(orbit.states))))
            cycle, _ = ref.recur(P.A, P.B, P.C, el, orbit.states[k] + nudge, regions[k], census.searched["t_max"])
            if cycle is None or not same_cycle(orbit, cycle, names):
                disagree("a stable census cycle that no start reaches does not attract the reference", (i, orbit.period))
            seen["census cycles: stable, reached by no start, attracting the reference from its own neighbourhood"] += 1
    # equilibria: each is a rest point of the reference's field in its mode, with the same stability, once
    for j, e in enumerate(census.equilibria):
        x_eq, stable = ref.equilibrium_of(P.A, P.B, P.C, el, names.index(e.mode))
        size = max(scale, float(np.max(np.abs(e.state))))
        if x_eq is None or np.max(np.abs(e.state - x_eq)) > 1e-6 * size:
            disagree("a census equilibrium is not a rest point of the reference", (j, e.state.tolist(), e.mode))
        if e.is_stable is not None and e.is_stable != stable:
            disagree("a census equilibrium's stability differs from the reference's", (j, e.is_stable, stable))
        others = [f.state for f in census.equilibria[:j] if np.max(np.abs(f.state - x_eq)) <= 1e-6 * size]
        if others:
            disagree("the census lists one rest point twice", (j, e.state.tolist(), others[0].tolist()))
        seen["census equilibria: rest points of the reference with its stability"] += 1
    return seen


# ---------------------------------------------------------------------- 1. relays with sliding
def sliding_loop(seed: int) -> Loop:
    """A relay around a random stable plant of relative degree one (C B > 0): the relay's jump slides.

    A quarter of the draws follow the recipe of issue 14's 28-segment cycle, (s² − 2ζ_z ω_z s + ω_z²) /
    ((s + a)(s² + 2ζ ω s + ω²)) with a slow right-half-plane zero pair (ω_z 0.1–1) and a fast, lightly
    damped pole pair (ω 3–12, ζ 0.01–0.1): the motion leaves and re-enters the sliding mode several
    times per half-period (cycles of 6–16 segments). The others: order 3–5 (2 in a tenth of them), poles
    as for the other properties, n − 1 zeros with a right-half-plane pair in 75 % (the sliding motion
    spirals out and leaves: cycles with sliding segments), one right-half-plane real zero in 12.5 %
    (G(0) < 0: attracting equilibria off the surface), all in the left half plane in 12.5 % (sliding
    into the origin)."""
    rng = np.random.default_rng(seed)
    if rng.random() < 0.25:
        w, zeta, wz, zz, a = (rng.uniform(3.0, 12.0), rng.uniform(0.01, 0.1), rng.uniform(0.1, 1.0),
                              rng.uniform(0.05, 0.6), rng.uniform(0.1, 1.0))
        poles = [complex(-a, 0.0), complex(-zeta * w, w * np.sqrt(1 - zeta**2)), complex(-zeta * w, -w * np.sqrt(1 - zeta**2))]
        zeros = [complex(zz * wz, wz * np.sqrt(1 - zz**2)), complex(zz * wz, -wz * np.sqrt(1 - zz**2))]
        zclass = "rhp pair, resonant (issue 14's recipe)"
    else:
        n = 2 if rng.random() < 0.1 else int(rng.integers(3, 6))
        poles = []
        while len(poles) < n:
            if n - len(poles) >= 2 and rng.random() < 0.5:
                sigma, omega = rng.uniform(0.1, 2.0), rng.uniform(0.2, 3.0)
                poles += [complex(-sigma, omega), complex(-sigma, -omega)]
            else:
                poles.append(complex(-rng.uniform(0.2, 3.0), 0.0))
        m, u = n - 1, rng.random()
        zclass = "rhp pair" if (u < 0.75 and m >= 2) else ("rhp real" if u < 0.875 else "minimum phase")
        zeros = []
        if zclass == "rhp pair":
            omega = rng.uniform(0.1, 3.0)
            sigma = omega * rng.uniform(0.05, 0.6)
            zeros += [complex(sigma, omega), complex(sigma, -omega)]
        elif zclass == "rhp real":
            zeros.append(complex(rng.uniform(0.2, 3.0), 0.0))
        while len(zeros) < m:
            if m - len(zeros) >= 2 and rng.random() < 0.5:
                sigma, omega = rng.uniform(0.05, 1.5), rng.uniform(0.2, 3.0)
                zeros += [complex(-sigma, omega), complex(-sigma, -omega)]
            else:
                zeros.append(complex(-rng.uniform(0.2, 3.0), 0.0))
    num = rng.uniform(0.5, 3.0) * np.real(np.poly(zeros))
    den = np.real(np.poly(poles))
    loop = Loop(seed, "sliding", num, den, "relay", {"d": 1.0}, note=zclass)
    while True:  # a start off the surface (there the two simulators may part ways, see cases())
        x0 = rng.uniform(-2.0, 2.0, len(poles))
        if abs(float(loop.plant.C @ x0)) > 1e-3:
            loop.x0 = x0
            return loop


@settings(max_examples=SLIDING_EXAMPLES)
@given(st.integers(0, 2**32 - 1).map(sliding_loop))
@example(sliding_loop(11))  # a cycle of 12 segments, 6 of them sliding
def test_relay_with_sliding_agrees_with_the_reference(loop: Loop):
    name = "census_sliding_relay"
    tally(name, "systems")
    P, el = loop.plant, loop.element()
    system = loop.system()
    mode = loop.names[loop.region_of(loop.x0)]
    cycle, run = ref.recur(P.A, P.B, P.C, el, loop.x0, loop.region_of(loop.x0), loop.horizon)
    others = orbits.Box([-2.0] * P.n, [2.0] * P.n, 3, seed=loop.seed % 1000).points()
    starts = [loop.x0] + [x for x in others if abs(float(P.C @ x)) > 1e-3]
    census = orbits.census(system, [(x, system.mode_at(x)) for x in starts], t_max=loop.horizon / 0.8)
    if cycle is not None:
        try:
            orbit = orbits.find_orbit(system, x0=loop.x0, mode=mode)
        except orbits.OrbitsError as exc:
            tally(name, f"DISAGREE: the reference settles, find_orbit says {type(exc).__name__}")
            raise AssertionError(f"{loop}: reference period {cycle.period}, find_orbit: {exc}") from exc
        if not same_cycle(orbit, cycle, loop.names) or not orbit.is_stable:
            tally(name, "DISAGREE: find_orbit's cycle differs from the reference's")
            raise AssertionError((loop, orbit.period, cycle.period, reference_cycle_matches(orbit, cycle, loop.names),
                                  orbit.multipliers))
        rho = spectral_radius(cycle.multipliers)
        assert abs(spectral_radius(orbit.multipliers) - rho) <= 1e-3 * max(1.0, rho), (loop, orbit.multipliers, rho)
        simulator_admits(orbit)
        if not any(same_cycle(c, cycle, loop.names) for c in census.cycles):
            tally(name, "DISAGREE: the census misses the reference's cycle")
            raise AssertionError((loop, cycle.period, [c.period for c in census.cycles]))
        slides = sum(loop.names[r] == "slide" for r in cycle.regions)
        tally(name, f"cycle {'with' if slides else 'without'} sliding ({loop.note}): find_orbit and census agree "
              "with the reference (period, states, stability)")
        tally(name, "sliding segments in the reference's cycles (all systems)", slides)
        if len(cycle.regions) > 8:
            tally(name, "cycles of more than 8 segments")
    else:
        x_rest = ref.at_rest(P.A, P.B, P.C, el, run, max(1.0, float(np.max(np.abs(run.final_state)))))
        if x_rest is None:
            tally(name, f"reference undecided by its horizon ({loop.note}): find_orbit skipped")
        else:
            try:
                orbit = orbits.find_orbit(system, x0=loop.x0, mode=mode)
            except orbits.OrbitsError:
                orbit = None
            if orbit is not None and orbit.is_stable:
                tally(name, "DISAGREE: the reference comes to rest, find_orbit returns a stable cycle")
                raise AssertionError((loop, x_rest, orbit.period))
            where = "sliding" if el.sliding(run.final_region) is not None else "off the surface"
            tally(name, f"rest ({where}, {loop.note}): find_orbit returns no stable cycle")
    seen = check_census_against_reference(loop, census, starts, name)
    for what, count in seen.items():
        tally(name, what, count)
    tally(name, "census cycles (all systems)", len(census.cycles))
    if len(census.cycles) > 1:
        tally(name, "systems with more than one census cycle")


# ---------------------------------------------------------------------- 2. coexisting cycles
def negative_axis_crossings(num, den) -> list[tuple[float, float]]:
    """(ω, k) where G(jω) = −1/k is real and negative, k > 0, for ω in 1e-3 … 1e4 (grid and brentq)."""
    def G(w):
        return np.polyval(num, 1j * w) / np.polyval(den, 1j * w)

    w = np.logspace(-3, 4, 20000)
    im = G(w).imag
    out = []
    for i in np.flatnonzero(np.sign(im[:-1]) != np.sign(im[1:])):
        v = brentq(lambda s: G(s).imag, w[i], w[i + 1], xtol=1e-14)
        if G(v).real < 0:
            out.append((float(v), float(-1 / G(v).real)))
    return out


def describing_function(kind: str, a: float, k: float, level: float) -> float:
    """N(a) of the saturation clip(k y, ±level) or the dead zone of width ±level and slope k."""
    L = level if kind == "saturation" else k * level
    sat = k if a <= L / k else 2 * k / np.pi * (np.arcsin(L / (k * a)) + L / (k * a) * np.sqrt(1 - (L / (k * a)) ** 2))
    return sat if kind == "saturation" else k - sat


def coexistence_loop(seed: int) -> Loop:
    """A saturation or dead zone around a conditionally stable plant, where the describing function
    predicts two or three cycles.

    G(s) = K (s + z)(s + z') / ((s + a1)(s + a2)(s + a3)(s + p)(s + p')) with slow poles a_i ≈ a, a double
    zero z ≈ (7–10) a and fast poles p ≈ (5–7) z: its Nyquist plot crosses the negative real axis three
    times, at −1/g1, −1/g2, −1/g3 (g1 < g2 < g3, K scaled so that g1 = 1), and the linear loop of gain g
    is stable for g < g1 and g2 < g < g3 only. With the saturation's slope k in (g2, g3) the origin is
    stable and the describing function predicts an unstable cycle (N = g2) inside a stable one (N = g1);
    with k > g3 a stable small cycle (N = g3) too, so two attracting cycles; the dead zone with k in
    (g2, g3) predicts an unstable cycle (N = g1) inside a stable one (N = g2). The starts fill a box
    1.5 times the predicted cycles' state amplitudes."""
    rng = np.random.default_rng(seed)
    while True:
        a = rng.uniform(0.5, 2.0)
        z = a * rng.uniform(7.0, 10.0)
        p = z * rng.uniform(5.0, 7.0)
        num = np.poly([-z, -z * rng.uniform(0.9, 1.1)])
        den = np.polymul(np.poly([-a * rng.uniform(0.8, 1.25) for _ in range(3)]), np.poly([-p, -p * rng.uniform(0.8, 1.25)]))
        crossings = sorted(negative_axis_crossings(num, den), key=lambda c: c[1])
        if len(crossings) == 3:
            break
    g1 = crossings[0][1]
    num = num * g1
    crossings = [(w, g / g1) for w, g in crossings]
    g = [c[1] for c in crossings]
    kind, above = [("saturation", False), ("saturation", True), ("deadzone", False)][int(rng.integers(0, 3))]
    k = float(g[2] * rng.uniform(1.1, 2.0) if above else np.exp(rng.uniform(np.log(g[1]), np.log(g[2]))))
    plant = balanced(Plant.from_transfer_function(num, den))
    # the predicted cycles' state amplitudes with the element's level (limit or half-width) 1; every state
    # scales with the level, which is then chosen so that the largest amplitude is 1 (DOP853's atol is absolute)
    width = 1.0 if kind == "saturation" else float(rng.uniform(0.1, 1.0))
    amplitudes = []
    for w, gi in crossings:
        if gi >= k:
            continue
        lo = (width / k if kind == "saturation" else width) * (1 + 1e-12)
        a_i = brentq(lambda amp, gi=gi: describing_function(kind, amp, k, width) - gi, lo, 1e8)
        amplitudes.append(np.abs(np.linalg.solve(1j * w * np.eye(plant.n) - plant.A, plant.B)) * gi * a_i)
    amplitude = np.max(amplitudes, axis=0)
    level = width / float(np.max(amplitude))
    params = {"limit": level, "k": k} if kind == "saturation" else {"delta": level, "k": k}
    return Loop(seed, "coexistence", num, den, kind, params, half=1.5 * amplitude * level / width,
                note=f"{kind}, k {'> g3' if above else 'in (g2, g3)'}")


@settings(max_examples=COEXISTENCE_EXAMPLES)
@given(st.integers(0, 2**32 - 1).map(coexistence_loop))
@example(coexistence_loop(2))  # two attracting cycles, both reached from the starts, and an unstable one between
def test_census_of_coexisting_cycles_agrees_with_the_reference(loop: Loop):
    name = "census_coexistence"
    tally(name, "systems")
    system = loop.system()
    box = orbits.Box(-loop.half, loop.half, 10 if settings.default.max_examples <= 24 else 16, seed=loop.seed % 1000)
    starts = list(box.points())
    census = orbits.census(system, box, t_max=loop.horizon / 0.8)
    seen = check_census_against_reference(loop, census, starts, name)
    for what, count in seen.items():
        tally(name, what, count)
    stable = len(census.attracting)
    tally(name, f"systems ({loop.note}): {len(census.cycles)} census cycle(s), {stable} attracting")
    if len(census.cycles) > 1:
        tally(name, "systems with coexisting cycles (two or more)")
    reached = {o.cycle for o in census.outcomes if o.kind == "cycle"}
    if len(reached) > 1:
        tally(name, "systems where the starts reach two attracting cycles (bistable, seen by both)")
