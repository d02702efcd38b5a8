"""Shen & Wang (NASA CR-51788): hunting of a servo with dry friction and the critical dead-zone.

    python -m orbits.studies.shen_wang [--quick] [--out out/shen_wang]

Writes PNG figures, CSV tables and summary.md. Normalisation: δ = 1 (the excess of static over
kinetic friction) and β = 1; K = K_v + T_d. Every quantity is reported in units of δ (α/δ, η/δ,
c̈/δ), which the tests show is exact while the output never moves backward.

Sections: (1) the hunting cycle at several ramp rates; (2) Fig. 7, c̈(t_f)/δ against η/δ by
continuation in η; (3) the critical dead-zone curve η_cr/δ(α/δ), a codim-2 grazing curve, for
several T_i and K; (4) existence of the cycle against its reach from rest with zero error;
(4b) where the servo is bistable: a census of starts (``orbits.census``) at (α, η) points below and
above the η_cr curve, with the basin fractions of the hunting cycle and of the steady-following
equilibria; (5) an independent check of the cycle by the simulator's return map; (6) the paper's own
method, Volterra equations summed as resolvent series, against the exact flow (``shen_wang_series.py``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

import orbits  # noqa: E402
from orbits.models.shen_wang import at_rest, shen_wang  # noqa: E402
from orbits.studies.shen_wang_series import claims_series, section_series  # noqa: E402
from orbits.studies.study_tools import finish, label_axes, study_main  # noqa: E402

QUIET = dict(progress=False)


# ------------------------------------------------------------------ building blocks
SYSTEM = shen_wang()
"""One system for every parameter value: its CasADi Functions are built once and reused."""


def hunting(alpha: float, eta: float, **params) -> orbits.Orbit:
    """The cycle a simulation from rest with zero error settles onto (NoCycleFound if none)."""
    params = {"alpha": alpha, "eta": eta, **params}
    x0, mode = at_rest(SYSTEM, params=params)
    return orbits.find_orbit(SYSTEM, x0=x0, mode=mode, params=params)


def segment_ending(signature: orbits.Signature, event: str) -> int | None:
    return next((k for k, seg in enumerate(signature) if seg.event == event), None)


def stop_acceleration(point: orbits.BranchPoint) -> float:
    """c̈(t_f): the output's acceleration as it comes to rest (c̈ = −ë, and ë is the stop event's rate)."""
    k = segment_ending(point.signature, "stop")
    return -point.tests[f"grazing:{k}"] if k is not None else np.nan


def return_map(system: orbits.HybridSystem, e0: float, params: dict | None = None) -> float:
    """The simulator's return map: the error at impending motion e0 ↦ the error at the next one (Fig. 5).

    At impending forward motion Q = T_d α + e + W = β + δ, so W0 = β + δ − T_d α − e0 (eq. D3/D7).
    """
    p = system.param_dict(params)
    x0 = [e0, p["alpha"], p["beta"] + p["delta"] - p["Td"] * p["alpha"] - e0]
    zone = "charge" if e0 > p["eta"] else "dead" if e0 >= -p["eta"] else "discharge"
    sim = orbits.simulate(system, x0, f"rest_{zone}", 2000.0, p, max_events=2000)
    later = [c for c in sim.crossings if c.event == "break" and c.t > 1e-9]
    if not later:
        raise orbits.NoCycleFound(f"no further breakaway from e0 = {e0}")
    return float(later[0].state[0])


def grazing_of_stop(orbit: orbits.Orbit) -> orbits.BranchEvent:
    """Continue in η (upward) to the grazing of the stop event: c̈(t_f) = 0."""
    branch = orbits.continuation(orbit, "eta", (0.0, 5.0), direction=+1, ds_max=1.0, **QUIET)
    for e in branch.events:
        if e.kind == "grazing" and e.point.signature[e.segment].event == "stop":
            return e
    raise orbits.OrbitNotFound(f"no grazing of the stop event along η ({branch.stops})")


@dataclass
class CriticalCurve:
    Ti: float
    K: float
    curve: orbits.Curve
    alpha_max: float

    def eta_at(self, alpha: np.ndarray) -> np.ndarray:
        f = self.curve.frame.sort_values("alpha")
        return np.interp(alpha, f["alpha"], f["eta"], left=np.nan, right=np.nan)


def critical_curve(Ti: float = 2.5, K: float = 2.0, starts=(0.05, 0.03, 0.02, 0.01), low: float = 0.002,
                   ds_max: float = 2.0) -> CriticalCurve:
    """η_cr(α): the codim-2 grazing curve of the stop event, through the grazing at the first ramp rate of
    ``starts`` at which a start at rest hunts (with η/δ = 0.01)."""
    for alpha0 in starts:
        try:
            orbit = hunting(alpha0, 0.01, Ti=Ti, Td=K / 2, Kv=K / 2)
            break
        except orbits.NoCycleFound:
            continue
    else:
        raise orbits.NoCycleFound(f"no hunting from rest at α/δ in {starts} (T_i = {Ti}, K = {K})")
    event = grazing_of_stop(orbit)
    curve = orbits.continue_event(event, "alpha", (low, 1.0), event_bounds=(0.0, 5.0), ds_max=ds_max, max_points=3000,
                                  **QUIET)
    f = curve.frame
    at_zero = f[np.isclose(f["eta"], 0.0, atol=1e-12)]
    return CriticalCurve(Ti, K, curve, float(at_zero["alpha"].iloc[0]) if len(at_zero) else np.nan)


def eta_critical_at(cc: CriticalCurve, alphas: np.ndarray) -> np.ndarray:
    """η_cr at given ramp rates, each corrected onto the augmented grazing system (``Curve.at``, not
    interpolated); NaN where the curve does not reach or the corrector fails."""
    out = np.full(len(alphas), np.nan)
    for j, a in enumerate(alphas):
        try:
            out[j] = cc.curve.at(float(a)).params["eta"]
        except orbits.OrbitsError:
            pass
    return out


def reaches(alpha: float, eta: float, t_end: float = 3000.0) -> str:
    """What a simulation from rest with zero error does: 'hunting' (forward only), 'hunting with reversal', or 'no hunting'."""
    try:
        orbit = hunting(alpha, eta)
    except orbits.NoCycleFound:
        return "no hunting"
    return "hunting with reversal" if any(m.startswith("back") for m in orbit.signature.modes) else "hunting"


def basin_edge(alpha: float, hi: float, tol: float = 1e-4) -> float:
    """The paper's search: bisection in η on whether the simulation from rest with zero error hunts."""
    lo = 1e-4
    if reaches(alpha, lo) == "no hunting":
        return 0.0
    while hi - lo > tol:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if reaches(alpha, mid) != "no hunting" else (lo, mid)
    return 0.5 * (lo + hi)


