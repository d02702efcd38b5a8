"""Kollár & Stépán: an inverted pendulum balanced through a belt with backlash (continuous time).

    python studies/kollar_stepan.py [--quick] [--out out/kollar_stepan]

Writes PNG figures, CSV tables and summary.md. SI units; the laboratory parameter set
``orbits.models.kollar_stepan.LAB`` (derived equations, chosen parameters: see the model's docstring).

Sections: (1) the linear stability chart in (P, D): the exact Routh–Hurwitz boundaries against an
eigenvalue grid; (2) the equilibria with backlash and their stability; (3) the symmetric periodic
orbit (both borders, eqs. 8–9) and the asymmetric one (one border, eq. 10), with multipliers with
saltation (eq. 11); (4) Fig. 2 re-done: continuation in P and D, the homoclinic birth of the stable
cycle, the loss of stability of the equilibria, and both curves across the chart; (5) what the paper
did instead: smoothed spring characteristics for a sequence of widths (``kollar_stepan_smoothed.py``).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from kollar_stepan_smoothed import claims_smoothed, section_smoothed  # noqa: E402
from study_tools import finish, study_main  # noqa: E402

import orbits  # noqa: E402
from orbits.functions import functions_of  # noqa: E402
from orbits.models.kollar_stepan import LAB, P0, hurwitz_stable, kollar_stepan, linear_boundary  # noqa: E402

SYSTEM = kollar_stepan()
LINEAR = kollar_stepan(backlash=False, name="kollar_stepan_linear")
EXAMPLES = [(0.2, 0.05), (5.0, 0.5)]
QUIET = dict(progress=False)
PERIOD_LIMIT = 30.0
"""The homoclinic end of a P-branch: the period passes 30× its value at P = 2 (12–25 s). At D = 0.1 the
branch creeps towards P_h with ever smaller steps from a period of about 15 s on, so a larger limit spends
thousands of points there; at D = 0.2 and 0.5 the limits 30 and 200 give the same P_h to all digits."""


def params(P, D):
    return {"P": float(P), "D": float(D)}


def max_real_eig(P, D) -> float:
    A, _ = functions_of(LINEAR).affine_parts("linear")(LINEAR.param_values(params(P, D)))
    return float(np.max(np.linalg.eigvals(A).real))


def parabola(n: int = 400) -> pd.DataFrame:
    """The H3 = 0 boundary, sampled in P from P0 to where its two branches meet."""
    rows = []
    for P in np.geomspace(P0() * (1 + 1e-9), 1e4, n):
        b = linear_boundary(P)
        if b is not None:
            rows.append({"P": P, "D_low": b[0], "D_high": b[1]})
    return pd.DataFrame(rows)


# ------------------------------------------------------------------ 1. linear chart
def section_linear(out: Path, n: int) -> list[str]:
    para = parabola()
    Ps, Ds = np.linspace(0.0, 1.05 * para["P"].max(), n), np.linspace(0.0, 1.05 * para["D_high"].max(), n)
    grid = np.array([[max_real_eig(P, D) for P in Ps] for D in Ds])
    rh = hurwitz_stable(*np.meshgrid(Ps, Ds))
    eig_stable = grid < 0
    margin = 1e-6 * np.abs(grid).max()
    disagree = int(np.sum((rh != eig_stable) & (np.abs(grid) > margin)))
    pd.DataFrame({"P": np.repeat(Ps[None, :], n, 0).ravel(), "D": np.repeat(Ds[:, None], n, 1).ravel(),
                  "max_re_eig": grid.ravel(), "routh_hurwitz_stable": rh.ravel()}).to_csv(out / "linear_chart.csv", index=False)
    para.to_csv(out / "linear_boundary.csv", index=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    ax.contourf(Ps, Ds, np.where(eig_stable, 1.0, 0.0), levels=[0.5, 1.5], colors=["#cfe8cf"])
    ax.contour(Ps, Ds, grid, levels=[0.0], colors="g", linewidths=0.8, linestyles=":")
    ax.plot(para["P"], para["D_low"], "k-", para["P"], para["D_high"], "k-", lw=1.2)
    ax.axvline(P0(), color="k", lw=1.2)
    for P, D in EXAMPLES:
        ax.plot(P, D, "r*")
    ax.set_xlabel("P [N·m]")
    ax.set_ylabel("D [N·m·s]")
    ax.set_title("linear stability without backlash: shaded = eigenvalue grid stable;\n"
                 "black = Routh–Hurwitz (P = P0 and H3 = 0); red = the paper's example points", fontsize=8)
    finish(fig, out / "linear_chart.png")
    p_max = float(para["P"].max())
    return ["## 1. Linear stability chart (no backlash)", "",
            f"P0 = (m + M + ½ m_m r_w²/R_w²) g r_m R_w / r_w = {P0():.7f} N·m (eq. 3, also derived symbolically from the "
            f"Lagrangian and checked in the tests). The second boundary H3 = c3 c2 c1 − c1² − c3² c0 = 0 is a parabola "
            f"in (c1, c0), that is in (D, P); the domain closes at P = {p_max:.4f} N·m.",
            f"Eigenvalue grid {n}×{n}: {disagree} points disagree with Routh–Hurwitz away from the boundary (|max Re λ| > "
            f"{margin:.1e}). Both example points are inside: " +
            ", ".join(f"(P, D) = ({P}, {D}) max Re λ = {max_real_eig(P, D):.4g}" for P, D in EXAMPLES) + ".", ""]


# ------------------------------------------------------------------ 2. equilibria
def distance_to_equilibria(x) -> float:
    """Distance from the set of equilibria {φ = 0, |Δ| ≤ r0, φ̇ = Δ̇ = 0}."""
    r0 = LAB["r0"]
    return abs(x[0]) + abs(x[2]) + abs(x[3]) + max(0.0, abs(x[1]) - r0)


def equilibria_attract(P, D, eps: float = 1e-6, t_end: float = 60.0) -> bool:
    """Whether small perturbations end at an equilibrium (rather than on the cycle or away).

    Started with the pendulum tilted by eps, in the middle of the slack and part-way across it, the
    motion must be dying out: its largest distance from the set of equilibria over the last quarter
    of [0, t_end] must be below half that over the second quarter (or at rounding level, below 1e-12).
    On the cycle the two
    are about equal. The equilibria are never Lyapunov stable: a tilt toward the slack lets the
    pendulum fall, uncontrolled, until the motor has taken up the slack, and that excursion has the
    size set by r0 whatever eps is. What decides is where the motion goes after it — the sense in
    which the paper's fixed points are stable."""
    p = params(P, D)
    for x0 in ([eps, 0.0, 0.0, 0.0], [eps, 0.5 * LAB["r0"], 0.0, 0.0], [-eps, 0.5 * LAB["r0"], 0.0, 0.0]):
        sim = orbits.simulate(SYSTEM, x0, "free", t_end, p, max_events=200000,
                              until=lambda c: distance_to_equilibria(c.state) < 1e-9)
        if sim.final_time < t_end:
            continue  # reached an equilibrium to rounding
        d = np.array([distance_to_equilibria(x) for x in sim.x])
        second = d[(sim.t > t_end / 4) & (sim.t <= t_end / 2)]
        last = d[sim.t > 3 * t_end / 4]
        if second.size and last.size and not (last.max() < 0.5 * second.max() or last.max() < 1e-12):
            return False
    return True


