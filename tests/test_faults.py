"""Faults end in a named error (an :class:`orbits.OrbitsError` whose message says what happened), never in
a hang, a NaN or a traceback from CasADi; every solve has a time and an iteration budget; saved results
survive an interruption.

Companions elsewhere: a guard that can never be reached (test_errors), Zeno chattering in simulate
(test_simulate), a period growing without bound along a branch (test_continuation), corrupt branch files
(test_branch).
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
import time

import casadi as ca
import numpy as np
import pytest

import orbits
from helpers import chattering_relay
from orbits.models.lure import Plant, relay_hysteresis_loop, relay_loop

RELAY_SIGNATURE = [("plus", "down"), ("minus", "up")]
FAR_GUESS = {"states": [[0.5, 0.1, 0.0], [-0.5, -0.1, 0.0]], "durations": [1.0, 1.0]}


@pytest.fixture
def relay():
    return relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))


def leaving_its_domain(rhs) -> orbits.HybridSystem:
    """A two-mode oscillator whose ``up`` field is ``rhs(x, v)``: it is not finite once the motion leaves
    the field's domain."""
    s = orbits.HybridSystem(("x", "v"), {"a": 1.0}, name="domain")
    x, v = s.states.x, s.states.v
    s.add_mode("up", [v, rhs(x, v)])
    s.add_mode("down", [v, 1.0])
    s.add_event("top", v, -1)
    s.add_event("bottom", x, -1)
    s.add_transition("up", "top", "down")
    s.add_transition("down", "bottom", "up")
    return s


def test_ipopt_iteration_limit_is_reported_with_its_status(relay):
    solver = orbits.Shooting(method="ipopt", max_ipopt_iter=1, max_newton=1)
    with pytest.raises(orbits.OrbitNotFound, match="status Maximum_Iterations_Exceeded after 1 iterations.*off by") as e:
        orbits.find_orbit(relay, RELAY_SIGNATURE, solver=solver, **FAR_GUESS)
    assert e.value.status == "Maximum_Iterations_Exceeded"


def test_ipopt_wall_time_limit_is_reported_with_its_status(relay):
    with pytest.raises(orbits.OrbitNotFound, match="Maximum_WallTime_Exceeded") as e:
        orbits.find_orbit(relay, RELAY_SIGNATURE, solver=orbits.Shooting(time_limit=1e-6), **FAR_GUESS)
    assert e.value.status == "Maximum_WallTime_Exceeded"


def test_newton_time_limit_is_reported(relay):
    with pytest.raises(orbits.OrbitNotFound, match=r"time limit of 1e-09 s \(Shooting.time_limit\) ran out") as e:
        orbits.find_orbit(relay, RELAY_SIGNATURE, solver=orbits.Shooting(method="newton", time_limit=1e-9), **FAR_GUESS)
    assert e.value.status == "time limit"


def test_a_cycle_request_where_none_exists_is_refused():
    """Relay feedback around 1/(s+1)²: the phase never reaches −180° and every motion switches ever faster
    into the origin (Zeno), so there is no cycle. From a cycle-like guess the shooting equations are solved
    to 1e-23 by an arc of period ~1e-7 around the origin: nearly tangent crossings make its equations hold
    to rounding (in exact arithmetic its half-return map still shrinks, by ~4a²). It must be refused."""
    s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 2.0, 1.0]))
    for solver in (orbits.Shooting(), orbits.Shooting(method="newton")):
        with pytest.raises(orbits.OrbitNotFound, match="collapsed onto a point|IPOPT|not an orbit") as e:
            orbits.find_orbit(s, RELAY_SIGNATURE, states=[[0.5, 0.1], [-0.5, -0.1]], durations=[1.0, 1.0],
                              solver=solver)
        assert e.value.status


@pytest.mark.parametrize("rhs, what", [(lambda x, v: -ca.sqrt(1 - x), "not finite .*nan.*leaves its domain"),
                                       (lambda x, v: v**2, "blows up in finite time")])
def test_a_field_that_is_not_finite_inside_a_segment_is_named(rhs, what):
    """√(1 − x) is NaN past x = 1; v̇ = v² escapes to infinity at t = 1/3 from v = 3."""
    s = leaving_its_domain(rhs)
    with pytest.raises(orbits.SimulationError, match=f"mode 'up' .*{what}"):
        orbits.simulate(s, [0.0, 3.0], "up", 10.0)
    # find_orbit's settling run stops once ‖x‖ passes 10⁶ × the model's scale: unbounded, before the blow-up
    with pytest.raises(orbits.OrbitsError, match=f"mode 'up' .*{what}|unbounded.*in mode 'up'"):
        orbits.find_orbit(s, x0=[0.0, 3.0], mode="up")
    # shooting from a guess integrates the same segment with CVODES, inside CasADi
    for solver in (orbits.Shooting(), orbits.Shooting(method="newton")):
        with pytest.raises(orbits.OrbitsError, match="not finite|NaN|blows up") as e:
            orbits.find_orbit(s, [("up", "top"), ("down", "bottom")], states=[[0.0, 3.0], [2.0, 0.0]],
                              durations=[1.0, 1.0], solver=solver)
        assert "Traceback" not in str(e.value) and "casadi/core" not in str(e.value)