# ------------------------------------------------------------------ sections
def section_cycles(out: Path, alphas) -> list[str]:
    rows = []
    for a in alphas:
        try:
            o = hunting(a, 0.05)
        except orbits.NoCycleFound as exc:
            rows.append({"alpha/delta": a, "signature": f"none reached from rest: {exc.reason[:70]}"})
            continue
        k = segment_ending(o.signature, "break")
        rows.append({"alpha/delta": a, "eta/delta": 0.05, "period": o.period, "segments": len(o.signature),
                     "signature": str(o.signature), "durations": " ".join(f"{d:.6g}" for d in o.durations),
                     "mu1": o.multipliers[0].real, "mu2": o.multipliers[1].real,
                     "e0 at breakaway": o.end_states[k][0] if k is not None else np.nan, "residual": o.residual})
    df = pd.DataFrame(rows)
    df.to_csv(out / "cycles.csv", index=False)
    lines = ["## 1. The hunting cycle (K_v + T_d = 2, T_i = 2.5, η/δ = 0.05)", "",
             "| α/δ | period | segments | μ (return map) | μ₂ | e₀/δ at breakaway |", "|---|---|---|---|---|---|"]
    for r in rows:
        if "period" in r:
            lines.append(f"| {r['alpha/delta']:g} | {r['period']:.10g} | {r['segments']} | {r['mu1']:.6g} | "
                         f"{r['mu2']:.1e} | {r['e0 at breakaway']:.10g} |")
        else:
            lines.append(f"| {r['alpha/delta']:g} | {r['signature']} | | | | |")
    lines += ["", "Signatures: " + "; ".join(f"α/δ = {r['alpha/delta']:g}: {r['signature']}" for r in rows), "",
              "The state is (e, ė, W). Coming to rest sets ė = α and forgets the velocity, so one multiplier is 0; "
              "the other is the derivative of the paper's one-dimensional return map e₀ ↦ e₂ (the error at impending "
              "motion, eq. D7) at its fixed point. |μ| < 1: the hunting cycle attracts; μ < 0: successive e₀ alternate "
              "about the fixed point.", ""]
    return lines


