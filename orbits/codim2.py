"""Codimension-two curves: a located event traced in two parameters.

A curve of events is the continuation of the augmented system

    F(z, p(λ₁, λ₂)) = 0,      ψ(z, p, [t*]) = 0     (plus ḣ(φ(x_k, t*)) = 0 for interior grazing)

in u = (z, λ₁, [t*], λ₂), λ₁ the event's own parameter and λ₂ the second one, with Jacobians from
CasADi. The defining functions ψ are exact expressions of the orbit (not the sampled monitors):

=================  ============================================================
event              ψ
=================  ============================================================
grazing            d_k h_x f(y_k) (the end event's rate)
collapse           T_k
condition          c_k(y_k)
interior_grazing   h(φ(x_k, t*)), with ḣ(φ(x_k, t*)) = 0 for the unknown t*
period_doubling    det(I + M)
fold               q(1), where det(μ I − M) = (μ − 1) q(μ): d/dμ det(μ I − M) at μ = 1
neimark_sacker     det(M ⊙ M − I), M ⊙ M the bialternate product
=================  ============================================================

Along the curve the other admissibility margins are watched: where one reaches zero the curve
leaves the region where its orbits exist, and it stops there.
"""

from __future__ import annotations

from itertools import combinations

import casadi as ca
import numpy as np

from . import palc
from .branch import Branch, BranchEvent, BranchPoint
from .continuation import Continuation, checked_solver, flow_system, run_both
from .errors import ModelError, OrbitNotFound
from .events import ADMISSIBILITY, TestFunction, user_events
from .find import verified_orbit
from .functions import functions_of
from .numeric import NumericFunction
from .orbit import Orbit
from .problems import OrbitFamily, Problem
from .settings import interval
from .shooting import Shooting, ShootingProblem

SUPPORTED = ("grazing", "collapse", "condition", "interior_grazing", "period_doubling", "fold", "neimark_sacker")