def test_zeno_relay_without_a_sliding_mode_is_refused_by_find_orbit():
    """ẋ = −x − d sign(x) built by hand without its sliding mode chatters on x = 0 in ever shorter steps:
    there is no motion to follow, and find_orbit says so (the fix: add_sliding_mode; relay_loop adds it)."""
    s = chattering_relay()
    with pytest.raises(orbits.ZenoError, match="chatters on a switching surface.*add_sliding_mode"):
        orbits.find_orbit(s, x0=[1.0], mode="plus", t_max=50.0)


def test_a_cycle_that_no_longer_exists_is_not_found():
    """Relay with hysteresis around 1/(s+1)²: the cycle exists for ε < d G(0) = 1 and its period → ∞ as
    ε → 1 (test_continuation locates that end). At ε = 1.05 the output settles at y = −d G(0) = −1 without
    reaching the switching level −ε: an equilibrium, reported as such rather than as a very long cycle."""
    s = relay_hysteresis_loop(Plant.from_transfer_function([1.0], [1.0, 2.0, 1.0]), eps=1.05)
    with pytest.raises(orbits.NoCycleFound, match="from this start comes to rest") as e:
        orbits.find_orbit(s, x0=[0.0, 0.0], mode="plus", t_max=200.0)
    assert e.value.status == "equilibrium"


def test_continuation_stops_at_its_time_limit(relay):
    orbit = orbits.find_orbit(relay, x0=[0.0, 0.0, 0.1], mode="plus")
    started = time.perf_counter()
    # steps of 1e-6 from d = 1 to 50: millions of points, so only the time limit can end it
    branch = orbits.continuation(orbit, "d", (0.5, 50.0), direction=1, time_limit=0.05, max_points=10**7,
                                 ds=1e-6, ds_min=1e-9, ds_max=1e-6, progress=False)
    assert time.perf_counter() - started < 30.0
    assert any(stop.reason == "time_limit" and "time limit of 0.05 s reached" in str(stop)
               for stop in branch.stops.values()), branch.stops
    assert all(np.isfinite(p.period) for p in branch.points)
    with pytest.raises(orbits.ModelError, match="time_limit .*must be a positive"):
        orbits.continuation(orbit, "d", (0.5, 2.0), time_limit=0.0)


def test_an_interrupted_save_leaves_the_previous_file(tmp_path):
    """A process saving a branch over and over is killed (SIGKILL) at random moments: every time, the
    file on disk loads, whole, as one of the versions written."""
    target = tmp_path / "branch"
    writer = textwrap.dedent(f"""
        import numpy as np, orbits
        from orbits.models.lure import Plant, relay_loop
        s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
        b = orbits.continuation(orbits.find_orbit(s, x0=[0, 0, 0.1], mode="plus"), "d", (0.5, 3.0), progress=False)
        b.save({str(target)!r})
        print("ready", flush=True)
        k = 0
        while True:
            k += 1
            b = orbits.Branch(b.system, b.parameter, b.points, b.events,
                              {{"forward": orbits.Stop("max_points", "version " + str(k))}})
            b.save({str(target)!r})
    """)
    rng = np.random.default_rng(7)
    for _ in range(3):
        proc = subprocess.Popen([sys.executable, "-c", writer], stdout=subprocess.PIPE, text=True)
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(float(rng.uniform(0.05, 0.4)))
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        branch = orbits.Branch.load(target)
        assert len(branch.points) > 3
        json.loads(target.with_suffix(".json").read_text())  # whole JSON, not a prefix


def test_loading_a_corrupt_or_foreign_chart_is_a_clear_error(tmp_path):
    chart = orbits.Chart("a", "b", np.arange(3.0), np.arange(2.0), np.ones((2, 3)), "value")
    js, _ = chart.save(tmp_path / "c")
    js.write_text(js.read_text()[: len(js.read_text()) // 2])  # a truncated file, as a crash would leave
    with pytest.raises(orbits.ModelError, match="not a saved chart \\(corrupt JSON"):
        orbits.Chart.load(tmp_path / "c")
    js.write_text(json.dumps({"format": "orbits.branch/1"}))  # a branch file where a chart is expected
    with pytest.raises(orbits.ModelError, match="not a saved chart \\(format 'orbits.branch/1', expected"):
        orbits.Chart.load(tmp_path / "c")
