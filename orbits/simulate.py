"""Event-driven reference simulation of a hybrid system.

Inside a segment the state follows the mode's flow; a live event fires at the first time its guard
crosses zero in its direction; the transition whose condition holds is taken and its reset applied.

*Affine modes* are propagated exactly: on a grid t_j = t_c + jΔ the augmented state z = (x, 1)
is z_j = exp(MΔ)^j z_c (rounding grows like j·u, about 1e-13 after 10⁵ steps). Guards are checked
on the grid, and between grid points by the cubic Hermite interpolant of (h, ḣ) so that a guard that
dips across zero and back inside one step is refined rather than missed. An event time is the root
of h(exp(M τ) z_j) in its bracket, located by safeguarded Newton steps (ḣ = h_x f) to a few ulps of t.

*Other modes* are integrated with SciPy's DOP853 (rtol 1e-12) and the same event logic runs on its
steps and dense output.

Event semantics are those of ``solve_ivp``: an event of direction +1 fires when its guard passes
from negative to zero or positive (−1: the reverse; 0: either); a guard that starts past zero must
first come back. At the start of a segment a guard within ``guard_tol`` of zero counts as not yet
crossed (on its pre-side), so an event that has just fired does not fire again at once; a
direction-0 guard at zero takes the side it is moving into.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg as sla

from .errors import ModelError, SimulationError, ZenoError
from .functions import functions_of
from .impacts import Chatter, ImpactWatch, time_scale_of
from .numeric import NumericFunction
from .system import HybridSystem, Transition

BLOCK = 32
STEP_FRACTION = 0.25
GUARD_TOL = 1e-9


@dataclass(frozen=True)
class Crossing:
    """One event occurrence: at time t, in ``mode``, ``event`` fired; the system went on in ``to``."""

    t: float
    mode: str
    event: str
    to: str
    state: np.ndarray
    state_after: np.ndarray


@dataclass
class Simulation:
    """The result of :func:`simulate`: samples, segments and the event sequence.

    ``t`` (K,) and ``x`` (K, n) are the samples (at an event both the pre- and post-reset states
    appear, at the same time); ``mode`` (K,) names the mode of each sample; ``crossings`` lists the
    events in order; ``sequence`` the completed segments as (mode, event) pairs.
    """

    t: np.ndarray
    x: np.ndarray
    mode: np.ndarray
    crossings: list[Crossing]
    params: dict[str, float]
    final_mode: str
    states: tuple[str, ...]
    escaped: bool = False
    """True when the run stopped because |x|∞ passed the stepper's bound before ``t_end``."""

    @property
    def final_state(self) -> np.ndarray:
        return self.x[-1]

    @property
    def final_time(self) -> float:
        return float(self.t[-1])

    @property
    def sequence(self) -> list[tuple[str, str]]:
        return [(c.mode, c.event) for c in self.crossings]

    @property
    def event_times(self) -> np.ndarray:
        return np.array([c.t for c in self.crossings])


@dataclass
class SegmentRun:
    """One segment flowed until its first live event (``event`` None if ``t_max`` came first)."""

    t: float
    state: np.ndarray
    event: str | None
    times: list[np.ndarray] = field(default_factory=list)
    samples: list[np.ndarray] = field(default_factory=list)
    escaped: bool = False
    """True when the state left the ball |x|∞ ≤ ``Stepper.bound`` (the run stops there)."""


