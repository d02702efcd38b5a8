"""Section 6 of the Ruderman study: the fourth-order plant the paper leaves for the future.

    y'''' + a3 y''' + a2 y'' + a1 y' + a0 y = −γ sign(y'''),    x = (y, y', y'', y''') (models/ruderman4.py).

The mathematics. On x4 = 0 the relay holds the mass while |s| < γ, s = a2 x3 + a1 x2 + a0 x1; there
x3 is frozen and s(t) = s_e + (a1 x3 + a0 x2) t + a0 x3 t²/2. Let an entry into S0 come from the slip
mode whose equilibrium is q = σ (γ/a0, 0, 0, 0) (σ = +1 from ``minus``, −1 from ``plus``) and write
ξ = x − q, ŝ = s − σγ = a2 ξ3 + a1 ξ2 + a0 ξ1, so that σ ŝ ∈ (−2γ, 0) at the entry.

- *Same-side branch.* If σ ŝ(t) returns to 0 the stick phase ends on the hyperplane ŝ = 0 and the
  slip after it is linear about the same q. Stick flow, exit hyperplane and slip are all linear and
  homogeneous in ξ, and exit and landing times are invariant under ξ → λξ: the entry-to-entry map is
  positively homogeneous of degree 1, P(λξ) = λ P(ξ) (λ > 0) — a cone map. A cycle on this branch
  (one stick phase per period) would be a fixed point ξ* ≠ 0 of a degree-1 map, an invariant direction
  with ratio exactly 1: non-generic.
- *Traverse.* Otherwise ŝ runs through the whole slab to σ ŝ = −2γ and the mass leaves on the far
  side, into the slip about −q. For a small entry |ξ| = ε (ξ3 ≠ 0) this takes t ≈ 2 (γ/(a0 |ξ3|))^½
  while x2 = ξ2 + ξ3 t grows to O(ε^½): the exit state about −q is O(ε^½). So the map is not
  homogeneous and small stick–slip motions grow, while large ones (the relay a small perturbation of
  the Hurwitz linear loop) shrink: a stick–slip cycle through traverses is generic. In order three the
  same traverse ends at a state fixed by x2 alone (eq. 26), ξ_exit = (−b x2/c, x2, 0), linear in the
  entry: that is the step of the paper's argument that does not carry over.

The section measures both branches with ``orbits.simulate``, follows trajectories into the attractor,
asks ``find_orbit`` for cycles with one and with two stick phases per period, and runs a census of
periodic orbits (``orbits.census``) over a box of starts and starts in S0 for each parameter set.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

import orbits  # noqa: E402
from orbits.models.ruderman4 import PARAMETER_SETS_4, hurwitz, roots, ruderman4  # noqa: E402
from orbits.studies.study_tools import finish  # noqa: E402

SYSTEM = ruderman4()
"""One system for all parameter values (its Functions are built once)."""
LANDING = {"stick.exit_up": ("plus", "stick.down"), "stick.exit_down": ("minus", "stick.up")}
"""After a stick phase ends on s = −γ the mass slides in ``plus`` and lands from above, and mirrored."""
NEAR_REST_X3 = 1e-6
"""The displacement of the start 'near rest' (in S0, x2 = x4 = 0): an equilibrium is x3 = 0 there."""


def side_of(crossing: orbits.Crossing) -> int:
    """σ of an entry into S0: +1 when it came from ``minus`` (slip about +γ/a0), −1 from ``plus``."""
    return 1 if crossing.mode == "minus" else -1


def relative(x: np.ndarray, side: int, P: dict) -> np.ndarray:
    """ξ = x − σ (γ/a0, 0, 0, 0)."""
    xi = np.array(x, dtype=float)
    xi[0] -= side * P["gamma"] / P["a0"]
    return xi


def horizon(P: dict, scale: float) -> float:
    """Long enough for one stick phase and one slip from an entry of size ``scale``: a traverse lasts
    about 2 (γ/(a0 |ξ3|))^½, a slip a few time constants of the slowest root."""
    slowest = float(np.min(np.abs(roots(P["a3"], P["a2"], P["a1"], P["a0"]).real)))
    return 20.0 * np.sqrt(P["gamma"] / (P["a0"] * scale)) + 100.0 / slowest


def return_map(P: dict, xi: np.ndarray, side: int) -> tuple[np.ndarray, int, bool]:
    """P: the entry ξ (about σ (γ/a0, 0, 0, 0), in S0) to the next entry, as (ξ' about its own
    equilibrium, its σ', whether the stick phase ended on the same side)."""
    x0 = relative(xi, -side, P)  # the inverse shift
    sim = orbits.simulate(SYSTEM, x0, "stick", horizon(P, float(np.linalg.norm(xi))), P, max_events=20,
                          until=lambda c: c.to == "stick")
    exit_, entry = sim.crossings[0], sim.crossings[-1]
    if entry.to != "stick":
        raise orbits.SimulationError(f"no second entry into S0 from {x0.tolist()}")
    same = (exit_.event == "stick.exit_down") == (side > 0)
    return relative(entry.state_after, side_of(entry), P), side_of(entry), same


def probe(P: dict, xi3: float, scale: float) -> np.ndarray:
    """An entry about +γ/a0 of size ``scale`` with ξ2 = 0 and ŝ = −a2 scale/2 (inside S0): with ξ3 > 0
    its stick phase ends on the same side, with ξ3 < 0 (and then ŝ(t) < 0 for all t) it traverses."""
    xi = np.array([0.0, 0.0, xi3, 0.0]) * scale
    xi[0] = (-0.5 * P["a2"] * scale - P["a2"] * xi[2]) / P["a0"]
    return xi


def cone_map(P: dict, theta: float, r: float) -> tuple[str, float, float]:
    """The branch structure seen from the exit plane Π = {ξ4 = 0, ŝ = 0} about +γ/a0, with
    (ξ2, ξ3) = r (cos θ, sin θ): slip in ``minus``, and then (outcome, θ'', |ξ''|/|ξ|) with outcome

    - "same side": it lands and that stick phase ends on ŝ = 0 again, at (θ'', ratio) on Π;
    - "traverse": it lands and that stick phase crosses S0 (θ'', ratio NaN);
    - "rest": x4 never returns to 0, the slip converges exponentially to (γ/a0, 0, 0, 0) — or it lands
      there at rounding level, since that equilibrium lies on the border of S0 (NaN, NaN)."""
    xi2, xi3 = r * np.cos(theta), r * np.sin(theta)
    x0 = relative([-(P["a1"] * xi2 + P["a2"] * xi3) / P["a0"], xi2, xi3, 0.0], -1, P)
    sim = orbits.simulate(SYSTEM, x0, "minus", horizon(P, r), P, max_events=10, until=lambda c: c.mode == "stick")
    if len(sim.crossings) < 2 or np.linalg.norm(relative(sim.crossings[0].state, 1, P)) < 1e-9 * r:
        return "rest", np.nan, np.nan
    if sim.crossings[1].event != "stick.exit_down":
        return "traverse", np.nan, np.nan
    xi = relative(sim.crossings[1].state, 1, P)
    return "same side", float(np.arctan2(xi[2], xi[1])), float(np.hypot(xi[1], xi[2]) / r)


def exit_directions(P: dict, n: int) -> np.ndarray:
    """Directions θ on Π from which the mass does leave into ``minus``: ŝ rising, a1 sin θ + a0 cos θ > 0."""
    phi = np.arctan2(P["a1"], P["a0"])
    return phi + np.linspace(-np.pi / 2, np.pi / 2, n + 2)[1:-1]


def amplification_exponent(traverses: pd.DataFrame) -> float:
    """k in |ξ'| ∝ |ξ|^k over the traverse probes (least squares in log–log)."""
    return float(np.polyfit(np.log(traverses["entry_size"]), np.log(traverses["next_size"]), 1)[0])


def wrap(angle: float) -> float:
    """An angle difference brought into [−π, π)."""
    return float((angle + np.pi) % (2 * np.pi) - np.pi)


def section_return_map(out: Path, quick: bool) -> tuple[list[str], dict]:
    rows, cone_rows, summary = [], [], {}
    for name, P in PARAMETER_SETS_4.items():
        scale = 1e-3 * P["gamma"] / P["a0"]
        base = probe(P, 1.0, scale)
        landed, defects = None, []
        for lam in (1.0, 0.1, 10.0):
            scaled, _, same = return_map(P, lam * base, 1)
            landed = scaled if landed is None else landed
            defects.append(float(np.max(np.abs(scaled - lam * landed)) / (lam * np.max(np.abs(landed)))))
            rows.append({"set": name, "branch": "same side", "scale": lam * scale, "lambda": lam, "same_side": same,
                         "ratio": np.linalg.norm(scaled) / np.linalg.norm(lam * base), "homogeneity_defect": defects[-1],
                         "entry_size": np.linalg.norm(lam * base), "next_size": np.linalg.norm(scaled)})
        for eps in (1e-2, 1e-4, 1e-6):
            xi = probe(P, -1.0, eps * P["gamma"] / P["a0"])
            nxt, _, same_t = return_map(P, xi, 1)
            rows.append({"set": name, "branch": "traverse", "scale": eps * P["gamma"] / P["a0"], "lambda": np.nan,
                         "same_side": same_t, "ratio": np.linalg.norm(nxt) / np.linalg.norm(xi), "homogeneity_defect": np.nan,
                         "entry_size": np.linalg.norm(xi), "next_size": np.linalg.norm(nxt)})
        thetas = exit_directions(P, 13 if quick else 41)
        for th in thetas:
            outcome, image, ratio = cone_map(P, th, scale)
            after = cone_map(P, image, scale)[0] if outcome == "same side" else ""
            cone_rows.append({"set": name, "theta": th, "outcome": outcome, "theta_next": image, "ratio": ratio,
                              "outcome_next": after})
        cone = pd.DataFrame([c for c in cone_rows if c["set"] == name])
        same_dirs = cone[cone["outcome"] == "same side"]
        summary[name] = dict(defect=max(defects), ratio=float(np.linalg.norm(landed) / np.linalg.norm(base)),
                             exponent=amplification_exponent(pd.DataFrame(rows[-3:])),
                             fractions={k: float((cone["outcome"] == k).mean()) for k in ("same side", "traverse", "rest")},
                             gap=min((abs(wrap(b - a)) for a, b in zip(same_dirs["theta"], same_dirs["theta_next"])),
                                     default=np.nan),
                             again=int((same_dirs["outcome_next"] == "same side").sum()))
    pd.DataFrame(rows).to_csv(out / "fourth_return_map.csv", index=False)
    pd.DataFrame(cone_rows).to_csv(out / "fourth_cone_map.csv", index=False)
    lines = ["### 6.1 The return map: a homogeneous branch that leaks, and traverses that amplify", "",
             "| set | roots | same-side entry: \\|P(ξ)\\|/\\|ξ\\| | homogeneity defect, λ = 0.1, 10 | exit directions on Π: "
             "next stick same side / traverses / slip to rest | same side twice | closest approach \\|θ'' − θ\\| of the cone "
             "map (rad) | traverse: \\|ξ'\\| ∝ \\|ξ\\|^k, k = |", "|---|---|---|---|---|---|---|---|"]
    for name, P in PARAMETER_SETS_4.items():
        s = summary[name]
        r = ", ".join(f"{z.real:.4g}{z.imag:+.4g}j" if abs(z.imag) > 1e-12 else f"{z.real:.4g}"
                      for z in roots(P["a3"], P["a2"], P["a1"], P["a0"]))
        f = s["fractions"]
        gap = "—" if np.isnan(s["gap"]) else f"{s['gap']:.3f}"
        lines.append(f"| {name} | {r} | {s['ratio']:.6f} | {s['defect']:.1e} | {f['same side']:.0%} / {f['traverse']:.0%} / "
                     f"{f['rest']:.0%} | {s['again']} | {gap} | {s['exponent']:.4f} |")
    lines += ["", "The homogeneity defect is max \\|P(λξ) − λP(ξ)\\| / (λ max \\|P(ξ)\\|) at a same-side entry of size "
              "1e-3 γ/a0 (ξ3 > 0). Directions θ on Π are those with ŝ rising at the exit (a1 sin θ + a0 cos θ > 0), "
              f"{13 if quick else 41} of them. Every set is Hurwitz (Routh: a3 a2 > a1, a3 a2 a1 > a1² + a3² a0).", "",
              "The same-side branch is homogeneous of degree 1 to rounding, but it is not invariant: from most exit "
              "directions the next stick phase traverses; where it does not, the cone map sends the direction far from "
              "itself (no invariant direction, hence no ratio to compare with 1) and into the traversing or resting "
              "directions. 'Slip to rest' are exits (near the tangential ones, ŝ' ≈ 0) after which x4 stays negative and "
              "the slip converges exponentially to (γ/a0, 0, 0, 0) — the order-three case without sticking. A traverse "
              "maps an entry of size ε to one of size ∝ ε^k with k ≈ ½ (probes ε = 1e-2, 1e-4, 1e-6 · γ/a0, ξ3 < 0): near "
              "the equilibria the stick–slip motion grows (fourth_return_map.csv, fourth_cone_map.csv).", ""]
    return lines, summary


def stick_slip_signatures(exit_event: str) -> dict[str, list]:
    """One stick phase per period (ending as ``exit_event`` does, then sliding and landing on the same
    side: the homogeneous branch), and two (the second mirrored: a traverse each)."""
    mirror = {"stick.exit_up": "stick.exit_down", "stick.exit_down": "stick.exit_up"}[exit_event]
    first = [("stick", exit_event), LANDING[exit_event]]
    return {"one stick phase per period": first,
            "two stick phases per period": first + [("stick", mirror), LANDING[mirror]]}


def section_find_orbit(out: Path) -> tuple[list[str], dict]:
    lines = ["### 6.2 Is there a stick–slip limit cycle? find_orbit's answer", "",
             "Each request starts from the first entry into S0 after x(0) = (0, 0, 0.5, 0) and follows the signature "
             "once (its first stick phase decides which exit the signature names).", "",
             "| set | signature | answer | period | x3 at entry | \\|μ\\| max | stable |", "|---|---|---|---|---|---|---|"]
    rows, cycles = [], {}
    for name, P in PARAMETER_SETS_4.items():
        sim = orbits.simulate(SYSTEM, [0, 0, 0.5, 0], "minus", horizon(P, 1.0), P, until=lambda c: c.to == "stick")
        start = sim.crossings[-1].state_after
        first_exit = orbits.simulate(SYSTEM, start, "stick", horizon(P, 1e-6), P, until=lambda c: True).crossings[0].event
        for label, sig in stick_slip_signatures(first_exit).items():
            row = {"set": name, "signature": label, "answer": "", "period": np.nan, "x3_entry": np.nan, "mu_max": np.nan,
                   "stable": None}
            try:
                o = orbits.find_orbit(SYSTEM, sig, x0=start, params=P)
                row.update(answer=f"FOUND: {o.signature}", period=o.period, x3_entry=abs(o.states[0][2]),
                           mu_max=float(np.max(np.abs(o.multipliers))), stable=o.is_stable)
                cycles[name] = o
            except orbits.OrbitsError as exc:
                row["answer"] = f"{type(exc).__name__}: {exc}"
            rows.append(row)
            lines.append(f"| {name} | {label} | {row['answer'][:200]} | {row['period']:.6g} | {row['x3_entry']:.6g} | "
                         f"{row['mu_max']:.4g} | {row['stable']} |")
    pd.DataFrame(rows).to_csv(out / "fourth_find_orbit.csv", index=False)
    return lines + ["", "One stick phase per period (the homogeneous branch) is refused: the shooting equations collapse "
                    "onto an equilibrium, as the degree-1 argument predicts. Two stick phases per period — a traverse "
                    "from each side, the odd symmetry x ↦ −x exchanging them — give a verified, stable, symmetric "
                    "stick–slip cycle for every parameter set (\\|μ\\| are the non-trivial Floquet multipliers; the "
                    "zero ones come from the stick phases, which freeze x3 and x4).", ""], cycles


def entry_sequence(P: dict, x0, mode: str, count: int) -> tuple[list[orbits.Crossing], orbits.Simulation]:
    """The first ``count`` entries into S0 from x0 (the simulation stops at the last)."""
    seen = []

    def enough(c: orbits.Crossing) -> bool:
        if c.to == "stick":
            seen.append(c)
        return len(seen) >= count
    sim = orbits.simulate(SYSTEM, x0, mode, 1e3 * horizon(P, 1e-6), P, max_events=4 * count + 10, until=enough)
    return seen, sim


def count_traverses(crossings: list[orbits.Crossing]) -> tuple[int, int]:
    """(stick phases that end on the far side of S0 from the slip that led into them, completed stick
    phases that began with an entry)."""
    count, completed, side = 0, 0, None
    for c in crossings:
        if c.to == "stick":
            side = side_of(c)
        elif c.mode == "stick" and side is not None:
            count += (c.event == "stick.exit_up") == (side > 0)
            completed += 1
    return count, completed


def section_sequences(out: Path, quick: bool, cycles: dict) -> list[str]:
    count = 16 if quick else 40
    starts = {"near rest: (γ/(2a0), 0, 1e-6, 0) in stick":
              lambda P: ([0.5 * P["gamma"] / P["a0"], 0, NEAR_REST_X3, 0], "stick"),
              "(0, 0, 0.5, 0)": lambda P: ([0, 0, 0.5, 0], "minus")}
    if not quick:
        starts["(0, 0, 5, 0)"] = lambda P: ([0, 0, 5.0, 0], "minus")
    lines = ["### 6.3 Stick–slip sequences: convergence onto the cycle, not to rest", "",
             f"| set | x(0) | entries (stopped at {count}) | of the stick phases completed, traverses | "
             "\\|x3\\| at entries 1, 2, 3 … last | last ratio of "
             "successive \\|x3\\| | \\|x3\\| last / cycle − 1 | contraction of \\|x3\\| − x3* per stick phase (geometric mean) | "
             "√\\|μ\\|max of the cycle |", "|---|---|---|---|---|---|---|---|---|"]
    rows, series = [], {}
    for name, P in PARAMETER_SETS_4.items():
        star = cycles[name].states[0][2] if name in cycles else np.nan
        for label, make in starts.items():
            x0, mode = make(P)
            seen, sim = entry_sequence(P, x0, mode, count)
            series[(name, label)] = sim
            x3 = np.abs([c.state[2] for c in seen])
            traverses, completed = count_traverses(sim.crossings)
            dist = np.abs(x3 - abs(star))
            # the asymptotic rate: from where the distance is 1 % of the cycle's size down to rounding
            tail = dist[(dist < 1e-2 * abs(star)) & (dist > 1e-10 * abs(star))]
            rate = float((tail[-1] / tail[0]) ** (1.0 / (tail.size - 1))) if tail.size > 2 else np.nan
            mu = float(np.max(np.abs(cycles[name].multipliers))) if name in cycles else np.nan
            lines.append(f"| {name} | {label} | {len(seen)} | {traverses} of {completed} | "
                         f"{x3[0]:.3g}, {x3[1]:.3g}, {x3[2]:.3g} … "
                         f"{x3[-1]:.6g} | {x3[-1] / x3[-2]:.8f} | {x3[-1] / abs(star) - 1:.1e} | {rate:.4f} | "
                         f"{np.sqrt(mu):.4f} |")
            rows += [{"set": name, "x0": label, "entry": i, "t": c.t, "side": side_of(c), "x1": c.state[0], "x2": c.state[1],
                      "x3": c.state[2], "cycle_x3": abs(star)} for i, c in enumerate(seen)]
    pd.DataFrame(rows).to_csv(out / "fourth_sequences.csv", index=False)
    figure(out, series, cycles)
    return lines + ["", "From rest-like states the stick–slip motion grows (the traverse amplification) and from large "
                    "states it shrinks; both settle on the cycle of 6.2 at the rate its multipliers give (per stick phase "
                    "the half-period map, √\\|μ\\|). The number of stick–slip cycles before exponential convergence is "
                    "therefore not finite: there is no exponential convergence. The cycle scales with γ (x ↦ λx maps "
                    "solutions for γ onto solutions for λγ), so no friction level is small enough to remove it.", ""]


def figure(out: Path, series: dict, cycles: dict) -> None:
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(11, 4.2))
    drawn: set[str] = set()
    for i, ((name, label), sim) in enumerate(series.items()):
        colour = f"C{list(PARAMETER_SETS_4).index(name)}"
        ax.loglog(sim.t[1:], np.maximum(np.abs(sim.x[1:, 2]), 1e-12), lw=0.8, color=colour,
                  ls=("-", "--", ":")[i % 3], label=f"{name}, {label.split(':')[0]}")
        if name in cycles and name not in drawn:
            drawn.add(name)
            o = cycles[name]
            last = sim.t >= sim.t[-1] - o.period  # the run stops at an entry, settled: its last period
            bx.plot(sim.x[last, 2], sim.x[last, 3], color=colour, lw=1.5, label=f"{name}: period {o.period:.4g}")
            bx.plot(o.states[::2, 2], o.states[::2, 3], "o", color=colour, ms=4)
    ax.set_ylim(1e-7, None)
    ax.set_xlabel("time t (log scale: a traverse from near rest takes ~ (γ/(a0 |x3|))^½)")
    ax.set_ylabel("|x3| (displacement)")
    ax.set_title("|x3(t)|: growth from near rest, decay from above, onto the cycle", fontsize=9)
    ax.legend(fontsize=6)
    finish(fig, out / "fig_fourth_order.png", ax=bx, xlabel="x3 = y'' (displacement)", ylabel="x4 = y''' (velocity)",
           title="the last simulated period; dots: find_orbit's stick-phase starts", legend=True, fontsize=9)


