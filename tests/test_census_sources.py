"""The census sources that no other test covers, each against an independent reference written here.

- *deflation* (:mod:`orbits.deflation`, ``census(..., deflation=True)``), on the saturation loop around the
  conditionally stable plant G(s) = (s+1)²/((s+0.1)³(s+5)²), k = 40, L = 1: a stable cycle (period 26.768) and
  an unstable one (4.329), both high → linear → low → linear. From the stable cycle's states scaled by 0.2
  and durations by √0.2, plain Newton fails, while Newton with the stable cycle deflated converges to the
  unstable cycle. The references: SciPy (DOP853) integrations of the loop's field ẋ = A x − B sat(k C x),
  over one period (the cycle closes, with its switching sequence and times) and as the half-return map H
  from y = L/k rising to y = −L/k falling (by the loop's odd symmetry a symmetric cycle is a fixed point of
  x ↦ −H(x)), whose fixed point gives the period.
- *fold* (``census(..., folds=(name, bounds))``), on a five-band piecewise-linear Liénard system
  x1' = x2 − F(x1), x2' = −x1, F odd with slopes −0.5 (|x1| < 1), 1 (1 < |x1| < 1.7) and ``outer`` beyond:
  at outer = −0.2 an attracting cycle and a repelling one cross the same four lines (one signature of
  eight segments) and merge in a fold of cycles at outer = −0.28551. The reference: the exact half-return
  map from x1 = −1 (rising) to x1 = +1 (falling), band by band with expm and brentq; its fixed points
  give the cycles (period, multiplier exp ∮ −F'(x1) dt), and the fold is where the dip of H(y) − y between
  them reaches zero.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from scipy.linalg import expm
from scipy.optimize import brentq, fsolve, minimize_scalar

import orbits
from orbits.deflation import deflated_newton, rotations
from orbits.models.lure import Plant, describing_function_seeds, saturation_loop

NEWTON = orbits.Shooting(method="newton")

# ====================================================================== 1. deflation: the saturation loop
LIMIT, K = 1.0, 40.0
NUM = np.polymul([1.0, 1.0], [1.0, 1.0])
DEN = np.polymul(np.polymul(np.polymul([1.0, 0.1], [1.0, 0.1]), [1.0, 0.1]), np.polymul([1.0, 5.0], [1.0, 5.0]))
EDGE = LIMIT / K
"""y = ±EDGE: where the saturation starts (k y = ±L)."""
SCALE = 0.2
"""The guess: the stable cycle's states times SCALE, its durations times √SCALE."""
SIGNATURE_MODES = ["high", "linear", "low", "linear"]


