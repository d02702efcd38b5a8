"""Non-affine modes: the integrator choice (``HybridSystem(integrator=...)``), its cost per segment and the
accuracy it reaches, beside CVODES (the default).

The test case is the van der Pol oscillator ẍ − μ (1 − x²) ẋ + x = 0 at μ = 1 as one mode whose event
x₁ = 0 (rising) marks the phase. Its period, T = 6.66328685933…, is computed here by SciPy's DOP853 at
rtol 1e-13 with event location, from a point of the cycle (settled for 200 periods first); the period each
integrator's orbit has is compared with it. The cost per segment is one evaluation of the flow map with
its Jacobian over a full period (the work of one Newton step per segment); continuation is in μ.
"""

from __future__ import annotations

import time
from functools import partial

from common import Row, per_call
from scipy.integrate import solve_ivp

import orbits
from orbits.functions import functions_of

CHOICES = (("cvodes", 1), ("rk", 200), ("rk", 1000), ("rk", 2000), ("collocation", 40), ("collocation", 100))


def vdp(integrator: str = "cvodes", steps: int = 40) -> orbits.HybridSystem:
    s = orbits.HybridSystem(("x1", "x2"), {"mu": 1.0}, name="vdp", integrator=integrator, integrator_steps=steps)
    x1, x2 = s.states
    s.add_mode("vdp", [x2, s.params.mu * (1 - x1**2) * x2 - x1])
    s.add_event("up", x1, +1)
    s.add_transition("vdp", "up", "vdp")
    return s


def reference_period(mu: float = 1.0) -> float:
    def f(t, x):
        return [x[1], mu * (1 - x[0] ** 2) * x[1] - x[0]]

    def up(t, x):
        return x[0]

    up.direction = 1
    settle = solve_ivp(f, (0, 200 * 6.7), [0.0, 2.0], method="DOP853", rtol=1e-13, atol=1e-13)
    run = solve_ivp(f, (0, 3 * 6.7), settle.y[:, -1], method="DOP853", rtol=1e-13, atol=1e-13, events=up)
    crossings = run.t_events[0]
    return float(crossings[2] - crossings[1])


def run() -> list[Row]:
    reference = reference_period()
    rows, cvodes = [], {}
    for integrator, steps in CHOICES:
        system = vdp(integrator, steps)
        label = integrator if integrator == "cvodes" else f"{integrator}, {steps} steps"
        try:
            orbit = orbits.find_orbit(system, x0=[0.0, 2.0], mode="vdp")
        except orbits.OrbitsError as exc:
            rows.append(Row(f"van der Pol, {label}: flow + Jacobian over a period", float("nan"), float("nan"),
                            "CVODES", note=f"no orbit: {exc}"))
            continue
        segment = per_call(partial(functions_of(system).flow_numeric("vdp"), orbit.states[0], orbit.period, orbit.p),
                           repeat=3)
        settings = orbits.Continuation(ds_max=0.05, max_points=40, progress=False)
        orbits.continuation(orbit, "mu", (0.5, 2.0), settings=settings, direction=1)  # builds the Functions
        t0 = time.perf_counter()
        branch = orbits.continuation(orbit, "mu", (0.5, 2.0), settings=settings, direction=1)
        per_point = (time.perf_counter() - t0) / len(branch.points)
        if integrator == "cvodes":
            cvodes = {"segment": segment, "point": per_point}
        error = abs(orbit.period - reference) / reference
        rows.append(Row(f"van der Pol, {label}: flow + Jacobian over a period", segment, cvodes["segment"], "CVODES",
                        note=f"period error {error:.1e} (DOP853 reference), residual {orbit.residual:.0e}"))
        rows.append(Row(f"van der Pol, {label}: continuation in mu, per point", per_point, cvodes["point"], "CVODES",
                        note=f"{1 / per_point:.0f} points/s over {len(branch.points)} points"))
    return rows


if __name__ == "__main__":
    from common import print_table

    print_table(run())
    print(f"reference period {reference_period():.15f}")