def census_starts(P: dict, n_box: int, n_stick: int) -> tuple[list[tuple[list[float], str]], orbits.Box]:
    """``n_box`` Sobol starts in the box |x1| ≤ 2γ/a0, |x2| ≤ 2γ/a1, |x3|, |x4| ≤ 1 (mode from the regions x4 ≥ 0,
    x4 ≤ 0) and ``n_stick`` at rest in S0 (x4 = 0, |s| < γ; x2 and x3 Sobol in the same box), as (x0, mode) pairs."""
    g = P["gamma"]
    box = orbits.Box((-2 * g / P["a0"], -2 * g / P["a1"], -1.0, -1.0), (2 * g / P["a0"], 2 * g / P["a1"], 1.0, 1.0), n_box)
    starts = [(x.tolist(), SYSTEM.mode_at(x, P)) for x in box.points()]
    for x2, x3, level in orbits.Box((box.lo[1], -1.0, -0.98), (box.hi[1], 1.0, 0.98), n_stick, seed=1).points():
        x1 = (level * g - P["a2"] * x3 - P["a1"] * x2) / P["a0"]
        starts.append(([float(x1), float(x2), float(x3), 0.0], "stick"))
    return starts, box


def section_census(out: Path, quick: bool, cycles: dict) -> list[str]:
    n_box, n_stick = (16, 8) if quick else (64, 32)
    lines = ["### 6.4 The census: the cycle found from a box of starts", "",
             f"Per parameter set `orbits.census` runs {n_box} Sobol starts in the box |x1| ≤ 2γ/a0, |x2| ≤ 2γ/a1, |x3| ≤ 1, "
             f"|x4| ≤ 1 and {n_stick} starts at rest in S0 (x4 = 0, |s| < γ), forward (with transient near-recurrences "
             "and deflation) and, from the box, backwards in the slip modes (the stiction mode repels in reverse time "
             "and is left out).", "",
             "| set | starts | horizon t | cycles found | period | find_orbit's (6.2) | \\|Δ state\\| (rotated) | max \\|μ\\| | "
             "stable | found by | share of starts on it | the other starts |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    rows = []
    for name, P in PARAMETER_SETS_4.items():
        starts, _ = census_starts(P, n_box, n_stick)
        census = orbits.census(SYSTEM, starts, params=P, progress=False)
        reference = cycles.get(name)
        row = {"set": name, "starts": len(starts), "n_box": n_box, "n_stick": n_stick, "t_max": census.searched["t_max"],
               "cycles": len(census.cycles), "stable_cycles": len(census.attracting), "period": np.nan,
               "find_orbit_period": reference.period if reference else np.nan, "state_difference": np.nan,
               "mu_max": np.nan, "stable": None, "sources": "", "basin": 0.0}
        kinds = [o.label for o in census.outcomes]
        row["others"] = "; ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds) if not k.startswith("cycle")) or "—"
        if census.cycles:
            c = census.cycles[0]
            row.update(period=c.period, mu_max=float(np.max(np.abs(c.multipliers))), stable=c.is_stable,
                       sources=", ".join(census.sources[0]), basin=census.basin_fractions.get("cycle 0", 0.0))
            k = c.signature.offset(reference.signature) if reference else None
            if k is not None:
                row["state_difference"] = float(np.max(np.abs(c.rotated(k).states - reference.states)))
        rows.append(row)
        lines.append(f"| {name} | {len(starts)} | {row['t_max']:.6g} | {row['cycles']} | {row['period']:.10g} | "
                     f"{row['find_orbit_period']:.10g} | {row['state_difference']:.1e} | {row['mu_max']:.4g} | "
                     f"{row['stable']} | {row['sources']} | {row['basin']:.0%} | {row['others']} |")
    df = pd.DataFrame(rows).assign(period_difference=lambda f: (f["period"] - f["find_orbit_period"]).abs())
    df.to_csv(out / "fourth_census.csv", index=False)
    same = int(((df["cycles"] == 1) & (df["state_difference"] < 1e-8)).sum())
    everyone = int((df["basin"] == 1.0).sum())
    return lines + ["", f"{same} of {len(df)} censuses find exactly one cycle, the symmetric two-phase cycle of 6.2 (the "
                    f"same orbit after rotation, to rounding); in {everyone} of them every start reaches it, from the box "
                    "and from rest in S0 alike: small motions do not die out. What a census cannot show holds here too: "
                    "another cycle whose basin misses all these starts, or a saddle cycle no run passed near, is not "
                    "excluded.", ""]


def section_fourth_order(out: Path, quick: bool) -> list[str]:
    """Section 6: the fourth-order plant (Markdown lines); writes fourth_*.csv and fig_fourth_order.png."""
    for name, P in PARAMETER_SETS_4.items():
        if not hurwitz(P["a3"], P["a2"], P["a1"], P["a0"]):
            raise orbits.ModelError(f"parameter set {name!r} is not Hurwitz")
    lines = ["## 6. Beyond the paper: a fourth-order plant", "",
             "y'''' + a3 y''' + a2 y'' + a1 y' + a0 y = −γ sign(y'''), x = (y, y', y'', y'''): PI²D control of a mass with "
             "Coulomb friction (x3 the displacement, x4 the velocity), the extension the paper suggests. Stiction on x4 = 0 "
             "where |a2 x3 + a1 x2 + a0 x1| < γ, from the generic Filippov helper (`orbits.models.ruderman4`). In stiction "
             "x3 is frozen while x2 and x1 keep integrating, so the exit depends on the whole entry state. Parameter sets "
             "(γ = 1): 'real' (s + 0.2)(s + 0.5)(s + 0.8)(s + 1); 'pair' (s² + 0.32 s + 0.64)(s + 2)(s + 3), a dominant "
             "complex pair; 'real pair' (s + 0.3)(s + 0.5)(s² + 1.2 s + 4), a dominant real pair.", "",
             "The entry-to-entry map is positively homogeneous of degree 1 in ξ = x ∓ (γ/a0, 0, 0, 0) while a stick phase "
             "ends on the side it entered near (no cycle but by a ratio exactly 1); a stick phase that traverses S0 to the "
             "far side breaks the homogeneity: it turns an entry of size ε into an exit of size O(ε^½). Order three has "
             "the same traverse, but there it ends at a state fixed by x2 alone (eq. 26), linear in the entry.", ""]
    found, summary = section_return_map(out, quick)
    lines += found
    found, cycles = section_find_orbit(out)
    lines += found
    return lines + section_sequences(out, quick, cycles) + section_census(out, quick, cycles)


def claims_fourth_order(out: Path) -> list[tuple[str, str, str]]:
    """(the question, what was computed, the verdict), read back from the fourth_*.csv tables."""
    answers = pd.read_csv(out / "fourth_find_orbit.csv")
    found = answers[answers["answer"].str.startswith("FOUND")]
    one = answers[answers["signature"] == "one stick phase per period"]
    seq = pd.read_csv(out / "fourth_sequences.csv")
    last = seq.sort_values("entry").groupby(["set", "x0"]).tail(1)
    settle = float(np.max(np.abs(np.abs(last["x3"]) / last["cycle_x3"] - 1)))
    rmap = pd.read_csv(out / "fourth_return_map.csv")
    same = rmap[rmap["branch"] == "same side"]
    trav = rmap[rmap["branch"] == "traverse"]
    exponents = {k: amplification_exponent(g) for k, g in trav.groupby("set")}
    cone = pd.read_csv(out / "fourth_cone_map.csv")
    leak = cone.groupby("set")["outcome"].apply(lambda o: float((o == "same side").mean()))
    rest = cone.groupby("set")["outcome"].apply(lambda o: float((o == "rest").mean()))
    n_sets = answers["set"].nunique()
    near = seq[seq["x0"].str.startswith("near rest")]
    census = pd.read_csv(out / "fourth_census.csv")
    grown = near.sort_values("entry").groupby("set")["x3"].last().abs()
    return [
        ("Order higher than three (the paper's suggested extension): does a stick–slip limit cycle appear?",
         f"find_orbit found a cycle with two stick phases per period for {found['set'].nunique()} of {n_sets} Hurwitz "
         "parameter sets (" + "; ".join(f"{r.set}: period {r.period:.6g}, |x3| at entry {r.x3_entry:.6g}, max |μ| "
                                        f"{r.mu_max:.3g}" for r in found.itertuples()) + "); every simulated sequence "
         f"({len(last)}) ends within {settle:.1e} (relative) of the cycle's |x3| at entry",
         "yes: a stable, symmetric stick–slip (hunting) cycle with a traverse of S0 in each half-period"
         if found["set"].nunique() == n_sets and found["mu_max"].max() < 1 and settle < 1e-2
         else "not for every set: see fourth_find_orbit.csv"),
        ("The degree-1 (cone-map) argument: a cycle would need an invariant direction with ratio exactly 1.",
         f"same-side branch homogeneous to {same['homogeneity_defect'].max():.1e}; one stick phase per period refused "
         f"{int((~one['answer'].str.startswith('FOUND')).sum())} of {len(one)} times ("
         + "; ".join(sorted({a.split(':')[0] for a in one["answer"]})) + "); but only "
         + ", ".join(f"{v:.0%} ({k})" for k, v in leak.items()) + " of the exit directions give a second same-side stick",
         "holds for the one-phase branch, which is not invariant: it cannot decide convergence"
         if same["homogeneity_defect"].max() < 1e-8 and same["same_side"].all()
         and not one["answer"].str.startswith("FOUND").any()
         else "does not hold: see fourth_return_map.csv"),
        ("Do small stick–slip motions die out (as in order three, where each cycle shrinks by |ρ|)?",
         "a traverse maps an entry of size ε to one of size ∝ ε^k, k = "
         + ", ".join(f"{v:.3f} ({k})" for k, v in exponents.items())
         + "; from x3 = 1e-6 at rest in S0, |x3| at the last entry is " + ", ".join(f"{v:.4g} ({k})" for k, v in grown.items())
         + " (the cycle's: " + ", ".join(f"{v:.4g}" for v in near.groupby("set")["cycle_x3"].first())
         + "); exits on Π after which the slip goes to rest "
         "without sticking again: " + ", ".join(f"{v:.0%} ({k})" for k, v in rest.items()) + " of the directions",
         "no: traverses amplify them (k ≈ ½); the equilibria are not Lyapunov stable, they attract only the motions that "
         "reach them without sticking again"
         if all(abs(v - 0.5) < 0.05 for v in exponents.values()) and (grown > 1e3 * NEAR_REST_X3).all()
         else "see fourth_return_map.csv and fourth_sequences.csv"),
        ("Does the stick–slip cycle of the fourth-order plant appear in a census of periodic orbits (many starts, "
         "forward and backward, no signature given)?",
         "census per set: " + "; ".join(
             f"{r.set}: {r.starts} starts ({r.n_box} in a box, {r.n_stick} at rest in S0), horizon t = {r.t_max:.4g}, "
             f"{r.cycles} cycle{'s' if r.cycles != 1 else ''} (period {r.period:.10g}, find_orbit's {r.find_orbit_period:.10g}, "
             f"states within {r.state_difference:.0e} after rotation), {r.basin:.0%} of the starts on it"
             for r in census.itertuples()),
         "yes: each census finds the one cycle of 6.2 and no other, and every start reaches it"
         if ((census["cycles"] == 1) & (census["state_difference"] < 1e-8) & (census["basin"] == 1.0)).all()
         else "not for every set: see fourth_census.csv"),
    ]
