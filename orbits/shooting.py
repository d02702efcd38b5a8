"""The multiple-shooting problem of one signature: build once, solve many times.

Unknowns z = (x_1, …, x_N, T_1, …, T_N): the state at the start of each segment and its duration.
With y_k = φ_{m_k}(x_k, T_k), and g_k, h_k the reset and guard ending segment k,

    x_{k+1} − g_k(y_k) = 0   (n equations, x_{N+1} = x_1),        h_k(y_k) = 0   (1 equation),

N(n+1) equations in N(n+1) unknowns; every segment starts on a guard, which fixes the phase. The
Jacobian is assembled from the segment blocks without differentiating through the flow:

    ∂/∂x_k = [−G_x Φ_k; h_x Φ_k],   ∂/∂T_k = [−G_x f(y_k); h_x f(y_k)],   ∂/∂x_{k+1} = [I; 0].

IPOPT solves the equations with admissibility held as inequalities: T_k ≥ 0; at interior samples
t = T_k j/(J+1) every live guard of m_k stays on the side it is on in the guess (before its
crossing); the end event is met in its direction, d_e ḣ_e(y_k) ≥ 0; the chosen transition's
condition holds, c_k(y_k) ≥ 0. Newton's method on the square system then polishes the solution.

Both solvers work in scaled variables (:meth:`ShootingProblem.scales`), so that an orbit comes out with the
same relative accuracy whatever the units of time and state: every state component is divided by its
amplitude over the orbit (no less than 1e-3 of its magnitude there), every duration by itself (no less
than 1e-3 of the period), every state-matching row by its component's scale, every guard row by the guard's
variation across the orbit's amplitudes, a direction row by that over the period, a condition by its own
variation. IPOPT's bound push and tolerances then act on O(1) numbers, and the residual that Newton polishes
and that :attr:`orbits.Orbit.residual` reports is the relative one, max_i |F_i| / scale_i.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from . import interrupts, settings
from .errors import ModelError, OrbitNotFound, SimulationError
from .flows import INTEGRATOR_RESIDUAL_FLOOR
from .functions import functions_of
from .memo import Memo
from .numeric import NumericFunction
from .signature import Signature, transitions_of
from .system import HybridSystem

IPOPT_SUCCESS = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


@settings.named_fields
@dataclass(frozen=True)
class Shooting:
    """How to solve a shooting problem (an algorithm as a value).

    ``method``: ``"ipopt"`` (IPOPT with admissibility constraints, then Newton polish) or
    ``"newton"`` (Newton alone: fast, for warm starts such as continuation steps).
    ``tol``: the relative residual the Newton polish must reach, max_i |F_i| / scale_i with the rows' natural
    scales (:meth:`ShootingProblem.scales`; with non-affine modes no less than the CVODES noise floor
    :data:`orbits.flows.INTEGRATOR_RESIDUAL_FLOOR`). ``samples``: interior points per
    segment where IPOPT holds the guards' sides. ``time_limit`` (s) bounds IPOPT's wall time and the
    Newton loop; ``max_ipopt_iter`` and ``max_newton`` bound their iterations.
    """

    method: str = "ipopt"
    tol: float = 1e-12
    samples: int = 8
    max_newton: int = 30
    max_ipopt_iter: int = 500
    time_limit: float = 120.0
    ipopt_options: Mapping = field(default_factory=dict)

    def __post_init__(self):
        if self.method not in ("ipopt", "newton"):
            raise ModelError(f"Shooting.method must be 'ipopt' or 'newton', got {self.method!r}")
        settings.positive(self.tol, "Shooting.tol")
        settings.positive(self.time_limit, "Shooting.time_limit")
        settings.integer(self.max_newton, "Shooting.max_newton", least=1)
        settings.integer(self.max_ipopt_iter, "Shooting.max_ipopt_iter", least=1)
        settings.integer(self.samples, "Shooting.samples", least=1)
        if not isinstance(self.ipopt_options, Mapping):
            raise ModelError(f"Shooting.ipopt_options must be a mapping of IPOPT option names to values, got "
                             f"{self.ipopt_options!r}")
        if self.ipopt_options:
            _check_ipopt_options(self.ipopt_options)

    def replace(self, **options) -> Shooting:
        """A copy with ``options`` changed (validated; an unknown option is named)."""
        return settings.with_options(self, options)


@dataclass
class NewtonResult:
    """The outcome of :meth:`ShootingProblem.newton`; ``residual`` is the relative one (see :class:`Scales`)."""

    z: np.ndarray
    residual: float
    iterations: int
    converged: bool
    timed_out: bool = False


STATE_FLOOR = 1e-3
"""A state's scale is its amplitude over the orbit, but no less than this fraction of its magnitude there: a
component that barely moves about a large value (an output voltage with a small ripple) is matched to
rounding relative to that value, which its amplitude alone could not resolve (u / 1e-3 ≈ 1e-13)."""

DURATION_FLOOR = 1e-3
"""A duration's scale is the duration itself, but no less than this fraction of the period, so that a segment
guessed at zero length is scaled too (and IPOPT's bound push moves it by 1e-2 of that at most)."""

SCALE_SAMPLES = 8
"""States sampled inside each sub-arc (besides its ends) to measure the orbit's amplitude per component."""


@dataclass(frozen=True)
class Scales:
    """The natural units of a shooting problem at one point z: what the solvers divide by.

    ``states`` (n,): per state component, its amplitude (peak to peak) over the orbit's samples, no less than
    :data:`STATE_FLOOR` × its largest magnitude there (a component identically zero takes the largest other
    scale, all zero 1). ``time``: the period Σ T_k (when that is zero, 1/ρ of the signature's modes, else 1).
    ``z`` (nz,): the unknowns' scales, states by ``states`` and each T_k by max(T_k, :data:`DURATION_FLOOR` ×
    time). ``F`` (nz,): the equations' rows, state matches by ``states`` and each end guard by ``events``.
    ``events``: per event, γ_e = max over the samples of Σ_i |∂h_e/∂x_i| states_i, the guard's variation across
    the orbit's amplitudes. ``conditions`` (N,): the same measure for the condition ending each segment (1 for
    none).
    """

    states: np.ndarray
    time: float
    z: np.ndarray
    F: np.ndarray
    events: Mapping[str, float]
    conditions: np.ndarray

    def relative(self, F: np.ndarray) -> float:
        """max_i |F_i| / F-scale_i (0 for no rows)."""
        return float(np.max(np.abs(F) / self.F)) if F.size else 0.0


@dataclass
class Symbolic:
    """The shooting problem's expressions in z and p (SX for exact flows, MX otherwise), for building
    further Functions on it: per segment k the start state X[k], duration T[k], end state y[k], flow
    Jacobian Phi[k], field f(y) fy[k], guard gradient h_x[k], condition c[k], saltation S[k], and
    the end-event rate d_k ḣ_k = d_k h_x f(y) in rate[k]; F, its Jacobian J and the monodromy M."""

    z: ca.SX | ca.MX
    p: ca.SX | ca.MX
    X: list
    T: list
    y: list
    Phi: list
    fy: list
    h_x: list
    c: list
    S: list
    rate: list
    F: ca.SX | ca.MX
    J: ca.SX | ca.MX
    M: ca.SX | ca.MX
    arcs: list


def phase_wrapped(system: HybridSystem, r, p):
    """A matching residual r with its phase entry taken modulo the forcing period, r_θ − T_f round(r_θ/T_f)
    (T_f at the parameters p): the phase is an angle (see :mod:`orbits.forcing`); the wrap is locally
    constant, so the Jacobian is that of r. Unforced systems: r itself."""
    if system.forcing is None:
        return r
    i = system.forcing.index
    T = ca.Function("forcing_period", [system.p], [system.forcing.period])(p)
    e = ca.DM.zeros(r.shape[0])
    e[i] = 1.0
    return r - e * (T * ca.floor(r[i] / T + 0.5))


class ShootingProblem:
    """F(z, p) = 0 for one system and signature; get it with :func:`shooting_problem` (cached).

    ``nodes[k]`` splits segment k into that many sub-arcs of equal duration T_k/nodes[k], each with
    its own start state among the unknowns (the multiple-shooting remedy for long segments in
    unstable modes, where one flow map would amplify rounding by e^{σ T}); interior junctions only
    match states: x_{k,i+1} − φ(x_{k,i}, T_k/n_k) = 0.
    """

    def __init__(self, system: HybridSystem, signature: Signature, nodes: tuple[int, ...] | None = None):
        self.system = system
        self.signature = signature
        self.transitions = transitions_of(system, signature)
        self.N, self.n = len(signature), system.n
        self.nodes = tuple(int(v) for v in nodes) if nodes is not None else (1,) * self.N
        if len(self.nodes) != self.N or min(self.nodes) < 1:
            raise ModelError(f"nodes must give one count ≥ 1 per segment ({self.N}), got {nodes!r}")
        self.first_node = np.concatenate([[0], np.cumsum(self.nodes)[:-1]]).astype(int)
        self.n_nodes = int(sum(self.nodes))
        self.nz = self.n_nodes * self.n + self.N
        self.exact = all(system.mode(m).exact for m in signature.modes)
        self.sym = self._build()
        self._FJ = NumericFunction(ca.Function("shooting_FJ", [self.sym.z, self.sym.p], [self.sym.F, ca.densify(self.sym.J)]))
        self.cached = Memo()
        """Functions built on this problem by other modules (continuation, codim-2), built once."""

    def _build(self) -> Symbolic:
        system, fns = self.system, functions_of(self.system)
        Sym = ca.SX if self.exact else ca.MX
        N, n, nn = self.N, self.n, self.n_nodes
        z, p = Sym.sym("z", self.nz), Sym.sym("p", system.p.numel())
        nodes = [z[j * n:(j + 1) * n] for j in range(nn)]
        T = [z[nn * n + k] for k in range(N)]
        X = [nodes[j] for j in self.first_node]
        arcs = [[nodes[j] for j in range(self.first_node[k], self.first_node[k] + self.nodes[k])] for k in range(N)]
        ys, Phis, fys, hxs, cs, Ss, rates, F = [], [], [], [], [], [], [], []
        J, M = Sym.zeros(self.nz, self.nz), Sym.eye(n)
        row = 0
        for k, (seg, tr) in enumerate(zip(self.signature, self.transitions)):
            flow, m = fns.flow(seg.mode), self.nodes[k]
            Phi_k = Sym.eye(n)
            for i in range(m):
                j = self.first_node[k] + i
                y, Phi, fy = flow(nodes[j], T[k] / m, p)
                Phi_k = ca.mtimes(Phi, Phi_k)
                if i < m - 1:  # an interior junction: states match
                    F.append(nodes[j + 1] - y)
                    J[row:row + n, j * n:(j + 1) * n] = -Phi
                    J[row:row + n, (j + 1) * n:(j + 2) * n] = Sym.eye(n)
                    J[row:row + n, nn * n + k] = -fy / m
                    row += n
                    continue
                g, G_x, h, h_x, c = fns.jump(tr)(y, p)
                S = fns.saltation_function(tr)(y, p)
                M = ca.mtimes(S, ca.mtimes(Phi_k, M))
                ys.append(y), Phis.append(Phi_k), fys.append(fy), hxs.append(h_x), cs.append(c), Ss.append(S)
                rates.append(system.event(seg.event).direction * ca.mtimes(h_x, fy))
                jn = self.first_node[(k + 1) % N]
                F += [phase_wrapped(system, nodes[jn] - g, p), h]
                J[row:row + n, j * n:(j + 1) * n] = -ca.mtimes(G_x, Phi)
                J[row:row + n, jn * n:(jn + 1) * n] = J[row:row + n, jn * n:(jn + 1) * n] + Sym.eye(n)
                J[row:row + n, nn * n + k] = -ca.mtimes(G_x, fy) / m
                J[row + n, j * n:(j + 1) * n] = ca.mtimes(h_x, Phi)
                J[row + n, nn * n + k] = ca.mtimes(h_x, fy) / m
                row += n + 1
        return Symbolic(z, p, X, T, ys, Phis, fys, hxs, cs, Ss, rates, ca.vertcat(*F), J, M, arcs)

    def polish_tolerance(self, tol: float) -> float:
        """``tol`` for exact flows and fixed-step integrators (smooth maps); for CVODES flows no less than their
        noise floor."""
        return tol if self.exact or self.system.integrator != "cvodes" else max(tol, INTEGRATOR_RESIDUAL_FLOOR)

    # ------------------------------------------------------------------ scales
    def scales(self, z: np.ndarray, p: np.ndarray) -> Scales:
        """The natural units of the problem at z (see :class:`Scales`), measured on the orbit z describes.

        The states are sampled along every sub-arc (:data:`SCALE_SAMPLES` interior points and both ends), so
        that a component which crosses zero at every segment start (a relay's output) still has its amplitude.
        A sub-arc whose flow cannot be evaluated (a guess far off) contributes its start state only.
        """
        system, fns = self.system, functions_of(self.system)
        z = np.asarray(z, dtype=float)
        durations = z[self.durations_slice]
        period = float(np.sum(np.maximum(durations, 0.0)))
        points, ends = [], []
        for k, (seg, arcs) in enumerate(zip(self.signature, self.node_states(z))):
            tau = max(float(durations[k]), 0.0) / len(arcs)
            flow = fns.flow_numeric(seg.mode)
            sample = self.cached(("scale_samples", seg.mode), lambda m=seg.mode: NumericFunction(
                fns.samples(m, SCALE_SAMPLES), matrices=(0,)))
            y = arcs[-1]
            for x in arcs:
                points.append(x[None, :])
                try:
                    y = flow(x, tau, p)[0]
                    points += [sample(x, tau, p)[0].T, y[None, :]]
                except SimulationError:
                    continue
            ends.append(y)
        P = np.vstack(points)
        P = P[np.all(np.isfinite(P), axis=1)]
        states = np.maximum(np.ptp(P, axis=0), STATE_FLOOR * np.max(np.abs(P), axis=0))
        moving = states[states > 0]
        states[states == 0] = moving.max() if moving.size else 1.0
        rho = 0.0 if period > 0 else self.rate(z, p)
        time = period if period > 0 else (1.0 / rho if rho > 0 else 1.0)
        zs = np.concatenate([np.tile(states, self.n_nodes), np.maximum(durations, DURATION_FLOOR * time)])
        names = list(system.events)
        gamma = np.zeros(len(names))
        for x in P:
            gamma = np.maximum(gamma, np.abs(np.atleast_2d(fns.event_geometry()(x, p)[1])) @ states)
        gamma[~(gamma > 0)] = 1.0  # a guard constant across the orbit (or not finite): no scale of its own
        events = dict(zip(names, gamma.tolist()))
        conditions = np.ones(self.N)
        for k, (tr, y) in enumerate(zip(self.transitions, ends)):
            if tr.condition is not None:
                grad = self.cached(("condition_gradient", tr.mode, tr.event, tr.to), lambda tr=tr: NumericFunction(
                    ca.Function("condition_gradient", [system.x, system.p], [ca.densify(ca.jacobian(tr.condition, system.x))]),
                    matrices=(0,)))
                c = float(np.abs(grad(y, p)[0]).reshape(-1) @ states)
                conditions[k] = c if c > 0 else 1.0
        rows = []
        for k, seg in enumerate(self.signature):
            rows += [states] * self.nodes[k] + [[events[seg.event]]]
        return Scales(states, float(time), zs, np.concatenate(rows), events, conditions)

    def relative_residual(self, z: np.ndarray, p: np.ndarray) -> float:
        """max_i |F_i(z)| / scale_i with the scales measured at z: the residual :attr:`orbits.Orbit.residual` reports."""
        return self.scales(z, p).relative(self.residual(z, p)[0])

    def rate(self, z: np.ndarray, p: np.ndarray) -> float:
        """ρ, the largest spectral radius of ∂f/∂x at the segment starts of z (0 when none is finite and positive)."""
        fns = functions_of(self.system)
        states, _ = self.unpack(z)
        rho = max(float(np.max(np.abs(np.linalg.eigvals(np.atleast_2d(fns.jacobian(seg.mode)(x, p)[0]))), initial=0.0))
                  for seg, x in zip(self.signature, states))
        return rho if np.isfinite(rho) and rho > 0 else 0.0

    # ------------------------------------------------------------------ packing
    def pack(self, states: np.ndarray, durations: np.ndarray, p: np.ndarray) -> np.ndarray:
        """z from segment start states (N, n) and durations (N,); interior nodes by flowing at p."""
        states = np.asarray(states, dtype=float)
        durations = np.asarray(durations, dtype=float).reshape(-1)
        if states.shape != (self.N, self.n) or durations.shape != (self.N,):
            raise ModelError(
                f"the guess does not fit the signature of {self.N} segments and {self.n} states: states have shape "
                f"{states.shape} (need {(self.N, self.n)}), durations {durations.shape} (need {(self.N,)})"
            )
        if not (np.all(np.isfinite(states)) and np.all(np.isfinite(durations))):
            raise ModelError("the guess must be finite")
        fns = functions_of(self.system)
        nodes = []
        for k, seg in enumerate(self.signature):
            x = states[k]
            for i in range(self.nodes[k]):
                nodes.append(x)
                if i < self.nodes[k] - 1:
                    x = fns.flow_numeric(seg.mode)(x, durations[k] / self.nodes[k], p)[0]
        return np.concatenate([np.ravel(nodes), durations])

    def unpack(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(segment start states (N, n), durations (N,)) from z."""
        n, nn = self.n, self.n_nodes
        nodes = z[:nn * n].reshape(nn, n)
        return nodes[self.first_node].copy(), z[nn * n:].copy()

    @property
    def durations_slice(self) -> slice:
        """Where the durations T_1…T_N sit in z (after the sub-arc start states)."""
        return slice(self.n_nodes * self.n, self.nz)

    def node_states(self, z: np.ndarray) -> list[np.ndarray]:
        """The sub-arc start states of each segment, (nodes[k], n) arrays (the first is the segment's start)."""
        return split_nodes(z, self.nodes, self.n)

    # ------------------------------------------------------------------ equations
    def residual(self, z: np.ndarray, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F(z, p), ∂F/∂z) as dense arrays."""
        try:
            return self._FJ(z, p)
        except RuntimeError as exc:
            raise OrbitNotFound(f"evaluating the shooting equations failed: {_first_line(exc)}", status="evaluation") from None

    def describe_row(self, i: int) -> str:
        """What equation row i says, in the model's words."""
        row = 0
        for k, (seg, tr) in enumerate(zip(self.signature, self.transitions)):
            for sub in range(self.nodes[k]):
                size = self.n + (1 if sub == self.nodes[k] - 1 else 0)
                if i < row + size:
                    r = i - row
                    if r == self.n:
                        return f"guard {seg.event!r} at the end of segment {k + 1} ({seg.mode})"
                    where = (f"the junction {seg.mode} → {tr.to}" if sub == self.nodes[k] - 1 else
                             f"interior node {sub + 2} of {self.nodes[k]} in {seg.mode}")
                    return f"state {self.system.states.names[r]!r} at {where} (segment {k + 1})"
                row += size
        return f"row {i}"

    def newton(self, z0: np.ndarray, p: np.ndarray, *, tol: float = 1e-12, max_iter: int = 30,
               deadline: float | None = None, scales: Scales | None = None) -> NewtonResult:
        """Newton's method z ← z − J⁻¹F in scaled variables, polished to rounding.

        The step solves D_F⁻¹ J D_z δ = D_F⁻¹ F with the row and unknown scales of ``scales`` (measured at z0
        when not given, see :meth:`scales`): the iterates are those of plain Newton, but the linear systems are
        equilibrated and the residual r = ‖D_F⁻¹ F‖∞ is relative. It iterates while r keeps halving (quadratic
        convergence ends at rounding level), and stops after ``max_iter`` steps, at ``deadline``, or when a step
        no longer halves r. ``converged`` means the best iterate has r ≤ tol.
        """
        z = np.array(z0, dtype=float)
        S = scales if scales is not None else self.scales(z, p)
        best, previous = None, np.inf
        for it in range(max_iter + 1):
            F, J = self.residual(z, p)
            if not np.all(np.isfinite(F)):
                bad = int(np.flatnonzero(~np.isfinite(F))[0])
                longest = float(np.max(np.abs(z[self.n_nodes * self.n:])))
                cause = (f"Newton's iterates diverged (a duration reached {longest:.3g})" if it > 0 else
                         "the model produces NaN or infinity along a segment")
                raise OrbitNotFound(f"the shooting residual is not finite ({self.describe_row(bad)}): {cause}",
                                    status="non-finite")
            r = S.relative(F)
            if best is None or r < best.residual:
                best = NewtonResult(z.copy(), r, it, r <= tol)
            stalled = r > 0.5 * previous  # quadratic convergence has reached rounding, or never began
            late = deadline is not None and time.perf_counter() > deadline
            if late and not best.converged:
                return replace(best, timed_out=True)
            if late or r == 0.0 or it == max_iter or (stalled and (best.converged or it >= 3)):
                break
            previous = r
            Fs, Js = F / S.F, J * (S.z[None, :] / S.F[:, None])
            try:
                step = np.linalg.solve(Js, Fs)
            except np.linalg.LinAlgError:
                step = np.linalg.lstsq(Js, Fs, rcond=None)[0]
            z = z - S.z * step
        return best

    # ------------------------------------------------------------------ IPOPT with admissibility
    def solve_ipopt(self, z0: np.ndarray, p: np.ndarray, options: Shooting, *, scales: Scales | None = None) -> np.ndarray:
        """IPOPT on F = 0 with the admissibility inequalities; returns z or raises OrbitNotFound.

        IPOPT sees the scaled problem: unknowns z / D_z and constraint rows g / D_g with ``scales`` (measured
        at z0 when not given: :meth:`scales`, :meth:`_NLP.row_scales`), so that its bound push (which lifts a
        duration off zero by at most 1e-2 of its scale), its tolerances and its line search act on O(1)
        numbers in every unit system.
        """
        z0 = np.asarray(z0, dtype=float)
        nlp = self._nlp(options)
        S = scales if scales is not None else self.scales(z0, p)
        g0 = nlp.constraints(z0, p)[0]
        lbg, ubg = nlp.bounds(g0)  # 0 and ±∞: the same for the scaled rows
        dg = nlp.row_scales(S)
        lbx = np.concatenate([np.full(self.n_nodes * self.n, -np.inf), np.zeros(self.N)])
        x0 = z0 / S.z
        x0[self.n_nodes * self.n:] = np.maximum(x0[self.n_nodes * self.n:], 0.0)
        interrupts.shield()
        try:
            sol = nlp.solver(x0=x0, p=np.concatenate([p, S.z, dg]), lbx=lbx, ubx=np.inf, lbg=lbg, ubg=ubg)
        except RuntimeError as exc:
            raise OrbitNotFound(f"IPOPT could not run: {_first_line(exc)}", status="evaluation") from None
        finally:
            interrupts.unshield()
        stats = nlp.solver.stats()
        status = stats.get("return_status", "unknown")
        z = np.array(sol["x"], dtype=float).ravel() * S.z
        if status not in IPOPT_SUCCESS:
            worst = nlp.worst_violation(np.array(sol["g"], dtype=float).ravel(), lbg, ubg, dg)
            raise OrbitNotFound(
                f"IPOPT did not find an admissible solution: status {status} after {stats.get('iter_count')} "
                f"iterations; largest violation: {worst}", status=status)
        return z

    def _nlp(self, options: Shooting) -> _NLP:
        key = ("nlp", options.samples, options.max_ipopt_iter, options.time_limit,
               tuple(sorted(options.ipopt_options.items())))
        return self.cached(key, lambda: _NLP(self, options))


class _NLP:
    """IPOPT's view of a shooting problem: g = (F, guard samples, end directions, conditions)."""

    def __init__(self, problem: ShootingProblem, options: Shooting):
        system, fns = problem.system, functions_of(problem.system)
        sym = problem.sym
        z, p = sym.z, sym.p
        J = options.samples
        rows: list[tuple] = []
        g = [sym.F]
        for k, (seg, tr) in enumerate(zip(problem.signature, problem.transitions)):
            names, dirs, _, _ = fns.guard_expressions(seg.mode)
            if J and names:
                hfun = fns.guard_function(seg.mode)
                arcs = sym.arcs[k]
                for i, xa in enumerate(arcs):  # samples along each sub-arc, from its own start state
                    Xs = fns.samples(seg.mode, J)(xa, sym.T[k] / len(arcs), p)
                    for j in range(J):
                        g.append(hfun(Xs[:, j], p)[0])
                        rows += [("sample", k, e, i * J + j, int(d)) for e, d in zip(names, dirs)]
            d = system.event(seg.event).direction
            if d != 0:
                g.append(sym.rate[k])
                rows.append(("direction", k, seg.event, None, d))
            if tr.condition is not None:
                g.append(sym.c[k])
                rows.append(("condition", k, tr.to, None, 0))
        self.problem = problem
        self.rows = rows
        self.n_eq = problem.nz
        gexpr = ca.vertcat(*g)
        gfun = ca.Function("shooting_g", [z, p], [gexpr])
        self.constraints = NumericFunction(gfun)
        # IPOPT's unknowns are ẑ = z / D_z and its rows g / D_g, with the scales as parameters: one solver per
        # problem serves every guess (and every unit system)
        Sym = ca.SX if problem.exact else ca.MX
        zh, dz, dg = Sym.sym("zh", problem.nz), Sym.sym("dz", problem.nz), Sym.sym("dg", gexpr.numel())
        scaled = gfun(dz * zh, p) / dg
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.max_iter": options.max_ipopt_iter, "ipopt.max_wall_time": float(options.time_limit),
                "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-10,
                "ipopt.constr_viol_tol": 1e-10, "error_on_fail": False, "show_eval_warnings": False,
                # on scaled durations (≈ 1, none below DURATION_FLOOR of the period) the push is relative: it lifts
                # only a duration guessed below 1e-2 of its scale, and by no more than that
                "ipopt.bound_push": 1e-2, "ipopt.bound_frac": 1e-2}
        opts.update({k if k.startswith("ipopt.") else f"ipopt.{k}": v for k, v in options.ipopt_options.items()})
        self.solver = ca.nlpsol("shooting", "ipopt", {"x": zh, "p": ca.vertcat(p, dz, dg), "f": 0, "g": scaled}, opts)

    def row_scales(self, scales: Scales) -> np.ndarray:
        """D_g: the equations' row scales, then per inequality row the guard's γ_e (samples), γ_e over the
        period (end directions, a rate) or the condition's own scale."""
        out = [scales.F]
        for kind, k, name, _, _ in self.rows:
            seg = self.problem.signature[k]
            if kind == "sample":
                out.append([scales.events[name]])
            elif kind == "direction":
                out.append([scales.events[seg.event] / scales.time])
            else:
                out.append([scales.conditions[k]])
        return np.concatenate(out)

    def bounds(self, g0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """lbg, ubg: equations = 0; samples keep the guess's side; directions and conditions ≥ 0."""
        lbg = np.zeros(g0.size)
        ubg = np.zeros(g0.size)
        for i, (kind, _, _, _, d) in enumerate(self.rows, start=self.n_eq):
            if kind != "sample":
                lbg[i], ubg[i] = 0.0, np.inf
            elif d != 0:
                lbg[i], ubg[i] = (-np.inf, 0.0) if d > 0 else (0.0, np.inf)
                if d * g0[i] > 0:  # already beyond in the guess (it crossed the other way): left free
                    lbg[i], ubg[i] = -np.inf, np.inf
            else:
                lbg[i], ubg[i] = (0.0, np.inf) if g0[i] >= 0 else (-np.inf, 0.0)
        return lbg, ubg

    def worst_violation(self, g: np.ndarray, lbg: np.ndarray, ubg: np.ndarray, dg: np.ndarray) -> str:
        """The largest violation among the scaled rows g (row scales ``dg``), in the model's words and units."""
        viol = np.maximum(lbg - g, g - ubg)
        viol[~np.isfinite(viol)] = 0.0
        i = int(np.argmax(viol))
        by = f"{viol[i] * dg[i]:.3g} ({viol[i]:.2g} of its scale {dg[i]:.3g})"
        if i < self.n_eq:
            return f"{self.problem.describe_row(i)} off by {by}"
        kind, k, name, j, _ = self.rows[i - self.n_eq]
        seg = self.problem.signature[k]
        if kind == "sample":
            where = f"guard {name!r} on the wrong side at interior sample {j + 1} of segment {k + 1} ({seg.mode})"
        elif kind == "direction":
            where = f"end event {name!r} of segment {k + 1} ({seg.mode}) met against its direction"
        else:
            where = f"condition of the transition {seg.mode} → {name} at the end of segment {k + 1}"
        return f"{where}, by {by}"


def shooting_problem(system: HybridSystem, signature: Signature, nodes: tuple[int, ...] | None = None) -> ShootingProblem:
    """The cached :class:`ShootingProblem` of ``system``, ``signature`` and sub-arc ``nodes``."""
    key = tuple(nodes) if nodes is not None else (1,) * len(signature)
    return system.cached(("shooting", tuple(signature), key), lambda: ShootingProblem(system, signature, key))


def split_nodes(z: np.ndarray, nodes: tuple[int, ...], n: int) -> list[np.ndarray]:
    """Sub-arc start states per segment from a shooting vector z with sub-arc counts ``nodes``."""
    flat = np.asarray(z[:sum(nodes) * n], dtype=float).reshape(-1, n)
    cuts = np.cumsum(nodes)[:-1]
    return [a.copy() for a in np.split(flat, cuts)]


def nodes_for(system: HybridSystem, signature: Signature, durations, p: np.ndarray, growth: float = 3.0,
              most: int = 64) -> tuple[int, ...]:
    """Sub-arcs per segment so that no sub-arc amplifies by more than e^growth: ⌈σ_k T_k / growth⌉ with σ_k
    the largest real part among the eigenvalues of the segment's affine mode, or of its lift for a forced
    mode (one sub-arc for other modes)."""
    fns = functions_of(system)
    out = []
    for seg, T in zip(signature, np.asarray(durations, dtype=float)):
        mode = system.mode(seg.mode)
        sigma = 0.0
        if mode.exact:
            A = fns.affine_parts(seg.mode)(p)[0] if mode.affine else fns.lifted_parts(seg.mode)(p)[1]
            sigma = max(0.0, float(np.max(np.linalg.eigvals(A).real))) if A.size else 0.0
        out.append(int(min(most, max(1, np.ceil(sigma * max(T, 0.0) / growth)))))
    return tuple(out)


def _check_ipopt_options(options: Mapping) -> None:
    """Build a one-variable IPOPT problem with ``options`` so that a bad name or value fails here, named."""
    x = ca.SX.sym("x")
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}
    opts.update({k if str(k).startswith("ipopt.") else f"ipopt.{k}": v for k, v in options.items()})
    try:
        ca.nlpsol("check", "ipopt", {"x": x, "f": x**2}, opts)(x0=1.0)
    except (RuntimeError, NotImplementedError, TypeError) as exc:
        raise ModelError(f"Shooting.ipopt_options {dict(options)!r} are not accepted by IPOPT: {_first_line(exc)}") from None


def _first_line(exc: Exception) -> str:
    text = str(exc).strip().splitlines()
    return text[-1] if text else type(exc).__name__
