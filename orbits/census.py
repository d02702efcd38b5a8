"""A census of periodic orbits: every distinct cycle found from a set of starts, stable and unstable.

One simulation answers what one start settles onto. A census searches, from many starts, for every
cycle it can verify, and says what it searched:

1. *forward*: each start is simulated until its motion settles (:func:`orbits.motion.survey`); a cycle
   reached is solved exactly (shooting, Newton polish, admissibility) — the attracting cycles;
2. *reverse*: the same start in the time-reversed system (:mod:`orbits.reversal`), whose attracting
   cycles are the forward system's repelling ones;
3. *transient*: the closest near-recurrences of both runs (the motion passes near a cycle it does not
   settle on) are shooting guesses: saddle cycles, which attract neither way, are found so;
4. *deflation*: for each signature found, Newton on the deflated equations (:mod:`orbits.deflation`)
   from every guess with that signature finds the solutions other than the known ones (nested cycles
   with one switching pattern);
5. *seed*: guesses the user supplies (describing-function seeds of a Lur'e loop, for example).

Orbits are the same when their signatures agree up to rotation and their segment start states and
durations agree to :data:`SAME_TOL` (relative); a cycle traversed k times is the cycle. Every result
is a verified :class:`~orbits.orbit.Orbit` with its multipliers. What a census cannot establish is
said by :meth:`Census.summary`: cycles whose basins miss the starts, saddle cycles whose signature
and neighbourhood no run met, anything beyond the horizon.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import partial
from pathlib import Path

import numpy as np

from .deflation import deflated_newton, rotations
from .errors import Interrupted, ModelError, NoCycleFound, OrbitNotFound, OrbitsError
from .files import atomic_write, check_fingerprint, finite_array, read_saved, result_path
from .find import refuse_centre, solve_guess, solve_settled, verified_orbit
from .guess import Guess, default_horizon
from .jobs import check_parallel, run_jobs
from .motion import Motion, at_rest, model_scale, survey
from .orbit import SAME_TOL, Orbit, relatively_close, states_close
from .reversal import forward_guess
from .settings import flag, integer
from .shooting import Shooting, nodes_for, shooting_problem
from .signature import Signature
from .simulate import Stepper
from .system import HybridSystem

FORMAT = "orbits.census/1"
DEFLATION_STARTS = 6
"""Guesses per signature from which deflated Newton is run."""
OUTCOME_KINDS = ("cycle", "equilibrium", "unbounded", "aperiodic", "centre", "undecided", "failed")


@dataclass(frozen=True)
class Box:
    """``n`` starts drawn as a scrambled Sobol set in the box lo ≤ x ≤ hi (``scipy.stats.qmc``, seeded).

    A side with lo = hi holds that state fixed. With a census, each start's mode is the one whose
    region holds it (:meth:`orbits.HybridSystem.mode_at`).
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    n: int
    seed: int = 0

    def __post_init__(self):
        try:
            lo = tuple(float(v) for v in np.atleast_1d(self.lo))
            hi = tuple(float(v) for v in np.atleast_1d(self.hi))
        except (TypeError, ValueError):
            raise ModelError(f"Box lo and hi must be sequences of numbers, got {self.lo!r} and {self.hi!r}") from None
        if len(lo) != len(hi) or not lo:
            raise ModelError(f"Box lo and hi must have the same non-zero length, got {len(lo)} and {len(hi)}")
        if not all(np.isfinite(lo + hi)) or any(a > b for a, b in zip(lo, hi)):
            raise ModelError(f"Box needs finite lo ≤ hi in every state, got lo = {list(lo)}, hi = {list(hi)}")
        if isinstance(self.n, bool) or not isinstance(self.n, (int, np.integer)) or self.n < 1:
            raise ModelError(f"Box n (the number of starts) must be a positive integer, got {self.n!r}")
        object.__setattr__(self, "seed", integer(self.seed, "Box seed", least=0))
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "n", int(self.n))

    def points(self) -> np.ndarray:
        """The starts, shape (n, len(lo))."""
        from scipy.stats import qmc

        with warnings.catch_warnings():  # n need not be a power of 2 here: balance is not needed
            warnings.simplefilter("ignore")
            u = qmc.Sobol(len(self.lo), scramble=True, seed=self.seed).random(self.n)
        lo, hi = np.array(self.lo), np.array(self.hi)
        return lo + u * (hi - lo)

    def __str__(self) -> str:
        sides = ", ".join(f"[{a:.4g}, {b:.4g}]" for a, b in zip(self.lo, self.hi))
        return f"{self.n} Sobol starts in the box {sides}"


@dataclass(frozen=True)
class Equilibrium:
    """A rest point: ``state``, its ``mode``, ``is_stable`` from the mode's eigenvalues when it lies inside
    an affine mode's region (None when they do not decide it: an eigenvalue on the imaginary axis, on a
    switching surface, in sliding). ``continuum``: the mode's A is singular and the point stands for the
    whole set of rest points A x + b = 0 in the region (a segment of equilibria), every start that reached
    any of them counted here."""

    state: np.ndarray
    mode: str
    is_stable: bool | None
    continuum: bool = False