def section_fig7(out: Path, alphas, eta0: float = 0.005) -> list[str]:
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    rows, lines = [], ["## 2. Fig. 7 re-done: c̈(t_f)/δ against η/δ", ""]
    for a in alphas:
        try:
            orbit = hunting(a, eta0)
        except orbits.NoCycleFound:
            lines.append(f"- α/δ = {a:g}: no hunting at η/δ = {eta0}")
            continue
        b = orbits.continuation(orbit, "eta", (0.0, 5.0), direction=+1, ds_max=0.5, **QUIET)
        eta = np.array([p.value for p in b.points])
        acc = np.array([stop_acceleration(p) for p in b.points])
        rows += [{"alpha/delta": a, "eta/delta": x, "cddot_tf/delta": y, "period": p.period}
                 for x, y, p in zip(eta, acc, b.points)]
        ax.plot(eta, acc, label=f"α/δ = {a:g}")
        graze = [e for e in b.events if e.kind == "grazing" and e.point.signature[e.segment].event == "stop"]
        if graze:
            ax.plot([graze[0].value], [0.0], "ko", mfc="none")
        lines.append(f"- α/δ = {a:g}: {len(b.points)} points; ends: {b.stops.get('forward')}")
    pd.DataFrame(rows).to_csv(out / "fig7.csv", index=False)
    ax.axhline(0, color="k", lw=0.5)
    finish(fig, out / "fig7.png", ax, "dead-zone half-width η/δ", "output acceleration at rest c̈(t_f)/δ",
           "Shen & Wang Fig. 7: K_v+T_d = 2, T_i = 2.5", legend=True)
    lines += ["", "c̈(t_f) < 0 while the slip phase ends decelerating into rest; the cycle ceases where c̈(t_f) = 0 "
              "(open circles): the stop event is met tangentially, a grazing, located to 1e-10 in η.", ""]
    return lines


def section_critical(out: Path, cases, ds_max: float) -> tuple[list[str], list[CriticalCurve]]:
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    curves, lines = [], ["## 3. Critical dead-zone η_cr/δ against ramp rate α/δ", "",
                         "| T_i | K_v+T_d | α_max/δ (η_cr = 0) | η_cr/δ at α/δ = 0.01 | 0.03 | 0.05 | 0.07 | points | ends |",
                         "|---|---|---|---|---|---|---|---|---|"]
    for Ti, K in cases:
        try:
            cc = critical_curve(Ti, K, ds_max=ds_max)
        except orbits.OrbitsError as exc:
            lines.append(f"| {Ti:g} | {K:g} | failed: {exc} | | | | | | |")
            continue
        curves.append(cc)
        f = cc.curve.frame.sort_values("alpha")
        f.assign(Ti=Ti, K=K).to_csv(out / f"critical_Ti{Ti:g}_K{K:g}.csv", index=False)
        ax.plot(f["alpha"], f["eta"], label=f"T_i = {Ti:g}, K = {K:g}")
        at = eta_critical_at(cc, np.array([0.01, 0.03, 0.05, 0.07]))
        cells = " | ".join("-" if not np.isfinite(v) else f"{v:.8f}" for v in at)
        lines.append(f"| {Ti:g} | {K:g} | {cc.alpha_max:.8f} | {cells} | {len(f)} | "
                     f"{'; '.join(map(str, cc.curve.stops.values()))} |")
    finish(fig, out / "critical_curves.png", ax, "ramp rate α/δ", "critical dead-zone η_cr/δ",
           "No hunting above the curve", legend=True)
    lines += ["", "Each curve is the codim-2 continuation (in α and η) of the grazing c̈(t_f) = 0 of the stop event. "
              "It reaches η_cr = 0 at α_max, the ramp rate above which the servo does not hunt even without a "
              "dead-zone (the dead-zone segments collapse there), and rises as α → 0, where the period grows without "
              "bound. Table values are corrected onto the defining system at the given α, not interpolated.", ""]
    return lines, curves