def section_equilibria(out: Path) -> list[str]:
    fns = functions_of(SYSTEM)
    rows, lines = [], ["## 2. Equilibria with backlash", "",
                       "The equilibria are the segment {φ = 0, |Δ| ≤ r0, φ̇ = Δ̇ = 0}: with the belt slack no force reaches "
                       "the cart, and outside the slack zone the affine fields of eq. (6) vanish only at its borders "
                       "Δ = ±r0 (the constant terms of the backlash spring shift the equilibrium onto the border).", "",
                       "| (P, D) | interior (free zone) eigenvalues | the equilibria |", "|---|---|---|"]
    for P, D in EXAMPLES + [(0.5, 0.2), (1.0, 0.2)]:
        A, _ = fns.affine_parts("free")(SYSTEM.param_values(params(P, D)))
        lam = np.linalg.eigvals(A)
        stable = equilibria_attract(P, D)
        rows.append({"P": P, "D": D, "free_eigenvalues": " ".join(f"{v:.4g}" for v in lam), "border_stable": stable})
        lines.append(f"| ({P}, {D}) | {', '.join(f'{v:.4g}' for v in sorted(lam, key=lambda v: v.real))} | "
                     f"{'attract small perturbations' if stable else 'do not attract (the motion leaves for the cycle)'} |")
    pd.DataFrame(rows).to_csv(out / "equilibria.csv", index=False)
    return lines + ["", "Inside the slack zone the pendulum falls freely (the positive eigenvalue √(6g(M+m)/(l(4M+m)))), and "
                    "Δ is neutral (the zero eigenvalue): no equilibrium is Lyapunov stable. A small tilt makes the pendulum "
                    "fall until the motor has taken up the slack; that excursion is set by r0, not by the tilt. The "
                    "equilibria are 'stable' in the paper's sense where the motion then returns to one of them (the "
                    "table), and unstable where it leaves for the cycle.", ""]


