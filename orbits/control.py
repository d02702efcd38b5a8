"""python-control loops, exactly: a SISO LTI plant H in negative feedback with a named nonlinearity.

    ẋ = A x + B u,    y = C x,    u = −N(y),

with (A, B, C) a realisation of H (``control.ss(H)``, strictly proper) and N one of :data:`NONLINEARITIES`:

- ``relay`` (d): N = d sign(y);
- ``relay_hysteresis`` (d, eps): +d until y falls through −ε, −d until it rises through +ε
  (python-control's ``relay_hysteresis_nonlinearity(b, c)`` is d = b, ε = c);
- ``saturation`` (limit, k): N = k y clipped to ±limit (``saturation_nonlinearity(ub)``: limit = ub, k = 1);
- ``deadzone`` (delta, k): N = k (y ∓ δ) outside |y| ≤ δ, 0 inside;
- ``backlash`` (b): N = w, the position of a mechanism with play b driven by y (``friction_backlash_nonlinearity(b)``):
  w stays while |y − w| < b/2 (mode ``free``), and is pushed, ẇ = ẏ, while y − w = ±b/2 and y moves outwards
  (modes ``push_up``, ``push_down``), released where ẏ = 0 — the memory state w is the system's last state.

A describing function N(A) predicts a cycle y ≈ A sin ωt where H(jω) N(A) = −1 (harmonic balance:
only the fundamental of N(y(t)) is kept). It is an approximation: it predicts cycles that do not exist and
misses cycles that do. :func:`describing_function_check` puts every prediction (python-control's
``describing_function_response``) beside the cycles a census of the exact loop verifies.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .census import Box, Census, census
from .errors import ModelError
from .extras import require
from .lure import (
    Plant,
    deadzone_loop,
    describing_function,
    describing_function_seeds,
    relay_hysteresis_loop,
    relay_loop,
    saturation_loop,
)
from .orbit import Orbit
from .system import HybridSystem

NONLINEARITIES = ("relay", "relay_hysteresis", "saturation", "deadzone", "backlash")
DEFAULTS = {"relay": {"d": 1.0}, "relay_hysteresis": {"d": 1.0, "eps": 0.1}, "saturation": {"limit": 1.0, "k": 1.0},
            "deadzone": {"delta": 0.5, "k": 1.0}, "backlash": {"b": 0.5}}
"""The parameters of each nonlinearity and their default values."""
SEEDED = ("relay", "relay_hysteresis", "saturation")
"""The nonlinearities whose predictions also seed the census (:func:`orbits.lure.describing_function_seeds`)."""
SAME_PERIOD = 0.25
"""A describing-function prediction and an exact cycle are the same cycle when their periods agree to this
(relative): the describing function's errors on cycles it gets right are a few per cent to tens of per cent."""


def plant_of(H) -> Plant:
    """The realisation (A, B, C) of a SISO python-control LTI (``TransferFunction`` or ``StateSpace``), strictly
    proper; a ModelError otherwise."""
    control = require("control", "control", "a python-control loop")
    if not isinstance(H, control.LTI):
        raise ModelError(f"H must be a python-control LTI system (control.tf or control.ss), got {type(H).__name__}")
    if H.ninputs != 1 or H.noutputs != 1:
        raise ModelError(f"H must be single-input single-output, got {H.ninputs} inputs and {H.noutputs} outputs")
    if not H.isctime():
        raise ModelError("H must be a continuous-time system (dt = 0); a sampled loop is a map: see orbits.zoh")
    ss = control.ss(H)
    if np.any(np.asarray(ss.D) != 0):
        raise ModelError("H must be strictly proper (D = 0): a direct feedthrough makes the loop algebraic")
    A, B, C = (np.asarray(m, float) for m in (ss.A, ss.B, ss.C))
    return Plant(A, B.ravel(), C.ravel())


