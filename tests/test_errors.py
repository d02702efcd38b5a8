"""Bad input gets a clear error that names the problem, never a traceback from inside CasADi."""

import casadi as ca
import numpy as np
import pytest

import orbits
from orbits import ModelError, SignatureError
from orbits.models.belt import coulomb_belt
from orbits.models.lure import Plant, relay_loop


@pytest.fixture
def relay():
    return relay_loop(Plant.from_transfer_function([1.0], [1.0, 3.0, 3.0, 1.0]))


def test_unknown_names(relay):
    with pytest.raises(ModelError, match="unknown mode 'nope'.*modes: \\['minus', 'plus'\\]"):
        orbits.simulate(relay, [0, 0, 0.1], "nope", 1.0)
    with pytest.raises(ModelError, match="unknown event 'sideways'"):
        relay.add_transition("plus", "sideways", "minus")
    with pytest.raises(ModelError, match="unknown parameter 'gain'.*parameters: \\['d'\\]"):
        orbits.find_orbit(relay, x0=[0, 0, 0.1], mode="plus", params={"gain": 2.0})
    with pytest.raises(AttributeError, match="no state named 'y'"):
        relay.states.y  # noqa: B018


def test_dimension_mismatches(relay):
    s = orbits.HybridSystem(("x", "v"), {"k": 1.0})
    with pytest.raises(ModelError, match="right-hand side of mode 'm' has shape \\(3, 1\\); expected 2 entries"):
        s.add_mode("m", [1, 2, 3])
    with pytest.raises(ModelError, match="guard of event 'e' has shape"):
        s.add_event("e", ca.vertcat(*s.states), +1)
    with pytest.raises(ModelError, match="initial state has 2 entries but system 'relay' has 3 states"):
        orbits.simulate(relay, [0.0, 1.0], "plus", 1.0)
    with pytest.raises(ModelError, match="direction of event 'f' must be -1, 0 or \\+1"):
        s.add_event("f", s.states.x, 2)


def test_expressions_in_undeclared_symbols():
    s = orbits.HybridSystem(("x",), {"a": 1.0})
    stray = ca.SX.sym("b")
    with pytest.raises(ModelError, match="symbols that are not states or parameters.*\\['b'\\]"):
        s.add_mode("m", [stray * s.states.x])


def test_non_finite_or_missing_parameters(relay):
    with pytest.raises(ModelError, match="parameter 'd' must be finite"):
        orbits.simulate(relay, [0, 0, 0.1], "plus", 1.0, params={"d": float("nan")})
    with pytest.raises(ModelError, match="default of parameter 'k' must be finite"):
        orbits.HybridSystem(("x",), {"k": float("inf")})
    with pytest.raises(ModelError, match="default of parameter 'k' must be a number"):
        orbits.HybridSystem(("x",), {"k": None})


def test_signature_that_does_not_close(relay):
    with pytest.raises(SignatureError, match="does not close: segment 1 ends on \\('plus', 'down'\\), which leads to "
                                             "\\['minus'\\], but the next segment flows in 'plus'"):
        orbits.find_orbit(relay, [("plus", "down"), ("plus", "down")], x0=[0, 0, 0.1])
    with pytest.raises(SignatureError, match="ends on event 'up', but that event is not live there"):
        orbits.find_orbit(relay, [("plus", "up"), ("minus", "down")], x0=[0, 0, 0.1])
    with pytest.raises(SignatureError, match="must be a \\(mode, event\\) pair"):
        orbits.Signature(["plus"])


def test_guess_of_the_wrong_length(relay):
    sig = [("plus", "down"), ("minus", "up")]
    with pytest.raises(ModelError, match="states have shape \\(1, 3\\) \\(need \\(2, 3\\)\\)"):
        orbits.find_orbit(relay, sig, states=[[0, 0, 0]], durations=[1.0, 1.0])
    with pytest.raises(ModelError, match="durations \\(3,\\) \\(need \\(2,\\)\\)"):
        orbits.find_orbit(relay, sig, states=np.zeros((2, 3)), durations=[1.0, 1.0, 1.0])
    with pytest.raises(ModelError, match="give both states and durations"):
        orbits.find_orbit(relay, sig, states=np.zeros((2, 3)))


def test_unreachable_guard_is_named():
    belt = coulomb_belt(Fs=1.5, Fk=1.0, vb=0.5)
    # in stick at x = 0 moving forward, the backward breakaway guard -(k x + c vb) - Fs never reaches 0
    with pytest.raises(SignatureError, match="segment 1 flows in 'stick'.*'break_forward' is never reached"):
        orbits.find_orbit(belt, [("stick", "break_forward"), ("slip_fast", "fall_back")], x0=[0.0, 0.5], t_max=50.0)


def test_wrong_solver_options():
    with pytest.raises(ModelError, match="method must be 'ipopt' or 'newton'"):
        orbits.Shooting(method="magic")


def test_equilibrium_is_reported_not_a_cycle():
    s = relay_loop(Plant.from_transfer_function([1.0], [1.0, 1.0]))  # slides to the origin and stays there
    with pytest.raises(orbits.NoCycleFound, match="from this start comes to rest"):
        orbits.find_orbit(s, x0=[1.0], mode="plus", t_max=50.0)


def test_inadmissible_solution_is_rejected_with_its_reason(relay):
    """Newton alone from a guess with a collapsed segment lands on T = 0: the check names the segment."""
    with pytest.raises(orbits.AdmissibilityError, match="not an orbit.*segment \\d \\((plus|minus), ending on"):
        orbits.find_orbit(relay, [("plus", "down"), ("minus", "up")], states=[[0.2, 0.4, 0.0], [0.2, 0.4, 0.0]],
                          durations=[0.0, 3.0], solver=orbits.Shooting(method="newton"))
