"""Kollár & Stépán: an inverted pendulum balanced through a belt with backlash (continuous time).

    python -m orbits.studies.kollar_stepan [--quick] [--out out/kollar_stepan]

Writes PNG figures, CSV tables and summary.md. SI units; the laboratory parameter set
``orbits.models.kollar_stepan.LAB`` (derived equations, chosen parameters: see the model's docstring).

Sections: (1) the linear stability chart in (P, D): the exact Routh–Hurwitz boundaries against an
eigenvalue grid; (2) the equilibria with backlash, their slack-zone and contact (engaged-belt)
eigenvalues; (3) the symmetric periodic orbit (both borders, eqs. 8–9) and the asymmetric one (one
border, eq. 10), with multipliers with saltation (eq. 11); (4) Fig. 2 re-done: continuation in P and
D, the homoclinic birth of the stable cycle, the upper end of its branch (amplitude → ∞ at the linear
stability boundary, computed independently), and P_c, where the slowest contact eigenvalue turns
complex; (4c) basin fractions from censuses near a border equilibrium: the equilibria and the cycle
both attract open sets for P_h < P < P_c; (5) what the paper did instead: smoothed spring
characteristics for a sequence of widths (``kollar_stepan_smoothed.py``).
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
from scipy.optimize import brentq  # noqa: E402

import orbits  # noqa: E402
from orbits.models.kollar_stepan import LAB, P0, hurwitz_stable, kollar_stepan, linear_boundary, zone_of  # noqa: E402
from orbits.studies.kollar_stepan_smoothed import claims_smoothed, section_smoothed  # noqa: E402
from orbits.studies.study_tools import finish, study_main  # noqa: E402

SYSTEM = kollar_stepan()
LINEAR = kollar_stepan(backlash=False, name="kollar_stepan_linear")
EXAMPLES = [(0.2, 0.05), (5.0, 0.5)]
BORDER = np.array([0.0, LAB["r0"], 0.0, 0.0])
"""z*: the right border equilibrium (the left one is −z*; the model is odd in z)."""
QUIET = dict(progress=False)
PERIOD_LIMIT = 30.0
"""The homoclinic end of a P-branch: the period passes 30× its value at P = 2 (12–25 s). At D = 0.1 the
branch creeps towards P_h with ever smaller steps from a period of about 15 s on, so a larger limit spends
thousands of points there; at D = 0.2 and 0.5 the limits 30 and 200 give the same P_h to all digits."""


def params(P, D):
    return {"P": float(P), "D": float(D)}


def contact_matrix(P, D) -> np.ndarray:
    """A of the system without backlash, ż = A z: also the engaged-belt dynamics about a border equilibrium."""
    A, _ = LINEAR.affine_parts("linear", params(P, D))
    return np.asarray(A)


def max_real_eig(P, D) -> float:
    return float(np.max(np.linalg.eigvals(contact_matrix(P, D)).real))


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
def contact_eigenvalues(P, D) -> np.ndarray:
    """Eigenvalues of the engaged-belt (contact) dynamics, ż = A (z ∓ z*) in the zones |Δ| ≥ r0: those of the
    system without backlash, sorted by decreasing real part."""
    lam = np.linalg.eigvals(contact_matrix(P, D))
    return lam[np.argsort(-lam.real, kind="stable")]


def leading_gap(P, D) -> float:
    """max Re of the real contact eigenvalues minus max Re of the complex ones (+∞ if none is complex):
    positive while the slowest contact eigenvalue is real, zero where a complex pair overtakes it."""
    lam = contact_eigenvalues(P, D)
    real = np.abs(lam.imag) <= 1e-9 * np.abs(lam)
    if not real.any():
        return -np.inf
    return float(lam[real].real.max() - (lam[~real].real.max() if (~real).any() else -np.inf))


def slow_direction(P, D) -> tuple[float, np.ndarray]:
    """The slowest real contact eigenvalue and its eigenvector, scaled to a unit Δ component."""
    lam, V = np.linalg.eig(contact_matrix(P, D))
    real = np.flatnonzero(np.abs(lam.imag) <= 1e-9 * np.abs(lam))
    k = real[np.argmax(lam[real].real)]
    return float(lam[k].real), np.real(V[:, k] / V[1, k])


CONE = "slowest eigenvalue real: an open cone of motions converges to the border equilibrium"
NO_CONE = "slowest eigenvalues complex: motions near the border oscillate across it"


def section_equilibria(out: Path) -> list[str]:
    rows, lines = [], ["## 2. Equilibria with backlash", "",
                       "The equilibria are the segment {φ = 0, |Δ| ≤ r0, φ̇ = Δ̇ = 0}: with the belt slack no force reaches "
                       "the cart, and outside the slack zone the affine fields of eq. (6) vanish only at its borders "
                       "Δ = ±r0 (the constant terms of the backlash spring shift the equilibrium onto the border).", "",
                       "| (P, D) | slack-zone eigenvalues | contact-zone eigenvalues (belt engaged) | from the contact side |",
                       "|---|---|---|---|"]
    for P, D in EXAMPLES + [(0.5, 0.2), (1.0, 0.2)]:
        A, _ = SYSTEM.affine_parts("free", params(P, D))
        lam = np.linalg.eigvals(A)
        contact = contact_eigenvalues(P, D)
        cone = leading_gap(P, D) > 0
        rows.append({"P": P, "D": D, "free_eigenvalues": " ".join(f"{v:.4g}" for v in lam),
                     "contact_eigenvalues": " ".join(f"{v:.6g}" for v in contact), "leading_contact_real": cone})
        lines.append(f"| ({P}, {D}) | {', '.join(f'{v:.4g}' for v in sorted(lam, key=lambda v: v.real))} | "
                     f"{', '.join(f'{v:.4g}' for v in contact)} | "
                     f"{CONE if cone else NO_CONE} |")
    pd.DataFrame(rows).to_csv(out / "equilibria.csv", index=False)
    return lines + ["", "Inside the slack zone the pendulum falls freely (the positive eigenvalue √(6g(M+m)/(l(4M+m)))), and "
                    "Δ is neutral (the zero eigenvalue): no equilibrium is Lyapunov stable, and a small tilt makes the "
                    "pendulum fall until the motor has taken up the slack. On the contact side of a border equilibrium "
                    "z* = (0, ±r0, 0, 0) the motion is ż = A (z − z*), A the matrix of the system without backlash. When "
                    "A's slowest eigenvalue is real, a motion started near z* + δ v (v its eigenvector, Δ-component of the "
                    "sign of the contact side) decays along v without ever reaching the border: the border equilibria "
                    "attract an open cone, though not a neighbourhood. When a complex pair is slowest, Δ ∓ r0 oscillates "
                    "about zero, every such motion crosses into the slack zone, and the cone is gone. Section 4c measures "
                    "what starts near z* do, with a census.", ""]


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
END_GROWTH = 1e4
"""The upper end of a P-branch is followed until the cycle's amplitude is this multiple of its first."""
PLOT_PERIOD = 8.0
"""Panel (a) shows the branch up to this period: beyond about 9 s the slack-zone segments amplify rounding by
e^{3.97 T/2} and the computed multipliers (steady at 1.742e-3 up to there at D = 0.2) turn to noise."""
END_DS_MAX = 50.0
"""Largest arclength step on the way to the upper end (the amplitude grows by about one step per point)."""


