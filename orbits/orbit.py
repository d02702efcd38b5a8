"""`Orbit`: a solved, verified periodic orbit and what follows from it.

An orbit is a signature [(m_k, e_k)], segment start states x_k and durations T_k with
x_{k+1} = g_k(φ_{m_k}(x_k, T_k)) and h_{e_k}(φ_{m_k}(x_k, T_k)) = 0, at parameters p. Its period is
Σ T_k; its monodromy matrix M = S_N Φ_N ⋯ S_1 Φ_1 (see :mod:`orbits.floquet`); its multipliers are
the non-trivial eigenvalues of M (those of the return map), and it is stable when all of them lie
strictly inside the unit circle.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .errors import ModelError
from .floquet import monodromy, nontrivial_multipliers
from .functions import functions_of
from .signature import Signature, transitions_of
from .simulate import Stepper
from .system import HybridSystem

SAME_TOL = 1e-6
"""Two orbits with the same signature (up to rotation) are one when states and durations agree to this, relative."""


def relatively_close(u: np.ndarray, v: np.ndarray, tol: float = SAME_TOL, difference: np.ndarray | None = None) -> bool:
    """max |u − v| ≤ tol × the larger of max |u|, max |v| (``difference``: u − v when it is not plain)."""
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    size = max(float(np.max(np.abs(u), initial=0.0)), float(np.max(np.abs(v), initial=0.0)), np.finfo(float).tiny)
    d = u - v if difference is None else difference
    return bool(np.max(np.abs(d), initial=0.0) <= tol * size)


def states_close(orbit, u: np.ndarray, v: np.ndarray, tol: float = SAME_TOL) -> bool:
    """:func:`relatively_close` for states of ``orbit``'s system (an Orbit, or a Guess without one): a forced
    system's phases compared modulo T_f."""
    forcing = getattr(orbit, "system", None) and orbit.system.forcing
    if not forcing:
        return relatively_close(u, v, tol)
    u, v = np.asarray(u, dtype=float), np.asarray(v, dtype=float)
    return relatively_close(u, v, tol, forcing.difference(u, v, orbit.p)) if u.size else True


