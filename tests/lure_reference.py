"""An independent simulator of Lur'e loops for the property tests: SciPy's DOP853 with terminal events,
restarted in the next region at each switch. It shares nothing with orbits but the plant matrices.

    ẋ = A x + B u,  y = C x,  u = −N(y)

with N piecewise linear (N = k_i + g_i y between breakpoints c_{i−1} < y < c_i) or a relay with
hysteresis (N = +d until y falls through −ε, −d until y rises through +ε).

Sliding (Filippov, by Utkin's equivalent control). Where N jumps at a breakpoint c and the plant has
relative degree one (C B ≠ 0), the surface y = c can attract from both sides. With u⁻ and u⁺ the
inputs of the regions below and above it, σ± = C A x + C B u± (the rate ẏ on either side), the surface
attracts where σ⁻ > 0 > σ⁺. A motion that reaches it there slides: u = u_eq = −(C A x)/(C B) keeps
ẏ = 0, so ẋ = (A − B C A / (C B)) x. It leaves into the region below when σ⁻ falls through 0 (u_eq
reaches u⁻), into the one above when σ⁺ rises through 0 (u_eq reaches u⁺). For the ideal relay
(u⁻ = +d, u⁺ = −d) that is: slide while |u_eq| ≤ d, leave when u_eq reaches ±d. The sliding motion on
breakpoint b is the region ``element.regions + b``.

:func:`settle` watches one section crossing. :func:`recur` recognises a cycle by the first return of
any switch (so cycles of many switches and sliding segments are found), then solves for it by a
chord-Newton iteration on the reference's own return map (DOP853 runs from a switching surface,
Jacobian by central differences), and calls the motion settled only when that fixed point's
multipliers all lie inside the unit circle; :func:`return_map` and :func:`periodic` re-check a cycle
found elsewhere, :func:`equilibrium_of` and :func:`at_rest` give the rest points.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-11, 1e-13
BLOW_UP = 1e8
RELATIVE_DEGREE_ONE = 1e-12
"""|C B| above this (relative to |C| |B|): the plant has relative degree one and jumps of N slide."""


@dataclass(frozen=True)
class Element:
    """A static element: ``kind`` "pwl" (breakpoints, gains, offsets) or "hysteresis" (d, eps)."""

    kind: str
    breakpoints: tuple[float, ...] = ()
    gains: tuple[float, ...] = ()
    offsets: tuple[float, ...] = ()
    d: float = 1.0
    eps: float = 0.0

    @property
    def levels(self) -> np.ndarray:
        """The output levels where the element switches."""
        return np.array(self.breakpoints if self.kind == "pwl" else (-self.eps, self.eps))

    @property
    def regions(self) -> int:
        """The number of regions off the switching surfaces."""
        return len(self.breakpoints) + 1 if self.kind == "pwl" else 2

    def region_of(self, y: float) -> int:
        """pwl: the interval index of y; hysteresis: 1 (N = +d) unless y < −ε."""
        if self.kind == "pwl":
            return int(np.searchsorted(self.breakpoints, y))
        return 0 if y < -self.eps else 1

    def u(self, region: int, y: float) -> float:
        """The input u = −N(y) of a pwl ``region`` at output y."""
        return -(self.offsets[region] + self.gains[region] * y)

    def jump(self, b: int) -> float:
        """How much N jumps at breakpoint b (0 for a continuous element)."""
        c = self.breakpoints[b]
        return (self.offsets[b + 1] + self.gains[b + 1] * c) - (self.offsets[b] + self.gains[b] * c)

    def sliding(self, region: int) -> int | None:
        """The breakpoint whose sliding motion ``region`` is, or None for a region off the surfaces."""
        return region - self.regions if self.kind == "pwl" and region >= self.regions else None


@dataclass
class Crossing:
    t: float
    x: np.ndarray
    came_from: int
    went_to: int


@dataclass
class Run:
    crossings: list[Crossing] = field(default_factory=list)
    final_state: np.ndarray | None = None
    final_region: int = 0
    final_time: float = 0.0


def slides_at(B, C, el: Element, b: int) -> bool:
    """Whether breakpoint b can carry a sliding motion: N jumps there and C B ≠ 0."""
    B, C = np.asarray(B, dtype=float), np.asarray(C, dtype=float)
    return (el.kind == "pwl" and abs(el.jump(b)) > 0
            and abs(float(C @ B)) > RELATIVE_DEGREE_ONE * np.linalg.norm(B) * np.linalg.norm(C))


def field_of(A, B, C, el: Element, region: int) -> tuple[np.ndarray, np.ndarray]:
    """(M, v) with ẋ = M x + v in ``region`` (a sliding region: the equivalent-control field)."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    if el.sliding(region) is not None:
        return A - np.outer(B, C @ A) / float(C @ B), np.zeros(A.shape[0])
    if el.kind == "pwl":
        g, k = el.gains[region], el.offsets[region]
        return A - g * np.outer(B, C), -B * k
    return A, -B * el.d if region == 1 else B * el.d