@dataclass(frozen=True)
class Outcome:
    """What the census saw from one start: ``kind`` (:data:`OUTCOME_KINDS`) of the forward motion, the
    cycle or equilibrium index it reached, the forward ``message``, the ``reverse`` run's kind or why it
    was skipped, the Lyapunov estimate (λ, 2σ) for aperiodic motion, and where the run ended (``end``, ``end_mode``)."""

    start: np.ndarray
    mode: str
    kind: str
    cycle: int | None
    equilibrium: int | None
    message: str
    reverse: str
    lyapunov: tuple[float, float] | None = None
    end: np.ndarray | None = None
    """Where the forward run ended: its rest or limit point for an equilibrium, else its last state."""
    end_mode: str | None = None

    @property
    def label(self) -> str:
        if self.kind == "cycle" and self.cycle is not None:
            return f"cycle {self.cycle}"
        if self.kind == "equilibrium" and self.equilibrium is not None:
            return f"equilibrium {self.equilibrium}"
        return self.kind


@dataclass(frozen=True)
class Census:
    """The result of :func:`census` (see the module docstring).

    ``cycles`` (verified :class:`Orbit`), ``sources`` (per cycle, which sources found it),
    ``equilibria``, ``outcomes`` (one per start), ``searched`` (what was searched, in words and numbers)
    and ``notes`` (what was skipped or failed, once each).
    """

    system: HybridSystem
    params: dict
    cycles: tuple[Orbit, ...]
    sources: tuple[tuple[str, ...], ...]
    equilibria: tuple[Equilibrium, ...]
    outcomes: tuple[Outcome, ...]
    searched: dict
    notes: tuple[str, ...] = field(default=())
    surveys: tuple[dict, ...] = field(default=(), repr=False)
    """Of a partial census only: what each start surveyed gave, by start index, so that a resumed run
    (``census(..., resume=this)``) adds the other starts and assembles the whole as one run would."""

    @property
    def is_partial(self) -> bool:
        """True for the census of an interrupted run: not every start was surveyed, and neither seeds, folds nor
        deflation were run."""
        return self.searched.get("surveyed", self.searched["n_starts"]) < self.searched["n_starts"]

    @property
    def attracting(self) -> tuple[int, ...]:
        """Indices of the stable cycles."""
        return tuple(i for i, c in enumerate(self.cycles) if c.is_stable)

    @property
    def basin_fractions(self) -> dict[str, float]:
        """Fraction of the starts per outcome label (``"cycle 0"``, ``"equilibrium 1"``, ``"unbounded"``, …)."""
        labels = [o.label for o in self.outcomes]
        return {k: labels.count(k) / len(labels) for k in dict.fromkeys(labels)}

    @property
    def frame(self):
        """One row per cycle: period, stability, largest multiplier modulus, segments, signature, sources, basin."""
        import pandas as pd

        basins = self.basin_fractions
        rows = [{"cycle": i, "period": c.period, "is_stable": c.is_stable,
                 "max_multiplier": float(np.max(np.abs(c.multipliers), initial=0.0)), "n_segments": len(c.signature),
                 "signature": str(c.signature), "sources": ", ".join(src), "basin_fraction": basins.get(f"cycle {i}", 0.0)}
                for i, (c, src) in enumerate(zip(self.cycles, self.sources))]
        return pd.DataFrame(rows, columns=["cycle", "period", "is_stable", "max_multiplier", "n_segments", "signature",
                                           "sources", "basin_fraction"])

    def _repr_html_(self) -> str:
        from .notebook import card

        names = self.system.states.names
        rows = [("searched", self.summary())] + [
            (f"cycle {i}", f"period {c.period:.10g}, {'stable' if c.is_stable else 'unstable'}, "
                           f"{len(c.signature)} segments, found by {', '.join(src)}")
            for i, (c, src) in enumerate(zip(self.cycles, self.sources))]
        return card(f"Census of {self.system.name}", rows,
                    (lambda ax: self.plot(names[0], names[1], ax=ax)) if len(names) >= 2 else None)

    def summary(self) -> str:
        """One sentence: what was searched, what was found, and what that does not exclude."""
        s = self.searched
        found = [f"{'stable' if c.is_stable else 'unstable'} cycle of period {c.period:.6g}" for c in self.cycles]
        kinds = {k: sum(o.kind == k for o in self.outcomes) for k in OUTCOME_KINDS}
        fates = ", ".join(f"{v} {k}" for k, v in kinds.items() if v)
        skipped = f"; reverse time skipped: {'; '.join(s['reverse_skipped'])}" if s["reverse_skipped"] else ""
        what = (f"{len(self.cycles)} isolated cycle{'s' if len(self.cycles) != 1 else ''} ({'; '.join(found)})"
                if found else "no isolated periodic orbit")
        if kinds["centre"]:
            what += (f" ({kinds['centre']} start{'s' if kinds['centre'] != 1 else ''} lie on a centre: a continuum of "
                     "cycles, none isolated)")
        if self.is_partial:
            return (f"Partial census of {self.system.name!r} at {self.params} (interrupted): {s['surveyed']} of "
                    f"{s['starts']} surveyed, forward{' and in reverse time' if s['reverse'] else ''} to t = "
                    f"{s['t_max']:.6g}, no seeds, folds or deflation; found so far {what} and {len(self.equilibria)} "
                    f"equilibri{'a' if len(self.equilibria) != 1 else 'um'}; resume it to complete the search.")
        return (f"Census of {self.system.name!r} at {self.params}: {s['starts']}, each simulated to t = "
                f"{s['t_max']:.6g} forward{' and in reverse time' if s['reverse'] else ''}, with transient "
                f"near-recurrences, {s['seeds']} user seeds and deflation on {s['deflated']} signature"
                f"{'s' if s['deflated'] != 1 else ''}{skipped}; found {what} and {len(self.equilibria)} "
                f"equilibri{'a' if len(self.equilibria) != 1 else 'um'}; the starts went: {fates}. This does not "
                "exclude cycles whose basins miss these starts, saddle cycles that no run passed near, or motions "
                "slower than the horizon.")

    def plot(self, x: str, y: str, ax=None):
        """Phase portrait in the states ``x`` and ``y``: cycles solid (stable) or dashed (unstable),
        equilibria as crosses, starts coloured by outcome."""
        import matplotlib.pyplot as plt

        ix, iy = self.system.states.index(x), self.system.states.index(y)
        ax = ax or plt.subplots(figsize=(6.5, 5))[1]
        labels = sorted({o.label for o in self.outcomes})
        colours = plt.cm.tab10(np.linspace(0, 1, 10))
        for k, lab in enumerate(labels):
            pts = np.array([o.start for o in self.outcomes if o.label == lab])
            ax.scatter(pts[:, ix], pts[:, iy], s=9, color=colours[k % 10], alpha=0.6, label=f"starts → {lab}")
        for i, c in enumerate(self.cycles):
            _, X = c.sample(600)
            ax.plot(X[:, ix], X[:, iy], "-" if c.is_stable else "--", color="k" if c.is_stable else "tab:red", lw=1.6,
                    label=f"cycle {i} ({'stable' if c.is_stable else 'unstable'}, T = {c.period:.4g})")
        for j, e in enumerate(self.equilibria):
            ax.plot(e.state[ix], e.state[iy], "x", color="tab:blue", ms=9, mew=2, label=f"equilibrium {j}")
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"census of {self.system.name}: {len(self.cycles)} cycles, {len(self.outcomes)} starts")
        ax.legend(fontsize=7, loc="best")
        return ax

    # ------------------------------------------------------------------ files
    def save(self, path: str | os.PathLike) -> Path:
        """``path`` + ``.json`` (:func:`orbits.files.result_path`: the name is kept whole), written atomically."""
        target = result_path(path, ".json")
        data = {"format": FORMAT, "fingerprint": self.system.fingerprint(), "params": self.params,
                "cycles": [{"signature": c.signature.as_list(), "states": c.states.tolist(),
                            "durations": c.durations.tolist(), "residual": c.residual,
                            "arcs": [a.tolist() for a in c.arcs], "sources": list(src)}
                           for c, src in zip(self.cycles, self.sources)],
                "equilibria": [{"state": e.state.tolist(), "mode": e.mode, "is_stable": e.is_stable,
                                "continuum": e.continuum} for e in self.equilibria],
                "outcomes": [{"start": o.start.tolist(), "mode": o.mode, "kind": o.kind, "cycle": o.cycle,
                              "equilibrium": o.equilibrium, "message": o.message, "reverse": o.reverse,
                              "lyapunov": list(o.lyapunov) if o.lyapunov else None,
                              "end": None if o.end is None else o.end.tolist(), "end_mode": o.end_mode}
                             for o in self.outcomes],
                "searched": self.searched, "notes": list(self.notes),
                "surveys": [_survey_json(r) for r in self.surveys]}
        atomic_write(target, json.dumps(data, default=_jsonable))
        return target

    @classmethod
    def load(cls, path: str | os.PathLike, system: HybridSystem) -> Census:
        """A saved census, rebuilt on ``system`` (refused, with a :class:`ModelError`, for another system)."""
        target = result_path(path, ".json")
        data = read_saved(target, FORMAT, "census")
        check_fingerprint(data, system, target, "census")
        try:
            p = system.param_values(data["params"])
            cycles = tuple(Orbit(system, Signature(c["signature"]), finite_array(c["states"], target),
                                 finite_array(c["durations"], target), p, c["residual"],
                                 [finite_array(a, target) for a in c["arcs"]]) for c in data["cycles"])
            sources = tuple(tuple(c["sources"]) for c in data["cycles"])
            equilibria = tuple(Equilibrium(np.array(e["state"]), e["mode"], e["is_stable"], bool(e.get("continuum")))
                               for e in data["equilibria"])
            outcomes = tuple(Outcome(np.array(o["start"]), o["mode"], o["kind"], o["cycle"], o["equilibrium"],
                                     o["message"], o["reverse"], tuple(o["lyapunov"]) if o["lyapunov"] else None,
                                     None if o.get("end") is None else np.array(o["end"]), o.get("end_mode"))
                             for o in data["outcomes"])
            surveys = tuple(_survey_loaded(r) for r in data.get("surveys", ()))
            return cls(system, dict(data["params"]), cycles, sources, equilibria, outcomes, dict(data["searched"]),
                       tuple(data.get("notes", ())), surveys)
        except ModelError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise ModelError(f"{target} is not a complete census file ({type(exc).__name__}: {exc})") from None