def linear_end(D, lo: float) -> tuple[float, float]:
    """The linear stability boundary P_lin > lo at this D, computed twice.

    Parameters
    ----------
    D : the derivative gain [N·m·s].
    lo : a gain inside the linear stability domain [N·m]; the first loss of stability above it is returned.

    Returns
    -------
    (P_eig, P_rh) : Brent's method on the largest real part of the eigenvalues of the system without backlash,
        and on the Routh–Hurwitz margin min(D − D_low(P), D_high(P) − D) of :func:`linear_boundary`.
    """
    grid = np.geomspace(lo, 1e4, 400)
    re = np.array([max_real_eig(P, D) for P in grid])
    i = int(np.flatnonzero((re[:-1] < 0) & (re[1:] >= 0))[0])
    by_eig = brentq(lambda P: max_real_eig(P, D), grid[i], grid[i + 1], xtol=1e-13, rtol=1e-15)

    def margin(P):
        b = linear_boundary(P)
        return -1.0 if b is None else min(D - b[0], b[1] - D)
    by_rh = brentq(margin, grid[i], grid[i + 1], xtol=1e-13, rtol=1e-15)
    return by_eig, by_rh


def contact_complex_P(D) -> float:
    """P_c: where the slowest contact eigenvalue stops being real (a complex pair overtakes it in real part).

    Parameters
    ----------
    D : the derivative gain [N·m·s].

    Returns
    -------
    float
        Brent's method on :func:`leading_gap` from its first sign change on a scan from P0 to the linear
        boundary; NaN if it has none.
    """
    hi = linear_end(D, P0() * (1 + 1e-6))[0]
    grid = np.geomspace(P0() * (1 + 1e-6), hi, 200)
    g = np.array([leading_gap(P, D) for P in grid])
    change = np.flatnonzero((g[:-1] > 0) & (g[1:] <= 0))
    if not change.size:
        return np.nan
    i = int(change[0])
    return brentq(lambda P: leading_gap(P, D), grid[i], grid[i + 1], xtol=1e-13, rtol=1e-15)


def delta_amplitude(point: orbits.BranchPoint) -> float:
    """Peak-to-peak Δ of a branch point over the slack width 2 r0."""
    return float(point.amplitude[SYSTEM.states.index("Delta")]) / (2 * LAB["r0"])


def leading_multiplier(point: orbits.BranchPoint) -> float:
    return float(np.max(np.abs(point.multipliers)))


def follow_to_end(orbit: orbits.Orbit, P_lin: float) -> tuple[orbits.Branch, dict]:
    """Continue the cycle in increasing P until its amplitude is :data:`END_GROWTH` × the first, and name the end.

    On the last points (amplitude a = Δ_pp / 2r0 above a third of the largest reached) P, the leading
    multiplier μ and the period T are fitted as quadratics in 1/a; their values at 1/a = 0 are the end of the
    branch as the amplitude grows without bound, to be compared with the linear boundary P_lin, μ = 1 and the
    period 2π/ω of the linear system's imaginary pair there.

    Parameters
    ----------
    orbit : a cycle of the study's system.
    P_lin : the linear stability boundary at the orbit's D (the branch's upper bound is 2 P_lin).

    Returns
    -------
    (branch, info) : the branch, and a dict with the extrapolated ``P_end``, ``mu_end``, ``T_end``, the linear
        ``T_linear`` = 2π/ω, the last point's ``P_last``, ``a_last``, ``mu_last``, the scalings ``gap_times_a``
        = (P_lin − P) a and ``one_minus_mu_times_a`` there, ``points``, the largest leading multiplier on the
        branch (``mu_max_high``), the stop (``stop_high``) and whether it was the amplitude limit (``by_growth``).
    """
    branch = orbits.continuation(orbit, "P", (orbit.params["P"], 2 * P_lin), direction=1, ds_max=END_DS_MAX,
                                 amplitude_growth=END_GROWTH, period_limit=PERIOD_LIMIT, max_points=5000, **QUIET)
    pts = branch.points
    a = np.array([delta_amplitude(p) for p in pts])
    tail = a > a.max() / 3
    x = 1 / a[tail]
    fit = {name: float(np.polyfit(x, y[tail], 2)[-1]) for name, y in (
        ("P", np.array([p.value for p in pts])), ("mu", np.array([leading_multiplier(p) for p in pts])),
        ("T", np.array([p.period for p in pts])))}
    last = pts[-1]
    lam = np.linalg.eigvals(contact_matrix(P_lin, orbit.params["D"]))
    return branch, {"P_end": fit["P"], "mu_end": fit["mu"], "T_end": fit["T"], "T_linear": 2 * np.pi / lam.imag.max(),
                    "P_last": last.value, "a_last": a[-1], "a_first": a[0], "mu_last": leading_multiplier(last),
                    "gap_times_a": (P_lin - last.value) * a[-1], "one_minus_mu_times_a": (1 - leading_multiplier(last)) * a[-1],
                    "points": len(pts), "stop_high": str(branch.stops.get("forward", "")),
                    "mu_max_high": max(leading_multiplier(p) for p in pts),
                    "by_growth": any(e.kind == "amplitude_infinite" for e in branch.events)}


def homoclinic_end(orbit: orbits.Orbit) -> tuple[orbits.Branch, float, str]:
    """Continue the cycle in decreasing P to its homoclinic end.

    Parameters
    ----------
    orbit : a cycle of the study's system.

    Returns
    -------
    (branch, P_h, detail) : P_h from the branch's ``homoclinic`` event (its period passed :data:`PERIOD_LIMIT` ×
        the first, or grew several-fold while P stood still until the corrector failed) and that event's
        description; NaN and the stop reason when the branch ended otherwise.
    """
    branch = orbits.continuation(orbit, "P", (P0() * 1.0001, orbit.params["P"]), direction=-1,
                                 period_limit=PERIOD_LIMIT, **QUIET)
    event = next((e for e in branch.events if e.kind == "homoclinic"), None)
    if event is None:
        return branch, np.nan, f"no homoclinic end: {branch.stops.get('backward', '')}"
    return branch, event.value, event.detail


