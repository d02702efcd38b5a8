"""Time reversal of a hybrid system: repelling cycles attract backwards.

With τ = −t, a motion of ẋ = f_m(x, p) is a motion of dx/dτ = −f_m(x, p) run backwards. A
transition (m, e) → m' with reset g (the forward motion in m meets h_e = 0 at y, goes on in m' from
g(y)) becomes (m', ē) → m with reset g⁻¹: the reversed motion in m' meets the image surface
{x : h_e(g⁻¹(x)) = 0} and goes on in m from g⁻¹(x). For an identity reset the guard is h_e itself,
crossed in the opposite direction (−d_e); for an invertible affine reset g(x) = G x + c the guard is
h_e(G⁻¹(x − c)), taken in either direction. A condition c(y) ≥ 0 that selected the forward
transition selects the reversed one, evaluated at y = g⁻¹(x).

What cannot be reversed is left out and said: a reset that forgets a component (coming to rest,
G singular) has no inverse; a Filippov sliding mode attracts from both sides forward, so backwards
it repels and its solutions are not unique. Reversed motions that reach such a place end there (the
simulator finds no transition whose condition holds).

A cycle of the reversed system with signature [(m_k, ē_k)] traversed from a_k for τ_k is the
forward cycle [(m_k, e_{k−1})] traversed in the order k = N, …, 1 from b_k = φ⁻_{m_k}(a_k, τ_k), the
end of the reversed segment (:func:`forward_guess`).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import ModelError
from .guess import Guess
from .signature import Signature
from .simulate import Stepper
from .system import HybridSystem


@dataclass(frozen=True)
class Reversal:
    """How a reversed system relates to its forward one.

    ``forward_event[(mode, reversed_event)]`` is the forward event whose transition the reversed
    transition out of ``mode`` on ``reversed_event`` undoes; ``skipped`` lists, in words, what was left out.
    """

    forward_name: str
    forward_event: dict
    skipped: tuple[str, ...]


def reversed_system(system: HybridSystem) -> HybridSystem:
    """The time-reversed :class:`HybridSystem` of ``system`` (see the module docstring).

    Returns
    -------
    HybridSystem
        Same states, parameters and region declarations; attribute ``reversal`` (:class:`Reversal`).

    Raises
    ------
    ModelError
        When nothing at all can be reversed (every transition skipped).
    """
    rev = HybridSystem(system.states.names, system.defaults, name=f"{system.name}_reversed",
                       affine_flow=system.affine_flow, integrator=system.integrator,
                       integrator_steps=system.integrator_steps)
    old = ca.vertcat(system.x, system.p)
    new = ca.vertcat(rev.x, rev.p)

    def sub(expr):
        return None if expr is None else ca.substitute(expr, old, new)

    sliding = set(system.sliding_modes)
    skipped = [f"sliding mode {name!r} (it repels in reverse time, where solutions are not unique)" for name in sliding]
    for mode in system.modes.values():
        if mode.name not in sliding:
            rev.add_mode(mode.name, -sub(mode.rhs), region=None if mode.region is None else ca.vertsplit(sub(mode.region)))
    forward_event: dict[tuple[str, str], str] = {}
    for tr in system.transitions:
        if tr.mode in sliding or tr.to in sliding:
            continue
        event = system.event(tr.event)
        if tr.identity_reset:
            name, guard, direction, reset, cond = tr.event, sub(event.guard), -event.direction, None, sub(tr.condition)
        else:
            inverse = _affine_inverse(rev, sub(tr.reset))
            if inverse is None:
                skipped.append(f"transition ({tr.mode!r}, {tr.event!r}) → {tr.to!r}: its reset has no inverse")
                continue
            name = f"{tr.event}.inverse.{tr.mode}.{tr.to}"
            guard = ca.substitute(sub(event.guard), rev.x, inverse)
            direction, reset = 0, inverse
            cond = None if tr.condition is None else ca.substitute(sub(tr.condition), rev.x, inverse)
        if name not in rev.events:
            rev.add_event(name, guard, direction)
        try:
            rev.add_transition(tr.to, name, tr.mode, reset=reset, condition=cond)
        except ModelError as exc:
            skipped.append(f"transition ({tr.mode!r}, {tr.event!r}) → {tr.to!r}: {exc}")
            continue
        forward_event[(tr.to, name)] = tr.event
    if not rev.transitions and system.transitions:
        raise ModelError(f"no transition of system {system.name!r} can be reversed: " + "; ".join(skipped))
    rev.reversal = Reversal(system.name, forward_event, tuple(skipped))
    return rev


def _affine_inverse(rev: HybridSystem, g: ca.SX) -> ca.SX | None:
    """g⁻¹(x) for an affine reset g(x) = G x + c with G invertible at the default parameters, else None."""
    G = ca.jacobian(g, rev.x)
    if ca.depends_on(G, rev.x):
        return None
    G_value = np.array(ca.Function("reset_jacobian", [rev.p], [ca.densify(G)])(rev.param_values()), dtype=float)
    if not np.all(np.isfinite(G_value)) or np.linalg.cond(G_value) > 1e12:
        return None
    c = ca.substitute(g, rev.x, ca.DM.zeros(rev.n))
    return ca.solve(G, rev.x - c)


def forward_guess(reversed_system_: HybridSystem, guess: Guess, p: np.ndarray) -> Guess:
    """The forward cycle of a cycle of the reversed system (see the module docstring).

    Parameters
    ----------
    reversed_system_ : the system returned by :func:`reversed_system`.
    guess : a cycle of it: signature [(m_k, ē_k)], start states a_k (N, n), durations τ_k (N,).
    p : parameter vector.
    """
    info: Reversal = reversed_system_.reversal
    stepper = Stepper(reversed_system_, p)
    N = len(guess.signature)
    ends = [stepper.states_at(seg.mode, a, np.array([tau]))[0]
            for seg, a, tau in zip(guess.signature, guess.states, guess.durations)]
    order = list(range(N - 1, -1, -1))
    signature = Signature([(guess.signature[k].mode, info.forward_event[(guess.signature[k - 1].mode,
                                                                         guess.signature[k - 1].event)])
                           for k in order])
    return Guess(signature, np.array([ends[k] for k in order]), np.array([guess.durations[k] for k in order]))