class Stepper:
    """Numeric propagation of one system at fixed parameters (reused by simulation, guesses, checks)."""

    def __init__(self, system: HybridSystem, p: np.ndarray, *, max_step: float | None = None,
                 guard_tol: float = GUARD_TOL, bound: float = np.inf):
        self.system = system
        self.bound = float(bound)
        """Runs stop where |x|∞ first exceeds this (``SegmentRun.escaped``): unbounded motion is seen, not overflowed."""
        self.p = np.asarray(p, dtype=float)
        self.fns = functions_of(system)
        self.guard_tol = guard_tol
        self.forcing_period = None if system.forcing is None else system.forcing.at(self.p)
        """T_f of a forced system at these parameters (None without forcing)."""
        self._augmented: dict[str, np.ndarray] = {}
        self._lifts: dict[str, NumericFunction] = {}
        self._powers: dict[tuple[str, float], np.ndarray] = {}
        rates, slow = [], []
        n = system.n
        for name, mode in system.modes.items():
            if mode.exact:
                if mode.affine:
                    A, b = self.fns.affine_parts(name)(self.p)
                    M = np.zeros((n + 1, n + 1))
                    M[:n, :n], M[:n, n] = A, b
                else:  # a forced mode, exact in its lifted state (orbits.forcing)
                    M = self.fns.lifted_parts(name)(self.p)[0]
                    A = M[:-1, :-1]
                    self._lifts[name] = self.fns.lift(name)
                if not np.all(np.isfinite(M)):
                    raise ModelError(f"mode {name!r} has a non-finite field at parameters {system.param_dict(self.p)}")
                self._augmented[name] = M
                rates.append(_rate(A))
                slow.append(np.abs(np.linalg.eigvals(A)) if A.size else np.array([]))
        self.rate = max([r for r in rates if r > 0], default=1.0)
        """The fastest rate among the affine modes: it sets the event-search grid."""
        # "non-zero" relative to the largest modulus of all modes, not to 1: a system whose eigenvalues are all
        # tiny (a slow time unit) has a slow rate of its own; only exact zeros (integrators) leave none
        moduli = np.concatenate(slow) if slow else np.array([])
        moving = moduli[moduli > 1e-9 * moduli.max(initial=0.0)]
        self.slow_rate = float(moving.min()) if moving.size else 1.0
        """The slowest non-zero eigenvalue modulus among the affine modes: it sets how long to wait for settling."""
        # a moving impact surface (orbits.impacts) varies on its own time scale, which the grid must resolve too
        self.max_step = max_step if max_step is not None else STEP_FRACTION * min(1.0 / self.rate,
                                                                                  time_scale_of(system, self.p))

    # ------------------------------------------------------------------ guards and transitions
    def live(self, mode: str) -> tuple[tuple[str, ...], np.ndarray]:
        names, dirs, _, _ = self.fns.guard_expressions(mode)
        return names, dirs

    def guards(self, mode: str, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return self.fns.guards(mode)(x, self.p)

    def choose(self, mode: str, event: str, y: np.ndarray) -> tuple[Transition, np.ndarray]:
        """The transition of (mode, event) whose condition holds at y (the largest c), and g(y)."""
        best = None
        report = []
        for tr in self.system.transitions_from(mode, event):
            g, c = self.fns.transition(tr)(y, self.p)
            report.append(f"→ {tr.to}: c = {float(c[0]):.3e}")
            if best is None or c[0] > best[2]:
                best = (tr, g, float(c[0]))
        if best is None or not best[2] >= -self.guard_tol:
            raise SimulationError(
                f"event {event!r} fired in mode {mode!r} at x = {y.tolist()}, but no transition's condition "
                f"holds ({'; '.join(report)}); the model's conditions must cover every state on the guard"
            )
        if not np.all(np.isfinite(best[1])):
            raise SimulationError(f"reset of ({mode!r}, {event!r}) → {best[0].to!r} is not finite at x = {y.tolist()}")
        return best[0], self.wrapped(best[1])

    def wrapped(self, x: np.ndarray) -> np.ndarray:
        """x with the phase of a forced system taken into [0, T_f) (it is an angle: see orbits.forcing)."""
        return x if self.system.forcing is None else self.system.forcing.wrapped(x, self.p)

    # ------------------------------------------------------------------ one segment
    def states_at(self, mode: str, x0: np.ndarray, times: np.ndarray) -> np.ndarray:
        """φ_mode(x0, t) at each t ≥ 0 of ``times``, ignoring events (exact for affine modes)."""
        times = np.asarray(times, dtype=float)
        if mode in self._augmented:
            M, z0, n = self._augmented[mode], self._start(mode, x0), self.system.n
            return np.array([(sla.expm(M * t) @ z0)[:n] for t in times]).reshape(times.size, -1)
        from scipy.integrate import solve_ivp  # here, not at import: SciPy's integrate costs 0.2 s of start-up

        order = np.argsort(times)
        sol = solve_ivp(self._finite_rhs(mode), (0.0, float(times.max(initial=0.0))), np.asarray(x0, float),
                        method="DOP853", rtol=1e-12, atol=1e-12, dense_output=True)
        if not sol.success:
            raise SimulationError(f"integration of mode {mode!r} failed: {sol.message}")
        out = np.empty((times.size, self.system.n))
        out[order] = sol.sol(times[order]).T
        return out

    def flow_to_event(self, mode: str, x0: np.ndarray, t_max: float, *, only: tuple[str, ...] | None = None,
                      fired: str | None = None, record: bool = False) -> SegmentRun:
        """Flow ``mode`` from x0 until the first live event (restricted to ``only``) or ``t_max``.

        ``fired`` names the event that ended the previous segment: if it is live here too and its
        guard is still at zero, it counts as crossed already, so it does not fire again at once.
        """
        names, dirs = self.live(mode)
        mask = np.ones(len(names), dtype=bool) if only is None else np.array([e in only for e in names], dtype=bool)
        run = SegmentRun(0.0, np.array(x0, dtype=float), None)
        if t_max <= 0.0:
            return run
        blocks = self._affine_blocks(mode, run.state, t_max) if mode in self._augmented else \
            self._smooth_blocks(mode, run.state, t_max)
        first = True
        for ts, X, interp in blocks:
            if names and mask.any():
                H, Hd = self._guards_at(mode, X)
                if first:
                    H[:, 0] = _start_values(H[:, 0], Hd[:, 0], dirs, np.array([e == fired for e in names]),
                                            self.guard_tol)
                hit = self._scan(mode, ts, X, H, Hd, dirs, mask, interp, depth=0)
            else:
                hit = None
            first = False
            over = np.flatnonzero(np.max(np.abs(X), axis=1) > self.bound)
            if over.size and (hit is None or ts[over[0]] < hit[0]):
                j = int(over[0])
                if record:
                    run.times.append(ts[:j + 1])
                    run.samples.append(X[:j + 1])
                run.t, run.state, run.escaped = float(ts[j]), X[j], True
                return run
            if hit is not None:
                t_hit, y, k = hit
                if record:
                    keep = ts < t_hit
                    run.times.append(np.append(ts[keep], t_hit))
                    run.samples.append(np.vstack([X[keep], y]))
                run.t, run.state, run.event = t_hit, y, names[k]
                return run
            if record:
                run.times.append(ts)
                run.samples.append(X)
            run.t, run.state = float(ts[-1]), X[-1]
        return run

    def _guards_at(self, mode: str, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        k = X.shape[0]
        H, Hd = self.fns.guards_batch(mode, k)(X.T, self.p)
        H, Hd = H.reshape(-1, k), Hd.reshape(-1, k)
        if not (np.all(np.isfinite(H)) and np.all(np.isfinite(Hd))):
            raise SimulationError(f"a guard of mode {mode!r} is not finite along the motion (near x = {X[-1].tolist()})")
        return H, Hd

    def _scan(self, mode, ts, X, H, Hd, dirs, mask, interp, depth):
        """Earliest (t, x(t), event index) of a crossing in this block, or None."""
        cross = _crossing_intervals(H, dirs) & mask[:, None]
        hidden = _hidden_intervals(H, Hd, np.diff(ts), dirs) & mask[:, None] & ~cross
        for j in np.flatnonzero(cross.any(axis=0) | hidden.any(axis=0)):
            if hidden[:, j].any() and depth < 3:
                sub_t = np.linspace(ts[j], ts[j + 1], 17)
                sub_X = np.vstack([X[j]] + [interp(t) for t in sub_t[1:-1]] + [X[j + 1]])
                sub_H, sub_Hd = self._guards_at(mode, sub_X)
                sub_H[:, 0] = H[:, j]
                hit = self._scan(mode, sub_t, sub_X, sub_H, sub_Hd, dirs, mask, interp, depth + 1)
                if hit is not None:
                    return hit
            if cross[:, j].any():
                best = None
                for k in np.flatnonzero(cross[:, j]):
                    t_root = self._root(mode, k, ts[j], ts[j + 1], H[k, j], H[k, j + 1], interp)
                    if best is None or t_root < best[0]:
                        best = (t_root, k)
                t_root, k = best
                y = X[j + 1] if t_root == ts[j + 1] else interp(t_root)
                return t_root, y, k
        return None

    def _root(self, mode, k, ta, tb, ha, hb, interp) -> float:
        """The zero of guard k in [ta, tb] by Newton's method on h(x(t)) with ḣ = h_x f, safeguarded by
        bisection of the bracket; converged when a Newton step is below a few ulps of t.

        At a segment's start (ta = 0) the guard may sit at zero and only count as pre-side by
        convention; then the bracket's left end is first moved to a point that really is pre-side,
        and if there is none the guard heads past zero at once: the root is ta.
        """
        if hb == 0.0:
            return float(tb)
        eps = 4 * np.finfo(float).eps
        if ta == 0.0 and abs(self.guards(mode, interp(ta))[0][k]) <= self.guard_tol:
            for j in range(1, 60):
                probe = ta + (tb - ta) * 0.5**j
                g = self.guards(mode, interp(probe))[0][k]
                if np.sign(g) == np.sign(ha):
                    ta, ha = probe, g
                    break
            else:
                return float(ta)
        a, b, ga = ta, tb, ha
        t = a - ga * (b - a) / (hb - ga)
        for _ in range(100):
            h, hd = self.guards(mode, interp(t))
            g, dg = h[k], hd[k]
            if g == 0.0:
                return float(t)
            if np.sign(g) == np.sign(ga):
                a, ga = t, g
            else:
                b = t
            step = g / dg if dg != 0.0 else np.inf
            if abs(step) <= eps * max(1.0, abs(t)) or b - a <= eps * max(1.0, abs(b)):
                return float(min(max(t - step, a), b))
            t = t - step if a < t - step < b else 0.5 * (a + b)
        return float(t)

    def _affine_blocks(self, mode: str, x0: np.ndarray, t_max: float):
        M = self._augmented[mode]
        n = self.system.n
        dt = self.max_step
        key = (mode, dt)
        if key not in self._powers:
            E = sla.expm(M * dt)
            P = np.empty((BLOCK + 1, *M.shape))
            P[0] = np.eye(M.shape[0])
            for j in range(1, BLOCK + 1):
                P[j] = E @ P[j - 1]
            self._powers[key] = P
        P = self._powers[key]
        z0 = self._start(mode, x0)
        t_c, z_c = 0.0, z0
        while t_c < t_max:
            steps = min(BLOCK, int(np.floor((t_max - t_c) / dt * (1 + 1e-14))))
            Z = (P[: steps + 1] @ z_c)
            ts = t_c + dt * np.arange(steps + 1)
            if steps < BLOCK and ts[-1] < t_max:
                Z = np.vstack([Z, sla.expm(M * (t_max - t_c)) @ z_c])
                ts = np.append(ts, t_max)
            Zb, tb_c = Z, t_c

            def interp(t, Zb=Zb, tb_c=tb_c):
                j = min(int((t - tb_c) / dt), Zb.shape[0] - 1)
                return (sla.expm(M * (t - (tb_c + j * dt))) @ Zb[j])[:n]

            yield ts, Z[:, :n], interp
            t_c, z_c = float(ts[-1]), Z[-1]

    def _start(self, mode: str, x0: np.ndarray) -> np.ndarray:
        """(x0, 1) for an affine mode, (lift(x0), 1) for a lifted forced one: what its exponential acts on."""
        x0 = np.asarray(x0, dtype=float)
        return np.append(self._lifts[mode](x0, self.p)[0] if mode in self._lifts else x0, 1.0)

    def _finite_rhs(self, mode: str) -> Callable[[float, np.ndarray], np.ndarray]:
        """(t, x) ↦ f_mode(x, p), raising SimulationError where it is not finite: the integrator would
        otherwise shrink its step to nothing and report only that."""
        f = self.fns.rhs(mode)

        def rhs(t: float, x: np.ndarray) -> np.ndarray:
            value = f(x, self.p)[0]
            if not np.all(np.isfinite(value)):
                raise SimulationError(f"the right-hand side of mode {mode!r} is not finite ({value.tolist()}) at "
                                      f"x = {x.tolist()} (t = {t:.6g} into the segment): the model leaves its domain "
                                      "there; check its expressions (a square root or logarithm of a negative "
                                      "number, a division by zero)")
            return value

        return rhs

    def _smooth_blocks(self, mode: str, x0: np.ndarray, t_max: float):
        from scipy.integrate import DOP853

        solver = DOP853(self._finite_rhs(mode), 0.0, np.array(x0, dtype=float), t_max, rtol=1e-12, atol=1e-12,
                        max_step=self.max_step)
        while solver.status == "running":
            message = solver.step()
            if solver.status == "failed" or not np.all(np.isfinite(solver.y)):
                raise SimulationError(
                    f"integration of mode {mode!r} failed at t = {solver.t:.6g} into the segment, at |x| = "
                    f"{np.max(np.abs(solver.y)):.3g}: {message or 'non-finite state'} — the solution blows up in "
                    "finite time there, or the field is not smooth enough for an integrator")
            dense = solver.dense_output()
            ts = np.array([solver.t_old, solver.t])
            yield ts, np.vstack([dense(solver.t_old), solver.y]), dense


def simulate(system: HybridSystem, x0, mode: str, t_end: float, params=None, *, max_events: int = 10_000,
             max_step: float | None = None, guard_tol: float = GUARD_TOL,
             until: Callable[[Crossing], bool] | None = None) -> Simulation:
    """Simulate ``system`` from state ``x0`` in ``mode`` over [0, t_end].

    Exact for affine modes (event times located by Newton's method on the exact flow, to a few ulps);
    DOP853 at rtol 1e-12 for the others. ``until(crossing)`` returning True ends the run at that
    event (like a terminal event of ``solve_ivp``). Raises :class:`ZenoError` past ``max_events``
    events, or earlier when 64 events fall within 1e-9 (1 + t) of each other.
    """
    p = system.param_values(params)
    system.mode(mode)
    x = system.state_vector(x0)
    try:
        t_end = float(t_end)
    except (TypeError, ValueError):
        t_end = math.nan
    if not np.isfinite(t_end) or t_end < 0:
        raise ModelError(f"t_end must be a finite non-negative time, got {t_end!r}")
    stepper = Stepper(system, p, max_step=max_step, guard_tol=guard_tol)
    return simulate_from(stepper, x, mode, t_end, max_events=max_events, until=until)


def simulate_from(stepper: Stepper, x: np.ndarray, mode: str, t_end: float, *, max_events: int = 10_000,
                  t0: float = 0.0, until: Callable[[Crossing], bool] | None = None) -> Simulation:
    """The simulation loop of :func:`simulate` on a prepared :class:`Stepper` (no input checks, except that a
    start inside an impact surface is refused).

    On a system with impact surfaces (:meth:`HybridSystem.add_impact`) every recorded state is checked to lie
    outside them (a SimulationError otherwise: an impact was missed), and after each bounce the impacts that
    follow are predicted (:func:`orbits.impacts.chatter`): once they accumulate within the accuracy of the closed
    form, the run jumps to the accumulation point, recorded as the impact event into the sticking mode at t∞,
    and goes on sticking (a ZenoError when the surface has no sticking mode).
    """
    system = stepper.system
    times, states, modes = [np.array([t0])], [x[None, :]], [np.array([mode])]
    crossings: list[Crossing] = []
    recent: deque[float] = deque(maxlen=64)
    t, fired, escaped = t0, None, False
    watch = ImpactWatch.of(system, stepper.p)
    if watch is not None:
        watch.check_start(x, mode)
    while True:
        seg = stepper.flow_to_event(mode, x, t0 + t_end - t, fired=fired, record=True)
        for ts, X in zip(seg.times, seg.samples):
            times.append(t + ts[1:])
            states.append(X[1:])
            modes.append(np.full(ts.size - 1, mode))
        if watch is not None:
            watch.check_segment(mode, t, seg.times, seg.samples)
        if seg.event is None:
            escaped = seg.escaped
            break
        t += seg.t
        tr, x_new = stepper.choose(mode, seg.event, seg.state)
        chatter = None if watch is None else watch.accumulation(mode, seg.event, tr.to, x_new, t)
        landing = None
        if chatter is not None:
            tr, x_new, landing = _accumulation(stepper, chatter, watch.impacts[seg.event].stick, mode, seg.event,
                                               seg.state, t, tr, x_new)
        crossings.append(Crossing(t, mode, seg.event, tr.to, seg.state, x_new))
        recent.append(t)
        _check_zeno(crossings, recent, max_events)
        mode, x, fired = tr.to, x_new, seg.event
        times.append(np.array([t]))
        states.append(x[None, :])
        modes.append(np.array([mode]))
        if until is not None and until(crossings[-1]):
            break
        if landing is not None:  # the impacts accumulate: the body arrives at rest on the surface at t∞ and sticks
            t, x, stick = landing
            crossings.append(Crossing(t, mode, seg.event, stick, x, x))
            recent.append(t)
            _check_zeno(crossings, recent, max_events)
            times.append(np.array([t, t]))
            states.append(np.vstack([x, x]))
            modes.append(np.array([mode, stick]))
            mode = stick
            if until is not None and until(crossings[-1]):
                break
    return Simulation(np.concatenate(times), np.vstack(states), np.concatenate(modes), crossings,
                      system.param_dict(stepper.p), mode, system.states.names, escaped)


def _accumulation(stepper: Stepper, chatter: Chatter, stick: str, mode: str, event: str, y: np.ndarray, t: float,
                  tr: Transition, x_new: np.ndarray) -> tuple[Transition, np.ndarray, tuple | None]:
    """How a bounce at time t (pre-impact state y, transition tr to x_new) ends a chattering sequence.

    Returns (transition, state after it, landing) with landing = (t∞, x∞, sticking mode) or None:

    - Δ = t∞ − t below a few ulps of t (a plastic impact, r = 0): the impact itself is the landing, by the
      transition into the sticking mode (the velocity projected onto ḣ = 0);
    - an event of the sticking mode (a clock's tick, the release) would fall inside (t, t∞): no jump yet, the
      bounce stands (the next impacts are resolved and asked again, with a shorter Δ);
    - otherwise the bounce stands and the body lands at t∞ = t + Δ in the state x∞ of the sticking flow from
      the impact state with ḣ = 0 (see :mod:`orbits.impacts` for its accuracy).
    """
    landing = next(c for c in stepper.system.transitions_from(mode, event) if c.to == stick)
    if chatter.delta <= 4 * np.spacing(max(abs(t), 1.0)):
        return landing, stepper.wrapped(stepper.fns.transition(landing)(y, stepper.p)[0]), None
    run = stepper.flow_to_event(stick, chatter.projected, chatter.delta)
    if run.event is not None:
        return tr, x_new, None
    return tr, x_new, (t + chatter.delta, stepper.wrapped(run.state), stick)


def _check_zeno(crossings: list[Crossing], recent: deque, max_events: int) -> None:
    pattern = " → ".join(f"{c.mode}[{c.event}]" for c in crossings[-6:])
    if len(crossings) > max_events:
        raise ZenoError(
            f"more than {max_events} events by t = {crossings[-1].t:.6g} (last: {pattern}); if the motion really "
            "switches this often raise max_events, if it chatters on a surface model the sliding with add_sliding_mode",
            state=crossings[-1].state_after, mode=crossings[-1].to)
    if len(recent) == recent.maxlen and recent[-1] - recent[0] <= 1e-9 * (1.0 + abs(recent[-1])):
        raise ZenoError(
            f"Zeno behaviour: {recent.maxlen} events within {recent[-1] - recent[0]:.2e} time units at t = "
            f"{recent[-1]:.12g} ({pattern}); the motion chatters on a switching surface. Model the sliding motion "
            "with HybridSystem.add_sliding_mode, or add hysteresis", state=crossings[-1].state_after, mode=crossings[-1].to)


def _rate(A: np.ndarray) -> float:
    """The rate that sets an affine mode's grid: the spectral radius of A, or ‖A‖₁^(1/n) when A is
    nilpotent (polynomial motion, whose time scale the norm gives)."""
    if A.size == 0:
        return 0.0
    rho = float(np.max(np.abs(np.linalg.eigvals(A))))
    norm = float(np.linalg.norm(A, 1))
    # nilpotent relative to A's own size, so that a slow mode (every eigenvalue 1e-9, time in ns) keeps its rate
    return rho if rho > 1e-8 * norm else norm ** (1.0 / A.shape[0])


def _start_values(h: np.ndarray, hd: np.ndarray, dirs: np.ndarray, just_fired: np.ndarray, tol: float) -> np.ndarray:
    """Guard values at a segment's start, with those within tol of zero given a definite side.

    A guard at zero takes its pre-side, so that it fires at once if the motion heads past it (a
    chattering loop then shows up as Zeno behaviour instead of passing unseen); the event that has
    just fired, and any direction-0 event, take the side the motion is heading into instead.
    """
    h = h.copy()
    near = np.abs(h) <= tol
    tiny = np.finfo(float).tiny
    heading = near & (just_fired | (dirs == 0))
    h[heading] = np.where(hd[heading] > 0, tiny, np.where(hd[heading] < 0, -tiny, -dirs[heading] * tiny))
    pre = near & ~heading
    h[pre] = -dirs[pre] * tiny
    return h


def _crossing_intervals(H: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """(events × intervals) mask: the guard goes from its pre-side to zero or beyond."""
    h0, h1 = H[:, :-1], H[:, 1:]
    d = dirs[:, None]
    directed = (d * h0 < 0) & (d * h1 >= 0)
    either = (h0 != 0) & (h0 * h1 <= 0)
    return np.where(d != 0, directed, either)


def _hidden_intervals(H: np.ndarray, Hd: np.ndarray, dt: np.ndarray, dirs: np.ndarray) -> np.ndarray:
    """(events × intervals) mask: the cubic Hermite interpolant of (h, ḣ) reaches zero inside."""
    h0, h1 = H[:, :-1], H[:, 1:]
    d0, d1 = Hd[:, :-1] * dt, Hd[:, 1:] * dt
    a1 = d0
    a2 = -3 * h0 - 2 * d0 + 3 * h1 - d1
    a3 = 2 * h0 + d0 - 2 * h1 + d1
    # stationary points of p(s) = h0 + a1 s + a2 s² + a3 s³: 3 a3 s² + 2 a2 s + a1 = 0
    qa, qb, qc = 3 * a3, 2 * a2, a1
    disc = qb * qb - 4 * qa * qc
    with np.errstate(divide="ignore", invalid="ignore"):
        sq = np.sqrt(np.maximum(disc, 0.0))
        lin = np.abs(qa) <= 1e-14 * (np.abs(qb) + np.abs(qc) + 1e-300)
        s1 = np.where(lin, -qc / qb, (-qb - sq) / (2 * qa))
        s2 = np.where(lin, np.nan, (-qb + sq) / (2 * qa))
    extreme = np.full(h0.shape, np.nan)
    d = dirs[:, None]
    sign = np.where(d != 0, d, -np.sign(h0))
    for s in (s1, s2):
        ok = (disc >= 0) & np.isfinite(s) & (s > 0) & (s < 1)
        s = np.where(ok, s, 0.5)
        val = sign * (h0 + s * (a1 + s * (a2 + s * a3)))
        extreme = np.where(ok & ~(val <= extreme), val, extreme)
    pre = np.where(d != 0, (d * h0 < 0) & (d * h1 < 0), h0 * h1 > 0)
    return pre & (extreme >= 0)