def at_value(orbit: orbits.Orbit, parameter: str, value: float) -> orbits.Orbit:
    """The cycle continued from ``orbit`` to ``parameter`` = value (the branch stops exactly at the bound)."""
    here = orbit.params[parameter]
    if np.isclose(here, value):
        return orbit
    lo, hi = sorted((here, value))
    b = orbits.continuation(orbit, parameter, (lo, hi), direction=1 if value > here else -1, **QUIET)
    last = min(b.points, key=lambda p: abs(p.value - value))
    if not np.isclose(last.value, value):
        raise orbits.OrbitNotFound(f"the continuation in {parameter} stopped before {parameter} = {value}: {b.stops}")
    return last.orbit(SYSTEM)


def _end_agreement(df: pd.DataFrame) -> str:
    """The sentence comparing the extrapolated upper ends with the independently computed linear boundary."""
    ok = df.dropna(subset=["P_end"])
    if not len(ok):
        return "No upper end was followed in this run."
    dev = float(((ok["P_end"] - ok["P_linear_rh"]).abs() / ok["P_linear_rh"]).max())
    mu = float((ok["mu_end"] - 1).abs().max())
    period = float(((ok["T_end"] - ok["T_linear"]).abs() / ok["T_linear"]).max())
    agree = float(((ok["P_linear_eig"] - ok["P_linear_rh"]).abs() / ok["P_linear_rh"]).max())
    rows = f"{len(ok)} row{'s' if len(ok) != 1 else ''}"
    return (f"Over the {rows} the extrapolated end lies within {dev:.1e} (relative) of the linear stability "
            "boundary P_lin, computed independently by Brent's method on the largest real part of the eigenvalues of "
            f"the system without backlash and on the Routh–Hurwitz margin (the two agree to {agree:.0e}); the leading "
            f"multiplier extrapolates to 1 within {mu:.1e} and the period to 2π/ω of the linear system's imaginary "
            f"pair at P_lin within {period:.1e}." + (
                " As a → ∞ the backlash is an ever smaller part of the motion and the cycle tends to the oscillation of "
                "the linear, engaged-belt dynamics, which can only persist where that dynamics is neutral: the branch "
                "ends at a Hopf point at infinity on the linear stability boundary, not where a solver or a limit "
                "stopped it." if dev < 1e-6 and mu < 1e-6 else
                " Where the two differ, the branch did not reach the boundary: see the stop in fig2_curves.csv."))


def row_orbit(base: orbits.Orbit, D, P_lin: float) -> tuple[orbits.Orbit, str]:
    """The cycle a row of section 4 starts from, and how it was found.

    Parameters
    ----------
    base : the cycle at (P, D) = (2, 0.6).
    D : the row's derivative gain.
    P_lin : the linear stability boundary at D.

    Returns
    -------
    (orbit, how) : ``base`` continued in D to the row's D; where that branch ends first (at P = 2 the cycle is
        born at a homoclinic point near D = 1.29), the cycle found by simulation at P = 0.3 P_lin instead.
    """
    try:
        return at_value(base, "D", D), "continued in D from (2, 0.6)"
    except orbits.OrbitsError:
        P = 0.3 * P_lin
        return symmetric_cycle(P, D), f"found by simulation at P = {P:.4g} (the D-branch at P = 2 ends before D = {D:g})"


