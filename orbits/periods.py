"""Orbits at a prescribed period with one parameter free: the curve continued in the period.

On one signature the orbits of the family in λ solve F(z, p(λ)) = 0, and their period is the sum of
the durations in z, T = Σ_k T_k. The fixed-period curve appends that sum as one more equation and T
as one more unknown,

    G(u) = [F(z, p(λ)); Σ_k T_k − T] = 0,    u = (z, λ, T),    DG = [[F_z, F_λ, 0], [e_Tᵀ, 0, −1]],

with T as the curve's coordinate: each point is the orbit whose period is exactly T, with λ whatever it
must be there. The solution set is that of the family in λ; only the coordinate differs. That is what
makes it the right curve near a homoclinic end: λ converges while T → ∞, so a step in λ overshoots and a
step in T does not.

The fold watched is the family's (the λ component of the tangent vanishes: two orbits of one period
meet, a saddle-node of cycles), not the turning of the period, which is no bifurcation.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np

from . import palc
from .branch import Branch, BranchEvent, BranchPoint
from .continuation import Continuation, checked_solver, run_both
from .events import TestFunction, user_events
from .find import verified_orbit
from .orbit import Orbit
from .problems import OrbitFamily, Problem
from .settings import interval
from .shooting import Shooting, nodes_for

PERIOD = "period"
"""The name of the coordinate of a fixed-period curve in its points, frames and figures."""


class PeriodFamily(Problem):
    """Orbits of ``family``'s signature at prescribed periods, λ (``family``'s parameter) free: u = (z, λ, T)."""

    changes_signature = True
    parameter = PERIOD

    def __init__(self, family: OrbitFamily, bounds: tuple[float, float] | None = None,
                 free_bounds: tuple[float, float] | None = None):
        self.family, self.bounds, self.free_bounds = family, bounds, free_bounds
        self.system, self.free = family.system, family.parameter
        nz = self.nz = family.problem.nz
        self.coordinate = nz + 1
        self.limits = tuple(limit for limit in ((nz + 1, *bounds, PERIOD) if bounds else None,
                                                (nz, *free_bounds, self.free) if free_bounds else None) if limit)
        self.border = np.zeros(nz + 2)
        self.border[family.problem.durations_slice] = 1.0
        self.border[-1] = -1.0
        self.tests = family.tests

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        F, DF = self.family.G(u[:-1])
        return np.append(F, self.border @ u), np.vstack([np.column_stack([DF, np.zeros(F.size)]), self.border])

    def u_of(self, point: BranchPoint) -> np.ndarray:
        return np.concatenate([point.z, [point.p[self.family.index], point.period]])

    def point(self, c: palc.Corrected) -> BranchPoint:
        z, lam, T = c.u[:self.nz], c.u[self.nz], c.u[-1]
        p = self.family.params(lam)
        mu, amplitude, own = self.family.measures(z, p)
        tests = {"fold": float(c.tangent[self.nz]),
                 "branch_point": float(np.linalg.det(np.vstack([c.DG, c.tangent]))), **own}
        return self.family.make_point(z, p, float(T), mu, amplitude, tests, c.residual, c.tangent)

    def steps(self, steps: palc.Steps) -> palc.Steps:
        return self.family.steps(steps)

    def refine(self, test: TestFunction, point: BranchPoint) -> float:
        return self.family.refine(test, point)

    def describe(self, test: TestFunction, point: BranchPoint) -> str:
        text = self.family.describe(test, point)
        return f"{text} at {self.free} = {point.p[self.family.index]:.12g}"

    def with_family(self, family: OrbitFamily, orbit: BranchPoint | Orbit,
                    direction: int) -> tuple[PeriodFamily, BranchPoint]:
        """The same curve on ``family`` (finer sub-arcs or a new signature) and its point at ``orbit``."""
        problem = PeriodFamily(family, self.bounds, self.free_bounds)
        return problem, problem.point(problem.corrected(problem.u_from(orbit), direction=direction))

    def u_from(self, orbit: BranchPoint | Orbit) -> np.ndarray:
        """u = (z, λ, T) of an orbit or point of this curve's signature."""
        z = self.family.problem.pack(orbit.states, orbit.durations, orbit.p)
        return np.concatenate([z, [orbit.p[self.family.index], orbit.period]])

    def remeshed(self, point: BranchPoint):
        family = self.family.finer(point)
        if family is None:
            return None
        return self.with_family(family, point, int(np.sign(point.tangent[-1])) or 1)

    def beyond(self, event: BranchEvent, solver: Shooting, deadline: float | None):
        """Past an admissibility event: the orbit a step on in λ (the way λ travels here) on the signature
        the simulator follows there, as the first point of the curve on that signature."""
        t = event.point.tangent
        travel = np.sign(t[self.nz]) or np.sign(t[-1]) or 1.0
        family, orbit = self.family.past(event, travel, solver, deadline)
        return self.with_family(family, orbit, int(np.sign(t[-1])) or 1)