# ------------------------------------------------------------------ 3. periodic orbits
def symmetric_cycle(P, D) -> orbits.Orbit:
    return orbits.find_orbit(SYSTEM, x0=[0.01, 0.0, 0.0, 0.0], mode="free", params=params(P, D))


def section_orbits(out: Path) -> list[str]:
    lines = ["## 3. Periodic orbits", "",
             "| (P, D) | signature | period [s] | durations [s] | multipliers (with saltation) | eq. (8) symmetry error |",
             "|---|---|---|---|---|---|"]
    rows = []
    for P, D in [(1.0, 0.2), (5.0, 0.5), (2.0, 1.0)]:
        try:
            o = symmetric_cycle(P, D)
        except orbits.OrbitsError as exc:
            lines.append(f"| ({P}, {D}) | none found: {exc} | | | | |")
            continue
        k = o.signature.modes.index("right")
        j = o.signature.modes.index("left")
        sym = float(np.max(np.abs(o.states[k] + o.states[j])))  # z at entry to one zone = −z at entry to the other
        mu = ", ".join(f"{abs(m):.6g}" for m in o.multipliers)
        rows.append({"P": P, "D": D, "period": o.period, "signature": str(o.signature),
                     "multipliers": mu, "symmetry_error": sym})
        lines.append(f"| ({P}, {D}) | {o.signature} | {o.period:.10g} | {' '.join(f'{d:.6g}' for d in o.durations)} | "
                     f"|μ| = {mu} | {sym:.1e} |")
        t, x = o.sample(600)
        fig, ax = plt.subplots(1, 2, figsize=(9, 3.6))
        ax[0].plot(x[:, 1] * 1e3, x[:, 3] * 1e3)
        ax[0].axvline(LAB["r0"] * 1e3, color="k", lw=0.6)
        ax[0].axvline(-LAB["r0"] * 1e3, color="k", lw=0.6)
        ax[0].set_xlabel("Δ [mm]")
        ax[0].set_ylabel("dΔ/dt [mm/s]")
        ax[1].plot(t, np.degrees(x[:, 0]))
        ax[1].set_xlabel("t [s]")
        ax[1].set_ylabel("φ [deg]")
        fig.suptitle(f"symmetric cycle, P = {P} N·m, D = {D} N·m·s (vertical lines: backlash borders)", fontsize=9)
        finish(fig, out / f"cycle_P{P:g}_D{D:g}.png")
    pd.DataFrame(rows).to_csv(out / "cycles.csv", index=False)
    lines += ["", "| (P, D) | asymmetric signature free[enter_right] → right[leave_right] (eq. 10), from small and large "
              "guesses | answer |", "|---|---|---|"]
    asym = []
    for P, D in [(1.0, 0.2), (5.0, 0.5), (0.3, 0.1)]:
        for amp in (1e-3, 1e-1):
            try:
                o = orbits.find_orbit(SYSTEM, [("free", "enter_right"), ("right", "leave_right")],
                                      x0=[amp, LAB["r0"], 3 * amp, 0.01 * amp], params=params(P, D))
                answer = f"found: period {o.period:.6g}, |μ| = {np.abs(o.multipliers).round(6).tolist()}"
            except orbits.OrbitsError as exc:
                answer = f"{type(exc).__name__}: {str(exc)[:150]}"
            lines.append(f"| ({P}, {D}) | guess amplitude {amp:g} | {answer} |")
            asym.append({"P": P, "D": D, "guess_amplitude": amp, "answer": answer})
    pd.DataFrame(asym).to_csv(out / "asymmetric.csv", index=False)
    lines += ["", "The symmetric cycle crosses both borders (eqs. 8–9): its state where it enters one spring zone is minus "
              "its state where it enters the other. One multiplier is 0: in the slack zone Δ does not act back on the "
              "motion, so a perturbation along Δ there is forgotten.", "",
              "The asymmetric orbit that touches one border (eq. 10) lives in the conewise linear neighbourhood of a border "
              "equilibrium, where the dynamics is homogeneous: if one such orbit exists, so does every multiple of it, with "
              "the same period. Orbits of this kind therefore exist only where the border equilibrium is neutrally stable "
              "(the curve where it loses stability, section 4), as a one-parameter family of every amplitude up to the "
              "other border — not as isolated cycles. This matches the paper's §3.2 finding that the unstable periodic "
              "solutions of the smoothed models shrink to zero amplitude as the smoothing is removed.", ""]
    return lines