def section_fig2(out: Path, Ds) -> tuple[list[str], dict]:
    """Section 4: per D, the cycle's P-branch to both ends, named; the contact eigenvalues' P_c; the figure's
    first four panels. Returns the summary lines and what section 4c draws on (the figure and the D = 0.2 ends)."""
    base = symmetric_cycle(2.0, 0.6)
    rows, ends = [], {}
    for D in Ds:
        entry = {"D": D, "P_homoclinic": np.nan, "P_complex": contact_complex_P(D), "P_end": np.nan, "stop_low": "",
                 "stop_high": "", "start": ""}
        entry["P_linear_eig"], entry["P_linear_rh"] = linear_end(D, P0() * (1 + 1e-6))
        try:
            orbit, entry["start"] = row_orbit(base, D, entry["P_linear_eig"])
        except orbits.OrbitsError as exc:
            entry["stop_low"] = entry["stop_high"] = f"not computed: no cycle found to start from at D = {D} ({exc})"
            rows.append(entry)
            continue
        try:
            low, entry["P_homoclinic"], entry["stop_low"] = homoclinic_end(orbit)
            entry["mu_max_low"] = max(leading_multiplier(p) for p in low.points if p.period <= PLOT_PERIOD)
        except orbits.OrbitsError as exc:
            low, entry["stop_low"] = None, f"continuation failed: {exc}"
        try:
            high, info = follow_to_end(orbit, entry["P_linear_eig"])
            entry.update(info)
        except orbits.OrbitsError as exc:
            high, entry["stop_high"] = None, f"continuation failed: {exc}"
        if low is not None and high is not None:
            ends[D] = (low, high)
        rows.append(entry)
    df = pd.DataFrame(rows)
    df.to_csv(out / "fig2_curves.csv", index=False)
    db = orbits.continuation(base, "D", (0.001, 3.0), amplitude_growth=100.0, **QUIET)
    db.save(out / "branch_D_at_P2")
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))
    if 0.2 in ends:
        ax, r = axes[0, 0], df[df["D"] == 0.2].iloc[0]
        for b in ends[0.2]:
            frame = b.frame[b.frame["period"] <= PLOT_PERIOD]
            ax.plot(frame["P"], frame["period"], "-", color="tab:blue")
        ax.axvline(r["P_homoclinic"], color="b", ls=":", lw=0.8, label=f"P_h = {r['P_homoclinic']:.6g} (period → ∞)")
        ax.axvline(r["P_linear_rh"], color="k", ls=":", lw=0.8, label=f"P_lin = {r['P_linear_rh']:.6g} (amplitude → ∞)")
        ax.legend(fontsize=7)
        ends[0.2][1].save(out / "branch_P_at_D0_2")
    axes[0, 0].set_yscale("log")
    axes[0, 0].set_xlabel("P [N·m] (D = 0.2 N·m·s)")
    axes[0, 0].set_ylabel("period [s]")
    axes[0, 0].set_title(f"(a) the cycle from its homoclinic birth to the linear boundary (periods ≤ {PLOT_PERIOD:g} s)",
                         fontsize=8)
    frame = db.frame[db.frame["period"] <= PLOT_PERIOD]
    axes[0, 1].plot(frame["D"], frame["amplitude_Delta"], "-", color="tab:blue")
    axes[0, 1].axvline(linear_boundary(2.0)[0], color="k", ls=":", lw=0.8,
                       label=f"D_low(P = 2) = {linear_boundary(2.0)[0]:.4g} (linear boundary)")
    for e in db.events:
        if e.kind == "homoclinic":
            axes[0, 1].axvline(e.value, color="b", ls=":", lw=0.8, label=f"D = {e.value:.6g} (homoclinic, period → ∞)")
    axes[0, 1].legend(fontsize=7)
    axes[0, 1].set_yscale("log")
    axes[0, 1].set_xlabel("D [N·m·s] (P = 2 N·m)")
    axes[0, 1].set_ylabel("peak-to-peak Δ [m]")
    axes[0, 1].set_title(f"(b) the cycle continued in D at P = 2 (periods ≤ {PLOT_PERIOD:g} s)", fontsize=8)
    ax = axes[0, 2]
    para = parabola()
    ax.plot(para["P"], para["D_low"], "k-", para["P"], para["D_high"], "k-", lw=1.2)
    ax.axvline(P0(), color="k", lw=1.2)
    ok = df.dropna(subset=["P_homoclinic"])
    ax.plot(ok["P_homoclinic"], ok["D"], "b:o", ms=3, label="stable cycle born (homoclinic, period → ∞)")
    Dc = np.geomspace(0.02, 2.5, 40 if len(Ds) > 1 else 12)
    ax.plot([contact_complex_P(D) for D in Dc], Dc, "r--", lw=1,
            label="equilibria lose their open basin (slowest contact eigenvalue turns complex)")
    ok = df.dropna(subset=["P_end"])
    ax.plot(ok["P_end"], ok["D"], "k.", ms=5, label="cycle amplitude → ∞ (end of the branch, extrapolated)")
    ax.set_xscale("log")
    ax.set_xlim(0.8 * P0(), 1.2 * para["P"].max())
    ax.set_ylim(0, 1.1 * para["D_high"].max())
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xlabel("P [N·m]")
    ax.set_ylabel("D [N·m·s]")
    ax.legend(fontsize=6, loc="upper right")
    ax.set_title("(c) Fig. 2 re-done: linear boundaries (black) and the bifurcation curves", fontsize=8)
    ax = axes[1, 0]
    for k, (D, (_, high)) in enumerate(ends.items()):
        colour = plt.cm.viridis(k / max(1, len(ends) - 1))
        r = df[df["D"] == D].iloc[0]
        a = np.array([delta_amplitude(p) for p in high.points])
        gap = r["P_linear_eig"] - np.array([p.value for p in high.points])
        mu = np.array([leading_multiplier(p) for p in high.points])
        keep = gap > 0
        ax.loglog(a[keep], gap[keep], "-", color=colour, label=f"D = {D:g}: P_lin − P (solid), 1 − |μ|max (dashed)")
        ax.loglog(a, 1 - mu, "--", color=colour)
    ax.set_xlabel("peak-to-peak Δ / slack width 2 r0")
    ax.set_title("(d) the upper end: P → P_lin (Routh–Hurwitz) and μ → 1 like 1/amplitude", fontsize=8)
    ax.legend(fontsize=6)
    lines = ["## 4. Fig. 2 re-done", "",
             "| D [N·m·s] | P_h: stable cycle born (homoclinic) | P_c: slowest contact eigenvalue turns complex | "
             "upper end of the cycle branch, extrapolated | linear stability boundary P_lin: eigenvalues, Routh–Hurwitz | "
             "last point: P, Δ_pp / 2r0, leading |μ| | period at the end, 2π/ω at P_lin | the low end |",
             "|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        lines.append(f"| {r['D']:g} | {r['P_homoclinic']:.7g} | {r['P_complex']:.7g} | {r['P_end']:.10g} | "
                     f"{r['P_linear_eig']:.10g}, {r['P_linear_rh']:.10g} | "
                     + (f"{r['P_last']:.8g}, {r['a_last']:.4g}, {r['mu_last']:.6f} | {r['T_end']:.10g}, "
                        f"{r['T_linear']:.10g} |" if np.isfinite(r["P_end"]) else " | |")
                     + f" {str(r['stop_low'])[:160]} |")
    return lines + ["", "Each row: the cycle found at (P, D) = (2, 0.6) is continued in D to the row's D (where that "
                    "D-branch ends first, at its homoclinic point near D = 1.29, the cycle is found by simulation at "
                    "P = 0.3 P_lin instead), then in P both ways. Downwards its period grows without bound while P "
                    "converges — the homoclinic birth of the paper's dotted line, reached with sub-arc shooting (long "
                    "slack-zone segments are split so that no "
                    "flow map amplifies by more than e³); the corrector fails there once the period has grown many-fold "
                    "while P stood still (the last column), and P_h is extrapolated from the period's growth. Upwards the "
                    "branch is followed (arclength steps up to "
                    f"{END_DS_MAX:g}) until its amplitude is {END_GROWTH:g} times the first — a chosen stop, not an end. "
                    "What the end is, is read off the last points: with a = Δ_pp / 2r0, P = P_lin − c/a, |μ|max = 1 − c'/a "
                    "and T = 2π/ω + c''/a to leading order (panel d; P, μ and T are fitted as quadratics in 1/a and "
                    "evaluated at 1/a = 0). " + _end_agreement(df) + " (The model is linearised in φ: the physical "
                    "pendulum leaves that range long before the end.)", ""], {"fig": fig, "axes": axes, "fig2": df}


# ------------------------------------------------------------------ 4c. bistability, by census
BASIN_SCALE = 0.01
"""δ / r0: the starts lie at distance δ from the border equilibrium, where the model is conewise linear about it
(homogeneous until a motion reaches the other border), so the fractions do not depend on δ."""
BASIN_SPREAD = 0.3
"""Half-widths of the box of starts, in units of δ |v_i| (v the slow contact eigenvector, unit Δ component)."""
CENSUS_HORIZON = 30.0
"""Horizon of each census simulation [s]: 60 periods of the slowest cycle met off the homoclinic point."""
QUICK_BASINS = [(2.0, 0.2, 32, 8), (5.0, 0.5, 32, 8), (3.0, 0.2, 16, 0), (0.6, 0.2, 16, 8)]
FULL_BASINS = ([(2.0, 0.2, 256, 32), (5.0, 0.5, 256, 32)]
               + [(P, 0.2, 64, 16) for P in (0.6, 1.0, 1.5, 1.9, 2.4, 3.0, 5.0)]
               + [(P, 0.5, 64, 16) for P in (1.0, 2.0, 4.0, 6.5, 8.0, 12.0)])
"""(P, D, starts near z*, slack-zone tilts) of the censuses."""
TILT = 1e-3
"""[rad] Largest tilt of the generic starts (at rest, anywhere in the middle 90 % of the slack)."""


def basin_box(P, D, n: int, seed: int = 0) -> orbits.Box:
    """The starts of a basin census: a Sobol box near the border equilibrium, on its contact side.

    Parameters
    ----------
    P, D : the gains.
    n : number of starts.
    seed : of the scrambled Sobol sequence.

    Returns
    -------
    orbits.Box
        Centred at z* + δ v with half-widths BASIN_SPREAD · δ |v_i|: z* = (0, r0, 0, 0) the right border
        equilibrium, v the eigenvector of the slowest real contact eigenvalue (unit Δ component, so the whole
        box lies on the contact side Δ > r0), δ = BASIN_SCALE · r0.
    """
    _, v = slow_direction(P, D)
    centre = BORDER + BASIN_SCALE * LAB["r0"] * v
    half = BASIN_SPREAD * BASIN_SCALE * LAB["r0"] * np.abs(v)
    return orbits.Box(tuple(centre - half), tuple(centre + half), n, seed)