class PeriodBranch(Branch):
    """A fixed-period curve: ``value`` is the period; ``free`` the parameter that moves with it."""

    FORMAT = "orbits.period_branch/1"

    def __init__(self, system, parameter: str, points, events, stops, free: str = ""):
        super().__init__(system, parameter, points, events, stops)
        self.__dict__.update(free=free)

    def row(self, point: BranchPoint, index: int | None = None) -> dict:
        return {**super().row(point, index), self.free: point.params[self.free]}

    def at(self, value: float) -> Orbit:
        """The verified orbit of this curve whose period is exactly ``value`` (its ``free`` parameter is then
        ``branch.at(T).params[branch.free]``).

        Raises
        ------
        ModelError
            ``value`` lies outside the periods the curve covers, or it has no system.
        OrbitNotFound
            the corrector does not converge there.
        """
        a, b = self.brackets(value)[0]
        family = OrbitFamily(self.system, a.signature, self.system.params.index(self.free), a.p, 1, a.nodes)
        problem = PeriodFamily(family)
        c = problem.landed(a, b, value)
        return verified_orbit(family.problem, c.u[:problem.nz], family.params(c.u[problem.nz]))

    def to_dict(self) -> dict:
        return {**super().to_dict(), "free": self.free}

    @classmethod
    def fields_of(cls, data: dict) -> dict:
        return {"free": str(data["free"])}

    def plot(self, y: str | None = None, ax=None, label: str | None = None, **options):
        """The free parameter (or ``y``, a column of ``frame``) against the period; styles as
        :meth:`Branch.plot`. Returns the axes."""
        return super().plot(y=y or self.free, ax=ax, label=label, **options)

    def __repr__(self) -> str:
        stops = {k: str(v) for k, v in self.stops.items()}
        return f"PeriodBranch(period with {self.free} free: {len(self.points)} points, stops {stops})"


def continue_period(orbit: Orbit, free: str, bounds: tuple[float, float], *, free_bounds: tuple[float, float] | None = None,
                    settings: Continuation | None = None, direction: str | int = "both", solver: Shooting | None = None,
                    events: Mapping[str, Callable[[BranchPoint], float]] | None = None, **options) -> PeriodBranch:
    """Continue ``orbit`` in its period T within ``bounds``, parameter ``free`` solved for at each T.

    Parameters
    ----------
    orbit : Orbit
        the start; its period must lie within ``bounds``.
    free : str
        the parameter λ that is left free (one unknown for the one equation Σ_k T_k = T).
    bounds : (float, float)
        the periods covered; an end that reaches one lands on it exactly.
    free_bounds : (float, float), optional
        bounds on λ: the curve stops where λ reaches one.
    settings, direction, solver, events, **options
        as for :func:`orbits.continuation`; ``points_at`` are periods, direction +1 is increasing period.

    Returns
    -------
    PeriodBranch
        points with ``value`` the period, events and stops as for a branch.

    Raises
    ------
    ModelError
        an unknown parameter, bad bounds or settings, the orbit's period or ``free`` outside its bounds.
    """
    settings = Continuation.of(settings, options)
    # the period is the coordinate here and its bounds end the curve: no period-limit rule
    settings = settings.replace(detect=tuple(k for k in settings.detect if k != "homoclinic"))
    system = orbit.system
    index = system.params.index(free)
    lam = None if free_bounds is None else interval(free_bounds, orbit.p[index], free)
    family = OrbitFamily(system, orbit.signature, index, orbit.p, settings.samples,
                         nodes_for(system, orbit.signature, orbit.durations, orbit.p))
    problem = PeriodFamily(family, interval(bounds, orbit.period, PERIOD), lam)
    start = problem.point(problem.corrected(problem.u_from(orbit)))
    return run_both(problem, start, settings, direction, checked_solver(solver), user_events(events), PeriodBranch, free)
