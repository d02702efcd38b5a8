"""`Branch`: the points of a continued family of orbits, its events, and how to keep and show them.

A point carries the full parameter vector, the shooting unknowns z = (x_1…x_N, T_1…T_N) with the
signature they belong to, the non-trivial multipliers, the amplitude (peak-to-peak of each state
over the segment starts and the interior samples), the values of the test functions of
:mod:`orbits.events`, and the curve's tangent. Its stability has three states: ``stable`` (every
|μ_i| < 1 − NEUTRAL_TOL), ``unstable`` (some |μ_i| > 1 + NEUTRAL_TOL) and ``neutral`` (the largest
|μ_i| is 1 within NEUTRAL_TOL, as at a located fold, period doubling or Neimark–Sacker point).
``branch.frame`` tabulates the points; ``save``/``load`` write and read a CSV of the frame beside a
JSON file that holds everything. Points, events and branches are frozen once built.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

import numpy as np

from .errors import ModelError
from .events import label_of, marker_of
from .files import atomic_write, check_fingerprint, read_saved, result_path
from .orbit import Orbit
from .shooting import split_nodes
from .signature import Signature, transitions_of
from .stops import Stop
from .system import HybridSystem

FORMAT = "orbits.branch/1"
NEUTRAL_TOL = 1e-6
"""|μ| within this of 1 is neutral. Multipliers on exact flows are accurate to about 1e-10, and a located
fold, period doubling or Neimark–Sacker point puts one on the unit circle to about 1e-9 (events located
to 1e-10 in the parameter); a regular point of a branch is farther than 1e-6 from the circle unless it is
within about 1e-6 of such an event."""
STABILITY = ("stable", "unstable", "neutral", "unknown")


def stability_of(multipliers: np.ndarray) -> str:
    """``stable``, ``unstable``, ``neutral`` (see NEUTRAL_TOL) or ``unknown`` (multipliers not finite)."""
    mu = np.abs(np.asarray(multipliers, dtype=complex))
    if mu.size == 0:
        return "stable"
    if not np.all(np.isfinite(mu)):
        return "unknown"
    top = float(np.max(mu))
    return "stable" if top < 1.0 - NEUTRAL_TOL else "unstable" if top > 1.0 + NEUTRAL_TOL else "neutral"


@dataclass(frozen=True, eq=False)
class BranchPoint:
    """One orbit on a curve (see the module docstring). ``z`` is the solver's vector for the
    signature's shooting problem with sub-arc ``nodes`` (see :class:`orbits.ShootingProblem`);
    ``p`` the parameter vector in the order of ``names``; ``value`` the curve's coordinate (the
    continued parameter; a codim-2 curve's second parameter)."""

    p: np.ndarray
    names: tuple[str, ...]
    value: float
    states: np.ndarray
    durations: np.ndarray
    z: np.ndarray
    signature: Signature
    multipliers: np.ndarray
    amplitude: np.ndarray
    tests: MappingProxyType
    residual: float
    tangent: np.ndarray | None = None
    nodes: tuple[int, ...] | None = None

    def __post_init__(self):
        object.__setattr__(self, "tests", MappingProxyType(dict(self.tests)))
        for name in ("p", "states", "durations", "z", "multipliers", "amplitude", "tangent"):
            a = getattr(self, name)
            if a is not None:
                a = np.array(a)
                a.flags.writeable = False
                object.__setattr__(self, name, a)

    @property
    def params(self) -> dict[str, float]:
        """{name: value} of every parameter at this point."""
        return dict(zip(self.names, (float(v) for v in self.p)))

    @property
    def period(self) -> float:
        return float(np.sum(self.durations))

    @property
    def stability(self) -> str:
        """``stable``, ``unstable``, ``neutral`` or ``unknown`` (see :func:`stability_of`)."""
        return stability_of(self.multipliers)

    @property
    def is_stable(self) -> bool:
        """True when every non-trivial multiplier lies inside the unit circle by more than NEUTRAL_TOL."""
        return self.stability == "stable"

    def orbit(self, system: HybridSystem) -> Orbit:
        """This point as an :class:`Orbit` (not re-verified), with its sub-arc start states."""
        arcs = split_nodes(self.z, self.nodes, system.n) if self.nodes is not None else None
        return Orbit(system, self.signature, self.states, self.durations, self.p, self.residual, arcs)

    def to_dict(self) -> dict:
        return {"params": self.p.tolist(), "names": list(self.names), "value": self.value,
                "states": self.states.tolist(), "durations": self.durations.tolist(), "z": self.z.tolist(),
                "signature": self.signature.as_list(), "multipliers": [[m.real, m.imag] for m in self.multipliers],
                "amplitude": self.amplitude.tolist(), "tests": dict(self.tests), "residual": self.residual,
                "tangent": None if self.tangent is None else self.tangent.tolist(),
                "nodes": None if self.nodes is None else list(self.nodes)}

    @classmethod
    def from_dict(cls, d: dict, names: tuple[str, ...] | None = None) -> BranchPoint:
        p = np.array(d["params"], float)
        names = tuple(d.get("names") or names or (f"p{i}" for i in range(p.size)))
        return cls(p, names, float(d["value"]), np.array(d["states"], float),
                   np.array(d["durations"], float), np.array(d["z"], float), Signature(d["signature"]),
                   np.array([complex(a, b) for a, b in d["multipliers"]]), np.array(d["amplitude"], float),
                   {k: float(v) for k, v in d["tests"].items()}, float(d["residual"]),
                   None if d.get("tangent") is None else np.array(d["tangent"], float),
                   None if d.get("nodes") is None else tuple(d["nodes"]))