def nonlinearity_of(nonlinearity, params: dict) -> tuple[str, dict[str, float]]:
    """(kind, parameters) of a named nonlinearity with ``params``, or of one of python-control's objects."""
    try:
        import control
    except ImportError:
        control = None
    if control is not None and not isinstance(nonlinearity, str):
        if isinstance(nonlinearity, control.relay_hysteresis_nonlinearity):
            return "relay_hysteresis", {"d": float(nonlinearity.b), "eps": float(nonlinearity.c)}
        if isinstance(nonlinearity, control.friction_backlash_nonlinearity):
            return "backlash", {"b": float(nonlinearity.b)}
        if isinstance(nonlinearity, control.saturation_nonlinearity):
            if not math.isclose(nonlinearity.lb, -nonlinearity.ub):
                raise ModelError(f"only a symmetric saturation is supported, got lb = {nonlinearity.lb}, ub = "
                                 f"{nonlinearity.ub}")
            return "saturation", {"limit": float(nonlinearity.ub), "k": 1.0}
    if nonlinearity not in NONLINEARITIES:
        raise ModelError(f"nonlinearity must be one of {list(NONLINEARITIES)} or a python-control nonlinearity "
                         f"object, got {nonlinearity!r}")
    unknown = sorted(set(params) - set(DEFAULTS[nonlinearity]))
    if unknown:
        raise ModelError(f"unknown parameters {unknown} for {nonlinearity!r}; it takes {list(DEFAULTS[nonlinearity])}")
    values = {**DEFAULTS[nonlinearity], **params}
    for name, value in values.items():
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
            raise ModelError(f"{nonlinearity} parameter {name} must be a positive number, got {value!r}")
    return nonlinearity, {k: float(v) for k, v in values.items()}


def from_control(H, nonlinearity, *, name: str | None = None, **params: float) -> HybridSystem:
    """The exact hybrid system of the loop ``H`` in negative feedback with ``nonlinearity``.

    Parameters
    ----------
    H
        a SISO, strictly proper, continuous-time python-control LTI (``control.tf``, ``control.ss``).
    nonlinearity
        one of :data:`NONLINEARITIES`, or python-control's ``relay_hysteresis_nonlinearity``,
        ``saturation_nonlinearity`` (symmetric) or ``friction_backlash_nonlinearity``.
    name
        the system's name (default: the nonlinearity's).
    **params
        the nonlinearity's parameters (:data:`DEFAULTS`), for a named one.

    Returns
    -------
    HybridSystem
        states x1…xn of the realisation ``control.ss(H)`` (and w for the backlash), the nonlinearity's
        parameters as parameters, and a default start (:attr:`orbits.HybridSystem.default_start`) so that
        ``orbits.find_orbit(system)`` needs no arguments.

    Raises
    ------
    ModelError
        python-control missing; H not SISO, not strictly proper or not continuous; an unknown nonlinearity or
        parameter.
    """
    plant = plant_of(H)
    kind, values = nonlinearity_of(nonlinearity, params)
    label = name or kind
    if kind == "relay":
        system = relay_loop(plant, d=values["d"], name=label)
    elif kind == "relay_hysteresis":
        system = relay_hysteresis_loop(plant, d=values["d"], eps=values["eps"], name=label)
    elif kind == "saturation":
        system = saturation_loop(plant, limit=values["limit"], k=values["k"], name=label)
    elif kind == "deadzone":
        system = deadzone_loop(plant, delta=values["delta"], k=values["k"], name=label)
    else:
        system = backlash_loop(plant, b=values["b"], name=label)
    system.default_start = default_start(system, plant, kind, values)
    return system


