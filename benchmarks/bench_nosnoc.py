"""nosnoc's periodic stick–slip example beside orbits and the solve_ivp routes a user would script.

The example (nosnoc_py, ``examples/periodic_stick_slip/periodic_stick_slip.py``,
``get_periodic_slip_stick_model_codim1``, run by ``main_codim1``; the file's ``__main__`` runs a three-state
codim-2 variant instead, not this one): a unit mass on a unit spring, lying on a belt
that moves at v_b = 0.2, with a friction force that falls with the slip speed u = x₂ − v_b,

    ẋ₁ = x₂,    ẋ₂ = −x₁ + F(x₂ − v_b),    F(u) = −sign(u) / (1 + |u|),

written by nosnoc as two Stewart fields split by c(x) = x₂ − 0.2:

    f₁ = (x₂, −x₁ + 1/(1.2 − x₂))  where x₂ < 0.2 (the block slower than the belt),
    f₂ = (x₂, −x₁ − 1/(0.8 + x₂))  where x₂ > 0.2.

On the surface x₂ = 0.2 the normal speeds are σ⁻ = 1 − x₁ (from f₁) and σ⁺ = −1 − x₁ (from f₂), so for |x₁| < 1
the surface attracts from both sides and the Filippov motion slides along it with field (0.2, 0): the block
sticks to the belt and rides with it until the spring force reaches the static limit, x₁ = 1, where σ⁻ = 0 and it
leaves tangentially into x₂ < 0.2. Every stick ends at the same point (1, 0.2), so the stick–slip cycle passes
through it and every motion that sticks once is on the cycle from then on (the Floquet multiplier is 0). With the
slip arc from (1, 0.2) under f₁ lasting t_slip until x₂ returns to 0.2 at x₁ = x_e,

    T = t_slip + (1 − x_e) / v_b.

The slip arc has no closed form (the friction is nonlinear in x₂), so the reference integrates it by Taylor
series in mpmath at 30 digits, with the root of x₂ − 0.2 found to the same precision:
t_slip = 4.7033649979421520, x_e = 0.094518907971834623, T = 9.2307704580829789; SciPy's DOP853 at rtol 1e-13
with event location agrees to about 1e-14 (both are computed here, in every run).

nosnoc does not compute a period: the example simulates 40 time units from x₀ = (0.04, −0.01) in 100 steps of
0.4, each step an FESD NLP (Stewart, Radau IIA with n_s = 2 stages, 2 finite elements, Scholtes relaxation,
comp_tol 1e-6). The period is read off its trajectory the two ways its output allows: from one stick entry to
the next (the FESD grid is placed on the entry by construction) and from one stick exit to the next (the last
sliding element's end), stick being an element whose Stewart multipliers θ are both above 1e-3. It runs in a
separate venv (``NOSNOC_PYTHON``, default /tmp/nosnoc_work/venv/bin/python, with ``pip install nosnoc``).
A second nosnoc row tightens it (n_s = 4, comp_tol 1e-10).

The solve_ivp routes start from nosnoc's x₀ and stop when two successive period estimates agree to 1e-10
relative (which a user can check) or when a wall-time budget or the cycle count runs out; the error quoted is
against the reference (which a user cannot check):

- hybrid: slip and stick integrated as separate phases, switched by terminal events (x₂ = 0.2 rising: stick;
  x₁ = 1: slip), the period from successive stick exits — this needs the user to have worked out the sliding
  motion and its exit condition;
- discontinuous: the two fields switched on the sign of c, as the model is written, a section at x₂ = 0: the
  integrator stalls where the motion starts sliding (explicit methods chatter, implicit ones stop on a step
  below the spacing of floating-point numbers);
- smoothed: sign(u) replaced by tanh(u/ε), Radau (the smoothed field is stiff), the same section; the period
  is biased by about 10 ε relative (8.7e-6 at ε = 1e-6, 1.6e-11 at 1e-12), which successive crossings cannot
  reveal: they agree to 1e-10 either way.

orbits takes the system as the two slip modes and ``add_sliding_mode`` between them (the sliding field is
Filippov's convex combination, (x₂, 0) on the surface) and ``find_orbit`` from nosnoc's x₀. Its slip mode is not
affine, so its flow is CVODES's (reltol 1e-12), and that, not the shooting residual (1e-14), sets its period error
(about 5e-11 relative).
"""

from __future__ import annotations

import json
import os
import subprocess
import tempfile
import time
from pathlib import Path

import mpmath
import numpy as np
from common import Row, per_call, print_table
from scipy.integrate import solve_ivp

