"""Section 5 of the Kollár–Stépán study: what the paper did instead — AUTO on smoothed spring characteristics.

The backlash spring of eq. (4) is replaced by R_w(Δ) = s w [softplus((Δ − r0)/w) − softplus((−Δ − r0)/w)]
(:mod:`orbits.models.kollar_stepan_smooth`) for a sequence of widths w, at D = 0.2 N·m·s:

- the smoothed model's only equilibrium z = 0 and its Hopf point P_hopf(w), where the largest real part
  of the eigenvalues of ∂f/∂z(0) crosses zero (Brent's method on a P-scan); its Jacobian is that of the
  linear model with the stiffness s replaced by R_w'(0) = 2 s σ(−r0/w);
- which side of the Hopf point the cycle lies on (a guess x = ε Re(v e^{iωt}) from the critical
  eigenvector v, solved by shooting just right and just left of P_hopf);
- at P = 1 N·m (right of the exact model's homoclinic curve P_h ≈ 0.722 N·m): the cycle of the smoothed
  model, continued in w from 0.01 r0 (where the exact model's cycle is the guess) until it ends, its
  amplitude, period and multipliers, and what the equilibrium does beyond (an implicit-Runge–Kutta run
  from a point of the large cycle).

Imported by ``studies/kollar_stepan.py`` (section 5 of its summary).
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402
from scipy.optimize import brentq  # noqa: E402
from study_tools import finish  # noqa: E402

import orbits  # noqa: E402
from orbits.models.kollar_stepan import LAB, P0, kollar_stepan  # noqa: E402
from orbits.models.kollar_stepan_smooth import SIGNATURE, kollar_stepan_smooth  # noqa: E402

R0 = LAB["r0"]
D_FIXED, P_FIXED = 0.2, 1.0
P_H_DOCUMENTED = 0.722
"""The exact model's homoclinic point at D = 0.2 (section 4), used when its fig2_curves.csv is not in ``out``."""
WIDTHS = {True: (0.01, 0.03, 0.2, 0.5), False: (0.01, 0.02, 0.03, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4,
                                                     0.5, 0.7, 1.0)}
"""The widths w/r0 of the table (quick, full)."""
NEWTON = orbits.Shooting(method="newton")
HOPF_GAPS = (3e-2, 1e-2, 3e-3, 1e-3, 3e-4)
"""Relative distances 1 − w/w* below the Hopf width: the continuation stops at the first, the others are
solved from the critical eigenvector (the amplitude's square-root law is fitted on them)."""
COLLAPSED = 1e-6 * R0
"""A peak-to-peak Δ below this is the equilibrium (which solves the shooting equations for any duration)."""
SMOOTH = kollar_stepan_smooth()


def params(P: float, D: float, w: float) -> dict[str, float]:
    return {"P": float(P), "D": float(D), "width": float(w)}


_JAC = ca.Function("jac_smooth", [SMOOTH.x, SMOOTH.p], [ca.jacobian(SMOOTH.mode("smooth").rhs, SMOOTH.x)])