def section_reach(out: Path, cc: CriticalCurve, n_alpha: int, n_eta: int, n_basin: int) -> list[str]:
    alphas = np.linspace(0.005, 0.12, n_alpha)
    etas = np.linspace(0.0, 0.5, n_eta)[1:]
    eta_cr = eta_critical_at(cc, alphas)
    codes = {"no hunting": 0, "hunting": 1, "hunting with reversal": 2}
    rows = []
    for a, ec in zip(alphas, eta_cr):
        for h in etas:
            r = reaches(a, h)
            rows.append({"alpha/delta": a, "eta/delta": h, "exists": bool(np.isfinite(ec) and h < ec), "reached": r})
    df = pd.DataFrame(rows)
    df.to_csv(out / "existence_vs_reach.csv", index=False)
    basin_alphas = np.linspace(0.01, 0.1, n_basin)
    basin = [basin_edge(a, hi=0.6) for a in basin_alphas]
    pd.DataFrame({"alpha/delta": basin_alphas, "eta_basin/delta": basin,
                  "eta_cr/delta": eta_critical_at(cc, basin_alphas)}).to_csv(out / "basin_edge.csv", index=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    grid = df.pivot(index="eta/delta", columns="alpha/delta", values="reached").replace(codes).astype(float)
    ax.pcolormesh(alphas, etas, grid.to_numpy(), shading="nearest", cmap="Pastel1", vmin=0, vmax=8)
    f = cc.curve.frame.sort_values("alpha")
    ax.plot(f["alpha"], f["eta"], "k-", label="existence edge η_cr (grazing)")
    ax.plot(basin_alphas, basin, "r--o", ms=3, label="simulation + bisection from rest (the paper's search)")
    ax.set_xlim(alphas[0], alphas[-1])
    ax.set_ylim(0, etas[-1])
    finish(fig, out / "existence_vs_reach.png", ax, "ramp rate α/δ", "dead-zone η/δ",
           "colour: what a start at rest with zero error does (grey none, blue forward hunting, other: reversal)",
           legend=True, fontsize=8)
    exists_not_reached = int(((df["exists"]) & (df["reached"] == "no hunting")).sum())
    reached_not_forward = int((df["reached"] == "hunting with reversal").sum())
    gap = np.nanmax(np.abs(np.array(basin) - eta_critical_at(cc, basin_alphas)))
    return ["## 4. Existence against reach", "",
            f"Grid of {n_alpha} × {n_eta - 1} (α, η). The forward-only hunting cycle exists below η_cr(α). A simulation "
            f"from rest with zero error (e = 0, W = 0) does not reach it at {exists_not_reached} grid points where it "
            f"exists; at {reached_not_forward} points it settles onto a different cycle in which the output also moves "
            "backward (other signatures, found by the settling search rather than assumed).",
            f"The paper's search (bisection in η on whether that simulation hunts) gives the edge of a basin: it departs "
            f"from η_cr by up to {gap:.3g} (basin_edge.csv).", ""]


CENSUS_BOX = ((-0.6, -0.5, -0.2), (0.6, 0.3, 1.8))
"""(lo, hi) of the census box in (e, ė, W): it holds every hunting cycle of sections 1–4 (at α/δ = 0.01 W runs
down to −0.05 during the long rest) and reaches into backward motion (ė > α)."""
ISSUE_POINT = (0.1, 0.01)
"""α/δ, η/δ where a start at rest with zero error comes to rest although the hunting cycle exists (η_cr ≈ 0.031)."""


def census_starts(params: dict, n_box: int, n_rest: int) -> list[tuple[list[float], str]]:
    """The census starts as (x0, mode) pairs: ``n_box`` Sobol points of :data:`CENSUS_BOX` (the mode from the
    model's regions), ``n_rest`` at rest (ė = α; e ∈ [−0.6, 0.6] and the torque Q ∈ [−β−δ, β+δ], Sobol), and last
    the paper's start, at rest with zero error (e = W = 0). At rest ė = α exactly, a set of measure zero in a box."""
    p = SYSTEM.param_dict(params)
    box = orbits.Box(*CENSUS_BOX, n_box)
    starts = [(x.tolist(), SYSTEM.mode_at(x, params)) for x in box.points()]
    limit = p["beta"] + p["delta"]
    for e0, Q in orbits.Box((-0.6, -limit), (0.6, limit), n_rest, seed=1).points():
        starts.append(at_rest(SYSTEM, float(e0), float(Q - p["Td"] * p["alpha"] - e0), params))
    return starts + [at_rest(SYSTEM, 0.0, 0.0, params)]


def on_following_segment(state: np.ndarray, p: dict, tol: float = 1e-6) -> bool:
    """Whether ``state`` is a steady-following equilibrium: ė = 0, |e| ≤ η and e + W = K_v α + β (slip at ċ = α)."""
    e, de, W = state
    return bool(abs(de) <= tol and abs(e) <= p["eta"] + tol and abs(e + W - p["Kv"] * p["alpha"] - p["beta"]) <= tol)


def census_point(alpha: float, eta: float, eta_cr: float, n_box: int, n_rest: int) -> tuple[dict, orbits.Census]:
    """One census and its row: which cycles, and where the box starts, the rest starts and the paper's start go."""
    params = {"alpha": alpha, "eta": eta}
    p = SYSTEM.param_dict(params)
    starts = census_starts(params, n_box, n_rest)
    census = orbits.census(SYSTEM, starts, params=params, progress=False)
    hunting_cycles = [i for i, c in enumerate(census.cycles) if not any(m.startswith("back") for m in c.signature.modes)]

    def fate(o: orbits.Outcome) -> str:
        if o.kind == "cycle":
            return "hunting" if o.cycle in hunting_cycles else "other cycle"
        if o.kind == "equilibrium":
            near = census.equilibria[o.equilibrium].state if o.equilibrium is not None else None
            return "following" if near is not None and on_following_segment(near, p) else "other rest"
        return o.kind

    fates = [fate(o) for o in census.outcomes]
    box, rest, paper = fates[:n_box], fates[n_box:-1], fates[-1]
    hunt = census.cycles[hunting_cycles[0]] if hunting_cycles else None
    row = {"alpha/delta": alpha, "eta/delta": eta, "eta_cr/delta": eta_cr, "eta/eta_cr": eta / eta_cr,
           "starts": len(starts), "cycles": len(census.cycles), "stable_cycles": len(census.attracting),
           "unstable_cycles": len(census.cycles) - len(census.attracting),
           "hunting_period": hunt.period if hunt else np.nan,
           "hunting_mu": float(np.max(np.abs(hunt.multipliers))) if hunt else np.nan,
           "hunting_sources": ", ".join(census.sources[hunting_cycles[0]]) if hunt else "",
           "box_hunting": box.count("hunting") / n_box, "box_following": box.count("following") / n_box,
           "rest_hunting": rest.count("hunting") / n_rest, "rest_following": rest.count("following") / n_rest,
           "hunting": fates.count("hunting") / len(fates), "following": fates.count("following") / len(fates),
           "other": ", ".join(f"{k} {fates.count(k)}" for k in dict.fromkeys(fates) if k not in ("hunting", "following")),
           "from_rest_zero_error": paper, "bistable": "hunting" in fates and "following" in fates,
           "t_max": census.searched["t_max"], "summary": census.summary()}
    return row, census


def section_census(out: Path, cc: CriticalCurve, alphas, fractions, n_box: int, n_rest: int) -> list[str]:
    """Census at η = fraction × η_cr(α) for each α (and at :data:`ISSUE_POINT`): basin fractions beside η_cr."""
    eta_cr = eta_critical_at(cc, np.array(list(alphas) + [ISSUE_POINT[0]]))
    points = [(a, f * ec, ec) for a, ec in zip(alphas, eta_cr[:-1]) for f in fractions]
    points.append((*ISSUE_POINT, eta_cr[-1]))
    rows, censuses = [], {}
    for a, h, ec in points:
        row, census = census_point(a, h, ec, n_box, n_rest)
        rows.append(row)
        censuses[(a, h)] = census
    df = pd.DataFrame(rows)
    df.to_csv(out / "census_points.csv", index=False)
    issue = censuses[ISSUE_POINT]
    issue.save(out / "census_issue_point")
    census_figure(out, cc, df, issue)
    lo, hi = CENSUS_BOX
    lines = ["## 4b. Where the servo is bistable: a census beside η_cr", "",
             f"At each (α, η) `orbits.census` runs {n_box} Sobol starts in the box e ∈ [{lo[0]}, {hi[0]}], ė ∈ [{lo[1]}, "
             f"{hi[1]}], W ∈ [{lo[2]}, {hi[2]}] (mode from the model's regions), {n_rest} starts at rest (ė = α, "
             "|Q| ≤ β + δ, where the output sticks: a set of measure zero that a box misses) and the paper's start at "
             "rest with zero error; each forward and in reverse time, with transient near-recurrences and deflation. "
             "'Following' is the segment of equilibria ė = 0, e + W = K_v α + β, |e| ≤ η: the output moves with the ramp "
             "and the error sits in the dead zone (a continuum, so the census lists the end point of each start).", "",
             "| α/δ | η/δ | η/η_cr | cycles found | hunting period | \\|μ\\| | box: hunting / following | at rest: "
             "hunting / following | other | from rest, e = 0 | bistable |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        found = f"{r['stable_cycles']} stable, {r['unstable_cycles']} unstable"
        period = "—" if not np.isfinite(r["hunting_period"]) else f"{r['hunting_period']:.8g}"
        mu = "—" if not np.isfinite(r["hunting_mu"]) else f"{r['hunting_mu']:.3g}"
        lines.append(f"| {r['alpha/delta']:g} | {r['eta/delta']:.4g} | {r['eta/eta_cr']:.2f} | {found} | {period} | {mu} | "
                     f"{r['box_hunting']:.0%} / {r['box_following']:.0%} | {r['rest_hunting']:.0%} / "
                     f"{r['rest_following']:.0%} | {r['other'] or '—'} | {r['from_rest_zero_error']} | "
                     f"{'yes' if r['bistable'] else 'no'} |")
    below, above = df[df["eta/eta_cr"] < 1], df[df["eta/eta_cr"] > 1]
    ir = df.iloc[-1]
    lines += ["", f"Below η_cr the hunting cycle was found at {int((below['stable_cycles'] > 0).sum())} of {len(below)} "
              f"points and the servo is bistable at {int(below['bistable'].sum())} of them: the same servo hunts or follows "
              "the ramp depending on where it starts, with the fractions above. Above η_cr no census found a cycle "
              f"({int((above['cycles'] == 0).sum())} of {len(above)} points): every start came to the following segment. "
              f"At α/δ = {ISSUE_POINT[0]:g}, η/δ = {ISSUE_POINT[1]:g} (η_cr = {ir['eta_cr/delta']:.4f}) {ir['hunting']:.0%} "
              f"of the starts hunt and {ir['following']:.0%} follow; the paper's start (rest, zero error) "
              f"{'follows' if ir['from_rest_zero_error'] == 'following' else 'goes to: ' + ir['from_rest_zero_error']}, "
              "which is what `find_orbit` from that start reports (census_bistability.png; census_points.csv; the census "
              "at this point in census_issue_point.json).", "",
              f"What was searched, in the census's own words (at that point): {ir['summary']}", "",
              "Reverse time cannot pass through a rest phase (coming to rest sets ė = α and forgets the velocity, a reset "
              "without an inverse), so the reversed system has no transitions out of rest and its runs either run off "
              "(unbounded) or end at a stop they cannot pass: repelling cycles through rest, such as a cycle on the basin "
              "boundary, are searched only through transient near-recurrences and deflation, and none was found. "
              "Non-existence above η_cr is not the census's to claim: it is the grazing (section 3) that ends the forward "
              "hunting branch.", ""]
    return lines


def census_figure(out: Path, cc: CriticalCurve, df: pd.DataFrame, issue: orbits.Census) -> None:
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.8))
    f = cc.curve.frame.sort_values("alpha")
    ax.plot(f["alpha"], f["eta"], "k-", lw=1.2, label="η_cr: the hunting cycle ceases (grazing)")
    shapes = {(True, True): "o", (True, False): "^", (False, True): "s", (False, False): "x"}
    names = {"o": "bistable: hunting and following", "^": "hunting only", "s": "following only", "x": "neither"}
    shown = set()
    for _, r in df.iterrows():
        m = shapes[(r["hunting"] > 0, r["following"] > 0)]
        sc = ax.scatter(r["alpha/delta"], r["eta/delta"], c=[r["hunting"]], cmap="viridis", vmin=0, vmax=1, marker=m,
                        s=70, edgecolors="k", label=names[m] if m not in shown else None)
        shown.add(m)
        ax.annotate(f"{r['hunting']:.0%}", (r["alpha/delta"], r["eta/delta"]), textcoords="offset points", xytext=(6, 4),
                    fontsize=7)
    fig.colorbar(sc, ax=ax, label="fraction of the starts that hunt")
    ax.set_xlim(0, 0.12)
    ax.set_ylim(0, 1.05 * max(float(df["eta/delta"].max()), float(f["eta"].max())))
    label_axes(ax, "ramp rate α/δ", "dead-zone η/δ", "census at each point: the share of starts that hunt", legend=True)
    p = issue.params
    labels = {"hunting": ("tab:orange", "starts → hunting cycle"), "following": ("tab:blue", "starts → following")}
    fates = ["hunting" if o.kind == "cycle" else "following" if o.kind == "equilibrium" and o.equilibrium is not None
             and on_following_segment(issue.equilibria[o.equilibrium].state, p) else "other" for o in issue.outcomes]
    for key, (colour, text) in labels.items():
        for at_rest_, marker in ((False, "o"), (True, "^")):
            pts = np.array([o.start for o, k in zip(issue.outcomes, fates) if k == key and o.mode.startswith("rest") == at_rest_])
            if len(pts):
                bx.scatter(pts[:, 0], pts[:, 2], s=12, color=colour, marker=marker, alpha=0.7,
                           label=f"{text} ({len(pts)}{' at rest' if at_rest_ else ' in the box'})")
    for i, c in enumerate(issue.cycles):
        _, X = c.sample(800)
        bx.plot(X[:, 0], X[:, 2], "-" if c.is_stable else "--", color="k", lw=1.5,
                label=f"cycle {i}: {'stable' if c.is_stable else 'unstable'}, T = {c.period:.5g}")
    e = np.linspace(-p["eta"], p["eta"], 2)
    bx.plot(e, p["Kv"] * p["alpha"] + p["beta"] - e, color="tab:blue", lw=4, label="following segment (equilibria)")
    finish(fig, out / "census_bistability.png", bx, "error e/δ", "integrator W/δ",
           f"α/δ = {p['alpha']:g}, η/δ = {p['eta']:g}: starts (projected on e, W) by what they reach", legend=True,
           fontsize=9)


