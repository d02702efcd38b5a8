"""What the motion from one start does: a cycle reached, rest, unbounded growth, or bounded aperiodic motion.

:func:`survey` simulates from (x0, mode) and watches the crossings c_i (label ℓ_i = (mode, event,
target), state after the event a_i). A cycle is recognised by *first return*: for the newest crossing
i, the nearest earlier crossing j with ℓ_j = ℓ_i and ‖a_i − a_j‖∞ ≤ rtol·s (s the size of the
motion) gives the candidate period P = i − j, accepted when the P crossings before i recur too,
‖a_{i−k} − a_{j−k}‖∞ ≤ rtol·s for k < P. There is no cap on P: a cycle of hundreds of events is found
as soon as it has been traversed twice.

When no cycle is reached by ``t_max``, the diagnosis says only what was seen:

- *unbounded*: ‖x‖∞ passed :data:`ESCAPE` times the model's own scale (its start, the equilibria of
  its affine modes, the distance of its guards from the origin);
- *equilibrium*: no event in the second half of the run and the field vanishes at the end, or the
  states at the events contract onto a point;
- *centre*: a single affine mode with eigenvalues on the imaginary axis and no events;
- *aperiodic*: bounded, events going on, no recurrence. The largest Lyapunov exponent of the event
  map x ↦ g(φ(x, τ(x))), whose Jacobian is G_x (I − f hₓ/(hₓ f)) Φ, is estimated over the second half
  with a ±2σ band from blocks: λ > 0 beyond it is chaos; λ ≈ 0 quasi-periodic or a long period;
- *undecided*: none of these holds by ``t_max`` (slow approach, slow growth).

Every message speaks of *this start*: one simulation cannot show that no cycle exists.
Near-recurrences of the transient (the pairs with smallest ‖a_i − a_j‖ / s) are kept as ``seeds``:
guesses for the shooting of cycles that the motion passes near but does not settle on (unstable
and saddle cycles), used by :func:`orbits.census`.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from .errors import NoCycleFound, ZenoError
from .functions import functions_of
from .guess import Guess, default_horizon
from .signature import Signature
from .simulate import Crossing, Stepper, simulate_from
from .system import HybridSystem

ESCAPE = 1e6
"""A motion is called unbounded when ‖x‖∞ passes this multiple of the model's scale; far above any transient
overshoot of the bundled and test models (the largest measured, the relay loops from a start at rest, is ×30)."""
EXTENT_FLOOR = 1e-8
"""A candidate cycle whose motion spans less than this fraction of its distance from the origin is a contraction
onto a point (or rest), not a cycle: the recurrence is measured against the motion's own extent."""
SEED_WINDOW = 512
"""Crossings at the start of a run searched for near-recurrences (seeds); an unstable cycle is passed near early."""
SEED_TOL = 0.3
"""Largest relative distance ‖a_i − a_j‖ / s of a near-recurrence kept as a seed."""
KINDS = ("cycle", "equilibrium", "unbounded", "aperiodic", "centre", "undecided")
CENSUS_HINT = "orbits.census searches many starts, forward and in reverse time, for cycles stable and unstable"
"""Appended to every NoCycleFound about one start: one start cannot show that no cycle exists."""


@dataclass(frozen=True)
class Motion:
    """The outcome of :func:`survey` for one start.

    ``kind`` is one of :data:`KINDS`; ``message`` says what the motion from this start did; ``guess``
    is the cycle reached (kind ``"cycle"``); ``state``, ``mode`` and ``t`` where the run ended;
    ``lyapunov`` = (λ, 2σ) per unit time for aperiodic motion; ``seeds`` the near-recurrences.
    """

    kind: str
    message: str
    guess: Guess | None
    state: np.ndarray
    mode: str
    t: float
    events: int
    lyapunov: tuple[float, float] | None = None
    seeds: tuple[Guess, ...] = ()
    limit: np.ndarray | None = None
    """For kind ``"equilibrium"``: the rest point reached, or the point the events contract onto."""
    limit_mode: str | None = None


