"""Cycles of a piecewise-smooth map continued in one parameter, directly on the map's own equations.

A k-cycle of x ↦ F_r(x, p) visiting regions (r_1, …, r_k) is a zero of

    G(u) = [F_{r_1}(x_1, p) − x_2;  F_{r_2}(x_2, p) − x_3;  …;  F_{r_k}(x_k, p) − x_1],    u = (x_1, …, x_k, λ),

with DG from CasADi. Its multipliers are the eigenvalues of M = J_k ⋯ J_1, J_i = ∂F_{r_i}/∂x at x_i (a map
has no trivial multiplier). The test functions are those of the flows (fold τ_λ, branch point, period
doubling, Neimark–Sacker for n ≥ 2) and, for admissibility, the border margins h_{r_i, j}(x_i, p) ≥ 0 of
every inequality j of every point's region: where one reaches zero the cycle collides with the border
of its region (a border-collision bifurcation, the map's grazing); beyond it the point lies in
another piece and the cycle of the old sequence is not a cycle of the map. With signature changes
the curve goes on with that point's region replaced by the neighbouring piece, if a cycle of the new
sequence exists just past the border (persistence); otherwise it stops there and says so.

Points are :class:`orbits.BranchPoint` values with the cycle's points as ``states`` (k, n), one unit
of discrete time per iteration as ``durations`` (``period`` = k) and the regions as the segments of the
``signature`` (mode = piece, event = ``"step"``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import casadi as ca
import numpy as np

from . import palc
from .bifurcations import multiplier_tests
from .branch import Branch, BranchEvent, BranchPoint
from .continuation import Continuation, checked_solver, run_both
from .errors import ModelError, OrbitNotFound
from .events import builtin, user_events
from .maps import MapCycle, PiecewiseMap
from .numeric import NumericFunction
from .problems import Problem
from .settings import interval
from .shooting import Shooting
from .signature import Signature

STEP = "step"
"""The event name of every segment of a map cycle's signature: one iteration."""


class MapCycleFamily(Problem):
    """The k-cycles of ``pmap`` with region sequence ``regions`` in parameter ``index``: u = (x_1, …, x_k, λ)."""

    changes_signature = True

    def __init__(self, pmap: PiecewiseMap, regions: Sequence[str], index: int, p: np.ndarray,
                 bounds: tuple[float, float] | None = None):
        pmap.check_regions(regions)
        self.system, self.regions, self.index, self.bounds = pmap, tuple(regions), index, bounds
        self.p = np.array(p, dtype=float)
        self.parameter = pmap.params.names[index]
        self.k, self.n = len(self.regions), pmap.n
        self.nz = self.coordinate = self.k * self.n
        self.limits = () if bounds is None else ((self.nz, *bounds, self.parameter),)
        self.fn = pmap.cached(("cycle", self.regions, index), self.build)
        self.sizes = [pmap.pieces[r].region.numel() for r in self.regions]
        tests = [builtin(kind) for kind in ("fold", "branch_point", "period_doubling")]
        if self.n >= 2:
            tests.append(builtin("neimark_sacker"))
        self.borders = tuple(builtin("border_collision", i, str(j + 1)) for i, size in enumerate(self.sizes)
                             for j in range(size))
        self.tests = tuple(tests) + self.borders
        self.signature = Signature([(r, STEP) for r in self.regions])

    def build(self) -> NumericFunction:
        """(u, p_base) ↦ (G, DG, M, margins): the cycle equations, their Jacobian, the cycle's Jacobian
        product and every region inequality at every point."""
        pmap, k, n = self.system, self.k, self.n
        u, base = ca.SX.sym("u", self.nz + 1), ca.SX.sym("p_base", len(pmap.params))
        p = ca.vertcat(*[u[-1] if j == self.index else base[j] for j in range(base.numel())])
        x, params = pmap.states.vector, pmap.params.vector
        xs = [u[i * n:(i + 1) * n] for i in range(k)]
        G, M, margins = [], ca.SX.eye(n), []
        for i, r in enumerate(self.regions):
            piece = pmap.pieces[r]
            image = ca.Function("image", [x, params], [piece.rhs, ca.jacobian(piece.rhs, x), piece.region])
            y, J, h = image(xs[i], p)
            G.append(y - xs[(i + 1) % k])
            M = J @ M
            margins.append(h)
        G = ca.vertcat(*G)
        return NumericFunction(ca.Function("map_cycle", [u, base], [G, ca.densify(ca.jacobian(G, u)), ca.densify(M),
                                                                    ca.vertcat(*margins)]), matrices=(1, 2))

    def params(self, lam: float) -> np.ndarray:
        p = self.p.copy()
        p[self.index] = lam
        return p

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = self.fn(u, self.p)
        return out[0], out[1]

    def u_of(self, point: BranchPoint) -> np.ndarray:
        return np.append(point.z, point.value)

    def point(self, c: palc.Corrected) -> BranchPoint:
        _, _, M, margins = self.fn(c.u, self.p)
        mu = np.linalg.eigvals(M)
        tests = {"fold": float(c.tangent[-1]), "branch_point": float(np.linalg.det(np.vstack([c.DG, c.tangent]))),
                 **multiplier_tests(mu)}
        tests.update({t.name: float(h) for t, h in zip(self.borders, margins)})
        states = c.u[:-1].reshape(self.k, self.n)
        return BranchPoint(self.params(c.u[-1]), self.system.params.names, float(c.u[-1]), states, np.ones(self.k),
                           c.u[:-1].copy(), self.signature, mu, np.ptp(states, axis=0), tests, c.residual, c.tangent)

    def describe(self, test, point: BranchPoint) -> str:
        mu = ", ".join(f"{m.real:.4g}{m.imag:+.4g}j" for m in point.multipliers)
        if test.kind == "border_collision":
            return (f"border collision: point {test.segment + 1} of the cycle reaches the border of region "
                    f"{self.regions[test.segment]!r} (inequality {test.guard} of the piece's region reaches zero)")
        return {"fold": f"fold: the cycle turns back; multipliers {mu}",
                "branch_point": "branch point: the bordered Jacobian is singular",
                "period_doubling": f"period doubling: a multiplier passes −1 ({mu})",
                "neimark_sacker": f"Neimark–Sacker: a complex pair leaves the unit circle ({mu})"}.get(test.kind, test.name)

    def beyond(self, event: BranchEvent, solver: Shooting, deadline: float | None):
        """Past a border collision of point i: the cycle whose point i lies in the neighbouring piece (the
        one other than its own with the largest margin there), by Newton a relative step 1e-6 on in λ; if
        none exists on that side but one does on the side the curve came from, the branch turns back
        there (a non-smooth fold: two cycles meet at the border and vanish together)."""
        point, i = event.point, event.segment
        pmap = self.system
        margins = dict(zip(pmap.pieces, pmap.margins(point.states[i], point.p)))
        neighbour = max((r for r in pmap.pieces if r != self.regions[i]), key=margins.get, default=None)
        if neighbour is None:
            raise OrbitNotFound(f"map {pmap.name!r} has no other piece to go on in")
        regions = self.regions[:i] + (neighbour,) + self.regions[i + 1:]
        family = MapCycleFamily(pmap, regions, self.index, self.p, self.bounds)
        travel = np.sign(point.tangent[-1]) or 1.0
        for side in (travel, -travel):
            lam = point.value + side * max(1e-7, 1e-6 * abs(point.value))
            c = palc.correct(family.G, np.append(point.z, lam), np.eye(point.z.size + 1)[-1], palc.Steps())
            if c is None:
                continue
            start = family.point(family.corrected(c.u, direction=int(side)))
            if all(start.tests[t.name] >= -1e-12 for t in family.borders):
                return family, start
        raise OrbitNotFound(f"no {family.k}-cycle with regions {list(regions)} on either side of the border collision "
                            f"at {self.parameter} = {point.value:.12g}: the cycle ends there")