class Orbit:
    """A periodic orbit of ``system`` (see the module docstring).

    Attributes: ``signature``, ``states`` (N, n) segment start states, ``durations`` (N,),
    ``params`` ({name: value}), ``residual`` (the relative max-norm of the shooting equations at the orbit: each
    row over its natural scale, :class:`orbits.shooting.Scales`, so 1e-12 means twelve digits in any units).
    """

    def __init__(self, system: HybridSystem, signature: Signature, states: np.ndarray, durations: np.ndarray,
                 p: np.ndarray, residual: float, arcs: list[np.ndarray] | None = None):
        self.system = system
        self.signature = signature
        self.transitions = transitions_of(system, signature)
        self.p = np.array(p, dtype=float)
        forcing = system.forcing
        # a forced system's phase is an angle: every segment start shown with its phase in [0, T_f)
        self.states = np.array(states, dtype=float) if forcing is None else forcing.wrapped(states, self.p)
        self.durations = np.array(durations, dtype=float)
        self.residual = float(residual)
        self.arcs = [x[None, :] for x in self.states] if arcs is None else \
            arcs if forcing is None else [forcing.wrapped(a, self.p) for a in arcs]
        """Sub-arc start states of each segment (one row per sub-arc; the first is the segment's start)."""

    @property
    def params(self) -> dict[str, float]:
        return self.system.param_dict(self.p)

    @property
    def period(self) -> float:
        return float(np.sum(self.durations))

    @property
    def start_times(self) -> np.ndarray:
        """The time at which each segment starts, from 0."""
        return np.concatenate([[0.0], np.cumsum(self.durations)[:-1]])

    def rotated(self, k: int) -> Orbit:
        """The same orbit with segment k as its first (``signature.offset`` finds k for another orbit)."""
        k %= len(self.signature)
        order = np.roll(np.arange(len(self.signature)), -k)
        return Orbit(self.system, self.signature.rotated(k), self.states[order], self.durations[order], self.p,
                     self.residual, [self.arcs[j] for j in order])

    def primitive(self) -> Orbit:
        """The orbit traversed once: a solution that repeats its first d segments N/d times, to
        :data:`SAME_TOL`, is cut to them (a slowly alternating approach can make a simulation recur first
        after two turns of a cycle)."""
        N = len(self.signature)
        for d in range(1, N):
            if N % d == 0 and self.signature.rotated(d) == self.signature and \
                    states_close(self, self.states[d:], self.states[:-d]) and \
                    relatively_close(self.durations[d:], self.durations[:-d]):
                return Orbit(self.system, Signature(self.signature[:d]), self.states[:d], self.durations[:d], self.p,
                             self.residual, self.arcs[:d])
        return self

    # ------------------------------------------------------------------ stability
    @cached_property
    def _segment_blocks(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(y_k, Φ_k, f(y_k)) per segment, Φ_k the product over its sub-arcs, each flowed from its own start."""
        fns = functions_of(self.system)
        blocks = []
        for seg, arcs, T in zip(self.signature, self.arcs, self.durations):
            flow, Phi = fns.flow_numeric(seg.mode), np.eye(self.system.n)
            for x in arcs:
                y, Phi_i, fy = flow(x, T / len(arcs), self.p)
                Phi = Phi_i @ Phi
            blocks.append((y, Phi, fy))
        return blocks

    @property
    def end_states(self) -> np.ndarray:
        """y_k = φ_{m_k}(x_k, T_k): the state at the end of each segment, before its reset."""
        return np.array([b[0] for b in self._segment_blocks])

    @cached_property
    def saltations(self) -> list[np.ndarray]:
        """The saltation matrix S_k at the end of each segment."""
        fns = functions_of(self.system)
        return [fns.saltation(tr)(y, self.p)[0] for tr, y in zip(self.transitions, self.end_states)]

    @cached_property
    def monodromy(self) -> np.ndarray:
        """M = S_N Φ_N ⋯ S_1 Φ_1, the linearised map of a perturbation of x_1 over one period."""
        return monodromy([b[1] for b in self._segment_blocks], self.saltations)

    @cached_property
    def _multipliers(self) -> tuple[np.ndarray, float]:
        f1 = functions_of(self.system).rhs(self.signature[0].mode)(self.states[0], self.p)[0]
        return nontrivial_multipliers(self.monodromy, f1)

    @property
    def multipliers(self) -> np.ndarray:
        """The n − 1 non-trivial Floquet multipliers (the return map's), by decreasing modulus."""
        return self._multipliers[0]

    @property
    def trivial_defect(self) -> float:
        """|M q − q| for q = f(x_1)/|f(x_1)|: how exactly the trivial multiplier 1 holds."""
        return self._multipliers[1]

    @property
    def monodromy_eigenvalues(self) -> np.ndarray:
        """All n eigenvalues of M (the trivial 1 included)."""
        return np.linalg.eigvals(self.monodromy)

    @property
    def is_stable(self) -> bool:
        """True when every non-trivial multiplier has modulus < 1."""
        return bool(np.all(np.abs(self.multipliers) < 1.0))

    # ------------------------------------------------------------------ evaluation
    def __call__(self, t) -> np.ndarray:
        """The state at time(s) t (taken modulo the period; t = 0 is the start of segment 1)."""
        t = np.asarray(t, dtype=float)
        return self._at(np.mod(t.reshape(-1), self.period)).reshape(t.shape + (self.system.n,))

    def sample(self, n: int = 200) -> tuple[np.ndarray, np.ndarray]:
        """(t, x): n equally spaced times over one period [0, T] and the states there (exact flows)."""
        t = np.linspace(0.0, self.period, int(n))
        return t, self._at(t)

    def strobe(self) -> tuple[np.ndarray, np.ndarray]:
        """(t, x): the times in [0, period) where the phase of a forced system passes a clock instant
        (θ ≡ 0 mod T_f) and the states there, with θ = 0: the orbit's points on the stroboscopic
        section, in time order (one per forcing period the orbit spans).

        Raises
        ------
        ModelError
            the system has no forcing period.
        """
        if self.system.forcing is None:
            raise ModelError(f"system {self.system.name!r} has no forcing period: there is no stroboscopic section")
        i, T_f = self.system.forcing.index, self.system.forcing.at(self.p)
        times = []
        for start, theta, T in zip(self.start_times, self.states[:, i], self.durations):
            # θ runs from θ_k at rate 1 over the segment: the section at θ = j T_f, j T_f ∈ [θ_k, θ_k + T)
            j = np.arange(np.ceil(theta / T_f - 1e-12), np.ceil((theta + T) / T_f - 1e-12))
            times += list(start + j * T_f - theta)
        t = np.sort(np.clip(np.array(times, dtype=float), 0.0, self.period))
        x = self._at(t)
        x[:, i] = 0.0
        return t, x

    def _at(self, t: np.ndarray) -> np.ndarray:
        """States at times t in [0, period], flowed from the start of the sub-arc each lies in."""
        stepper = Stepper(self.system, self.p)
        starts = self.start_times
        k = np.clip(np.searchsorted(starts, t, side="right") - 1, 0, len(starts) - 1)
        out = np.empty((t.size, self.system.n))
        for seg_index in np.unique(k):
            arcs, T = self.arcs[seg_index], self.durations[seg_index]
            tau = T / len(arcs)
            local = t - starts[seg_index]
            arc = np.clip((local / tau).astype(int) if tau > 0 else np.zeros(local.size, int), 0, len(arcs) - 1)
            for i in np.unique(arc[k == seg_index]):
                sel = (k == seg_index) & (arc == i)
                out[sel] = stepper.states_at(self.signature[seg_index].mode, arcs[i], local[sel] - i * tau)
        return out

    # ------------------------------------------------------------------ export
    def to_dict(self) -> dict:
        """A JSON-able summary: signature, parameters, period, durations, states, multipliers, stability."""
        mu = self.multipliers
        return {
            "system": self.system.name,
            "states_names": list(self.system.states.names),
            "signature": self.signature.as_list(),
            "params": self.params,
            "period": self.period,
            "durations": self.durations.tolist(),
            "states": self.states.tolist(),
            "residual": self.residual,
            "multipliers": [[float(m.real), float(m.imag)] for m in mu],
            "multiplier_moduli": np.abs(mu).tolist(),
            "stable": self.is_stable,
        }

    def _repr_html_(self) -> str:
        from .notebook import card, numbers
        from .plotting import axis_label

        names = self.system.states.names

        def draw(ax):
            t, X = self.sample(400)
            if len(names) >= 2:
                ax.plot(X[:, 0], X[:, 1], "k-", lw=1.2)
                ax.set_xlabel(axis_label(self.system, names[0]))
                ax.set_ylabel(axis_label(self.system, names[1]))
            else:
                ax.plot(t, X[:, 0], "k-", lw=1.2)
                unit = self.system.time_unit
                ax.set_xlabel(f"t [{unit}]" if unit else "t")
                ax.set_ylabel(axis_label(self.system, names[0]))

        return card(f"Orbit of {self.system.name}", [
            ("period", f"{self.period:.12g}"), ("signature", str(self.signature)),
            ("durations", numbers(self.durations, ".10g")), ("multipliers", numbers(self.multipliers)),
            ("|multipliers|", numbers(abs(m) for m in self.multipliers)), ("stable", "yes" if self.is_stable else "no"),
            ("residual", f"{self.residual:.1e}"), ("params", ", ".join(f"{k} = {v:g}" for k, v in self.params.items()))],
            draw)

    def __repr__(self) -> str:
        mu = ", ".join(f"{m.real:.6g}{m.imag:+.3g}j" if abs(m.imag) > 0 else f"{m.real:.6g}" for m in self.multipliers)
        return (f"Orbit(period={self.period:.12g}, signature={self.signature}, residual={self.residual:.1e}, "
                f"multipliers=[{mu}], stable={self.is_stable})")
