"""Continuation of hybrid periodic orbits in one parameter, with events and signature changes.

The curve is G(u) = F(z, p(λ)) = 0 in u = (z, λ), z the shooting unknowns of one signature and λ
the continued parameter; :mod:`orbits.palc` steps along it with Newton correctors on the exact
CasADi Jacobian [F_z, F_λ]. At every accepted point the test functions of
:mod:`orbits.bifurcations` are evaluated; a sign change between two points is located on the curve
(Brent's method on the secant parameter s of the segment, each trial point corrected back onto
the curve) to ``locate_tol`` in λ.

When an admissibility margin crosses zero (grazing, interior grazing, collapse, a condition) the
orbit beyond is not an orbit of the system. With ``signature_changes`` the branch goes on: from
the located orbit, one period is simulated just past the event; the event sequence it follows is
the new signature and its states the guess; the shooting problem of the new signature is solved
(IPOPT, Newton, dense check) and continuation resumes on it. Otherwise the branch stops there.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.optimize import brentq

from . import palc, settings
from .bifurcations import ADMISSIBILITY, KINDS, interior_maximum, is_neimark_sacker, key, multiplier_tests, parse
from .branch import Branch, BranchEvent, BranchPoint
from .errors import ModelError, OrbitNotFound, OrbitsError
from .find import solve_guess
from .floquet import nontrivial_multipliers
from .functions import functions_of
from .guess import Guess
from .numeric import NumericFunction
from .orbit import Orbit
from .progress import progress_bar
from .settings import with_options
from .shooting import Shooting, ShootingProblem, nodes_for, shooting_problem
from .signature import Signature
from .simulate import Stepper, simulate_from
from .system import HybridSystem


@dataclass(frozen=True)
class Continuation:
    """Settings of a continuation run (an algorithm as a value).

    Steps: ``ds`` initial, ``ds_min``/``ds_max`` bounds on the arclength step in (z, λ); ``tol`` the
    corrector's residual; ``max_points`` per direction. Events: ``detect`` the kinds looked for,
    ``locate_tol`` the accuracy in λ; ``signature_changes`` to go on across admissibility events;
    ``period_limit`` (a multiple of the first period), ``amplitude_limit`` (a fraction of the first
    amplitude) and ``amplitude_growth`` (a multiple of it) end the branch as period → ∞ (homoclinic),
    amplitude → 0, or amplitude → ∞ (in a piecewise-linear system, where an outer zone's linear
    dynamics loses stability the cycle grows without bound). ``time_limit`` (s, per direction) ends a
    branch that takes longer, with that reason in its stops. ``progress``: a bar on a terminal (None:
    only when stderr is a terminal).
    """

    ds: float = 0.02
    ds_min: float = 1e-9
    ds_max: float = 0.5
    tol: float = 1e-12
    max_corrector: int = 8
    max_points: int = 1000
    samples: int = 8
    detect: tuple[str, ...] = KINDS
    locate_tol: float = 1e-10
    signature_changes: bool = False
    max_signature_changes: int = 20
    period_limit: float = 50.0
    amplitude_limit: float = 1e-3
    amplitude_growth: float = 1e3
    time_limit: float | None = None
    progress: bool | None = None

    def __post_init__(self):
        detect = (self.detect,) if isinstance(self.detect, str) else self.detect
        try:
            detect = tuple(detect)
        except TypeError:
            raise ModelError(f"Continuation.detect must be event kinds, e.g. ('fold', 'grazing'), got {self.detect!r}") from None
        unknown = [k for k in detect if k not in KINDS]
        if unknown:
            raise ModelError(f"unknown event kinds {unknown} in Continuation.detect; known: {list(KINDS)}")
        object.__setattr__(self, "detect", detect)
        for name in ("ds", "ds_min", "ds_max", "tol", "locate_tol", "period_limit", "amplitude_limit",
                     "amplitude_growth"):
            settings.positive(getattr(self, name), f"Continuation.{name}")
        if not (self.ds_min <= self.ds <= self.ds_max):
            raise ModelError(f"Continuation needs ds_min ≤ ds ≤ ds_max, got {self.ds_min}, {self.ds}, {self.ds_max}")
        settings.integer(self.max_corrector, "Continuation.max_corrector", least=1)
        settings.integer(self.max_points, "Continuation.max_points", least=2)
        settings.integer(self.samples, "Continuation.samples", least=1)
        settings.integer(self.max_signature_changes, "Continuation.max_signature_changes", least=0)
        settings.flag(self.signature_changes, "Continuation.signature_changes")
        settings.flag(self.progress, "Continuation.progress", allow_none=True)
        settings.positive(self.time_limit, "Continuation.time_limit (seconds)", allow_none=True)
        if self.period_limit <= 1:
            raise ModelError(f"Continuation.period_limit is a multiple of the first period and must exceed 1, got "
                             f"{self.period_limit}")

    def replace(self, **options) -> Continuation:
        """A copy with ``options`` changed (validated; an unknown option is named)."""
        return settings.with_options(self, options)

    def out_of_time(self, started: float, points: int) -> str | None:
        """The stop reason once ``time_limit`` seconds have passed since ``started`` (perf_counter), else None."""
        if self.time_limit is not None and time.perf_counter() - started > self.time_limit:
            return f"time limit of {self.time_limit:g} s reached after {points} points"
        return None

    @property
    def steps(self) -> palc.Steps:
        return palc.Steps(ds=self.ds, ds_min=self.ds_min, ds_max=self.ds_max, tol=self.tol,
                          max_corrector=self.max_corrector)


def continuation(orbit: Orbit, parameter: str, bounds: tuple[float, float], *, settings: Continuation | None = None,
                 direction: str | int = "both", **options) -> Branch:
    """Continue ``orbit`` in ``parameter`` within ``bounds`` = (low, high); returns a :class:`Branch`.

    ``direction``: ``"both"``, ``+1`` (increasing parameter first) or ``-1``. Keyword ``options``
    override fields of ``settings`` (for example ``max_points=200, signature_changes=True``).
    """
    settings = with_options(settings or Continuation(), options)
    system = orbit.system
    index = system.params.index(parameter)
    lo, hi = _bounds(bounds, orbit.p[index], parameter)
    dirs = {"both": (+1, -1), 1: (+1,), -1: (-1,), "+": (+1,), "-": (-1,)}.get(direction)
    if dirs is None:
        raise ModelError(f"direction must be 'both', +1 or -1, got {direction!r}")
    tracer = _Tracer(system, orbit.signature, index, orbit.p, settings.samples, nodes_for(system, orbit.signature,
                                                                                      orbit.durations, orbit.p))
    start = tracer.start(np.concatenate([tracer.problem.pack(orbit.states, orbit.durations, orbit.p), [orbit.p[index]]]))
    runs = []
    for d in dirs:
        run = _Run(system, parameter, index, (lo, hi), settings, start, tracer, d)
        runs.append((d, run.trace(), run))
    points, events, stops = [], [], {}
    for d, pts, run in runs:
        stops["forward" if d > 0 else "backward"] = run.stop
        if d < 0:
            points = list(reversed(pts)) + points[1:] if points else list(reversed(pts))
            events = list(reversed(run.events)) + events
        else:
            points = points + (pts[1:] if points else pts)
            events = events + run.events
    return Branch(system, parameter, points, events, stops)


def switch_branch(event: BranchEvent, bounds: tuple[float, float], *, settings: Continuation | None = None,
                  **options) -> Branch:
    """Switch at a period-doubling event onto the branch of the doubled orbit and continue it.

    On the doubled signature (the period-1 signature twice) the period-1 orbit traversed twice is a
    solution for every λ, and at the period doubling a second branch crosses it: there the null
    space of [F_z, F_λ] is two-dimensional, spanned by the doubled period-1 tangent and a direction
    w that perturbs the two halves oppositely. The first point of the new branch is the corrector's
    answer from u_PD + ds w with the border w; continuation then goes on away from the event.
    """
    if event.kind != "period_doubling":
        raise ModelError(f"branch switching needs a period_doubling event, not {event.kind!r}")
    if event.system is None:
        raise ModelError("the event carries no system (was the branch loaded without one?)")
    settings = with_options(settings or Continuation(), options)
    system, point = event.system, event.point
    index = system.params.index(event.parameter)
    lo, hi = _bounds(bounds, point.value, event.parameter)
    sig = point.signature
    nodes = point.nodes or (1,) * len(sig)
    tracer = _Tracer(system, Signature(list(sig) * 2), index, point.params, settings.samples, tuple(nodes) * 2)
    u = np.concatenate([tracer.problem.pack(np.vstack([point.states] * 2), np.tile(point.durations, 2), point.params),
                        [point.value]])
    _, DG = tracer.G(u)
    t_nodes, t_durations = point.tangent[:-1 - len(sig)], point.tangent[-1 - len(sig):-1]
    trivial = np.concatenate([t_nodes, t_nodes, t_durations, t_durations, point.tangent[-1:]])
    trivial /= np.linalg.norm(trivial)
    half = t_nodes.size
    null = np.linalg.svd(DG)[2][-2:]
    w = max((v - (v @ trivial) * trivial for v in null), key=np.linalg.norm)
    w /= np.linalg.norm(w)
    for ds in settings.ds * np.array([1.0, 0.25, 4.0, 0.05]):
        c = palc.correct(tracer.G, u + ds * w, w, settings.steps)
        if c is not None and np.linalg.norm(c.u[:half] - c.u[half:2 * half]) > 1e-6 * max(1.0, np.linalg.norm(u[:half])):
            break
    else:
        raise OrbitNotFound(f"no doubled orbit found next to the period doubling at {event.parameter} = {point.value:.12g}")
    start = tracer.point(c)
    run = _Run(system, event.parameter, index, (lo, hi), settings, start, tracer, int(np.sign(start.tangent[-1])) or 1)
    points = run.trace()
    return Branch(system, event.parameter, points, run.events, {"forward": run.stop})


def _bounds(bounds, value, parameter) -> tuple[float, float]:
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ModelError(f"bounds must be (low, high), got {bounds!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ModelError(f"bounds must be finite with low < high, got {bounds!r}")
    if not lo <= value <= hi:
        raise ModelError(f"the orbit's {parameter} = {value} lies outside the bounds ({lo}, {hi})")
    return lo, hi


class _Tracer:
    """One signature's curve G(u) = F(z, p(λ)) in parameter ``index``, and the points on it."""

    def __init__(self, system: HybridSystem, signature: Signature, index: int, p: np.ndarray, samples: int,
                 nodes: tuple[int, ...] | None = None):
        self.system, self.index, self.p, self.samples = system, index, np.array(p, dtype=float), samples
        self.problem = problem = shooting_problem(system, signature, nodes)
        self.point_fn = problem.cached(("palc", index), lambda: _point_function(problem, index))
        self.monitor_fn = problem.cached(("monitor", samples), lambda: _monitor_function(problem, samples))
        fns = functions_of(system)
        self.live = [fns.guard_expressions(seg.mode)[:2] for seg in signature]
        self.directions = [system.event(seg.event).direction for seg in signature]
        self.conditional = [tr.condition is not None for tr in problem.transitions]

    @property
    def signature(self) -> Signature:
        return self.problem.signature

    def params(self, lam: float) -> np.ndarray:
        p = self.p.copy()
        p[self.index] = lam
        return p

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, J, Fl = self.point_fn(u[:-1], self.params(u[-1]))
        return F, np.column_stack([J, Fl])

    def start(self, u: np.ndarray, direction: int = 1) -> BranchPoint:
        F, DG = self.G(u)
        t = palc.initial_tangent(DG, DG.shape[1] - 1, direction)
        return self.point(palc.Corrected(u, t, float(np.max(np.abs(F))), 0, DG))

    def point(self, c: palc.Corrected) -> BranchPoint:
        """The branch point at a corrected u, with multipliers, amplitude and every test function."""
        z, lam = c.u[:-1], c.u[-1]
        p = self.params(lam)
        mu, amplitude, own = self.measures(z, p)
        tests = {key("fold"): float(c.tangent[-1]), key("branch_point"): float(np.linalg.det(np.vstack([c.DG, c.tangent]))),
                 **own}
        return self.make_point(z, p, mu, amplitude, tests, c.residual, c.tangent)

    def make_point(self, z, p, mu, amplitude, tests, residual, tangent) -> BranchPoint:
        states, durations = self.problem.unpack(z)
        return BranchPoint(p, float(p[self.index]), states, durations, z.copy(), self.signature, mu, amplitude, tests,
                           residual, tangent, self.problem.nodes)

    def measures(self, z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray, dict[str, float]]:
        """Non-trivial multipliers, amplitude (peak-to-peak per state over starts and samples) and the
        test functions that belong to the orbit itself (all but fold and branch point) at (z, p)."""
        out = self.monitor_fn(z, p)
        M, f1, rates, conds = out[:4]
        if np.all(np.isfinite(M)):
            mu, _ = nontrivial_multipliers(M, f1)
            tests = multiplier_tests(mu)
        else:  # on a grazing the saltation matrix is unbounded (h_x f = 0 in its denominator)
            mu, tests = np.full(self.system.n - 1, np.nan + 0j), {}
        durations = z[-len(self.signature):]
        columns = []
        for k in range(len(self.signature)):
            if self.directions[k] != 0:
                tests[key("grazing", k)] = float(rates[k])
            tests[key("collapse", k)] = float(durations[k])
            if self.conditional[k]:
                tests[key("condition", k)] = float(conds[k])
            X, H, Hd = out[4 + 3 * k: 7 + 3 * k]
            columns.append(X.reshape(self.system.n, -1))
            t = np.linspace(0.0, durations[k], (self.samples + 1) * self.problem.nodes[k] + 1)
            names, dirs = self.live[k]
            H, Hd = H.reshape(len(names), -1), Hd.reshape(len(names), -1)
            for i, e in enumerate(names):
                top, _ = interior_maximum(H[i], Hd[i], t, int(dirs[i]))
                if np.isfinite(top):
                    tests[key("interior_grazing", k, e)] = -top
        return mu, np.ptp(np.hstack(columns), axis=1), tests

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
            return guards(flow(x, t, point.params)[0], point.params)[1][i] * d

        ts = np.linspace(0.0, T, 4 * self.samples + 2)
        r = np.array([rate(t) for t in ts])
        best, where = -np.inf, np.nan
        for j in np.flatnonzero((r[:-1] > 1e-9 * np.max(np.abs(r))) & (r[1:] <= 0)):
            t_star = brentq(rate, ts[j], ts[j + 1], xtol=1e-14)
            value = d * guards(flow(x, t_star, point.params)[0], point.params)[0][i]
            if value > best:
                best, where = value, t_star
        return -best, where


