"""One driver for every curve: pseudo-arclength steps, events, stop rules and signature changes.

:class:`ContIterable` runs any :class:`orbits.problems.Problem` from a start point in one direction
(the model is BifurcationKit's ``ContIterable``/``ContState``): each iteration predicts and corrects
one step (:class:`orbits.palc.Marcher`), cuts it at a bound or at a value the user asked to land on,
evaluates the test functions, locates every sign change between the last two points on the curve,
and applies the stop rules. Its mutable :class:`ContState` holds the problem (which changes on
remeshing and signature changes), the points and events so far and, at the end, the :class:`Stop`.

Locating an event: on the secant u(s) = u_a + s (u_b − u_a), each trial point is corrected back onto
the curve with the secant as border and ψ evaluated there; Brent's method finds s to
``Continuation.locate_tol`` in the curve's coordinate. An admissibility event ends the curve (or, with
signature changes, the problem changes there); a bifurcation located within ``COINCIDENT`` of it is
the same point seen through the tangency and is folded into its description.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from . import palc
from .bifurcations import is_neimark_sacker
from .branch import BranchEvent, BranchPoint
from .errors import ModelError, OrbitsError
from .events import ADMISSIBILITY, TestFunction
from .problems import Problem
from .progress import progress_bar
from .shooting import Shooting
from .stops import Stop

RETRY = "retry"
"""What :meth:`ContIterable.cut` (in place of a bound) and :meth:`EventFinder.events_between` return when the
step is to be retried shorter: a landing failed, or the step jumped to another part of the solution set."""
LEFT_STRETCH = "the corrector left the stretch"

RECENT = 8
"""Points a streamed run keeps in memory besides its first (:class:`RecentPoints`): the stop rules and the
homoclinic extrapolation look back at most five."""

COINCIDENT = 1e-7
"""Relative distance in the curve's coordinate below which a fold or branch point and an admissibility
event are one point: at a grazing the shooting equations of the old signature fold with the tangency
(τ_λ → 0 there), which is no fold of the family. Events are located to 1e-10, so genuine neighbours
farther apart than 1e-7 stay separate."""


@dataclass(frozen=True)
class PeriodLimit:
    """Stop rule: the period passed ``factor`` × the first: period → ∞ (a homoclinic end)."""

    factor: float

    def check(self, points: list[BranchPoint], parameter: str, first_amplitude: float):
        first, last = points[0], points[-1]
        if len(points) < 3 or last.period <= self.factor * first.period:
            return None
        value = extrapolate_homoclinic(points[-3:])
        detail = (f"period {last.period:.6g} > {self.factor:g} × the first ({first.period:.6g}); the period grows "
                  f"without bound as {parameter} → {value:.12g} (extrapolated)")
        return "homoclinic", value, detail, f"period → ∞ near {parameter} = {value:.12g}"


@dataclass(frozen=True)
class AmplitudeZero:
    """Stop rule: the amplitude fell below ``fraction`` × the first: the orbit shrinks to a point."""

    fraction: float

    def check(self, points: list[BranchPoint], parameter: str, first_amplitude: float):
        last = points[-1]
        if len(points) < 2 or np.max(last.amplitude) >= self.fraction * first_amplitude:
            return None
        prev = points[-2]
        a1, a2 = float(np.max(prev.amplitude)), float(np.max(last.amplitude))
        value = last.value - a2 * (last.value - prev.value) / (a2 - a1) if a2 != a1 else last.value
        detail = (f"amplitude {a2:.3g} < {self.fraction:g} × the first; it vanishes at {parameter} ≈ {value:.12g} "
                  "(extrapolated)")
        return "amplitude_zero", value, detail, f"amplitude → 0 near {parameter} = {value:.12g}"


@dataclass(frozen=True)
class AmplitudeGrowth:
    """Stop rule: the amplitude passed ``factor`` × the first (in a piecewise-linear system, an outer zone
    whose linear dynamics lost stability lets the cycle grow without bound)."""

    factor: float

    def check(self, points: list[BranchPoint], parameter: str, first_amplitude: float):
        last = points[-1]
        if np.max(last.amplitude) <= self.factor * first_amplitude:
            return None
        detail = (f"amplitude {np.max(last.amplitude):.3g} > {self.factor:g} × the first at {parameter} = "
                  f"{last.value:.10g}, where the branch was ended (Continuation.amplitude_growth): the cycle is growing "
                  "without bound; its limit lies beyond this value")
        return "amplitude_infinite", last.value, detail, (
            f"amplitude passed {self.factor:g} × the first at {parameter} = {last.value:.10g} (growing without bound)")


@dataclass
class ContState:
    """The mutable state of one run: the current problem and marcher, points and events so far, the stop."""

    problem: Problem
    marcher: palc.Marcher
    current: BranchPoint
    points: list[BranchPoint]
    events: list[BranchEvent] = field(default_factory=list)
    stop: Stop | None = None
    changes: int = 0


class RecentPoints(list):
    """A run's points when they are kept elsewhere (:mod:`orbits.streaming`): the first and the last ``keep``
    are held (the stop rules look back at most five points), each appended point is handed to ``sink``, and
    ``len`` counts them all."""

    def __init__(self, first: BranchPoint, keep: int, sink: Callable[[BranchPoint], None]):
        super().__init__([first])
        self.keep, self.sink, self.count = keep, sink, 1
        sink(first)

    def append(self, point: BranchPoint) -> None:
        super().append(point)
        self.count += 1
        self.sink(point)
        if super().__len__() > self.keep + 1:
            del self[1]

    def __len__(self) -> int:
        return self.count


class ContIterable:
    """Continuation of ``problem`` from ``start`` in ``direction`` (+1/−1 along the curve's coordinate).

    Parameters
    ----------
    problem : orbits.problems.Problem
    start : BranchPoint
        a point on the curve (its tangent is turned to ``direction``).
    settings : orbits.Continuation
    direction : int
    solver : Shooting
        for rescues and signature changes (its time limit is cut to what ``settings.time_limit`` leaves).
    user_tests : tuple of TestFunction
        the user's events, located like the built-ins.
    label : str
        the progress bar's text.
    sink : callable(BranchPoint), optional
        receives every point of the run as it is added; then ``state.points`` holds only the first and the
        last few (:class:`RecentPoints`): a branch streamed to disk in flat memory.

    Iterating yields each accepted point; afterwards ``state`` holds points, events and the stop.
    """

    def __init__(self, problem: Problem, start: BranchPoint, settings, direction: int, *, solver: Shooting,
                 user_tests: tuple[TestFunction, ...] = (), label: str = "",
                 sink: Callable[[BranchPoint], None] | None = None):
        self.settings, self.direction, self.solver, self.user_tests = settings, direction, solver, user_tests
        self.label = label or problem.parameter
        self.parameter = problem.parameter
        self.rules = settings.rules()
        start = self.valued(start)
        k = problem.coordinate
        if start.tangent[k] * direction < 0:  # the tangent-dependent tests flip with it
            start = self.valued(problem.point(problem.corrected(problem.u_of(start), -start.tangent)))
        self.first_amplitude = float(np.max(start.amplitude)) if start.amplitude.size else 1.0
        points = [start] if sink is None else RecentPoints(start, RECENT, sink)
        self.state = ContState(problem, palc.Marcher(problem.G, problem.u_of(start), start.tangent,
                                                     problem.steps(settings.steps)), start, points)
        self.finder = EventFinder(self.state, settings, user_tests, self.valued, self.first_amplitude)

    # ------------------------------------------------------------------ the loop
    def __iter__(self):
        st, state = self.settings, self.state
        started = time.perf_counter()
        deadline = None if st.time_limit is None else started + st.time_limit
        bar = progress_bar(st.progress, st.max_points, f"{self.label} {'+' if self.direction > 0 else '-'}", "pt")
        yield state.current
        try:
            while len(state.points) < st.max_points:
                if deadline is not None and time.perf_counter() > deadline:
                    state.stop = Stop("time_limit", f"time limit of {st.time_limit:g} s reached after "
                                      f"{len(state.points)} points", state.current.value)
                    return
                c = self.advance(deadline)
                if c is None:
                    return
                new, bound = self.cut(c)
                if new is None:
                    if bound is RETRY:
                        continue
                    return
                boundary = self.finder.events_between(state.current, new)
                if boundary is RETRY:
                    if self.retry(c, "the step jumped to another part of the solution set", new.value)[1] is RETRY:
                        continue
                    return
                if boundary is not None:
                    if not self.go_beyond(boundary, deadline):
                        return
                    bar.update(1)
                    yield state.current
                    continue
                state.marcher.accept(palc.Corrected(state.problem.u_of(new), new.tangent, new.residual, 0, c.DG))
                state.points.append(new)
                state.current = new
                bar.update(1)
                yield new
                remeshed = state.problem.remeshed(new)
                if remeshed is not None:
                    self.restart(*remeshed)
                if bound is not None:
                    state.stop = Stop("bound", f"reached the bound {bound[1]} = {bound[0]:g}", bound[0])
                    return
                if self.limits():
                    return
            state.stop = Stop("max_points", f"reached max_points = {st.max_points}", state.current.value)
        finally:
            bar.close()

    def run(self) -> ContState:
        for _ in self:
            pass
        return self.state

    # ------------------------------------------------------------------ steps
    def advance(self, deadline: float | None) -> palc.Corrected | None:
        """The next corrected point: the marcher (halving the step down to ds_min), else a rescue by the
        full solvers one small step on; None (with the stop set) when all fail."""
        state, st = self.state, self.settings
        c = state.marcher.advance()
        if c is not None:
            return c
        problem, current = state.problem, state.current
        travel = np.sign(current.tangent[problem.coordinate]) or self.direction
        notes = []
        for step in (st.ds, 0.1 * st.ds):
            delta = travel * step * max(1.0, abs(current.value))
            if self.past_bound(current.value + delta) is not None:
                continue
            c, note = problem.rescue(current, delta, self.solver, deadline)
            if c is not None:
                state.marcher = palc.Marcher(problem.G, c.u, c.tangent, problem.steps(st.steps))
                return c
            notes.append(note)
        rescue = "; ".join(n for n in notes if n) or "no rescue step fits inside the bounds"
        message = (f"the corrector failed at {problem.parameter} = {current.value:.12g} (step fell below ds_min = "
                   f"{st.ds_min:g}: {state.marcher.failure}) and the rescue failed too ({rescue}); this is a failure "
                   "of the solvers, not the end of the family")
        homoclinic = self.stalled_homoclinic()
        state.stop = homoclinic or Stop("solver_failure", message, current.value, "corrector")
        return None

    def past_bound(self, value: float) -> float | None:
        """The bound on the curve's own coordinate that ``value`` lies beyond, if any."""
        problem, size = self.state.problem, self.state.marcher.u.size
        for index, lo, hi, _ in problem.limits:
            if index % size == problem.coordinate % size and not lo <= value <= hi:
                return lo if value < lo else hi
        return None

    def cut(self, c: palc.Corrected):
        """The point at c, cut back to a bound it passed or to a value of ``points_at`` it stepped over:
        (point, (bound value, name) or None). When the landing does not converge the step is retried at
        half its length, (None, RETRY); below ``ds_min`` the run stops (None, None) with the reason."""
        state, st = self.state, self.settings
        problem = state.problem
        ua = state.marcher.u
        steps = problem.steps(st.steps)
        bound = None
        for index, lo, hi, name in problem.limits:
            if not lo <= c.u[index] <= hi:
                value = lo if c.u[index] < lo else hi
                landed = palc.at_coordinate(problem.G, ua, c.u, index, value, steps)
                if landed is None:
                    return self.retry(c, f"could not converge at the bound {name} = {value:g}", value)
                c, bound = landed, (value, name)
                break
        k = problem.coordinate
        a, b = ua[k], c.u[k]
        inside = [v for v in st.points_at if min(a, b) < v < max(a, b)
                  and abs(v - a) > 1e-12 * (1 + abs(v)) and abs(v - b) > 1e-12 * (1 + abs(v))]
        if inside:
            value = min(inside, key=lambda v: abs(v - a))
            landed = palc.at_coordinate(problem.G, ua, c.u, k, value, steps)
            if landed is None:
                return self.retry(c, f"could not land on {problem.parameter} = {value:.12g} (points_at)", value)
            c, bound = landed, None
        return self.valued(problem.point(c)), bound

    def retry(self, c: palc.Corrected, why: str, value: float):
        """(None, RETRY) with the marcher's next step half the one that failed to land; (None, None) and a
        solver-failure stop when that would fall below ds_min."""
        marcher, st = self.state.marcher, self.settings
        half = 0.5 * float(np.linalg.norm(c.u - marcher.u))
        if half >= st.ds_min:
            marcher.ds = half
            return None, RETRY
        self.state.stop = Stop("solver_failure", f"{why}, even with steps down to ds_min = {st.ds_min:g}; this is a "
                               "failure of the corrector, not the end of the family", value, "corrector")
        return None, None

    def valued(self, point: BranchPoint) -> BranchPoint:
        """``point`` with the values of the user's test functions added."""
        if not self.user_tests:
            return point
        values = {}
        for test in self.user_tests:
            try:
                values[test.name] = float(test.value(point))
            except Exception as exc:  # the user's code: name it, whatever it raised
                raise ModelError(f"user event {test.name!r} failed at {self.parameter} = {point.value:.12g}: "
                                 f"{type(exc).__name__}: {exc}") from None
        return replace(point, tests={**point.tests, **values})

    def restart(self, problem: Problem, start: BranchPoint) -> None:
        state = self.state
        state.problem, state.current = problem, self.valued(start)
        state.marcher = palc.Marcher(problem.G, problem.u_of(start), start.tangent, problem.steps(self.settings.steps))

    def go_beyond(self, boundary: BranchEvent, deadline: float | None) -> bool:
        """End the run at an admissibility event, or change problem past it; False when the run ends."""
        state, st = self.state, self.settings
        state.points.append(boundary.point)
        state.current = boundary.point
        if state.stop is not None:
            return False
        name = state.problem.parameter
        if boundary.kind == "amplitude_zero":
            state.stop = Stop("limit", f"amplitude_zero at {name} = {boundary.value:.12g}: {boundary.detail}",
                              boundary.value)
            return False
        if not state.problem.changes_signature:
            state.stop = Stop("admissibility", f"at {name} = {boundary.value:.12g}, {boundary.detail}",
                              boundary.value)
            return False
        if not (st.signature_changes and state.changes < st.max_signature_changes):
            state.stop = Stop("event", f"at {name} = {boundary.value:.12g}, {boundary.detail}",
                              boundary.value)
            return False
        state.changes += 1
        old = state.problem
        try:
            problem, start = old.beyond(boundary, self.solver, deadline)
        except OrbitsError as exc:
            state.stop = Stop("event", f"admissibility lost at {name} = {boundary.value:.12g} ({boundary.detail}); no "
                              f"orbit with a new signature found past it: {exc}", boundary.value)
            return False
        self.restart(problem, start)
        state.events.append(BranchEvent("signature_change", name, start.value, start, boundary.segment, boundary.guard,
                                        f"{boundary.point.signature} ⇒ {start.signature} (after {boundary.kind})",
                                        boundary.test, _system(problem)))
        state.points.append(state.current)
        return True

    # ------------------------------------------------------------------ stop rules
    def limits(self) -> bool:
        """Apply the stop rules (period → ∞, amplitude → 0 or ∞): record the event and stop."""
        state = self.state
        name = state.problem.parameter
        for rule in self.rules:
            hit = rule.check(state.points, name, self.first_amplitude)
            if hit is not None:
                kind, value, detail, message = hit
                state.events.append(BranchEvent(kind, name, value, state.points[-1], detail=detail,
                                                system=_system(state.problem)))
                state.stop = Stop("limit", message, value)
                return True
        return False

    def stalled_homoclinic(self) -> Stop | None:
        """A run that fails after its period has grown several-fold while λ stood still is ending in a
        homoclinic connection (the orbit's time near the equilibrium diverges): record it."""
        state = self.state
        if "homoclinic" not in self.settings.detect or len(state.points) < 3:
            return None
        last, first = state.points[-1], state.points[0]
        values = np.array([p.value for p in state.points[-5:]])
        if last.period > 4 * first.period and np.ptp(values) <= 1e-6 * max(1.0, abs(last.value)):
            name = state.problem.parameter
            value = extrapolate_homoclinic(state.points[-3:])
            state.events.append(BranchEvent("homoclinic", name, value, last, detail=(
                f"the period grew from {first.period:.6g} to {last.period:.6g} while {name} converged to "
                f"{value:.12g}, where the corrector failed: period → ∞"), system=_system(state.problem)))
            return Stop("limit", f"period → ∞ near {name} = {value:.12g} (the corrector failed there)", value)
        return None


class EventFinder:
    """Finds, locates and records the events between two points of a run (see the module docstring)."""

    def __init__(self, state: ContState, settings, user_tests: tuple[TestFunction, ...], valued, first_amplitude: float):
        self.state, self.settings, self.user_tests = state, settings, user_tests
        self.valued, self.first_amplitude = valued, first_amplitude

    def watched(self) -> list[TestFunction]:
        detect = self.settings.detect
        return [t for t in self.state.problem.tests if t.kind in detect] + list(self.user_tests)

    def events_between(self, a: BranchPoint, b: BranchPoint) -> BranchEvent | str | None:
        """Locate the events between a and b, add them, and return the admissibility event that ends the
        stretch, if any (then ``b`` is not accepted: the curve ends, or changes problem, there); RETRY, with
        nothing added, when locating shows that b is not on the stretch of the curve that continues a."""
        state = self.state
        found, failed = [], []
        for test in self.watched():
            va, vb = a.tests.get(test.name), b.tests.get(test.name)
            if va is None or vb is None or not test.crosses(va, vb):
                continue
            located, reason = self.locate(a, b, test)
            if located is not None:
                found.append(self.vanishing(located))
            elif reason:
                failed.append((test, reason))
        if any(reason.startswith(LEFT_STRETCH) for _, reason in failed):
            return RETRY  # b lies on another part of the solution set than a: a shorter step, not an event
        found.sort(key=lambda e: abs(e.value - a.value))
        boundary = next((e for e in found if e.kind in ADMISSIBILITY + ("amplitude_zero",)), None)
        for test, reason in failed:
            event = BranchEvent(test.kind, state.problem.parameter, b.value, b, test.segment, test.guard,
                                f"{test.name} changes sign between {state.problem.parameter} = {a.value:.12g} and "
                                f"{b.value:.12g} but could not be located: {reason}", test.name, _system(state.problem),
                                located=False)
            state.events.append(event)
            if test.one_sided and boundary is None:
                state.stop = Stop("solver_failure", event.detail, a.value, "locate")
                return BranchEvent(test.kind, state.problem.parameter, a.value, a, test.segment, test.guard,
                                   event.detail, test.name, _system(state.problem), located=False)
        if boundary is not None:
            coincident = [e for e in found if e is not boundary and e.kind in ("fold", "branch_point") and
                          abs(e.value - boundary.value) <= COINCIDENT * (1 + abs(boundary.value))]
            if coincident:
                boundary = replace(boundary, detail=boundary.detail + "; the shooting equations of this signature "
                                   f"{' and '.join(e.kind.replace('_', ' ') for e in coincident)} here too (τ_λ → 0 with "
                                   "the tangency): that is the grazing seen through the old signature, not a "
                                   "bifurcation of the family")
            found = [e for e in found if e is not boundary and e not in coincident and
                     abs(e.value - a.value) < abs(boundary.value - a.value)] + [boundary]
        for event in found:
            if any(e.kind == event.kind and e.segment == event.segment and
                   abs(e.value - event.value) <= 1e-8 * (1 + abs(event.value)) for e in state.events):
                continue  # the same event met again where the branch stands still in λ
            state.events.append(event)
        return boundary

    def vanishing(self, event: BranchEvent) -> BranchEvent:
        """An admissibility event of an orbit already shrunk to a point is the orbit's vanishing."""
        limit = self.settings.amplitude_limit * self.first_amplitude
        if event.kind not in ADMISSIBILITY or "amplitude_zero" not in self.settings.detect or \
                np.max(event.point.amplitude) >= limit:
            return event
        return replace(event, kind="amplitude_zero", detail=(
            f"the orbit shrinks to a point at {event.parameter} = {event.value:.12g} (amplitude "
            f"{np.max(event.point.amplitude):.2e}; also {event.detail})"))

    def locate(self, a: BranchPoint, b: BranchPoint, test: TestFunction) -> tuple[BranchEvent | None, str]:
        """The event of ``test`` between a and b on the curve, or (None, why not)."""
        problem = self.state.problem
        ua, ub = problem.u_of(a), problem.u_of(b)
        du = ub - ua
        border = du / np.linalg.norm(du)
        cache: dict[float, BranchPoint] = {0.0: a, 1.0: b}

        def at(s: float) -> BranchPoint:
            if s not in cache:
                c = palc.correct(problem.G, ua + s * du, border, problem.steps(self.settings.steps))
                if c is None:
                    raise _Unlocated(f"the corrector failed at s = {s:.6g} of the secant")
                c.tangent = c.tangent if c.tangent @ a.tangent >= 0 else -c.tangent
                cache[s] = self.valued(problem.point(c))
            return cache[s]

        def value(s: float) -> float:
            v = problem.refine(test, at(s))
            if not np.isfinite(v):
                raise _Unlocated(f"{test.name} is not finite at s = {s:.6g} of the secant")
            return v

        try:
            fa, fb = value(0.0), value(1.0)
            if fa * fb > 0:
                return None, ""  # the sampled monitor changed sign, the exact value does not: no event
            dl = abs(b.value - a.value)
            xtol = min(1e-6, self.settings.locate_tol / dl) if dl > 0 else 1e-10
            from scipy.optimize import brentq  # here, not at import: SciPy's optimize costs 0.1 s of start-up

            s = brentq(value, 0.0, 1.0, xtol=max(xtol, 1e-15), rtol=1e-14, maxiter=200)
            p = at(s)
        except (_Unlocated, OrbitsError, ValueError, RuntimeError) as exc:
            return None, str(exc)
        lo, hi = sorted((a.value, b.value))
        if not lo - 1e-9 * (1 + abs(lo)) <= p.value <= hi + 1e-9 * (1 + abs(hi)):
            # the secant's corrector landed on another part of the solution set: no event of this stretch
            return None, (f"{LEFT_STRETCH} for {problem.parameter} = {p.value:.12g}, outside [{lo:.12g}, {hi:.12g}]: "
                          "the step is too long for the curve here (lower ds_max)")
        if test.kind == "neimark_sacker" and not is_neimark_sacker(p.multipliers):
            return None, ""  # a neutral saddle (real μ_i μ_j = 1): no event
        detail = problem.describe(test, p)
        return BranchEvent(test.kind, problem.parameter, p.value, p, test.segment, test.guard, detail, test.name,
                           _system(problem)), ""


class _Unlocated(Exception):
    """Raised inside ``locate`` when a trial point cannot be had."""


def _system(problem: Problem):
    return getattr(problem, "system", None)


def extrapolate_homoclinic(points: list[BranchPoint]) -> float:
    """λ∞ from λ = λ∞ + C e^{−σ T} through the last three points (the last λ if the fit fails)."""
    T = np.array([p.period for p in points])
    lam = np.array([p.value for p in points])
    r = (lam[0] - lam[1]) / (lam[1] - lam[2]) if lam[1] != lam[2] else np.nan

    def ratio(sigma):
        e = np.exp(-sigma * (T - T[2]))
        return (e[0] - e[1]) / (e[1] - e[2]) - r

    from scipy.optimize import brentq

    try:
        sigma = brentq(ratio, 1e-6, 50.0 / max(T[2] - T[0], 1e-12))
        C = (lam[1] - lam[2]) / (np.exp(-sigma * (T[1] - T[2])) - 1.0)
        return float(lam[2] - C)
    except (ValueError, ZeroDivisionError, FloatingPointError):
        return float(lam[-1])

