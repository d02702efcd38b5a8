"""Section 6 of the Shen & Wang study: the paper's own method — each linear region as a Volterra equation
of the second kind, summed as the series of its resolvent kernel (eqs. 10–13, Appendices A–C).

The mathematics is :mod:`orbits.series`: the kernel coefficients A_k of a region are those of
det(pI − A) (C4, C6), the forcing of every state follows from its initial conditions (C5, C7, C9),
the resolvent coefficients B_m from A_k by the recursion B2, and the solution is Σ C_j t^j/j!,
truncated where n consecutive terms are zero to ten digits (the paper's rule; n = 3). Measured here:

- the paper's regions on the hunting cycle (α/δ = 0.05, η/δ = 0.1, K = 2, T_i = 2.5): kernel and
  forcing against C4–C9, terms, accuracy in float64 and in ten-digit arithmetic (mpmath, 10 digits,
  like the IBM 650's word) against a 50-digit mpmath matrix exponential;
- terms and accuracy as the segment duration T and the damping K = K_v + T_d (hence the spectral
  radius ρ of the region's matrix) grow: the terms peak near e^{ρT}, so rounding leaves u·max term;
- the cost against the matrix exponential (SciPy, and the CasADi graphs behind find_orbit);
- find_orbit and the continuation to the critical dead-zone with ``affine_flow="series"`` against
  the default matrix exponential;
- the paper's remark that a smaller dead-zone needs fewer terms.

Normalisation as in the study: δ = β = 1, unit loop gain and inertia, so time is dimensionless.
Imported by ``studies/shen_wang.py`` (section 6 of its summary).
"""

from __future__ import annotations

import time
import timeit
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mpmath  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import scipy.linalg as sla  # noqa: E402

import orbits  # noqa: E402
from orbits import series  # noqa: E402
from orbits.functions import functions_of  # noqa: E402
from orbits.models.shen_wang import at_rest, shen_wang  # noqa: E402
from orbits.studies.study_tools import finish  # noqa: E402

U = np.finfo(float).eps / 2
CYCLE = {"alpha": 0.05, "eta": 0.1}
"""The hunting cycle whose regions are examined (K_v + T_d = 2, T_i = 2.5 by default)."""
REFERENCE_DIGITS, MACHINE_DIGITS = 50, 10
SYSTEMS = {flow: shen_wang() for flow in ("expm", "series")}
for _flow, _system in SYSTEMS.items():
    _system.affine_flow = _flow
SYSTEM = SYSTEMS["expm"]


# ------------------------------------------------------------------ building blocks
def parts(mode: str, params: dict) -> tuple[np.ndarray, np.ndarray]:
    """A(p), b(p) of an affine mode of the model."""
    A, b = SYSTEM.affine_parts(mode, params)
    return np.array(A), np.array(b)


def augmented(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    n = b.size
    M = np.zeros((n + 1, n + 1))
    M[:n, :n], M[:n, n] = A, b
    return M


def reference(A: np.ndarray, b: np.ndarray, x0: np.ndarray, T: float) -> np.ndarray:
    """x(T) from mpmath's matrix exponential at 50 digits (independent of the series)."""
    with mpmath.workdps(REFERENCE_DIGITS):
        z = mpmath.expm(mpmath.matrix(augmented(A, b).tolist()) * mpmath.mpf(T)) * mpmath.matrix([*x0, 1.0])
        return np.array([float(z[i]) for i in range(b.size)])


def in_digits(digits: int, A: np.ndarray, b: np.ndarray, x0: np.ndarray, T: float) -> series.SeriesSolution:
    """The series in ``digits``-digit arithmetic (mpmath), inputs rounded to it."""
    with mpmath.workdps(digits):
        mp = np.vectorize(mpmath.mpf, otypes=[object])
        return series.series_solution(mp(A), mp(b), mp(x0), mpmath.mpf(T))


def relative_error(y, ref: np.ndarray) -> float:
    return float(np.max(np.abs(np.array([float(v) for v in y]) - ref)) / np.max(np.abs(ref)))


def hunting(params: dict, flow: str = "expm") -> orbits.Orbit:
    system = SYSTEMS[flow]
    x0, mode = at_rest(system, params=params)
    return orbits.find_orbit(system, x0=x0, mode=mode, params=params)


def paper_region(mode: str, x: np.ndarray, P: dict) -> tuple[list[float], list[float]] | None:
    """Kernel (C4, C6) and forcing of ė (C5, C7, C9) as the paper writes them, at the region's start x.

    b0 = ė (C3 prints e0, C5 says ė0), b1 = −W + K_v α + β − e, b2 = −(e ∓ η)/T_i in the charging
    and discharging regions (0 in the dead zone, and 0 at the start of region 3 where e = −η, C9)."""
    if not mode.startswith("slip_"):
        return None
    zone = mode.removeprefix("slip_")
    K, e, de, W = P["Kv"] + P["Td"], x[0], x[1], x[2]
    A2 = 0.0 if zone == "dead" else 1 / P["Ti"]
    b2 = {"charge": -(e - P["eta"]) / P["Ti"], "dead": 0.0, "discharge": -(e + P["eta"]) / P["Ti"]}[zone]
    return [K, 1.0, A2], [de, -W + P["Kv"] * P["alpha"] + P["beta"] - e, b2]


def spectral_radius(A: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(A))))


