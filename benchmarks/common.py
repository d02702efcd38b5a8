"""Timing helpers and the result table shared by the benchmarks."""

from __future__ import annotations

import csv
import time
from dataclasses import asdict, dataclass
from pathlib import Path


@dataclass
class Row:
    """One benchmark: our figure and the baseline's (seconds per call, unless ``unit`` names another quantity where
    less is better, such as "MB"), and the target we hold to."""

    name: str
    ours: float
    baseline: float
    baseline_name: str
    target: float | None = None
    note: str = ""
    unit: str = "s"

    @property
    def ratio(self) -> float:
        return self.baseline / self.ours

    @property
    def met(self) -> str:
        return "" if self.target is None else ("yes" if self.ours <= self.target else "NO")


def per_call(fn, *, repeat: int = 5, min_time: float = 0.2) -> float:
    """Seconds per call of ``fn()``: the best over ``repeat`` runs of enough calls to last ``min_time``."""
    fn()
    n, t = 1, 0.0
    while True:
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        t = time.perf_counter() - t0
        if t >= min_time / repeat:
            break
        n *= 2
    best = t / n
    for _ in range(repeat - 1):
        t0 = time.perf_counter()
        for _ in range(n):
            fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def fmt(seconds: float, unit: str = "s") -> str:
    if unit != "s":
        return f"{seconds:.3g} {unit}"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6)):
        if seconds >= scale:
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds * 1e9:.3g} ns"


def print_table(rows: list[Row]) -> None:
    head = f"{'benchmark':58s} {'ours':>10s} {'baseline':>10s} {'ratio':>8s} {'target':>10s} {'met':>4s}  baseline"
    print(head)
    print("-" * len(head))
    for r in rows:
        target = fmt(r.target, r.unit) if r.target is not None else "-"
        ours, baseline = fmt(r.ours, r.unit), fmt(r.baseline, r.unit)
        print(f"{r.name:58s} {ours:>10s} {baseline:>10s} {_ratio(r.ratio):>8s} {target:>10s} {r.met:>4s}  "
              f"{r.baseline_name}{'; ' + r.note if r.note else ''}")


def save(rows: list[Row], path: Path) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=[*asdict(rows[0]).keys(), "ratio", "met"])
        w.writeheader()
        for r in rows:
            w.writerow({**asdict(r), "ratio": r.ratio, "met": r.met})


def _ratio(ratio: float) -> str:
    """×-ratio with one decimal, or two significant digits below 1 (where we are slower than the baseline)."""
    return f"{ratio:.1f}x" if ratio >= 1 else f"{ratio:.2g}x"
