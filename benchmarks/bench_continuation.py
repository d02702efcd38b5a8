"""Continuation speed: points per second along a branch, beside re-solving each point with find_orbit."""

from __future__ import annotations

import time

from common import Row

import orbits
from orbits.models.lure import Plant, pwl_loop, relay_loop


def kinked_saturation() -> orbits.HybridSystem:
    """A continuous PWL element with breakpoints at −0.1, 0, 0.1 (gains k1 below 0, k2 above) around
    G(s) = 1/(s(s+1)(s+2)): its cycle crosses all three, six segments in three states."""
    plant = Plant.from_transfer_function([1.0], [1.0, 3.0, 2.0, 0.0])
    return pwl_loop(plant, [-0.1, 0.0, 0.1], [0.0, "k1", "k2", 0.0], [lambda p: -0.1 * p.k1, 0.0, 0.0, lambda p: 0.1 * p.k2],
                    params={"k1": 8.0, "k2": 12.0}, name="kinked_saturation")


CASES = [
    ("relay loop (2 segments, 3 states), d", lambda: relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0])),
     (0.1, 0.0, 0.0), "plus", "d", (0.2, 20.0), 10_000.0),
    ("kinked saturation (6 segments, 3 states), k1", kinked_saturation, (0.0, 0.0, 0.05), "r2", "k1", (7.0, 40.0),
     3_000.0),
]


def run() -> list[Row]:
    rows = []
    for name, build, x0, mode, parameter, bounds, target in CASES:
        system = build()
        orbit = orbits.find_orbit(system, x0=x0, mode=mode)
        settings = orbits.Continuation(ds_max=0.1, max_points=2000, progress=False)
        orbits.continuation(orbit, parameter, bounds, settings=settings)  # builds and caches the Functions
        best = float("inf")
        for _ in range(3):
            t0 = time.perf_counter()
            branch = orbits.continuation(orbit, parameter, bounds, settings=settings)
            best = min(best, (time.perf_counter() - t0) / len(branch.points))
        values = branch.values[:: max(1, len(branch.values) // 20)]
        t0 = time.perf_counter()
        for v in values:
            orbits.find_orbit(system, x0=x0, mode=mode, params={parameter: v})
        baseline = (time.perf_counter() - t0) / len(values)
        rows.append(Row(f"continuation: {name}", best, baseline, "find_orbit from scratch at each point",
                        target=1.0 / target, note=f"{1 / best:.0f} points/s over {len(branch.points)} points "
                        f"(target ≥ {target:.0f}/s)"))
    return rows
