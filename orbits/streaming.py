"""Branches too long to hold in memory: continuation that writes each point to disk as it is accepted.

A :class:`~orbits.branch.BranchPoint` carries its states, shooting unknowns, tangent, multipliers and test
functions: about 2 kB each for a 3-state, 2-segment orbit (measured in ``benchmarks/bench_memory.py``), so a
branch of 10⁵ points holds 200 MB, more with more states and segments. :func:`stream_branch`
runs the same driver as :func:`orbits.continuation` but hands every point to the file as it is added and
keeps only the first and the last few (:class:`orbits.driver.RecentPoints`), so its memory does not grow
with the branch. :class:`BranchFile` reads such a file back lazily: its length, its points in branch order
one at a time, its events and stops, and :meth:`BranchFile.load` for a :class:`~orbits.branch.Branch` when
it fits in memory.

The file holds JSON lines: a header ``{"format", "system", "fingerprint", "parameter"}``, then records
``{"leg": "forward"|"backward", "point": …}`` in the order the points were accepted, and at the end of each
leg its ``"event"`` records and its ``"stop"``. An interrupted run leaves a readable file whose last leg
has a stop of reason ``interrupted``.
"""

from __future__ import annotations

import json
import os
from array import array
from collections.abc import Callable, Iterator, Mapping
from itertools import chain, islice

from .branch import Branch, BranchEvent, BranchPoint
from .continuation import Continuation, checked_solver, directions, orbit_family
from .driver import ContIterable
from .errors import Interrupted, ModelError
from .events import user_events
from .files import check_fingerprint, check_writable, result_path
from .orbit import Orbit
from .shooting import Shooting
from .stops import Stop
from .system import HybridSystem

FORMAT = "orbits.branch-stream/1"
LEGS = {1: "forward", -1: "backward"}


def stream_branch(orbit: Orbit, parameter: str, path: str | os.PathLike, bounds: tuple[float, float], *,
                  settings: Continuation | None = None, direction: str | int = "both", solver: Shooting | None = None,
                  events: Mapping[str, Callable[[BranchPoint], float]] | None = None, **options) -> BranchFile:
    """:func:`orbits.continuation`, with every point written to ``path`` (``.jsonl`` appended) as it is accepted
    and no more than a few points held in memory.

    Parameters
    ----------
    orbit, parameter, bounds, settings, direction, solver, events, **options
        as for :func:`orbits.continuation` (an orbit of a flow; ``max_points`` per direction).
    path
        the file, written from the start (an existing one is replaced).

    Returns
    -------
    BranchFile
        the file, read lazily.

    Raises
    ------
    ModelError
        as :func:`orbits.continuation`, or an unwritable ``path``.
    Interrupted
        Ctrl-C: the file so far is complete and readable (its last leg's stop ``interrupted``); ``partial`` is
        its :class:`BranchFile`.
    """
    if not isinstance(orbit, Orbit):
        raise ModelError(f"stream_branch starts from an Orbit (find_orbit), not {type(orbit).__name__}")
    settings = Continuation.of(settings, options)
    system = orbit.system
    dirs = directions(direction)
    family, start = orbit_family(orbit, parameter, bounds, settings)
    target = result_path(path, ".jsonl")
    check_writable(target)
    solver, tests = checked_solver(solver), user_events(events)
    header = {"format": FORMAT, "system": system.name, "fingerprint": system.fingerprint(), "parameter": parameter}
    with open(target, "w", encoding="utf-8") as f:
        f.write(json.dumps(header) + "\n")

        def record(kind: str, leg: str, value: dict) -> None:
            f.write(json.dumps({"leg": leg, kind: value}) + "\n")

        for d in dirs:
            leg = LEGS[d]
            run = ContIterable(family, start, settings, d, solver=solver, user_tests=tests,
                               sink=lambda point, leg=leg: record("point", leg, point.to_dict()))
            try:
                state = run.run()
            except KeyboardInterrupt:
                state = run.state
                state.stop = Stop("interrupted", f"interrupted after {len(state.points)} points at {parameter} = "
                                  f"{state.current.value:.12g}", state.current.value)
                close_leg(record, leg, state)
                f.close()
                raise Interrupted(BranchFile(target, system), state.stop.message) from None
            close_leg(record, leg, state)
    return BranchFile(target, system)


