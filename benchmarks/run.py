"""Run every benchmark and print each figure beside its baseline, as a ratio; save the table.

    python benchmarks/run.py            (writes out/benchmarks.csv)
"""

from __future__ import annotations

import sys
from pathlib import Path

import orbits  # noqa: F401  (before any benchmark loads NumPy: single-threaded BLAS, see orbits/blas_threads.py)

sys.path.insert(0, str(Path(__file__).parent))

import bench_census  # noqa: E402
import bench_continuation  # noqa: E402
import bench_engine  # noqa: E402
import bench_jit  # noqa: E402
import bench_series  # noqa: E402
import bench_shen_wang  # noqa: E402
from common import print_table, save  # noqa: E402


def main() -> None:
    rows = (bench_engine.run() + bench_continuation.run() + bench_shen_wang.run() + bench_series.run() + bench_jit.run()
            + bench_census.run())
    print_table(rows)
    out = Path("out") / "benchmarks.csv"
    save(rows, out)
    print(f"\nsaved {out}")


if __name__ == "__main__":
    main()