def with_modes(box: orbits.Box) -> list[tuple[np.ndarray, str]]:
    """The box's starts as (state, belt zone) pairs (the model declares no mode regions)."""
    return [(x, zone_of(x[1])) for x in box.points()]


def border_of(state, starts: np.ndarray) -> int:
    """+1 or −1 when ``state`` (where a census run came to rest) is the border equilibrium ±z*, to 1e-4 of the
    starts' distance from z*; else 0."""
    tol = 1e-4 * np.max(np.abs(starts - BORDER))
    return next((sign for sign in (1, -1) if np.max(np.abs(state - sign * BORDER)) <= tol), 0)


def tilt_box(n: int) -> orbits.Box:
    """Generic small perturbations: ``n`` Sobol starts at rest in the slack zone, tilted by up to TILT rad."""
    return orbits.Box((-TILT, -0.9 * LAB["r0"], 0.0, 0.0), (TILT, 0.9 * LAB["r0"], 0.0, 0.0), n, seed=1)


def basin_census(P, D, n: int, n_tilt: int = 0) -> tuple[orbits.Census, orbits.Box, dict]:
    """A census from :func:`basin_box` (and :func:`tilt_box`) and its basin fractions.

    Parameters
    ----------
    P, D : the gains.
    n : number of starts in the box near z*.
    n_tilt : number of slack-zone tilts in the same census (generic starts).

    Returns
    -------
    (census, box, row) : the :class:`orbits.Census` (forward, reverse time, transient seeds, deflation; horizon
        :data:`CENSUS_HORIZON`; the box's starts first, then the tilts), the box, and the fractions of the box's
        starts grouped — ``to_border_equilibrium`` (either of ±z*, ``to_left_border`` of them at −z*),
        ``to_cycle`` (a stable cycle), ``other`` — those of the tilts (``tilt_to_cycle``,
        ``tilt_to_equilibrium``), and the cycles found.
    """
    box = basin_box(P, D, n)
    starts = with_modes(box) + (with_modes(tilt_box(n_tilt)) if n_tilt else [])
    c = orbits.census(SYSTEM, starts, params=params(P, D), t_max=CENSUS_HORIZON, progress=False)
    X = box.points()
    border = np.array([border_of(o.end, X) if o.kind == "equilibrium" else 0 for o in c.outcomes[:n]])
    to_cycle = np.array([o.kind == "cycle" and c.cycles[o.cycle].is_stable for o in c.outcomes[:n]])
    tilts = c.outcomes[n:]
    stable = [c.cycles[i] for i in c.attracting]
    row = {"P": P, "D": D, "n": n, "box": str(box), "to_border_equilibrium": float(np.mean(border != 0)),
           "to_left_border": float(np.mean(border == -1)), "to_cycle": float(np.mean(to_cycle)),
           "other": float(np.mean((border == 0) & ~to_cycle)),
           "other_kinds": ", ".join(sorted({o.label for o, b, y in zip(c.outcomes, border, to_cycle) if not (b or y)})),
           "n_tilt": n_tilt,
           "tilt_to_cycle": float(np.mean([o.kind == "cycle" for o in tilts])) if n_tilt else np.nan,
           "tilt_to_equilibrium": float(np.mean([o.kind == "equilibrium" for o in tilts])) if n_tilt else np.nan,
           "cycles": len(c.cycles), "unstable_cycles": len(c.cycles) - len(stable),
           "cycle_period": stable[0].period if stable else np.nan,
           "cycle_max_multiplier": float(np.max(np.abs(stable[0].multipliers))) if stable else np.nan,
           "leading_contact_real": leading_gap(P, D) > 0, "summary": c.summary()}
    return c, box, row


