"""Describing functions beside the exact cycles: where harmonic balance is right, how far off, and where it is wrong
about existence.

    python -m orbits.studies.describing_functions [--quick] [--out out/describing_functions]

Each loop is a python-control plant H in negative feedback with a nonlinearity, built by ``orbits.from_control``
and checked by ``orbits.describing_function_check``: python-control's ``describing_function_response`` gives the
predictions, the intersections of H(jω) with −1/N(A) (a cycle y ≈ A sin ωt, period 2π/ω); a census of the exact
loop (Sobol starts around the rest point, forward and reverse time, the predictions as seeds) gives the cycles that
exist, verified, with their multipliers. A prediction and a cycle are the same when their periods agree to 25 %.

The loops, textbook ones:

- the ideal relay around 1/(s+1)³ (type 0) and around 1/(s(s+1)(s+2)) (type 1). For the latter the exact period
  has Åström's half-period condition, C (I + e^{Ah})⁻¹ ∫₀ʰ e^{As} ds B = 0 (symmetric cycle, switching at
  y = 0), solved here independently with SciPy's expm; the describing function gives ω = √2 (where the phase
  of H is −180°) and A = 4d|H(j√2)|/π = 4d/(6π);
- the relay with hysteresis around 1/(s+1): the Nyquist curve lies in Re H > 0 and −1/N(A) in Re ≤ 0, so the
  describing function predicts no cycle; but the output crosses ∓ε on its way to ∓d in each mode, so the relay
  switches for ever, with half-period ln((d+ε)/(d−ε)) in closed form;
- the relay with hysteresis around 1/(s+1)², swept in ε: how the error of the prediction grows with the band;
- the saturation around 10/(s(s+1)(s+2)) (linearly unstable: the cycle bounds the growth) and around the
  conditionally stable 2(s+1)²/s³ (the linear loop is stable for gains above 1/4 of this one, Routh–Hurwitz, so the
  saturation's falling gain makes large motions diverge: an unstable cycle bounds the region of attraction), the
  dead-zone around 1/(s(s+1)(s+2)) (an unstable cycle separating decay from growth), and the backlash around
  4/(s(s+1)) (the play in a position loop).

A prediction with no cycle near it is "wrong about existence" within the census's search (stated in the tables),
not proven absent.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import scipy.linalg as sla
from scipy.optimize import brentq

import orbits
from orbits.studies.study_tools import finish, plt, study_main

LOOPS = (
    ("relay, 1/(s+1)³", ([1.0], [1.0, 3.0, 3.0, 1.0]), "relay", {"d": 1.0}),
    ("relay, 1/(s(s+1)(s+2))", ([1.0], [1.0, 3.0, 2.0, 0.0]), "relay", {"d": 1.0}),
    ("relay with hysteresis, 1/(s+1)", ([1.0], [1.0, 1.0]), "relay_hysteresis", {"d": 1.0, "eps": 0.5}),
    ("saturation, 10/(s(s+1)(s+2))", ([10.0], [1.0, 3.0, 2.0, 0.0]), "saturation", {"limit": 1.0, "k": 1.0}),
    ("saturation, conditionally stable 2(s+1)²/s³", ([2.0, 4.0, 2.0], [1.0, 0.0, 0.0, 0.0]), "saturation",
     {"limit": 1.0, "k": 1.0}),
    ("dead-zone, 1/(s(s+1)(s+2))", ([1.0], [1.0, 3.0, 2.0, 0.0]), "deadzone", {"delta": 0.2, "k": 10.0}),
    ("backlash, 4/(s(s+1))", ([4.0], [1.0, 1.0, 0.0]), "backlash", {"b": 0.4}),
)


def control():
    import control as ct

    return ct


def half_period_condition(H, h: float) -> float:
    """C (I + e^{Ah})⁻¹ ∫₀ʰ e^{As} ds B for a realisation of H (Åström's condition for the ideal relay)."""
    ss = control().ss(H)
    A, B, C = np.asarray(ss.A, float), np.asarray(ss.B, float).ravel(), np.asarray(ss.C, float).ravel()
    n = A.shape[0]
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, B
    E = sla.expm(M * h)
    return float(C @ np.linalg.solve(np.eye(n) + E[:n, :n], E[:n, n]))


def section_loops(out: Path, quick: bool) -> list[str]:
    ct = control()
    starts = 16 if quick else 64
    rows, checks = [], []
    for label, (num, den), kind, params in LOOPS:
        with warnings.catch_warnings():  # python-control's "not able to refine result" on grazing intersections
            warnings.simplefilter("ignore")
            check = orbits.describing_function_check(ct.tf(num, den), kind, starts=starts, **params)
        checks.append((label, check))
        searched = check.census.searched
        for r in check.frame.to_dict("records"):
            rows.append({"loop": label, "nonlinearity": kind, **{k: v for k, v in params.items()}, **r,
                         "period_error": (r["df_period"] - r["period"]) / r["period"],
                         "amplitude_error": (r["df_amplitude"] - r["amplitude"]) / r["amplitude"],
                         "census": f"{searched['n_starts']} starts, t ≤ {searched['t_max']:.4g}, "
                                   f"reverse {searched['reverse']}, {searched['seeds']} seeds"})
    table = pd.DataFrame(rows)
    table.to_csv(out / "loops.csv", index=False)
    fig, axes = plt.subplots(2, 4, figsize=(17, 8))
    for ax, (label, check) in zip(axes.ravel(), checks):
        check.plot(ax=ax)
        ax.set_title(label, fontsize=9)
    for ax in axes.ravel()[len(checks):]:
        ax.set_visible(False)
    finish(fig, out / "nyquist.png")
    lines = ["## The loops", "", "| loop | DF period | exact period | error | DF amplitude | exact amplitude | stable | "
             "verdict |", "|---|---|---|---|---|---|---|---|"]
    def number(v: float, form: str) -> str:
        return "—" if not np.isfinite(v) else format(v, form)

    for r in rows:
        lines.append(f"| {r['loop']} | {number(r['df_period'], '.6g')} | {number(r['period'], '.10g')} | "
                     f"{number(r['period_error'], '+.2%')} | {number(r['df_amplitude'], '.4g')} | "
                     f"{number(r['amplitude'], '.4g')} | {r['is_stable']} | {r['verdict']} |")
    lines += ["", "Figure nyquist.png: each loop's Nyquist curve, −1/N(A), the predictions and the exact cycles.", ""]
    ref = brentq(lambda h: half_period_condition(ct.tf([1.0], [1.0, 3.0, 2.0, 0.0]), h), 1.5, 3.0, xtol=1e-15)
    pd.DataFrame([{"half_period": ref, "period": 2 * ref}]).to_csv(out / "astrom.csv", index=False)
    return lines + [f"Åström's half-period condition for the relay around 1/(s(s+1)(s+2)): T = 2h = {2 * ref:.12f}.", ""]


def section_sweep(out: Path, quick: bool) -> list[str]:
    ct = control()
    H = ct.tf([1.0], [1.0, 2.0, 1.0])
    rows = []
    for eps in np.linspace(0.05, 0.9, 5 if quick else 18):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            check = orbits.describing_function_check(H, "relay_hysteresis", starts=8 if quick else 32, d=1.0, eps=eps)
        for r in check.frame.to_dict("records"):
            rows.append({"eps": eps, **r})
    table = pd.DataFrame(rows)
    table.to_csv(out / "hysteresis_sweep.csv", index=False)
    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    a.plot(table["eps"], table["period"], "k-o", ms=4, label="exact (census)")
    a.plot(table["eps"], table["df_period"], "--s", color="tab:blue", ms=4, label="describing function")
    b.plot(table["eps"], 100 * (table["df_period"] - table["period"]) / table["period"], "-o", ms=4, color="tab:red")
    finish(fig, out / "hysteresis_sweep.png", ax=a, xlabel="ε (hysteresis half-width, d = 1)", ylabel="period",
           title="relay with hysteresis around 1/(s+1)²", legend=True)
    b.set_xlabel("ε (hysteresis half-width, d = 1)")
    b.set_ylabel("describing-function period error [%]")
    fig.savefig(out / "hysteresis_sweep.png", dpi=130)
    plt.close(fig)
    missed = table[table["verdict"] == "DF missed a cycle"]
    return ["## Relay with hysteresis around 1/(s+1)², swept in ε", "",
            f"{len(table)} exact cycles, one at every ε. The describing function predicts them for ε < 2/π only "
            f"(its error growing with ε); it misses the {len(missed)} at ε > 2/π"
            + (f" (ε = {', '.join(f'{e:.3g}' for e in missed['eps'])})" if len(missed) else "") + ".", "",
            "Figure hysteresis_sweep.png: the periods and the describing function's error against ε.", ""]


def sections(out: Path, quick: bool) -> list[str]:
    return section_loops(out, quick) + section_sweep(out, quick)


def claims(out: Path) -> list[tuple[str, str, str]]:
    loops = pd.read_csv(out / "loops.csv")
    astrom = float(pd.read_csv(out / "astrom.csv")["period"].iloc[0])
    sweep = pd.read_csv(out / "hysteresis_sweep.csv")
    rows = []
    type1 = loops[loops["loop"] == "relay, 1/(s(s+1)(s+2))"].iloc[0]
    rows.append(("The describing function predicts the relay cycle of 1/(s(s+1)(s+2)) at ω = √2 with A = 4d/(6π), "
                 "and the exact period solves Åström's half-period condition.",
                 f"prediction ω = {type1['df_frequency']:.7f} (√2 = {np.sqrt(2):.7f}), A = {type1['df_amplitude']:.6f} "
                 f"(4/(6π) = {4 / (6 * np.pi):.6f}); exact period {type1['period']:.12f}, Åström's condition "
                 f"{astrom:.12f} (difference {abs(type1['period'] - astrom) / astrom:.1e}); the prediction is "
                 f"{type1['period_error']:+.2%} off in period",
                 "confirmed" if abs(type1["df_frequency"] - np.sqrt(2)) < 1e-5 and abs(type1["period"] - astrom) <= 1e-10
                 * astrom else "NOT confirmed"))
    first = loops[loops["loop"] == "relay with hysteresis, 1/(s+1)"]
    closed = 2 * np.log(3.0)
    rows.append(("The describing function misses the cycle of a relay with hysteresis around a first-order plant.",
                 f"verdicts {list(first['verdict'])}; the exact cycle's period {first['period'].iloc[0]:.12f}, the "
                 f"closed form 2 ln((d+ε)/(d−ε)) = {closed:.12f}",
                 "confirmed" if list(first["verdict"]) == ["DF missed a cycle"]
                 and abs(first["period"].iloc[0] - closed) <= 1e-10 * closed else "NOT confirmed"))
    confirmed = loops[loops["verdict"] == "confirmed"]
    rows.append(("Where it is right about existence, the describing function is off by a few per cent in period and "
                 "up to some ten per cent in amplitude (harmonic balance keeps the fundamental only).",
                 f"{len(confirmed)} confirmed predictions; period errors "
                 + ", ".join(f"{e:+.2%}" for e in confirmed["period_error"]) + "; amplitude errors "
                 + ", ".join(f"{e:+.2%}" for e in confirmed["amplitude_error"]),
                 "confirmed" if len(confirmed) and confirmed["period_error"].abs().max() < 0.1
                 and confirmed["amplitude_error"].abs().max() < 0.2 else "NOT confirmed"))
    wrong = loops[loops["verdict"] == "DF wrong about existence"]
    rows.append(("Some predictions have no exact cycle behind them (within the census's stated search).",
                 "; ".join(f"{r['loop']}: predicted period {r['df_period']:.5g}, amplitude {r['df_amplitude']:.4g}, "
                           f"no exact cycle within 25 % of that period ({r['census']})" for _, r in wrong.iterrows())
                 or "every prediction had a cycle",
                 "confirmed within the census's search" if len(wrong) else "no such prediction in these loops"))
    predicted = sweep[sweep["verdict"] == "confirmed"]
    growth = ((predicted["df_period"] - predicted["period"]) / predicted["period"]).abs()
    rows.append(("Where it predicts the cycle of the relay with hysteresis around 1/(s+1)², the describing function's "
                 "error grows with the band.",
                 ", ".join(f"{g:.2%} at ε = {e:.3g}" for g, e in zip(growth, predicted["eps"])),
                 "confirmed" if len(growth) >= 2 and np.all(np.diff(growth.to_numpy()) > 0) else "NOT confirmed"))
    edge = 2 / np.pi  # −πε/(4d) = Im H(j1) = −1/2, the lowest point of the Nyquist curve in Re H ≤ 0
    beyond, below = sweep[sweep["eps"] > edge], sweep[sweep["eps"] < edge]
    rows.append(("The describing function predicts that cycle only for ε < 2d/π (where the line Im = −πε/(4d) still "
                 "meets the Nyquist curve in Re H ≤ 0), yet the exact cycle exists for every ε < d (the output crosses "
                 "∓ε on its way to ∓d).",
                 f"ε < 2/π: {list(below['verdict'])}; ε > 2/π: {list(beyond['verdict'])}; exact cycles at all "
                 f"{len(sweep)} values of ε (periods {sweep['period'].min():.4g} to {sweep['period'].max():.4g})",
                 "confirmed" if set(below["verdict"]) == {"confirmed"} and set(beyond["verdict"]) == {"DF missed a cycle"}
                 and sweep["period"].notna().all() else "NOT confirmed"))
    return rows


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/describing_functions", [
        "# Describing functions beside the exact cycles", "",
        "Loops built from python-control plants with `orbits.from_control`, checked with "
        "`orbits.describing_function_check` (public API only).", ""], sections, claims, "describing_functions", argv)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