CENSUS_MEASURES = ("attracting", "cycles", "unstable", "coexistence")
"""What :class:`CensusMeasure` counts: stable cycles; all cycles; unstable cycles; attractors (stable cycles and
equilibria that some start reached) when there are at least two, else 0."""


@dataclass(frozen=True)
class CensusMeasure:
    """A chart task: ``measure(x, y)`` runs a census of ``system`` at {x_name: x, y_name: y} (over ``params``)
    and counts what :data:`CENSUS_MEASURES` names. Picklable, so :func:`orbits.chart` can spread it."""

    system: HybridSystem
    x_name: str
    y_name: str
    starts: Box | tuple
    measure: str = "attracting"
    params: tuple = ()
    options: tuple = ()

    def __post_init__(self):
        if self.measure not in CENSUS_MEASURES:
            raise ModelError(f"census measure must be one of {list(CENSUS_MEASURES)}, got {self.measure!r}")
        self.system.params.index(self.x_name)
        self.system.params.index(self.y_name)

    def __call__(self, x: float, y: float) -> float:
        c = census(self.system, self.starts, params={**dict(self.params), self.x_name: x, self.y_name: y},
                   workers=1, progress=False, **dict(self.options))
        stable = len(c.attracting)
        if self.measure == "attracting":
            return float(stable)
        if self.measure == "cycles":
            return float(len(c.cycles))
        if self.measure == "unstable":
            return float(len(c.cycles) - stable)
        reached = {o.equilibrium for o in c.outcomes if o.kind == "equilibrium"}
        attractors = stable + len(reached)
        return float(attractors) if attractors >= 2 else 0.0