def origin_eigen(P: float, D: float, w: float) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and eigenvectors of ∂f/∂z at the equilibrium z = 0."""
    return np.linalg.eig(np.array(_JAC(np.zeros(4), SMOOTH.param_values(params(P, D, w)))))


def max_re(P: float, D: float, w: float) -> float:
    return float(np.max(origin_eigen(P, D, w)[0].real))


def hopf_point(w: float, D: float = D_FIXED, P_max: float = 50.0, scan: int = 80) -> float:
    """The P where z = 0 loses stability as P grows (its stable interval is (P0, P_hopf)): the first
    change from max Re λ < 0 to > 0 on a geometric scan above P0, refined by Brent's method; NaN if
    z = 0 is unstable all along (the slack-zone stiffness R_w'(0) is too small for the PD gains)."""
    grid = np.geomspace(P0() * (1 + 1e-6), P_max, scan)
    values = [max_re(P, D, w) for P in grid]
    for a, b, fa, fb in zip(grid[:-1], grid[1:], values[:-1], values[1:]):
        if fa < 0 <= fb:
            return brentq(lambda P: max_re(P, D, w), a, b, xtol=1e-13)
    return np.nan


def hopf_width(P: float = P_FIXED, D: float = D_FIXED) -> float:
    """The width w* at which z = 0 changes stability at fixed (P, D): max Re λ(w*) = 0 (stable above)."""
    return brentq(lambda w: max_re(P, D, w), 0.05 * R0, 2.0 * R0, xtol=1e-16)


def eigen_guess_cycle(P: float, w: float, distance: float, solver: orbits.Shooting | None = None) -> orbits.Orbit | None:
    """The cycle at (P, w) from the guess z(t) = ε Re(v e^{iωt}), λ = α + iω the eigenvalue of z = 0 with
    the largest imaginary part and v its eigenvector scaled so that φ(t) = ε sin ωt (the guess starts on
    the section φ = 0, rising). ``distance`` is the relative distance from the Hopf point: the amplitude
    grows like its square root and, as measured here, like w^1.4, so ε = 5.4e-3 (w/r0)^1.4 √(distance/4e-3),
    and three times that if the first fails. None when the solution collapses onto z = 0 or does not converge."""
    lam, V = origin_eigen(P, D_FIXED, w)
    k = int(np.argmax(lam.imag))
    v = V[:, k] * (-1j) / V[0, k]
    eps = 5.4e-3 * (w / R0) ** 1.4 * np.sqrt(distance / 4e-3)
    for scale in (1.0, 3.0):
        try:
            return orbits.find_orbit(SMOOTH, SIGNATURE, states=[(scale * eps * v).real],
                                     durations=[2 * np.pi / lam[k].imag], params=params(P, D_FIXED, w), solver=solver)
        except orbits.OrbitsError:
            continue
    return None


def hopf_cycle(w: float, P_hopf: float, side: int, offset: float = 4e-3) -> orbits.Orbit | None:
    """The cycle just right (side = +1) or left (−1) of the Hopf point, P = P_hopf (1 + side·offset).
    Left of it z = 0 is stable and shooting from the small guess finds a cycle only if the Hopf point
    is subcritical; there plain Newton is used (IPOPT would wander to negative durations, where the
    stiff backward integration fails noisily)."""
    return eigen_guess_cycle(P_hopf * (1 + side * offset), w, offset, solver=NEWTON if side < 0 else None)


def section_state(orbit: orbits.Orbit, n: int = 4000) -> np.ndarray:
    """The state where the orbit crosses φ = 0 upwards (Brent's method on its dense evaluation)."""
    t, x = orbit.sample(n)
    i = int(np.flatnonzero((x[:-1, 0] < 0) & (x[1:, 0] >= 0))[0])
    return orbit(brentq(lambda s: orbit(s)[0], t[i], t[i + 1], xtol=1e-15))


def measures(orbit: orbits.Orbit, n: int = 1500) -> dict[str, float]:
    """Peak-to-peak Δ and φ, how far |Δ| goes past the backlash border, period and largest |μ|."""
    _, x = orbit.sample(n)
    mu = np.abs(orbit.multipliers)
    return {"amplitude_Delta": float(np.ptp(x[:, 1])), "amplitude_phi": float(np.ptp(x[:, 0])),
            "penetration": float(np.max(np.abs(x[:, 1])) - R0), "period": orbit.period,
            "max_abs_multiplier": float(mu.max()), "stable": bool(mu.max() < 1)}


def decay_ratio(w: float, x0: np.ndarray, P: float = P_FIXED, D: float = D_FIXED) -> float:
    """max |z| over the last third of a Radau run from x0 over the max over its first third (SciPy, with
    the CasADi Jacobian: an independent integrator for the stiff smoothed system, whose motor damping gives
    λ ≈ −2.7e3 s⁻¹). The run lasts 25/|α| s (at least 30 s), α the slowest decay rate of z = 0, so a
    return to z = 0 gives a ratio below about e^{−8}; a cycle in between would keep it near 1."""
    p = SMOOTH.param_values(params(P, D, w))
    t_end = max(30.0, 25.0 / abs(max_re(P, D, w)))
    f = ca.Function("f", [SMOOTH.x, SMOOTH.p], [SMOOTH.mode("smooth").rhs])
    sol = solve_ivp(lambda t, x: np.array(f(x, p)).ravel(), (0.0, t_end), x0, method="Radau", rtol=1e-9, atol=1e-12,
                    jac=lambda t, x: np.array(_JAC(x, p)))
    size = np.max(np.abs(sol.y), axis=0)
    return float(size[sol.t > 2 * t_end / 3].max() / size[sol.t < t_end / 3].max())


def power_fit(x, y) -> tuple[float, float]:
    """(k, c) of the least-squares line log y = k log x + log c."""
    k, logc = np.polyfit(np.log(x), np.log(y), 1)
    return float(k), float(np.exp(logc))


def reference_P_h(out: Path) -> tuple[float, str]:
    """The exact model's homoclinic point at D = 0.2: from section 4's table if it is in ``out``."""
    path = out / "fig2_curves.csv"
    if path.exists():
        df = pd.read_csv(path)
        row = df[np.isclose(df["D"], D_FIXED)].dropna(subset=["P_homoclinic"])
        if len(row):
            return float(row["P_homoclinic"].iloc[0]), "section 4"
    return P_H_DOCUMENTED, "the value section 4 computes; its table is not in this folder"


def fits(cycles: pd.DataFrame, branch: pd.DataFrame) -> dict[str, float]:
    """The two scalings read from the tables.

    Near the exact limit (w ≤ 0.03 r0): |T(w) − T_exact| ∝ w^k_T and |Δ_pp(w) − Δ_pp,exact| ∝ w^k_A.
    Near the end of the branch (w → w*): Δ_pp ∝ (w* − w)^k_H (k_H = ½ at a non-degenerate Hopf point)."""
    exact = cycles[cycles["model"] == "exact"].iloc[0]
    near = cycles[(cycles["model"] == "smoothed") & (cycles["width_over_r0"] <= 0.03)].dropna(subset=["period"])
    out = {"k_period": np.nan, "k_amplitude": np.nan, "k_hopf": np.nan, "w_star_over_r0": float(cycles["w_star_over_r0"].iloc[0])}
    if len(near) >= 2:
        out["k_period"] = power_fit(near["width_over_r0"], (near["period"] - exact["period"]).abs())[0]
        out["k_amplitude"] = power_fit(near["width_over_r0"], (near["amplitude_Delta"] - exact["amplitude_Delta"]).abs())[0]
    w_star = out["w_star_over_r0"]
    small = branch[branch["source"] == "Hopf guess"]
    if len(small) >= 2:
        out["k_hopf"] = power_fit(w_star - small["width_over_r0"], small["amplitude_Delta"])[0]
    return out


def _dense_branch(start: orbits.Orbit, w_star: float, quick: bool) -> tuple[orbits.Branch, pd.DataFrame]:
    """Continuation in w at P = 1 from ``start`` (w = 0.01 r0) up to just below w*, with amplitudes from
    dense evaluation of each point's orbit (the branch's own amplitude uses few samples)."""
    b = orbits.continuation(start, "width", (0.5 * start.params["width"], w_star * (1 - HOPF_GAPS[0])), direction=1,
                            tol=1e-10, ds_max=0.2 if quick else 0.05, progress=False)
    rows = [{"source": "continuation", "width_over_r0": p.value / R0, **measures(p.orbit(SMOOTH), 400)} for p in b.points]
    rows = [r for r in rows if r["amplitude_Delta"] > COLLAPSED]
    # the last stretch to the Hopf point from its own small-amplitude guesses: there the cycle and the
    # equilibrium (a solution of the shooting equations for any duration) are too close for the corrector
    for gap in HOPF_GAPS[1:]:
        o = eigen_guess_cycle(P_FIXED, w_star * (1 - gap), gap)
        if o is not None:
            rows.append({"source": "Hopf guess", "width_over_r0": w_star * (1 - gap) / R0, **measures(o, 400)})
    return b, pd.DataFrame(rows)


def section_smoothed(out: Path, quick: bool) -> list[str]:
    """Section 5 (see the module docstring): writes smoothed_cycles.csv, smoothed_branch.csv, smoothed.png."""
    P_h, P_h_source = reference_P_h(out)
    exact = orbits.find_orbit(kollar_stepan(), x0=[0.01, 0.0, 0.0, 0.0], mode="free", params={"P": P_FIXED, "D": D_FIXED})
    w_star = hopf_width()
    start = orbits.find_orbit(SMOOTH, SIGNATURE, states=[section_state(exact)], durations=[exact.period],
                              params=params(P_FIXED, D_FIXED, 0.01 * R0))
    branch, branch_df = _dense_branch(start, w_star, quick)
    branch_df.to_csv(out / "smoothed_branch.csv", index=False)
    big = start.states[0]  # on the section: a point of the large cycle
    rows = [{"model": "exact", "width": 0.0, "width_over_r0": 0.0, "P_hopf": np.nan, "hopf": "", "P": P_FIXED,
             "origin_max_re": np.nan, "w_star_over_r0": w_star / R0, "cycle": "found", "residual": exact.residual,
             "origin_after_large_start": np.nan, **measures(exact)}]
    orbits_for_plot = {0.0: exact}
    for f in WIDTHS[quick]:
        w = f * R0
        Ph = hopf_point(w)
        hopf = "none: z = 0 unstable for all P > P0"
        if np.isfinite(Ph):
            right, left = hopf_cycle(w, Ph, +1), hopf_cycle(w, Ph, -1)
            if left is None:
                hopf = ("supercritical: stable cycle for P > P_hopf" if right is not None and right.is_stable
                        else "no small cycle found on either side")
            else:
                hopf = f"subcritical: cycle for P < P_hopf, largest |μ| = {np.abs(left.multipliers).max():.4g}"
        row = {"model": "smoothed", "width": w, "width_over_r0": f, "P_hopf": Ph, "hopf": hopf, "P": P_FIXED,
               "origin_max_re": max_re(P_FIXED, D_FIXED, w), "w_star_over_r0": w_star / R0, "cycle": "none",
               "residual": np.nan, "origin_after_large_start": np.nan}
        if w < w_star:
            # Newton at w from the two branch points nearest to it (in log w)
            alive = [p for p in branch.points if np.max(p.amplitude[1]) > COLLAPSED]
            for nearest in sorted(alive, key=lambda p: abs(np.log(p.value / w)))[:2]:
                try:
                    o = orbits.find_orbit(SMOOTH, SIGNATURE, states=nearest.states, durations=nearest.durations,
                                          params=params(P_FIXED, D_FIXED, w), solver=NEWTON)
                except orbits.OrbitsError as exc:
                    row["cycle"] = f"not found: {str(exc)[:80]}"
                    continue
                row.update(cycle="found", residual=o.residual, **measures(o))
                orbits_for_plot[f] = o
                break
        else:
            # z = 0 is stable here: does the motion from a point of the large cycle come back to it?
            row["origin_after_large_start"] = decay_ratio(w, big)
        rows.append(row)
    df = pd.DataFrame(rows)
    df.to_csv(out / "smoothed_cycles.csv", index=False)
    fit = fits(df, branch_df)
    _figure(out, df, branch_df, orbits_for_plot, P_h, fit)
    crossings = {"P_h": hopf_width(P_h), "P0": hopf_width(P0() * (1 + 1e-3)),
                 "fall": max_re(P_FIXED, D_FIXED, min(WIDTHS[quick]) * R0)}
    return _lines(df, fit, P_h, P_h_source, branch, crossings)


def _figure(out: Path, df: pd.DataFrame, branch_df: pd.DataFrame, cycles: dict, P_h: float, fit: dict) -> None:
    fig, axes = plt.subplots(2, 2, figsize=(11, 8))
    ax = axes.ravel()
    sm = df[df["model"] == "smoothed"]
    exact = df[df["model"] == "exact"].iloc[0]
    w_star = fit["w_star_over_r0"]
    ax[0].plot(sm["width_over_r0"], sm["P_hopf"], "bo-", ms=4, label="Hopf point of z = 0 (stable for P0 < P < P_hopf)")
    ax[0].axhline(P_h, color="r", ls="--", lw=1, label=f"exact model: homoclinic P_h = {P_h:.4g}")
    ax[0].axhline(P0(), color="k", lw=1, label=f"P0 = {P0():.4g}")
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    ax[0].legend(fontsize=7)
    finish_axes(ax[0], "smoothing width w / r0", "P [N·m]  (D = 0.2 N·m·s)", "where the smoothed equilibrium is stable")
    cont = branch_df[branch_df["source"] == "continuation"]
    near = branch_df[branch_df["source"] == "Hopf guess"]
    found = sm[sm["cycle"] == "found"]
    ax[1].loglog(cont["width_over_r0"], cont["amplitude_Delta"] * 1e3, "b-", label="smoothed cycle (continued in w)")
    ax[1].loglog(near["width_over_r0"], near["amplitude_Delta"] * 1e3, "bx", label="from the Hopf eigenvector")
    ax[1].loglog(found["width_over_r0"], found["amplitude_Delta"] * 1e3, "bo", ms=4, label="table rows")
    ax[1].axhline(exact["amplitude_Delta"] * 1e3, color="k", ls=":", label="exact piecewise-linear cycle")
    ax[1].axvline(w_star, color="g", ls="--", lw=1, label=f"Hopf of z = 0 at w* = {w_star:.4g} r0")
    ax[1].legend(fontsize=7)
    finish_axes(ax[1], "smoothing width w / r0", "peak-to-peak Δ [mm]", f"the cycle at P = {P_FIXED} N·m (all stable)")
    gap = 1 - branch_df["width_over_r0"] / w_star
    ax[2].loglog(gap, branch_df["amplitude_Delta"] * 1e3, "bo", ms=3, label="smoothed cycle")
    g = np.geomspace(gap[gap > 0].min(), 1.0, 20)
    if np.isfinite(fit["k_hopf"]):
        ref = branch_df.loc[gap.idxmin(), "amplitude_Delta"] * 1e3 / gap.min() ** fit["k_hopf"]
        ax[2].loglog(g, ref * g ** fit["k_hopf"], "r--", lw=1, label=f"fit near w*: slope {fit['k_hopf']:.3f}")
    ax[2].legend(fontsize=7)
    finish_axes(ax[2], "1 − w / w*", "peak-to-peak Δ [mm]", "the amplitude vanishes at the Hopf point w* (coarser smoothing)")
    for f, o in sorted(cycles.items()):
        _, x = o.sample(800)
        ax[3].plot(x[:, 1] * 1e3, x[:, 3] * 1e3, "k-" if f == 0 else "-", lw=1.4 if f == 0 else 0.9,
                   label="exact" if f == 0 else f"w = {f:g} r0")
    for s in (-1, 1):
        ax[3].axvline(s * R0 * 1e3, color="0.6", lw=0.6)
    ax[3].legend(fontsize=7)
    finish_axes(ax[3], "Δ [mm]", "dΔ/dt [mm/s]", f"cycles at P = {P_FIXED} N·m (grey: backlash borders)")
    finish(fig, out / "smoothed.png")


def finish_axes(ax, xlabel: str, ylabel: str, title: str) -> None:
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=8)


