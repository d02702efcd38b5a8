"""Curves to continue, as values: the protocol the driver runs, and the family of orbits in one parameter.

A curve is G(u) = 0 with G: R^{m+1} → R^m. The driver (:mod:`orbits.driver`) steps along it by
pseudo-arclength (:mod:`orbits.palc`) and watches test functions (:mod:`orbits.events`) at each
accepted point. A :class:`Problem` provides, in this order of need:

1. ``G(u) -> (G, DG)``: the residual (m,) and its Jacobian (m, m + 1), exact (CasADi).
2. ``point(c) -> BranchPoint`` for a corrected :class:`orbits.palc.Corrected` c: multipliers,
   amplitude and the values of its built-in test functions; ``u_of(point)`` inverts it.
3. ``tests``: the built-in :class:`orbits.events.TestFunction` values watched on the curve.
4. ``coordinate`` (the index of u that is the curve's ``value``), ``parameter`` (its name) and
   ``limits``: the (index, low, high, name) bounds on coordinates of u.
5. Optional refinements, with defaults here: ``refine(test, point)`` an exact value of a test
   function for locating it (default: the monitored one); ``describe(test, point)`` the event's
   text; ``remeshed(point)`` a finer problem where a segment has grown long; ``rescue(point, step,
   solver, deadline)`` a point one small step on found by a full solver; ``beyond(event, point,
   solver, deadline)`` the problem and start point past an admissibility event (signature changes).

:class:`OrbitFamily` is G(u) = F(z, p(λ)) in u = (z, λ): z the shooting unknowns of one signature,
λ the continued parameter, with DG = [F_z, F_λ]. The codim-2 curves of events
(:class:`orbits.codim2.EventFamily`), the orbits at a prescribed period (:class:`orbits.periods.PeriodFamily`)
and the cycles of a map (:class:`orbits.map_cycles.MapCycleFamily`) are problems of the same kind.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from . import palc
from .bifurcations import interior_maximum, multiplier_tests
from .branch import BranchEvent, BranchPoint
from .errors import OrbitNotFound, OrbitsError
from .events import TestFunction, builtin
from .find import solve_guess
from .floquet import nontrivial_multipliers
from .functions import functions_of
from .guess import Guess
from .numeric import NumericFunction
from .shooting import Shooting, ShootingProblem, nodes_for, shooting_problem
from .signature import Signature
from .simulate import Stepper, simulate_from
from .system import HybridSystem


class Problem:
    """The protocol of a curve the driver continues (see the module docstring for the contract)."""

    parameter: str
    coordinate: int = -1
    limits: tuple = ()
    changes_signature: bool = False
    """True when ``beyond`` can go on past an admissibility event."""
    tests: tuple[TestFunction, ...] = ()

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def point(self, c: palc.Corrected) -> BranchPoint:
        raise NotImplementedError

    def u_of(self, point: BranchPoint) -> np.ndarray:
        raise NotImplementedError

    def refine(self, test: TestFunction, point: BranchPoint) -> float:
        return test.value(point) if test.value is not None else point.tests.get(test.name, np.nan)

    def describe(self, test: TestFunction, point: BranchPoint) -> str:
        return test.name

    def remeshed(self, point: BranchPoint):
        return None

    def rescue(self, point: BranchPoint, step: float, solver: Shooting, deadline: float | None):
        return None, "no rescue solver for this curve"

    def beyond(self, event: BranchEvent, solver: Shooting, deadline: float | None):
        raise OrbitNotFound("this curve does not go on past an admissibility event")

    def steps(self, steps: palc.Steps) -> palc.Steps:
        """``steps`` with the corrector's tolerance this curve can reach (default: as given)."""
        return steps

    def landed(self, a: BranchPoint, b: BranchPoint, value: float, steps: palc.Steps | None = None) -> palc.Corrected:
        """The curve's point between a and b whose coordinate equals ``value``, corrected to ``steps.tol``
        (default 1e-12, floored by :meth:`steps`)."""
        ua, ub = self.u_of(a), self.u_of(b)
        steps, k = self.steps(steps or palc.Steps()), self.coordinate % ua.size
        c = palc.at_coordinate(self.G, ua, ub, k, value, steps) if a.value != b.value else \
            palc.correct(self.G, ua, np.eye(ua.size)[k], steps)
        if c is None:
            raise OrbitNotFound(f"the corrector did not converge at {self.parameter} = {value:.12g} between the curve's "
                                "points around it", status="corrector")
        return c

    def corrected(self, u: np.ndarray, previous_tangent: np.ndarray | None = None, index: int | None = None,
                  direction: int = 1) -> palc.Corrected:
        """u as a corrected point: its tangent oriented like ``previous_tangent`` or, without one, with
        coordinate ``index`` (default: the curve's own) of sign ``direction``."""
        F, DG = self.G(u)
        if previous_tangent is not None:
            t = palc.tangent(DG, previous_tangent)
        else:
            t = palc.initial_tangent(DG, (self.coordinate if index is None else index) % u.size, direction)
        return palc.Corrected(u, t, float(np.max(np.abs(F))) if F.size else 0.0, 0, DG)


