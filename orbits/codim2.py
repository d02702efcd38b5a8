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

import time
from itertools import combinations

import casadi as ca
import numpy as np

from . import palc
from .bifurcations import ADMISSIBILITY
from .branch import Branch, BranchEvent, BranchPoint
from .continuation import Continuation, _bounds, _Tracer
from .errors import ModelError, OrbitNotFound
from .functions import functions_of
from .numeric import NumericFunction
from .progress import progress_bar
from .settings import with_options
from .shooting import ShootingProblem

CURVE_FORMAT = "orbits.curve/1"
SUPPORTED = ("grazing", "collapse", "condition", "interior_grazing", "period_doubling", "fold", "neimark_sacker")


class Curve(Branch):
    """A codim-2 curve: points carry both parameters; ``parameters`` = (event's, second); ``kind`` the event."""

    def __init__(self, system, kind: str, parameters: tuple[str, str], points: list[BranchPoint], stops: dict[str, str],
                 events: list[BranchEvent] | None = None):
        super().__init__(system, parameters[1], points, events or [], stops)
        self.kind = kind
        self.parameters = parameters

    def row(self, point: BranchPoint, index: int | None = None) -> dict:
        row = super().row(point, index)
        row[self.parameters[0]] = float(point.params[self.system.params.index(self.parameters[0])]) \
            if self.system is not None else point.tests.get(self.parameters[0], np.nan)
        return row

    def to_dict(self) -> dict:
        return {**super().to_dict(), "format": CURVE_FORMAT, "kind": self.kind, "parameters": list(self.parameters)}

    def plot(self, x: str | None = None, y: str | None = None, ax=None, label: str | None = None):
        """The curve in the plane of its parameters (second on x, the event's on y, by default)."""
        from .plotting import plot_curve

        return plot_curve(self, x=x, y=y, ax=ax, label=label)

    def __repr__(self) -> str:
        return f"Curve({self.kind} in ({', '.join(self.parameters)}): {len(self.points)} points, stops {self.stops})"


def continue_event(event: BranchEvent, second_parameter: str, bounds: tuple[float, float], *,
                   event_bounds: tuple[float, float] | None = None, settings: Continuation | None = None,
                   direction: str | int = "both", **options) -> Curve:
    """Trace ``event`` (grazing, collapse, condition, interior_grazing, period_doubling, fold,
    neimark_sacker) in its own parameter and ``second_parameter`` within ``bounds`` of the latter
    (and ``event_bounds`` of the former, if given: a dead-zone cannot be negative)."""
    if event.kind not in SUPPORTED:
        raise ModelError(f"continue_event traces {list(SUPPORTED)}, not {event.kind!r}")
    if event.system is None:
        raise ModelError("the event carries no system (was the branch loaded without one?)")
    settings = with_options(settings or Continuation(), options)
    system, point = event.system, event.point
    i1, i2 = system.params.index(event.parameter), system.params.index(second_parameter)
    if i1 == i2:
        raise ModelError("the second parameter must differ from the event's own")
    limits = [(-1, *_bounds(bounds, point.params[i2], second_parameter), second_parameter)]
    if event_bounds is not None:
        limits.append((None, *_bounds(event_bounds, point.params[i1], event.parameter), event.parameter))
    tracer = _Tracer(system, point.signature, i1, point.params, settings.samples, point.nodes)
    problem = tracer.problem
    extra = []
    if event.kind == "interior_grazing":
        _, t_star = tracer.exact_interior_maximum(point, event.segment, event.guard)
        extra = [t_star]
    fn = problem.cached(("codim2", event.test, i1, i2), lambda: _augmented(problem, event, i1, i2))
    base = point.params.copy()

    def G(u):
        out = fn(u, base)
        return out[0], out[1]

    u = np.concatenate([point.z, [point.params[i1]], extra, [point.params[i2]]])
    border = np.zeros(u.size)
    border[-1] = 1.0
    first = palc.correct(G, u, border, settings.steps)
    if first is None:
        raise OrbitNotFound(f"the {event.kind} at {event.parameter} = {event.value:.12g} does not satisfy its defining "
                            "system to the corrector's tolerance")
    dirs = {"both": (+1, -1), 1: (+1,), -1: (-1,)}.get(direction)
    if dirs is None:
        raise ModelError(f"direction must be 'both', +1 or -1, got {direction!r}")
    pieces, stops = {}, {}
    for d in dirs:
        t0 = first.tangent if first.tangent[-1] * d >= 0 else -first.tangent
        pieces[d], stops["forward" if d > 0 else "backward"] = _trace(G, first, t0, limits, settings, tracer, event,
                                                                       i1, i2, second_parameter)
    points = list(reversed(pieces.get(-1, [])[1:])) + pieces.get(+1, []) if +1 in pieces else list(reversed(pieces[-1]))
    return Curve(system, event.kind, (event.parameter, second_parameter), points, stops)