@dataclass(frozen=True, eq=False)
class BranchEvent:
    """A located event: its ``kind`` (see :data:`orbits.events.KINDS`), the parameter value, the point
    there, the segment and guard concerned, a description, and the name of its test function."""

    kind: str
    parameter: str
    value: float
    point: BranchPoint
    segment: int | None = None
    guard: str | None = None
    detail: str = ""
    test: str = ""
    system: HybridSystem | None = field(default=None, repr=False, compare=False)
    located: bool = True
    """False for a sign change that could not be located (``detail`` says why; ``value`` is where it was seen)."""

    @property
    def label(self) -> str:
        """The short label drawn on figures (``LP``, ``G``, …; a user event's name)."""
        return label_of(self.kind, self.test)

    @property
    def marker(self) -> str:
        return marker_of(self.kind)

    @property
    def orbit(self) -> Orbit | None:
        """The orbit at the event (None without the system, e.g. after ``load`` without one)."""
        return None if self.system is None else self.point.orbit(self.system)

    def to_dict(self) -> dict:
        return {"kind": self.kind, "parameter": self.parameter, "value": self.value, "segment": self.segment,
                "guard": self.guard, "detail": self.detail, "test": self.test, "located": self.located,
                "point": self.point.to_dict()}

    @classmethod
    def from_dict(cls, d: dict, system: HybridSystem | None, names: tuple[str, ...] | None = None) -> BranchEvent:
        return cls(d["kind"], d["parameter"], float(d["value"]), BranchPoint.from_dict(d["point"], names),
                   d.get("segment"), d.get("guard"), d.get("detail", ""), d.get("test", ""), system,
                   bool(d.get("located", True)))


