"""Continuation of hybrid periodic orbits in one parameter, with events and signature changes.

The curve is G(u) = F(z, p(λ)) = 0 in u = (z, λ), z the shooting unknowns of one signature and λ
the continued parameter (:class:`orbits.problems.OrbitFamily`); the driver of
:mod:`orbits.driver` steps along it with Newton correctors on the exact CasADi Jacobian
[F_z, F_λ], evaluates the test functions of :mod:`orbits.events` (and the user's) at every
accepted point and locates each sign change on the curve to ``locate_tol`` in λ.

When an admissibility margin crosses zero (grazing, interior grazing, collapse, a condition) the
orbit beyond is not an orbit of the system. With ``signature_changes`` the branch goes on: from
the located orbit, one period is simulated just past the event; the event sequence it follows is
the new signature and its states the guess; the shooting problem of the new signature is solved
(with the user's :class:`orbits.Shooting`) and continuation resumes on it. Otherwise the branch
stops there. This module holds the settings and the thin entry points; the loop is the driver's.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from . import palc, settings
from .branch import Branch, BranchEvent, BranchPoint
from .driver import AmplitudeGrowth, AmplitudeZero, ContIterable, PeriodLimit
from .errors import Interrupted, ModelError, OrbitNotFound
from .events import DETECTABLE, user_events
from .find import verified_orbit
from .maps import MapCycle
from .orbit import Orbit
from .problems import OrbitFamily, Problem
from .settings import interval, with_options
from .shooting import Shooting, nodes_for
from .signature import Signature
from .stops import Stop
from .system import HybridSystem


@settings.named_fields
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
    only when stderr is a terminal). ``points_at``: values of the curve's parameter where a point is
    landed exactly, whenever the curve passes them (AUTO's UZR).
    """

    ds: float = 0.02
    ds_min: float = 1e-9
    ds_max: float = 0.5
    tol: float = 1e-12
    max_corrector: int = 8
    max_points: int = 1000
    samples: int = 8
    detect: tuple[str, ...] = DETECTABLE
    locate_tol: float = 1e-10
    signature_changes: bool = False
    max_signature_changes: int = 20
    period_limit: float = 50.0
    amplitude_limit: float = 1e-3
    amplitude_growth: float = 1e3
    time_limit: float | None = None
    progress: bool | None = None
    points_at: tuple[float, ...] = ()

    def __post_init__(self):
        detect = (self.detect,) if isinstance(self.detect, str) else self.detect
        try:
            detect = tuple(detect)
        except TypeError:
            raise ModelError(f"Continuation.detect must be event kinds, e.g. ('fold', 'grazing'), got {self.detect!r}") from None
        unknown = [k for k in detect if k not in DETECTABLE]
        if unknown:
            raise ModelError(f"unknown event kinds {unknown} in Continuation.detect; known: {list(DETECTABLE)}")
        object.__setattr__(self, "detect", detect)
        try:
            points_at = tuple(sorted(float(v) for v in ((self.points_at,) if np.isscalar(self.points_at)
                                                        else self.points_at)))
        except (TypeError, ValueError):
            raise ModelError(f"Continuation.points_at must be parameter values, got {self.points_at!r}") from None
        if not all(np.isfinite(points_at)):
            raise ModelError(f"Continuation.points_at must be finite, got {self.points_at!r}")
        object.__setattr__(self, "points_at", points_at)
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

    @classmethod
    def of(cls, given: Continuation | None, options: dict) -> Continuation:
        """``given`` (default: ``Continuation()``) with ``options`` changed; a ModelError for anything else."""
        if given is None:
            given = cls()
        elif not isinstance(given, cls):
            raise ModelError(f"settings must be an orbits.Continuation (or None), got {given!r}")
        return with_options(given, options)

    def replace(self, **options) -> Continuation:
        """A copy with ``options`` changed (validated; an unknown option is named)."""
        return settings.with_options(self, options)

    @property
    def steps(self) -> palc.Steps:
        return palc.Steps(ds=self.ds, ds_min=self.ds_min, ds_max=self.ds_max, tol=self.tol,
                          max_corrector=self.max_corrector)

    def rules(self) -> tuple:
        """The stop rules the driver applies after each point (see :mod:`orbits.driver`)."""
        return tuple(rule for kind, rule in (("homoclinic", PeriodLimit(self.period_limit)),
                                             ("amplitude_zero", AmplitudeZero(self.amplitude_limit)),
                                             ("amplitude_infinite", AmplitudeGrowth(self.amplitude_growth)))
                     if kind in self.detect)