def _trace(G, first: palc.Corrected, tangent, limits, settings, tracer: _Tracer, event: BranchEvent, i1: int, i2: int,
           name: str):
    nz = tracer.problem.nz
    limits = [(nz if index is None else first.u.size - 1, lo, hi, label) for index, lo, hi, label in limits]
    # margins that vanish with the defining one (a collapse coincides with its condition) are not watched
    start = tracer.measures(first.u[:nz], _params(tracer, first.u, i1, i2))[2]
    watched = [k for k, v in start.items() if k.split(":")[0] in ADMISSIBILITY and k != event.test and v > 1e-8]

    def point(c: palc.Corrected) -> BranchPoint:
        p = _params(tracer, c.u, i1, i2)
        mu, amplitude, tests = tracer.measures(c.u[:nz], p)
        bp = tracer.make_point(c.u[:nz], p, mu, amplitude, tests, c.residual, c.tangent)
        bp.value = float(c.u[-1])
        return bp

    points = [point(first)]
    marcher = palc.Marcher(G, first.u, tangent, settings.steps)
    bar = progress_bar(settings.progress, settings.max_points, f"{event.kind} in {name}", "pt")
    stop = f"reached max_points = {settings.max_points}"
    started = time.perf_counter()
    try:
        while len(points) < settings.max_points:
            if late := settings.out_of_time(started, len(points)):
                stop = late
                break
            c = marcher.advance()
            if c is None:
                stop = f"step fell below ds_min: {marcher.failure}"
                break
            past = [(index, lo if c.u[index] < lo else hi, label) for index, lo, hi, label in limits
                    if not lo <= c.u[index] <= hi]
            bound = past[0] if past else None
            if bound is not None:
                index, value, label = bound
                c = palc.at_coordinate(G, marcher.u, c.u, index, value, settings.steps)
                if c is None:
                    stop = f"could not converge at the bound {label} = {value:g}"
                    break
            new = point(c)
            left = [k for k in watched if points[-1].tests.get(k, 1.0) >= 0 > new.tests.get(k, 1.0) + 1e-10]
            if left:
                stop = f"the curve leaves the admissible region near {name} = {new.value:.10g} ({', '.join(left)} < 0)"
                break
            marcher.accept(c)
            points.append(new)
            bar.update(1)
            if bound is not None:
                stop = f"reached the bound {bound[2]} = {bound[1]:g}"
                break
    finally:
        bar.close()
    return points, stop


def _params(tracer: _Tracer, u: np.ndarray, i1: int, i2: int) -> np.ndarray:
    p = tracer.p.copy()
    p[i1], p[i2] = u[tracer.problem.nz], u[-1]
    return p


def _augmented(problem: ShootingProblem, event: BranchEvent, i1: int, i2: int) -> NumericFunction:
    """(u, p_base) ↦ (G(u), DG(u)) of the augmented system of ``event`` (see the module docstring)."""
    sym = problem.sym
    Sym = ca.SX if problem.exact else ca.MX
    extra, equations = [], []
    kind, k = event.kind, event.segment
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
        i = names.index(event.guard)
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