def _point_function(problem: ShootingProblem, index: int) -> NumericFunction:
    sym = problem.sym
    Fp = ca.jacobian(sym.F, sym.p[index]) if problem.exact else ca.jacobian(sym.F, sym.p)[:, index]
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


class _Run:
    """Continuation in one direction from a start point (the loop of :func:`continuation`)."""

    def __init__(self, system, parameter, index, bounds, settings: Continuation, start: BranchPoint, tracer: _Tracer,
                 direction: int):
        self.system, self.parameter, self.index, self.bounds, self.settings = system, parameter, index, bounds, settings
        self.tracer, self.direction = tracer, direction
        self.first = start
        self.events: list[BranchEvent] = []
        self.stop = ""
        self.changes = 0
        self.amplitude = float(np.max(start.amplitude))
        self.rescue = "IPOPT was not tried"

    def trace(self) -> list[BranchPoint]:
        st = self.settings
        current = self.first
        if current.tangent[-1] * self.direction < 0:  # the tangent-dependent tests flip with it
            u = self._u(current)
            F, DG = self.tracer.G(u)
            current = self.tracer.point(palc.Corrected(u, -current.tangent, current.residual, 0, DG))
        tangent = current.tangent
        points = [current]
        marcher = palc.Marcher(self.tracer.G, self._u(current), tangent, st.steps)
        bar = progress_bar(st.progress, st.max_points, f"{self.parameter} {'+' if self.direction > 0 else '-'}", "pt")
        started = time.perf_counter()
        try:
            while len(points) < st.max_points:
                if late := st.out_of_time(started, len(points)):
                    self.stop = late
                    break
                c = marcher.advance()
                if c is None:
                    c = self._ipopt_step(current)
                    if c is None:
                        self.stop = f"step fell below ds_min = {st.ds_min:g}: {marcher.failure}; {self.rescue}"
                        self._stalled_homoclinic(points)
                        break
                    marcher = palc.Marcher(self.tracer.G, c.u, c.tangent, st.steps)
                new = self.tracer.point(c)
                at_bound = self._past_bound(new.value)
                if at_bound is not None:
                    new = self._at_bound(current, new, at_bound)
                    if new is None:
                        self.stop = f"could not converge at the bound {self.parameter} = {at_bound:g}"
                        break
                boundary = self._events(current, new)
                if boundary is not None:
                    points.append(boundary.point)
                    if boundary.kind == "amplitude_zero" or not (st.signature_changes and
                                                                  self.changes < st.max_signature_changes):
                        self.stop = f"{boundary.kind} at {self.parameter} = {boundary.value:.12g}: {boundary.detail}"
                        break
                    switched = self._change_signature(boundary)
                    if switched is None:
                        break
                    current, marcher = switched
                    points.append(current)
                    bar.update(1)
                    continue
                marcher.accept(c if at_bound is None else palc.Corrected(self._u(new), new.tangent, new.residual, 0,
                                                                         c.DG))
                points.append(new)
                bar.update(1)
                current = new
                remeshed = self._remesh(current)
                if remeshed is not None:
                    current, marcher = remeshed
                if at_bound is not None:
                    self.stop = f"reached the bound {self.parameter} = {at_bound:g}"
                    break
                if self._limits(points):
                    break
            else:
                self.stop = f"reached max_points = {st.max_points}"
        finally:
            bar.close()
        return points

    # ------------------------------------------------------------------ helpers
    def _remesh(self, point: BranchPoint):
        """More sub-arcs where a segment has grown long in an unstable mode (see ``nodes_for``)."""
        have = self.tracer.problem.nodes
        need = nodes_for(self.system, point.signature, point.durations, point.params)
        if all(n <= h for n, h in zip(need, have)):
            return None
        nodes = tuple(max(n, h) for n, h in zip(need, have))
        tracer = _Tracer(self.system, point.signature, self.index, point.params, self.settings.samples, nodes)
        u = np.concatenate([tracer.problem.pack(point.states, point.durations, point.params), [point.value]])
        start = tracer.start(u, int(np.sign(point.tangent[-1])) or self.direction)
        self.tracer = tracer
        return start, palc.Marcher(tracer.G, u, start.tangent, self.settings.steps)

    def _ipopt_step(self, current: BranchPoint) -> palc.Corrected | None:
        """Where Newton's corrector fails: IPOPT (with the admissibility constraints) at a small step in λ."""
        st = self.settings
        travel = np.sign(current.tangent[-1]) or self.direction
        for step in (st.ds, 0.1 * st.ds):
            lam = current.value + travel * step * max(1.0, abs(current.value))
            if self._past_bound(lam) is not None:
                continue
            guess = Guess(self.tracer.signature, current.states, current.durations)
            try:
                orbit = solve_guess(self.system, guess, self.tracer.params(lam), Shooting())
            except OrbitsError as exc:
                self.rescue = f"IPOPT at {self.parameter} = {lam:.10g} failed too: {exc}"
                continue
            u = np.concatenate([self.tracer.problem.pack(orbit.states, orbit.durations, orbit.p), [lam]])
            F, DG = self.tracer.G(u)
            return palc.Corrected(u, palc.tangent(DG, current.tangent), float(np.max(np.abs(F))), 0, DG)
        return None

    @staticmethod
    def _u(point: BranchPoint) -> np.ndarray:
        return np.append(point.z, point.value)

    def _past_bound(self, value: float) -> float | None:
        lo, hi = self.bounds
        return lo if value < lo else hi if value > hi else None

    def _at_bound(self, a: BranchPoint, b: BranchPoint, bound: float) -> BranchPoint | None:
        ua, ub = self._u(a), self._u(b)
        c = palc.at_coordinate(self.tracer.G, ua, ub, ua.size - 1, bound, self.settings.steps)
        return None if c is None else self.tracer.point(c)

    def _events(self, a: BranchPoint, b: BranchPoint) -> BranchEvent | None:
        """Locate the events between a and b; return the admissibility event that ends the segment, if any."""
        st = self.settings
        found = []
        for name, va in a.tests.items():
            kind, k, guard = parse(name)
            vb = b.tests.get(name)
            if kind not in st.detect or vb is None or not (np.isfinite(va) and np.isfinite(vb)):
                continue
            if kind in ADMISSIBILITY:
                if not (va >= 0 > vb):
                    continue
            elif not va * vb < 0:
                continue
            located = self._locate(a, b, name, va, vb)
            if located is not None:
                if located.kind in ADMISSIBILITY and np.max(located.point.amplitude) < st.amplitude_limit * self.amplitude:
                    located.kind, located.detail = "amplitude_zero", (
                        f"the orbit shrinks to a point at {self.parameter} = {located.value:.12g} "
                        f"(amplitude {np.max(located.point.amplitude):.2e}; also {located.detail})")
                found.append(located)
        found.sort(key=lambda e: abs(e.value - a.value))
        boundary = None
        for event in found:
            if boundary is not None:
                break
            if any(e.kind == event.kind and e.segment == event.segment and
                   abs(e.value - event.value) <= 1e-8 * (1 + abs(event.value)) for e in self.events):
                continue  # the same event met again where the branch stands still in λ
            self.events.append(event)
            if event.kind in ADMISSIBILITY + ("amplitude_zero",):
                boundary = event
        return boundary

    def _locate(self, a: BranchPoint, b: BranchPoint, name: str, va: float, vb: float) -> BranchEvent | None:
        kind, k, guard = parse(name)
        tracer = self.tracer
        ua, ub = self._u(a), self._u(b)
        du = ub - ua
        border = du / np.linalg.norm(du)
        cache: dict[float, BranchPoint] = {0.0: a, 1.0: b}

        def at(s: float) -> BranchPoint:
            if s not in cache:
                c = palc.correct(tracer.G, ua + s * du, border, self.settings.steps)
                if c is None:
                    raise OrbitNotFound(f"the corrector failed while locating {name}")
                c.tangent = c.tangent if c.tangent @ a.tangent >= 0 else -c.tangent
                cache[s] = tracer.point(c)
            return cache[s]

        def value(s: float) -> float:
            p = at(s)
            if kind == "interior_grazing":
                return tracer.exact_interior_maximum(p, k, guard)[0]
            return p.tests.get(name, np.nan)

        try:
            fa, fb = value(0.0), value(1.0)
            if not (np.isfinite(fa) and np.isfinite(fb)) or fa * fb > 0:
                return None
            dl = abs(b.value - a.value)
            xtol = min(1e-6, self.settings.locate_tol / dl) if dl > 0 else 1e-10
            s = brentq(value, 0.0, 1.0, xtol=max(xtol, 1e-15), rtol=1e-14, maxiter=200)
        except (OrbitsError, ValueError):
            return None
        p = at(s)
        if kind == "neimark_sacker" and not is_neimark_sacker(p.multipliers):
            return None
        return BranchEvent(kind, self.parameter, p.value, p, k, guard, _describe(kind, k, guard, p, self.tracer), name,
                           self.system)

    def _limits(self, points: list[BranchPoint]) -> bool:
        """Period → ∞ or amplitude → 0: record the event (λ extrapolated) and stop."""
        st, last = self.settings, points[-1]
        if "homoclinic" in st.detect and last.period > st.period_limit * points[0].period and len(points) >= 3:
            value = _extrapolate_homoclinic(points[-3:])
            self.events.append(BranchEvent("homoclinic", self.parameter, value, last, detail=(
                f"period {last.period:.6g} > {st.period_limit:g} × the first ({points[0].period:.6g}); the period grows "
                f"without bound as {self.parameter} → {value:.12g} (extrapolated)"), system=self.system))
            self.stop = f"period → ∞ near {self.parameter} = {value:.12g}"
            return True
        if "amplitude_zero" in st.detect and len(points) >= 2 and np.max(last.amplitude) < st.amplitude_limit * self.amplitude:
            prev = points[-2]
            a1, a2 = float(np.max(prev.amplitude)), float(np.max(last.amplitude))
            value = last.value - a2 * (last.value - prev.value) / (a2 - a1) if a2 != a1 else last.value
            self.events.append(BranchEvent("amplitude_zero", self.parameter, value, last, detail=(
                f"amplitude {a2:.3g} < {st.amplitude_limit:g} × the first; it vanishes at {self.parameter} ≈ {value:.12g} "
                "(extrapolated)"), system=self.system))
            self.stop = f"amplitude → 0 near {self.parameter} = {value:.12g}"
            return True
        if "amplitude_infinite" in st.detect and np.max(last.amplitude) > st.amplitude_growth * self.amplitude:
            self.events.append(BranchEvent("amplitude_infinite", self.parameter, last.value, last, detail=(
                f"amplitude {np.max(last.amplitude):.3g} > {st.amplitude_growth:g} × the first at {self.parameter} = "
                f"{last.value:.10g}, where the branch was ended (Continuation.amplitude_growth): the cycle is growing "
                "without bound; its limit lies beyond this value"), system=self.system))
            self.stop = (f"amplitude passed {st.amplitude_growth:g} × the first at {self.parameter} = {last.value:.10g} "
                         "(growing without bound)")
            return True
        return False

    def _stalled_homoclinic(self, points: list[BranchPoint]) -> None:
        """A branch that fails after its period has grown several-fold while λ stood still is ending
        in a homoclinic connection (the orbit's time near the equilibrium diverges): record it."""
        if "homoclinic" not in self.settings.detect or len(points) < 3:
            return
        last, first = points[-1], points[0]
        values = np.array([p.value for p in points[-5:]])
        if last.period > 4 * first.period and np.ptp(values) <= 1e-6 * max(1.0, abs(last.value)):
            value = _extrapolate_homoclinic(points[-3:])
            self.events.append(BranchEvent("homoclinic", self.parameter, value, last, detail=(
                f"the period grew from {first.period:.6g} to {last.period:.6g} while {self.parameter} converged to "
                f"{value:.12g}, where the corrector failed: period → ∞"), system=self.system))

    def _change_signature(self, event: BranchEvent):
        """Go on past an admissibility event on the signature the simulator follows there."""
        self.changes += 1
        tracer, point = self.tracer, event.point
        sig, N = tracer.signature, len(tracer.signature)
        travel = np.sign(point.tangent[-1]) if point.tangent is not None and point.tangent[-1] != 0 else self.direction
        lam = point.value + travel * max(1e-7, 1e-6 * abs(point.value))
        p = tracer.params(lam)
        anchor = ((event.segment or 0) + 1) % N
        try:
            guess = _simulated_cycle(self.system, sig, point, anchor, p)
            orbit = solve_guess(self.system, guess, p, Shooting())
        except OrbitsError as exc:
            self.stop = (f"admissibility lost at {self.parameter} = {event.value:.12g} ({event.detail}); no orbit with a "
                         f"new signature found past it: {exc}")
            return None
        new_tracer = _Tracer(self.system, orbit.signature, self.index, p, self.settings.samples,
                             nodes_for(self.system, orbit.signature, orbit.durations, p))
        u = np.concatenate([new_tracer.problem.pack(orbit.states, orbit.durations, p), [lam]])
        start = new_tracer.start(u, int(np.sign(lam - point.value)) or 1)
        self.events.append(BranchEvent("signature_change", self.parameter, lam, start, event.segment, event.guard,
                                       f"{sig} ⇒ {orbit.signature} (after {event.kind})", event.test, self.system))
        self.tracer = new_tracer
        marcher = palc.Marcher(new_tracer.G, u, start.tangent, self.settings.steps)
        return start, marcher