def section_return_map(out: Path, points) -> list[str]:
    lines = ["## 5. Independent check by the simulator's return map", "",
             "| α/δ | η/δ | e₀ (orbit) | e₀ (return map, Brent) | difference | μ (orbit) | dP/de₀ (finite differences) |",
             "|---|---|---|---|---|---|---|"]
    rows = []
    for a, h in points:
        try:
            o = hunting(a, h)
        except orbits.NoCycleFound as exc:
            lines.append(f"| {a:g} | {h:g} | not reached from rest: {exc.reason[:60]} | | | | |")
            continue
        k = segment_ending(o.signature, "break")
        e_orbit = float(o.end_states[k][0])
        p = o.params
        e_map = brentq(lambda e0, p=p: return_map(SYSTEM, e0, p) - e0, e_orbit - 0.05, e_orbit + 0.05, xtol=1e-14)
        d = 1e-6
        slope = (return_map(SYSTEM, e_map + d, p) - return_map(SYSTEM, e_map - d, p)) / (2 * d)
        rows.append({"alpha/delta": a, "eta/delta": h, "e0_orbit": e_orbit, "e0_return_map": e_map,
                     "difference": e_map - e_orbit, "mu_orbit": o.multipliers[0].real, "dP_fd": slope})
        lines.append(f"| {a:g} | {h:g} | {e_orbit:.12f} | {e_map:.12f} | {e_map - e_orbit:.1e} | "
                     f"{o.multipliers[0].real:.8f} | {slope:.8f} |")
    pd.DataFrame(rows).to_csv(out / "return_map_check.csv", index=False)
    return lines + [""]