def _sigmas(A, B, C, el: Element, b: int, x) -> tuple[float, float]:
    """(σ⁻, σ⁺): the rate of y = C x on breakpoint b under the fields of the regions below and above it."""
    c, cax, cb = el.breakpoints[b], float(C @ A @ x), float(C @ B)
    return cax + cb * el.u(b, c), cax + cb * el.u(b + 1, c)


def borders(A, B, C, el: Element, region: int) -> list[tuple[np.ndarray, float, int, int]]:
    """(w, level, direction, next region) of the surfaces w·x = level that end ``region``; a crossing
    into a sliding-capable breakpoint names the region across it (:func:`simulate` decides whether it slides)."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    b = el.sliding(region)
    if b is not None:  # leave below when σ⁻ falls through 0, above when σ⁺ rises through 0
        cb, c = float(C @ B), el.breakpoints[b]
        return [(C @ A, -cb * el.u(b, c), -1, b), (C @ A, -cb * el.u(b + 1, c), +1, b + 1)]
    if el.kind == "pwl":
        out = []
        if region > 0:
            out.append((C, el.breakpoints[region - 1], -1, region - 1))
        if region < el.regions - 1:
            out.append((C, el.breakpoints[region], +1, region + 1))
        return out
    return [(C, -el.eps, -1, 0)] if region == 1 else [(C, el.eps, +1, 1)]


def _arrival(A, B, C, el: Element, region: int, target: int, x) -> int:
    """The region a motion enters on reaching the breakpoint between ``region`` and ``target``: the
    sliding motion there when the surface attracts from both sides (σ⁻ > 0 > σ⁺), else ``target``."""
    if el.kind != "pwl" or el.sliding(region) is not None:
        return target
    b = min(region, target)
    if not slides_at(B, C, el, b):
        return target
    s_minus, s_plus = _sigmas(A, B, C, el, b, x)
    return el.regions + b if s_minus > 0 > s_plus else target


def max_step(M: np.ndarray, sliding: bool) -> float:
    """The largest DOP853 step in a region: events are found by a sign change between steps, so a guard
    that dips through zero and back within one step is missed. A sliding motion is slow (the zero
    dynamics) and DOP853 takes steps as long as its exit guards' dips: there at most 0.05 of its fastest
    time scale; elsewhere 0.2 of the fastest oscillation's 1/ω (no limit for real eigenvalues)."""
    ev = np.linalg.eigvals(M)
    if sliding:
        rate = float(np.max(np.abs(ev), initial=0.0))
        return 0.05 / rate if rate > 0 else np.inf
    omega = float(np.max(np.abs(ev.imag), initial=0.0))
    return 0.2 / omega if omega > 0 else np.inf


def _blow_up(_t, z) -> float:
    """Ends a run once |x| reaches BLOW_UP (a divergent loop)."""
    return float(np.max(np.abs(z))) - BLOW_UP