def continuation(orbit: Orbit, parameter: str, bounds: tuple[float, float], *, settings: Continuation | None = None,
                 direction: str | int = "both", solver: Shooting | None = None,
                 events: Mapping[str, Callable[[BranchPoint], float]] | None = None, **options) -> Branch:
    """Continue ``orbit`` in ``parameter`` within ``bounds`` = (low, high).

    Parameters
    ----------
    orbit : Orbit or MapCycle
        the start; a map cycle is continued on the map's own equations (:func:`orbits.map_cycles.continue_cycle`).
    parameter : str
        the parameter λ continued.
    bounds : (float, float)
        λ stays in [low, high]; an end that reaches a bound lands on it exactly.
    settings : Continuation, optional
        step control, events detected, stop rules, ``points_at`` (values landed on exactly).
    direction : ``"both"``, +1 (increasing λ) or −1.
    solver : Shooting, optional
        used for every full solve of the run (rescues of a stalled corrector, signature changes).
    events : {name: callable(point) -> float}, optional
        user test functions: each sign change between two points is located to ``locate_tol`` and
        listed in ``branch.events`` with kind ``"user"``.
    **options
        fields of ``settings`` to override (e.g. ``max_points=200, signature_changes=True``).

    Returns
    -------
    Branch
        points in order of increasing arclength from the backward end, events, and a :class:`Stop` per end
        (a :class:`orbits.map_cycles.MapBranch` for a map cycle).

    Raises
    ------
    ModelError
        an unknown parameter, bad bounds or settings, a user event that fails.
    """
    if isinstance(orbit, MapCycle):
        from .map_cycles import continue_cycle

        return continue_cycle(orbit, parameter, bounds, settings=settings, direction=direction, solver=solver,
                              events=events, **options)
    if not isinstance(orbit, Orbit):
        raise ModelError(f"continuation starts from an Orbit (find_orbit) or a MapCycle, not {type(orbit).__name__}")
    settings = Continuation.of(settings, options)
    family, start = orbit_family(orbit, parameter, bounds, settings)
    return run_both(family, start, settings, direction, checked_solver(solver), user_events(events), Branch)


def orbit_family(orbit: Orbit, parameter: str, bounds: tuple[float, float],
                 settings: Continuation) -> tuple[OrbitFamily, BranchPoint]:
    """The curve of ``orbit``'s signature in ``parameter`` within ``bounds``, and its first point (``orbit``
    corrected onto it)."""
    system = orbit.system
    index = system.params.index(parameter)
    lo, hi = interval(bounds, orbit.p[index], parameter)
    family = OrbitFamily(system, orbit.signature, index, orbit.p, settings.samples,
                         nodes_for(system, orbit.signature, orbit.durations, orbit.p), (lo, hi))
    return family, family.point(family.corrected(family.u_from(orbit.states, orbit.durations, orbit.p)))


def directions(direction) -> tuple[int, ...]:
    """The runs ``direction`` asks for: (+1, −1) for ``"both"``, (+1,) for +1 or ``"+"``, (−1,) for −1 or ``"-"``."""
    known = {"both": (+1, -1), 1: (+1,), -1: (-1,), "+": (+1,), "-": (-1,)}
    dirs = next((d for k, d in known.items() if type(k) is type(direction) and k == direction), None)
    if dirs is None:
        raise ModelError(f"direction must be 'both', +1 or -1, got {direction!r}")
    return dirs


def run_both(problem: Problem, start: BranchPoint, settings: Continuation, direction, solver: Shooting, user_tests,
             build: Callable, *extra) -> Branch:
    """Run the driver from ``start`` in the ``direction``s asked for and join the runs into one result,
    ``build(system, parameter, points, events, stops, *extra)`` (see :func:`drive`)."""
    return drive([(d, problem, start) for d in directions(direction)], settings, solver, user_tests, build, extra)