def section_normalisation(out: Path) -> list[str]:
    base = hunting(0.05, 0.1)
    scaled = hunting(0.1, 0.2, delta=2.0)
    split = hunting(0.05, 0.1, Td=0.4, Kv=1.6)
    small = hunting(0.01, 0.02)
    small_scaled = hunting(0.02, 0.04, delta=2.0)
    rows = [("α, η, δ scaled by 2 (forward-only cycle)", base, scaled),
            ("K_v = 1.6, T_d = 0.4 instead of 1, 1", base, split),
            ("α, η, δ scaled by 2 at α/δ = 0.01 (the output reverses)", small, small_scaled)]
    lines = ["## Normalisation, checked", "", "| change | period before | after | difference |", "|---|---|---|---|"]
    for name, a, b in rows:
        lines.append(f"| {name} | {a.period:.12g} | {b.period:.12g} | {b.period - a.period:.1e} |")
    lines += ["", "The δ-scaling holds to rounding while the output moves forward only, and the K_v/T_d split never "
              "matters (W shifts by T_d α). When the output reverses, β enters and the δ-scaling with β fixed fails: "
              "the paper's normalisation is exact only for forward-only hunting.", ""]
    return lines


def sections(out: Path, quick: bool) -> list[str]:
    lines = section_cycles(out, [0.02, 0.05, 0.08] if quick else [0.005, 0.01, 0.02, 0.03, 0.05, 0.07, 0.09, 0.1, 0.11])
    lines += section_fig7(out, [0.05, 0.09] if quick else [0.02, 0.03, 0.05, 0.07, 0.09, 0.1])
    cases = [(2.5, 2.0)] if quick else [(2.5, 2.0), (1.5, 2.0), (5.0, 2.0), (2.5, 1.5), (2.5, 3.0)]
    crit_lines, curves = section_critical(out, cases, ds_max=2.0)
    lines += crit_lines
    if curves:
        lines += section_reach(out, curves[0], *((4, 4, 2) if quick else (24, 21, 10)))
        lines += section_census(out, curves[0], *(([0.05], [0.5, 1.3], 24, 8) if quick else
                                                  ([0.01, 0.03, 0.05, 0.07, 0.09], [0.25, 0.6, 0.9, 1.2], 64, 24)))
    lines += section_return_map(out, [(0.05, 0.1), (0.03, 0.2), (0.07, 0.05)] if quick else
                                [(0.05, 0.1), (0.03, 0.2), (0.07, 0.05), (0.02, 0.3), (0.04, 0.15)])
    return lines + section_series(out, quick) + section_normalisation(out)


