"""Run every benchmark and print each figure beside its baseline, as a ratio; save the table.

    python benchmarks/run.py            (writes out/benchmarks.csv)
"""

# ruff: noqa: I001  (orbits must be imported before the benchmarks load NumPy)
from __future__ import annotations

from pathlib import Path

import orbits  # noqa: F401  (before any benchmark loads NumPy: single-threaded BLAS, see orbits/blas_threads.py)
import bench_census
import bench_continuation
import bench_engine
import bench_forcing
import bench_integrators
import bench_jit
import bench_memory
import bench_nosnoc
import bench_series
import bench_shen_wang
from common import print_table, save


def main() -> None:
    rows = (bench_engine.run() + bench_continuation.run() + bench_shen_wang.run() + bench_series.run() + bench_jit.run()
            + bench_census.run() + bench_forcing.run() + bench_integrators.run() + bench_memory.run() + bench_nosnoc.run())
    print_table(rows)
    out = Path("out") / "benchmarks.csv"
    save(rows, out)
    print(f"\nsaved {out}")


if __name__ == "__main__":
    main()