def close_leg(record: Callable[[str, str, dict], None], leg: str, state) -> None:
    """The events and the stop of a finished leg, after its points."""
    for e in state.events:
        record("event", leg, e.to_dict())
    record("stop", leg, state.stop.to_dict())


class BranchFile:
    """A branch written by :func:`stream_branch`, read lazily: opening it reads the events and stops and notes
    where each point's line starts; points are parsed only when asked for.

    Parameters
    ----------
    path
        the ``.jsonl`` file.
    system
        the system it was continued on (refused when the file is of another), or None.

    Raises
    ------
    ModelError
        a missing, damaged or foreign file.
    """

    def __init__(self, path: str | os.PathLike, system: HybridSystem | None = None):
        self.path = result_path(path, ".jsonl")
        self.system = system
        # 8 bytes per point (a list of ints would hold 36): the index is all a BranchFile keeps of its points
        self.offsets: dict[str, array] = {"forward": array("q"), "backward": array("q")}
        self.leg_events: dict[str, list[BranchEvent]] = {"forward": [], "backward": []}
        self.stops: dict[str, Stop] = {}
        try:
            with open(self.path, "rb") as f:
                header = json.loads(f.readline() or b"null")
                if not isinstance(header, dict) or header.get("format") != FORMAT:
                    raise ModelError(f"{self.path} is not a streamed branch (format "
                                     f"{header.get('format') if isinstance(header, dict) else None!r}, expected {FORMAT!r})")
                if system is not None:
                    check_fingerprint(header, system, self.path, "branch")
                self.parameter = str(header["parameter"])
                names = None if system is None else system.params.names
                while True:
                    at = f.tell()
                    line = f.readline()
                    if not line:
                        break
                    if line.startswith(b'{"leg": "forward", "point"') or line.startswith(b'{"leg": "backward", "point"'):
                        self.offsets["forward" if b'"forward"' in line[:20] else "backward"].append(at)
                        continue
                    rec = json.loads(line)
                    if "event" in rec:
                        self.leg_events[str(rec["leg"])].append(BranchEvent.from_dict(rec["event"], system, names))
                    elif "stop" in rec:
                        self.stops[str(rec["leg"])] = Stop.from_dict(rec["stop"])
        except FileNotFoundError:
            raise ModelError(f"no streamed branch at {self.path}") from None
        except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
            if isinstance(exc, ModelError):
                raise
            raise ModelError(f"{self.path} is not a complete streamed branch ({type(exc).__name__}: {exc})") from None

    @property
    def events(self) -> list[BranchEvent]:
        """The events in branch order (the backward leg's reversed, then the forward leg's)."""
        return list(reversed(self.leg_events["backward"])) + self.leg_events["forward"]

    def __len__(self) -> int:
        both = self.offsets["forward"] and self.offsets["backward"]
        return len(self.offsets["forward"]) + len(self.offsets["backward"]) - (1 if both else 0)

    def _order(self) -> Iterator[int]:
        """Line offsets in branch order: the backward leg reversed (its start shared with the forward leg)."""
        back, fwd = self.offsets["backward"], self.offsets["forward"]
        return chain(reversed(back), islice(fwd, 1 if back else 0, None))

    def __iter__(self) -> Iterator[BranchPoint]:
        names = None if self.system is None else self.system.params.names
        with open(self.path, "rb") as f:
            for at in self._order():
                f.seek(at)
                yield BranchPoint.from_dict(json.loads(f.readline())["point"], names)

    @property
    def values(self) -> list[float]:
        """The parameter at every point, in branch order (each point parsed once, none kept)."""
        return [p.value for p in self]

    def load(self) -> Branch:
        """The whole branch in memory (for a branch that fits)."""
        return Branch(self.system, self.parameter, list(self), self.events, self.stops)

    def __repr__(self) -> str:
        return f"BranchFile({str(self.path)!r}: {len(self)} points in {self.parameter}, {len(self.events)} events)"