# ------------------------------------------------------------------ 6.1 the paper's regions on the cycle
def section_regions(out: Path, orbit: orbits.Orbit) -> list[str]:
    P = orbit.params
    rows = []
    for seg, x, T in zip(orbit.signature, orbit.states, orbit.durations):
        A, b = parts(seg.mode, P)
        r = series.mode_series(SYSTEM, seg.mode, x, T, P)
        ref = reference(A, b, x, T)
        paper = paper_region(seg.mode, x, P)
        kernel_dev = forcing_dev = np.nan
        if paper is not None:
            kernel_dev = float(np.max(np.abs(np.array(r.kernel) - paper[0])))
            forcing_dev = float(np.max(np.abs(np.array([F[1] for F in r.forcing[:3]]) - paper[1])))
        rows.append({"segment": f"{seg.mode}[{seg.event}]", "duration": T, "rhoT": spectral_radius(A) * T,
                     "A0": r.kernel[0], "A1": r.kernel[1], "A2": r.kernel[2],
                     "b0": r.forcing[0][1], "b1": r.forcing[1][1], "b2": r.forcing[2][1], "b3": r.forcing[3][1],
                     "kernel_vs_paper": kernel_dev, "forcing_vs_paper": forcing_dev, "terms": r.terms,
                     "largest_over_result": r.largest / np.max(np.abs(ref)),
                     "err_float64": relative_error(r.value, ref),
                     "err_ten_digit": relative_error(in_digits(MACHINE_DIGITS, A, b, x, T).value, ref),
                     "err_scipy_expm": relative_error((sla.expm(augmented(A, b) * T) @ np.append(x, 1))[:-1], ref)})
    df = pd.DataFrame(rows)
    df.to_csv(out / "series_regions.csv", index=False)
    lines = ["### 6.1 The paper's regions on the hunting cycle", "",
             f"α/δ = {CYCLE['alpha']}, η/δ = {CYCLE['eta']}, K_v + T_d = 2, T_i = 2.5. Kernel A₀, A₁, A₂ of each region "
             "(the characteristic polynomial of its matrix, Faddeev–LeVerrier) and the forcing b₀, b₁, b₂ (b₃) of the error "
             "rate ė at the region's start, against the paper's C4–C9; terms by the ten-digit rule; relative error of "
             "x(T) against a 50-digit matrix exponential.", "",
             "| segment | T | ρT | A₀, A₁, A₂ | b₀, b₁, b₂, b₃ (ė) | vs C4–C9 | terms | max term / ‖x(T)‖ | "
             "float64 | ten digits | SciPy expm |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        dev = "App. D (closed form)" if np.isnan(r["kernel_vs_paper"]) else \
            f"{max(r['kernel_vs_paper'], r['forcing_vs_paper']):.0e}"
        A0, A1, A2, b0, b1, b2, b3 = (r[k] + 0.0 for k in ("A0", "A1", "A2", "b0", "b1", "b2", "b3"))  # no "-0"
        lines.append(f"| {r['segment']} | {r['duration']:.5g} | {r['rhoT']:.3g} | {A0:.4g}, {A1:.4g}, {A2:.4g} | "
                     f"{b0:.5g}, {b1:.5g}, {b2:.4g}, {b3:.2g} | {dev} | {r['terms']} | "
                     f"{r['largest_over_result']:.3g} | {r['err_float64']:.1e} | {r['err_ten_digit']:.1e} | "
                     f"{r['err_scipy_expm']:.1e} |")
    return lines + ["", "The kernel is that of C2 in the charging and discharging regions and loses A₂ in the dead zone "
                    "(C6); the forcing of ė is C5/C7/C9 (C3 prints e₀ where C5 has ė₀), and b₃ = 0: ė needs no t³ "
                    "term. At rest (ċ = 0) the matrix is nilpotent, the kernel vanishes and the solution is the forcing "
                    "polynomial F itself — the closed form of Appendix D.", ""]


# ------------------------------------------------------------------ 6.2 terms and cancellation
def section_growth(out: Path, x0: np.ndarray, quick: bool) -> tuple[list[str], pd.DataFrame]:
    Ks = (2.0, 5.0, 10.0) if quick else (2.0, 3.0, 5.0, 10.0, 20.0)
    rho_T = np.geomspace(0.1, 100.0, 12 if quick else 30)
    rows = []
    for K in Ks:
        P = {**CYCLE, "Kv": K / 2, "Td": K / 2}
        A, b = parts("slip_charge", P)
        rho = spectral_radius(A)
        for rT in rho_T:
            T = float(rT / rho)
            ref = reference(A, b, x0, T)
            row = {"K": K, "rho": rho, "T": T, "rhoT": rT, "norm1_T": np.linalg.norm(augmented(A, b), 1) * T,
                   "bound_terms": series.terms_for(np.linalg.norm(augmented(A, b), 1) * T, series.TEN_DIGITS),
                   "terms": np.nan, "largest_over_result": np.nan, "err_float64": np.nan, "overflow": False}
            try:
                r = series.series_solution(A, b, x0, T)
                row.update(terms=r.terms, largest_over_result=r.largest / np.max(np.abs(ref)),
                           err_float64=relative_error(r.value, ref))
            except orbits.ModelError:
                row["overflow"] = True  # B_m ~ ρ^m leaves the float64 range before the terms decay
            ten = in_digits(MACHINE_DIGITS, A, b, x0, T)
            row.update(terms_ten_digit=ten.terms, err_ten_digit=relative_error(ten.value, ref),
                       err_scipy_expm=relative_error((sla.expm(augmented(A, b) * T) @ np.append(x0, 1))[:-1], ref))
            rows.append(row)
    df = pd.DataFrame(rows)
    df.to_csv(out / "series_terms.csv", index=False)
    th = thresholds(df)
    lines = ["### 6.2 Terms and cancellation as the duration and the coefficients grow", "",
             f"Region 1 (slip, charging) for K = K_v + T_d ∈ {{{', '.join(f'{k:g}' for k in Ks)}}} (T_i = 2.5), from x₀ = "
             f"({', '.join(f'{v:.4g}' for v in x0)}), {len(rho_T)} durations with ρT from 0.1 to 100 (ρ the spectral "
             "radius of the region's matrix). Terms by the ten-digit rule; errors against the 50-digit exponential.", "",
             "| K | ρ | terms at ρT ≈ 1, 10, 30 | a-priori bound (‖M‖₁T) | max term / ‖x‖ at ρT ≈ 10, 30 | float64: "
             "< 10 digits from ρT | no digit from ρT | ten-digit arithmetic: < 5 digits from ρT | no digit from ρT |",
             "|---|---|---|---|---|---|---|---|---|"]
    for K, g in df.groupby("K"):
        near = [g.iloc[int(np.argmin(np.abs(np.log(g["rhoT"] / v))))] for v in (1.0, 10.0, 30.0)]
        t = th[K]
        lines.append(f"| {K:g} | {g['rho'].iloc[0]:.4g} | {', '.join(_int(r['terms']) for r in near)} | "
                     f"{', '.join(str(int(r['bound_terms'])) for r in near)} | "
                     f"{near[1]['largest_over_result']:.2g}, {near[2]['largest_over_result']:.2g} | "
                     f"{t['float64_10']:.3g} | {t['float64_0']:.3g} | {t['ten_5']:.3g} | {t['ten_0']:.3g} |")
    overflow = df[df["overflow"]]
    a, s = terms_fit(df)
    lines += ["", "The terms grow to about e^{ρT}/√(2πρT) before they decay (max term / ‖x‖), and in precision u "
              "the sum keeps an error of about u × max term, whatever K: float64 loses its tenth digit from ρT ≈ "
              f"{_span(th, 'float64_10')} and every digit from ρT ≈ {_span(th, 'float64_0')}; ten-digit "
              f"arithmetic (the paper's word) keeps five digits only below ρT ≈ {_span(th, 'ten_5')} and none "
              f"from ρT ≈ {_span(th, 'ten_0')}. The count grows linearly, terms ≈ {a:.0f} + {s:.2f} ρT for "
              "ρT ≥ 10. The a-priori count from the tail bound at ‖M‖₁T (`orbits.series.terms_for`, 1e-10) is "
              "within a few terms of the rule for short segments and pessimistic by up to ‖M‖₁/ρ for long ones. "
              "Below ρT ≈ 10 the float64 error (~1e-13) is the truncation's — the ten-digit rule doing what it "
              "promises — and above it the rounding of the largest term (series.png, middle). "
              + (f"{len(overflow)} float64 runs overflowed (B_m ~ ρ^m leaves the float64 range before the terms decay; "
                 f"first at ρT = {overflow['rhoT'].min():.3g}, K = {overflow.loc[overflow['rhoT'].idxmin(), 'K']:g})."
                 if len(overflow) else "No float64 run overflowed (B_m ~ ρ^m stays in range up to ρT = 100 here)."), ""]
    return lines, df


def terms_fit(df: pd.DataFrame) -> tuple[float, float]:
    """(a, s) of terms ≈ a + s ρT, least squares over the float64 runs with ρT ≥ 10."""
    g = df[(df["rhoT"] >= 10) & ~df["overflow"]]
    s, a = np.polyfit(g["rhoT"], g["terms"], 1)
    return float(a), float(s)


def _span(th: dict, key: str) -> str:
    values = [t[key] for t in th.values()]
    return f"{min(values):.3g}–{max(values):.3g}"


def thresholds(df: pd.DataFrame) -> dict[float, dict[str, float]]:
    """Per K, the ρT where the float64 error first exceeds 1e-10 and 1e-1 (no digit), and where the
    ten-digit error exceeds 1e-5 and 1e-1 (log-linear interpolation between grid points)."""
    out = {}
    for K, g in df.groupby("K"):
        g = g.sort_values("rhoT")
        f64 = g["err_float64"].where(~g["overflow"], np.inf).to_numpy()
        out[K] = {"float64_10": crossing(g["rhoT"].to_numpy(), f64, 1e-10),
                  "float64_0": crossing(g["rhoT"].to_numpy(), f64, 1e-1),
                  "ten_5": crossing(g["rhoT"].to_numpy(), g["err_ten_digit"].to_numpy(), 1e-5),
                  "ten_0": crossing(g["rhoT"].to_numpy(), g["err_ten_digit"].to_numpy(), 1e-1)}
    return out


def crossing(x: np.ndarray, y: np.ndarray, level: float) -> float:
    """The first x at which y rises through ``level`` (log-linear between grid points; NaN if never)."""
    above = np.nonzero(y > level)[0]
    if not above.size:
        return np.nan
    i = int(above[0])
    if i == 0 or not np.isfinite(y[i]):
        return float(x[i])
    return float(np.interp(np.log10(level), np.log10([max(y[i - 1], 1e-300), y[i]]), x[i - 1:i + 1]))


def _int(v: float) -> str:
    return "overflow" if not np.isfinite(v) else str(int(v))


# ------------------------------------------------------------------ 6.3 cost
def best_time(fn, quick: bool) -> float:
    """The fastest of several timeit runs, per call (s)."""
    number = 20 if quick else 200
    return min(timeit.repeat(fn, number=number, repeat=3 if quick else 7)) / number


def section_cost(out: Path, orbit: orbits.Orbit, quick: bool) -> list[str]:
    P, rows = orbit.params, []
    k = next(i for i, s in enumerate(orbit.signature) if s.mode == "slip_charge")
    x, T_cycle = orbit.states[k], float(orbit.durations[k])
    A, b = parts("slip_charge", P)
    M, z = augmented(A, b), np.append(x, 1.0)
    pv = SYSTEM.param_values(P)
    flows = {flow: functions_of(s).flow_numeric("slip_charge") for flow, s in SYSTEMS.items()}
    for label, T in (("the cycle's region 1", T_cycle), ("ρT = 10", 10.0 / spectral_radius(A))):
        r = series.series_solution(A, b, x, T)
        t_series = best_time(lambda T=T: series.series_solution(A, b, x, T), quick)
        t_scipy = best_time(lambda T=T: sla.expm(M * T) @ z, quick)
        t_sx = {flow: best_time(lambda f=f, T=T: f(x, T, pv), quick) for flow, f in flows.items()}
        rows.append({"case": label, "T": T, "terms": r.terms, "series_numpy_s": t_series, "scipy_expm_s": t_scipy,
                     "ratio_numpy": t_series / t_scipy, "sx_series_s": t_sx["series"], "sx_expm_s": t_sx["expm"],
                     "ratio_sx": t_sx["series"] / t_sx["expm"],
                     "sx_series_instructions": flows["series"].function.n_instructions(),
                     "sx_expm_instructions": flows["expm"].function.n_instructions()})
    df = pd.DataFrame(rows)
    df.to_csv(out / "series_cost.csv", index=False)
    lines = ["### 6.3 Cost against the matrix exponential", "",
             "| case | T | terms | series, NumPy (µs) | SciPy expm (µs) | ratio | CasADi flow: series (µs) | expm (µs) | ratio | "
             "graph instructions, series / expm |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['case']} | {r['T']:.4g} | {r['terms']} | {1e6 * r['series_numpy_s']:.1f} | "
                     f"{1e6 * r['scipy_expm_s']:.1f} | {r['ratio_numpy']:.2g} | {1e6 * r['sx_series_s']:.1f} | "
                     f"{1e6 * r['sx_expm_s']:.1f} | {r['ratio_sx']:.2g} | {r['sx_series_instructions']} / "
                     f"{r['sx_expm_instructions']} |")
    return lines + ["", "The NumPy series is the paper's procedure (B_m, then the Beta-integral sum, stopped by the ten-digit "
                    "rule), one interpreted step per term; SciPy's expm is Padé with scaling and squaring in compiled code. "
                    "The CasADi flows (state, Jacobian and rate in one call, what find_orbit evaluates) are the graph of "
                    "`affine_flow=\"series\"` — the series on T/2⁴⁰ and 40 squarings — against the Taylor graph of "
                    "`orbits.expm`: the squarings dominate both, so they cost the same.", ""]


# ------------------------------------------------------------------ 6.4 find_orbit with the series flow
def section_orbits(out: Path, quick: bool) -> tuple[list[str], orbits.Branch]:
    """The cycles and their continuations in η with both flows; returns the matrix-exponential branch at
    α/δ = 0.05 (for 6.5)."""
    rows, branches = [], {}
    for alpha, eta in ((0.05, 0.1),) if quick else ((0.02, 0.1), (0.05, 0.1), (0.08, 0.05)):
        params = {"alpha": alpha, "eta": eta}
        row = {"alpha/delta": alpha, "eta/delta": eta}
        for flow in SYSTEMS:
            t0 = time.perf_counter()
            o = hunting(params, flow)
            b = branches[alpha, flow] = orbits.continuation(o, "eta", (0.001, 5.0), ds_max=1.0, progress=False)
            graze = [e.value for e in b.events if e.kind == "grazing" and e.point.signature[e.segment].event == "stop"]
            row.update({f"period_{flow}": o.period, f"mu_{flow}": o.multipliers[0].real, f"residual_{flow}": o.residual,
                        f"eta_cr_{flow}": graze[0] if graze else np.nan, f"seconds_{flow}": time.perf_counter() - t0,
                        f"signature_{flow}": str(o.signature)})
        rows.append(row)
    df = pd.DataFrame(rows)
    df.to_csv(out / "series_orbits.csv", index=False)
    lines = ["### 6.4 find_orbit and continuation with `affine_flow=\"series\"`", "",
             "| α/δ | η/δ | period (expm) | period (series) | difference | μ difference | η_cr/δ (expm) | η_cr/δ (series) | "
             "difference | time expm / series (s) |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['alpha/delta']:g} | {r['eta/delta']:g} | {r['period_expm']:.14g} | {r['period_series']:.14g} | "
                     f"{r['period_series'] - r['period_expm']:.1e} | {r['mu_series'] - r['mu_expm']:.1e} | "
                     f"{r['eta_cr_expm']:.12f} | {r['eta_cr_series']:.12f} | {r['eta_cr_series'] - r['eta_cr_expm']:.1e} | "
                     f"{r['seconds_expm']:.2f} / {r['seconds_series']:.2f} |")
    return lines + ["", "Each row: the cycle from rest with zero error at (α, η), then the continuation in η (both ways, "
                    "down to η/δ = 0.001 and up to the grazing of the stop event, η_cr), once with each flow on otherwise "
                    "identical systems (`system.affine_flow = \"series\"`). The times include building the flow graphs.",
                    ""], branches[CYCLE["alpha"], "expm"]


# ------------------------------------------------------------------ 6.5 dead-zone against terms
def section_deadzone(out: Path, branch: orbits.Branch) -> tuple[list[str], pd.DataFrame]:
    rows = []
    for point in sorted(branch.points, key=lambda q: q.value):
        P = point.params
        slip = [(s.mode, x, T) for s, x, T in zip(point.signature, point.states, point.durations)
                if s.mode.startswith("slip")]
        terms = [series.mode_series(SYSTEM, m, x, T, P).terms for m, x, T in slip]
        rows.append({"eta/delta": point.value, "period": point.period, "slip_regions": len(slip),
                     "slip_time": sum(T for _, _, T in slip), "longest_region": max(T for _, _, T in slip),
                     "terms_total": sum(terms), "terms_max": max(terms)})
    df = pd.DataFrame(rows)
    df.to_csv(out / "series_deadzone.csv", index=False)
    lines = ["### 6.5 \"The smaller the dead-zone the less the number of terms required\"", "",
             f"The hunting cycles of the continuation at α/δ = {CYCLE['alpha']} (6.4), every other point; each slip region "
             "summed once from its start over its whole duration (the last of the paper's trial evaluations).", "",
             "| η/δ | period | slip regions | slip time | longest region | terms, all slip regions | most in one region |",
             "|---|---|---|---|---|---|---|"]
    for r in rows[::2] + ([rows[-1]] if len(rows) % 2 == 0 else []):
        lines.append(f"| {r['eta/delta']:g} | {r['period']:.6g} | {r['slip_regions']} | {r['slip_time']:.4g} | "
                     f"{r['longest_region']:.4g} | {r['terms_total']} | {r['terms_max']} |")
    trend = np.corrcoef(df["eta/delta"], df["terms_total"])[0, 1]
    return lines + ["", f"Correlation of the terms per cycle with η/δ: {trend:+.2f}; with the slip time: "
                    f"{np.corrcoef(df['slip_time'], df['terms_total'])[0, 1]:+.2f}. The count follows the duration of the "
                    "slip regions (6.2: linear in ρT); the dead-zone enters only through it.", ""], df


def figure(out: Path, growth: pd.DataFrame, regions: pd.DataFrame, deadzone: pd.DataFrame) -> None:
    fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(15, 4.4))
    for i, (K, g) in enumerate(growth.groupby("K")):
        ax.loglog(g["T"], g["terms"], "o-", color=f"C{i}", ms=3, label=f"K = {K:g} (ρ = {g['rho'].iloc[0]:.3g})")
        bx.loglog(g["rhoT"], np.maximum(g["err_float64"], 1e-17), "o-", color=f"C{i}", ms=3, label=f"float64, K = {K:g}")
        bx.loglog(g["rhoT"], np.maximum(g["err_ten_digit"], 1e-17), "s--", color=f"C{i}", ms=3, mfc="none",
                  label=f"ten digits, K = {K:g}")
        bx.loglog(g["rhoT"], np.minimum(U * g["largest_over_result"], 1e3), ":", color=f"C{i}", lw=1,
                  label="u · max term / ‖x‖ (float64)" if i == 0 else None)
    slip = regions[regions["segment"].str.startswith("slip")]
    ax.loglog(slip["duration"], slip["terms"], "k*", ms=9, label="the cycle's slip regions (K = 2)")
    ax.set_title("terms to the ten-digit rule", fontsize=9)
    ax.legend(fontsize=7)
    bx.axhline(1e-10, color="grey", lw=0.6)
    bx.axvspan(slip["rhoT"].min(), slip["rhoT"].max(), color="0.85", label="the cycle's slip regions")
    bx.set_ylim(1e-17, 1e3)
    bx.set_xlabel("ρT (spectral radius × duration, dimensionless)")
    bx.set_ylabel("relative error of x(T) against 50 digits")
    bx.set_title("cancellation: alternating terms of size e^(ρT)", fontsize=9)
    bx.legend(fontsize=6, ncol=2)
    cx.plot(deadzone["eta/delta"], deadzone["terms_total"], "o-", label="all slip regions of the cycle")
    cx.plot(deadzone["eta/delta"], deadzone["terms_max"], "s--", label="most in one region")
    cx.set_title(f"terms per cycle, α/δ = {CYCLE['alpha']}", fontsize=9)
    cx.set_xlabel("dead-zone half-width η/δ")
    cx.set_ylabel("terms summed (ten-digit rule)")
    cx.legend(fontsize=7)
    finish(fig, out / "series.png", ax, "segment duration T (normalised time)", "terms summed")