_blow_up.terminal = True


def simulate(A, B, C, el: Element, x0, region: int, t_end: float, max_events: int = 4000,
             stop=None, t0: float = 0.0, run: Run | None = None) -> Run:
    """Region by region from ``t0`` to ``t_end`` (or ``max_events`` switches, or until ``stop(run)`` is
    true, or until |x| reaches BLOW_UP). ``run``: a run to continue (its crossings are kept and counted)."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    run, t, x = run if run is not None else Run(), float(t0), np.asarray(x0, dtype=float)
    while t < t_end and len(run.crossings) < max_events:
        M, v = field_of(A, B, C, el, region)
        ends = borders(A, B, C, el, region)
        events = []
        for w, level, direction, _ in ends:
            def h(_t, z, w=w, level=level):
                return w @ z - level
            h.terminal, h.direction = True, direction
            events.append(h)
        events.append(_blow_up)
        # a motion resting at an equilibrium decays into denormal numbers, where DOP853's error estimate is 0/0
        with np.errstate(invalid="ignore", divide="ignore", under="ignore"):
            sol = solve_ivp(lambda _t, z, M=M, v=v: M @ z + v, (t, t_end), x, method="DOP853", rtol=RTOL, atol=ATOL,
                            events=events, max_step=max_step(M, el.sliding(region) is not None))
        if sol.status == 1 and sol.t_events[-1].size:
            t, x = float(sol.t_events[-1][0]), sol.y_events[-1][0]
            break
        if sol.status == 1:
            k = next(i for i, te in enumerate(sol.t_events) if te.size)
            t, x = float(sol.t_events[k][0]), sol.y_events[k][0]
            target = _arrival(A, B, C, el, region, ends[k][3], x)
            b = el.sliding(target)
            if b is not None:  # back onto the surface (removes the integration drift of the event location)
                x = x - C * (C @ x - el.breakpoints[b]) / float(C @ C)
            run.crossings.append(Crossing(t, x, region, target))
            region = target
            if stop is not None and stop(run):
                break
        else:
            t, x = float(sol.t[-1]), sol.y[:, -1]
            if sol.status != 0:  # the step size underflowed (at rest in denormal numbers): the run ends there
                break
    run.final_state, run.final_region, run.final_time = x, region, t
    return run


@dataclass(frozen=True)
class Settled:
    """A cycle the reference settled onto: period, the state at the section, how many section returns."""

    period: float
    state: np.ndarray
    returns: int


def settle(A, B, C, el: Element, x0, region: int, t_end: float, section: tuple[int, int], tol: float = 1e-10,
           max_returns: int = 4, max_events: int = 1500) -> tuple[Settled | None, Run]:
    """Simulate until the crossings ``section`` = (from, to) recur: the smallest P ≤ max_returns with
    |x_k − x_{k−P}| ≤ tol (1 + |x_k|) and the same for the return before."""
    def on_section(run: Run) -> list[Crossing]:
        """The last 2 max_returns + 2 section crossings, oldest first."""
        out = []
        for c in reversed(run.crossings):
            if (c.came_from, c.went_to) == section:
                out.append(c)
                if len(out) == 2 * max_returns + 2:
                    break
        return out[::-1]

    def recurs(run: Run) -> int | None:
        if not run.crossings or (run.crossings[-1].came_from, run.crossings[-1].went_to) != section:
            return None
        s = on_section(run)
        for P in range(1, max_returns + 1):
            if len(s) >= 2 * P + 1 and all(np.max(np.abs(s[-1 - j].x - s[-1 - j - P].x)) <= tol * (1 + np.max(np.abs(s[-1].x)))
                                           for j in range(P + 1)):
                return P
        return None

    run = simulate(A, B, C, el, x0, region, t_end, max_events=max_events, stop=lambda r: recurs(r) is not None)
    P = recurs(run)
    if P is None:
        return None, run
    s = on_section(run)
    period = s[-1].t - s[-1 - P].t
    if period <= 1e-9 * max(1.0, s[-1].t):
        return None, run  # switching in zero time: chattering at a point of the surface, not a cycle
    return Settled(period, s[-1].x, P), run




# ---------------------------------------------------------------------- cycles by first return
@dataclass(frozen=True)
class Cycle:
    """A cycle of the reference: its ``period``, and per switch of one traversal (in order) the
    ``labels`` (region left, region entered) and the ``states`` just after the switch; ``multipliers``
    the eigenvalues of the reference's return map (:func:`return_map`), ``settled_at`` the time at which
    the motion was seen to recur."""

    period: float
    labels: tuple[tuple[int, int], ...]
    states: np.ndarray
    multipliers: np.ndarray
    settled_at: float = 0.0

    @property
    def regions(self) -> tuple[int, ...]:
        """The regions the cycle visits, in order (the one entered at each switch)."""
        return tuple(to for _, to in self.labels)

    @property
    def is_stable(self) -> bool:
        return bool(np.max(np.abs(self.multipliers), initial=0.0) < 1.0)

    @property
    def size(self) -> float:
        return float(np.max(np.abs(self.states)))


class _FirstReturn:
    """The stop rule of :func:`recur`: the newest crossing i, the nearest earlier crossing j with the
    same label and ‖x_i − x_j‖∞ ≤ tol·s (s the larger of ‖x_i‖∞, ‖x_j‖∞), and the P = i − j crossings
    before both recurring too (labels equal, states within tol·s): the cycle traversed twice."""

    def __init__(self, tol: float, window: int = 64):
        self.tol, self.window = tol, window
        self.period: int | None = None
        self.quiet_until = -1
        self.by_label: dict[tuple[int, int], list[int]] = {}
        self.states: list[np.ndarray] = []

    def __call__(self, run: Run) -> bool:
        cs = run.crossings
        i = len(cs) - 1
        label = (cs[i].came_from, cs[i].went_to)
        xi = cs[i].x
        self.states.append(xi)
        earlier = self.by_label.setdefault(label, [])
        js = earlier[-self.window:]
        earlier.append(i)
        if not js or i <= self.quiet_until:
            return False
        X = np.array([self.states[j] for j in js])
        sizes = np.maximum(np.max(np.abs(X), axis=1), float(np.max(np.abs(xi))))
        close = np.flatnonzero(np.max(np.abs(X - xi), axis=1) <= self.tol * sizes)
        if not close.size:
            return False
        j = js[close[-1]]
        P = i - j
        if j - P < 0:
            return False
        ok = all((cs[i - k].came_from, cs[i - k].went_to) == (cs[j - k].came_from, cs[j - k].went_to)
                 and np.max(np.abs(cs[i - k].x - cs[j - k].x))
                 <= self.tol * max(float(np.max(np.abs(cs[i - k].x))), float(np.max(np.abs(cs[j - k].x))))
                 for k in range(P + 1))
        if ok:
            self.period = P
        return ok


def surface_basis(C) -> np.ndarray:
    """An orthonormal basis (columns) of the directions within a surface C x = c."""
    _, _, Vt = np.linalg.svd(np.asarray(C, dtype=float)[None, :])
    return Vt[1:].T


def follow(A, B, C, el: Element, x, region: int, switches: int, t_end: float) -> Run:
    """The run from (x, region) over its next ``switches`` switches (fewer if t_end comes first)."""
    return simulate(A, B, C, el, x, region, t_end, max_events=switches,
                    stop=lambda r: len(r.crossings) >= switches)


def return_map(A, B, C, el: Element, x, label: tuple[int, int], labels: tuple[tuple[int, int], ...], period: float,
               h: float | None = 1e-5) -> tuple[np.ndarray, np.ndarray | None]:
    """The return map of a switch sequence at a switch out of a region off the surfaces, in the
    coordinates ξ of its surface (x + Z ξ): (Φ(0) as ξ, and unless h is None its Jacobian by central
    differences of step h relative to ‖x‖∞). Φ follows ``labels`` (the sequence after ``label``'s
    switch, ending with it); an AssertionError when a perturbed motion leaves that sequence."""
    came_from, went_to = label
    assert el.sliding(came_from) is None, "the section must be a switch out of a region off the surfaces"
    Z = surface_basis(C)
    P = len(labels)

    def image(z: np.ndarray) -> np.ndarray:
        run = follow(A, B, C, el, z, went_to, P, 10 * period)
        seen = tuple((c.came_from, c.went_to) for c in run.crossings)
        assert seen == labels, "the motion from the section left the switch sequence"
        return Z.T @ (run.crossings[-1].x - x)

    centre = image(x)
    if h is None:
        return centre, None
    step = h * float(np.max(np.abs(x)))
    J = np.column_stack([(image(x + step * Z[:, i]) - image(x - step * Z[:, i])) / (2 * step) for i in range(Z.shape[1])])
    return centre, J


def refine(A, B, C, el: Element, x, label: tuple[int, int], labels: tuple[tuple[int, int], ...], period: float,
           tol: float = 1e-11, accept: float = 1e-9, max_iter: int = 8) -> tuple[np.ndarray, np.ndarray] | None:
    """A chord-Newton iteration on the reference's own return map (:func:`return_map`) from a
    near-recurrent state x, with the Jacobian J of the first step: the fixed point x* and the eigenvalues
    of J (the multipliers, to about the distance of x from x*) once ‖Φ(x*) − x*‖∞ ≤ tol‖x*‖∞ (or, after
    max_iter steps, the best iterate if within ``accept``: the integration's own noise), else None (no
    convergence, or the switch sequence changed)."""
    Z = surface_basis(C)
    best, J = None, None
    try:
        for _ in range(max_iter):
            F, J_new = return_map(A, B, C, el, x, label, labels, period, h=1e-5 if J is None else None)
            J = J if J_new is None else J_new
            gap = float(np.max(np.abs(F))) / float(np.max(np.abs(x)))
            if best is None or gap < best[0]:
                best = (gap, x)
            if gap <= tol:
                break
            x = x + Z @ np.linalg.solve(J - np.eye(J.shape[0]), -F)
    except (AssertionError, np.linalg.LinAlgError):
        pass
    if best is None or best[0] > accept:
        return None
    return best[1], np.linalg.eigvals(J)


def cycle_through(A, B, C, el: Element, x, label: tuple[int, int], switches: int, multipliers: np.ndarray,
                  period_guess: float, settled_at: float = 0.0) -> Cycle:
    """The cycle through the state x just after a switch ``label``, followed by the reference."""
    run = follow(A, B, C, el, x, label[1], switches, 10 * period_guess)
    labels = (label,) + tuple((c.came_from, c.went_to) for c in run.crossings[:-1])
    states = np.array([x] + [c.x for c in run.crossings[:-1]])
    return Cycle(run.crossings[-1].t, labels, states, multipliers, settled_at)


def recur(A, B, C, el: Element, x0, region: int, t_end: float, tol: float = 1e-7, max_events: int = 6000,
          attempts: int = 6) -> tuple[Cycle | None, Run]:
    """Simulate until the motion recurs to ``tol`` (:class:`_FirstReturn`), then solve for the cycle
    exactly with Newton on the reference's return map (:func:`refine`). A stable fixed point (every
    multiplier of the reference's return map inside the unit circle) within tol of the motion, whose
    perturbed motions keep its switch sequence, is the cycle settled onto: the motion converges to
    it. An unstable one (the motion passing near a saddle cycle), or no convergence, is set aside and
    the simulation goes on (at most ``attempts`` times). Returns (the cycle or None, the run)."""
    rule = _FirstReturn(tol)
    run, x, t = Run(), np.asarray(x0, dtype=float), 0.0
    while attempts > 0:
        attempts -= 1
        run = simulate(A, B, C, el, x, region, t_end, max_events=max_events, stop=rule, t0=t, run=run)
        x, region, t = run.final_state, run.final_region, run.final_time
        if rule.period is None:
            return None, run
        P, rule.period = rule.period, None
        cs = run.crossings
        window = cs[-P:]
        period = cs[-1].t - cs[-1 - P].t
        # a section out of a region off the surfaces: every cycle has one (sliding alone does not close)
        k = next((m for m, c in enumerate(window) if el.sliding(c.came_from) is None), None)
        if k is None or period <= 1e-9 * max(1.0, cs[-1].t):
            rule.quiet_until = len(cs) + 4 * P
            continue  # switching in zero time: chattering at a point of the surface, not a cycle
        section = window[k]
        label = (section.came_from, section.went_to)
        labels = tuple((c.came_from, c.went_to) for c in window[k + 1:] + window[:k + 1])
        fixed = refine(A, B, C, el, section.x, label, labels, period)
        if fixed is not None and np.max(np.abs(fixed[1]), initial=0.0) < 1.0:
            return cycle_through(A, B, C, el, fixed[0], label, P, fixed[1], period, settled_at=t), run
        rule.quiet_until = len(cs) + 4 * P  # a saddle passed near, or no fixed point: go on
    return None, run


def periodic(A, B, C, el: Element, x, region: int, period: float, switches: int) -> tuple[float, float, tuple]:
    """The reference followed from (x, region) over ``switches`` switches: (time taken, ‖x_end − x‖∞
    relative to ‖x‖∞, the labels seen) — a cycle of the given period and switch count closes."""
    run = follow(A, B, C, el, x, region, switches, 10 * period)
    if not run.crossings:
        return np.inf, np.inf, ()
    gap = float(np.max(np.abs(run.crossings[-1].x - x))) / float(np.max(np.abs(x)))
    return run.crossings[-1].t, gap, tuple((c.came_from, c.went_to) for c in run.crossings)


# ---------------------------------------------------------------------- rest points
def equilibrium_of(A, B, C, el: Element, region: int) -> tuple[np.ndarray | None, bool]:
    """The rest point of ``region``'s field and whether it attracts within the region's dynamics: off the
    surfaces x* = −M⁻¹v (Re λ(M) < 0); in sliding on breakpoint b the point with M x = 0, C x = c_b
    (the n − 1 eigenvalues of M other than the 0 of the direction across the surface). None where
    there is no unique rest point, or where x* lies outside the region (sliding: where the surface does
    not attract)."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    M, v = field_of(A, B, C, el, region)
    b = el.sliding(region)
    try:
        if b is None:
            x = np.linalg.solve(M, -v)
            ev = np.linalg.eigvals(M)
            if el.region_of(float(C @ x)) != region and el.kind == "pwl":
                return None, False
        else:
            K = np.vstack([M, C[None, :]])
            x, *_ = np.linalg.lstsq(K, np.concatenate([np.zeros(len(v)), [el.breakpoints[b]]]), rcond=None)
            if np.max(np.abs(K @ x - np.concatenate([np.zeros(len(v)), [el.breakpoints[b]]]))) > 1e-9 * (1 + np.max(np.abs(x))):
                return None, False
            s_minus, s_plus = _sigmas(A, B, C, el, b, x)
            if not s_minus > 0 > s_plus:
                return None, False
            ev = np.linalg.eigvals(M)
            ev = np.delete(ev, np.argmin(np.abs(ev)))
    except np.linalg.LinAlgError:
        return None, False
    return x, bool(np.max(ev.real) < 0)


def at_rest(A, B, C, el: Element, run: Run, scale: float, tol: float = 1e-6) -> np.ndarray | None:
    """The rest point the run ends at: the equilibrium of its final region, when within tol·scale of the
    final state; None otherwise."""
    x, _ = equilibrium_of(A, B, C, el, run.final_region)
    if x is None or np.max(np.abs(run.final_state - x)) > tol * scale:
        return None
    return x