def claims(out: Path) -> list[tuple[str, str, str]]:
    """The paper's claims beside the tables the sections wrote."""
    cycles = pd.read_csv(out / "cycles.csv").dropna(subset=["period"])
    crit = pd.read_csv(out / "critical_Ti2.5_K2.csv").sort_values("alpha")
    reach = pd.read_csv(out / "existence_vs_reach.csv")
    basin = pd.read_csv(out / "basin_edge.csv")
    gap = np.nanmax(np.abs(basin["eta_basin/delta"] - basin["eta_cr/delta"]))
    missed = int((reach["exists"] & (reach["reached"] == "no hunting")).sum())
    ends = pd.read_csv(out / "fig7.csv").groupby("alpha/delta").last()
    return [
        ("With K_v + T_d = 2 and T_i = 2.5 the servo with dry friction hunts under a ramp input: a sustained "
         "stick–slip oscillation (four regions, static friction between).",
         "; ".join(f"α/δ = {r['alpha/delta']:g}: period {r['period']:.8g}, μ = {r['mu1']:.4g}, residual "
                   f"{r['residual']:.0e}" for _, r in cycles.iterrows()),
         "confirmed: the cycle is solved exactly and is stable (|μ| < 1; μ < 0, so e₀ alternates)"),
        ("The critical dead-zone η_cr is where the acceleration at the end of slip vanishes, c̈(t_f) = 0 (Fig. 7); "
         "beyond it no sustained oscillation is possible.",
         "each continuation in η ends at a grazing of the stop event (c̈(t_f) → 0): "
         + "; ".join(f"α/δ = {a:g}: η_cr/δ = {r['eta/delta']:.8f}, c̈(t_f)/δ = {r['cddot_tf/delta']:.1e}"
                     for a, r in ends.iterrows())
         + f"; the codim-2 curve gives η_cr/δ = {np.interp(0.05, crit['alpha'], crit['eta']):.8f} at α/δ = 0.05",
         "confirmed"),
        ("η_cr depends on the ramp rate (the paper computes it point by point, one ramp rate at a time).",
         f"the whole curve η_cr(α) as one codim-2 grazing continuation ({len(crit)} points), reaching η_cr = 0 at "
         f"α_max/δ = {crit['alpha'].iloc[np.argmin(crit['eta'].to_numpy())]:.6f}",
         "extended: above α_max the servo does not hunt even without a dead-zone"),
        ("The steady state is found by iterating the cycle from an arbitrary initial error e₀ until e₂ₙ = e₂₍ₙ₋₁₎, "
         "increasing η until c̈(t_f) = 0.",
         f"a start at rest with zero error misses the existing cycle at {missed} of {len(reach)} grid points; the "
         f"bisection on whether that simulation hunts departs from η_cr by up to {gap:.3g} δ",
         "qualified: iterating from one start finds the edge of a basin, not the existence boundary"),
        census_claim(out),
        ("Everything is given in units of δ (α/δ, η/δ, c̈/δ).",
         "exact to rounding while the output moves forward only; wrong once the output reverses (β enters)",
         "qualified (see 'Normalisation, checked')"),
    ] + claims_series(out)