def section_series(out: Path, quick: bool) -> list[str]:
    """Section 6 (Markdown lines); writes series_*.csv and series.png."""
    orbit = hunting(CYCLE)
    lines = ["## 6. The paper's method: Volterra equations summed as series (eqs. 10–13, Appendices A–C)", "",
             "Each linear region is a Volterra equation of the second kind, c = F − K∗c, with the polynomial kernel "
             "K(s) = Σ A_k s^k/k! of its n-th order equation; its solution c = F + L∗F uses the resolvent kernel "
             "L(s) = Σ B_m s^m/m!, whose coefficients follow from B_m = −A_m − Σ A_k B_{m−1−k} (eq. 13, B2). "
             "`orbits.series` implements it for any affine mode (the A_k are the coefficients of det(pI − A), the "
             "forcing follows from the initial state), numerically with the paper's ten-digit truncation and as the "
             "CasADi flow `HybridSystem(affine_flow=\"series\")` that find_orbit and continuation use.", ""]
    lines += section_regions(out, orbit)
    k = next(i for i, s in enumerate(orbit.signature) if s.mode == "slip_charge")
    grown, growth = section_growth(out, orbit.states[k], quick)
    lines += grown + section_cost(out, orbit, quick)
    found, branch = section_orbits(out, quick)
    dz_lines, deadzone = section_deadzone(out, branch)
    lines += found + dz_lines
    figure(out, growth, pd.read_csv(out / "series_regions.csv"), deadzone)
    return lines