def drive(legs: list, settings: Continuation, solver: Shooting, user_tests, build: Callable, extra: tuple = (),
          so_far: Branch | None = None) -> Branch:
    """Run the driver on each leg ``(direction, problem, start)`` in turn and join the runs, after the points,
    events and stops of ``so_far`` when given, into ``build(system, parameter, points, events, stops, *extra)``.

    On Ctrl-C: :class:`orbits.errors.Interrupted` carrying the result so far, the interrupted end's stop of
    reason ``interrupted``, as are those of the legs not begun (they start from their own start point)."""
    points, events = (list(so_far.points), list(so_far.events)) if so_far is not None else ([], [])
    stops = dict(so_far.stops) if so_far is not None else {}
    problem = legs[0][1]
    system, parameter = getattr(problem, "system", None), problem.parameter
    for k, (d, problem, start) in enumerate(legs):
        run = ContIterable(problem, start, settings, d, solver=solver, user_tests=user_tests)
        try:
            state, interrupted = run.run(), False
        except KeyboardInterrupt:  # the curve so far goes with the interrupt to whoever saves it
            state, interrupted = run.state, True
            state.stop = Stop("interrupted", f"interrupted after {len(state.points)} points at {parameter} = "
                              f"{state.current.value:.12g}", state.current.value)
        stops[_side(d)] = state.stop
        points, events = join(points, events, state, d)
        if interrupted:
            for later, _, begin in legs[k + 1:]:
                stops[_side(later)] = Stop("interrupted", f"not begun: interrupted before this direction started "
                                           f"from {parameter} = {begin.value:.12g}", begin.value)
            raise Interrupted(build(system, parameter, points, events, stops, *extra), state.stop.message) from None
    return build(system, parameter, points, events, stops, *extra)


def _side(d: int) -> str:
    return "forward" if d > 0 else "backward"


def resume_branch(branch: Branch, bounds: tuple[float, float], *, settings: Continuation | None = None,
                  solver: Shooting | None = None, events: Mapping[str, Callable[[BranchPoint], float]] | None = None,
                  **options) -> Branch:
    """Go on with an interrupted continuation: every end of ``branch`` whose stop is ``interrupted`` is continued
    from that end's point, outwards, and the runs are joined to the branch.

    The end points are corrected again on their signature's shooting equations before the driver starts, so
    a branch loaded from its file (``Branch.load(path, system)``) resumes as well as the ``partial`` of an
    :class:`orbits.Interrupted` does. An end not yet begun when the interrupt came is the branch's start,
    which is its backward end.

    Parameters
    ----------
    branch : Branch
        a branch of a flow (:class:`orbits.HybridSystem`) with at least one interrupted end.
    bounds : (float, float)
        bounds of the continued parameter for the runs that resume.
    settings, solver, events, **options
        as for :func:`continuation`.

    Returns
    -------
    Branch
        the whole branch, in order of arclength from its backward end, with each resumed end's new stop.

    Raises
    ------
    ModelError
        not a branch of a flow, no interrupted end, an end outside ``bounds``.
    Interrupted
        interrupted again: ``partial`` is the branch so far, resumable in its turn.
    """
    if not isinstance(branch, Branch) or not isinstance(branch.system, HybridSystem) or not branch.points:
        raise ModelError("resume_branch continues a Branch of an orbits.HybridSystem with points (an interrupted "
                         f"continuation's), got {type(branch).__name__}")
    ends = [side for side in ("forward", "backward") if side in branch.stops and branch.stops[side].reason == "interrupted"]
    if not ends:
        raise ModelError("the branch has no interrupted end to resume (its ends: "
                         + "; ".join(f"{side}: {stop.reason}" for side, stop in branch.stops.items()) + ")")
    settings = Continuation.of(settings, options)
    system, parameter = branch.system, branch.parameter
    index = system.params.index(parameter)
    legs = []
    for side in ends:
        d, end = (+1, branch.points[-1]) if side == "forward" else (-1, branch.points[0])
        lo, hi = interval(bounds, end.value, parameter)
        nodes = end.nodes or (1,) * len(end.signature)
        family = OrbitFamily(system, Signature(list(end.signature)), index, end.p, settings.samples, tuple(nodes),
                             (lo, hi))
        legs.append((d, family, family.point(family.corrected(family.u_of(end), end.tangent))))
    return drive(legs, settings, checked_solver(solver), user_events(events), Branch, so_far=branch)


def join(points: list, events: list, state, d: int) -> tuple[list, list]:
    """The points and events so far with those of one more run in direction d, in branch order."""
    if d < 0:
        points = list(reversed(state.points)) + points[1:] if points else list(reversed(state.points))
        return points, list(reversed(state.events)) + events
    return points + (state.points[1:] if points else state.points), events + state.events


