"""What every study script shares: the command line, the output folder, figures, the summary."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def label_axes(ax, xlabel: str | None = None, ylabel: str | None = None, title: str | None = None, legend: bool = False,
          fontsize: int | None = None) -> None:
    """Axis labels (with units), title and legend of ``ax``, each only if given."""
    if xlabel:
        ax.set_xlabel(xlabel)
    if ylabel:
        ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title, fontsize=fontsize)
    if legend:
        ax.legend(fontsize=7)


def finish(fig, path: Path, ax=None, xlabel: str | None = None, ylabel: str | None = None, title: str | None = None,
           legend: bool = False, fontsize: int | None = None) -> None:
    """Label ``ax`` (if given), then lay out, save (PNG, 130 dpi) and close ``fig``."""
    if ax is not None:
        label_axes(ax, xlabel, ylabel, title, legend, fontsize)
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def study_main(doc: str, default_out: str, title: list[str], sections: Callable[[Path, bool], list[str]],
               claims: Callable[[Path], list[tuple[str, str, str]]], name: str, argv: list[str] | None = None,
               summary: str = "summary.md") -> Path:
    """Parse ``--quick``/``--out``, run ``sections(out, quick)``, write the ``summary`` with the run time and
    ``claims_NAME.json`` from ``claims(out)`` — (the paper's claim, what was computed, the verdict), read
    back from the tables the sections wrote."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a short run (CI): coarse grids")
    ap.add_argument("--out", default=default_out, help=f"output folder (default {default_out})")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    lines = title + sections(out, args.quick)
    lines.append(f"Run time: {time.perf_counter() - t0:.1f} s ({'quick' if args.quick else 'full'}).")
    (out / summary).write_text("\n".join(lines) + "\n")
    write_claims(out, name, claims(out))
    return out


def write_claims(out: Path, name: str, rows: list[tuple[str, str, str]]) -> None:
    """claims_NAME.json: (what the paper claims, what was computed, verdict) for the report."""
    import json

    (out / f"claims_{name}.json").write_text(json.dumps(
        [{"claim": c, "computed": v, "verdict": d} for c, v, d in rows], indent=1, ensure_ascii=False))