def settle(system: HybridSystem, x0, mode: str, p: np.ndarray, *, t_max: float | None = None,
           rtol: float = 1e-7, max_events: int = 20_000) -> Guess:
    """Simulate from (x0, mode) until the motion repeats (see :func:`survey`); return the cycle as a guess.

    Raises
    ------
    NoCycleFound
        When the motion from this start reaches no cycle by ``t_max``; ``status`` is the kind of
        :class:`Motion` (``"equilibrium"``, ``"unbounded"``, ``"aperiodic"``, ``"centre"``,
        ``"undecided"``) and ``details`` carry ``t``, ``events`` and, for aperiodic motion, ``lyapunov``.
    """
    motion = survey(system, x0, mode, p, t_max=t_max, rtol=rtol, max_events=max_events, seeds=False)
    if motion.guess is not None:
        return motion.guess
    raise NoCycleFound(f"{motion.message}; {CENSUS_HINT}", status=motion.kind,
                       details={"t": motion.t, "events": motion.events, "lyapunov": motion.lyapunov})


def survey(system: HybridSystem, x0, mode: str, p: np.ndarray, *, t_max: float | None = None, rtol: float = 1e-7,
           max_events: int = 20_000, seeds: bool = True) -> Motion:
    """Simulate from (x0, mode) and say what the motion does (see the module docstring).

    Parameters
    ----------
    system, x0, mode, p
        the system, the start state (n,), its mode and the parameter vector.
    t_max
        horizon; default :func:`orbits.guess.default_horizon`.
    rtol
        relative tolerance of the first-return test.
    max_events
        the run stops (undecided or aperiodic) after this many events.
    seeds
        whether to collect near-recurrences of the transient.

    Returns
    -------
    Motion
    """
    x = system.state_vector(x0)
    system.mode(mode)
    probe = Stepper(system, p)
    scale = model_scale(probe, x)
    stepper = Stepper(system, p, bound=ESCAPE * scale)
    t_max = float(t_max) if t_max is not None else default_horizon(stepper)
    chunk = min(t_max, 25.0 / stepper.rate)  # grows 1.5× per chunk: cheap checks early, few late
    watch = _Returns(rtol)
    t, escaped = 0.0, False
    peaks: list[tuple[float, float]] = []  # (end time, ‖x‖∞ over the chunk): the size of the motion, not of its events
    standing = _Standing(scale)
    while t < t_max and len(watch.crossings) <= max_events:
        try:
            sim = simulate_from(stepper, x, mode, min(chunk, t_max - t), max_events=max_events, t0=t, until=standing)
        except ZenoError as exc:
            if exc.state is None or not at_rest(stepper, exc.state, exc.mode, scale):
                raise
            return Motion("equilibrium", f"the motion from this start comes to rest at x = {_short(exc.state)} on a "
                          f"switching surface (mode {exc.mode!r}; its events chatter there with |f| ≈ 0)", None, exc.state,
                          exc.mode, t, len(watch.crossings), limit=exc.state, limit_mode=exc.mode)
        chunk *= 1.5
        t, x, mode, escaped = sim.final_time, sim.final_state, sim.final_mode, sim.escaped
        peaks.append((t, float(np.max(np.abs(sim.x)))))
        period = watch.extend(sim)
        if standing.still:
            return Motion("equilibrium", f"the motion from this start comes to rest at x = {_short(x)}: its last "
                          f"{STILL_EVENTS} events (at t ≈ {t:.6g}, in modes {sorted({c.mode for c in sim.crossings[-8:]})}) "
                          "chatter on a switching surface without moving", None, x, mode, t, len(watch.crossings),
                          limit=x, limit_mode=mode)
        if not sim.crossings and at_rest(stepper, x, mode, scale):
            break
        if period:
            guess = _guess_from(watch.crossings, period)
            return Motion("cycle", f"the motion from this start settles onto a cycle of {period} segments",
                          guess, x, mode, t, len(watch.crossings), seeds=watch.seeds() if seeds else ())
        if escaped:
            break
    peak = max((m for end, m in peaks if end > t / 2), default=float(np.max(np.abs(x))))
    kind, message, lyap, limit = _diagnose(stepper, watch.crossings, x, mode, t, scale, escaped, peak)
    return Motion(kind, message, None, x, mode, t, len(watch.crossings), lyap, watch.seeds() if seeds else (),
                  limit[0] if limit else None, limit[1] if limit else None)