# ------------------------------------------------------------------ 4. Fig. 2
def cycle_branch(P, D, parameter="P"):
    o = symmetric_cycle(P, D)
    bounds = (P0() * 1.0001, 20.0) if parameter == "P" else (0.001, 3.0)
    return orbits.continuation(o, parameter, bounds, period_limit=PERIOD_LIMIT, amplitude_growth=100.0, **QUIET)


def stability_loss(D, lo, hi, steps: int, scan: int = 6) -> float:
    """P where the equilibria stop attracting small perturbations: the first change from attracting to
    not on a scan of [lo, hi], refined by bisection on equilibria_attract."""
    grid = np.geomspace(lo, hi, scan)
    flags = [equilibria_attract(P, D) for P in grid]
    change = next((i for i in range(1, scan) if flags[i - 1] and not flags[i]), None)
    if change is None:
        return np.nan
    a, b = grid[change - 1], grid[change]
    for _ in range(steps):
        mid = 0.5 * (a + b)
        a, b = (mid, b) if equilibria_attract(mid, D) else (a, mid)
    return 0.5 * (a + b)


def at_value(orbit: orbits.Orbit, parameter: str, value: float) -> orbits.Orbit:
    """The cycle continued from ``orbit`` to ``parameter`` = value (the branch stops exactly at the bound)."""
    here = orbit.params[parameter]
    if np.isclose(here, value):
        return orbit
    lo, hi = sorted((here, value))
    b = orbits.continuation(orbit, parameter, (lo, hi), direction=1 if value > here else -1, **QUIET)
    last = min(b.points, key=lambda p: abs(p.value - value))
    if not np.isclose(last.value, value):
        raise orbits.OrbitNotFound(f"the cycle does not reach {parameter} = {value}: {b.stops}")
    return last.orbit(SYSTEM)