def census_claim(out: Path) -> tuple[str, str, str]:
    """The claim row of section 4b: hunting below η_cr, by census."""
    df = pd.read_csv(out / "census_points.csv")
    below, above = df[df["eta/eta_cr"] < 1], df[df["eta/eta_cr"] > 1]
    issue = df[(df["alpha/delta"] == ISSUE_POINT[0]) & (df["eta/delta"] == ISSUE_POINT[1])].iloc[0]
    horizon = (f"{df['t_max'].min():.4g}" if np.isclose(df["t_max"].min(), df["t_max"].max())
               else f"{df['t_max'].min():.4g}–{df['t_max'].max():.4g}")
    computed = (f"census at {len(df)} (α, η) points, {int(df['starts'].iloc[0])} starts each (a box in (e, ė, W), starts at "
                f"rest, the paper's start), forward and reverse, horizon t = {horizon}: below η_cr the hunting cycle was "
                f"found at {int((below['stable_cycles'] > 0).sum())} of {len(below)} points, with {below['hunting'].min():.0%}–"
                f"{below['hunting'].max():.0%} of the starts hunting and the rest following the ramp (bistable at "
                f"{int(below['bistable'].sum())}); above η_cr {int((above['cycles'] == 0).sum())} of {len(above)} found no "
                f"cycle; at α/δ = {ISSUE_POINT[0]:g}, η/δ = {ISSUE_POINT[1]:g} (η_cr = {issue['eta_cr/delta']:.4f}) "
                f"{issue['hunting']:.0%} of the starts hunt, while the start at rest with zero error goes to: "
                f"{issue['from_rest_zero_error']}")
    held = (bool((below["stable_cycles"] > 0).all() and below["bistable"].all() and (above["cycles"] == 0).all())
            and issue["from_rest_zero_error"] == "following" and issue["hunting"] > 0)
    return ("The design rule the critical dead-zone implies: with η < η_cr the servo hunts, with η > η_cr it does not.",
            computed,
            "qualified: below η_cr the servo is bistable — the hunting cycle and the steady following of the ramp both "
            "attract, and which one a start reaches depends on the start; above η_cr no cycle was found (non-existence "
            "there rests on the grazing, not on the census)" if held else "see census_points.csv")


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/shen_wang", [
        "# Shen & Wang: hunting of a servo with dry friction", "",
        "Model: `orbits.models.shen_wang` (public API only). δ = 1, β = 1; α, η, c̈ in units of δ.", ""], sections,
        claims, "shen_wang", argv)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