def census(system: HybridSystem, starts: Box | Sequence, *, params: Mapping[str, float] | None = None,
           t_max: float | None = None, rtol: float = 1e-7, reverse: bool = True, deflation: bool = True,
           seeds: Sequence[Guess] = (), folds: tuple[str, tuple[float, float]] | None = None,
           solver: Shooting | None = None, workers: int | None = 1, scheduler: str | None = None,
           progress: bool | None = None, resume: Census | None = None, timeout: float | None = None) -> Census:
    """Search for the periodic orbits of ``system`` from ``starts`` (see the module docstring).

    Parameters
    ----------
    system
        the model.
    starts
        an :class:`Box` (modes from the declared regions) or a sequence of ``(x0, mode)`` pairs.
    params
        parameter overrides ({name: value}).
    t_max
        horizon of each simulation (default :func:`orbits.guess.default_horizon`).
    rtol
        relative tolerance of the first-return test that recognises a settled cycle.
    reverse
        also simulate each start in reverse time (:meth:`orbits.HybridSystem.reversed`).
    deflation
        run deflated Newton on every signature found.
    seeds
        extra guesses (:class:`orbits.Guess`), e.g. describing-function seeds.
    folds
        ``(parameter, (low, high))``: continue every cycle found in that parameter within the bounds;
        where its branch comes back to the census's value (past a fold), the orbit there is solved and added
        (source ``"fold"``): the saddle or unstable partner of a cycle that the fold joins it to.
    solver
        the :class:`Shooting` for cycles reached forward (seeds and reverse cycles use its Newton).
    workers, scheduler, progress
        as for :func:`orbits.chart`: 1 serial, None or > 1 local processes,
        ``scheduler="tcp://..."`` a Dask cluster; a progress bar over starts.
    timeout
        seconds to reach the Dask scheduler and find a worker there (default
        :data:`orbits.jobs.CONNECT_TIMEOUT`).
    resume
        a partial census (an interrupted run's, :attr:`Census.is_partial`) of the same system, starts,
        parameters, horizon and reverse setting: its starts are not surveyed again.

    Returns
    -------
    Census

    Raises
    ------
    ModelError
        Bad starts (wrong size, no region holds a start, an unknown mode), bad options, a ``resume`` census of
        another search.
    Interrupted
        Ctrl-C: ``partial`` is the census of the starts surveyed so far (:attr:`Census.is_partial`), assembled
        without seeds, folds or deflation.
    """
    check_parallel(workers, scheduler, progress, timeout)
    for name, value in (("reverse", reverse), ("deflation", deflation)):
        flag(value, name)
    if any(not isinstance(g, Guess) for g in seeds):
        raise ModelError(f"seeds must be orbits.Guess values, got {list(seeds)!r}")
    if folds is not None and not (isinstance(folds, tuple) and len(folds) == 2 and isinstance(folds[0], str)):
        raise ModelError(f"folds must be (parameter, (low, high)), got {folds!r}")
    solver = solver or Shooting()
    if not isinstance(solver, Shooting):
        raise ModelError(f"solver must be an orbits.Shooting, got {solver!r}")
    if t_max is not None and not (isinstance(t_max, (int, float)) and np.isfinite(t_max) and t_max > 0):
        raise ModelError(f"t_max must be a positive finite time, got {t_max!r}")
    if not (isinstance(rtol, (int, float)) and 0 < rtol < 1):
        raise ModelError(f"rtol must be a number in (0, 1), got {rtol!r}")
    p = system.param_values(params)
    pairs, described = _starts(system, starts, params)
    horizon = float(t_max) if t_max is not None else default_horizon(Stepper(system, p))
    rev, skipped = None, []
    if reverse:
        try:
            rev = system.reversed()
            skipped = list(rev.reversal.skipped)
        except ModelError as exc:
            skipped = [str(exc)]
    searched = {"starts": described, "n_starts": len(pairs), "t_max": horizon, "rtol": rtol, "reverse": reverse,
                "reverse_skipped": skipped, "seeds": len(seeds), "deflated": 0,
                "folds": None if folds is None else [folds[0], list(folds[1])]}
    known = _resumed(resume, system, p, pairs, searched)
    indexed = [(i, x0, mode) for i, (x0, mode) in enumerate(pairs) if i not in known]
    batches = _batches(indexed, workers, scheduler)
    if workers == 1 and scheduler is None:  # one start per job, so that an interrupt keeps every start finished
        job = partial(_survey_batch, system, rev, p, horizon, rtol, solver, solved=[])
    else:  # workers unpickle the systems once per process, not once per batch (each rebuilds its Functions)
        blob = pickle.dumps((system, rev))
        job = partial(_survey_remote, hashlib.sha256(blob).hexdigest(), blob, p, horizon, rtol, solver)
    try:
        surveyed = run_jobs(job, batches, workers=workers, scheduler=scheduler, progress=progress,
                            desc=f"census of {system.name}", unit="start", weights=[len(b) for b in batches],
                            timeout=timeout)
    except Interrupted as exc:
        done = {**known, **{r["index"]: r for batch in exc.partial.values() for r in batch}}
        results = [done[i] for i in sorted(done)]
        partial_census = _assembled(system, p, results, (), None, solver, False,
                                    {**searched, "surveyed": len(results)}, results)
        raise Interrupted(partial_census, f"interrupted after {len(results)} of {len(pairs)} starts") from None
    done = {**known, **{r["index"]: r for batch in surveyed for r in batch}}
    return _assembled(system, p, [done[i] for i in range(len(pairs))], seeds, folds, solver, deflation, searched, ())