def model_scale(stepper: Stepper, x0: np.ndarray) -> float:
    """The size against which growth is judged: max of ‖x0‖∞, the equilibria −A⁻¹b of the affine
    modes and the distances |h(0)| / ‖∇h(0)‖ of the guards from the origin (a positive floor when all vanish)."""
    system, p = stepper.system, stepper.p
    sizes = [float(np.max(np.abs(x0)))]
    fns = functions_of(system)
    for name, mode in system.modes.items():
        if mode.affine:
            A, b = fns.affine_parts(name)(p)
            try:
                sizes.append(float(np.max(np.abs(np.linalg.solve(A, b)), initial=0.0)))
            except np.linalg.LinAlgError:
                pass
    if system.events:
        h, h_x = fns.event_geometry()(np.zeros(system.n), p)
        for hk, gk in zip(np.atleast_1d(h), np.atleast_2d(h_x)):
            norm = float(np.max(np.abs(gk)))
            if norm > 0:
                sizes.append(abs(float(hk)) / norm)
    finite = [s for s in sizes if np.isfinite(s)]
    return max(max(finite, default=0.0), np.finfo(float).tiny ** 0.5)


STILL_EVENTS = 64
"""Events whose states all agree to 1e-9 of the model's scale: the motion stands still, chattering at rest."""


class _Standing:
    """``until`` callback of the simulation: True once the last :data:`STILL_EVENTS` events leave the state
    where it was (to 1e-9 of the scale), so a run does not chatter at a rest point until its event budget."""

    def __init__(self, scale: float):
        self.scale = scale
        self.states: list[np.ndarray] = []
        self.still = False

    def __call__(self, c: Crossing) -> bool:
        self.states.append(c.state_after)
        if len(self.states) < STILL_EVENTS or len(self.states) % 16:
            return False
        R = np.array(self.states[-STILL_EVENTS:])
        del self.states[:-STILL_EVENTS]
        self.still = bool(np.max(np.ptp(R, axis=0)) <= 1e-9 * max(self.scale, float(np.max(np.abs(R)))))
        return self.still


# ---------------------------------------------------------------------- first returns
class _Returns:
    """The crossings so far, indexed by label, with the first-return test and the seeds."""

    def __init__(self, rtol: float):
        self.rtol = rtol
        self.crossings: list[Crossing] = []
        self.by_label: dict[tuple[str, str, str], list[int]] = defaultdict(list)
        self.lows: list[np.ndarray] = []   # per crossing: the componentwise min and max of the motion since the
        self.highs: list[np.ndarray] = []  # previous crossing, so that a window's extent is the motion's own size

    def extend(self, sim) -> int | None:
        """Add the crossings of a :class:`~orbits.simulate.Simulation` chunk; the period P of a first return at
        the newest crossing, or None."""
        t, X = sim.t, sim.x
        for c in sim.crossings:
            start = self.crossings[-1].t if self.crossings else t[0]
            lo, hi = np.searchsorted(t, start, "left"), np.searchsorted(t, c.t, "right")
            part = np.vstack([X[lo:hi], c.state[None, :], c.state_after[None, :]])
            self.lows.append(part.min(axis=0))
            self.highs.append(part.max(axis=0))
            self.by_label[_label(c)].append(len(self.crossings))
            self.crossings.append(c)
        if not self.crossings:
            return None
        i = len(self.crossings) - 1
        earlier = self.by_label[_label(self.crossings[i])][:-1]
        if not earlier:
            return None
        after = np.array([self.crossings[j].state_after for j in earlier])
        now = self.crossings[i].state_after
        sizes = np.maximum(np.max(np.abs(after), axis=1), float(np.max(np.abs(now))))
        close = np.flatnonzero(np.max(np.abs(after - now), axis=1) <= self.rtol * sizes)
        for j in (earlier[k] for k in close[::-1]):
            P = i - j
            if j - P + 1 >= 0 and self._recurs(i, j, P):
                return P
        return None

    def _recurs(self, i: int, j: int, P: int) -> bool:
        a = self.crossings[i - P + 1:i + 1]
        b = self.crossings[j - P + 1:j + 1]
        if any(_label(u) != _label(v) for u, v in zip(a, b)):
            return False
        A = np.array([u.state_after for u in a])
        B = np.array([v.state_after for v in b])
        extent = float(np.max(np.max(self.highs[i - P + 1:i + 1], axis=0) - np.min(self.lows[i - P + 1:i + 1], axis=0)))
        size = max(float(np.max(np.abs(A))), float(np.max(np.abs(B))))
        if extent <= EXTENT_FLOOR * size or extent == 0.0:  # contracting onto a point, or at rest: no cycle
            return False
        return bool(np.max(np.abs(A - B)) <= self.rtol * extent)

    def seeds(self, most: int = 3) -> tuple[Guess, ...]:
        """Guesses from the closest near-recurrences among the first :data:`SEED_WINDOW` crossings, one per lag."""
        C = self.crossings[:SEED_WINDOW]
        if len(C) < 2:
            return ()
        states = np.array([c.state_after for c in C])
        size = max(float(np.max(np.abs(states))), np.finfo(float).tiny)
        best: dict[int, tuple[float, int]] = {}
        for idx in self.by_label.values():
            idx = np.array([k for k in idx if k < len(C)], dtype=int)
            if idx.size < 2:
                continue
            u, v = np.tril_indices(idx.size, -1)
            d = np.max(np.abs(states[idx[u]] - states[idx[v]]), axis=1) / size
            keep = d <= SEED_TOL
            for lag, dist, end in zip(idx[u][keep] - idx[v][keep], d[keep], idx[u][keep]):
                if lag not in best or dist < best[lag][0]:
                    best[int(lag)] = (float(dist), int(end))
        ranked = sorted(best.items(), key=lambda kv: kv[1][0])[:most]
        return tuple(_guess_from(C[:end + 1], lag) for lag, (_, end) in ranked)


