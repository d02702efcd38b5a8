"""Initial guesses for the shooting problem: a signature with segment start states and durations.

Two ways to get one:

- :func:`orbits.motion.settle` simulates until the states after the events recur (first return per
  event label); the last cycle is the guess. When the motion does not settle, it says what the motion
  from that start does instead (rest, unbounded growth, bounded aperiodic motion).
- :func:`follow` flows a *given* signature from a state: segment k in m_k until e_k (other guards
  ignored), then the reset of (m_k, e_k) → m_{k+1}.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import SignatureError
from .signature import Signature, transitions_of
from .simulate import Stepper
from .system import HybridSystem


@dataclass(frozen=True)
class Guess:
    """A signature with segment start states (N, n) and durations (N,)."""

    signature: Signature
    states: np.ndarray
    durations: np.ndarray


def default_horizon(stepper: Stepper) -> float:
    """max(4000 / ρ_max, 400 / ρ_min), ρ_max the largest spectral radius and ρ_min the smallest non-zero
    eigenvalue modulus among the affine modes: thousands of the fastest time constants (cycles whose
    stick phases are long against them) and hundreds of the slowest (stiff models)."""
    return max(4000.0 / stepper.rate, 400.0 / stepper.slow_rate)


def follow(system: HybridSystem, signature: Signature, x0, p: np.ndarray, *, t_max: float | None = None) -> Guess:
    """Flow ``signature`` once from x0 (the start of segment 1) to make a guess."""
    transitions = transitions_of(system, signature)
    stepper = Stepper(system, p)
    t_max = float(t_max) if t_max is not None else default_horizon(stepper)
    x = system.state_vector(x0, "x0 (the start state of the first segment)")
    states, durations = [], []
    for k, (seg, tr) in enumerate(zip(signature, transitions)):
        run = stepper.flow_to_event(seg.mode, x, t_max, only=(seg.event,), fired=signature[k - 1].event if k else None)
        if run.event is None:
            h, _ = stepper.guards(seg.mode, run.state)
            names, _ = stepper.live(seg.mode)
            raise SignatureError(
                f"segment {k + 1} flows in {seg.mode!r} from x = {x.tolist()} but its guard {seg.event!r} is never "
                f"reached within t = {t_max:.6g} (guard value there {h[names.index(seg.event)]:.6g}); this signature "
                "cannot be followed from this state"
            )
        states.append(x)
        durations.append(run.t)
        x = stepper.fns.transition(tr)(run.state, stepper.p)[0]
    return Guess(signature, np.array(states), np.array(durations))