import orbits

VB = 0.2
X0 = (0.04, -0.01)
REL = 1e-10
"""The period accuracy asked of every route, relative."""
NOSNOC_DEFAULT = "/tmp/nosnoc_work/venv/bin/python"
INSTALL = "nosnoc not installed: python3 -m venv /tmp/nosnoc_work/venv && /tmp/nosnoc_work/venv/bin/pip install nosnoc"


def stick_slip() -> orbits.HybridSystem:
    """The example as a Filippov system: the two slip fields and the sliding (stick) mode between them."""
    sys_ = orbits.HybridSystem(("x", "v"), {"vb": VB}, name="nosnoc_stick_slip")
    x, v = sys_.states
    p = sys_.params
    sys_.add_mode("slow", [v, -x + 1 / (1 + p.vb - v)])
    sys_.add_mode("fast", [v, -x - 1 / (1 - p.vb + v)])
    sys_.add_sliding_mode("stick", v - p.vb, below="slow", above="fast")
    return sys_


def reference_period(digits: int = 30) -> tuple[float, float]:
    """T = t_slip + (1 − x_e)/v_b, the slip arc by mpmath's Taylor series; and the DOP853 (rtol 1e-13) value."""
    with mpmath.workdps(digits):
        vb = mpmath.mpf(VB)
        arc = mpmath.odefun(lambda t, y: [y[1], -y[0] + 1 / (1 + vb - y[1])], 0, [mpmath.mpf(1), vb])
        t_slip = mpmath.findroot(lambda t: arc(t)[1] - vb, mpmath.mpf("4.7"))
        exact = float(t_slip + (1 - arc(t_slip)[0]) / vb)

    def catch_up(t, x):
        return x[1] - VB
    catch_up.terminal, catch_up.direction = True, 1
    r = solve_ivp(_slow, (0, 50), [1.0, VB], method="DOP853", rtol=1e-13, atol=1e-16, events=catch_up)
    return exact, float(r.t_events[0][0] + (1 - r.y_events[0][0][0]) / VB)


def _slow(t, x):
    return [x[1], -x[0] + 1 / (1 + VB - x[1])]


def _fast(t, x):
    return [x[1], -x[0] - 1 / (1 - VB + x[1])]


def _agreed(periods: list[float]) -> bool:
    return len(periods) >= 2 and abs(periods[-1] - periods[-2]) <= REL * abs(periods[-1])


def hybrid_route(method: str, rtol: float = 1e-10, max_cycles: int = 20) -> tuple[float, bool]:
    """Slip and stick as separate solve_ivp phases with terminal events; the period between stick exits."""
    def catch_up(t, x):
        return x[1] - VB
    catch_up.terminal, catch_up.direction = True, 1

    def breakaway(t, x):
        return x[0] - 1.0
    breakaway.terminal, breakaway.direction = True, 1

    t, x, exits = 0.0, np.array(X0), []
    for _ in range(max_cycles):
        r = solve_ivp(_slow, (t, t + 50), x, method=method, rtol=rtol, atol=rtol * 1e-2, events=catch_up)
        t, x = r.t_events[0][0], r.y_events[0][0]
        if abs(x[0]) >= 1:
            raise RuntimeError(f"the block does not stick at x1 = {x[0]:.3g}")
        r = solve_ivp(lambda t, x: [VB, 0.0], (t, t + 50), [x[0], VB], method=method, rtol=rtol,
                      atol=rtol * 1e-2, events=breakaway)
        t, x = r.t_events[0][0], r.y_events[0][0]
        exits.append(t)
        periods = list(np.diff(exits))
        if _agreed(periods):
            return periods[-1], True
    return periods[-1], False


class _Budget(Exception):
    pass


def section_route(rhs, method: str, rtol: float = 1e-10, budget: float = 10.0, t_max: float = 100.0,
                  chunk: float = 10.0) -> dict:
    """Integrate ``rhs`` in chunks from X0, the period between downward crossings of x₂ = 0, until two agree."""
    start = time.perf_counter()
    reached = [0.0]

    def f(t, x):
        if time.perf_counter() - start > budget:
            raise _Budget
        reached[0] = t
        return rhs(t, x)

    def section(t, x):
        return x[1]
    section.direction = -1
    t, x, crossings, message = 0.0, np.array(X0), [], ""
    try:
        while t < t_max:
            r = solve_ivp(f, (t, t + chunk), x, method=method, rtol=rtol, atol=rtol * 1e-2, events=section)
            crossings += list(r.t_events[0])
            if _agreed(list(np.diff(crossings))):
                break
            if r.status != 0:
                message = f"stops at t = {r.t[-1]:.4f}: {r.message}"
                break
            t, x = r.t[-1], r.y[:, -1]
    except _Budget:
        message = f"still at t = {reached[0]:.4f} after {budget:g} s"
    periods = list(np.diff(crossings))
    return {"time": time.perf_counter() - start, "period": periods[-1] if periods else None,
            "agreed": _agreed(periods), "message": message}


