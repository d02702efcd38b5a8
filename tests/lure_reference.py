"""An independent simulator of Lur'e loops for the property tests: SciPy's DOP853 with terminal events,
restarted in the next region at each switch. It shares nothing with orbits but the plant matrices.

    ẋ = A x + B u,  y = C x,  u = −N(y)

with N piecewise linear (N = k_i + g_i y between breakpoints c_{i−1} < y < c_i) or a relay with
hysteresis (N = +d until y falls through −ε, −d until y rises through +ε).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

RTOL, ATOL = 1e-11, 1e-13
BLOW_UP = 1e8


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
        return len(self.breakpoints) + 1 if self.kind == "pwl" else 2

    def region_of(self, y: float) -> int:
        """pwl: the interval index of y; hysteresis: 1 (N = +d) unless y < −ε."""
        if self.kind == "pwl":
            return int(np.searchsorted(self.breakpoints, y))
        return 0 if y < -self.eps else 1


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


def field_of(A, B, C, el: Element, region: int) -> tuple[np.ndarray, np.ndarray]:
    """(M, v) with ẋ = M x + v in ``region``."""
    if el.kind == "pwl":
        g, k = el.gains[region], el.offsets[region]
        return A - g * np.outer(B, C), -B * k
    return A, -B * el.d if region == 1 else B * el.d


def borders(C, el: Element, region: int) -> list[tuple[float, int, int]]:
    """(level c, direction, next region) of the surfaces C x = c that end ``region``."""
    if el.kind == "pwl":
        out = []
        if region > 0:
            out.append((el.breakpoints[region - 1], -1, region - 1))
        if region < el.regions - 1:
            out.append((el.breakpoints[region], +1, region + 1))
        return out
    return [(-el.eps, -1, 0)] if region == 1 else [(el.eps, +1, 1)]


def _blow_up(_t, z) -> float:
    """Ends a run once |x| reaches BLOW_UP (a divergent loop)."""
    return float(np.max(np.abs(z))) - BLOW_UP


_blow_up.terminal = True


def simulate(A, B, C, el: Element, x0, region: int, t_end: float, max_events: int = 4000,
             stop=None) -> Run:
    """Region by region to ``t_end`` (or ``max_events`` switches, or until ``stop(run)`` is true, or
    until |x| reaches BLOW_UP)."""
    A, B, C = (np.asarray(m, dtype=float) for m in (A, B, C))
    run, t, x = Run(), 0.0, np.asarray(x0, dtype=float)
    while t < t_end and len(run.crossings) < max_events:
        M, v = field_of(A, B, C, el, region)
        ends = borders(C, el, region)
        events = []
        for level, direction, _ in ends:
            def h(_t, z, level=level):
                return C @ z - level
            h.terminal, h.direction = True, direction
            events.append(h)
        events.append(_blow_up)
        sol = solve_ivp(lambda _t, z, M=M, v=v: M @ z + v, (t, t_end), x, method="DOP853", rtol=RTOL, atol=ATOL, events=events)
        if sol.status == 1 and sol.t_events[-1].size:
            t, x = float(sol.t_events[-1][0]), sol.y_events[-1][0]
            break
        if sol.status == 1:
            k = next(i for i, te in enumerate(sol.t_events) if te.size)
            t, x = float(sol.t_events[k][0]), sol.y_events[k][0]
            run.crossings.append(Crossing(t, x, region, ends[k][2]))
            region = ends[k][2]
            if stop is not None and stop(run):
                break
        else:
            t, x = float(sol.t[-1]), sol.y[:, -1]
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