def backlash_loop(plant: Plant, b: float = 0.5, name: str = "backlash") -> HybridSystem:
    """The loop u = −w with w the output of a backlash of play b driven by y (see the module docstring)."""
    states = [f"x{i + 1}" for i in range(plant.n)] + ["w"]
    system = HybridSystem(states, {"b": b}, name=name)
    x = ca.vertcat(*[system.states[i] for i in range(plant.n)])
    w, p = system.states.w, system.params
    A, B, C = ca.DM(plant.A), ca.DM(plant.B), ca.DM(plant.C).T
    xdot = ca.mtimes(A, x) - B * w
    y, ydot = ca.mtimes(C, x), ca.mtimes(C, xdot)
    system.add_mode("free", ca.vertcat(xdot, 0))
    system.add_mode("push_up", ca.vertcat(xdot, ydot))
    system.add_mode("push_down", ca.vertcat(xdot, ydot))
    system.add_event("contact_up", y - w - p.b / 2, +1)
    system.add_event("contact_down", y - w + p.b / 2, -1)
    system.add_event("turn_down", ydot, -1)
    system.add_event("turn_up", ydot, +1)
    system.add_transition("free", "contact_up", "push_up")
    system.add_transition("free", "contact_down", "push_down")
    system.add_transition("push_up", "turn_down", "free")
    system.add_transition("push_down", "turn_up", "free")
    return system


def default_start(system: HybridSystem, plant: Plant, kind: str, values: dict) -> tuple[np.ndarray, str]:
    """A start off the rest point, of the size of the nonlinearity's own scale, in the mode that holds it."""
    scale = {"relay": values.get("d"), "relay_hysteresis": 2 * values.get("eps", 0.0) + values.get("d", 0.0),
             "saturation": 2 * values.get("limit", 0.0), "deadzone": 4 * values.get("delta", 0.0),
             "backlash": 2 * values.get("b", 0.0)}[kind]
    # a state whose output is scale: along C, the direction the output sees
    x = scale * plant.C / float(plant.C @ plant.C)
    if kind == "backlash":
        return np.append(x, 0.0), "free"
    if kind == "relay_hysteresis":
        return x, "plus"
    return x, system.mode_at(x)


# ---------------------------------------------------------------------- describing functions beside the exact loop
class Element:
    """A named nonlinearity as python-control's describing-function analysis takes one: called on y it gives
    N(y) (static elements), and ``describing_function(A)`` the exact N(A) of :func:`orbits.lure.describing_function`
    (or of the dead-zone, k − N_saturation with limit kδ)."""

    def __init__(self, kind: str, values: dict):
        self.kind, self.values = kind, values

    def __call__(self, y):
        v, y = self.values, np.asarray(y, float)
        if self.kind == "relay":
            return v["d"] * np.sign(y)
        if self.kind == "saturation":
            return np.clip(v["k"] * y, -v["limit"], v["limit"])
        return v["k"] * (y - np.clip(y, -v["delta"], v["delta"]))

    def describing_function(self, A: float) -> complex:
        """N(A); NaN where it is not defined (A ≤ 0, or inside a hysteresis band), as python-control's
        refinement of an intersection may ask there."""
        v = self.values
        if not (np.isfinite(A) and A > 0) or (self.kind == "relay_hysteresis" and A <= v["eps"]):
            return complex(np.nan)
        if self.kind == "deadzone":
            return v["k"] - describing_function("saturation", A, limit=v["k"] * v["delta"], k=v["k"])
        return describing_function(self.kind, A, **v)


def element_of(kind: str, values: dict):
    """The nonlinearity for python-control's describing-function analysis: an :class:`Element`, or for the
    backlash python-control's ``friction_backlash_nonlinearity`` (whose N(A) it knows)."""
    if kind == "backlash":
        import control

        return control.friction_backlash_nonlinearity(values["b"])
    return Element(kind, values)