def _lines(df: pd.DataFrame, fit: dict, P_h: float, P_h_source: str, branch: orbits.Branch,
           crossings: dict[str, float]) -> list[str]:
    exact = df[df["model"] == "exact"].iloc[0]
    lines = ["## 5. What the paper did instead: smoothed springs", "",
             "The spring of eq. (4) smoothed with width w: R_w(Δ) = s w [softplus((Δ − r0)/w) − softplus((−Δ − r0)/w)] "
             "(`orbits.models.kollar_stepan_smooth`; R_w → R_s uniformly, error ≤ s w log 2). The segment of equilibria "
             "becomes the single equilibrium z = 0, whose belt stiffness is R_w'(0) = 2 s σ(−r0/w) ≈ 2 s e^{−r0/w}: its "
             "Jacobian is the linear model's with s → R_w'(0). D = 0.2 N·m·s throughout; cycles on the section φ = 0 "
             "(rising), integrated by CVODES.", "",
             f"| w / r0 | P_hopf(w) [N·m] | Hopf | max Re λ(z = 0) at P = {P_FIXED} | cycle at P = {P_FIXED} | "
             "peak-to-peak Δ [mm] | peak-to-peak φ [mrad] | max |Δ| − r0 [µm] | period [s] | largest |μ| |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        if r["model"] == "exact":
            lines.append(f"| 0 (exact) | — (equilibria segment) | — | — | exact, residual {r['residual']:.0e} | "
                         f"{r['amplitude_Delta'] * 1e3:.5g} | {r['amplitude_phi'] * 1e3:.5g} | {r['penetration'] * 1e6:.4g} | "
                         f"{r['period']:.6g} | {r['max_abs_multiplier']:.3g} |")
            continue
        cyc = (f"found, residual {r['residual']:.0e}" if r["cycle"] == "found" else
               f"none; from the large cycle's state |z| decays by {r['origin_after_large_start']:.0e}"
               if np.isfinite(r["origin_after_large_start"]) else r["cycle"])
        nums = ([f"{r['amplitude_Delta'] * 1e3:.5g}", f"{r['amplitude_phi'] * 1e3:.5g}", f"{r['penetration'] * 1e6:.4g}",
                 f"{r['period']:.6g}", f"{r['max_abs_multiplier']:.3g}"] if r["cycle"] == "found" else [""] * 5)
        lines.append(f"| {r['width_over_r0']:g} | {r['P_hopf']:.6g} | {r['hopf']} | {r['origin_max_re']:+.4g} | {cyc} | "
                     + " | ".join(nums) + " |")
    ends = "; ".join(f"{k}: {v}" for k, v in branch.stops.items())
    finest = df[(df["model"] == "smoothed") & (df["cycle"] == "found")].sort_values("width_over_r0").iloc[0]
    return lines + [
        "",
        f"What we find, and how it differs from the paper's account. (i) No unstable cycle: every Hopf point of z = 0 is "
        f"supercritical — the cycle lies on the side where z = 0 is unstable (P > P_hopf) and is stable; a guess on the "
        f"other side collapses onto z = 0; and where z = 0 is stable at P = {P_FIXED}, a Radau run started on the large "
        "cycle returns to z = 0 (last column of 'cycle'). The reason: R_w' is smallest at Δ = 0 and grows with |Δ|, and the "
        "linear model's stable range in P grows with the stiffness (P_hopf ∝ R_w'(0)), so a larger oscillation sees a "
        "stiffer belt and is more stable — a hardening, supercritical Hopf. (ii) P_hopf(w) does not tend to the exact "
        f"model's P_h = {P_h:.4g} N·m ({P_h_source}): it falls like R_w'(0) ∝ e^{{−r0/w}}, passes P_h at "
        f"w = {crossings['P_h'] / R0:.4g} r0 and "
        f"P0 at w = {crossings['P0'] / R0:.4g} r0; for smaller w the smoothed equilibrium is unstable for every P (at "
        f"w = {min(df['width_over_r0'][df['model'] == 'smoothed']):g} r0 a saddle with the free-fall eigenvalue "
        f"{crossings['fall']:+.4g} s⁻¹), while the exact equilibria attract for P0 < P < P_h (section 4). (iii) The "
        f"cycle at P = {P_FIXED} is continued in w from 0.01 r0 ({ends}); its amplitude does shrink to zero — but as the "
        f"smoothing gets coarser, at the Hopf point w* = {fit['w_star_over_r0']:.5g} r0 where P_hopf(w*) = {P_FIXED}, with "
        f"peak-to-peak Δ ∝ (w* − w)^{fit['k_hopf']:.3g} (½ at a Hopf point). As w → 0 it tends to the exact cycle "
        f"(period {exact['period']:.6g} s, Δ_pp = {exact['amplitude_Delta'] * 1e3:.5g} mm): |T(w) − T| ∝ "
        f"w^{fit['k_period']:.3g} and |Δ_pp(w) − Δ_pp| ∝ w^{fit['k_amplitude']:.3g} over w ≤ 0.03 r0 — slowly: at "
        f"w = {finest['width_over_r0']:g} r0 the period is still {100 * abs(finest['period'] / exact['period'] - 1):.2g} % "
        "off. The exact piecewise-linear computation needs none of this.", ""]


def claims_smoothed(out: Path) -> list[tuple[str, str, str]]:
    """The paper's §3.2 statement beside what smoothed_cycles.csv and smoothed_branch.csv hold."""
    df = pd.read_csv(out / "smoothed_cycles.csv")
    branch = pd.read_csv(out / "smoothed_branch.csv")
    fit = fits(df, branch)
    sm = df[df["model"] == "smoothed"]
    with_hopf = sm.dropna(subset=["P_hopf"])
    supercritical = int(with_hopf["hopf"].str.startswith("supercritical").sum())
    found = sm[sm["cycle"] == "found"]
    unstable = int((~found["stable"].astype(bool)).sum())
    back = sm.dropna(subset=["origin_after_large_start"])
    returned = int((back["origin_after_large_start"] < 1e-3).sum())
    P_h, _ = reference_P_h(out)
    no_unstable = unstable == 0 and supercritical == len(with_hopf) and returned == len(back)
    exact = df[df["model"] == "exact"].iloc[0]
    finest = found.sort_values("width_over_r0").iloc[0]
    shrinks_to_zero_at_zero_width = bool(finest["amplitude_Delta"] < 0.5 * exact["amplitude_Delta"])
    # convergence needs a Hopf point at every small width, the finest one close to P_h
    finest_width = sm.sort_values("width_over_r0").iloc[0]
    hopf_to_Ph = bool(np.isfinite(finest_width["P_hopf"]) and abs(finest_width["P_hopf"] - P_h) < 0.05 * P_h)
    return [
        ("With one of the approximate spring characteristics, unstable periodic solutions appeared to the right of the "
         "smashed line while the fixed points were stable; their amplitude decreased as the approximation became more "
         "accurate (§3.2).",
         f"softplus smoothing, D = {D_FIXED}: {len(with_hopf)} of {len(sm)} widths have a Hopf point "
         f"(P_hopf = {', '.join(f'{v:.4g}' for v in with_hopf['P_hopf'])} N·m at w/r0 = "
         f"{', '.join(f'{v:g}' for v in with_hopf['width_over_r0'])}), {supercritical} supercritical; {len(found)} cycles "
         f"at P = {P_FIXED}, {unstable} unstable; where z = 0 is stable a start on the large cycle returns to it in "
         f"{returned} of {len(back)} runs",
         "not reproduced with this smoothing: no unstable cycle exists (hardening stiffness, supercritical Hopf)"
         if no_unstable else "unstable cycles found: see section 5"),
        ("The amplitude of the periodic solution tends to zero as the approximation becomes exact.",
         f"at P = {P_FIXED} the smoothed cycle tends to the exact cycle as w → 0 (|Δ_pp(w) − Δ_pp| ∝ w^{fit['k_amplitude']:.3g}, "
         f"|T(w) − T| ∝ w^{fit['k_period']:.3g}); its amplitude goes to zero only as w grows to w* = "
         f"{fit['w_star_over_r0']:.4g} r0 (Δ_pp ∝ (w* − w)^{fit['k_hopf']:.3g})",
         "confirmed" if shrinks_to_zero_at_zero_width else
         "not reproduced: the amplitude shrinks to zero as the smoothing gets coarser, not finer"),
        ("The fixed points lose stability at the smashed line (from the smoothed models).",
         f"P_hopf(w) of the smoothed equilibrium against the exact model's P_h = {P_h:.4g} N·m: "
         + ", ".join(f"w = {r['width_over_r0']:g} r0: {r['P_hopf']:.4g}" for _, r in with_hopf.iterrows())
         + f"; no Hopf point (z = 0 always unstable) for w ≤ {sm[sm['P_hopf'].isna()]['width_over_r0'].max():g} r0",
         "P_hopf(w) → P_h as w → 0" if hopf_to_Ph else
         "no convergence: P_hopf(w) ∝ R_w'(0) ∝ e^{−r0/w} falls through P_h and below P0; a smoothing artefact"),
    ]
