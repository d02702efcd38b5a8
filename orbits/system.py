"""`HybridSystem`: states, named parameters, modes, events, transitions and Filippov sliding.

A hybrid system is a finite set of modes m with vector fields ẋ = f_m(x, p), a set of events e with
scalar guards h_e(x, p) and a crossing direction d_e ∈ {-1, 0, +1}, and transitions

    (m, e) → (m', g, c):   in mode m, when h_e crosses zero in direction d_e, apply the reset
                          x ↦ g(x, p) and continue in mode m', provided the condition c(x, p) ≥ 0.

An event is *live* in mode m when some transition leaves m on it; other events are ignored there.
When one event has several transitions from the same mode, each carries a condition and the one
whose condition holds is taken (a moving mass that comes to rest sticks if friction can hold it and
reverses otherwise).

A mode is *affine* when f_m = A_m(p) x + b_m(p). Affinity is established symbolically (the Jacobian
does not depend on x) or, when CasADi's expression graph hides a cancellation (as in the quotient
that defines a Filippov sliding field), by checking the identity f_m(x, p) = A_m(p) x + b_m(p) with
A_m = ∂f_m/∂x (0, p) and b_m = f_m(0, p) at random points; affine modes get exact flows, by the
matrix exponential or, with ``affine_flow="series"``, by Shen & Wang's resolvent series.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from .errors import ModelError
from .forcing import Lift, forcing_of, lifted
from .memo import Memo
from .settings import integer

Expr = ca.SX | float | int
AFFINE_FLOWS = ("expm", "series")
"""How affine modes are flowed: :mod:`orbits.expm` (the default) or :mod:`orbits.series`."""
INTEGRATORS = ("cvodes", "rk", "collocation")
"""How other modes are flowed in shooting: CasADi's CVODES (adaptive BDF, the default), the classical RK4 in fixed
steps as one SX graph, or CasADi's Legendre collocation (order 8), each with sensitivities (see :mod:`orbits.flows`)."""