def switch_branch(event: BranchEvent, bounds: tuple[float, float], *, settings: Continuation | None = None,
                  solver: Shooting | None = None, events: Mapping[str, Callable] | None = None, **options) -> Branch:
    """Switch at a period-doubling event onto the branch of the doubled orbit and continue it.

    On the doubled signature (the period-1 signature twice) the period-1 orbit traversed twice is a
    solution for every λ, and at the period doubling a second branch crosses it: there the null
    space of [F_z, F_λ] is two-dimensional, spanned by the doubled period-1 tangent and a direction
    w that perturbs the two halves oppositely. The first point of the new branch is the corrector's
    answer from u_PD + ds w with the border w; continuation then goes on away from the event.

    Raises
    ------
    ModelError
        the event is not a located period doubling, or carries no system.
    OrbitNotFound
        no doubled orbit next to the event.
    """
    flow_system(event, "branch switching")
    if event.kind != "period_doubling" or not event.located:
        raise ModelError(f"branch switching needs a located period_doubling event, not {event.kind!r}"
                         f"{'' if event.located else ' (not located)'}")
    settings = Continuation.of(settings, options)
    system, point = event.system, event.point
    index = system.params.index(event.parameter)
    lo, hi = interval(bounds, point.value, event.parameter)
    sig = point.signature
    nodes = point.nodes or (1,) * len(sig)
    family = OrbitFamily(system, Signature(list(sig) * 2), index, point.p, settings.samples, tuple(nodes) * 2, (lo, hi))
    u = family.u_from(np.vstack([point.states] * 2), np.tile(point.durations, 2), point.p)
    _, DG = family.G(u)
    t_nodes, t_durations = point.tangent[:-1 - len(sig)], point.tangent[-1 - len(sig):-1]
    trivial = np.concatenate([t_nodes, t_nodes, t_durations, t_durations, point.tangent[-1:]])
    trivial /= np.linalg.norm(trivial)
    half = t_nodes.size
    null = np.linalg.svd(DG)[2][-2:]
    w = max((v - (v @ trivial) * trivial for v in null), key=np.linalg.norm)
    w /= np.linalg.norm(w)
    for ds in settings.ds * np.array([1.0, 0.25, 4.0, 0.05]):
        c = palc.correct(family.G, u + ds * w, w, settings.steps)
        if c is not None and np.linalg.norm(c.u[:half] - c.u[half:2 * half]) > 1e-6 * max(1.0, np.linalg.norm(u[:half])):
            break
    else:
        raise OrbitNotFound(f"no doubled orbit found next to the period doubling at {event.parameter} = {point.value:.12g}")
    start = family.point(c)
    direction = int(np.sign(start.tangent[-1])) or 1
    return run_both(family, start, settings, direction, checked_solver(solver), user_events(events), Branch)


def orbit_at(branch: Branch, value: float) -> Orbit:
    """The verified orbit of ``branch`` at exactly ``branch.parameter`` = ``value`` (see :meth:`Branch.at`)."""
    a, b = branch.brackets(value)[0]
    family = OrbitFamily(branch.system, a.signature, branch.system.params.index(branch.parameter), a.p, 1, a.nodes)
    c = family.landed(a, b, value)
    return verified_orbit(family.problem, c.u[:-1], family.params(c.u[-1]))


def flow_system(event: BranchEvent, what: str) -> None:
    """A ModelError unless ``event`` is a BranchEvent carrying the hybrid system of its orbits (``what`` needs one)."""
    if not isinstance(event, BranchEvent):
        raise ModelError(f"{what} starts from an event of a branch (branch.events[i]), got {event!r}")
    if event.system is None:
        raise ModelError("the event carries no system (was the branch loaded without one?)")
    if not isinstance(event.system, HybridSystem):
        raise ModelError(f"{what} is built for orbits of a HybridSystem; for a map, continue the cycles of its "
                         "clocked form PiecewiseMap.hybrid()")


def checked_solver(solver: Shooting | None) -> Shooting:
    if solver is None:
        return Shooting()
    if not isinstance(solver, Shooting):
        raise ModelError(f"solver must be an orbits.Shooting, got {solver!r}")
    return solver