class Branch:
    """A continued family of orbits: ``points`` in order along the branch, ``events`` located on it,
    ``stops`` ({"forward"/"backward": :class:`orbits.Stop`}) saying why each end stopped, and the
    ``parameter`` that was continued. Frozen: points and events are tuples, stops a read-only mapping.

    Subclasses (curves of other problems) name their saved ``FORMAT`` and add their own fields through
    ``to_dict`` and ``fields_of``."""

    FORMAT = FORMAT

    def __init__(self, system: HybridSystem | None, parameter: str, points, events, stops):
        self.__dict__.update(system=system, parameter=parameter, points=tuple(points), events=tuple(events),
                             stops=MappingProxyType({k: v if isinstance(v, Stop) else Stop.from_dict(v)
                                                     for k, v in dict(stops).items()}))

    def __setattr__(self, name, value):
        raise AttributeError(f"a {type(self).__name__} is frozen; build a new one instead of setting {name!r}")

    def __len__(self) -> int:
        return len(self.points)

    def _repr_html_(self) -> str:
        from .notebook import card

        name = self.system.name if self.system is not None else "?"
        values = self.values
        return card(f"{type(self).__name__} of {name} in {self.parameter}", [
            ("points", f"{len(self.points)}"), (self.parameter, f"{values.min():.10g} … {values.max():.10g}"
                                                if values.size else "—"),
            ("events", "; ".join(f"{e.kind} at {e.value:.10g}" for e in self.events) or "none"),
            *[(f"{side} end", str(stop)) for side, stop in self.stops.items()]],
            (lambda ax: self.plot("period", ax=ax)) if len(self.points) >= 2 else None)

    def __repr__(self) -> str:
        kinds = ", ".join(f"{e.kind}@{e.value:.8g}" for e in self.events)
        return (f"{type(self).__name__}({self.parameter}: {len(self.points)} points, events [{kinds}], "
                f"stops {({k: str(v) for k, v in self.stops.items()})})")

    @property
    def values(self) -> np.ndarray:
        return np.array([p.value for p in self.points])

    def at(self, value: float) -> Orbit:
        """The orbit of this branch at exactly ``parameter`` = ``value``, corrected onto the curve from the
        two points that bracket it and verified (the first such pair along the branch where it folds).

        Raises
        ------
        ModelError
            ``value`` lies outside the values the branch covers, or the branch has no system.
        OrbitNotFound
            the corrector does not converge there.
        """
        from .continuation import orbit_at
        from .system import finite_number

        return orbit_at(self, finite_number(value, f"the value of {self.parameter}"))

    def brackets(self, value: float):
        """The pairs of consecutive points of one signature whose values bracket ``value``, in branch order
        (for :meth:`at`); a ModelError when there is no system or ``value`` lies outside the values covered."""
        what = type(self).__name__.lower()
        if self.system is None:
            raise ModelError(f"the {what} has no system (load it with {type(self).__name__}.load(path, system))")
        values = self.values
        if not (np.isfinite(value) and values.min() <= value <= values.max()):
            raise ModelError(f"{self.parameter} = {value} lies outside this {what}, which covers "
                             f"[{values.min():.12g}, {values.max():.12g}]; continue it farther first")
        pairs = [(a, b) for a, b in zip(self.points[:-1], self.points[1:])
                 if min(a.value, b.value) <= value <= max(a.value, b.value) and a.signature == b.signature
                 and a.nodes == b.nodes]
        if not pairs:
            raise ModelError(f"{self.parameter} = {value} falls where the {what} changes signature; ask for a value "
                             "on either side")
        return pairs

    def row(self, point: BranchPoint, index: int | None = None) -> dict:
        """The frame's row of one point."""
        names = self.system.states.names if self.system is not None else None
        row = {self.parameter: point.value, "period": point.period, "is_stable": point.is_stable,
               "stability": point.stability,
               "max_abs_multiplier": float(np.max(np.abs(point.multipliers))) if point.multipliers.size else 0.0,
               "signature": str(point.signature), "residual": point.residual, "point": index}
        for j, m in enumerate(point.multipliers):
            row[f"mu{j + 1}_re"], row[f"mu{j + 1}_im"] = m.real, m.imag
        for j, a in enumerate(point.amplitude):
            row[f"amplitude_{names[j] if names else j}"] = a
        for j, T in enumerate(point.durations):
            row[f"T{j + 1}"] = T
        return row

    @property
    def frame(self):
        """One row per point: parameter value, period, stability, multipliers, amplitudes, durations, signature."""
        import pandas as pd

        return pd.DataFrame([self.row(p, i) for i, p in enumerate(self.points)])

    def event_frame(self):
        """One row per event: kind, parameter value, period and stability there, segment, guard, located, detail."""
        import pandas as pd

        return pd.DataFrame([{"kind": e.kind, self.parameter: e.value, "period": e.point.period,
                              "is_stable": e.point.is_stable, "stability": e.point.stability, "segment": e.segment,
                              "guard": e.guard, "located": e.located, "detail": e.detail} for e in self.events])

    # ------------------------------------------------------------------ persistence
    def to_dict(self) -> dict:
        return {"format": self.FORMAT, "system": None if self.system is None else self.system.name,
                "fingerprint": None if self.system is None else self.system.fingerprint(),
                "parameter": self.parameter, "stops": {k: v.to_dict() for k, v in self.stops.items()},
                "points": [p.to_dict() for p in self.points], "events": [e.to_dict() for e in self.events]}

    def save(self, path: str | os.PathLike) -> tuple[Path, Path]:
        """Write ``path``.json (everything) and ``path``.csv (the frame), each atomically; the name is kept
        whole (:func:`orbits.files.result_path`)."""
        js, csv = result_path(path, ".json"), result_path(path, ".csv")
        atomic_write(js, json.dumps(self.to_dict(), indent=1))
        atomic_write(csv, self.frame.to_csv(index=False))
        return js, csv

    @classmethod
    def check_signature(cls, system, signature: Signature) -> None:
        """A SignatureError unless ``signature`` closes on ``system`` (for :meth:`load`)."""
        transitions_of(system, signature)

    @classmethod
    def fields_of(cls, data: dict) -> dict:
        """The keyword arguments beyond a Branch's that a saved ``data`` holds for this class."""
        return {}

    @classmethod
    def load(cls, path: str | os.PathLike, system: HybridSystem | None = None) -> Branch:
        """Read a result written by :meth:`save` (give ``system`` to get orbits back from points).

        Raises
        ------
        ModelError
            a missing, damaged or foreign file, or one saved from another system.
        """
        js = result_path(path, ".json")
        what = cls.__name__.lower()
        data = read_saved(js, cls.FORMAT, what)
        if system is not None:
            if data.get("fingerprint") is not None:
                check_fingerprint(data, system, js, "branch")
            elif data.get("system") not in (None, system.name):
                raise ModelError(f"{js} holds a branch of system {data['system']!r}, not {system.name!r}")
        names = None if system is None else system.params.names
        try:
            points = [BranchPoint.from_dict(p, names) for p in data["points"]]
            events = [BranchEvent.from_dict(e, system, names) for e in data["events"]]
            parameter = str(data["parameter"])
            stops = {str(k): Stop.from_dict(v) for k, v in dict(data.get("stops", {})).items()}
            fields = cls.fields_of(data)
        except (KeyError, TypeError, ValueError, AttributeError) as exc:
            raise ModelError(f"{js} is not a complete saved {what} ({type(exc).__name__}: {exc})") from None
        for i, point in enumerate(points + [e.point for e in events]):
            _check_point(point, system, js, i)
            if system is not None:
                cls.check_signature(system, point.signature)
        return cls(system, parameter, points, events, stops, **fields)

    def plot(self, y: str = "period", ax=None, label: str | None = None, **options):
        """Plot ``y`` (a column of ``frame``) against the parameter: stable solid, unstable dashed,
        neutral points marked, events marked and labelled.

        Parameters
        ----------
        y : str
            a column of :attr:`frame`.
        ax : matplotlib Axes, optional
        label : str, optional
            the branch's name in the legend.
        **options
            ``multipliers``, ``legend``, ``color`` of :func:`orbits.plotting.plot_branch`.

        Returns
        -------
        Axes, or ``(figure, (axes, multiplier_axes))`` with ``multipliers=True``.
        """
        from .plotting import plot_branch

        return plot_branch(self, y=y, ax=ax, label=label, **options)


def _check_point(point: BranchPoint, system: HybridSystem | None, path: Path, i: int) -> None:
    """A loaded point must be finite and, with a system, fit its signature and state count."""
    arrays = (point.p, point.states, point.durations, point.z)
    if not all(np.all(np.isfinite(a)) for a in arrays):
        raise ModelError(f"{path}: point {i} holds non-finite numbers; the file is damaged")
    if point.states.ndim != 2 or point.states.shape[0] != len(point.signature) or point.durations.size != len(
            point.signature):
        raise ModelError(f"{path}: point {i} has {point.states.shape} states and {point.durations.size} durations for "
                         f"a signature of {len(point.signature)} segments; the file is damaged")
    if system is not None:
        if point.states.shape[1] != system.n or point.p.size != len(system.params):
            raise ModelError(f"{path}: point {i} does not fit system {system.name!r} ({system.n} states, "
                             f"{len(system.params)} parameters)")
