"""Kollár & Stépán, section 4: sampled-data balancing — the delayed stability chart and the chaos question.

    python -m orbits.studies.kollar_stepan_sampled [--quick] [--out out/kollar_stepan]

Writes PNG figures, CSV tables and a summary (summary_sampled.md) beside the continuous study's.
SI units; the laboratory parameters of ``orbits.models.kollar_stepan.LAB``; sampling period τ = 5 ms.

Sections: (1) the stability chart of the sampled controller with a one-step delay, ζ_{n+1} = Φ ζ_n
(eq. 15): eigenvalues of Φ on a grid against the exact boundary (Möbius transformation and
Routh–Hurwitz), over the continuous chart, and the critical delay; (2) with backlash, at the paper's
two example points: long exact iterations of the paper's piecewise-affine map (the belt zone frozen
over each sampling interval, eqs. 12–16) and of the exact sampled-data system (zone changes inside an
interval located as events), their attractors (Fig. 3), periodic points, and Lyapunov exponents with
uncertainties — the answer to the paper's question whether the motions are chaotic.
"""

from __future__ import annotations

import sys
from pathlib import Path

import casadi as ca
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy.optimize import brentq, minimize  # noqa: E402

import orbits  # noqa: E402
from orbits.maps import affine_input_form, delayed_feedback, zoh  # noqa: E402
from orbits.models.kollar_stepan import LAB, P0, kollar_stepan, linear_boundary  # noqa: E402
from orbits.studies.study_tools import finish, study_main  # noqa: E402

TAU = 0.005
EXAMPLES = [(0.2, 0.05), (5.0, 0.5)]
PLANT = kollar_stepan(control="input", name="ks_plant")
LINEAR = kollar_stepan(control="input", backlash=False, name="ks_plant_linear")


def delayed_matrix(P, D, tau=TAU) -> np.ndarray:
    A, b, f = affine_input_form(LINEAR, "linear", "Q")
    return delayed_feedback(*zoh(A, b, f, tau), [P, 0.0, D, 0.0])[0]


def spectral_radius(P, D, tau=TAU) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(delayed_matrix(P, D, tau)))))


# ------------------------------------------------------------------ 1. the delayed chart
def moebius_hurwitz(coeffs: np.ndarray) -> np.ndarray:
    """Stability margins of p (coefficients highest first) for the unit circle: with μ = (w + 1)/(w − 1),
    q(w) = (w − 1)^d p((w + 1)/(w − 1)) = Σ a_i (w + 1)^i (w − 1)^(d − i) has its roots in Re w < 0 exactly
    when those of p lie in |μ| < 1; by Routh–Hurwitz that holds iff every coefficient of q (sign-normalised)
    and every leading minor Δ_1 … Δ_(d−1) of its Hurwitz matrix is positive. Returns those numbers."""
    d = len(coeffs) - 1
    q = np.zeros(d + 1)
    for i, a in enumerate(coeffs[::-1]):  # a_i multiplies μ^i
        q += a * (np.poly1d([1.0, 1.0]) ** i * np.poly1d([1.0, -1.0]) ** (d - i)).coeffs[-(d + 1):]
    q = -q if q[0] < 0 else q
    H = np.array([[q[2 * c - r + 1] if 0 <= 2 * c - r + 1 <= d else 0.0 for c in range(d)] for r in range(d)])
    minors = [np.linalg.det(H[:j, :j]) for j in range(1, d)]
    return np.concatenate([q, minors])


def delayed_stable_exact(P, D, tau=TAU) -> bool:
    return bool(np.all(moebius_hurwitz(np.poly(delayed_matrix(P, D, tau))) > 0))


def boundary_P(D, tau=TAU, Pmax=40.0, samples: int = 300) -> list[float]:
    """The P where the delayed chart's boundary crosses the line D = const: the roots in P of the
    Möbius–Hurwitz margins (each a polynomial in P, since Φ's coefficients are affine in P), refined by Brent."""
    def margin(P):
        return float(np.min(moebius_hurwitz(np.poly(delayed_matrix(P, D, tau)))))
    grid = np.geomspace(P0() * 0.5, Pmax, samples)
    vals = np.array([margin(P) for P in grid])
    out = []
    for i in np.flatnonzero(np.sign(vals[:-1]) != np.sign(vals[1:])):
        out.append(brentq(margin, grid[i], grid[i + 1], xtol=1e-12))
    return out