def section_fig2(out: Path, Ds, bisections: int, scan: int = 6) -> list[str]:
    base = symmetric_cycle(2.0, 0.6)
    rows = []
    for D in Ds:
        entry = {"D": D, "P_homoclinic": np.nan, "P_blowup": np.nan, "P_border_unstable": np.nan, "stops": ""}
        try:
            orbit = at_value(base, "D", D)
            b = orbits.continuation(orbit, "P", (P0() * 1.0001, 20.0), period_limit=PERIOD_LIMIT, amplitude_growth=100.0, **QUIET)
            for e in b.events:
                if e.kind == "homoclinic":
                    entry["P_homoclinic"] = e.value
                if e.kind == "amplitude_infinite":
                    entry["P_blowup"] = e.value
            entry["stops"] = "; ".join(b.stops.values())
        except orbits.OrbitsError as exc:
            entry["stops"] = f"no cycle at D = {D}: {exc}"
        hi = 2.0 if np.isnan(entry["P_homoclinic"]) else min(2.0, 3 * entry["P_homoclinic"])
        entry["P_border_unstable"] = stability_loss(D, P0() * 1.05, hi, bisections, scan)
        rows.append(entry)
    df = pd.DataFrame(rows).assign(P_resolution=(2.0 - P0()) / 2 ** bisections)
    df.to_csv(out / "fig2_curves.csv", index=False)
    fb = orbits.continuation(at_value(base, "D", 0.2), "P", (P0() * 1.0001, 20.0), period_limit=8.0,
                             amplitude_growth=100.0, **QUIET)
    fb.save(out / "branch_P_at_D0_2")
    db = orbits.continuation(base, "D", (0.001, 3.0), amplitude_growth=100.0, **QUIET)
    db.save(out / "branch_D_at_P2")
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2))
    fb.plot("period", ax=axes[0])
    axes[0].set_yscale("log")
    axes[0].set_xlabel("P [N·m] (D = 0.2 N·m·s)")
    axes[0].set_ylabel("period [s]")
    db.plot("amplitude_Delta", ax=axes[1])
    axes[1].set_yscale("log")
    axes[1].set_xlabel("D [N·m·s] (P = 2 N·m)")
    axes[1].set_ylabel("peak-to-peak Δ [m]")
    ax = axes[2]
    para = parabola()
    ax.plot(para["P"], para["D_low"], "k-", para["P"], para["D_high"], "k-", lw=1.2)
    ax.axvline(P0(), color="k", lw=1.2)
    ok = df.dropna(subset=["P_homoclinic"])
    ax.plot(ok["P_homoclinic"], ok["D"], "b:o", ms=3, label="stable cycle born (homoclinic, period → ∞)")
    ok = df.dropna(subset=["P_border_unstable"])
    ax.plot(ok["P_border_unstable"], ok["D"], "r--s", ms=3, label="equilibria lose stability")
    ok = df.dropna(subset=["P_blowup"])
    ax.plot(ok["P_blowup"], ok["D"], "k.", ms=4, label="cycle amplitude → ∞")
    ax.set_xscale("log")
    ax.set_xlim(0.8 * P0(), 1.2 * para["P"].max())
    ax.set_ylim(0, 1.1 * para["D_high"].max())
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("P [N·m]")
    ax.set_ylabel("D [N·m·s]")
    ax.legend(fontsize=7, loc="upper right")
    ax.text(0.2, 0.05, "only the\nequilibria", fontsize=7)
    ax.text(2.0, 1.2, "only the cycle", fontsize=7)
    ax.set_title("Fig. 2 re-done: linear boundaries (black) and the bifurcation curves", fontsize=8)
    finish(fig, out / "fig2.png")
    both = df.dropna(subset=["P_homoclinic", "P_border_unstable"])
    band = both["P_border_unstable"] - both["P_homoclinic"]
    resolution = (2.0 - P0()) / 2 ** bisections
    lines = ["## 4. Fig. 2 re-done", "",
             "| D [N·m·s] | P where the stable cycle is born (homoclinic) | P where the equilibria lose stability | "
             "P where the cycle grows without bound | how the P-branch ended |", "|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['D']:g} | {r['P_homoclinic']:.6g} | {r['P_border_unstable']:.4g} | {r['P_blowup']:.6g} | "
                     f"{r['stops'][:160]} |")
    return lines + ["", "Each row: the cycle found at (P, D) = (2, 0.6) is continued in D to the row's D, then in P both "
                    "ways. At low P its period grows without bound while P converges — the homoclinic birth of the paper's "
                    "dotted line, reached with sub-arc shooting (long slack-zone segments are split so that no flow map "
                    "amplifies by more than e³); at high P its amplitude grows without bound where the linear boundary is "
                    "reached. The equilibria's loss of stability is found by bisection on equilibria_attract (three small "
                    "perturbations; the bisection's resolution here is about "
                    f"{resolution:.1e} N·m).",
                    "",
                    "Beyond the paper: the two curves coincide. P(equilibria lose stability) − P(homoclinic) = " +
                    ", ".join(f"{v:+.1e}" for v in band) + " N·m over the rows above, within the bisection's resolution "
                    "except where noted. In the exact piecewise-linear model a small perturbation of the equilibria follows "
                    "the unstable manifold of the slack zone around the homoclinic loop: below the homoclinic point the "
                    "loop returns to the equilibria, above it the motion is captured by the cycle. So the band where the "
                    "paper found both the fixed points and the limit cycle stable (between its dotted and dashed lines, "
                    "computed with smoothed spring characteristics) shrinks to the homoclinic curve itself when the "
                    "backlash is exact: regions are 'only the equilibria' (P0 < P < P_h) and 'only the cycle' (P_h < P, "
                    "inside the linear domain).", ""]


