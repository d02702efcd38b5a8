"""Engine speed: exact flow evaluation, warm Newton solve, cold find_orbit, the start-up of ``orbits find relay`` —
beside SciPy baselines."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import scipy.linalg as sla
from common import Row, per_call
from scipy.integrate import solve_ivp

import orbits
from orbits.functions import functions_of
from orbits.models.lure import Plant, relay_loop


def _relay():
    plant = Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0])
    return plant, relay_loop(plant)


def settle_with_solve_ivp(plant: Plant, d: float = 1.0, rtol: float = 1e-10) -> float:
    """The baseline: simulate with solve_ivp and events until successive half-periods agree to 1e-8."""
    A, B, C = plant.A, plant.B, plant.C
    x, u, last = np.array([0.1, 0.0, 0.0]), -d, None
    while True:
        def cross(t, x):
            return C @ x
        cross.terminal, cross.direction = True, (-1 if u < 0 else 1)
        r = solve_ivp(lambda t, x, u=u: A @ x + B * u, (0, 100), x, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                      events=cross)
        t_event = r.t_events[0][0]
        x, u = r.y_events[0][0], -u
        if last is not None and abs(t_event - last) < 1e-8:
            return 2 * t_event
        last = t_event


def run() -> list[Row]:
    plant, system = _relay()
    p = system.param_values()
    orbit = orbits.find_orbit(system, x0=[0.1, 0.0, 0.0], mode="plus")
    fns = functions_of(system)
    flow = fns.flow_numeric("plus")
    x0, T = orbit.states[0], orbit.durations[0]
    A, b = fns.affine_parts("plus")(p)
    M = np.zeros((4, 4))
    M[:3, :3], M[:3, 3] = A, b

    def scipy_flow():
        E = sla.expm(M * T)
        return E[:3, :3] @ x0 + E[:3, 3], E[:3, :3]

    rows = [Row("exact flow + Jacobian (3 states)", per_call(lambda: flow(x0, T, p)), per_call(scipy_flow),
                "scipy.linalg.expm of the augmented matrix", target=20e-6)]

    problem = orbits.shooting_problem(system, orbit.signature)
    z = problem.pack(orbit.states, orbit.durations, p)
    rng = np.random.default_rng(0)
    guesses = [z * (1 + 1e-4 * rng.standard_normal(z.size)) for _ in range(64)]
    state = {"i": 0}

    def warm():
        state["i"] = (state["i"] + 1) % len(guesses)
        r = problem.newton(guesses[state["i"]], p)
        assert r.residual <= 1e-12

    period_ivp = settle_with_solve_ivp(plant)
    baseline = per_call(lambda: settle_with_solve_ivp(plant), repeat=3)
    rows.append(Row("relay orbit, warm Newton polish to 1e-12", per_call(warm), baseline,
                    "solve_ivp + events until the cycle settles", target=1e-3,
                    note=f"baseline period error {abs(period_ivp - orbit.period):.1e}, ours residual {orbit.residual:.1e}"))
    rows.append(Row("relay orbit, cold find_orbit (settle, Newton, verify)",
                    per_call(lambda: orbits.find_orbit(system, x0=[0.1, 0.0, 0.0], mode="plus"), repeat=3), baseline,
                    "solve_ivp + events until the cycle settles", target=baseline / 5,
                    note="target: 5× the baseline"))
    rows.append(start_up())
    return rows


BASELINE_SCRIPT = f"""
import sys
sys.path.insert(0, {str(Path(__file__).parent)!r})
from bench_engine import _relay, settle_with_solve_ivp
print(settle_with_solve_ivp(_relay()[0]))
"""


def start_up() -> Row:
    """``orbits find relay`` as a whole process (import, model, settle, solve, print), best of 3, beside a
    process that imports NumPy and SciPy and settles the same loop with solve_ivp."""
    def wall(command: list[str]) -> float:
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            subprocess.run(command, check=True, capture_output=True)
            best = min(best, time.perf_counter() - t0)
        return best

    ours = wall([sys.executable, "-m", "orbits.cli", "find", "relay"])
    importing = wall([sys.executable, "-c", "import orbits"])
    baseline = wall([sys.executable, "-c", BASELINE_SCRIPT])
    return Row("start-up: orbits find relay, a whole process", ours, baseline,
               "python: import scipy, settle with solve_ivp", target=0.3,
               note=f"of which import orbits {importing:.2f} s")