def _discontinuous(t, x):
    return _slow(t, x) if x[1] < VB else _fast(t, x)


def _smoothed(eps: float):
    def rhs(t, x):
        u = x[1] - VB
        return [x[1], -x[0] - np.tanh(u / eps) / (1 + abs(u))]
    return rhs


NOSNOC_SCRIPT = r'''
"""nosnoc_py's examples/periodic_stick_slip/periodic_stick_slip.py, main_codim1, without the plots; timed."""
import json, sys, time
from importlib.metadata import version
import numpy as np
import nosnoc
from casadi import SX, horzcat, vertcat

settings, out = json.loads(sys.argv[1]), sys.argv[2]
x = SX.sym("x", 2)
f_11 = vertcat(x[1], -x[0] + 1 / (1.2 - x[1]))
f_12 = vertcat(x[1], -x[0] - 1 / (0.8 + x[1]))
model = nosnoc.NosnocModel(x=x, F=[horzcat(f_11, f_12)], S=[np.array([[-1], [1]])], c=[x[1] - 0.2],
                           x0=np.array([0.04, -0.01]))
opts = nosnoc.NosnocOpts()
opts.use_fesd = True
opts.pss_mode = nosnoc.PssMode.STEWART
opts.irk_scheme = nosnoc.IrkSchemes.RADAU_IIA
opts.N_finite_elements = settings["N_finite_elements"]
opts.n_s = settings["n_s"]
opts.mpcc_mode = nosnoc.MpccMode.SCHOLTES_INEQ
opts.cross_comp_mode = nosnoc.CrossComplementarityMode.SUM_LAMBDAS_COMPLEMENT_WITH_EVERY_THETA
opts.step_equilibration = nosnoc.StepEquilibrationMode.HEURISTIC_MEAN
opts.comp_tol = settings["comp_tol"]
opts.equidistant_control_grid = False
opts.print_level = 0
Tsim, Nsim = settings["Tsim"], settings["Nsim"]
opts.terminal_time = Tsim / Nsim
start = time.perf_counter()
solver = nosnoc.NosnocSolver(opts, model)
looper = nosnoc.NosnocSimLooper(solver, model.x0, Nsim)
looper.run()
results = looper.get_results()
elapsed = time.perf_counter() - start
theta = [np.ravel(element[0]).tolist() for step in results["theta_sim"] for element in step]
with open(out, "w") as f:
    json.dump({"time": elapsed, "t": results["t_grid"].tolist(), "theta": theta,
               "status": sorted({str(s) for s in results["status"]}), "version": version("nosnoc")}, f)
'''

EXAMPLE = {"N_finite_elements": 2, "n_s": 2, "comp_tol": 1e-6, "Tsim": 40.0, "Nsim": 100}
"""main_codim1's settings."""


def run_nosnoc(settings: dict) -> dict | str:
    """Run the example in nosnoc's own venv; its output, or why not."""
    python = os.environ.get("NOSNOC_PYTHON", NOSNOC_DEFAULT)
    if not Path(python).exists():
        return INSTALL
    with tempfile.TemporaryDirectory() as tmp:
        script, out = Path(tmp) / "nosnoc_stick_slip.py", Path(tmp) / "out.json"
        script.write_text(NOSNOC_SCRIPT)
        done = subprocess.run([python, str(script), json.dumps(settings), str(out)], capture_output=True, text=True,
                              timeout=600)
        if done.returncode != 0:
            tail = (done.stderr.strip().splitlines() or ["?"])[-1]
            return f"{INSTALL} ({tail})" if "ModuleNotFoundError" in done.stderr else f"nosnoc failed: {tail}"
        return json.loads(out.read_text())


def nosnoc_periods(result: dict) -> tuple[list[float], list[float]]:
    """Periods from successive stick entries and from successive stick exits on nosnoc's finite-element grid."""
    t = np.array(result["t"])
    sliding = np.array(result["theta"]).min(axis=1) > 1e-3      # finite element i spans t[i] .. t[i + 1]
    entries = [t[i] for i in range(1, sliding.size) if sliding[i] and not sliding[i - 1]]
    exits = [t[i + 1] for i in range(sliding.size - 1) if sliding[i] and not sliding[i + 1]]
    entries = [e for e in entries if e > exits[0]]               # before the first exit the motion is not on the cycle
    return list(np.diff(entries)), list(np.diff(exits))