class MapBranch(Branch):
    """Cycles of a :class:`orbits.PiecewiseMap` continued in one parameter; ``system`` is the map."""

    FORMAT = "orbits.map_branch/1"

    def at(self, value: float) -> MapCycle:
        """The map cycle of this branch at exactly ``parameter`` = ``value``, corrected from the two points
        that bracket it and checked against its regions.

        Raises
        ------
        ModelError
            ``value`` lies outside the branch, or it has no map.
        OrbitNotFound
            the corrector does not converge there.
        """
        a, b = self.brackets(value)[0]
        family = MapCycleFamily(self.system, a.signature.modes, self.system.params.index(self.parameter), a.p)
        c = family.landed(a, b, value)
        return self.system.cycle(family.regions, c.u[:family.n], {**a.params, self.parameter: float(value)})

    @classmethod
    def check_signature(cls, system, signature: Signature) -> None:
        system.check_regions(signature.modes)


def continue_cycle(cycle: MapCycle, parameter: str, bounds: tuple[float, float], *,
                   settings: Continuation | None = None, direction: str | int = "both", solver: Shooting | None = None,
                   events: Mapping[str, Callable[[BranchPoint], float]] | None = None, **options) -> MapBranch:
    """Continue the map cycle ``cycle`` in ``parameter`` within ``bounds``.

    Parameters
    ----------
    cycle : MapCycle
        the start (from :meth:`PiecewiseMap.cycle` or :meth:`PiecewiseMap.find_cycle`).
    parameter : str
    bounds : (float, float)
    settings, direction, events, **options
        as for :func:`orbits.continuation`; with ``signature_changes`` the branch goes on across border
        collisions where a cycle of the neighbouring sequence persists.
    solver
        accepted for a uniform call; map cycles are corrected by Newton on their own equations.

    Returns
    -------
    MapBranch
        points with the cycle's points as ``states`` (k, n), events (fold, branch point, period doubling,
        Neimark–Sacker, border_collision, the user's) and a Stop per end.

    Raises
    ------
    ModelError
        an unknown parameter, bad bounds or settings.
    """
    if not isinstance(cycle, MapCycle):
        raise ModelError(f"continue_cycle continues a MapCycle (PiecewiseMap.cycle), not {type(cycle).__name__}")
    settings = Continuation.of(settings, options)
    pmap = cycle.map
    index = pmap.params.index(parameter)
    p = pmap.param_values(cycle.params)
    family = MapCycleFamily(pmap, cycle.regions, index, p, interval(bounds, p[index], parameter))
    start = family.point(family.corrected(np.append(np.ravel(cycle.points), p[index])))
    return run_both(family, start, settings, direction, checked_solver(solver), user_events(events), MapBranch)