def _label(c: Crossing) -> tuple[str, str, str]:
    return (c.mode, c.event, c.to)


def _guess_from(crossings: list[Crossing], P: int) -> Guess:
    last = crossings[-(P + 1):]
    sig = Signature([(last[k].to, last[k + 1].event) for k in range(P)])
    states = np.array([last[k].state_after for k in range(P)])
    durations = np.array([last[k + 1].t - last[k].t for k in range(P)])
    return Guess(sig, states, durations)


# ---------------------------------------------------------------------- diagnosis
def _diagnose(stepper: Stepper, crossings: list[Crossing], x: np.ndarray, mode: str, t: float, scale: float,
              escaped: bool, peak: float) -> tuple[str, str, tuple[float, float] | None, tuple | None]:
    """(kind, message, Lyapunov estimate, (limit point, its mode)) of a run that reached no cycle; ``peak`` is ‖x‖∞
    over its later part."""
    here = f"in mode {mode!r} at x = {_short(x)}"
    if escaped:
        return ("unbounded", f"the motion from this start is unbounded: ‖x‖∞ passed {ESCAPE:.0e} × the model's scale "
                f"({scale:.3g}) at t = {t:.6g}, {here}", None, None)
    speed = float(np.linalg.norm(stepper.fns.rhs(mode)(x, stepper.p)[0]))
    last = crossings[-1].t if crossings else 0.0
    if at_rest(stepper, x, mode, scale):
        return ("equilibrium", f"the motion from this start comes to rest {here} (|f| = {speed:.1e} at t = {t:.6g}; "
                f"no event after t = {last:.6g})", None, (x, mode))
    recent = [c for c in crossings if c.t > t / 2]
    if len(recent) < 2:
        omega = _linear_centre(stepper, mode)
        if omega is not None:
            return ("centre", f"the motion from this start circles in mode {mode!r} without events: its eigenvalues "
                    f"±{omega:.6g}i lie on the imaginary axis, a linear centre — a continuum of cycles of period "
                    f"{2 * np.pi / omega:.6g}, none isolated", None, None)
        return ("undecided", f"by t = {t:.6g} the motion from this start stays {here} without events, neither at rest "
                f"(|f| = {speed:.3g}) nor past {ESCAPE:.0e} × the model's scale; raise t_max to decide", None, None)
    states = np.array([c.state_after for c in recent])
    half = len(states) // 2
    spread_early = float(np.max(np.ptp(states[:half], axis=0))) if half else 0.0
    spread_late = float(np.max(np.ptp(states[half:], axis=0)))
    size = float(np.max(np.abs(states)))
    if spread_late <= 1e-7 * max(size, scale) or (spread_early > 0 and spread_late < 0.5 * spread_early):
        limit = _short(states[-1])
        return ("equilibrium", f"the motion from this start converges towards x ≈ {limit}: the states at its events "
                f"contract (spread {spread_early:.3g} → {spread_late:.3g} over the second half of t ≤ {t:.6g}), through "
                "ever smaller cycles or a Zeno accumulation", None, (recent[-1].state_after, recent[-1].to))
    if spread_early > 0 and spread_late > 2 * spread_early:
        return ("undecided", f"by t = {t:.6g} the motion from this start is still growing (spread of its event states "
                f"{spread_early:.3g} → {spread_late:.3g}, ‖x‖∞ up to {peak:.3g}) but stays below {ESCAPE:.0e} × the model's "
                "scale; raise t_max to see whether it is unbounded", None, None)
    lam, band = event_lyapunov(stepper, recent)
    if lam - band > 0:
        verdict = "chaotic: a positive exponent beyond its 2σ band"
    elif lam + band < 0:
        return ("undecided", f"by t = {t:.6g} the motion from this start is bounded (largest ‖x‖∞ sampled over the "
                f"second half: {peak:.4g}) and still contracting (largest Lyapunov exponent of its event map "
                f"{lam:.4g} ± {band:.2g} per time unit): a cycle or equilibrium may be reached later; raise t_max",
                (lam, band), None)
    else:
        verdict = "no positive exponent detected (quasi-periodic motion, a long period or a long transient)"
    return ("aperiodic", f"the motion from this start stays bounded (largest ‖x‖∞ sampled over t ∈ [{t / 2:.6g}, "
            f"{t:.6g}]: {peak:.4g}) "
            f"and does not repeat within t = "
            f"{t:.6g} ({len(crossings)} events, none recurring to rtol); the largest Lyapunov exponent of its event map "
            f"is {lam:.4g} ± {band:.2g} per time unit over {len(recent)} events: {verdict}", (lam, band), None)


