"""Memory of long branches: ``orbits.stream_branch`` (each point written as accepted, a few kept) beside
``orbits.continuation`` (the whole branch in memory), as the peak of Python allocations (``tracemalloc``,
which counts NumPy's arrays too).

The branch is the relay loop's (G(s) = 1/(s+1)³, 2 segments, 3 states) continued in the relay amplitude d with
a fixed small step, one direction, to ``max_points``: 1,000 and 100,000 points streamed (flat memory means
the two peaks agree), 10,000 held in memory (its peak grows linearly: per point it is the figure to scale).
"""

from __future__ import annotations

import tempfile
import time
import tracemalloc
from pathlib import Path

from common import Row

import orbits
from orbits.models.lure import Plant, relay_loop


def peak(call) -> tuple[float, float, object]:
    """(peak bytes, seconds, result) of ``call()``."""
    tracemalloc.start()
    try:
        t0 = time.perf_counter()
        out = call()
        return tracemalloc.get_traced_memory()[1], time.perf_counter() - t0, out
    finally:
        tracemalloc.stop()


def run() -> list[Row]:
    system = relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))
    orbit = orbits.find_orbit(system, x0=[0.1, 0.0, 0.0], mode="plus")

    def settings(n: int) -> orbits.Continuation:
        return orbits.Continuation(ds=0.01, ds_max=0.01, max_points=n, progress=False)

    bounds = (0.2, 1e12)
    orbits.continuation(orbit, "d", bounds, settings=settings(10), direction=1)  # Functions built first
    held, held_s, branch = peak(lambda: orbits.continuation(orbit, "d", bounds, settings=settings(10_000), direction=1))
    per_point = held / len(branch.points)
    del branch
    rows = []
    with tempfile.TemporaryDirectory() as folder:
        small, _, _ = peak(lambda: orbits.stream_branch(orbit, "d", Path(folder) / "small", bounds,
                                                        settings=settings(1_000), direction=1))
        large, large_s, streamed = peak(lambda: orbits.stream_branch(orbit, "d", Path(folder) / "large", bounds,
                                                                     settings=settings(100_000), direction=1))
        size = streamed.path.stat().st_size
        rows.append(Row(f"stream_branch, {len(streamed):,} points: peak memory", large / 1e6,
                        per_point * len(streamed) / 1e6, "continuation in memory (10,000 points, scaled)", unit="MB",
                        note=f"peak at 1,000 points {small / 1e6:.2f} MB (flat); in memory {per_point / 1e3:.2f} kB per "
                        f"point; file {size / 1e6:.0f} MB; {len(streamed) / large_s:.0f} points/s streamed, "
                        f"{10_000 / held_s:.0f} in memory"))
    return rows


if __name__ == "__main__":
    from common import print_table

    print_table(run())