def _assembled(system: HybridSystem, p: np.ndarray, results: list[dict], seeds: Sequence[Guess], folds, solver: Shooting,
               deflation: bool, searched: dict, surveys: tuple) -> Census:
    """The census of the surveyed starts ``results``: their cycles catalogued, seeds solved, folds followed and
    deflation run, equilibria and outcomes."""
    catalogue = _Catalogue(system, p)
    notes: list[str] = []
    guesses: list[Guess] = list(seeds)
    for r in results:
        for source, data in r["orbits"]:
            r.setdefault("found", []).append((source, catalogue.add(_orbit(system, data, p), source)))
        guesses += [_as_guess(g) for g in r["guesses"]]
        notes += r["notes"]
    for g in seeds:
        try:
            catalogue.add(solve_guess(system, g, p, replace(solver, method="newton")), "seed")
        except OrbitsError as exc:
            notes.append(f"seed {g.signature}: {exc}")
    if folds is not None:
        _through_folds(catalogue, folds, p, solver, notes)
    deflated = _deflate(catalogue, guesses, p, solver, notes) if deflation else 0
    equilibria = _equilibria(system, p, results)
    outcomes = tuple(_outcome(r, catalogue, equilibria) for r in results)
    return Census(system, system.param_dict(p), tuple(catalogue.orbits), tuple(tuple(s) for s in catalogue.sources),
                  tuple(equilibria), outcomes, {**searched, "deflated": deflated}, tuple(dict.fromkeys(notes)),
                  tuple(surveys))


def _resumed(resume: Census | None, system: HybridSystem, p: np.ndarray, pairs: list, searched: dict) -> dict[int, dict]:
    """{start index: survey} of a partial census being resumed, after checking it is of this very search."""
    if resume is None:
        return {}
    if not isinstance(resume, Census) or not resume.is_partial:
        raise ModelError("resume must be a partial orbits.Census (an interrupted run's, census.is_partial); "
                         f"got {'a complete census' if isinstance(resume, Census) else repr(resume)}")
    if resume.system.fingerprint() != system.fingerprint():
        raise ModelError(f"the census to resume is of system {resume.system.name!r}, not {system.name!r}")
    theirs = resume.searched
    differ = [name for name, mine, saved in (
        ("parameters", system.param_dict(p), resume.params), ("starts", searched["starts"], theirs["starts"]),
        ("t_max", searched["t_max"], theirs["t_max"]), ("rtol", searched["rtol"], theirs["rtol"]),
        ("reverse", searched["reverse"], theirs["reverse"])) if mine != saved]
    known = {int(r["index"]): r for r in resume.surveys}
    if not differ and any(i >= len(pairs) or not np.array_equal(pairs[i][0], r["start"]) for i, r in known.items()):
        differ.append("starts")
    if differ:
        raise ModelError(f"the census to resume searched with other {', '.join(differ)}; resume it with the same "
                         "starts, params, t_max, rtol and reverse")
    return known


# ---------------------------------------------------------------------- starts
def _starts(system: HybridSystem, starts, params) -> tuple[list[tuple[np.ndarray, str]], str]:
    if isinstance(starts, Box):
        if len(starts.lo) != system.n:
            raise ModelError(f"the box has {len(starts.lo)} sides but system {system.name!r} has {system.n} states "
                             f"({', '.join(system.states.names)})")
        pts = starts.points()
        return [(x, system.mode_at(x, params)) for x in pts], str(starts)
    try:
        pairs = list(starts)
    except TypeError:
        raise ModelError(f"starts must be an orbits.Box or a sequence of (x0, mode) pairs, got {starts!r}") from None
    if not pairs:
        raise ModelError("starts is empty: give an orbits.Box or at least one (x0, mode) pair")
    out = []
    for item in pairs:
        try:
            x0, mode = item
        except (TypeError, ValueError):
            raise ModelError(f"each start must be an (x0, mode) pair, got {item!r}") from None
        system.mode(mode)
        out.append((system.state_vector(x0, "start state"), mode))
    return out, f"{len(out)} given starts"


BATCH_MAX = 16
"""Most starts per job on workers: an interrupt keeps every batch finished, so batches stay small (the systems
reach each worker process once, see :func:`_survey_remote`; a job costs only its starts and a 10 kB pickle)."""


