"""A block on a moving belt: spring to a wall, optional viscous damping, Coulomb friction with
static friction above kinetic.

States x (position, m) and v (velocity, m/s); parameters m (kg), k (N/m), c (N s/m), Fs ≥ Fk (N) and
the belt speed vb (m/s). With the spring-and-damper force F = k x + c v that friction has to hold:

- ``slip_slow`` (v < vb, friction drags forward): m v̇ = −k x − c v + Fk;
- ``slip_fast`` (v > vb, friction brakes):        m v̇ = −k x − c v − Fk;
- ``stick`` (v = vb, moving with the belt) while |k x + c vb| ≤ Fs: ẋ = vb, v̇ = 0.

When the relative velocity v − vb reaches zero the block sticks if |k x + c vb| ≤ Fs, and otherwise
slips on (the transition is conditional); from ``stick`` it breaks away when k x + c vb reaches
±Fs. Static friction above kinetic is not a Filippov convex combination, so stick is an explicit
mode whose exit guard is the breakaway force.

Undamped (c = 0) the stick–slip cycle is known in closed form: with ω = √(k/m), Δ = (Fs − Fk)/k and
φ = atan(vb/(ω Δ)), t_stick = 2Δ/vb and t_slip = (π + 2φ)/ω.
"""

from __future__ import annotations

import casadi as ca

from orbits import HybridSystem

UNITS = {"x": "m", "v": "m/s", "m": "kg", "k": "N/m", "c": "N s/m", "Fs": "N", "Fk": "N", "vb": "m/s"}
"""The units of the module docstring (time in s), declared on the system for figures' axis labels."""


def coulomb_belt(m: float = 1.0, k: float = 1.0, c: float = 0.0, Fs: float = 1.5, Fk: float = 1.0,
                 vb: float = 0.5, name: str = "belt") -> HybridSystem:
    """The stick–slip block on a belt (see the module docstring for modes and events)."""
    sys = HybridSystem(("x", "v"), {"m": m, "k": k, "c": c, "Fs": Fs, "Fk": Fk, "vb": vb}, name=name, units=UNITS,
                       time_unit="s")
    x, v = sys.states
    p = sys.params
    spring = p.k * x + p.c * v
    sys.add_mode("slip_slow", [v, (-spring + p.Fk) / p.m])
    sys.add_mode("slip_fast", [v, (-spring - p.Fk) / p.m])
    sys.add_mode("stick", [p.vb, 0])
    held = p.k * x + p.c * p.vb
    sys.add_event("catch_up", v - p.vb, +1)
    sys.add_event("fall_back", v - p.vb, -1)
    sys.add_event("break_back", held - p.Fs, +1)
    sys.add_event("break_forward", -held - p.Fs, +1)
    on_belt = {"v": p.vb}
    sys.add_transition("slip_slow", "catch_up", "stick", reset=on_belt, condition=p.Fs - ca.fabs(held))
    sys.add_transition("slip_slow", "catch_up", "slip_fast", condition=-held - p.Fs)
    sys.add_transition("slip_slow", "catch_up", "slip_slow", condition=held - p.Fs)
    sys.add_transition("slip_fast", "fall_back", "stick", reset=on_belt, condition=p.Fs - ca.fabs(held))
    sys.add_transition("slip_fast", "fall_back", "slip_slow", condition=held - p.Fs)
    sys.add_transition("slip_fast", "fall_back", "slip_fast", condition=-held - p.Fs)
    sys.add_transition("stick", "break_back", "slip_slow")
    sys.add_transition("stick", "break_forward", "slip_fast")
    return sys
