"""Ruderman: integral action with a Coulomb relay — stick–slip convergence, and no limit cycle.

    python -m orbits.studies.ruderman [--quick] [--out out/ruderman]

Writes PNG figures, CSV tables and summary.md. Units are the paper's (normalised by the mass).

Sections: (1) the paper's four parameter sets: phase portraits in (x2, x1) with the stiction region
S0 and time series of x2 (Figs. 4–8); (2) the closed-form slipping solutions of Appendix B against
the exact flow, with the misprints found; (3) the stick–slip return map from one entry into S0 to the
next, its fixed points and contraction, and the number of stick–slip cycles; (4) the request for a
stick–slip cycle answered by ``find_orbit``, and the reason none exists; (4b) a census of periodic
orbits (``orbits.census``) over a box of starts per parameter set, which finds none, and what it
searched; (5) charts that classify the convergence over (b, c) and over root placements, with the GAS
boundary ab = c; (6) the fourth-order plant the paper leaves for the future (``ruderman_fourth.py``),
whose stick–slip cycle its census finds.
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import scipy.linalg as sla  # noqa: E402

import orbits  # noqa: E402
from orbits.models.ruderman import INITIAL_CONDITIONS, PARAMETER_SETS, initial_mode, ruderman, stiction_lines  # noqa: E402
from orbits.studies.ruderman_fourth import claims_fourth_order, section_fourth_order  # noqa: E402
from orbits.studies.study_tools import finish, study_main  # noqa: E402

SYSTEM = ruderman()
"""One system for all parameter values (its Functions are built once)."""
HORIZON = {1: 60.0, 2: 60.0, 3: 40.0, 4: 1.0}


def linear_parts(a, b, c, gamma):
    A = np.array([[0, 1, 0], [0, 0, 1], [-c, -b, -a]], dtype=float)
    return A, np.array([0, 0, 1.0])


# ------------------------------------------------------------------ 1. figures of the paper
def section_portraits(out: Path) -> list[str]:
    lines = ["## 1. The four parameter sets", "",
             "| set | a, b, c, γ | roots | initial state | stick phases | final state |", "|---|---|---|---|---|---|"]
    figs = {"fig4_phase_set1": [1], "fig6_phase_sets2_3": [2, 3], "fig8_phase_set4": [4]}
    series = {}
    for name, sets in figs.items():
        fig, ax = plt.subplots(figsize=(6.5, 4.8))
        for k in sets:
            P = PARAMETER_SETS[k]
            x2 = np.linspace(-3, 3, 2)
            hi, lo = stiction_lines(x2, P["b"], P["c"], P["gamma"])
            ax.fill_between(x2, lo, hi, color=f"C{k}", alpha=0.12, label=f"S0 of set {k}")
            for x0 in INITIAL_CONDITIONS[k]:
                ents, sim = entries(P, x0, HORIZON[k])
                series[(k, x0)] = sim
                ax.plot(sim.x[:, 1], sim.x[:, 0], "-" if k != 3 else "-.", lw=1)
                sticks = len(ents)
                roots = ", ".join(f"{r:.4g}" for r in np.roots([1, P["a"], P["b"], P["c"]]))
                lines.append(f"| {k} | {P['a']}, {P['b']}, {P['c']}, {P['gamma']} | {roots} | {x0} | {sticks} | "
                             f"{np.round(sim.final_state, 6).tolist()} |")
        span = max(abs(v) for k in sets for x0 in INITIAL_CONDITIONS[k] for v in series[(k, x0)].x[:, 1])
        height = max(abs(v) for k in sets for x0 in INITIAL_CONDITIONS[k] for v in series[(k, x0)].x[:, 0])
        ax.set_xlim(-1.1 * span, 1.1 * span)
        ax.set_ylim(-1.2 * height, 1.2 * height)
        ax.set_xlabel("x2 = y' (displacement)")
        ax.set_ylabel("x1 = y (integral state)")
        ax.set_title(f"phase portraits, sets {sets}; shaded: stiction region S0")
        ax.legend(fontsize=7)
        finish(fig, out / f"{name}.png")
    for name, sets, log in (("fig5_x2_set1", [1], False), ("fig7_x2_sets2_3", [2, 3], False), ("fig8_x2_set4", [4], False),
                            ("fig8_x2_set4_log", [4], True)):
        fig, ax = plt.subplots(figsize=(6.5, 3.6))
        for k in sets:
            for x0 in INITIAL_CONDITIONS[k]:
                sim = series[(k, x0)]
                y = np.abs(sim.x[:, 1]) if log else sim.x[:, 1]
                (ax.semilogy if log else ax.plot)(sim.t, y, lw=1, label=f"set {k}, x(0) = {x0}")
        ax.set_xlabel("time t")
        ax.set_ylabel("|x2|" if log else "x2")
        ax.legend(fontsize=6)
        finish(fig, out / f"{name}.png")
    rows = [{"set": k, "x0": str(x0), "t": t, "x1": x[0], "x2": x[1], "x3": x[2]}
            for (k, x0), sim in series.items() for t, x in zip(sim.t[::5], sim.x[::5])]
    pd.DataFrame(rows).to_csv(out / "trajectories.csv", index=False)
    lines += ["", "Against the paper: it reports one stick–slip cycle for every initial condition of Table 1. Here "
              "con. 3 (0, 1.5152, 0) and con. 4 (0, 2.5, 0) converge exponentially without ever sticking: x3 stays "
              "negative after the start (checked independently with solve_ivp and a sign function, no upward zero of "
              "x3 in 200 time units). Sets 2 and 4 keep sticking for ever (section 3); set 3 sticks once."]
    return lines + ["", "Stick phases include a start inside S0 and are counted while |x2| at entry exceeds 1e-9 of the "
                    "initial scale: below that the state sits at the attraction point (±γ/c, 0, 0), which lies on the "
                    "border of S0, and further switches are rounding; the simulation stops there.", ""]


# ------------------------------------------------------------------ 2. Appendix B
def appendix_b_real(t, C, Gamma, lam):
    """Eqs. (31)–(33) as printed: x1 = −Γ/(λ1λ2λ3) + K1 e^{−λ1 t} − K2 e^{−λ2 t} + K3 e^{−λ3 t}."""
    l1, l2, l3 = lam
    C1, C2, C3 = C
    P = l1 * l2 * l3
    K1 = (Gamma + C3 * l1 + C2 * l1 * (l2 + l3) + C1 * P) / (l1 * (l1 - l2) * (l1 - l3))
    K2 = (Gamma + C3 * l2 + C2 * l2 * (l1 + l3) + C1 * P) / (l2 * (l1 - l2) * (l2 - l3))
    K3 = (Gamma + C3 * l3 + C2 * l3 * (l1 + l2) + C1 * P) / (l3 * (l1 - l3) * (l2 - l3))
    return -Gamma / P + K1 * np.exp(-l1 * t) - K2 * np.exp(-l2 * t) + K3 * np.exp(-l3 * t)


def appendix_b_complex(t, C, Gamma, l1, w0, dl, *, printed: bool):
    """Eq. (35). ``printed``: γ where the text has γ (not Γ = γ sign x3) and the exponents read as the extracted
    text has them, e^{−ω0 t}(δ ∓ √(δ²−1)); otherwise Γ and e^{−ω0 (δ ∓ √(δ²−1)) t}."""
    C1, C2, C3 = C
    g = abs(Gamma) if printed else Gamma
    s = np.sqrt(complex(dl * dl - 1))
    K4 = C3 * w0 + dl * g + g * s + C2 * l1 * w0 + C2 * dl * w0**2 + C2 * w0**2 * s + C1 * l1 * w0**2 * (dl + s)
    K5 = C3 * w0 + dl * g - g * s + C2 * l1 * w0 + C2 * dl * w0**2 - C2 * w0**2 * s + C1 * l1 * w0**2 * (dl - s)
    e4 = np.exp(-w0 * t) * (dl - s) if printed else np.exp(-w0 * (dl - s) * t)
    e5 = np.exp(-w0 * t) * (dl + s) if printed else np.exp(-w0 * (dl + s) * t)
    x1 = (-g / (l1 * w0**2)
          + np.exp(-l1 * t) * (C1 * l1 * w0**2 + 2 * C2 * dl * l1 * w0 + g + C3 * l1) / (l1 * (l1**2 - 2 * dl * l1 * w0 + w0**2))
          + K4 * e4 / (2 * w0**2 * s * (l1 - dl * w0 + w0 * s))
          + K5 * e5 / (2 * w0**2 * s * (dl * w0 - l1 + w0 * s)))
    return x1.real


def exact_x1(t, C, Gamma, a, b, c):
    """x1(t) of x''' + a x'' + b x' + c x = −Γ by the matrix exponential (independent of orbits)."""
    A = np.array([[0, 1, 0, 0], [0, 0, 1, 0], [-c, -b, -a, -Gamma], [0, 0, 0, 0]], dtype=float)
    z0 = np.array([*C, 1.0])
    return np.array([(sla.expm(A * ti) @ z0)[0] for ti in t])


def section_appendix_b(out: Path) -> list[str]:
    t = np.linspace(0, 20, 401)
    rows, lines = [], ["## 2. Appendix B against the exact flow", "",
                       "| case | Γ | formula | max |x1 error| on t ∈ [0, 20] |", "|---|---|---|---|"]
    P = PARAMETER_SETS[1]
    lam = -np.sort(np.roots([1, P["a"], P["b"], P["c"]]).real)  # decay rates 0.8, 0.5, 0.2
    for C in [(0.0, 0.5, 0.0), (12.5, 2.5, 0.0), (6.25, 2.5, -4.5)]:
        for Gamma in (P["gamma"], -P["gamma"]):
            err = np.max(np.abs(appendix_b_real(t, C, Gamma, lam) - exact_x1(t, C, Gamma, P["a"], P["b"], P["c"])))
            rows.append({"case": "three real roots (set 1)", "C": str(C), "Gamma": Gamma, "formula": "as printed", "error": err})
    for k in (2, 3):
        P = PARAMETER_SETS[k]
        r = np.roots([1, P["a"], P["b"], P["c"]])
        l1 = -r[np.isreal(r)].real[0]
        pair = r[~np.isreal(r)][0]
        w0, dl = abs(pair), -pair.real / abs(pair)
        for C in [(0.0, 0.3, 0.0), (1.0, 0.3, 0.0)]:
            for Gamma in (P["gamma"], -P["gamma"]):
                ref = exact_x1(t, C, Gamma, P["a"], P["b"], P["c"])
                for printed in (True, False):
                    err = np.max(np.abs(appendix_b_complex(t, C, Gamma, l1, w0, dl, printed=printed) - ref))
                    rows.append({"case": f"real + complex pair (set {k}, ω0 = {w0:.6g}, δ = {dl:.6g})", "C": str(C),
                                 "Gamma": Gamma, "formula": "as printed" if printed else "corrected", "error": err})
    df = pd.DataFrame(rows)
    df.to_csv(out / "appendix_b.csv", index=False)
    for (case, Gamma, formula), g in df.groupby(["case", "Gamma", "formula"], sort=False):
        lines.append(f"| {case} | {Gamma:+g} | {formula} | {g['error'].max():.2e} |")
    P2 = PARAMETER_SETS[2]
    pair = [r for r in np.roots([1, P2["a"], P2["b"], P2["c"]]) if abs(r.imag) > 0][0]
    lines += ["", "Findings:",
              "- Eq. (32) (three real roots) is exact as printed, with λ_i the decay rates (roots −λ_i).",
              "- Eq. (35) writes γ where Γ = γ sign(x3) belongs (in −γ/(λ1 ω0²), in the e^{−λ1 t} numerator and in K4, K5): "
              "as printed it is right only while x3 > 0. Corrected: replace every γ in (35) by Γ.",
              "- The exponents of the K4 and K5 terms must be e^{−ω0 (δ ∓ √(δ²−1)) t}, the complex pair's roots; the "
              "text reads e^{−ω0 t}(δ ∓ √(δ²−1)), which is wrong by O(1) (table).",
              "- The appendix states λ1, λ2, λ3 > 0, but λ1 is a decay rate while λ2,3 = −δω0 ± jω0√(1−δ²) are roots; "
              "section 3 lists roots as negative numbers. With λ1 the decay rate and (34), the corrected (35) matches "
              "the exact flow to rounding.",
              f"- Section 3.2 gives ω0 = 0.8125, δ = 0.2338 for (a, b, c) = (6.4, 3, 4); the roots give ω0 = "
              f"{abs(pair):.4f}, δ = {-pair.real / abs(pair):.4f}.", ""]
    return lines


# ------------------------------------------------------------------ 3. the stick–slip return map
def at_rest(params, scale: float):
    """A stop condition: the state has reached an attraction point (±γ/c, 0, 0) to rounding.

    Those equilibria lie on the border of S0, so near them switches happen at rounding level only."""
    eq = params["gamma"] / params["c"]

    def reached(crossing) -> bool:
        x = crossing.state
        return min(abs(x[0] - eq), abs(x[0] + eq)) + abs(x[1]) + abs(x[2]) < 1e-11 * scale
    return reached


def entries(params, x0, t_end, max_events=4000):
    """Stick phases (t of entry, x2, duration) along a simulation that stops at the equilibrium; a start
    inside S0 counts as the first. Entries with |x2| below 1e-9 of the initial scale are rounding at the
    attraction point (which lies on the border of S0) and are not counted."""
    scale = max(1.0, float(np.max(np.abs(x0))), params["gamma"] / params["c"])
    mode = initial_mode(x0, **params)
    sim = orbits.simulate(SYSTEM, x0, mode, t_end, params, max_events=max_events, until=at_rest(params, scale))
    out = []
    if mode == "stick":
        leave = next((d.t for d in sim.crossings if d.mode == "stick"), np.nan)
        out.append((0.0, float(x0[1]), leave))
    for i, c in enumerate(sim.crossings):
        if c.to == "stick" and abs(c.state[1]) > 1e-9 * scale:
            leave = next((d.t for d in sim.crossings[i + 1:] if d.mode == "stick"), np.nan)
            out.append((c.t, float(c.state[1]), leave - c.t))
    return out, sim


def return_map(params, x2):
    """P(x2): from an entry into S0 with displacement x2 to the next entry (None if it never sticks again).
    The exit state depends on x2 only (eq. 26), so the entry's x1 does not matter: enter on x1 = −b x2/c."""
    x0 = (-params["b"] * x2 / params["c"], x2, 0.0)
    stick = 2 * params["gamma"] / (params["c"] * abs(x2))  # the longest a stick phase can last
    T = 2 * stick + 100.0 / min(np.abs(np.roots([1, params["a"], params["b"], params["c"]]).real))
    sim = orbits.simulate(SYSTEM, x0, "stick", T, params, max_events=200,
                          until=lambda c: c.to == "stick" and c.t > 0)
    last = sim.crossings[-1] if sim.crossings else None
    if last is None or last.to != "stick" or abs(last.state[1]) < 1e-9 * abs(x2):
        return None  # converged onto the attraction point (on the border of S0) without sticking again
    return float(last.state[1])


def scaled_exit_map(a, b, c, gamma):
    """Independent of the simulator: after leaving S0 on b x2 + c x1 = γ with x2 = 1 the slip is linear about
    (γ/c, 0, 0), x − x_eq = e^{At} (−b/c, 1, 0); at its first return to x3 = 0 it is w. Every stick–slip
    step scales: P(x2) = w2 x2, landing inside S0 iff x2 (b w2 + c w1) ∈ (−2γ, 0)."""
    A, _ = linear_parts(a, b, c, gamma)
    v = np.array([-b / c, 1.0, 0.0])
    T = 40.0 / min(np.abs(np.roots([1, a, b, c]).real))
    ts = np.linspace(1e-9, T, 20001)
    E = sla.expm(A * (ts[1] - ts[0]))
    xs = [v]
    for _ in ts[1:]:
        xs.append(E @ xs[-1])
    x3 = np.array([x[2] for x in xs])
    j = np.flatnonzero((x3[1:] >= 0) & (x3[:-1] < 0))
    if j.size == 0:
        return None
    from scipy.optimize import brentq
    t0 = ts[j[0]]
    t_star = brentq(lambda s: (sla.expm(A * (s - t0)) @ xs[j[0]])[2], t0, ts[j[0] + 1], xtol=1e-14)
    w = sla.expm(A * (t_star - t0)) @ xs[j[0]]
    return w, b * w[1] + c * w[0]


def section_return_map(out: Path) -> list[str]:
    lines = ["## 3. The stick–slip return map", "",
             "P maps the displacement x2 at one entry into S0 to x2 at the next. The state where a stick phase ends "
             "depends on x2 only (eq. 26), and the slip that follows is linear about an equilibrium (±γ/c, 0, 0); so P "
             "is linear, P(x2) = ρ x2, wherever the next entry lands in S0. Its only fixed point is x2 = 0.", "",
             "| set | ρ = P(x2)/x2 (simulator) | w2 (matrix exponential) | q = b w2 + c w1 | lands in S0 again? | "
             "fixed points |", "|---|---|---|---|---|---|"]
    rows = []
    for k, P in PARAMETER_SETS.items():
        probes = 0.05 * np.array([1.0, 0.5, 0.1, 0.01]) * P["gamma"] / P["b"]
        ratios = [(x, return_map(P, x)) for x in probes]
        rho = [y / x for x, y in ratios if y is not None]
        semi = scaled_exit_map(P["a"], P["b"], P["c"], P["gamma"])
        w2, q = (semi[0][1], semi[1]) if semi else (np.nan, np.nan)
        again = "no slip reaches x3 = 0 again" if semi is None else ("yes, for all small x2 (q < 0)" if q < 0 else "no (q > 0)")
        rho_txt = " ".join(f"{r:.10f}" for r in rho) if rho else "no second entry"
        lines.append(f"| {k} | {rho_txt} | {w2:.10f} | {q:.6g} | {again} | x2 = 0 only |")
        rows += [{"set": k, "x2": x, "P(x2)": y, "w2": w2, "q": q} for x, y in ratios]
    pd.DataFrame(rows).to_csv(out / "return_map.csv", index=False)
    lines += ["", "| set | initial state | stick–slip cycles (entries into S0) | successive \\|x2\\| ratios | "
              "successive stick-duration ratios |", "|---|---|---|---|---|"]
    seq_rows = []
    for k, P in PARAMETER_SETS.items():
        for x0 in INITIAL_CONDITIONS[k]:
            ents, _ = entries(P, x0, HORIZON[k] * (40 if k == 4 else 4))
            x2 = np.abs([e[1] for e in ents])
            dur = np.array([e[2] for e in ents])
            r = x2[1:] / x2[:-1] if x2.size > 1 else np.array([])
            d = dur[1:] / dur[:-1] if dur.size > 1 else np.array([])
            count = f"{len(ents)}+ (geometric: never ends)" if len(ents) >= 8 and np.ptp(r[-3:]) < 1e-6 else str(len(ents))
            lines.append(f"| {k} | {x0} | {count} | {' '.join(f'{v:.6f}' for v in r[:4])} | "
                         f"{' '.join(f'{v:.4f}' for v in d[:4] if np.isfinite(v))} |")
            seq_rows += [{"set": k, "x0": str(x0), "entry": i, "t": e[0], "x2": e[1], "stick_duration": e[2]}
                         for i, e in enumerate(ents)]
    pd.DataFrame(seq_rows).to_csv(out / "stick_slip_sequences.csv", index=False)
    return lines + ["", "Where the next entry lands in S0 for every small x2 (q < 0) the sequence never ends and converges "
                    "geometrically with ratio |ρ| — the slowly converging stick–slip cycles; otherwise it stops after the "
                    "first cycles and the motion converges exponentially.", ""]


# ------------------------------------------------------------------ 4. non-existence
def stick_slip_signatures(x2: float) -> dict[str, list]:
    lower = [("stick", "stick.exit_up"), ("plus", "stick.down")]
    upper = [("stick", "stick.exit_down"), ("minus", "stick.up")]
    first, second = (lower, upper) if x2 < 0 else (upper, lower)
    return {"one stick phase per period": first, "two stick phases per period": first + second}


def section_nonexistence(out: Path) -> list[str]:
    lines = ["## 4. Is there a stick–slip limit cycle? find_orbit's answer", "",
             "Each request starts from the first entry into S0 of a simulated trajectory, follows the signature once and "
             "solves its shooting equations (IPOPT, then Newton).", "", "| set | signature | answer |", "|---|---|---|"]
    rows = []
    for k, P in PARAMETER_SETS.items():
        x0 = INITIAL_CONDITIONS[k][1 if k == 1 else 0]
        ents, sim = entries(P, x0, HORIZON[k])
        start = next(c.state_after for c in sim.crossings if c.to == "stick")
        for name, sig in stick_slip_signatures(start[1]).items():
            try:
                o = orbits.find_orbit(SYSTEM, sig, x0=start, params=P)
                answer = f"FOUND period {o.period:.6g} (unexpected)"
            except orbits.OrbitsError as exc:
                answer = f"{type(exc).__name__}: {exc}"
            rows.append({"set": k, "signature": name, "answer": answer})
            lines.append(f"| {k} | {name} | {answer[:220]} |")
    pd.DataFrame(rows).to_csv(out / "nonexistence.csv", index=False)
    return lines + ["", "The reason, in the paper's terms: a stick phase ends on a bounding line |b x2 + c x1| = γ at a "
                    "state fixed by x2 alone (eq. 26), and the slip after it is the linear, GAS dynamics (30) about the "
                    "attraction point (±γ/c, 0, 0). A stick–slip cycle would be a fixed point x2* ≠ 0 of the linear return "
                    "map P(x2) = ρ x2 with |ρ| < 1 (section 3): there is none. Successive cycles shrink by |ρ| toward the "
                    "equilibrium; the shooting equations have only the equilibrium (with arbitrary durations) as solution, "
                    "which find_orbit refuses.", ""]


# ------------------------------------------------------------------ 4b. census
def census_starts(k: int, n_box: int, n_stick: int) -> tuple[list[tuple[list[float], str]], orbits.Box]:
    """``n_box`` Sobol starts in a box about the origin (each side 1.5 × the larger of the set's initial conditions
    and its scale γ/c, γ/b, γ/a; mode from the model's regions) and ``n_stick`` at rest in S0 (x3 = 0,
    |b x2 + c x1| < γ: the stiction mode, a set of measure zero a box misses), as (x0, mode) pairs."""
    P = PARAMETER_SETS[k]
    ic = np.abs(np.array(INITIAL_CONDITIONS[k], dtype=float)).max(axis=0)
    half = 1.5 * np.maximum([P["gamma"] / P["c"], P["gamma"] / P["b"], P["gamma"] / P["a"]], ic)
    box = orbits.Box(-half, half, n_box)
    starts = [(x.tolist(), SYSTEM.mode_at(x, P)) for x in box.points()]
    for x2, level in orbits.Box((-half[1], -0.98), (half[1], 0.98), n_stick, seed=1).points():
        starts.append(([float((level * P["gamma"] - P["b"] * x2) / P["c"]), float(x2), 0.0], "stick"))
    return starts, box


def section_census(out: Path, n_box: int, n_stick: int) -> list[str]:
    lines = ["## 4b. A census of periodic orbits: what was searched, and what it cannot show", "",
             f"Per parameter set `orbits.census` runs {n_box} Sobol starts in a box of (x1, x2, x3) (mode from the model's "
             f"regions x3 ≥ 0, x3 ≤ 0) and {n_stick} starts at rest in S0 (x3 = 0, |b x2 + c x1| < γ, the stiction mode), "
             "each simulated forward to the census's horizon with the first-return test, the transient's "
             "near-recurrences solved by Newton as shooting guesses, and deflation on any signature found. In reverse "
             "time the stiction mode is left out (a Filippov sliding mode repels backwards, where solutions are not "
             "unique): the box starts run backwards in the slip modes alone, the starts in S0 not at all.", "",
             "| set | box (half-sides x1, x2, x3) | starts | horizon t | cycles found | what the starts did | reverse "
             "runs | equilibria listed |", "|---|---|---|---|---|---|---|---|"]
    rows = []
    for k, P in PARAMETER_SETS.items():
        starts, box = census_starts(k, n_box, n_stick)
        census = orbits.census(SYSTEM, starts, params=P, progress=False)
        fates = [o.kind for o in census.outcomes]
        went = "; ".join(f"{fates.count(f)} {f}" for f in dict.fromkeys(fates))
        back = [o.reverse if not o.reverse.startswith("skipped") else "not run (stiction)" for o in census.outcomes]
        back = "; ".join(f"{back.count(b)} {b}" for b in dict.fromkeys(back))
        half = ", ".join(f"{v:.4g}" for v in box.hi)
        rows.append({"set": k, "box_half_sides": half, "starts": len(starts), "n_box": n_box, "n_stick": n_stick,
                     "t_max": census.searched["t_max"], "cycles": len(census.cycles), "went": went,
                     "equilibria_listed": len(census.equilibria), "reverse_runs": back,
                     "reverse": "; ".join(census.searched["reverse_skipped"]),
                     "summary": census.summary()})
        lines.append(f"| {k} | {half} | {len(starts)} | {census.searched['t_max']:.6g} | {len(census.cycles)} | {went} | "
                     f"{back} | {len(census.equilibria)} |")
    pd.DataFrame(rows).to_csv(out / "census.csv", index=False)
    total = sum(r["starts"] for r in rows)
    none = sum(r["cycles"] == 0 for r in rows)
    return lines + ["", f"{none} of {len(rows)} censuses found no cycle ({total} starts in all). Set 1's census, in its own "
                    f"words: {rows[0]['summary']}", "",
                    "What this does and does not show. It shows what these starts did up to the horizon: they went to rest "
                    "at (±γ/c, 0, 0), exponentially or through the geometric stick–slip sequences of section 3 (the "
                    "'undecided' runs sit in ever longer stick phases, whose duration grows like 1/|x2|). It cannot show "
                    "that no cycle exists: a cycle whose basin misses every start, a saddle cycle no run passed near, or "
                    "one slower than the horizon would not be seen. Non-existence is the theorem's: the system is GAS for "
                    "ab > c, and the stick–slip return map is linear, P(x2) = ρ x2 with |ρ| < 1 (section 3), so its only "
                    "fixed point is x2 = 0. The equilibria listed are rest points the runs reached; a run still in its "
                    "contracting stick–slip sequence at the horizon counts as going to rest, with no point listed.", ""]


# ------------------------------------------------------------------ 5. charts
def classify(params, x0=(0.0, 0.5, 0.0)) -> tuple[int, str]:
    """0 exponential without sticking, 1 finitely many stick–slip cycles, 2 an infinite sequence, −1 not GAS."""
    a, b, c = params["a"], params["b"], params["c"]
    if not a * b > c:
        return -1, "not GAS (ab ≤ c)"
    T = 30.0 / min(np.abs(np.roots([1, a, b, c]).real))
    try:
        ents, _ = entries(params, x0, T, max_events=400)
    except orbits.ZenoError:
        ents = None
    if ents is None or len(ents) >= 8:
        return 2, "infinite"
    if not ents:
        return 0, "exponential, no sticking"
    semi = scaled_exit_map(a, b, c, params["gamma"])
    if semi is not None and semi[1] < 0 and len(ents) >= 3:
        return 2, "infinite"
    return 1, f"{len(ents)} cycles"


def section_charts(out: Path, n: int) -> list[str]:
    a, gamma = 1.5, 1.0
    bs, cs = np.linspace(0.1, 3.0, n), np.linspace(0.02, 3.0, n)
    grid = np.array([[classify(dict(a=a, b=b, c=c, gamma=gamma))[0] for b in bs] for c in cs])
    pd.DataFrame([{"b": b, "c": c, "class": grid[j, i]} for j, c in enumerate(cs) for i, b in enumerate(bs)]).to_csv(
        out / "chart_bc.csv", index=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    from matplotlib.colors import ListedColormap
    cmap = ListedColormap(["#dddddd", "#a6dba0", "#fdd49e", "#f4a582"])
    ax.pcolormesh(bs, cs, grid, shading="nearest", cmap=cmap, vmin=-1.5, vmax=2.5)
    ax.plot(bs, a * bs, "k-", lw=1.5, label="GAS boundary ab = c")
    ax.set_ylim(cs[0], cs[-1])
    ax.set_xlabel("b")
    ax.set_ylabel("c")
    ax.set_title(f"a = {a}, γ = {gamma}, x(0) = (0, 0.5, 0): grey not GAS, green exponential,\n"
                 "orange finitely many stick–slip cycles, red an infinite sequence", fontsize=8)
    ax.legend(fontsize=7)
    finish(fig, out / "chart_bc.png")
    # root placement: real root λ1 and complex pair ω0 at δ = 0.2338 (section 3.2), eq. (34)
    dl = 0.2338
    l1s, w0s = np.linspace(0.05, 6.0, n), np.linspace(0.2, 4.0, n)
    placed = np.array([[classify(dict(a=2 * dl * w0 + l1, b=2 * dl * w0 * l1 + w0**2, c=l1 * w0**2, gamma=1.0))[0]
                        for l1 in l1s] for w0 in w0s])
    pd.DataFrame([{"lambda1": l1, "omega0": w0, "class": placed[j, i]} for j, w0 in enumerate(w0s)
                  for i, l1 in enumerate(l1s)]).to_csv(out / "chart_roots.csv", index=False)
    fig, ax = plt.subplots(figsize=(6.5, 4.8))
    ax.pcolormesh(l1s, w0s, placed, shading="nearest", cmap=cmap, vmin=-1.5, vmax=2.5)
    ax.plot(dl * w0s, w0s, "k--", lw=1, label="λ1 = δω0 (real root as close to 0 as the pair)")
    ax.set_xlabel("real root −λ1: λ1")
    ax.set_ylabel("complex pair ω0 (δ = 0.2338)")
    ax.set_title("root placement, γ = 1, x(0) = (0, 0.5, 0); colours as in chart_bc", fontsize=8)
    ax.legend(fontsize=7)
    finish(fig, out / "chart_roots.png")
    counts = {v: int((grid == v).sum()) for v in (-1, 0, 1, 2)}
    return ["## 5. Charts of the convergence", "",
            f"(b, c) at a = 1.5, γ = 1 ({n}×{n}): not GAS {counts[-1]}, exponential without sticking {counts[0]}, "
            f"finitely many stick–slip cycles {counts[1]}, an infinite sequence {counts[2]} (chart_bc.png). Root "
            "placement (λ1, ω0) at δ = 0.2338: chart_roots.png. Every root placement is GAS (ab > c holds for "
            "Hurwitz cubics); infinite sequences need the complex pair to dominate, as the paper concludes.",
            "A point is 'infinite' when 8 or more entries into S0 occur, or when three occur and the scaled exit map "
            "lands in S0 again (q < 0), after which scale invariance repeats the step for ever.", ""]


def sections(out: Path, quick: bool) -> list[str]:
    return (section_portraits(out) + section_appendix_b(out) + section_return_map(out) + section_nonexistence(out)
            + section_census(out, *((16, 8) if quick else (64, 32))) + section_charts(out, 8 if quick else 40)
            + section_fourth_order(out, quick))


def claims(out: Path) -> list[tuple[str, str, str]]:
    """The paper's claims beside the tables the sections wrote."""
    seq = pd.read_csv(out / "stick_slip_sequences.csv")
    ratio = pd.read_csv(out / "return_map.csv").dropna().assign(rho=lambda f: f["P(x2)"] / f["x2"])
    appendix = pd.read_csv(out / "appendix_b.csv").groupby(["case", "formula"])["error"].max()
    answers = pd.read_csv(out / "nonexistence.csv")
    found = int(answers["answer"].str.startswith("FOUND").sum())
    set1 = seq[seq["set"] == 1].groupby("x0")["entry"].max().reindex([str(x) for x in INITIAL_CONDITIONS[1]])
    no_stick = [f"con. {i + 1} {x}" for i, (x, n) in enumerate(set1.items()) if not np.isfinite(n)]
    roots = pd.read_csv(out / "chart_roots.csv")
    infinite = roots[roots["class"] == 2]
    pair_dominant = int((infinite["lambda1"] > 0.2338 * infinite["omega0"]).sum())
    bc = pd.read_csv(out / "chart_bc.csv")
    real = bc[[bool(np.all(np.abs(np.roots([1, 1.5, b, c]).imag) < 1e-12)) for b, c in zip(bc["b"], bc["c"])]]
    printed = appendix.xs("as printed", level="formula")
    w = np.roots([1.0, 6.4, 3.0, 4.0])
    pair = w[np.argmax(w.imag)]
    return [
        ("The system is GAS: no limit cycle, stick–slip or otherwise (describing-function argument, eq. 13).",
         "the stick–slip return map is linear, P(x2) = ρ x2 (ρ = "
         + ", ".join(f"{g['rho'].mean():.10f} for set {k}" for k, g in ratio.groupby("set"))
         + f", |ρ| < 1), so its only fixed point is x2 = 0; find_orbit found {found} orbits in {len(answers)} requests "
         "(equilibrium collapse, IPOPT failure or an unreachable guard, each stated)",
         "confirmed, by the return map rather than harmonic balance" if found == 0 and (ratio["rho"].abs() < 1).all()
         else "NOT confirmed: see the tables"),
        census_claim(out),
        ("Set 1 (three real roots): every initial condition of Table 1 experiences one stick–slip cycle, then "
         "converges exponentially.",
         f"{len(set1) - len(no_stick)} of {len(set1)} initial conditions stick once; {', '.join(no_stick)} never stick "
         "(also checked with solve_ivp)",
         "contradicted for " + " and ".join(x.split(" (")[0] for x in no_stick) if no_stick else "confirmed"),
        ("Set 2 (dominant complex pair) always comes to sustained stick–slip cycles; set 3 (dominant real root) to "
         "only one.",
         f"set 2: {int(seq[seq['set'] == 2]['entry'].max()) + 1} entries and counting, shrinking by |ρ| = "
         f"{abs(ratio[ratio['set'] == 2]['rho'].mean()):.6f}; set 3: "
         f"{int(seq[seq['set'] == 3].groupby('x0')['entry'].max().max()) + 1} stick phase",
         "confirmed: an infinite, geometrically converging sequence — not a cycle"
         if abs(ratio[ratio["set"] == 2]["rho"].mean()) < 1 else "NOT confirmed"),
        ("Only the complex-pair-dominant placements give persistent stick–slip cycles.",
         f"root-placement chart: {len(infinite)} placements give an infinite sequence, {pair_dominant} of them with the "
         f"pair dominant (λ1 > δω0); (b, c) chart: {int((real['class'] == 2).sum())} of {len(real)} three-real-root "
         "points give an infinite sequence",
         "confirmed" if pair_dominant == len(infinite) and not (real["class"] == 2).any() else "not confirmed everywhere"),
        ("Appendix B, eq. (32): the slip solution for three real roots.",
         f"largest error against the matrix exponential {printed.filter(like='real roots').max():.1e}",
         "confirmed (exact)" if printed.filter(like="real roots").max() < 1e-10 else "NOT exact"),
        ("Appendix B, eq. (35): the slip solution for a real root and a complex pair.",
         f"as printed: error up to {printed.filter(like='complex').max():.2g}; corrected (Γ = γ sign x3 for γ, "
         f"exponents e^(−ω0(δ ∓ √(δ²−1))t)): {appendix.xs('corrected', level='formula').max():.1e}",
         "misprinted; the corrected formula is exact"
         if printed.filter(like="complex").max() > 1e-6 > 1e4 * appendix.xs("corrected", level="formula").max()
         else "see appendix_b.csv"),
        ("Section 3.2: the complex pair of set 2 has ω0 = 0.8125, δ = 0.2338.",
         f"from the roots of s³ + 6.4 s² + 3 s + 4: ω0 = {abs(pair):.4f}, δ = {-pair.real / abs(pair):.4f}",
         "confirmed" if abs(abs(pair) - 0.8125) < 5e-5 and abs(-pair.real / abs(pair) - 0.2338) < 5e-5
         else "slightly off (a rounding of the roots)"),
    ] + claims_fourth_order(out)


def census_claim(out: Path) -> tuple[str, str, str]:
    """The claim row of section 4b, read back from census.csv."""
    df = pd.read_csv(out / "census.csv")
    ratio = pd.read_csv(out / "return_map.csv").dropna().assign(rho=lambda f: f["P(x2)"] / f["x2"])
    computed = ("census per parameter set, " + "; ".join(
        f"set {r.set}: {r.starts} starts ({r.n_box} in the box ±({r.box_half_sides}), {r.n_stick} at rest in S0), horizon "
        f"t = {r.t_max:.4g}, {r.cycles} cycles, the starts: {r.went}" for r in df.itertuples())
        + f"; in reverse time left out: {df['reverse'].iloc[0]}")
    none = bool((df["cycles"] == 0).all())
    proof = bool((ratio["rho"].abs() < 1).all())
    return ("No limit cycle exists for any of the four parameter sets (the GAS theorem).", computed,
            "consistent: no census found a cycle. A census cannot prove that none exists (cycles whose basins miss the "
            "starts, saddle cycles, motions beyond the horizon); the proof is the theorem, made concrete by the linear "
            "stick–slip return map P(x2) = ρ x2, |ρ| < 1 (section 3)" if none and proof
            else "NOT consistent: see census.csv and return_map.csv")


def main(argv: list[str] | None = None) -> Path:
    return study_main(__doc__, "out/ruderman", [
        "# Ruderman: integral action with a Coulomb relay", "",
        "Model: `orbits.models.ruderman` (public API; the stiction mode comes from the generic Filippov helper).", ""],
        sections, claims, "ruderman", argv)


if __name__ == "__main__":
    sys.exit(0 if main() else 1)
