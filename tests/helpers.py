"""Independent references shared by the tests (built on the simulator only, never on the solver)."""

from __future__ import annotations

import numpy as np

import orbits


def fd_monodromy(system: orbits.HybridSystem, orbit: orbits.Orbit, h: float = 1e-6) -> np.ndarray:
    """Central finite differences of the simulator's time-T map at a point in the middle of segment 1.

    Its eigenvalues equal the monodromy matrix's (a similarity transform moves the base point).
    """
    s = orbit.durations[0] / 2
    xa = orbit(s)
    mode = orbit.signature[0].mode

    def flow(x):
        return orbits.simulate(system, x, mode, orbit.period, orbit.params).final_state

    n = system.n
    J = np.empty((n, n))
    for i in range(n):
        e = np.zeros(n)
        e[i] = h
        J[:, i] = (flow(xa + e) - flow(xa - e)) / (2 * h)
    return J


def sorted_eigs(values) -> np.ndarray:
    v = np.asarray(values, dtype=complex)
    return v[np.lexsort((v.imag, v.real, -np.round(np.abs(v), 9)))]


def chattering_relay() -> orbits.HybridSystem:
    """ẋ = −x − d sign(x) built without its sliding mode: at x = 0 both fields point at the surface."""
    s = orbits.HybridSystem(("x",), {"d": 1.0}, name="chattering")
    x = s.states.x
    s.add_mode("plus", [-x - s.params.d])
    s.add_mode("minus", [-x + s.params.d])
    s.add_event("up", x, +1)
    s.add_event("down", x, -1)
    s.add_transition("minus", "up", "plus")
    s.add_transition("plus", "down", "minus")
    return s


def relay1(w: float = 1.0, state: str = "x", name: str = "relay1", **options) -> orbits.HybridSystem:
    """ẋ = w (−x ± a) switching at x = ±a/2 (a relay with hysteresis around a first-order lag): the cycle has
    durations ln 3 / w each, for every a > 0 (from x = ∓a/2 towards ±a, the gap shrinks from 3a/2 to a/2)."""
    s = orbits.HybridSystem((state,), {"a": 1.0}, name=name, **options)
    x, a = s.states[0], s.params.a
    s.add_mode("up", [w * (-x + a)])
    s.add_mode("down", [w * (-x - a)])
    s.add_event("hi", x - a / 2, +1)
    s.add_event("lo", x + a / 2, -1)
    s.add_transition("up", "hi", "down")
    s.add_transition("down", "lo", "up")
    return s