def eigen_coordinates(P, D, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(slow coefficient, modulus of the leading complex-pair coefficient) of X − z* in the contact eigenbasis, in δ."""
    lam, V = np.linalg.eig(contact_matrix(P, D))
    _, v = slow_direction(P, D)
    k_slow = int(np.argmin(np.abs(lam - slow_direction(P, D)[0])))
    pair = np.flatnonzero(np.abs(lam.imag) > 1e-9 * np.abs(lam))
    k_pair = int(pair[np.argmax(lam[pair].real)])
    C = np.linalg.solve(V / V[1, k_slow], (X - BORDER).T) / (BASIN_SCALE * LAB["r0"])
    return C[k_slow].real, 2 * np.abs(C[k_pair])


def section_bistability(out: Path, quick: bool, fig2: dict) -> list[str]:
    """Section 4c: basin fractions of the border equilibrium and the cycle from censuses near z*."""
    rows, shown = [], None
    for P, D, n, n_tilt in (QUICK_BASINS if quick else FULL_BASINS):
        c, box, row = basin_census(P, D, n, n_tilt)
        rows.append(row)
        if (P, D) == (2.0, 0.2):
            shown = (c, box)
    df = pd.DataFrame(rows)
    df.to_csv(out / "bistability.csv", index=False)
    free, free_lines = section_scale_free(out, quick)
    curves = fig2["fig2"]
    P_h = dict(zip(curves["D"], curves["P_homoclinic"]))
    P_c = {D: contact_complex_P(D) for D in df["D"].unique()}
    fig, axes = fig2["fig"], fig2["axes"]
    ax = axes[1, 1]
    for D, g in df.sort_values("P").groupby("D"):
        line, = ax.plot(g["P"] / P_c[D], g["to_border_equilibrium"], "o-", ms=4, label=f"to the border equilibrium, D = {D:g}")
        ax.plot(g["P"] / P_c[D], g["to_cycle"], "s:", ms=4, color=line.get_color(), label=f"to the cycle, D = {D:g}")
        if np.isfinite(P_h.get(D, np.nan)):
            ax.axvline(P_h[D] / P_c[D], color=line.get_color(), lw=0.8, ls="--")
    for D, g in free.groupby("D"):
        ax.plot(g["P_over_P_c"], g["converges"], "x", ms=7, mew=1.5, label=f"converge, followed scale-free, D = {D:g}")
    ax.axvline(1.0, color="k", lw=0.8)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xlabel("P / P_c (P_c: slowest contact eigenvalue turns complex; dashed: P_h / P_c)")
    ax.set_ylabel("fraction of the starts")
    ax.set_title(f"(e) census basin fractions from the box of starts near z* + δ v (spread {BASIN_SPREAD:g})", fontsize=8)
    ax.legend(fontsize=6)
    ax = axes[1, 2]
    if shown is not None:
        c, box = shown
        X = box.points()
        slow, pair = eigen_coordinates(2.0, 0.2, X)
        for label, colour in (("equilibrium", "tab:blue"), ("cycle", "tab:red")):
            sel = np.array([o.kind == label for o in c.outcomes[:len(X)]])
            ax.plot(slow[sel], pair[sel], "o", ms=3, color=colour, label=f"starts → {label}")
        ax.legend(fontsize=7)
    ax.set_xlabel("slow-eigenvector coefficient of z − z* [δ]")
    ax.set_ylabel("|leading complex-pair coefficient| [δ]")
    ax.set_title("(f) (P, D) = (2, 0.2): the starts in the contact eigenbasis", fontsize=8)
    finish(fig, out / "fig2.png")
    lines = ["### 4c. Two attractors: basin fractions by census", "",
             f"Starts: n Sobol points (orbits.Box, seed 0) in the box centred at z* + δ v with half-widths "
             f"{BASIN_SPREAD:g} δ |v_i|, z* = (0, r0, 0, 0) the right border equilibrium, v the slowest real contact "
             f"eigenvector (unit Δ component), δ = {BASIN_SCALE:g} r0: every start is on the contact side. Each start "
             f"is run by orbits.census (forward to t = {CENSUS_HORIZON:g} s, reverse time, transient near-recurrences, "
             "deflation), which solves every cycle it meets exactly. Near z* the model is conewise linear, so the "
             "fractions are those of any smaller δ. The same census also runs n_t generic starts: at rest in the "
             f"middle 90 % of the slack, tilted by |φ| ≤ {TILT:g} rad (orbits.Box, seed 1).", "",
             "| (P, D) | P_h, P_c | n | → a border equilibrium ±z* (of which −z*) | → stable cycle | other | "
             "n_t tilts: → cycle, → equilibria | cycles found (unstable) | stable cycle: period, max |μ| |",
             "|---|---|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        known = P_h.get(r["D"], np.nan)
        lines.append(f"| ({r['P']:g}, {r['D']:g}) | {f'{known:.4g}' if np.isfinite(known) else '—'}, {P_c[r['D']]:.4g} | "
                     f"{r['n']} | "
                     f"{r['to_border_equilibrium']:.3f} ({r['to_left_border']:.3f}) | {r['to_cycle']:.3f} | {r['other']:.3f} "
                     f"{('(' + r['other_kinds'] + ')') if r['other'] > 0 else ''} | "
                     + (f"{r['n_tilt']}: {r['tilt_to_cycle']:.3f}, {r['tilt_to_equilibrium']:.3f}" if r["n_tilt"] else "—")
                     + f" | {r['cycles']} ({r['unstable_cycles']}) | "
                     + (f"{r['cycle_period']:.6g} s, {r['cycle_max_multiplier']:.4g} |" if r["cycles"] else "— |"))
    return lines + free_lines + [_basin_reading(df, curves, free), ""]


def _ratios(free: pd.DataFrame) -> str:
    """'1.02, 1.05 (D = 0.2) and 1.05 (D = 0.5)': the P / P_c of a scale-free table, by D."""
    return " and ".join(f"{', '.join(f'{v:g}' for v in g['P_over_P_c'])} (D = {D:g})" for D, g in free.groupby("D"))


def _basin_reading(df: pd.DataFrame, curves: pd.DataFrame, free: pd.DataFrame) -> str:
    """Section 4c's paragraph: the verdict the table supports, how the two outcomes arise, what is not resolved."""
    P_c = df["D"].map(contact_complex_P)
    known = dict(zip(curves["D"], curves["P_homoclinic"]))
    missing = not all(np.isfinite(known.get(D, np.nan)) for D in df["D"])
    near = df[(df["P"] > P_c) & (df["P"] < 1.2 * P_c) & (df["to_border_equilibrium"] > 0)]
    above = free[free["P_over_P_c"] > 1]
    unresolved = (" Between P_c and 1.2 P_c some census starts are still reported at rest (" +
                  ", ".join(f"P = {r['P']:g} = {r['P'] / P_c[i]:.3g} P_c, D = {r['D']:g}: {r['to_border_equilibrium']:.2f}"
                            for i, r in near.iterrows()) +
                  "): there the oscillation outgrows the slow real mode only after the state has decayed by many orders "
                  "of magnitude, below what a simulation in z resolves relative to r0. Followed scale-free (the second "
                  "table), " + (f"none of the starts at P / P_c = {_ratios(above)} converges: those census fractions "
                                "are rounding, not basin." if len(above) and
                                (above["converges"] == 0).all() else "see the second table.") if len(near) else "")
    return (f"Reading of the tables: {band_verdict(df, curves, free)[1]}. Where the slowest contact eigenvalue is "
            "real, the starts close to the slow eigen-direction decay along it to the border equilibrium without "
            "touching the border (panel f: the split is a cone in the contact eigenbasis); the others cross into the "
            "slack zone, where the pendulum falls, and end on the stable cycle, as the slack-zone tilts do. Both basins "
            "are open sets — the paper's picture of fixed points and a limit cycle stable together between its dotted "
            "and dashed lines. Above P_c the slowest contact eigenvalues are complex, a motion near z* oscillates "
            "across the border, and the cone is gone; below P_h there is no cycle, and the tilts return to the "
            "equilibria." + unresolved + " Small tilts from the slack zone (the test this study used before, by "
            "bisection on three of them) follow the slack zone's unstable manifold around the homoclinic loop and "
            "leave for the cycle as soon as it exists: they miss the cone, which is why that test put the equilibria's "
            "loss of stability at P_h and reported no bistable band." + (
                " (— in the P_h column: not computed in this run.)" if missing else ""))


# ------------------------------------------------------------------ 4c. the same starts, followed scale-free
SCALE_FREE_DECAY = 80.0
"""Where the slowest contact eigenvalue λ_slow is real, a scale-free run lasts SCALE_FREE_DECAY / |λ_slow|: the
slow mode decays by e^{-80}, and a motion converges when its distance from z* falls below 1e-30 of the start's.
Above P_c it lasts SCALE_FREE_DECAY / g (g = Re λ_pair − λ_slow, the rate at which the oscillation outgrows the
real mode), at most SCALE_FREE_MAX seconds."""
SCALE_FREE_MAX = 60.0
SCALE_FREE_POINTS = {True: ((0.2, (0.9, 1.05, 1.2), 16),),
                     False: ((0.2, (0.8, 0.9, 0.95, 1.02, 1.05, 1.1, 1.2), 64), (0.5, (0.9, 1.05, 1.2), 64))}
"""(D, the P / P_c at which the starts are followed, n), quick and full."""


def scale_free_system() -> orbits.HybridSystem:
    """The model about its right border equilibrium in y = z − z*, homogeneous of degree one.

    Near z* the motion is ż = A (z − z*) with the belt engaged (y_Δ > 0) and ż = A_slack z = A_slack (z − z*) in the
    slack (y_Δ < 0; A_slack does not act on Δ): both linear in y, so the guard between them is y_Δ = 0 with no
    offset and a motion is followed down to any scale (in z, Δ − r0 is lost to rounding once it falls below
    ulp(r0) ≈ 2e-19 m). The event ``far`` (y_Δ = −2 r0) is where the motion meets the other border and leaves the
    homogeneous neighbourhood (mode ``away``, at rest).

    Returns
    -------
    orbits.HybridSystem
        States (phi, y_Delta, dphi, dDelta), the parameters of the study's system, modes ``contact``, ``slack``
        and ``away``.
    """
    out = orbits.HybridSystem(("phi", "y_Delta", "dphi", "dDelta"), LINEAR.param_dict(), name="kollar_stepan_scale_free")
    y = ca.vertcat(*out.states)
    for mode, (system, zone) in {"contact": (LINEAR, "linear"), "slack": (SYSTEM, "free")}.items():
        A = ca.substitute(system.modes[zone].A, system.p, out.p)
        out.add_mode(mode, ca.mtimes(A, y))
    out.add_mode("away", ca.DM.zeros(4))
    y_Delta = out.states.y_Delta
    out.add_event("release", y_Delta, -1)
    out.add_event("engage", y_Delta, +1)
    out.add_event("far", y_Delta + 2 * out.params.r0, -1)
    out.add_transition("contact", "release", "slack")
    out.add_transition("slack", "engage", "contact")
    out.add_transition("slack", "far", "away")
    return out


SCALE_FREE = scale_free_system()


def scale_free_fate(P, D, start) -> str:
    """What the motion from ``start`` (a state near z*) does when followed scale-free.

    Returns
    -------
    str
        ``"leaves"`` (it reaches the other border: out of the neighbourhood, towards the cycle), ``"converges"``
        (its distance from z* falls below 1e-30 of the start's within the horizon of :data:`SCALE_FREE_DECAY`),
        else ``"undecided"``.
    """
    y0 = np.asarray(start, float) - BORDER
    gap = leading_gap(P, D)
    horizon = SCALE_FREE_DECAY / abs(slow_direction(P, D)[0]) if gap > 0 else min(SCALE_FREE_MAX, SCALE_FREE_DECAY / -gap)
    sim = orbits.simulate(SCALE_FREE, y0, "contact" if y0[1] > 0 else "slack", horizon, params(P, D),
                          max_events=100_000, until=lambda c: c.event == "far")
    if sim.final_mode == "away":
        return "leaves"
    return "converges" if np.max(np.abs(sim.final_state)) < 1e-30 * np.max(np.abs(y0)) else "undecided"


def section_scale_free(out: Path, quick: bool) -> tuple[pd.DataFrame, list[str]]:
    """The starts of :func:`basin_box` followed scale-free (:func:`scale_free_system`) below, at and above P_c.

    Returns
    -------
    (table, lines) : the fractions (written to scale_free.csv) and the summary lines.
    """
    rows = []
    for D, ratios, n in SCALE_FREE_POINTS[quick]:
        P_c = contact_complex_P(D)
        for ratio in ratios:
            fates = [scale_free_fate(ratio * P_c, D, x) for x in basin_box(ratio * P_c, D, n).points()]
            rows.append({"D": D, "P_over_P_c": ratio, "P": ratio * P_c, "n": n,
                         **{k: fates.count(k) / n for k in ("converges", "leaves", "undecided")}})
    df = pd.DataFrame(rows)
    df.to_csv(out / "scale_free.csv", index=False)
    return df, ["", "The same boxes followed scale-free: the model about z* written in y = z − z* (`scale_free_system`: the "
            "engaged-belt field A y and the slack field A_slack y, guard y_Δ = 0), where a motion is resolved to any "
            "distance from z*, not only down to rounding relative to r0; a start converges when its distance falls "
            f"below 1e-30 of the start's within {SCALE_FREE_DECAY:g} / |λ_slow| seconds (below P_c; above it the run "
            f"lasts {SCALE_FREE_DECAY:g} / g, g the rate at which the oscillation outgrows the real mode, at most "
            f"{SCALE_FREE_MAX:g} s), and leaves when it reaches the other border.", "",
            "| D | P / P_c | P | n | converge to z* | leave (towards the cycle) | undecided |",
            "|---|---|---|---|---|---|---|"] + [
            f"| {r['D']:g} | {r['P_over_P_c']:g} | {r['P']:.5g} | {int(r['n'])} | {r['converges']:.3f} | {r['leaves']:.3f} | "
            f"{r['undecided']:.3f} |" for _, r in df.iterrows()] + [""]


def sections(out: Path, quick: bool) -> list[str]:
    head = section_linear(out, 40 if quick else 160) + section_equilibria(out) + section_orbits(out)
    fig2_lines, fig2 = section_fig2(out, [0.2] if quick else [0.1, 0.2, 0.35, 0.5, 0.75, 1.0, 1.5, 2.0])
    return head + fig2_lines + section_bistability(out, quick, fig2) + section_smoothed(out, quick)


def band_verdict(bist: pd.DataFrame, fig2: pd.DataFrame, free: pd.DataFrame | None = None) -> tuple[str, str]:
    """The Fig. 2 claim's (computed, verdict), from bistability.csv, fig2_curves.csv and scale_free.csv.

    Bistability is confirmed only where the censuses show it: every census point with P > P_h (where known), a
    real slowest contact eigenvalue and a cycle sends starts both to a border equilibrium and to the stable cycle
    (from the box near z* or from the tilts); no start of a census at P ≥ 1.2 P_c reaches the equilibria; and,
    where the scale-free table ``free`` is given, some starts converge below P_c and none above it.
    """
    P_h = dict(zip(fig2["D"], fig2["P_homoclinic"]))
    P_c = {D: contact_complex_P(D) for D in bist["D"].unique()}
    tilt = bist["tilt_to_cycle"].fillna(0) if "tilt_to_cycle" in bist else 0
    two = (bist["to_border_equilibrium"] > 0) & ((bist["to_cycle"] > 0) | (tilt > 0))
    inside = (bist["leading_contact_real"].astype(bool) & (bist["cycles"] > 0)
              & (bist["P"] > bist["D"].map(lambda D: P_h.get(D, -np.inf)).fillna(-np.inf)))
    above = bist[bist["P"] >= 1.2 * bist["D"].map(P_c)]
    both = bool(inside.any()) and bool(two[inside].all())
    none_above = bool((above["to_border_equilibrium"] == 0).all())

    def homoclinic(D):
        return f"P_h = {P_h[D]:.6f}" if np.isfinite(P_h.get(D, np.nan)) else "P_h not computed in this run"

    def tilts(r):
        n = r.get("n_tilt", 0)
        n = int(n) if np.isfinite(n) else 0
        return f"; {n} tilts: {r['tilt_to_cycle']:.2f} cycle" if n else ""
    where = "; ".join(f"D = {D:g}: {homoclinic(D)}, P_c = {P_c[D]:.6f}" for D in P_c)
    fractions = "; ".join(f"({r['P']:g}, {r['D']:g}) n = {int(r['n'])}: {r['to_border_equilibrium']:.2f} equilibria, "
                          f"{r['to_cycle']:.2f} cycle{tilts(r)}" for _, r in bist.iterrows())
    computed = (f"{where} (P_h homoclinic, P_c where the slowest contact eigenvalue turns complex). Census basin "
                f"fractions (to a border equilibrium, to the stable cycle) from n Sobol starts in the box centred at "
                f"z* + δ v, half-widths {BASIN_SPREAD:g} δ |v_i| (z* the border equilibrium, v the slow contact "
                f"eigenvector, δ = {BASIN_SCALE:g} r0), with slack-zone tilts |φ| ≤ {TILT:g} rad in the same census: "
                f"{fractions}")
    free_ok, free_text = True, ""
    if free is not None and len(free):
        below, over = free[free["P_over_P_c"] < 1], free[free["P_over_P_c"] > 1]
        free_ok = bool((below["converges"] > 0).all() and (over["converges"] == 0).all())
        free_text = ("; the same boxes followed scale-free (y = z − z*), fraction converging at P / P_c = " +
                     "; ".join(f"{', '.join(f'{r.P_over_P_c:g}: {r.converges:.2f}' for r in g.itertuples())} (D = {D:g})"
                               for D, g in free.groupby("D")))
    if both and none_above and free_ok:
        return computed + free_text, (
            "confirmed in the exact model: bistable for P_h < P < P_c — at every census point there the border "
            "equilibria and the stable cycle both attract open sets (basin fractions above); no census start reaches "
            "the equilibria at P ≥ 1.2 P_c" + (", and followed scale-free none converges above P_c" if free_text else ""))
    return computed + free_text, "not confirmed at every census point: see section 4c"


def end_verdict(fig2: pd.DataFrame) -> tuple[str, str]:
    """The existence claim's (computed, verdict), from fig2_curves.csv: where each branch really ends.

    The linear boundary is called the end only where the branch was stopped by the amplitude limit (not by a
    solver) and its extrapolated end agrees with P_lin to 1e-6 (relative) and its multiplier with 1 to 1e-6.
    """
    rows = fig2.dropna(subset=["P_homoclinic"])
    parts, at_boundary = [], []
    for _, r in rows.iterrows():
        if not np.isfinite(r["P_end"]):
            parts.append(f"D = {r['D']:g}: upper end not followed ({r['stop_high']})")
            at_boundary.append(False)
            continue
        parts.append(f"D = {r['D']:g}: the stable cycle exists for P_h = {r['P_homoclinic']:.6g} < P < P_lin = "
                     f"{r['P_linear_rh']:.10g} N·m (Routh–Hurwitz; eigenvalues {r['P_linear_eig']:.10g}); its branch, "
                     f"followed to Δ_pp = {r['a_last']:.3g} × 2r0 at P = {r['P_last']:.8g} (leading |μ| {r['mu_last']:.6f}), "
                     f"extrapolates to P = {r['P_end']:.10g} (|P_end − P_lin| = {abs(r['P_end'] - r['P_linear_rh']):.1e}), "
                     f"|μ| → {r['mu_end']:.9f}, period → {r['T_end']:.9g} s (2π/ω at P_lin: {r['T_linear']:.9g} s); "
                     f"largest |μ| on the branch {r.get('mu_max_high', np.nan):.6f} upwards, "
                     f"{r.get('mu_max_low', np.nan):.3g} downwards (periods ≤ {PLOT_PERIOD:g} s)")
        grown = bool(r.get("by_growth", False))
        if not grown:
            parts[-1] += f"; the branch stopped before its amplitude limit: {r['stop_high']}"
        at_boundary.append(grown and abs(r["P_end"] - r["P_linear_rh"]) <= 1e-6 * r["P_linear_rh"]
                           and abs(r["mu_end"] - 1) < 1e-6)
    verdict = ("confirmed: the cycle exists from the homoclinic curve all the way to the linear stability boundary, "
               "where its amplitude grows without bound and its leading multiplier tends to 1 (a Hopf point at infinity "
               "of the engaged-belt dynamics)" if at_boundary and all(at_boundary) else
               "the upper end is not the linear boundary at every D: see section 4")
    return "; ".join(parts), verdict


def claims(out: Path) -> list[tuple[str, str, str]]:
    """The paper's claims beside the tables the sections wrote."""
    chart = pd.read_csv(out / "linear_chart.csv")
    agree = int(((chart["max_re_eig"] < 0) == chart["routh_hurwitz_stable"]).sum())
    cycles = pd.read_csv(out / "cycles.csv").dropna(subset=["period"])
    largest = [max(float(v) for v in m.split(",")) for m in cycles["multipliers"]]
    fig2 = pd.read_csv(out / "fig2_curves.csv")
    bist = pd.read_csv(out / "bistability.csv")
    free = pd.read_csv(out / "scale_free.csv") if (out / "scale_free.csv").exists() else None
    asym = pd.read_csv(out / "asymmetric.csv")
    collapsed = int(asym["answer"].str.contains("collapsed onto an equilibrium").sum())
    unstable = int(bist["unstable_cycles"].sum())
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
         "are stable in between (Fig. 2, smoothed spring characteristics).", *band_verdict(bist, fig2, free)),
        ("Stable periodic solutions are found in the majority of the stability domain.", *end_verdict(fig2)),
        ("The unstable periodic solutions of the smoothed models shrink to zero amplitude: in the exact model the fix "
         "points are unstable and no unstable periodic solutions exist.",
         f"the asymmetric one-border signature (eq. 10) collapses onto the border equilibrium from {collapsed} of "
         f"{len(asym)} guesses (section 3); the conewise-linear neighbourhood makes such orbits a scale-invariant "
         f"family, not isolated cycles; the {len(bist)} censuses of section 4c (reverse time and deflation included, "
         f"{int(bist['n'].sum() + bist.get('n_tilt', pd.Series(0)).fillna(0).sum())} starts) found {unstable} unstable "
         "cycles",
         ("confirmed: no unstable cycle; the equilibria are not Lyapunov stable, though they attract an open cone for "
          "P_h < P < P_c (section 4c)") if collapsed == len(asym) and unstable == 0 else
         "see sections 3 and 4c: an unstable or asymmetric orbit was found"),
    ] + claims_smoothed(out)


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/kollar_stepan", [
        "# Kollár & Stépán: balancing through a belt with backlash (continuous time)", "",
        f"Model: `orbits.models.kollar_stepan` (derived equations; laboratory parameters {LAB}).", ""], sections,
        claims, "kollar_stepan", argv)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