def claims_series(out: Path) -> list[tuple[str, str, str]]:
    """(the paper's claim, what was computed, the verdict), read back from the series_*.csv tables."""
    regions = pd.read_csv(out / "series_regions.csv")
    slip = regions[regions["segment"].str.startswith("slip")]
    growth = pd.read_csv(out / "series_terms.csv")
    th = thresholds(growth)
    cost = pd.read_csv(out / "series_cost.csv")
    orb = pd.read_csv(out / "series_orbits.csv")
    dz = pd.read_csv(out / "series_deadzone.csv").sort_values("eta/delta")
    paper_dev = float(max(slip["kernel_vs_paper"].max(), slip["forcing_vs_paper"].max()))
    period_gap = float(np.max(np.abs(orb["period_series"] - orb["period_expm"])))
    eta_gap = float(np.max(np.abs(orb["eta_cr_series"] - orb["eta_cr_expm"])))
    f64_10 = [t["float64_10"] for t in th.values()]
    f64_0 = [t["float64_0"] for t in th.values()]
    ten_5 = [t["ten_5"] for t in th.values()]
    trend = float(np.corrcoef(dz["eta/delta"], dz["terms_total"])[0, 1])
    a, s = terms_fit(growth)
    return [
        ("Each region's equation becomes a Volterra equation of the second kind with kernel "
         "K = (K_v + T_d) + (t − λ) + (t − λ)²/(2T_i) and forcing b₀ + b₁t + b₂t²/2 (C2–C9).",
         f"the kernel of every slip region of the cycle (det(pI − A) of the model's matrices) and the forcing of ė from "
         f"its start state equal C4–C9 to {paper_dev:.0e} (C3 prints e₀ where C5 has ė₀; the dead zone has A₂ = 0, C6)",
         "confirmed" if paper_dev < 1e-12 else "differs: see series_regions.csv"),
        ("The resolvent L is a convergent infinite series and (11) gives the solution; the series is truncated when a "
         "term is zero to ten digits.",
         f"on the cycle's slip regions (ρT ≤ {slip['rhoT'].max():.2g}) the rule stops after {slip['terms'].min()}–"
         f"{slip['terms'].max()} terms, with relative error {slip['err_float64'].max():.1e} in float64 and "
         f"{slip['err_ten_digit'].max():.1e} in ten-digit arithmetic (SciPy's expm: {slip['err_scipy_expm'].max():.1e})",
         "confirmed for the paper's regions: short enough (ρT of a few) for ten-digit arithmetic to keep "
         f"{-np.log10(slip['err_ten_digit'].max()):.1f} digits"),
        ("The terms 'may be easily evaluated by a digital computer'.",
         f"the terms peak near e^(ρT): float64 keeps ten digits only below ρT ≈ {min(f64_10):.3g}–{max(f64_10):.3g} and "
         f"none from ρT ≈ {min(f64_0):.3g}–{max(f64_0):.3g}; ten-digit arithmetic keeps five only below ρT ≈ "
         f"{min(ten_5):.3g}–{max(ten_5):.3g} (K = {', '.join(f'{k:g}' for k in th)}); the count grows like "
         f"{a:.0f} + {s:.2f} ρT",
         "qualified: easy, but only on short regions; a long or stiff region needs splitting, and then the series is "
         "the Taylor kernel of scaling and squaring"),
        ("(Implicit) the series replaces root finding for the solution of each region.",
         f"as today's flow: `affine_flow=\"series\"` (the series on T/2⁴⁰, squared) gives the same hunting cycles as "
         f"the matrix exponential (periods to {period_gap:.0e}, η_cr to {eta_gap:.0e}); the paper's NumPy procedure costs "
         f"{_range(cost['ratio_numpy'])}× SciPy's expm, the CasADi graphs {_range(cost['ratio_sx'])}× the Taylor graph",
         "confirmed as an independent check of the exact flow; no gain over the matrix exponential"
         if period_gap < 1e-10 and eta_gap < 1e-9 else "the two flows disagree: see series_orbits.csv"),
        ("The smaller the dead-zone the less the number of terms required.",
         f"terms over the slip regions of the cycle at α/δ = 0.05, from η/δ = {dz['eta/delta'].min():.3g} to "
         f"{dz['eta/delta'].max():.4g} (η_cr): {int(dz['terms_total'].iloc[0])} to {int(dz['terms_total'].iloc[-1])} "
         f"(range {int(dz['terms_total'].min())}–{int(dz['terms_total'].max())}, correlation with η {trend:+.2f}); the "
         f"slip time goes from {dz['slip_time'].iloc[0]:.4g} to {dz['slip_time'].iloc[-1]:.4g}",
         "confirmed: the count grows with η, through the slip time" if trend > 0.5 else
         "not borne out: the count follows the slip time, not the dead-zone"),
    ]


def _range(values: pd.Series) -> str:
    lo, hi = f"{values.min():.2g}", f"{values.max():.2g}"
    return lo if lo == hi else f"{lo}–{hi}"