def _rel(period: float | None, reference: float) -> float:
    return float("nan") if period is None else abs(period - reference) / reference


def run() -> list[Row]:
    exact, dop853 = reference_period()
    reference_time = per_call(reference_period, repeat=3)
    orbit = orbits.find_orbit(stick_slip(), x0=list(X0), mode="slow")
    ours = per_call(lambda: orbits.find_orbit(stick_slip(), x0=list(X0), mode="slow"), repeat=3)
    error = _rel(orbit.period, exact)
    reference_note = (f"reference T = {exact:.16g} (mpmath Taylor, 30 digits; DOP853 rtol 1e-13 differs by "
                      f"{_rel(dop853, exact):.0e})")
    rows = [Row("nosnoc stick-slip: orbits find_orbit, cold", ours, reference_time,
                "the reference (mpmath Taylor, structure worked out)",
                note=f"period error {error:.1e} rel ({'meets' if error <= REL else 'misses'} 1e-10); "
                     f"signature {orbit.signature}; multiplier {abs(orbit.multipliers[0]):.0e}; {reference_note}")]

    for label, settings in (("example settings", EXAMPLE), ("n_s 4, comp_tol 1e-10", {**EXAMPLE, "n_s": 4,
                                                                                       "comp_tol": 1e-10})):
        result = run_nosnoc(settings)
        name = f"nosnoc stick-slip: nosnoc FESD ({label})"
        baseline_name = "nosnoc, 100 FESD steps over 40 (4.3 periods)"
        if isinstance(result, str):
            rows.append(Row(name, ours, float("nan"), baseline_name, note=result))
            continue
        by_entry, by_exit = nosnoc_periods(result)
        worst_entry = max(_rel(p, exact) for p in by_entry)
        worst_exit = max(_rel(p, exact) for p in by_exit)
        rows.append(Row(name, ours, result["time"], baseline_name,
                        note=f"period error {worst_entry:.1e} rel stick entry to entry ({len(by_entry)} periods), "
                             f"{worst_exit:.1e} exit to exit ({len(by_exit)}); misses 1e-10; "
                             f"N_FE {settings['N_finite_elements']}, n_s {settings['n_s']}, "
                             f"comp_tol {settings['comp_tol']:g}; nosnoc {result['version']}, "
                             f"{', '.join(result['status'])}"))

    for method in ("DOP853", "RK45"):
        period, agreed = hybrid_route(method)
        e = _rel(period, exact)
        rows.append(Row(f"nosnoc stick-slip: solve_ivp slip/stick events ({method})", ours,
                        per_call(lambda method=method: hybrid_route(method), repeat=3),
                        f"solve_ivp {method} rtol 1e-10, slip/stick events, stick exits",
                        note=f"period error {e:.1e} rel ({'meets' if e <= REL else 'misses'} 1e-10); "
                             f"successive periods {'agree' if agreed else 'do not agree'} to 1e-10"))

    routes = [("sign(c) switch (RK45)", _discontinuous, "RK45", "solve_ivp RK45 rtol 1e-10, sign(c) switch"),
              ("tanh, eps 1e-6 (Radau)", _smoothed(1e-6), "Radau", "solve_ivp Radau rtol 1e-10, tanh(u/1e-6)"),
              ("tanh, eps 1e-12 (Radau)", _smoothed(1e-12), "Radau",
               "solve_ivp Radau rtol 1e-10, tanh(u/1e-12)")]
    for label, rhs, method, baseline_name in routes:
        r = section_route(rhs, method)
        e = _rel(r["period"], exact)
        if r["period"] is None:
            outcome = "no period"
        else:
            outcome = f"period error {e:.1e} rel ({'meets' if e <= REL else 'misses'} 1e-10)"
        extra = ""
        if rhs is _discontinuous:
            radau = section_route(rhs, "Radau")
            extra = f"; Radau {radau['message'] or 'finishes'} ({radau['time']:.2g} s); ratio a lower bound"
        rows.append(Row(f"nosnoc stick-slip: solve_ivp {label}", ours, r["time"], baseline_name,
                        note=f"{outcome}; successive periods {'agree' if r['agreed'] else 'do not agree'} to 1e-10"
                             f"{'; ' + r['message'] if r['message'] else ''}{extra}"))
    return rows


if __name__ == "__main__":
    print_table(run())