class SymbolSet(Sequence):
    """Named CasADi SX scalars: unpack them, index by position or name, or read them as attributes.

    ``vector`` is the column of all of them, the argument every compiled function takes.
    """

    def __init__(self, names: Sequence[str], kind: str):
        names = tuple(names)
        for name in names:
            if not isinstance(name, str) or not name.isidentifier():
                raise ModelError(f"{kind} name {name!r} is not a valid identifier; use names like 'x1' or 'v'")
        if len(set(names)) != len(names):
            dup = sorted({n for n in names if names.count(n) > 1})
            raise ModelError(f"{kind} names must be unique; repeated: {dup}")
        self._kind = kind
        self._names = names
        self._symbols = tuple(ca.SX.sym(n) for n in names)
        self._index = {n: i for i, n in enumerate(names)}
        self.vector = ca.vertcat(*self._symbols) if names else ca.SX(0, 1)

    @property
    def names(self) -> tuple[str, ...]:
        return self._names

    def index(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise ModelError(f"unknown {self._kind} {name!r}; known: {list(self._names)}") from None

    def __getitem__(self, key):
        if isinstance(key, str):
            return self._symbols[self.index(key)]
        return self._symbols[key]

    def __getattr__(self, name: str) -> ca.SX:
        if name.startswith("_"):
            raise AttributeError(name)
        if name in self._index:
            return self._symbols[self._index[name]]
        raise AttributeError(f"no {self._kind} named {name!r}; known: {list(self._names)}")

    def __len__(self) -> int:
        return len(self._symbols)

    def __iter__(self) -> Iterator[ca.SX]:
        return iter(self._symbols)

    def __repr__(self) -> str:
        return f"SymbolSet({self._kind}: {', '.join(self._names)})"


@dataclass(frozen=True)
class Mode:
    """A mode: ẋ = rhs(x, p); for an affine mode also A(p), b(p) with rhs = A x + b.

    ``region`` (a column of expressions r_i(x, p), or None) declares where the mode applies: every
    r_i ≥ 0. :meth:`HybridSystem.mode_at` uses it to pick the mode of a starting state.
    """

    name: str
    rhs: ca.SX
    A: ca.SX | None = None
    b: ca.SX | None = None
    region: ca.SX | None = None
    lift: Lift | None = None
    """For a forced mode affine in the lifted state (x, cos kωθ, sin kωθ, …): its lift (:mod:`orbits.forcing`)."""

    @property
    def affine(self) -> bool:
        return self.A is not None

    @property
    def exact(self) -> bool:
        """True when the flow is one matrix exponential (affine, or affine once its harmonics are lifted)."""
        return self.A is not None or self.lift is not None


@dataclass(frozen=True)
class Event:
    """An event: the guard h(x, p) crossing zero in ``direction`` (+1 rising, -1 falling, 0 either)."""

    name: str
    guard: ca.SX
    direction: int


@dataclass(frozen=True)
class Transition:
    """(mode, event) → to, with reset x ↦ reset(x, p) and, if given, condition(x, p) ≥ 0 selecting it.

    Both reset and condition are evaluated at the state *before* the reset, on the guard.
    """

    mode: str
    event: str
    to: str
    reset: ca.SX
    condition: ca.SX | None
    identity_reset: bool


@dataclass(frozen=True)
class SlidingMode:
    """The pieces :meth:`HybridSystem.add_sliding_mode` created around one switching surface."""

    mode: str
    surface: ca.SX
    below: str
    above: str
    up: str
    down: str
    exit_up: str
    exit_down: str


class HybridSystem:
    """A piecewise-smooth system ẋ = f_m(x, p) with guarded transitions between modes.

    Parameters
    ----------
    states
        names of the state variables, in order.
    params
        ``{name: default value}``; every parameter is a CasADi symbol in the expressions and a
        number at solve time (defaults, overridden by ``params=`` of the solver calls).
    name
        a label used in messages and results.
    affine_flow
        ``"expm"`` (default) or ``"series"``: how the flow maps of affine modes are evaluated,
        by the SX matrix exponential (:mod:`orbits.expm`) or by the resolvent series of Shen & Wang's
        integral equations (:mod:`orbits.series`). Both are exact to rounding; non-affine modes are
        integrated by CVODES either way, and the simulator keeps SciPy's ``expm``.
    integrator
        how non-affine modes are flowed in shooting and continuation (:data:`INTEGRATORS`):
        ``"cvodes"`` (adaptive, tolerances 1e-12; its step control makes the flow map noisy near 1e-10),
        ``"rk"`` or ``"collocation"`` (``integrator_steps`` fixed steps per segment: a smooth map, cheaper,
        whose error against the true flow falls as steps⁻⁴ or steps⁻⁸; choose the steps for the accuracy
        needed). The simulator (settling, verification) integrates with SciPy's DOP853 whatever is chosen.
    integrator_steps
        steps per segment of ``"rk"`` and ``"collocation"`` (default 40).
    units
        optional ``{state or parameter name: unit}``, e.g. ``{"x": "m", "v": "m/s", "k": "N/m"}``;
        names without a unit are left out. Only labels: figures name their axes ``"x [m]"`` with them
        (:mod:`orbits.plotting`); nothing is converted or checked dimensionally.
    time_unit
        optional unit of time, e.g. ``"s"``: labels the period and the durations (``"period [s]"``).
        A separate argument, not a key of ``units``, so that a state or parameter may be called ``time``.
    forcing_period
        optional period T_f of a time-periodic forcing: a positive number, the name of a
        parameter, or a callable of the parameters giving it (``lambda p: 2 * ca.pi / p.omega``). The phase θ
        (t mod T_f) is then the last state, named ``phase``, with θ' = 1 in every mode (give the fields of the
        other states only); use :attr:`time` in fields, guards and resets. Harmonic
        terms cos(kωθ + b), sin(kωθ + b), ω = 2π/T_f, keep a mode exact (see :mod:`orbits.forcing`).
    phase
        the name of the phase state (default ``"phase"``).

    Notes
    -----
    ``system.states`` and ``system.params`` give the SX symbols (``x, v = system.states``;
    ``system.params.k`` or ``system.params["k"]``).
    """

    def __init__(self, states: Sequence[str], params: Mapping[str, float] | None = None, name: str = "system",
                 affine_flow: str = "expm", units: Mapping[str, str] | None = None, time_unit: str | None = None,
                 integrator: str = "cvodes", integrator_steps: int = 40,
                 forcing_period: float | str | Callable | None = None, phase: str = "phase"):
        if isinstance(states, str):
            raise ModelError("states must be a sequence of names, e.g. states=('x', 'v'), not one string")
        if not isinstance(states, Sequence):
            raise ModelError(f"states must be a sequence of names, e.g. states=('x', 'v'), got {states!r}")
        if len(states) == 0:
            raise ModelError("a system needs at least one state")
        if params is not None and not isinstance(params, Mapping):
            raise ModelError(f"params must be a mapping {{name: default value}}, e.g. params={{'k': 1.0}}, got {params!r}")
        if not isinstance(name, str) or not name:
            raise ModelError(f"name must be a non-empty string, got {name!r}")
        params = dict(params or {})
        self.name = name
        if forcing_period is not None:
            if phase in states:
                raise ModelError(f"the phase state {phase!r} of the forcing is one of the states already; name the "
                                 "phase otherwise (phase=...)")
            states = tuple(states) + (phase,)
        self.states = SymbolSet(states, "state")
        self.params = SymbolSet(list(params), "parameter")
        shared = [k for k in self.params.names if k in self.states.names]
        if shared:  # -p x=…, units={"x": …} and params dicts would not say which one is meant
            raise ModelError(f"{shared} name both a state and a parameter of {name!r}; give every name once")
        self.defaults = {k: finite_number(v, f"default of parameter {k!r}") for k, v in params.items()}
        self.forcing = None if forcing_period is None else forcing_of(
            forcing_period, self.defaults, self.params.names, self.params, len(self.states) - 1)
        """The :class:`orbits.forcing.Forcing` (period, phase index) of a forced system, else None."""
        self._units = checked_units(units, self.states.names + self.params.names, name)
        self._time_unit = _unit_text(time_unit, "time_unit")
        self.modes: dict[str, Mode] = {}
        self.events: dict[str, Event] = {}
        self.transitions: list[Transition] = []
        self.sliding_modes: dict[str, SlidingMode] = {}
        self.impacts: dict = {}
        """``{event name: orbits.impacts.Impact}``: the impact surfaces built by :meth:`add_impact`."""
        self.cached = Memo()
        """Compiled objects of this system (CasADi Functions, shooting problems); emptied on every change."""
        self.affine_flow = affine_flow
        self._integrator = ("cvodes", 40)
        self.integrator, self.integrator_steps = integrator, integrator_steps
        self.default_start: tuple[np.ndarray, str] | None = None
        """``(x0, mode)`` that :func:`orbits.find_orbit` starts from when given neither (set by builders such as
        :func:`orbits.from_control`; None: no default)."""
        self.reversal = None
        """For a system made by :meth:`reversed`, how it relates to the forward one (:class:`orbits.reversal.Reversal`)."""

    # ------------------------------------------------------------------ building
    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.states)

    @property
    def affine_flow(self) -> str:
        """``"expm"`` or ``"series"`` (see the class docstring); setting it empties :attr:`cached`."""
        return self._affine_flow

    @property
    def integrator(self) -> str:
        """``"cvodes"``, ``"rk"`` or ``"collocation"`` (see the class docstring); setting it empties :attr:`cached`."""
        return self._integrator[0]

    @integrator.setter
    def integrator(self, value: str) -> None:
        if value not in INTEGRATORS:
            raise ModelError(f"integrator must be one of {list(INTEGRATORS)}, got {value!r}")
        self._integrator = (value, self._integrator[1])
        self._changed()

    @property
    def integrator_steps(self) -> int:
        """Fixed steps per segment of the ``"rk"`` and ``"collocation"`` integrators; setting it empties :attr:`cached`."""
        return self._integrator[1]

    @integrator_steps.setter
    def integrator_steps(self, value: int) -> None:
        self._integrator = (self._integrator[0], integer(value, "integrator_steps", least=1))
        self._changed()

    @affine_flow.setter
    def affine_flow(self, value: str) -> None:
        if value not in AFFINE_FLOWS:
            raise ModelError(f"affine_flow must be one of {list(AFFINE_FLOWS)}, got {value!r}")
        self._affine_flow = value
        self._changed()

    @property
    def x(self) -> ca.SX:
        """The state column vector (SX)."""
        return self.states.vector

    @property
    def time(self) -> ca.SX:
        """The phase θ = t mod T_f of a forced system (its last state), for fields, guards and resets.

        Raises
        ------
        ModelError
            the system has no forcing period.
        """
        if self.forcing is None:
            raise ModelError(f"system {self.name!r} has no forcing; declare HybridSystem(..., forcing_period=T) to use "
                             "system.time")
        return self.states[self.forcing.index]

    @property
    def p(self) -> ca.SX:
        """The parameter column vector (SX), in the order of ``params``."""
        return self.params.vector

    def add_mode(self, name: str, rhs: Sequence[Expr] | ca.SX, region: Expr | Sequence[Expr] | None = None) -> Mode:
        """Add mode ``name`` with vector field ẋ = rhs(x, p) (one expression per state).

        ``region``: one expression r(x, p) or a sequence of them; the mode applies where every one is
        ≥ 0 (``region=[1 - x, x + 1]`` for |x| ≤ 1). Optional; :meth:`mode_at` needs it to pick the
        mode of a state, as :func:`orbits.census` does for the starts of an :class:`orbits.Box`.
        """
        self._check_new_name(name, self.modes, "mode")
        lift = None
        if self.forcing is not None:
            # the phase runs at rate 1 in every mode: the user gives the other states' fields
            entries = [rhs[i] for i in range(rhs.numel())] if isinstance(rhs, ca.SX) else list(rhs)
            if len(entries) == self.n and self._is_one(entries[-1]):
                entries = entries[:-1]  # a field built from the system's own (a sliding mode's), phase rate 1
            if len(entries) != self.n - 1:
                raise ModelError(f"mode {name!r} of forced system {self.name!r} needs {self.n - 1} expressions, one "
                                 f"per state but the phase (whose rate is 1), got {len(entries)}")
            rhs = entries + [1]
        f = self._column(rhs, self.n, f"right-hand side of mode {name!r}")
        A, b = _affine_parts(f, self.x, self.p, self._sample_params())
        if A is None and self.forcing is not None:
            lift = lifted(f, self.x, self.p, self.forcing, self._sample_params())
        r = None
        if region is not None:
            entries = list(region) if isinstance(region, (list, tuple)) else [region]
            if not entries:
                raise ModelError(f"region of mode {name!r} is an empty list; give expressions r(x, p) >= 0, or None")
            r = self._column(entries, len(entries), f"region of mode {name!r}")
        mode = Mode(name, f, A, b, r, lift)
        self.modes[name] = mode
        self._changed()
        return mode

    def add_event(self, name: str, guard: Expr, direction: int = 0) -> Event:
        """Add event ``name``: guard h(x, p) crossing zero; direction +1 (rising), -1 (falling), 0 (either)."""
        self._check_new_name(name, self.events, "event")
        if direction not in (-1, 0, 1):
            raise ModelError(f"direction of event {name!r} must be -1, 0 or +1, got {direction!r}")
        h = self._column(guard, 1, f"guard of event {name!r}")
        event = Event(name, h, int(direction))
        self.events[name] = event
        self._changed()
        return event

    def add_transition(
        self,
        mode: str,
        event: str,
        to: str,
        reset: Sequence[Expr] | Mapping[str, Expr] | ca.SX | None = None,
        condition: Expr | None = None,
    ) -> Transition:
        """Add the transition (mode, event) → to.

        ``reset`` is the new state g(x, p): a full sequence of n expressions, or a mapping
        ``{state name: expression}`` for the states that change (the rest are kept). ``condition``
        c(x, p) selects this transition when c ≥ 0; one event may have several transitions from a
        mode only if each has a condition.
        """
        self.mode(mode)
        self.event(event)
        self.mode(to)
        if reset is None:
            g, identity = self.x, True
        elif isinstance(reset, Mapping):
            entries = list(self.states)
            for key, value in reset.items():
                entries[self.states.index(key)] = value
            g, identity = self._column(entries, self.n, f"reset of ({mode}, {event})"), False
        else:
            g, identity = self._column(reset, self.n, f"reset of ({mode}, {event})"), False
        c = None if condition is None else self._column(condition, 1, f"condition of ({mode}, {event}) → {to}")
        siblings = self.transitions_from(mode, event)
        if siblings and (c is None or any(t.condition is None for t in siblings)):
            raise ModelError(
                f"({mode!r}, {event!r}) already has a transition to {siblings[0].to!r}; several transitions "
                "on one event need a condition each (condition=c(x, p), taken where c ≥ 0)"
            )
        if any(t.to == to for t in siblings):
            raise ModelError(f"transition ({mode!r}, {event!r}) → {to!r} exists already")
        tr = Transition(mode, event, to, g, c, identity)
        self.transitions.append(tr)
        self._changed()
        return tr

    def add_sliding_mode(self, name: str, surface: Expr, below: str, above: str) -> SlidingMode:
        """Build the Filippov sliding motion on the surface h(x, p) = 0 between two modes.

        ``below`` is the mode of the region h < 0 (field f⁻), ``above`` that of h > 0 (field f⁺).
        With σ± = h_x f±, the surface attracts from both sides where σ⁻ > 0 > σ⁺, and there the
        motion follows the sliding field (Filippov's convex combination, Utkin's equivalent control)

            f_s = (σ⁻ f⁺ − σ⁺ f⁻) / (σ⁻ − σ⁺),      h_x f_s = 0.

        Created, with the names derived from ``name``:

        - mode ``name`` with field f_s;
        - event ``name.up`` (h rising): below → above where σ⁺ ≥ 0, below → sliding where σ⁺ ≤ 0;
        - event ``name.down`` (h falling): above → below where σ⁻ ≤ 0, above → sliding where σ⁻ ≥ 0;
        - event ``name.exit_up`` (σ⁺ rising through 0): sliding → above;
        - event ``name.exit_down`` (σ⁻ falling through 0): sliding → below.
        """
        f_minus, f_plus = self.mode(below).rhs, self.mode(above).rhs
        h = self._column(surface, 1, f"surface of sliding mode {name!r}")
        h_x = ca.jacobian(h, self.x)
        s_minus, s_plus = ca.mtimes(h_x, f_minus), ca.mtimes(h_x, f_plus)
        self.add_mode(name, (s_minus * f_plus - s_plus * f_minus) / (s_minus - s_plus))
        up, down, exit_up, exit_down = (f"{name}.{s}" for s in ("up", "down", "exit_up", "exit_down"))
        self.add_event(up, h, +1)
        self.add_event(down, h, -1)
        self.add_event(exit_up, s_plus, +1)
        self.add_event(exit_down, s_minus, -1)
        self.add_transition(below, up, above, condition=s_plus)
        self.add_transition(below, up, name, condition=-s_plus)
        self.add_transition(above, down, below, condition=-s_minus)
        self.add_transition(above, down, name, condition=s_minus)
        self.add_transition(name, exit_up, above)
        self.add_transition(name, exit_down, below)
        sliding = SlidingMode(name, h, below, above, up, down, exit_up, exit_down)
        self.sliding_modes[name] = sliding
        return sliding

    def add_impact(self, name: str, gap: Expr, position: str, velocity: str, restitution: Expr, mode: str, *,
                   stick: bool = True, time_scale: Expr | None = None):
        """Build an impact surface h(x, p) = 0 of free-flight mode ``mode``: bounces, sticking, release.

        In ``mode`` (field f) the body keeps the gap h ≥ 0; h is a function of the positions and may depend
        on a phase or clock state, so the surface may move (h = z − A sin ωθ with θ' = 1). With the relative
        velocity and acceleration in free flight ḣ = h_x f and ḧ = ḣ_x f (see :mod:`orbits.impacts`):

        - event ``name`` (h falling through 0): ``mode`` → ``mode`` with Newton's law of restitution in the
          surface's frame, ḣ⁺ = −r ḣ⁻, i.e. v⁺ = v⁻ − (1 + r) ḣ⁻ / (∂ḣ/∂v);
        - with ``stick=True``, mode ``<name>_stick`` with the field f_s = f − e_v ḧ / (∂ḣ/∂v), in which the
          body moves with the surface (ḣ ≡ 0), entered from ``mode`` where the relative velocity after the
          impact, −r ḣ⁻, is zero (a plastic impact, a tangential arrival, or the accumulation point of a
          chattering sequence, which the simulator reaches in closed form);
        - event ``<name>_release`` (ḧ rising through 0: the contact force changes sign):
          ``<name>_stick`` → ``mode``, with the state projected onto h = ḣ = 0.

        Parameters
        ----------
        name
            the impact event's name (and the prefix of the sticking mode and the release event).
        gap
            h(x, p), ≥ 0 where the motion is admissible; independent of ``velocity``.
        position
            the state h depends on and the impact does not change (the body's coordinate along the
            normal); the release's projection corrects it by a Newton step q ← q − h/h_q.
        velocity
            the state the impact changes; ḣ must be affine in it with ∂ḣ/∂v ≠ 0.
        restitution
            r in [0, 1], a number or an expression of the parameters.
        mode
            the free-flight mode.
        stick
            build the sticking mode and its release. Without it, impacts that accumulate (complete
            chattering) raise :class:`orbits.ZenoError` in a simulation.
        time_scale
            the surface's time scale τ_s(p) (1/ω for a surface oscillating at ω), a number or an
            expression of the parameters: the simulator's event search resolves it, and the closed form of the
            accumulation is applied only once the chatter is short against it. Default: 1/ω of the forcing
            when the gap depends on a forced system's phase, else none (a fixed surface).

        Returns
        -------
        orbits.impacts.Impact
            the names and expressions built; also in ``system.impacts[name]``.

        Notes
        -----
        The sticking mode has only the release among its transitions: add the others it needs yourself
        (a clock's tick: ``add_transition(f"{name}_stick", "tick", f"{name}_stick", reset=...)``).
        """
        from .impacts import build_impact  # impacts builds on this module

        self.mode(mode)
        self._check_new_name(name, self.events, "event")
        h = self._column(gap, 1, f"gap of impact {name!r}")
        r = self._column(restitution, 1, f"restitution of impact {name!r}")
        tau = None if time_scale is None else self._column(time_scale, 1, f"time_scale of impact {name!r}")
        return build_impact(self, name, h, position, velocity, r, mode, bool(stick), tau)

    # ------------------------------------------------------------------ queries
    def mode(self, name: str) -> Mode:
        """The mode called ``name`` (a clear error if there is none)."""
        try:
            return self.modes[name]
        except (KeyError, TypeError):
            raise ModelError(f"unknown mode {name!r} in system {self.name!r}; modes: {list(self.modes)}") from None

    def event(self, name: str) -> Event:
        """The event called ``name`` (a clear error if there is none)."""
        try:
            return self.events[name]
        except (KeyError, TypeError):
            raise ModelError(f"unknown event {name!r} in system {self.name!r}; events: {list(self.events)}") from None

    def transitions_from(self, mode: str, event: str | None = None) -> list[Transition]:
        """Transitions leaving ``mode`` (on ``event`` only, if given), in the order they were added."""
        return [t for t in self.transitions if t.mode == mode and (event is None or t.event == event)]

    def live_events(self, mode: str) -> tuple[str, ...]:
        """Events that end a segment in ``mode``: those with a transition out of it, in definition order."""
        names = {t.event for t in self.transitions_from(mode)}
        return tuple(e for e in self.events if e in names)

    def param_values(self, overrides: Mapping[str, float] | None = None) -> np.ndarray:
        """The numeric parameter vector: defaults, replaced by ``overrides`` (names checked, values finite)."""
        values = dict(self.defaults)
        if overrides is not None and not isinstance(overrides, Mapping):
            raise ModelError(f"params must be a mapping {{name: value}} of overrides, got {overrides!r}")
        for key, value in (overrides or {}).items():
            if key not in values:
                raise ModelError(f"unknown parameter {key!r} for system {self.name!r}; parameters: {list(values)}")
            values[key] = finite_number(value, f"parameter {key!r}")
        return np.array([values[k] for k in self.params.names], dtype=float)

    def param_dict(self, values: np.ndarray | Mapping[str, float] | None = None) -> dict[str, float]:
        """Parameters as ``{name: value}`` from a vector or overrides (defaults fill the rest)."""
        if values is None or isinstance(values, Mapping):
            values = self.param_values(values)
        return {k: float(v) for k, v in zip(self.params.names, values)}

    def state_vector(self, x0, what: str = "initial state") -> np.ndarray:
        """``x0`` as a float vector of length n, or a clear error. A forced system also takes the other
        states alone: the phase is then 0 (the start is at a clock instant)."""
        try:
            x = np.asarray(x0, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            raise ModelError(f"{what} must be {self.n} numbers ({', '.join(self.states.names)}); got {x0!r}") from None
        if self.forcing is not None and x.size == self.n - 1:
            x = np.append(x, 0.0)
        if x.size != self.n:
            raise ModelError(
                f"{what} has {x.size} entries but system {self.name!r} has {self.n} states "
                f"({', '.join(self.states.names)})"
            )
        if not np.all(np.isfinite(x)):
            raise ModelError(f"{what} must be finite; got {x.tolist()}")
        return x

    def region_margins(self, mode: str, x: np.ndarray, p: np.ndarray) -> np.ndarray:
        """The values r_i(x, p) of ``mode``'s declared region (inside where all are ≥ 0); empty if it declares none.

        ``p`` is the parameter vector (:meth:`param_values`)."""
        m = self.mode(mode)
        if m.region is None:
            return np.zeros(0)
        f = self.cached(("region", mode), lambda: ca.Function(f"region_{list(self.modes).index(mode)}",
                                                              [self.x, self.p], [m.region]))
        return np.array(f(np.asarray(x, float), np.asarray(p, float)), dtype=float).ravel()

    @property
    def units(self) -> dict[str, str]:
        """``{name: unit}`` of the states and parameters that declare one (a copy; see the class docstring)."""
        return dict(self._units)

    @property
    def time_unit(self) -> str:
        """The unit of time (``""`` when none is declared)."""
        return self._time_unit

    def unit(self, name: str) -> str:
        """The unit of state or parameter ``name``; ``""`` when it declares none.

        Raises
        ------
        ModelError
            ``name`` is neither a state nor a parameter.
        """
        return unit_in(self._units, name, self.states.names, self.params.names, f"system {self.name!r}")

    def fingerprint(self) -> dict[str, list[str]]:
        """The names that identify the system's structure (states, parameters, modes, events), kept in saved files."""
        return {"states": list(self.states.names), "params": list(self.params.names), "modes": list(self.modes),
                "events": list(self.events)}

    def affine_parts(self, mode: str, params: Mapping[str, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(A, b) of an affine mode, ẋ = A x + b, at ``params`` (defaults for those not given).

        Returns
        -------
        A : (n, n) array
        b : (n,) array

        Raises
        ------
        ModelError
            the mode is not affine, or a parameter is unknown.
        """
        from .functions import functions_of  # functions builds on this module

        if not self.mode(mode).affine:
            raise ModelError(f"mode {mode!r} of system {self.name!r} is not affine in the states; it has no (A, b)")
        A, b = functions_of(self).affine_parts(mode)(self.param_values(params))
        return np.array(A, dtype=float), np.array(b, dtype=float).ravel()

    def mode_at(self, x, params: Mapping[str, float] | None = None) -> str:
        """The mode whose declared region (``add_mode(..., region=...)``) holds state ``x``.

        Raises :class:`ModelError` when no mode declares a region, when none holds x, or when several
        do (x on a boundary between them). Modes without a region (sliding modes) are never chosen.
        """
        xv = self.state_vector(x, "state x")
        p = self.param_values(params)
        regional = [m.name for m in self.modes.values() if m.region is not None]
        if not regional:
            raise ModelError(f"no mode of system {self.name!r} declares a region: add_mode(name, rhs, region=[...]) "
                             "says where each mode applies, or give starts as (x0, mode) pairs")
        inside = [name for name in regional if bool(np.all(self.region_margins(name, xv, p) >= 0))]
        if len(inside) != 1:
            what = "no mode's region holds it" if not inside else f"it lies in the regions of {inside}"
            raise ModelError(f"cannot pick the mode of x = {xv.tolist()} in system {self.name!r}: {what}; give the "
                             "start as an (x0, mode) pair, or move it off the boundary")
        return inside[0]

    def reversed(self) -> HybridSystem:
        """The time-reversed system: ẋ = −f_m(x, p), guards with flipped directions, resets inverted.

        See :func:`orbits.reversal.reversed_system`; what could not be reversed (sliding modes,
        resets without an inverse) is listed in ``.reversal.skipped`` of the result.
        """
        from .reversal import reversed_system

        rev = reversed_system(self)
        rev._units, rev._time_unit = dict(self._units), self._time_unit  # same states, parameters and time
        return rev

    def __getstate__(self) -> dict:
        # CasADi SX pickles only inside a pickle context, which also keeps the identity of the symbols
        # shared by all expressions; the cache is rebuilt on first use.
        import pickle

        state = {k: v for k, v in self.__dict__.items() if k != "cached"}
        with ca.global_pickle_context():
            return {"blob": pickle.dumps(state)}

    def __setstate__(self, state: dict) -> None:
        import pickle

        with ca.global_unpickle_context():
            self.__dict__.update(pickle.loads(state["blob"]))
        self.__dict__.setdefault("_units", {})  # pickled before systems had units
        self.__dict__.setdefault("_time_unit", "")
        self.__dict__.setdefault("forcing", None)  # pickled before systems had forcing
        self.__dict__.setdefault("impacts", {})  # pickled before systems had impacts
        self.cached = Memo()

    def __repr__(self) -> str:
        return (
            f"HybridSystem({self.name!r}, states={list(self.states.names)}, params={self.defaults}, "
            f"modes={list(self.modes)}, events={list(self.events)}, transitions={len(self.transitions)})"
        )

    # ------------------------------------------------------------------ internals
    def _changed(self) -> None:
        self.cached.clear()

    def _check_new_name(self, name, table, kind) -> None:
        if not isinstance(name, str) or not name:
            raise ModelError(f"{kind} name must be a non-empty string, got {name!r}")
        if name in table:
            raise ModelError(f"{kind} {name!r} is defined already in system {self.name!r}")

    def _column(self, expr, size: int, what: str) -> ca.SX:
        return as_column(expr, size, what, list(self.states) + list(self.params), self.name)

    def _is_one(self, expr) -> bool:
        """Whether ``expr`` (of the states and parameters) is identically 1, checked at random points: a
        combination of fields with the phase rate 1, as a Filippov sliding field, keeps it 1."""
        e = self._column(expr, 1, "the phase's rate")
        check = ca.Function("is_one", [self.x, self.p], [e])
        rng = np.random.default_rng(7)
        return all(abs(float(check(rng.standard_normal(self.n), pv)) - 1.0) <= 1e-12 for pv in self._sample_params()
                   for _ in range(3))

    def _sample_params(self) -> list[np.ndarray]:
        base = np.array([self.defaults[k] for k in self.params.names], dtype=float)
        rng = np.random.default_rng(12345)
        return [base] + [base * (1 + 0.1 * rng.standard_normal(base.size)) + 0.01 * rng.standard_normal(base.size)
                         for _ in range(2)]


def as_column(expr, size: int, what: str, allowed: Sequence[ca.SX], owner: str) -> ca.SX:
    """``expr`` as an SX column of ``size`` entries in the symbols ``allowed`` only (a clear error otherwise)."""
    try:
        if isinstance(expr, (ca.SX, ca.DM, int, float, np.ndarray)) and not isinstance(expr, bool):
            col = ca.SX(expr)
        else:
            col = ca.vertcat(*[ca.SX(e) for e in expr])
    except (TypeError, NotImplementedError, RuntimeError):
        kinds = sorted({type(e).__name__ for e in (expr if isinstance(expr, (list, tuple)) else [expr])})
        raise ModelError(f"{what} must be CasADi SX expressions or numbers (built from the system's states and "
                         f"params), got {', '.join(kinds)}: {expr!r}") from None
    constants = [float(ca.evalf(col[i])) for i in range(col.numel()) if col[i].is_constant()]
    if not all(np.isfinite(constants)):
        raise ModelError(f"{what} holds a non-finite number ({expr!r}); give finite values")
    if col.is_row() and col.numel() == size:
        col = col.T
    if col.shape != (size, 1):
        raise ModelError(f"{what} has shape {col.shape}; expected {size} entr{'y' if size == 1 else 'ies'}")
    foreign = [s.name() for s in ca.symvar(col) if not any(ca.is_equal(s, a) for a in allowed)]
    if foreign:
        raise ModelError(
            f"{what} uses symbols that are not states or parameters of {owner!r}: {foreign}; "
            "build expressions from its states and params"
        )
    return col


def _unit_text(unit, what: str) -> str:
    """A unit as a string ('' for None), or a clear error."""
    if unit is None:
        return ""
    if not isinstance(unit, str):
        raise ModelError(f"{what} must be a string such as 'm/s', got {unit!r}")
    return unit.strip()


def unit_in(units: Mapping[str, str], name: str, states: Sequence[str], params: Sequence[str], owner: str) -> str:
    """The unit of ``name`` in ``units`` (``""`` when it declares none); a ModelError unless ``name`` is one of
    ``owner``'s states or parameters."""
    if name not in states and name not in params:
        raise ModelError(f"{name!r} is neither a state nor a parameter of {owner}; states: {list(states)}, "
                         f"parameters: {list(params)}")
    return units.get(name, "")


def checked_units(units: Mapping[str, str] | None, names: Sequence[str], owner: str) -> dict[str, str]:
    """``units`` checked against the state and parameter ``names``, in their order, without empty units."""
    if units is None:
        return {}
    if not isinstance(units, Mapping):
        raise ModelError(f"units must be a mapping {{state or parameter name: unit}}, e.g. units={{'x': 'm'}}, "
                         f"got {units!r}")
    unknown = [k for k in units if k not in names]
    if unknown:
        hint = " (give the unit of time as time_unit=...)" if "time" in unknown else ""
        raise ModelError(f"units name {unknown}, which are neither states nor parameters of system {owner!r}; "
                         f"known: {list(names)}{hint}")
    texts = {k: _unit_text(units[k], f"unit of {k!r}") for k in names if k in units}
    return {k: v for k, v in texts.items() if v}


def finite_number(value, what: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ModelError(f"{what} must be a number, got {value!r}") from None
    if not math.isfinite(v):
        raise ModelError(f"{what} must be finite, got {v}")
    return v


def _affine_parts(f: ca.SX, x: ca.SX, p: ca.SX, param_samples: list[np.ndarray]) -> tuple[ca.SX | None, ca.SX | None]:
    """(A(p), b(p)) with f = A(p) x + b(p) when f is affine in x, else (None, None)."""
    n = x.numel()
    J = ca.jacobian(f, x)
    A = ca.substitute(J, x, ca.DM.zeros(n))
    b = ca.substitute(f, x, ca.DM.zeros(n))
    if not ca.depends_on(J, x):
        return A, b
    # The graph depends on x, but the function may still be affine (cancellations SX does not see):
    # test the identity f(x, p) = A(p) x + b(p) at random points.
    check = ca.Function("affine_check", [x, p], [f, ca.mtimes(A, x) + b])
    rng = np.random.default_rng(2024)
    for pv in param_samples:
        for _ in range(3):
            xv = rng.standard_normal(n) * 3.0
            fv, av = (np.array(v, dtype=float).ravel() for v in check(xv, pv))
            if not (np.all(np.isfinite(fv)) and np.all(np.isfinite(av))):
                return None, None
            if np.max(np.abs(fv - av)) > 1e-9 * (1.0 + np.max(np.abs(fv))):
                return None, None
    return A, b
