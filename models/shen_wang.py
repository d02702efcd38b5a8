"""Shen & Wang's servo: third-order type-two loop with dry friction, a dead-zone before the integrator,
and a ramp input (NASA CR-51788, eqs. 15–24 and Appendix D).

Units are the paper's normalised ones: unit loop gain and unit inertia, so time, the error e and the
torques are dimensionless. The input is the ramp r = α t, the error e = r − c, the integrator output W.

    Q = T_d ė + e + W − K_v ċ                         (torque, eq. 15)
    c̈ = Q − β  (ċ > 0),   c̈ = Q + β  (ċ < 0)          (kinetic friction β)
    ċ = 0 while |Q| ≤ β + δ, breakaway at |Q| = β + δ  (static friction β_s = β + δ)
    Ẇ = DZ_η(e)/T_i,  DZ_η(e) = e − η, 0, e + η  for e > η, |e| ≤ η, e < −η

In the state (e, ė, W) with ċ = α − ė the slip equation is eq. (18),
ë + (K_v + T_d) ė + e = −W + K_v α ± β; at rest ė = α and Q = T_d α + e + W.

Modes are motion × dead-zone zone: ``slip`` (ċ > 0), ``back`` (ċ < 0), ``rest`` (ċ = 0) times
``charge`` (e > η), ``dead`` (|e| ≤ η), ``discharge`` (e < −η): ``slip_charge``, …, ``rest_discharge``.
Events: ``hi_down``/``hi_up`` (e crosses +η), ``lo_down``/``lo_up`` (e crosses −η), ``stop`` (ċ falls to
0 from forward motion), ``stop_back`` (ċ rises to 0 from backward motion), ``break`` and
``break_back`` (|Q| reaches β + δ at rest). Coming to rest is conditional: the output sticks if
friction can hold it, and reverses otherwise.

Mode regions (for :func:`orbits.census` with an :class:`orbits.Box`, and ``mode_at``): the zone by e,
the motion by ċ = α − ė (``slip`` ė ≤ α, ``back`` ė ≥ α) and ``rest`` on ė = α with |Q| ≤ β + δ. Rest is
a set of measure zero in a box of states, where slip and back meet: give starts at rest as
(x0, mode) pairs (:func:`at_rest`).

Normalisation. Writing W̃ = W + T_d α, every equation involves K_v and T_d only through K_v + T_d
(the integrator state is shifted by the constant T_d α). While the output never moves backward,
V = W̃ − β and the scaling (e, V, α, η) → (e, V, α, η)/δ remove β and δ: the motion depends on δ
only through α/δ and η/δ. Both statements are checked numerically in the tests and the study.
"""

from __future__ import annotations

from orbits import HybridSystem

ZONES = ("charge", "dead", "discharge")
MOTIONS = ("slip", "back", "rest")


def shen_wang(alpha: float = 0.2, eta: float = 0.1, Ti: float = 2.5, Td: float = 1.0, Kv: float = 1.0,
              beta: float = 1.0, delta: float = 1.0, name: str = "shen_wang") -> HybridSystem:
    """The servo as a hybrid system in (e, ė, W) with parameters alpha, eta, Ti, Td, Kv, beta, delta."""
    sys = HybridSystem(("e", "de", "W"),
                       {"alpha": alpha, "eta": eta, "Ti": Ti, "Td": Td, "Kv": Kv, "beta": beta, "delta": delta},
                       name=name)
    e, de, W = sys.states
    p = sys.params
    Q = p.Td * de + e + W - p.Kv * (p.alpha - de)
    integrator = {"charge": (e - p.eta) / p.Ti, "dead": 0, "discharge": (e + p.eta) / p.Ti}
    acceleration = {  # ë = −c̈
        "slip": -(Q - p.beta),
        "back": -(Q + p.beta),
        "rest": 0,
    }
    # where each mode applies (expressions >= 0), for orbits.census and HybridSystem.mode_at: the zone by e, the
    # motion by the output's velocity ċ = α − ė; at rest ė = α exactly (a set of measure zero, where slip and back
    # meet) and friction holds the output, |Q| ≤ β + δ
    zone_region = {"charge": [e - p.eta], "dead": [p.eta - e, e + p.eta], "discharge": [-e - p.eta]}
    motion_region = {"slip": [p.alpha - de], "back": [de - p.alpha],
                     "rest": [de - p.alpha, p.alpha - de, p.beta + p.delta - Q, p.beta + p.delta + Q]}
    for motion in MOTIONS:
        for zone in ZONES:
            sys.add_mode(f"{motion}_{zone}", [de, acceleration[motion], integrator[zone]],
                         region=motion_region[motion] + zone_region[zone])
    sys.add_event("hi_down", e - p.eta, -1)
    sys.add_event("hi_up", e - p.eta, +1)
    sys.add_event("lo_down", e + p.eta, -1)
    sys.add_event("lo_up", e + p.eta, +1)
    sys.add_event("stop", de - p.alpha, +1)
    sys.add_event("stop_back", de - p.alpha, -1)
    sys.add_event("break", Q - p.beta - p.delta, +1)
    sys.add_event("break_back", -Q - p.beta - p.delta, +1)
    for motion in MOTIONS:
        for event, a, b in (("hi_down", "charge", "dead"), ("hi_up", "dead", "charge"),
                            ("lo_down", "dead", "discharge"), ("lo_up", "discharge", "dead")):
            sys.add_transition(f"{motion}_{a}", event, f"{motion}_{b}")
    at_rest = {"de": p.alpha}
    for zone in ZONES:
        sys.add_transition(f"slip_{zone}", "stop", f"rest_{zone}", reset=at_rest, condition=Q + p.beta + p.delta)
        sys.add_transition(f"slip_{zone}", "stop", f"back_{zone}", condition=-(Q + p.beta + p.delta))
        sys.add_transition(f"back_{zone}", "stop_back", f"rest_{zone}", reset=at_rest, condition=p.beta + p.delta - Q)
        sys.add_transition(f"back_{zone}", "stop_back", f"slip_{zone}", condition=Q - p.beta - p.delta)
        sys.add_transition(f"rest_{zone}", "break", f"slip_{zone}")
        sys.add_transition(f"rest_{zone}", "break_back", f"back_{zone}")
    return sys


def at_rest(system: HybridSystem, e0: float = 0.0, W0: float = 0.0, params: dict | None = None) -> tuple[list[float], str]:
    """The state (e0, α, W0) with the output at rest, and its mode (by the dead-zone zone of e0)."""
    p = system.param_dict(params)
    zone = "charge" if e0 > p["eta"] else "discharge" if e0 < -p["eta"] else "dead"
    return [e0, p["alpha"], W0], f"rest_{zone}"