@dataclass(frozen=True)
class Check:
    """What :func:`describing_function_check` found: ``frame`` (one row per prediction and per exact cycle), the
    exact ``system``, the ``census`` behind the exact column, the describing-function response of python-control
    (``response``), and the plant ``H`` and amplitudes ``amplitudes`` the curves are drawn from."""

    H: object
    kind: str
    values: dict
    system: HybridSystem
    census: Census
    response: object
    amplitudes: np.ndarray
    rows: tuple[dict, ...] = field(default=())

    @property
    def frame(self):
        """Columns: df_amplitude, df_frequency, df_period (the prediction), period, amplitude, is_stable (the
        exact cycle), verdict (``confirmed``, ``DF wrong about existence``, ``DF missed a cycle``)."""
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=["df_amplitude", "df_frequency", "df_period", "period",
                                                      "amplitude", "is_stable", "verdict"])

    def plot(self, ax=None):
        """The Nyquist curve H(jω) with −1/N(A) (python-control's ``describing_function_plot`` in manner), each
        prediction circled and each exact cycle marked at H(jω) for its frequency, ω = 2π/T."""
        import matplotlib.pyplot as plt

        ax = ax or plt.subplots(figsize=(6.5, 5))[1]
        omega = np.logspace(-2, 2, 2000)
        Hjw = np.array([complex(self.H(1j * w)) for w in omega])
        ax.plot(Hjw.real, Hjw.imag, "k-", lw=1.3, label="H(jω)")
        element = self.element
        N = np.array([element.describing_function(A) for A in self.amplitudes])
        ax.plot((-1 / N).real, (-1 / N).imag, "-", color="tab:blue", lw=1.3, label="−1/N(A)")
        for i, r in enumerate(r for r in self.rows if np.isfinite(r["df_frequency"])):
            h = complex(self.H(1j * r["df_frequency"]))
            ax.plot(h.real, h.imag, "o", mfc="none", mec="tab:blue", ms=11,
                    label="describing-function prediction" if i == 0 else None)
        for i, r in enumerate(r for r in self.rows if np.isfinite(r["period"])):
            h = complex(self.H(1j * 2 * np.pi / r["period"]))
            ax.plot(h.real, h.imag, "x" if r["is_stable"] else "+", color="tab:red", ms=10, mew=2,
                    label="exact cycle (× stable, + unstable)" if i == 0 else None)
        reach = 3 * max(1.0, max((abs(complex(self.H(1j * r["df_frequency"]))) for r in self.rows
                                  if np.isfinite(r["df_frequency"])), default=1.0))
        ax.set_xlim(-reach, reach / 3)
        ax.set_ylim(-reach, reach / 3)
        ax.axhline(0, color="0.8", lw=0.6)
        ax.axvline(0, color="0.8", lw=0.6)
        ax.set_xlabel("Re")
        ax.set_ylabel("Im")
        ax.set_title(f"{self.kind}: describing function beside the exact cycles")
        ax.legend(fontsize=8, loc="lower left")
        return ax

    @property
    def element(self):
        """The nonlinearity as python-control's analysis takes it (its own object for the backlash)."""
        return element_of(self.kind, self.values)


def describing_function_check(H, nonlinearity, *, amplitudes: Sequence[float] | None = None, starts: int = 64,
                              t_max: float | None = None, **params: float) -> Check:
    """Every describing-function prediction of a cycle beside the cycles the exact loop has.

    The predictions are python-control's (``control.describing_function_response``: the intersections of
    H(jω) with −1/N(A) over ``amplitudes``). The exact cycles are those :func:`orbits.census` verifies on
    :func:`from_control`'s system from ``starts`` Sobol starts in a box around the rest point (ten times the
    nonlinearity's scale and the predicted amplitudes), with the predictions as seeds. A prediction and an
    exact cycle are matched when their periods agree to :data:`SAME_PERIOD`.

    Parameters
    ----------
    H
        the plant, as for :func:`from_control`.
    nonlinearity
        as for :func:`from_control` (the backlash is checked only against python-control's own N(A)).
    amplitudes
        the amplitudes A of the −1/N(A) locus (default: a logarithmic grid around the nonlinearity's scale).
    starts
        the census's starts.
    t_max
        the census's horizon (default :func:`orbits.guess.default_horizon`).
    **params
        the nonlinearity's parameters.

    Returns
    -------
    Check
        ``frame``, ``plot()``, and what is behind them.

    Raises
    ------
    ModelError
        as :func:`from_control`.
    """
    control = require("control", "control", "describing_function_check")
    kind, values = nonlinearity_of(nonlinearity, params)
    system = from_control(H, kind, **values)
    x0, _ = system.default_start
    scale = float(np.max(np.abs(x0)))
    # N(A) is defined (and not zero) only past a hysteresis band, a dead zone or the play, and −1/N(A) may meet
    # H(jω) just past it (a hysteresis band nearly as wide as the cycle): the grid crowds towards that edge
    width = {"relay_hysteresis": values.get("eps"), "deadzone": values.get("delta"),
             "backlash": values.get("b", 0.0) / 2}.get(kind, 0.0)
    if amplitudes is not None:
        A = np.asarray(amplitudes, float)
        A = A[A > width]
    else:
        A = width * (1 + np.logspace(-8, 4, 1200)) if width > 0 else scale * np.logspace(-3, 3, 1200)
    response = control.describing_function_response(H, element_of(kind, values), A, warn_nyquist=False)
    predictions = distinct([(float(a), float(w)) for a, w in (response.intersections or [])
                            if np.isfinite(a) and np.isfinite(w) and a > 0 and w > 0])
    seeds = describing_function_seeds(system, kind, **values) if kind in SEEDED else []
    C = plant_of(H).C
    reach = 10 * max([scale] + [a for a, _ in predictions])
    found = census(system, start_pairs(system, kind, C, reach, starts), seeds=seeds, t_max=t_max, progress=False)
    return Check(H, kind, values, system, found, response, A, tuple(_rows(predictions, found.cycles, C)))