def critical_delay() -> tuple[float, float, float]:
    """The largest τ at which some (P, D) still makes ρ(Φ) < 1, by bisection on min over (P, D) of ρ(Φ)."""
    def best(tau):
        starts = [(np.log(0.3), 0.05), (np.log(1.0), 0.2), (np.log(3.0), 0.5)]
        return min(minimize(lambda v: spectral_radius(np.exp(v[0]), v[1], tau), s, method="Nelder-Mead",
                            options={"xatol": 1e-6, "fatol": 1e-10}).fun for s in starts)
    lo, hi = TAU, TAU
    while best(hi) < 1.0:
        hi *= 2
    tau = brentq(lambda t: best(t) - 1.0, lo, hi, xtol=1e-6)
    return tau, best(TAU), best(tau)


def section_chart(out: Path, n: int) -> list[str]:
    Ps, Ds = np.geomspace(P0() * 0.8, 40.0, n), np.linspace(0.0, 3.0, n)
    grid = np.array([[spectral_radius(P, D) for P in Ps] for D in Ds])
    exact = np.array([[delayed_stable_exact(P, D) for P in Ps] for D in Ds])
    margin = np.abs(grid - 1.0) > 1e-9
    disagree = int(np.sum(((grid < 1.0) != exact) & margin))
    pd.DataFrame({"P": np.tile(Ps, n), "D": np.repeat(Ds, n), "spectral_radius": grid.ravel(),
                  "mobius_routh_hurwitz_stable": exact.ravel()}).to_csv(out / "delayed_chart.csv", index=False)
    rows = []
    for D in np.linspace(0.01, 3.0, max(6, n // 3)):
        for P in boundary_P(D, samples=100 if n < 60 else 300):
            rows.append({"D": D, "P": P})
    bnd = pd.DataFrame(rows)
    bnd.to_csv(out / "delayed_boundary.csv", index=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    ax.contourf(Ps, Ds, (grid < 1).astype(float), levels=[0.5, 1.5], colors=["#fde0c5"])
    if len(bnd):
        ax.plot(bnd["P"], bnd["D"], "r.", ms=3, label=f"delayed boundary, τ = {TAU * 1e3:g} ms (Möbius + Routh–Hurwitz)")
    cont = [(P, linear_boundary(P)) for P in Ps if linear_boundary(P)]
    ax.plot([c[0] for c in cont], [c[1][0] for c in cont], "k-", lw=1, label="continuous boundaries")
    ax.plot([c[0] for c in cont], [min(c[1][1], 3.0) for c in cont], "k-", lw=1)
    ax.axvline(P0(), color="k", lw=1)
    for P, D in EXAMPLES:
        ax.plot(P, D, "b*")
    ax.set_xscale("log")
    ax.set_ylim(0, 3.0)
    finish(fig, out / "delayed_chart.png", ax, "P [N·m]", "D [N·m·s]",
           "shaded: ρ(Φ) < 1 on the grid; stars: the paper's example points", legend=True, fontsize=8)
    tau_c, rho_now, _ = critical_delay()
    pd.DataFrame([{"tau": TAU, "tau_critical": tau_c, "best_spectral_radius": rho_now}]).to_csv(
        out / "critical_delay.csv", index=False)
    return ["## 1. The delayed stability chart", "",
            f"Φ of eq. (15) for τ = {TAU * 1e3:g} ms. Grid {n}×{n}: {disagree} points where ρ(Φ) < 1 disagrees with the "
            "exact Möbius–Routh–Hurwitz test away from |ρ − 1| ≤ 1e-9. Example points: " +
            ", ".join(f"(P, D) = ({P}, {D}): ρ(Φ) = {spectral_radius(P, D):.6f}" for P, D in EXAMPLES) + ".",
            f"Critical delay: the best (P, D) gives ρ(Φ) = {rho_now:.6f} at τ = {TAU * 1e3:g} ms, and no (P, D) stabilises "
            f"for τ > τ_c = {tau_c * 1e3:.4f} ms (bisection on min over (P, D) of ρ(Φ), Nelder–Mead from three starts).", ""]


# ------------------------------------------------------------------ 2. backlash: chaos?
def paper_map(P, D, tau=TAU) -> orbits.PiecewiseMap:
    """Eqs. (12)–(16) with backlash: the zone of Δ at the sampling instant fixes (A, f) for the whole interval."""
    pm = orbits.PiecewiseMap(("phi", "Delta", "dphi", "dDelta", "u"), name="kollar_stepan_map")
    z = ca.vertcat(*pm.states)
    Delta, r0 = pm.states.Delta, LAB["r0"]
    regions = {"left": [-r0 - Delta], "free": [r0 - Delta, Delta + r0], "right": [Delta - r0]}
    for zone, region in regions.items():
        A, b, f = affine_input_form(PLANT, zone, "Q")
        Phi, beta = delayed_feedback(*zoh(A, b, f, tau), [P, 0.0, D, 0.0])
        pm.add_piece(zone, ca.mtimes(ca.DM(Phi), z) + ca.DM(beta), region)
    return pm


def recurrence(X: np.ndarray, kmax: int) -> tuple[int, float]:
    """The shift k ≤ kmax with the smallest max |x_{n+k} − x_n| over the sample, and that distance."""
    d = [float(np.max(np.abs(X[k:] - X[:-k]))) for k in range(1, min(kmax, len(X) // 2) + 1)]
    k = int(np.argmin(d))
    return k + 1, d[k]


def section_chaos(out: Path, n_map: int, n_exact: int) -> list[str]:
    lines = ["## 2. With backlash: is the motion chaotic?", "",
             "| (P, D) | system | steps | largest Lyapunov exponent (per step, ±2σ) | next | attractor |",
             "|---|---|---|---|---|---|"]
    rows = []
    fig, axes = plt.subplots(2, 2, figsize=(10, 7))
    for col, (P, D) in enumerate(EXAMPLES):
        pm = paper_map(P, D)
        x0 = [0.001, 0.0, 0.0, 0.0, 0.0]
        tr = pm.iterate(x0, 20000)
        traj = pm.iterate(tr.x[-1], n_map)
        L = pm.lyapunov(traj.x[-1], n_map, transient=0)
        k, dist = recurrence(traj.x[-4000:], 3000)
        attractor = _describe(pm, traj.x[-1], k, dist, L)
        rows.append({"P": P, "D": D, "system": "paper's map", "steps": n_map, "lambda1": L.exponents[0],
                     "stderr1": L.stderr[0], "lambda2": L.exponents[1], "recurrence": k, "distance": dist})
        lines.append(f"| ({P}, {D}) | paper's piecewise-affine map | {n_map} | {L.exponents[0]:+.2e} ± {2 * L.stderr[0]:.1e} | "
                     f"{L.exponents[1]:+.2e} ± {2 * L.stderr[1]:.1e} | {attractor} |")
        axes[0, col].plot(np.degrees(traj.x[:, 0]), np.degrees(traj.x[:, 2]), ",", alpha=0.5)
        system = kollar_stepan(control="sampled", P=P, D=D, tau=TAU, name=f"ks_sampled_{col}")
        sm = orbits.StroboscopicMap(system, "tick")
        warm = sm.iterate([0.001, 0, 0, 0, 0, 0, 0], "free", 2000)
        exact = sm.iterate(warm.x[-1], warm.pieces[-1], n_exact)
        Le = sm.lyapunov(exact.x[-1], exact.pieces[-1], n_exact, transient=0)
        # the clock gives an exponent exactly 0 (its perturbation is carried unchanged): drop it
        keep = np.flatnonzero(~((np.abs(Le.exponents) < 1e-14) & (Le.stderr < 1e-14)))
        ke, de = recurrence(exact.x[-2000:, :6], 1000)
        size = float(np.ptp(exact.x[-2000:, 0]))
        rows.append({"P": P, "D": D, "system": "exact sampled-data", "steps": n_exact, "lambda1": Le.exponents[keep[0]],
                     "stderr1": Le.stderr[keep[0]], "lambda2": Le.exponents[keep[1]], "recurrence": ke, "distance": de})
        lines.append(f"| ({P}, {D}) | exact sampled-data system | {n_exact} | {Le.exponents[keep[0]]:+.2e} ± "
                     f"{2 * Le.stderr[keep[0]]:.1e} | {Le.exponents[keep[1]]:+.2e} ± {2 * Le.stderr[keep[1]]:.1e} | "
                     f"{_recurrence_text(ke, de, Le.exponents[keep[0]], Le.stderr[keep[0]], size)} |")
        axes[1, col].plot(np.degrees(exact.x[:, 0]), np.degrees(exact.x[:, 2]), ",", alpha=0.5)
        for r, name in enumerate(("paper's map (zone frozen per interval)", "exact sampled-data system")):
            axes[r, col].set_title(f"P = {P}, D = {D}: {name}", fontsize=8)
            axes[r, col].set_xlabel("φ [deg]")
            axes[r, col].set_ylabel("dφ/dt [deg/s]")
    pd.DataFrame(rows).to_csv(out / "lyapunov.csv", index=False)
    finish(fig, out / "fig3_attractors.png")
    lines += ["", "Exponents are per sampling step (divide by τ for per second); ±2σ from batch means over 20 blocks. "
              "For the exact system the clock's exponent (exactly 0) is left out. The attractor column gives the shortest "
              "recurrence of the last iterates and, where it closes, the periodic point solved exactly as a map cycle.",
              "",
              answer(pd.DataFrame(rows)), ""]
    return lines


NAMES = {"paper's map": "the paper's map", "exact sampled-data": "the exact sampled-data system"}
"""How the systems of lyapunov.csv are named in sentences."""


def upper_bound(at: pd.DataFrame) -> float:
    """The largest λ₁ + 2σ over the rows: no exponent above it is compatible with the runs.

    Parameters
    ----------
    at : rows of lyapunov.csv (columns ``lambda1``, ``stderr1``, per sampling step).

    Returns
    -------
    float
        max(λ₁ + 2σ) per step.
    """
    return float((at["lambda1"] + 2 * at["stderr1"]).max())


def answer(lyap: pd.DataFrame) -> str:
    """The paragraph answering the paper's question, worded for what the table shows and no more.

    Parameters
    ----------
    lyap : the rows of lyapunov.csv (``P``, ``D``, ``system``, ``steps``, ``lambda1``, ``stderr1``).

    Returns
    -------
    str
        "chaos is possible" where some λ₁ − 2σ > 0; otherwise "no positive exponent detected" with the steps
        of every run and the bound max(λ₁ + 2σ), and what that does not exclude.
    """
    positive = lyap[lyap["lambda1"] - 2 * lyap["stderr1"] > 0]
    runs = ", ".join(f"{NAMES.get(r['system'], r['system'])} at ({r['P']:g}, {r['D']:g}): {int(r['steps'])} steps"
                     for _, r in lyap.iterrows())
    if len(positive):
        return ("Answer to the paper's question. A positive largest exponent beyond 2σ is detected in " +
                ", ".join(f"{NAMES.get(r['system'], r['system'])} at ({r['P']:g}, {r['D']:g})"
                          for _, r in positive.iterrows()) +
                f" ({runs}): chaos is possible there.")
    return ("Answer to the paper's question, as far as these runs go. A chaotic attractor needs a positive largest "
            f"exponent; none is detected ({runs}): at both example points λ₁ lies below {upper_bound(lyap):.1e} per step "
            f"({upper_bound(lyap) / TAU:.2g} s⁻¹) at 2σ, for the paper's map and for the exact sampled-data system "
            "alike. That is what one expects of quasi-periodic motion (exponent 0, no recurrence) or of a long-period "
            "cycle (negative exponent, exact recurrence), which the attractor column shows where it closes; it does not "
            "exclude chaos with an exponent smaller than the bound, nor chaos on an attractor these starts do not reach.")


def _recurrence_text(k: int, dist: float, lam: float, err: float, size: float = np.inf) -> str:
    if size < 1e-6:
        return f"at rest: the motion has died out (peak-to-peak of φ over the last iterates {size:.1e} rad)"
    if dist < 1e-10:
        return f"period-{k} cycle (exact recurrence)"
    if lam + 2 * err < 0:
        return f"converging (closest return after {k} steps: {dist:.1e})"
    return f"no recurrence (closest return after {k} steps: {dist:.1e}); λ₁ consistent with 0, as for quasi-periodic motion"


def _describe(pm: orbits.PiecewiseMap, x, k: int, dist: float, L) -> str:
    if dist < 1e-10:
        try:
            cycle = pm.find_cycle(x, transient=0, max_period=k)
            return (f"periodic: a {cycle.period}-cycle, solved exactly (residual {cycle.residual:.0e}), "
                    f"max |μ| = {np.max(np.abs(cycle.multipliers)):.6f}, regions visited {sorted(set(cycle.regions))}")
        except orbits.OrbitsError as exc:
            return f"period-{k} recurrence; shooting failed: {str(exc)[:80]}"
    return _recurrence_text(k, dist, L.exponents[0], L.stderr[0])


def sections(out: Path, quick: bool) -> list[str]:
    return section_chart(out, 30 if quick else 120) + section_chaos(out, 20000 if quick else 200000,
                                                                    3000 if quick else 100000)


def claims(out: Path) -> list[tuple[str, str, str]]:
    """The paper's claims beside the tables the sections wrote."""
    chart = pd.read_csv(out / "delayed_chart.csv")
    away = (chart["spectral_radius"] - 1.0).abs() > 1e-9
    agree = int((((chart["spectral_radius"] < 1) == chart["mobius_routh_hurwitz_stable"]) | ~away).sum())
    crit = pd.read_csv(out / "critical_delay.csv").iloc[0]
    lyap = pd.read_csv(out / "lyapunov.csv")

    def exponents(P, D):
        at = lyap[(lyap["P"] == P) & (lyap["D"] == D)]
        return at, "; ".join(f"{r['system']}: λ₁ = {r['lambda1']:+.1e} ± {2 * r['stderr1']:.1e} per step over "
                             f"{int(r['steps'])} steps" for _, r in at.iterrows())

    rows = [
        ("Neglecting backlash the sampled system ζ_{n+1} = Φ ζ_n is stable iff all |eig Φ| < 1, decided by the Möbius "
         "transformation and Routh–Hurwitz (the thick line of Fig. 2, τ = 5 ms).",
         f"the Möbius–Routh–Hurwitz test agrees with ρ(Φ) < 1 at {agree} of {len(chart)} grid points",
         "confirmed" if agree == len(chart) else "disagreements: see section 1"),
        ("The stability domain shrinks as the delay grows; above a critical delay balancing is impossible.",
         f"τ_c = {crit['tau_critical'] * 1e3:.4f} ms for these parameters (at τ = {crit['tau'] * 1e3:g} ms the best gains "
         f"give ρ(Φ) = {crit['best_spectral_radius']:.6f})",
         "confirmed, and τ_c computed"),
    ]
    for (P, D), kind in zip(EXAMPLES, ("Fig. 3(a)", "Fig. 3(b)")):
        at, text = exponents(P, D)
        positive = bool((at["lambda1"] - 2 * at["stderr1"] > 0).any())
        steps = " and ".join(f"{int(r['steps'])} steps of {NAMES.get(r['system'], r['system'])}" for _, r in at.iterrows())
        rows.append((f"{kind}, P = {P} N·m, D = {D} N·m·s: with backlash and sampling the motion looks chaotic "
                     "(the paper leaves open whether this is numerical).", text,
                     "chaos possible: a positive exponent beyond 2σ" if positive else
                     f"no positive exponent detected over {steps}: λ₁ < {upper_bound(at):.1e} per step at 2σ "
                     "(consistent with quasi-periodic or long-period motion; chaos with a smaller exponent is not "
                     "excluded)"))
    return rows


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/kollar_stepan", [
        "# Kollár & Stépán: sampled-data balancing with backlash", "",
        f"Model: `orbits.models.kollar_stepan` with control='input' (the plant for the discretisation) and "
        f"control='sampled' (the exact sampled-data system); τ = {TAU * 1e3:g} ms; parameters {LAB}.", ""],
        sections, claims, "kollar_stepan_sampled", argv, summary="summary_sampled.md")


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