class SaturationReference:
    """The loop ẋ = A x − B clip(k C x, −L, L) in SciPy: one-period runs and the half-return map."""

    def __init__(self, plant: Plant):
        self.A, self.B, self.C = plant.A, plant.B, plant.C
        c = self.C / (self.C @ self.C)
        self.xp = EDGE * c  # a point of the section y = EDGE, and an orthonormal basis of its tangent space
        self.N = sla.null_space(self.C.reshape(1, -1))

    def field(self, _t, x):
        return self.A @ x - self.B * np.clip(K * (self.C @ x), -LIMIT, LIMIT)

    def run(self, x0: np.ndarray, T: float) -> tuple[np.ndarray, list[tuple[float, str]]]:
        """The state at T from x0 and the crossings of y = ±EDGE on the way: (t, "up"/"down" + level sign)."""
        def hi(_t, x):
            return self.C @ x - EDGE

        def lo(_t, x):
            return self.C @ x + EDGE

        r = solve_ivp(self.field, (0.0, T), x0, method="DOP853", rtol=1e-12, atol=1e-14, events=[hi, lo],
                      dense_output=True)
        assert r.status == 0, r.message
        crossings = []
        for name, times in zip(("+", "-"), r.t_events):
            for t in times:
                if 1e-9 < t < T - 1e-9:  # the start and end lie on y = EDGE
                    slope = self.C @ self.field(t, r.sol(t))
                    crossings.append((float(t), ("up" if slope > 0 else "down") + name))
        return r.y[:, -1], sorted(crossings)

    def half(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        """From x on y = EDGE (rising) to the next fall through y = −EDGE: (minus that state, time)."""
        def down(_t, x):
            return self.C @ x + EDGE

        down.terminal, down.direction = True, -1
        r = solve_ivp(self.field, (0.0, 1e3), x, method="DOP853", rtol=1e-12, atol=1e-14, events=down)
        return -r.y_events[0][0], float(r.t_events[0][0])

    def on_section(self, z: np.ndarray) -> np.ndarray:
        """The half-return map in coordinates z of the section (x = xp + N z)."""
        return self.N.T @ (self.half(self.xp + self.N @ z)[0] - self.xp)

    def fixed_point(self, x_guess: np.ndarray) -> tuple[np.ndarray, float, float]:
        """The symmetric cycle through y = EDGE near x_guess: (its state there, its period 2 × half time, its
        largest multiplier modulus |ν|², ν the leading eigenvalue of the half map's Jacobian by central
        differences: the return map is the half map applied twice)."""
        z0 = self.N.T @ (x_guess - self.xp)
        z, _, ier, msg = fsolve(lambda z: self.on_section(z) - z, z0, xtol=1e-11, full_output=True)
        assert ier == 1, msg
        x = self.xp + self.N @ z
        h = 1e-6 * max(1.0, float(np.max(np.abs(z))))
        J = np.column_stack([(self.on_section(z + h * e) - self.on_section(z - h * e)) / (2 * h) for e in np.eye(z.size)])
        return x, 2 * self.half(x)[1], float(np.max(np.abs(np.linalg.eigvals(J)))) ** 2


CROSSING = {("high", "linear"): "down+", ("linear", "low"): "down-", ("low", "linear"): "up-",
            ("linear", "high"): "up+"}
"""The crossing of y = ±EDGE that takes the loop from one mode to the next."""


def closes(ref: SaturationReference, modes: list[str], states: np.ndarray, durations: np.ndarray) -> None:
    """The SciPy run from states[0] over one period returns to it (1e-7, relative to the orbit's size) and
    switches from mode to mode as ``modes`` (the signature, in the orbit's rotation) says, at the times the
    durations say (the last switch is the end of the period)."""
    assert sorted(zip(modes, modes[1:] + modes[:1])) == sorted(CROSSING)  # high → linear → low → linear, rotated
    x0, T = states[0], float(np.sum(durations))
    end, crossings = ref.run(x0, T)
    size = float(np.max(np.abs(states)))
    assert np.max(np.abs(end - x0)) <= 1e-7 * size, (end, x0)
    assert [c[1] for c in crossings] == [CROSSING[m] for m in zip(modes[:-1], modes[1:])]
    assert [c[0] for c in crossings] == pytest.approx(np.cumsum(durations)[:-1], abs=1e-8)


def modes_of(signature) -> list[str]:
    return [s.mode for s in signature]


@pytest.fixture(scope="module")
def sat():
    """The loop, its parameters, its reference and its stable cycle (Newton from the describing-function seed
    of the slow crossover, checked against the reference here, so that deflating it deflates the true root)."""
    plant = Plant.from_transfer_function(NUM, DEN)
    system = saturation_loop(plant, limit=LIMIT, k=K)
    p = system.param_values(None)
    seed = max(describing_function_seeds(system), key=lambda g: float(np.sum(g.durations)))
    stable = orbits.find_orbit(system, seed.signature, states=seed.states, durations=seed.durations, solver=NEWTON)
    assert [s.mode for s in stable.signature] == SIGNATURE_MODES
    ref = SaturationReference(plant)
    closes(ref, modes_of(stable.signature), stable.states, stable.durations)
    x, T, mu = ref.fixed_point(stable.states[0] * (1 + 1e-3))
    assert T == pytest.approx(stable.period, rel=1e-8)
    assert T == pytest.approx(26.768, abs=1e-3)
    assert x == pytest.approx(stable.states[0], abs=1e-8 * max(1.0, float(np.max(np.abs(x)))))
    assert mu < 1 and stable.is_stable
    problem = orbits.shooting_problem(system, stable.signature)
    z0 = problem.pack(SCALE * stable.states, np.sqrt(SCALE) * stable.durations, p)
    return dict(system=system, p=p, stable=stable, ref=ref, problem=problem, z0=z0,
                known=rotations(problem, stable.states, stable.durations, p))


@pytest.fixture(scope="module")
def unstable(sat):
    """deflated_newton from the scaled guess with the stable cycle deflated, and the reference cycle near it."""
    problem = sat["problem"]
    result = deflated_newton(problem, sat["z0"], sat["p"], sat["known"])
    assert result.converged, result
    states, durations = problem.unpack(result.z)
    x, T, mu = sat["ref"].fixed_point(states[0] * (1 + 1e-3))
    return dict(result=result, states=states, durations=durations, x=x, period=T, multiplier=mu)


def test_plain_newton_fails_from_the_scaled_guess(sat):
    plain = sat["problem"].newton(sat["z0"], sat["p"])
    assert not plain.converged and plain.residual > 1e-3
    assert len(sat["known"]) == 1  # high, linear, low, linear: no rotation maps the signature onto itself


def test_deflated_newton_converges_to_the_unstable_cycle(sat, unstable):
    states, durations = unstable["states"], unstable["durations"]
    assert unstable["result"].residual <= 1e-12
    assert np.all(durations > 0)
    closes(sat["ref"], modes_of(sat["stable"].signature), states, durations)  # an orbit of the loop (SciPy run)
    T = float(np.sum(durations))
    assert T == pytest.approx(unstable["period"], rel=1e-8)  # the half-return map's fixed point
    assert T == pytest.approx(4.329, abs=1e-3)
    assert states[0] == pytest.approx(unstable["x"], abs=1e-8 * max(1.0, float(np.max(np.abs(states)))))
    assert abs(T - sat["stable"].period) > 20  # not the deflated cycle
    assert unstable["multiplier"] > 1  # unstable, by the reference's half map


def test_deflation_keeps_the_known_root_out(sat, unstable):
    problem, p, known = sat["problem"], sat["p"], sat["known"]
    stable_z = known[0]
    # from next to the known root (1e-6 relative: Newton alone converges from there) deflation pushes away
    near = stable_z * (1 + 1e-6)
    assert problem.newton(near, p).converged
    result = deflated_newton(problem, near, p, known)
    assert not (result.converged and np.max(np.abs(result.z - stable_z)) <= 1e-6 * np.max(np.abs(stable_z)))
    # with both cycles deflated the scaled guess reaches neither of them
    both = known + rotations(problem, unstable["states"], unstable["durations"], p)
    result = deflated_newton(problem, sat["z0"], p, both)
    for z in both:
        assert not (result.converged and np.max(np.abs(result.z - z)) <= 1e-6 * np.max(np.abs(z)))


def test_deflated_newton_started_on_the_known_root_does_not_return_it(sat):
    problem, p, known = sat["problem"], sat["p"], sat["known"]
    result = deflated_newton(problem, known[0], p, known)
    assert not (result.converged and np.max(np.abs(result.z - known[0])) <= 1e-6 * np.max(np.abs(known[0])))


def test_census_adds_deflation_only_for_new_orbits(sat, unstable):
    system, stable = sat["system"], sat["stable"]
    starts = [(stable.states[0], stable.signature[0].mode)]  # on the stable cycle: forward finds it
    guess = orbits.Guess(stable.signature, SCALE * stable.states, np.sqrt(SCALE) * stable.durations)
    kw = dict(seeds=[guess], reverse=False, workers=1, progress=False)

    without = orbits.census(system, starts, deflation=False, **kw)
    assert len(without.cycles) == 1  # the seed alone fails (plain Newton), so only the stable cycle
    assert without.cycles[0].period == pytest.approx(stable.period, rel=1e-9)
    assert "deflation" not in without.sources[0] and "forward" in without.sources[0]
    assert without.searched["deflated"] == 0

    found = orbits.census(system, starts, deflation=True, **kw)
    assert found.searched["deflated"] == 1  # one signature
    assert len(found.cycles) == 2, found.summary()
    (old,) = [i for i, c in enumerate(found.cycles) if c.is_stable]
    (new,) = [i for i, c in enumerate(found.cycles) if not c.is_stable]
    assert found.sources[old] == without.sources[0]  # the known cycle is not credited to deflation
    assert found.sources[new] == ("deflation",)
    cycle = found.cycles[new]
    assert cycle.period == pytest.approx(unstable["period"], rel=1e-8)
    assert np.max(np.abs(cycle.multipliers)) == pytest.approx(unstable["multiplier"], rel=1e-4)
    closes(sat["ref"], modes_of(cycle.signature), cycle.states, cycle.durations)

    # when every cycle of the signature is already known (both describing-function seeds solve), deflation
    # runs on the signature but credits nothing
    seeded = orbits.census(system, starts, seeds=describing_function_seeds(system), reverse=False, deflation=True,
                           workers=1, progress=False)
    assert seeded.searched["deflated"] == 1
    assert len(seeded.cycles) == 2
    assert sorted(c.period for c in seeded.cycles) == pytest.approx(sorted([unstable["period"], stable.period]),
                                                                    rel=1e-8)
    assert all("deflation" not in src and "seed" in src for src in seeded.sources)


# ====================================================================== 2. folds: a five-band Liénard system
INNER, MIDDLE, BREAK = -0.5, 1.0, 1.7
"""F' = INNER on |x1| < 1 (an unstable focus at the origin), MIDDLE on 1 < |x1| < BREAK, ``outer`` beyond."""
OUTER = -0.2
"""The census's value of ``outer``: a stable and an unstable cycle, both crossing x1 = ±1 and ±BREAK."""
EDGES = (-BREAK, -1.0, 1.0, BREAK)
BANDS = ("outer_left", "left", "middle", "right", "outer_right")


def band_F(band: int, outer: float) -> tuple[float, float]:
    """(slope k, offset f0) with F(x1) = f0 + k x1 in band ``band`` (0 … 4, from the left); F odd and continuous."""
    Fb = INNER + MIDDLE * (BREAK - 1.0)  # F(BREAK)
    return [(outer, -Fb + outer * BREAK), (MIDDLE, -INNER + MIDDLE), (INNER, 0.0), (MIDDLE, INNER - MIDDLE),
            (outer, Fb - outer * BREAK)][band]


def fold_system(outer: float = OUTER) -> orbits.HybridSystem:
    """x1' = x2 − F(x1), x2' = −x1 with the parameter ``outer``; one mode per band, events up{j} / down{j}."""
    s = orbits.HybridSystem(("x1", "x2"), {"outer": outer}, name="fold_lienard")
    x1, x2 = s.states
    a = s.params.outer
    F = [-(INNER + MIDDLE * (BREAK - 1.0)) + a * (x1 + BREAK), -INNER + MIDDLE * (x1 + 1.0), INNER * x1,
         INNER + MIDDLE * (x1 - 1.0), INNER + MIDDLE * (BREAK - 1.0) + a * (x1 - BREAK)]
    for i, mode in enumerate(BANDS):
        region = ([x1 - EDGES[i - 1]] if i > 0 else []) + ([EDGES[i] - x1] if i < 4 else [])
        s.add_mode(mode, [x2 - F[i], -x1], region=region)
    for j, edge in enumerate(EDGES):
        s.add_event(f"up{j}", x1 - edge, +1)
        s.add_event(f"down{j}", x1 - edge, -1)
        s.add_transition(BANDS[j], f"up{j}", BANDS[j + 1])
        s.add_transition(BANDS[j + 1], f"down{j}", BANDS[j])
    return s


def half_return(y: float, outer: float, dt: float = 0.05) -> tuple[float, float, float, list[int]]:
    """From (−1, y) entering the middle band (x1 rising) to the first x1 = +1 falling: H(y) = −x2 there (by
    the odd symmetry the orbit continues as from (−1, H(y))), the time, ∫ −F'(x1) dt and the bands visited.

    In each band the flow of (x1, x2, 1) is expm(M t), M = [[−k, 1, −f0], [−1, 0, 0], 0]; the exit is the first
    sign change of the distance to the band's edges on a grid of dt, refined by brentq.
    """
    z, band, T, div, visited = np.array([-1.0, y, 1.0]), 2, 0.0, 0.0, [2]
    while True:
        k, f0 = band_F(band, outer)
        M = np.array([[-k, 1.0, -f0], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
        lo = EDGES[band - 1] if band > 0 else -np.inf
        hi = EDGES[band] if band < 4 else np.inf

        def inside(w, lo=lo, hi=hi):
            return min(w[0] - lo, hi - w[0])

        E, t, w = expm(M * dt), 0.0, z
        while inside(E @ w) >= 0:
            w, t = E @ w, t + dt
            assert t < 50, "no exit from the band"
        tau = brentq(lambda s, M=M, z=z, inside=inside: inside(expm(M * s) @ z), t, t + dt, xtol=1e-15, rtol=1e-15)
        z = expm(M * tau) @ z
        T, div = T + tau, div - k * tau
        up = abs(z[0] - hi) < abs(z[0] - lo)
        z[0] = hi if up else lo
        if band == 3 and not up:
            return -float(z[1]), T, div, visited
        band += 1 if up else -1
        visited.append(band)


def fold_cycle(outer: float, bracket: tuple[float, float]) -> tuple[float, float, float, list[int]]:
    """The symmetric cycle with H(y) = y in ``bracket``: (y, period 2T, multiplier exp(2 ∫ −F'), bands)."""
    y = brentq(lambda v: half_return(v, outer)[0] - v, *bracket, xtol=1e-14, rtol=1e-15)
    _, T, div, visited = half_return(y, outer)
    return y, 2 * T, float(np.exp(2 * div)), visited


def dip(outer: float) -> float:
    """min of H(y) − y over the band of y between the two cycles: < 0 while they exist, 0 at the fold."""
    return minimize_scalar(lambda v: half_return(v, outer)[0] - v, bounds=(1.5, 3.0), method="bounded",
                           options={"xatol": 1e-9}).fun


@pytest.fixture(scope="module")
def fold_ref():
    stable = fold_cycle(OUTER, (1.2, 2.1))
    unstable = fold_cycle(OUTER, (2.1, 3.5))
    fold = brentq(dip, -0.3, -0.25, xtol=1e-12)
    return dict(stable=stable, unstable=unstable, fold=fold)


def test_fold_reference(fold_ref):
    ys, Ts, mus, bands_s = fold_ref["stable"]
    yu, Tu, muu, bands_u = fold_ref["unstable"]
    assert (ys, Ts, mus) == pytest.approx((1.67396219938, 6.38567373791, 0.561307500606), rel=1e-9)
    assert (yu, Tu, muu) == pytest.approx((2.57598589857, 6.31375821133, 1.35338720979), rel=1e-9)
    assert bands_s == bands_u == [2, 3, 4, 3]  # one band sequence: middle, right, outer_right, right
    assert fold_ref["fold"] == pytest.approx(-0.285505147, abs=1e-8)
    assert dip(fold_ref["fold"] - 0.02) > 0  # past the fold no cycle between them: they merge there
    assert dip(OUTER) < 0


def fold_starts() -> list[tuple[tuple[float, float], str]]:
    """Starts next to the unstable focus at the origin: forward they reach only the stable cycle."""
    return [((0.1, 0.0), "middle"), ((0.0, -0.3), "middle"), ((-0.2, 0.2), "middle")]


def check_against(orbit: orbits.Orbit, cycle: tuple[float, float, float, list[int]]) -> None:
    y, T, mu, _ = cycle
    assert len(orbit.signature) == 8
    assert orbit.period == pytest.approx(T, rel=1e-9)
    assert np.max(np.abs(orbit.multipliers)) == pytest.approx(mu, rel=1e-7)
    assert orbit.is_stable == (mu < 1)
    # the segment entering the middle band from the left starts at (−1, y)
    (k,) = [i for i, s in enumerate(orbit.signature) if s.mode == "middle" and orbit.signature[i - 1].mode == "left"]
    assert orbit.states[k] == pytest.approx([-1.0, y], abs=1e-9)


def test_census_through_a_fold_finds_the_unstable_partner(fold_ref):
    system = fold_system()
    kw = dict(reverse=False, deflation=False, workers=1, progress=False)

    plain = orbits.census(system, fold_starts(), **kw)
    assert len(plain.cycles) == 1 and plain.cycles[0].is_stable
    assert plain.basin_fractions == {"cycle 0": 1.0}
    check_against(plain.cycles[0], fold_ref["stable"])

    folded = orbits.census(system, fold_starts(), folds=("outer", (-0.4, -0.1)), **kw)
    assert folded.searched["folds"] == ["outer", [-0.4, -0.1]]
    assert len(folded.cycles) == 2, folded.summary()
    (s,) = folded.attracting
    (u,) = [i for i in range(2) if i != s]
    check_against(folded.cycles[s], fold_ref["stable"])
    check_against(folded.cycles[u], fold_ref["unstable"])
    assert "fold" in folded.sources[u] and folded.sources[u] == ("fold",)
    assert "fold" not in folded.sources[s]
    assert folded.cycles[u].signature.offset(folded.cycles[s].signature) is not None  # one signature
    assert folded.basin_fractions == {f"cycle {s}": 1.0}

    # the fold that joins them is the reference's (continuation of the stable cycle in outer)
    branch = orbits.continuation(folded.cycles[s], "outer", (-0.4, -0.1), progress=False)
    folds = [e for e in branch.events if e.kind == "fold"]
    assert len(folds) == 1
    assert folds[0].value == pytest.approx(fold_ref["fold"], abs=1e-8)

    # bounds that stop short of the fold: the branch never comes back, no partner
    short = orbits.census(system, fold_starts(), folds=("outer", (-0.27, -0.1)), **kw)
    assert len(short.cycles) == 1 and short.cycles[0].is_stable
    assert "fold" not in short.sources[0]