def _batches(pairs: list, workers: int | None, scheduler: str | None) -> list[list]:
    """Starts grouped so that each job amortises building the system's Functions in its worker (serially, one
    start per job: the Functions are built once in this process anyway)."""
    if workers == 1 and scheduler is None:
        return [[pair] for pair in pairs]
    parts = 4 * (workers or os.cpu_count() or 1)
    size = max(1, min(BATCH_MAX, -(-len(pairs) // parts)))
    return [pairs[i:i + size] for i in range(0, len(pairs), size)]


# ---------------------------------------------------------------------- one start (runs in a worker)
GUESS_MATCH = 1e-5
"""A guess within this (relative) of an orbit already solved in the same batch is that orbit: not solved again."""


_WORKER_SYSTEMS: dict[str, tuple[HybridSystem, HybridSystem | None]] = {}
"""In a worker process: the systems of the census being run, by digest of their pickle (at most a few)."""


def _survey_remote(digest: str, blob: bytes, p: np.ndarray, t_max: float, rtol: float, solver: Shooting,
                   pairs: list) -> list[dict]:
    if digest not in _WORKER_SYSTEMS:
        if len(_WORKER_SYSTEMS) >= 4:
            _WORKER_SYSTEMS.clear()
        _WORKER_SYSTEMS[digest] = pickle.loads(blob)
    system, rev = _WORKER_SYSTEMS[digest]
    return _survey_batch(system, rev, p, t_max, rtol, solver, pairs)


def _survey_batch(system: HybridSystem, rev: HybridSystem | None, p: np.ndarray, t_max: float, rtol: float,
                  solver: Shooting, starts: list, solved: list[Orbit] | None = None) -> list[dict]:
    """The surveys of ``starts``, (index, x0, mode) triples; ``solved``: the orbits solved so far in this
    process (shared by a serial run's jobs), whose guesses are not solved again."""
    solved = [] if solved is None else solved
    return [{**_survey_start(system, rev, p, t_max, rtol, solver, x0, mode, solved), "index": i}
            for i, x0, mode in starts]


def _survey_start(system, rev, p, t_max, rtol, solver, x0, mode, solved: list[Orbit]) -> dict:
    out = {"start": np.asarray(x0, float), "mode": mode, "orbits": [], "guesses": [], "notes": [], "lyapunov": None,
           "final": None, "final_mode": mode, "limit": None, "limit_mode": None, "forward_source": None}
    try:
        fwd = survey(system, x0, mode, p, t_max=t_max, rtol=rtol)
    except OrbitsError as exc:
        out.update(kind="failed", message=f"the simulation from this start stopped: {exc}", reverse="not run")
        return out
    out.update(kind=fwd.kind, message=fwd.message, lyapunov=fwd.lyapunov, final=fwd.state, final_mode=fwd.mode,
               limit=fwd.limit, limit_mode=fwd.limit_mode)
    candidates = ([("forward", fwd.guess)] if fwd.guess is not None else []) + [("transient", g) for g in fwd.seeds]
    out["reverse"] = "skipped"
    if rev is not None:
        if mode not in rev.modes:
            out["reverse"] = f"skipped: the start's mode {mode!r} is not reversible"
        else:
            try:
                back: Motion = survey(rev, x0, mode, p, t_max=t_max, rtol=rtol)
                out["reverse"] = back.kind
                for g in ([back.guess] if back.guess is not None else []) + list(back.seeds):
                    candidates.append(("reverse" if g is back.guess else "transient", forward_guess(rev, g, p)))
            except OrbitsError as exc:
                out["reverse"] = f"ended: {_first_sentence(exc)}"
    newton = replace(solver, method="newton")
    for source, g in candidates:
        out["guesses"].append(_guess_data(g))
        orbit = next((o for o in solved if same_orbit(o, g, GUESS_MATCH)), None)
        if orbit is not None:
            out["orbits"].append((source, _orbit_data(orbit)))
            if source == "forward":
                out["forward_source"] = len(out["orbits"]) - 1
            continue
        try:
            refuse_centre(system, g, p)
            orbit = solve_settled(system, g, p, solver) if source == "forward" else solve_guess(system, g, p, newton)
            solved.append(orbit)
        except NoCycleFound as exc:
            if source == "forward" and exc.status == "centre":
                out.update(kind="centre", message=str(exc))
            elif source == "forward" and exc.status == "equilibrium" and "state" in exc.details:
                x_rest = np.array(exc.details["state"])
                out.update(kind="equilibrium", limit=x_rest, limit_mode=exc.details["mode"],
                           message=f"the motion from this start converges to rest at x ≈ {x_rest.tolist()}: its events "
                                   "recur only there (the shooting solution collapsed onto that equilibrium)")
            elif source == "forward":
                out.update(kind="failed", message=f"the motion from this start settled, but {exc}")
            continue
        except OrbitsError as exc:
            if source == "forward":
                out.update(kind="failed", message=f"the motion from this start settled, but {exc}")
            continue
        out["orbits"].append((source, _orbit_data(orbit)))
        if source == "forward":
            out["forward_source"] = len(out["orbits"]) - 1
    return out


def _first_sentence(exc: Exception) -> str:
    return str(exc).split(";")[0]


def _guess_data(g: Guess) -> tuple:
    return (g.signature.as_list(), np.asarray(g.states).tolist(), np.asarray(g.durations).tolist())


def _as_guess(data: tuple) -> Guess:
    sig, states, durations = data
    return Guess(Signature(sig), np.array(states), np.array(durations))


def _orbit_data(o: Orbit) -> tuple:
    return (o.signature.as_list(), o.states, o.durations, o.residual, o.arcs)


def _orbit(system: HybridSystem, data: tuple, p: np.ndarray) -> Orbit:
    sig, states, durations, residual, arcs = data
    return Orbit(system, Signature(sig), states, durations, p, residual, arcs)


# ---------------------------------------------------------------------- distinct orbits
class _Catalogue:
    """The distinct orbits found so far, each once, with the sources that found it."""

    def __init__(self, system: HybridSystem, p: np.ndarray):
        self.system, self.p = system, p
        self.scale = model_scale(Stepper(system, p), np.zeros(system.n))
        self.orbits: list[Orbit] = []
        self.sources: list[list[str]] = []

    def add(self, orbit: Orbit, source: str) -> int:
        orbit = orbit.primitive()
        for i, known in enumerate(self.orbits):
            if same_orbit(known, orbit):
                if source not in self.sources[i]:
                    self.sources[i].append(source)
                return i
        self.orbits.append(orbit)
        self.sources.append([source])
        return len(self.orbits) - 1

    def index(self, orbit: Orbit) -> int | None:
        orbit = orbit.primitive()
        return next((i for i, known in enumerate(self.orbits) if same_orbit(known, orbit)), None)


def same_orbit(a: Orbit | Guess, b: Orbit | Guess, tol: float = SAME_TOL) -> bool:
    """True when ``b`` is ``a`` started at another segment (states and durations within ``tol``, relative)."""
    if len(a.signature) != len(b.signature):
        return False
    if not relatively_close(np.array([np.sum(a.durations)]), np.array([np.sum(b.durations)]), tol):
        return False
    N = len(a.signature)
    for k in range(N):
        if a.signature.rotated(k) == b.signature:
            order = np.roll(np.arange(N), -k)
            if states_close(a, np.asarray(a.states)[order], b.states, tol) and \
                    relatively_close(np.asarray(a.durations)[order], b.durations, tol):
                return True
    return False


def _deflate(catalogue: _Catalogue, guesses: list[Guess], p: np.ndarray, solver: Shooting, notes: list[str]) -> int:
    """Deflated Newton per signature found, from up to :data:`DEFLATION_STARTS` guesses each; new orbits are added."""
    done: list[Signature] = []
    i = 0
    while i < len(catalogue.orbits):
        sig = catalogue.orbits[i].signature
        i += 1
        if any(s.offset(sig) is not None for s in done):
            continue
        done.append(sig)
        starts = []
        for g in guesses:
            k = sig.offset(g.signature)
            if k is not None:
                order = np.roll(np.arange(len(sig)), k)
                starts.append(Guess(sig, np.asarray(g.states)[order], np.asarray(g.durations)[order]))
        for g in starts[:DEFLATION_STARTS]:
            problem = shooting_problem(catalogue.system, sig, nodes_for(catalogue.system, sig, g.durations, p))
            known = [z for o in catalogue.orbits for k in [sig.offset(o.signature)] if k is not None
                     for z in rotations(problem, o.states[np.roll(np.arange(len(sig)), k)],
                                        o.durations[np.roll(np.arange(len(sig)), k)], p)]
            try:
                result = deflated_newton(problem, problem.pack(g.states, g.durations, p), p, known,
                                         tol=problem.polish_tolerance(solver.tol))
                if not result.converged:
                    continue
                orbit = verified_orbit(problem, result.z, p)
                if catalogue.index(orbit) is None:  # deflation can still land on a known root to rounding
                    catalogue.add(orbit, "deflation")
            except OrbitNotFound:
                continue
            except OrbitsError as exc:
                notes.append(f"deflation on {sig}: {exc}")
    return len(done)


def _through_folds(catalogue: _Catalogue, folds: tuple[str, tuple[float, float]], p: np.ndarray, solver: Shooting,
                   notes: list[str]) -> None:
    """Continue each cycle in ``folds[0]``; every later return of its branch to the census's value is solved."""
    from .continuation import continuation

    try:
        name, bounds = folds
        index = catalogue.system.params.index(name)
    except (TypeError, ValueError):
        raise ModelError(f"folds must be (parameter name, (low, high)), got {folds!r}") from None
    here = float(p[index])
    newton = replace(solver, method="newton")
    for orbit in list(catalogue.orbits):
        try:
            branch = continuation(orbit, name, bounds, progress=False)
        except OrbitsError as exc:
            notes.append(f"continuation in {name} from the cycle of period {orbit.period:.6g}: {exc}")
            continue
        pts = branch.points
        for a, b in zip(pts[:-1], pts[1:]):
            if (a.value - here) * (b.value - here) >= 0 or min(abs(a.value - here), abs(b.value - here)) == 0:
                continue
            near = a if abs(a.value - here) < abs(b.value - here) else b
            try:
                found = solve_guess(catalogue.system, Guess(near.signature, near.states, near.durations), p, newton)
            except OrbitsError:
                continue
            catalogue.add(found, "fold")


# ---------------------------------------------------------------------- equilibria and outcomes
def _equilibria(system: HybridSystem, p: np.ndarray, results: list[dict]) -> list[Equilibrium]:
    """Rest points the starts reached (snapped to −A⁻¹b of their mode when affine), and those of affine
    modes inside their declared regions; two within 1e-6 of the model's scale are one, and rest points of
    one affine mode with singular A (a continuum A x + b = 0) are one entry."""
    from .functions import functions_of

    fns = functions_of(system)
    found: list[Equilibrium] = []
    scale = model_scale(Stepper(system, p), np.zeros(system.n))

    def affine(mode: str):
        return fns.affine_parts(mode)(p) if system.mode(mode).affine else None

    def exact(x: np.ndarray, mode: str) -> np.ndarray:
        parts = affine(mode)
        if parts is None:
            return x
        try:
            xs = np.linalg.solve(parts[0], -parts[1])
        except np.linalg.LinAlgError:
            return x
        # the mode's only rest point: a run that came to rest (|f| small) near it stopped short of it by
        # |x − x*| ≤ ‖A⁻¹‖ |f|, far above rounding when the approach is slow
        return xs if np.max(np.abs(xs - x)) <= 1e-3 * max(scale, float(np.max(np.abs(x)))) else x

    def on_continuum(x: np.ndarray, mode: str) -> bool:
        parts = affine(mode)
        if parts is None or np.linalg.matrix_rank(parts[0]) == system.n:
            return False
        A, b = parts
        return float(np.max(np.abs(A @ x + b))) <= 1e-7 * max(1.0, float(np.max(np.abs(A)))) * max(scale, 1.0)

    def add(x: np.ndarray, mode: str) -> None:
        continuum = on_continuum(x, mode)
        for e in found:
            same_point = np.max(np.abs(e.state - x)) <= 1e-6 * max(scale, float(np.max(np.abs(x))))
            if same_point or (continuum and e.continuum and e.mode == mode):
                return
        found.append(Equilibrium(np.asarray(x, float), mode, _stability(system, fns, x, mode, p), continuum))

    for name, mode in system.modes.items():
        if mode.affine and mode.region is not None:
            A, b = fns.affine_parts(name)(p)
            try:
                x = np.linalg.solve(A, -b)
            except np.linalg.LinAlgError:
                continue
            if _inside(system, x, name, p):
                add(x, name)
    stepper = Stepper(system, p)
    for r in results:  # a limit the events still contract towards is listed only once the field vanishes there
        if r["kind"] == "equilibrium" and r.get("limit") is not None:
            x = exact(r["limit"], r["limit_mode"])
            if at_rest(stepper, x, r["limit_mode"], scale, tol=1e-6):
                add(x, r["limit_mode"])
                r["rest"] = x
    return found


def _inside(system: HybridSystem, x: np.ndarray, mode: str, p: np.ndarray) -> bool:
    """x lies strictly inside ``mode``'s declared region (False for a mode without one)."""
    margins = system.region_margins(mode, x, p)
    return bool(margins.size and np.all(margins > 0))


def _stability(system, fns, x, mode, p) -> bool | None:
    """From the eigenvalues of an affine mode whose region holds x strictly; None where they do not decide."""
    if not _inside(system, x, mode, p) or not system.mode(mode).affine:
        return None
    A, _ = fns.affine_parts(mode)(p)
    ev = np.linalg.eigvals(A)
    tol = 1e-10 * max(1.0, float(np.max(np.abs(ev), initial=0.0)))
    if np.any(ev.real > tol):
        return False
    return True if np.all(ev.real < -tol) else None


def _outcome(r: dict, catalogue: _Catalogue, equilibria: list[Equilibrium]) -> Outcome:
    cycle = equilibrium = None
    kind = r["kind"]
    if kind == "cycle" and r["forward_source"] is not None:
        cycle = catalogue.index(_orbit(catalogue.system, r["orbits"][r["forward_source"]][1], catalogue.p))
    elif kind == "cycle":
        kind = "failed"
    end = r.get("rest", r["limit"] if r.get("limit") is not None else r["final"])
    if kind == "equilibrium" and end is not None and equilibria:
        members = [i for i, e in enumerate(equilibria) if e.continuum and e.mode == r.get("limit_mode")]
        distances = [float(np.max(np.abs(e.state - end))) for e in equilibria]
        if members:
            equilibrium = members[0]
        elif min(distances) <= 1e-6 * max(catalogue.scale, float(np.max(np.abs(end)))):
            equilibrium = int(np.argmin(distances))
    return Outcome(r["start"], r["mode"], kind, cycle, equilibrium, r["message"], r["reverse"], r["lyapunov"],
                   None if end is None else np.asarray(end, float), r.get("limit_mode") or r["final_mode"])


SURVEY_ARRAYS = ("start", "final", "limit", "rest")
"""The survey entries that are states (NumPy arrays, or None)."""


def _survey_json(r: dict) -> dict:
    """A survey (see :func:`_survey_start`) as JSON-able values."""
    return {**r, "orbits": [(source, (sig, np.asarray(states).tolist(), np.asarray(durations).tolist(), residual,
                                      [np.asarray(a).tolist() for a in arcs]))
                            for source, (sig, states, durations, residual, arcs) in r["orbits"]]}


def _survey_loaded(d: dict) -> dict:
    """A survey read back from :func:`_survey_json`'s form, its states NumPy arrays again."""
    r = {**d, **{k: np.array(d[k], float) for k in SURVEY_ARRAYS if d.get(k) is not None}}
    r["orbits"] = [(source, (sig, np.array(states, float), np.array(durations, float), float(residual),
                             [np.array(a, float) for a in arcs]))
                   for source, (sig, states, durations, residual, arcs) in d["orbits"]]
    r["lyapunov"] = None if d.get("lyapunov") is None else tuple(d["lyapunov"])
    r["guesses"] = [tuple(g) for g in d["guesses"]]
    return r


def _jsonable(v):
    if isinstance(v, np.ndarray):
        return v.tolist()
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    raise TypeError(f"not JSON-able: {type(v).__name__}")
