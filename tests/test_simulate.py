"""The event-driven simulator: Zeno refusal, hidden double crossings, sampling."""

import numpy as np
import pytest

import orbits
from helpers import chattering_relay
from orbits.models.lure import Plant, relay_loop


def test_zeno_run_is_refused_with_advice():
    with pytest.raises(orbits.ZenoError, match="chatters on a switching surface.*add_sliding_mode"):
        orbits.simulate(chattering_relay(), [1.0], "plus", 5.0)


def test_event_budget_is_enforced():
    s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
    with pytest.raises(orbits.ZenoError, match="more than 5 events"):
        orbits.simulate(s, [0.1, 0, 0], "plus", 100.0, max_events=5)


def test_a_guard_that_dips_across_zero_between_grid_points_is_caught():
    """x = sin t crosses 0.999 only within ±0.045 of t = π/2, between the grid points 1.5 and 1.75
    (step 0.25), where x − 0.999 is negative at both ends: only the Hermite check sees it."""
    s = orbits.HybridSystem(("x", "v"), {"w": 1.0})
    x, v = s.states
    s.add_mode("osc", [v, -(s.params.w ** 2) * x])
    s.add_event("touch", x - 0.999, +1)  # the crest of the unit oscillation just passes 0.999
    s.add_mode("done", [0, 0])
    s.add_transition("osc", "touch", "done")
    sim = orbits.simulate(s, [0.0, 1.0], "osc", 10.0)
    assert np.sin(1.5) < 0.999 and np.sin(1.75) < 0.999
    assert sim.sequence == [("osc", "touch")]
    assert sim.crossings[0].t == pytest.approx(np.arcsin(0.999), abs=1e-12)


def test_samples_follow_the_exact_flow_and_mark_events():
    s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
    sim = orbits.simulate(s, [0.1, 0, 0], "plus", 12.0)
    assert sim.t[0] == 0.0 and sim.t[-1] == pytest.approx(12.0)
    assert np.all(np.diff(sim.t) >= 0)
    for c in sim.crossings:  # pre- and post-reset states at the same time
        i = np.flatnonzero(sim.t == c.t)
        assert i.size == 2 and abs(sim.x[i[0], 2]) < 1e-13
    assert set(sim.mode) == {"plus", "minus"}