class EventFamily(Problem):
    """The augmented system of one event in two parameters: u = (z, λ₁, [t*], λ₂), coordinate λ₂.

    Built from the event's own orbit family (``family``, in λ₁); the test functions watched along the
    curve are the admissibility margins other than the event's own that are clearly positive at the
    start (a margin that vanishes with the defining one, as a collapse with its condition, is not).
    """

    def __init__(self, family: OrbitFamily, kind: str, segment: int | None, guard: str | None, test: str,
                 second: int, start: BranchPoint, limits: tuple = ()):
        self.family, self.kind, self.segment, self.guard, self.test = family, kind, segment, guard, test
        self.system, self.i1, self.i2 = family.system, family.index, second
        self.parameter = family.system.params.names[second]
        self.event_parameter = family.parameter
        problem = family.problem
        self.nz = problem.nz
        self.extra = 1 if kind == "interior_grazing" else 0
        self.fn = problem.cached(("codim2", test, self.i1, second),
                                 lambda: augmented(problem, kind, segment, guard, self.i1, second))
        self.base = start.p.copy()
        size = self.nz + 2 + self.extra
        self.coordinate = size - 1
        self.limits = tuple((size - 1 if index == -1 else self.nz, lo, hi, name) for index, lo, hi, name in limits)
        margins = family.measures(start.z, start.p)[2]
        self.tests = tuple(t for t in family.tests if t.kind in ADMISSIBILITY and t.name != test
                           and margins.get(t.name, 0.0) > 1e-8)

    def params(self, u: np.ndarray) -> np.ndarray:
        p = self.base.copy()
        p[self.i1], p[self.i2] = u[self.nz], u[-1]
        return p

    def G(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = self.fn(u, self.base)
        return out[0], out[1]

    def u_of(self, point: BranchPoint) -> np.ndarray:
        extra = [self.family.exact_interior_maximum(point, self.segment, self.guard)[1]] if self.extra else []
        return np.concatenate([point.z, [point.p[self.i1]], extra, [point.p[self.i2]]])

    def point(self, c: palc.Corrected) -> BranchPoint:
        p = self.params(c.u)
        z = c.u[:self.nz]
        mu, amplitude, tests = self.family.measures(z, p)
        return self.family.make_point(z, p, float(c.u[-1]), mu, amplitude, tests, c.residual, c.tangent)

    def steps(self, steps: palc.Steps) -> palc.Steps:
        return self.family.steps(steps)

    def refine(self, test: TestFunction, point: BranchPoint) -> float:
        return self.family.refine(test, point)

    def describe(self, test: TestFunction, point: BranchPoint) -> str:
        return (f"the {self.kind} curve leaves the admissible region: {self.family.describe(test, point)} at "
                f"{self.event_parameter} = {point.p[self.i1]:.12g}")


class Curve(Branch):
    """A codim-2 curve: points carry both parameters; ``parameters`` = (event's, second); ``kind`` the
    event; ``test`` its test function's name (``grazing:2``), ``segment`` and ``guard`` its place."""

    FORMAT = "orbits.curve/1"

    def __init__(self, system, parameter: str, points, events, stops, kind: str = "", event_parameter: str = "",
                 test: str = "", segment: int | None = None, guard: str | None = None):
        super().__init__(system, parameter, points, events, stops)
        self.__dict__.update(kind=kind, parameters=(event_parameter, parameter), test=test, segment=segment,
                             guard=guard)

    def row(self, point: BranchPoint, index: int | None = None) -> dict:
        row = super().row(point, index)
        row[self.parameters[0]] = point.params[self.parameters[0]]
        return row

    def at(self, value: float) -> Orbit:
        """The orbit on this curve at exactly ``parameters[1]`` = ``value`` (its ``parameters[0]`` is then
        the event's value there: ``curve.at(a).params[curve.parameters[0]]``). Orbits of bifurcation
        curves are verified densely; those of admissibility curves (grazing, collapse, …) lie on the
        border of admissibility by definition and are returned as the limit of the admissible ones.

        Raises
        ------
        ModelError
            ``value`` lies outside the curve, or the curve has no system.
        OrbitNotFound
            the corrector does not converge there.
        """
        a, b = self.brackets(value)[0]
        family = OrbitFamily(self.system, a.signature, self.system.params.index(self.parameters[0]), a.p, 1, a.nodes)
        problem = EventFamily(family, self.kind, self.segment, self.guard, self.test,
                              self.system.params.index(self.parameter), a)
        c = problem.landed(a, b, value)
        z, p = c.u[:problem.nz], problem.params(c.u)
        if self.kind in ADMISSIBILITY:
            # on the border of admissibility by definition (a grazing only touches its guard): the limit of
            # the admissible orbits beside it, which the dense check would refuse
            states, durations = family.problem.unpack(z)
            return Orbit(self.system, a.signature, states, durations, p, family.problem.relative_residual(z, p),
                         family.problem.node_states(z))
        return verified_orbit(family.problem, z, p)

    def to_dict(self) -> dict:
        return {**super().to_dict(), "kind": self.kind, "parameters": list(self.parameters), "test": self.test,
                "segment": self.segment, "guard": self.guard}

    @classmethod
    def fields_of(cls, data: dict) -> dict:
        event_parameter, parameter = data["parameters"]
        if parameter != data["parameter"]:
            raise ValueError(f"parameters {data['parameters']} do not end in the curve's {data['parameter']!r}")
        segment = data.get("segment")
        return {"kind": str(data["kind"]), "event_parameter": str(event_parameter), "test": str(data["test"]),
                "segment": None if segment is None else int(segment), "guard": data.get("guard")}

    def plot(self, x: str | None = None, y: str | None = None, ax=None, label: str | None = None, **options):
        """The curve in the plane of its parameters (second on x, the event's on y, by default)."""
        from .plotting import plot_curve

        return plot_curve(self, x=x, y=y, ax=ax, label=label, **options)

    def _repr_html_(self) -> str:
        from .notebook import card

        return card(f"Curve of {self.kind} in ({', '.join(self.parameters)})", [
            ("points", f"{len(self.points)}"), *[(f"{side} end", str(stop)) for side, stop in self.stops.items()]],
            (lambda ax: self.plot(ax=ax)) if len(self.points) >= 2 else None)

    def __repr__(self) -> str:
        stops = {k: str(v) for k, v in self.stops.items()}
        return f"Curve({self.kind} in ({', '.join(self.parameters)}): {len(self.points)} points, stops {stops})"


def continue_event(event: BranchEvent, second_parameter: str, bounds: tuple[float, float], *,
                   event_bounds: tuple[float, float] | None = None, settings: Continuation | None = None,
                   direction: str | int = "both", solver: Shooting | None = None,
                   events=None, **options) -> Curve:
    """Trace ``event`` in its own parameter and ``second_parameter``.

    Parameters
    ----------
    event : BranchEvent
        a located grazing, collapse, condition, interior_grazing, period_doubling, fold or neimark_sacker.
    second_parameter : str
    bounds : (float, float)
        of the second parameter.
    event_bounds : (float, float), optional
        of the event's own parameter (a dead-zone cannot be negative).
    settings, direction, solver, events, **options
        as for :func:`orbits.continuation`.

    Returns
    -------
    Curve

    Raises
    ------
    ModelError
        an unsupported or unlocated event, the same parameter twice, bad bounds.
    OrbitNotFound
        the event's point does not satisfy its defining system to the corrector's tolerance.
    """
    flow_system(event, "continue_event")
    if event.kind not in SUPPORTED:
        raise ModelError(f"continue_event traces {list(SUPPORTED)}, not {event.kind!r}")
    if not event.located:
        raise ModelError(f"the {event.kind} near {event.parameter} = {event.value:.12g} was not located "
                         f"({event.detail}); there is no point to continue from")
    settings = Continuation.of(settings, options)
    system, point = event.system, event.point
    i1, i2 = system.params.index(event.parameter), system.params.index(second_parameter)
    if i1 == i2:
        raise ModelError("the second parameter must differ from the event's own")
    limits = [(-1, *interval(bounds, point.p[i2], second_parameter), second_parameter)]
    if event_bounds is not None:
        limits.append((None, *interval(event_bounds, point.p[i1], event.parameter), event.parameter))
    family = OrbitFamily(system, point.signature, i1, point.p, settings.samples, point.nodes)
    problem = EventFamily(family, event.kind, event.segment, event.guard, event.test, i2, point, tuple(limits))
    u = problem.u_of(point)
    border = np.zeros(u.size)
    border[-1] = 1.0
    first = palc.correct(problem.G, u, border, problem.steps(settings.steps))
    if first is None:
        raise OrbitNotFound(f"the {event.kind} at {event.parameter} = {event.value:.12g} does not satisfy its defining "
                            "system to the corrector's tolerance")
    start = problem.point(problem.corrected(first.u, direction=1))
    return run_both(problem, start, settings, direction, checked_solver(solver), user_events(events), Curve, event.kind,
                    event.parameter, event.test, event.segment, event.guard)


def augmented(problem: ShootingProblem, kind: str, k: int | None, guard: str | None, i1: int,
              i2: int) -> NumericFunction:
    """(u, p_base) ↦ (G(u), DG(u)) of the augmented system of an event of ``kind`` on segment ``k``
    (and ``guard``) in parameters i1 (the event's) and i2 (see the module docstring)."""
    sym = problem.sym
    Sym = ca.SX if problem.exact else ca.MX
    extra, equations = [], []
    n = problem.n
    if kind == "grazing":
        equations = [sym.rate[k]]
    elif kind == "collapse":
        equations = [sym.T[k]]
    elif kind == "condition":
        equations = [sym.c[k]]
    elif kind == "interior_grazing":
        fns = functions_of(problem.system)
        mode = problem.signature[k].mode
        names = fns.guard_expressions(mode)[0]
        t = Sym.sym("t_star")
        y, _, _ = fns.flow(mode)(sym.X[k], t, sym.p)
        h, hd = fns.guard_function(mode)(y, sym.p)
        i = names.index(guard)
        extra, equations = [t], [h[i], hd[i]]
    elif kind == "period_doubling":
        equations = [ca.det(Sym.eye(n) + sym.M)]
    elif kind == "fold":
        mu = Sym.sym("mu")
        charpoly = ca.det(mu * Sym.eye(n) - sym.M)
        equations = [ca.substitute(ca.jacobian(charpoly, mu), mu, Sym(1.0))]
    else:  # neimark_sacker
        equations = [ca.det(_bialternate(sym.M, n) - Sym.eye(n * (n - 1) // 2))]
    inner = ca.Function("codim2_inner", [sym.z, sym.p] + extra, [ca.vertcat(sym.F, *equations)])
    u = Sym.sym("u", problem.nz + 2 + len(extra))
    base = Sym.sym("p_base", sym.p.numel())
    p = ca.vertcat(*[u[problem.nz] if j == i1 else u[-1] if j == i2 else base[j] for j in range(sym.p.numel())])
    G = inner(u[:problem.nz], p, *[u[problem.nz + 1 + j] for j in range(len(extra))])
    return NumericFunction(ca.Function("codim2", [u, base], [G, ca.densify(ca.jacobian(G, u))]))


def _bialternate(M, n: int):
    """The bialternate product M ⊙ M: eigenvalues μ_i μ_j (i < j) of M."""
    pairs = list(combinations(range(n), 2))
    rows = []
    for p, q in pairs:
        rows.append(ca.horzcat(*[M[p, r] * M[q, s] - M[p, s] * M[q, r] for r, s in pairs]))
    return ca.vertcat(*rows)

