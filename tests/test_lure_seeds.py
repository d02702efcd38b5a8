"""Describing-function seeds of Lur'e loops (models.lure.describing_function_seeds) against independent answers.

- The relay around 1/(s(s+1)(s+2)): harmonic balance in closed form (ω = √2, A = 4d/(6π)); the seed
  Newton-converges to the exact cycle, whose half-period is the root of Åström's half-period condition
  C (I + Φ(h))⁻¹ Γ(h) d = 0 (the relay with hysteresis: = ε), computed here with expm and brentq.
- A saturation loop with a conditionally stable plant, G(s) = (s+1)²/((s+0.1)³(s+5)²) and k = 40 inside
  the stable gain band: the describing function crosses G twice (an outer stable and an inner unstable
  prediction), a census from starts that all rest at the origin finds both cycles only through the seeds,
  and each is a fixed point of a half-return map integrated here with solve_ivp, whose Jacobian gives
  the multipliers and the stability independently.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
from scipy.integrate import solve_ivp
from scipy.optimize import brentq, fsolve

import orbits
from orbits.models.lure import (
    Plant,
    describing_function,
    describing_function_seeds,
    harmonic_balance,
    relay_hysteresis_loop,
    relay_loop,
    saturation_loop,
)

NEWTON = orbits.Shooting(method="newton")


def half_period_condition(plant: Plant, d: float, level: float, h: float) -> tuple[float, np.ndarray]:
    """Åström: the symmetric cycle starting at y = level (rising) with u = −d for a half-period h has
    x0 = (I + Φ)⁻¹ Γ d (so that x(h) = Φ x0 − Γ d = −x0); returns (C x0 − level, x0)."""
    n = plant.n
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = plant.A, plant.B
    E = sla.expm(M * h)
    Phi, Gamma = E[:n, :n], E[:n, n]
    x0 = np.linalg.solve(np.eye(n) + Phi, Gamma * d)
    return float(plant.C @ x0) - level, x0


def exact_half_period(plant: Plant, d: float, level: float, h0: float) -> tuple[float, np.ndarray]:
    """The root of the half-period condition nearest h0 (scanned, then brentq)."""
    hs = h0 * np.linspace(0.5, 1.5, 201)
    f = np.array([half_period_condition(plant, d, level, h)[0] for h in hs])
    roots = [i for i in range(200) if np.sign(f[i]) != np.sign(f[i + 1])]
    i = min(roots, key=lambda i: abs(hs[i] - h0))
    h = brentq(lambda h: half_period_condition(plant, d, level, h)[0], hs[i], hs[i + 1], xtol=1e-15, rtol=1e-15)
    return h, half_period_condition(plant, d, level, h)[1]


def test_relay_harmonic_balance_in_closed_form_and_the_seed_converges_to_astroms_cycle():
    plant = Plant.from_transfer_function([1.0], [1.0, 3.0, 2.0, 0.0])
    d = 1.5
    system = relay_loop(plant, d=d)
    (hb,) = harmonic_balance(system)
    # G(jω) = 1/(−3ω² + jω(2 − ω²)): real at ω = √2, G = −1/6; 4d/(πA) = 6
    assert hb.omega == pytest.approx(np.sqrt(2.0), rel=1e-12)
    assert hb.amplitude == pytest.approx(4 * d / (6 * np.pi), rel=1e-12)
    assert hb.gain == pytest.approx(6.0, rel=1e-12)
    assert harmonic_balance(plant, "relay", d=d) == [hb]

    (seed,) = describing_function_seeds(system)
    assert [s.mode for s in seed.signature] == ["plus", "minus"]
    assert seed.durations == pytest.approx([np.pi / np.sqrt(2.0)] * 2, rel=1e-12)
    assert float(plant.C @ seed.states[0]) == pytest.approx(0.0, abs=1e-12)
    orbit = orbits.find_orbit(system, seed.signature, states=seed.states, durations=seed.durations, solver=NEWTON)

    h, x0 = exact_half_period(plant, d, 0.0, np.pi / hb.omega)
    assert orbit.durations == pytest.approx([h, h], rel=1e-10)
    assert orbit.states[0] == pytest.approx(x0, abs=1e-10)
    assert orbit.is_stable
    # DF: T = 2π/√2 = 4.4429; exact 2h = 4.5511 (2.4 % longer)
    assert 0.01 < orbit.period / hb.period - 1 < 0.04


def test_relay_with_hysteresis_seed_converges_to_the_half_period_condition():
    plant = Plant.from_transfer_function([1.0], [1.0, 2.0, 1.0])
    d, eps = 1.0, 0.1
    system = relay_hysteresis_loop(plant, d=d, eps=eps)
    (hb,) = harmonic_balance(system)
    # Im G(jω) = −2ω/(1 + ω²)² = −πε/(4d), Re G < 0, and |N(A)| = 4d/(πA)
    w = brentq(lambda w: -2 * w / (1 + w * w) ** 2 + np.pi * eps / (4 * d), 1.0, 10.0, xtol=1e-14)
    G = 1 / (1j * w + 1) ** 2
    assert hb.omega == pytest.approx(w, rel=1e-10)
    assert hb.gain * G == pytest.approx(-1.0, abs=1e-10)
    assert describing_function("relay_hysteresis", hb.amplitude, d=d, eps=eps) == pytest.approx(hb.gain)

    (seed,) = describing_function_seeds(system)
    orbit = orbits.find_orbit(system, seed.signature, states=seed.states, durations=seed.durations, solver=NEWTON)
    assert orbit.signature[0].mode == "plus"  # starts where y rises through +ε, u = −d
    h, x0 = exact_half_period(plant, d, eps, np.pi / hb.omega)
    assert orbit.durations == pytest.approx([h, h], rel=1e-10)
    assert orbit.states[0] == pytest.approx(x0, abs=1e-10)


# ---------------------------------------------------------------------- conditionally stable saturation loop
LIMIT, K = 1.0, 40.0
NUM = np.polymul([1.0, 1.0], [1.0, 1.0])
DEN = np.polymul(np.polymul(np.polymul([1.0, 0.1], [1.0, 0.1]), [1.0, 0.1]), np.polymul([1.0, 5.0], [1.0, 5.0]))


def _crossovers() -> list[tuple[float, float]]:
    """(ω, G(jω)) where G is real and negative, by brentq on Im G from a fine scan."""
    def G(w):
        return np.polyval(NUM, 1j * w) / np.polyval(DEN, 1j * w)
    ws = np.logspace(-2, 2, 4001)
    im = np.array([G(w).imag for w in ws])
    out = []
    for i in np.nonzero(np.sign(im[:-1]) != np.sign(im[1:]))[0]:
        w = brentq(lambda w: G(w).imag, ws[i], ws[i + 1], xtol=1e-15)
        if G(w).real < 0:
            out.append((w, G(w).real))
    return out


def _N(A: float) -> float:
    r = LIMIT / K / A
    return 2 * K / np.pi * (np.arcsin(r) + r * np.sqrt(1 - r * r))


class HalfMap:
    """H(x) = −(the state where y next falls through −a), from x on y = a: by the odd symmetry of the loop,
    the return map to y = a rising is H∘H, and a symmetric cycle is a fixed point of H."""

    def __init__(self, plant: Plant):
        self.A, self.B, self.C = plant.A, plant.B, plant.C
        self.a = LIMIT / K
        c = self.C / (self.C @ self.C)
        self.xp = self.a * c  # a point of the section, and a basis of its tangent space
        self.N = sla.null_space(self.C.reshape(1, -1))

    def field(self, _, x):
        return self.A @ x - self.B * np.clip(K * (self.C @ x), -LIMIT, LIMIT)

    def flow(self, x: np.ndarray) -> tuple[np.ndarray, float]:
        def down(_, x):
            return self.C @ x + self.a
        down.terminal, down.direction = True, -1
        r = solve_ivp(self.field, (0.0, 1e3), x, method="DOP853", rtol=1e-12, atol=1e-14, events=down)
        return -r.y_events[0][0], float(r.t_events[0][0])

    def on_section(self, z: np.ndarray) -> np.ndarray:
        """H in coordinates z of the section (x = xp + N z)."""
        return self.N.T @ (self.flow(self.xp + self.N @ z)[0] - self.xp)


def test_saturation_with_a_conditionally_stable_plant_census_finds_both_df_cycles():
    plant = Plant.from_transfer_function(NUM, DEN)
    system = saturation_loop(plant, limit=LIMIT, k=K)

    # independent harmonic balance: three phase crossovers, two with -1/G < k (the gain band (25.6, 68.7) holds k)
    crossings = _crossovers()
    assert len(crossings) == 3
    reachable = [(w, g) for w, g in crossings if -1 / g < K]
    assert len(reachable) == 2
    hb = harmonic_balance(system)
    assert [h.omega for h in hb] == pytest.approx([w for w, _ in reachable], rel=1e-9)
    for h, (_, g) in zip(hb, reachable):
        assert _N(h.amplitude) == pytest.approx(-1 / g, rel=1e-10)
        assert h.gain.real == pytest.approx(-1 / g, rel=1e-10)

    seeds = describing_function_seeds(system)
    assert len(seeds) == 2 and all([s.mode for s in g.signature] == ["high", "linear", "low", "linear"] for g in seeds)
    starts = orbits.Box([-0.01] * plant.n, [0.01] * plant.n, 4)
    census = orbits.census(system, starts, seeds=seeds, progress=False)
    assert census.basin_fractions == {"equilibrium 0": 1.0}  # the origin attracts: no simulation meets a cycle
    assert len(census.cycles) == 2, census.summary()
    assert all("seed" in src for src in census.sources)
    without = orbits.census(system, starts, progress=False)
    assert without.cycles == ()

    half = HalfMap(plant)
    verdicts = []
    for cycle in census.cycles:
        k = next(i for i, s in enumerate(cycle.signature) if s.mode == "high")  # the state entering high: y = a
        x = cycle.states[k]
        assert float(plant.C @ x) == pytest.approx(half.a, rel=1e-10)
        z0 = half.N.T @ (x - half.xp)
        z, info, ier, msg = fsolve(lambda z: half.on_section(z) - z, z0 * (1 + 1e-3), xtol=1e-10, full_output=True)
        assert ier == 1, msg  # from a perturbed start
        fixed = half.xp + half.N @ z
        assert fixed == pytest.approx(x, abs=1e-8 * max(1.0, np.max(np.abs(x))))
        assert 2 * half.flow(fixed)[1] == pytest.approx(cycle.period, rel=1e-8)
        step = 1e-6 * max(1.0, np.max(np.abs(z)))
        J = np.column_stack([(half.on_section(z + step * e) - half.on_section(z - step * e)) / (2 * step)
                             for e in np.eye(z.size)])
        mu = np.sort(np.abs(np.linalg.eigvals(J)) ** 2)[::-1]  # the return map is H∘H: multipliers ν²
        assert mu[:2] == pytest.approx(np.abs(cycle.multipliers[:2]), rel=1e-4)  # the two not ≈ 0
        assert cycle.is_stable == bool(mu[0] < 1)
        verdicts.append((cycle.period, cycle.is_stable))
    # the outer (slow, DF ω = 0.236) cycle attracts, the inner (ω = 1.41) one separates it from the origin's basin
    assert sorted(verdicts) == [(pytest.approx(4.329, abs=1e-3), False), (pytest.approx(26.768, abs=1e-3), True)]