def distinct(predictions: list[tuple[float, float]], tol: float = 1e-6) -> list[tuple[float, float]]:
    """The predictions, each (A, ω) once (python-control may report one intersection from neighbouring
    segments of the curves)."""
    out: list[tuple[float, float]] = []
    for a, w in predictions:
        if not any(abs(a - b) <= tol * b and abs(w - v) <= tol * v for b, v in out):
            out.append((a, w))
    return out


def start_pairs(system: HybridSystem, kind: str, C: np.ndarray, reach: float, n: int) -> list[tuple[np.ndarray, str]]:
    """``n`` Sobol starts of the plant's states in [−reach, reach]ⁿ, each with its mode: by region where the
    regions decide; for the relay with hysteresis the one its output's sign points to (both hold the band
    |y| ≤ ε); for the backlash ``free`` with the play centred on the output (w = y)."""
    dim = C.size
    points = Box([-reach] * dim, [reach] * dim, n, seed=0).points()
    if kind == "relay_hysteresis":
        return [(x, "plus" if C @ x > 0 else "minus") for x in points]
    if kind == "backlash":
        return [(np.append(x, C @ x), "free") for x in points]
    return [(x, system.mode_at(x)) for x in points]


def _rows(predictions: list[tuple[float, float]], cycles: Sequence[Orbit], C: np.ndarray) -> list[dict]:
    """One row per prediction (matched to the exact cycle of the nearest period, if within SAME_PERIOD) and one
    per exact cycle no prediction matched; an exact cycle's amplitude is max |y| = max |C x| along it."""
    rows, used = [], set()
    exact = [(c, c.period, float(np.max(np.abs(c.sample(800)[1][:, :C.size] @ C)))) for c in cycles]
    for a, w in predictions:
        T = 2 * np.pi / w
        near = [(abs(p - T) / T, i) for i, (_, p, _) in enumerate(exact) if i not in used]
        gap, i = min(near, default=(np.inf, None))
        if i is not None and gap <= SAME_PERIOD:
            used.add(i)
            c, p, amp = exact[i]
            rows.append(dict(df_amplitude=a, df_frequency=w, df_period=T, period=p, amplitude=amp,
                             is_stable=c.is_stable, verdict="confirmed"))
        else:
            rows.append(dict(df_amplitude=a, df_frequency=w, df_period=T, period=np.nan, amplitude=np.nan,
                             is_stable=None, verdict="DF wrong about existence"))
    for i, (c, p, amp) in enumerate(exact):
        if i not in used:
            rows.append(dict(df_amplitude=np.nan, df_frequency=np.nan, df_period=np.nan, period=p, amplitude=amp,
                             is_stable=c.is_stable, verdict="DF missed a cycle"))
    return rows