class OrbitFamily(Problem):
    """One signature's orbits in parameter ``index``: G(u) = F(z, p(λ)), u = (z, λ)."""

    changes_signature = True

    def __init__(self, system: HybridSystem, signature: Signature, index: int, p: np.ndarray, samples: int,
                 nodes: tuple[int, ...] | None = None, bounds: tuple[float, float] | None = None):
        self.system, self.index, self.p, self.samples = system, index, np.array(p, dtype=float), samples
        self.parameter = system.params.names[index]
        self.bounds = bounds
        self.problem = problem = shooting_problem(system, signature, nodes)
        self.point_fn = problem.cached(("palc", index), lambda: _point_function(problem, index))
        self.monitor_fn = problem.cached(("monitor", samples), lambda: _monitor_function(problem, samples))
        fns = functions_of(system)
        self.live = [fns.guard_expressions(seg.mode)[:2] for seg in signature]
        self.directions = [system.event(seg.event).direction for seg in signature]
        self.conditional = [tr.condition is not None for tr in problem.transitions]
        self.limits = () if bounds is None else ((problem.nz, bounds[0], bounds[1], self.parameter),)
        self.coordinate = problem.nz
        self.tests = self._tests()

    def _tests(self) -> tuple[TestFunction, ...]:
        tests = [builtin(k) for k in ("fold", "branch_point", "period_doubling")]
        if self.system.n >= 3:
            tests.append(builtin("neimark_sacker"))
        for k in range(len(self.signature)):
            if self.directions[k] != 0:
                tests.append(builtin("grazing", k))
            tests.append(builtin("collapse", k))
            if self.conditional[k]:
                tests.append(builtin("condition", k))
            tests += [builtin("interior_grazing", k, e) for e in self.live[k][0]]
        return tuple(tests)

    @property
    def signature(self) -> Signature:
        return self.problem.signature

    def steps(self, steps: palc.Steps) -> palc.Steps:
        """``steps`` with its tolerance no lower than the flows allow (CVODES flows: their noise floor)."""
        return replace(steps, tol=self.problem.polish_tolerance(steps.tol))

    def with_nodes(self, nodes: tuple[int, ...], p: np.ndarray) -> OrbitFamily:
        return OrbitFamily(self.system, self.signature, self.index, p, self.samples, nodes, self.bounds)

    def params(self, lam: float) -> np.ndarray:
        p = self.p.copy()
        p[self.index] = lam
        return p

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, J, Fl = self.point_fn(u[:-1], self.params(u[-1]))
        return F, np.column_stack([J, Fl])

    def u_of(self, point: BranchPoint) -> np.ndarray:
        return np.append(point.z, point.value)

    def u_from(self, states: np.ndarray, durations: np.ndarray, p: np.ndarray) -> np.ndarray:
        return np.append(self.problem.pack(states, durations, p), p[self.index])

    def point(self, c: palc.Corrected) -> BranchPoint:
        """The branch point at a corrected u, with multipliers, amplitude and every test function."""
        z, lam = c.u[:-1], c.u[-1]
        p = self.params(lam)
        mu, amplitude, own = self.measures(z, p)
        tests = {"fold": float(c.tangent[-1]), "branch_point": float(np.linalg.det(np.vstack([c.DG, c.tangent]))),
                 **own}
        return self.make_point(z, p, float(lam), mu, amplitude, tests, c.residual, c.tangent)

    def make_point(self, z, p, value, mu, amplitude, tests, residual, tangent) -> BranchPoint:
        states, durations = self.problem.unpack(z)
        return BranchPoint(p, self.system.params.names, value, states, durations, z.copy(), self.signature, mu,
                           amplitude, tests, residual, tangent, self.problem.nodes)

    def measures(self, z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """Non-trivial multipliers, amplitude (peak-to-peak per state over starts and samples) and the
        test functions that belong to the orbit itself (all but fold and branch point) at (z, p)."""
        out = self.monitor_fn(z, p)
        M, f1, rates, conds = out[:4]
        if not np.all(np.isfinite(M)):
            # On a grazing h_x f = 0 stands in the denominator of a saltation matrix: take M as the limit
            # of the orbit's monodromy along its segments (see grazing_monodromy).
            M = grazing_monodromy(self.problem, z, p)
        mu, _ = nontrivial_multipliers(M, f1)
        tests = multiplier_tests(mu) if np.all(np.isfinite(mu)) else {}
        durations = z[self.problem.durations_slice]
        columns = []
        for k in range(len(self.signature)):
            if self.directions[k] != 0:
                tests[builtin("grazing", k).name] = float(rates[k])
            tests[builtin("collapse", k).name] = float(durations[k])
            if self.conditional[k]:
                tests[builtin("condition", k).name] = float(conds[k])
            X, H, Hd = out[4 + 3 * k: 7 + 3 * k]
            columns.append(X.reshape(self.system.n, -1))
            t = np.linspace(0.0, durations[k], (self.samples + 1) * self.problem.nodes[k] + 1)
            names, dirs = self.live[k]
            H, Hd = H.reshape(len(names), -1), Hd.reshape(len(names), -1)
            for i, e in enumerate(names):
                top, _ = interior_maximum(H[i], Hd[i], t, int(dirs[i]))
                if np.isfinite(top):
                    tests[builtin("interior_grazing", k, e).name] = -top
        return mu, np.ptp(np.hstack(columns), axis=1), tests

    def refine(self, test: TestFunction, point: BranchPoint) -> float:
        if test.kind == "interior_grazing":
            return self.exact_interior_maximum(point, test.segment, test.guard)[0]
        return super().refine(test, point)

    def exact_interior_maximum(self, point: BranchPoint, k: int, guard: str) -> tuple[float, float]:
        """(margin, t*): −max of d·h_guard(φ(x_k, t)) over the interior maxima, found by Brent's method on
        ḣ = 0 with exact flows, and where it is; (inf, nan) if the guard has no interior maximum."""
        fns = functions_of(self.system)
        mode = self.signature[k].mode
        names, dirs = self.live[k]
        i = names.index(guard)
        d = int(dirs[i]) or 1
        x, T = point.states[k], point.durations[k]
        flow, guards = fns.flow_numeric(mode), fns.guards(mode)

        def rate(t):
            return guards(flow(x, t, point.p)[0], point.p)[1][i] * d

        from scipy.optimize import brentq  # here, not at import: SciPy's optimize costs 0.1 s of start-up

        ts = np.linspace(0.0, T, 4 * self.samples + 2)
        r = np.array([rate(t) for t in ts])
        best, where = -np.inf, np.nan
        for j in np.flatnonzero((r[:-1] > 1e-9 * np.max(np.abs(r))) & (r[1:] <= 0)):
            t_star = brentq(rate, ts[j], ts[j + 1], xtol=1e-14)
            value = d * guards(flow(x, t_star, point.p)[0], point.p)[0][i]
            if value > best:
                best, where = value, t_star
        return -best, where

    def describe(self, test: TestFunction, point: BranchPoint) -> str:
        k, guard = test.segment, test.guard
        seg = None if k is None else self.signature[k]
        where = "" if seg is None else f" of segment {k + 1} ({seg.mode}[{seg.event}])"
        mu = ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" for m in point.multipliers)
        return {
            "fold": f"fold: the branch turns back; multipliers {mu}",
            "branch_point": "branch point: the bordered Jacobian is singular",
            "period_doubling": f"period doubling: a multiplier passes −1 ({mu})",
            "neimark_sacker": f"Neimark–Sacker: a complex pair leaves the unit circle ({mu})",
            "grazing": f"grazing: the end event{where} is met tangentially (h_x f → 0)",
            "interior_grazing": f"interior grazing: guard {guard!r} touches zero inside segment {(k or 0) + 1}"
                                f" ({seg.mode if seg else ''})",
            "collapse": f"segment collapse: the duration{where} reaches zero",
            "condition": f"the condition of the transition at the end{where} reaches zero (its selection flips)",
        }.get(test.kind, f"{test.name} changes sign")

    def finer(self, point: BranchPoint) -> OrbitFamily | None:
        """The family with more sub-arcs where a segment of ``point`` has grown long in an unstable mode
        (see ``nodes_for``); None when the present ones suffice."""
        have = self.problem.nodes
        need = nodes_for(self.system, point.signature, point.durations, point.p)
        if all(n <= h for n, h in zip(need, have)):
            return None
        return self.with_nodes(tuple(max(n, h) for n, h in zip(need, have)), point.p)

    def remeshed(self, point: BranchPoint):
        family = self.finer(point)
        if family is None:
            return None
        u = family.u_from(point.states, point.durations, point.p)
        return family, family.point(family.corrected(u, direction=int(np.sign(point.tangent[-1])) or 1))

    def rescue(self, point: BranchPoint, step: float, solver: Shooting, deadline: float | None):
        """A full solve (``solver``'s method, then the other one) one small step on in λ from ``point``."""
        lam = point.value + step
        guess = Guess(self.signature, point.states, point.durations)
        failures = []
        for method in (solver.method, "newton" if solver.method == "ipopt" else "ipopt"):
            try:
                orbit = solve_guess(self.system, guess, self.params(lam), _limited(solver.replace(method=method),
                                                                                     deadline))
            except OrbitsError as exc:
                failures.append(f"{method} at {self.parameter} = {lam:.10g}: {exc}")
                continue
            u = self.u_from(orbit.states, orbit.durations, orbit.p)
            return self.corrected(u, point.tangent), ""
        return None, "; ".join(failures)

    def beyond(self, event: BranchEvent, solver: Shooting, deadline: float | None):
        """The problem and first point past an admissibility event, on the signature the simulator follows
        there (from one period simulated just past the event, solved by ``solver``)."""
        point = event.point
        travel = np.sign(point.tangent[-1]) if point.tangent is not None and point.tangent[-1] != 0 else 1.0
        family, orbit = self.past(event, travel, solver, deadline)
        u = family.u_from(orbit.states, orbit.durations, orbit.p)
        return family, family.point(family.corrected(u, direction=int(travel)))

    def past(self, event: BranchEvent, travel: float, solver: Shooting, deadline: float | None):
        """(family, orbit) just past ``event`` in λ (a relative step 1e-6 in the direction ``travel``), on the
        signature the simulator follows there, solved by ``solver``."""
        point = event.point
        lam = point.p[self.index] + travel * max(1e-7, 1e-6 * abs(point.p[self.index]))
        p = self.params(lam)
        anchor = ((event.segment or 0) + 1) % len(self.signature)
        guess = simulated_cycle(self.system, self.signature, point, anchor, p)
        orbit = solve_guess(self.system, guess, p, _limited(solver, deadline))
        family = OrbitFamily(self.system, orbit.signature, self.index, p, self.samples,
                             nodes_for(self.system, orbit.signature, orbit.durations, p), self.bounds)
        return family, orbit


def _limited(solver: Shooting, deadline: float | None) -> Shooting:
    """``solver`` with its time limit cut to what is left before ``deadline`` (perf_counter), at least 1 s."""
    import time

    if deadline is None:
        return solver
    return solver.replace(time_limit=max(1.0, min(solver.time_limit, deadline - time.perf_counter())))


def grazing_monodromy(problem: ShootingProblem, z: np.ndarray, p: np.ndarray, delta: float = 1e-6) -> np.ndarray:
    """M = S_N Φ_N ⋯ S_1 Φ_1 where a saltation matrix is not finite at its segment's end (h_x f = 0 on a
    grazing): there S_k is taken as its limit along the segment, S_k(φ(x_k, T_k − s)) at s = δT_k and
    2δT_k extrapolated linearly to s = 0 (error O(δ²)); other saltations are evaluated where they stand.
    A limit that does not exist (the saltation grows as 1/s) leaves M with non-finite entries."""
    fns = functions_of(problem.system)
    M = np.eye(problem.n)
    states, durations = problem.unpack(z)
    for k, (seg, tr, arcs) in enumerate(zip(problem.signature, problem.transitions, problem.node_states(z))):
        flow, T = fns.flow_numeric(seg.mode), durations[k]
        tau = T / len(arcs)
        Phi = np.eye(problem.n)
        for x in arcs:
            y, Phi_i, _ = flow(x, tau, p)
            Phi = Phi_i @ Phi
        S_fn = fns.saltation(tr)
        S = S_fn(y, p)[0]
        if not np.all(np.isfinite(S)):
            s1, s2 = delta * T, 2 * delta * T
            S1 = S_fn(flow(arcs[-1], tau - s1, p)[0], p)[0]
            S2 = S_fn(flow(arcs[-1], tau - s2, p)[0], p)[0]
            S = 2 * S1 - S2
            if np.max(np.abs(S1 - S2)) > 1e-3 * (1 + np.max(np.abs(S1))):
                S = np.full_like(S, np.nan)
        M = S @ Phi @ M
    return M


def simulated_cycle(system: HybridSystem, sig: Signature, point: BranchPoint, anchor: int, p: np.ndarray) -> Guess:
    """The cycle the simulator follows from near an orbit: simulate three periods from the start of
    segment ``anchor``; the cycle runs from the earliest event that recurs with the same label
    (mode, event, target) about a period later, to the recurrence whose state is closest to it."""
    stepper = Stepper(system, p)
    sim = simulate_from(stepper, point.states[anchor], sig[anchor].mode, 3.0 * point.period,
                        max_events=50 * len(sig) + 100)
    cs = sim.crossings
    for i0, c0 in enumerate(cs):
        label = (c0.mode, c0.event, c0.to)
        candidates = [j for j in range(i0 + 1, len(cs)) if (cs[j].mode, cs[j].event, cs[j].to) == label
                      and 0.5 * point.period < cs[j].t - c0.t < 1.5 * point.period]
        if candidates:
            P = min(candidates, key=lambda j: np.linalg.norm(cs[j].state_after - c0.state_after))
            segments = [(cs[i].to, cs[i + 1].event) for i in range(i0, P)]
            states = [cs[i].state_after for i in range(i0, P)]
            return Guess(Signature(segments), np.array(states), np.diff([c.t for c in cs[i0: P + 1]]))
    raise OrbitNotFound("the simulation past the event does not come back to any of its events about a period later")


def _point_function(problem: ShootingProblem, index: int) -> NumericFunction:
    sym = problem.sym
    # MX (CVODES) problems: one forward sensitivity in p_index, not the whole Jacobian in p
    Fp = ca.jacobian(sym.F, sym.p[index]) if problem.exact else ca.jtimes(sym.F, sym.p, ca.DM.eye(sym.p.numel())[:, index])
    return NumericFunction(ca.Function("palc_point", [sym.z, sym.p], [sym.F, ca.densify(sym.J), ca.densify(Fp)]))


def _monitor_function(problem: ShootingProblem, samples: int) -> NumericFunction:
    """(z, p) ↦ (M, f(x_1), rates, conditions, then per segment the states at equally spaced times
    t = 0, …, T (each sub-arc sampled from its own start: J interior samples per sub-arc) and the live
    guards with their rates there)."""
    sym, fns = problem.sym, functions_of(problem.system)
    rhs = ca.Function("rhs1", [problem.system.x, problem.system.p], [problem.system.mode(problem.signature[0].mode).rhs])
    outs = [sym.M, rhs(sym.X[0], sym.p), ca.vertcat(*sym.rate), ca.vertcat(*sym.c)]
    for k, seg in enumerate(problem.signature):
        arcs = sym.arcs[k]
        cols = []
        for xa in arcs:
            cols += [xa, fns.samples(seg.mode, samples)(xa, sym.T[k] / len(arcs), sym.p)]
        X = ca.horzcat(*cols, sym.y[k])
        guard = fns.guard_function(seg.mode)
        hs = [guard(X[:, j], sym.p) for j in range(X.shape[1])]
        outs += [X, ca.horzcat(*[h for h, _ in hs]), ca.horzcat(*[hd for _, hd in hs])]
    return NumericFunction(ca.Function("palc_monitor", [sym.z, sym.p], [ca.densify(o) for o in outs]), matrices=(0,))