def _simulated_cycle(system: HybridSystem, sig: Signature, point: BranchPoint, anchor: int, p: np.ndarray) -> Guess:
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


def _extrapolate_homoclinic(points: list[BranchPoint]) -> float:
    """λ∞ from λ = λ∞ + C e^{−σ T} through the last three points (the last λ if the fit fails)."""
    T = np.array([p.period for p in points])
    lam = np.array([p.value for p in points])
    r = (lam[0] - lam[1]) / (lam[1] - lam[2]) if lam[1] != lam[2] else np.nan

    def ratio(sigma):
        e = np.exp(-sigma * (T - T[2]))
        return (e[0] - e[1]) / (e[1] - e[2]) - r

    try:
        sigma = brentq(ratio, 1e-6, 50.0 / max(T[2] - T[0], 1e-12))
        C = (lam[1] - lam[2]) / (np.exp(-sigma * (T[1] - T[2])) - 1.0)
        return float(lam[2] - C)
    except (ValueError, ZeroDivisionError, FloatingPointError):
        return float(lam[-1])


def _describe(kind: str, k: int | None, guard: str | None, p: BranchPoint, tracer: _Tracer) -> str:
    seg = None if k is None else tracer.signature[k]
    where = "" if seg is None else f" of segment {k + 1} ({seg.mode}[{seg.event}])"
    mu = ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" for m in p.multipliers)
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
    }.get(kind, kind)