def sections(out: Path, quick: bool) -> list[str]:
    return (section_linear(out, 40 if quick else 160) + section_equilibria(out) + section_orbits(out)
            + (section_fig2(out, [0.2], 2, scan=3) if quick else
               section_fig2(out, [0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0], 10))
            + section_smoothed(out, quick))


def claims(out: Path) -> list[tuple[str, str, str]]:
    """The paper's claims beside the tables the sections wrote."""
    chart = pd.read_csv(out / "linear_chart.csv")
    agree = int(((chart["max_re_eig"] < 0) == chart["routh_hurwitz_stable"]).sum())
    cycles = pd.read_csv(out / "cycles.csv").dropna(subset=["period"])
    largest = [max(float(v) for v in m.split(",")) for m in cycles["multipliers"]]
    fig2 = pd.read_csv(out / "fig2_curves.csv").dropna(subset=["P_homoclinic", "P_border_unstable"])
    band = (fig2["P_border_unstable"] - fig2["P_homoclinic"]).abs()
    within = bool((band <= fig2["P_resolution"]).all())
    span = fig2.dropna(subset=["P_blowup"])
    asym = pd.read_csv(out / "asymmetric.csv")
    collapsed = int(asym["answer"].str.contains("collapsed onto an equilibrium").sum())
    return [
        ("Without backlash the upright position is stable iff P > P0 (eq. 3) and H2 > 0: a domain bounded by a "
         "straight line and a parabola.",
         f"P0 = {P0():.7f} N·m (also from the symbolic Lagrangian, in the tests); Routh–Hurwitz agrees with the "
         f"eigenvalues at {agree} of {len(chart)} grid points",
         "confirmed" if agree == len(chart) else "confirmed away from the boundary (see section 1)"),
        ("A symmetric periodic solution crosses both borders of the backlash (eqs. 8–9); it is stable where all "
         "eigenvalues of Π have modulus < 1.",
         "; ".join(f"(P, D) = ({r['P']:g}, {r['D']:g}): period {r['period']:.10g} s, largest |μ| {m:.3g} (with saltation), "
                   f"symmetry error {r['symmetry_error']:.0e}" for (_, r), m in zip(cycles.iterrows(), largest)),
         "confirmed: solved exactly, stable" if largest and max(largest) < 1 else "see section 3"),
        ("Fix points are stable in a little domain near the straight line; the stable limit cycle appears at a "
         "homoclinic bifurcation (dotted line) and the fix points lose stability further right (dashed line), so both "
         "are stable in between (Fig. 2, smoothed spring characteristics).",
         "; ".join(f"D = {r['D']:g}: homoclinic P_h = {r['P_homoclinic']:.6f}, equilibria stop attracting at "
                   f"{r['P_border_unstable']:.4f} (± {r['P_resolution']:.1e})" for _, r in fig2.iterrows()),
         "not in the exact piecewise-linear model: the two curves coincide within the bisection's resolution, no "
         "bistable band" if within and len(fig2) else "the band is resolved: see section 4"),
        ("Stable periodic solutions are found in the majority of the stability domain.",
         "; ".join(f"D = {r['D']:g}: the stable cycle exists for {r['P_homoclinic']:.4g} < P < {r['P_blowup']:.4g} N·m"
                   for _, r in span.iterrows()),
         "confirmed: from the homoclinic curve to the linear boundary"),
        ("The unstable periodic solutions of the smoothed models shrink to zero amplitude: in the exact model the fix "
         "points are unstable and no unstable periodic solutions exist.",
         f"the asymmetric one-border signature (eq. 10) collapses onto the border equilibrium from {collapsed} of "
         f"{len(asym)} guesses (section 3); the conewise-linear neighbourhood makes such orbits a scale-invariant "
         "family, not isolated cycles",
         "confirmed" if collapsed == len(asym) else "see section 3: an asymmetric orbit was found"),
    ] + claims_smoothed(out)


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/kollar_stepan", [
        "# Kollár & Stépán: balancing through a belt with backlash (continuous time)", "",
        f"Model: `orbits.models.kollar_stepan` (derived equations; laboratory parameters {LAB}).", ""], sections,
        claims, "kollar_stepan", argv)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