def event_lyapunov(stepper: Stepper, crossings: list[Crossing], blocks: int = 8) -> tuple[float, float]:
    """Largest Lyapunov exponent (per unit time) of the event map along consecutive ``crossings``, and a 2σ band.

    The tangent vector v is carried through each segment by J = G_x (I − f hₓ/(hₓ f)) Φ (Φ the flow's
    state Jacobian, f the field and hₓ the guard gradient at the event, G_x the reset's Jacobian) and
    renormalised; λ = Σ log‖J v‖ / Σ τ, the band 2σ/√B from B blocks.
    """
    system, fns, p = stepper.system, stepper.fns, stepper.p
    rng = np.random.default_rng(7)
    v = rng.standard_normal(system.n)
    v /= np.linalg.norm(v)
    logs, taus = [], []
    for prev, c in zip(crossings[:-1], crossings[1:]):
        tau = c.t - prev.t
        _, Phi, f = fns.flow_numeric(prev.to)(prev.state_after, tau, p)
        tr = fns.transition_index[(c.mode, c.event, c.to)]
        _, G_x, _, h_x, _ = (np.array(a, dtype=float) for a in fns.jump(tr)(c.state, p))
        h_x = h_x.reshape(-1)
        rate = float(h_x @ f)
        P = np.eye(system.n) - np.outer(f, h_x) / rate if rate != 0 else np.eye(system.n)
        w = G_x @ P @ (Phi @ v)
        norm = float(np.linalg.norm(w))
        if not np.isfinite(norm) or norm == 0.0:
            break
        logs.append(np.log(norm))
        taus.append(tau)
        v = w / norm
    if not taus or sum(taus) <= 0:
        return 0.0, np.inf
    logs, taus = np.array(logs), np.array(taus)
    lam = float(logs.sum() / taus.sum())
    parts = [(lg.sum() / tt.sum()) for lg, tt in zip(np.array_split(logs, blocks), np.array_split(taus, blocks))
             if tt.size and tt.sum() > 0]
    band = 2 * float(np.std(parts)) / float(np.sqrt(len(parts))) if len(parts) > 1 else float("inf")
    return lam, band


def at_rest(stepper: Stepper, x: np.ndarray, mode: str, scale: float, tol: float = 1e-8) -> bool:
    """|f(x)| ≤ tol ρ max(|x|, scale): the field vanishes (to rounding, by default) on the model's own scales."""
    speed = float(np.linalg.norm(stepper.fns.rhs(mode)(x, stepper.p)[0]))
    return speed <= tol * stepper.rate * max(float(np.linalg.norm(x)), scale)


def _linear_centre(stepper: Stepper, mode: str) -> float | None:
    """ω when affine ``mode`` has eigenvalues ±iω only on the imaginary axis (a linear centre), else None."""
    if not stepper.system.mode(mode).affine:
        return None
    A, _ = stepper.fns.affine_parts(mode)(stepper.p)
    ev = np.linalg.eigvals(A)
    rho = float(np.max(np.abs(ev), initial=0.0))
    if rho == 0 or np.max(np.abs(ev.real)) > 1e-10 * rho:
        return None
    return float(np.max(np.abs(ev.imag)))


def _short(x: np.ndarray) -> str:
    return "[" + ", ".join(f"{v:.6g}" for v in np.asarray(x, dtype=float)) + "]"
