"""The ``orbits`` command line.

    orbits find MODEL [-p name=value ...] [--x0 v1,v2,...] [--mode M] [--solver ipopt|newton] [--json]
    orbits continue MODEL PARAM LOW HIGH [-p ...] [--signature-changes] [--solver S] [--out FILE]
                    [--plot FILE.png [--multipliers]] [--json]
    orbits curve MODEL SECOND LOW HIGH (--along PARAM LOW HIGH | --branch FILE) --event INDEX|KIND [--out FILE]
                    [--plot FILE.png] [--json]
    orbits switch MODEL LOW HIGH (--along PARAM LOW HIGH | --branch FILE) [--event INDEX] [--out FILE]
                    [--plot FILE.png [--multipliers]] [--json]
    orbits chart MODEL --x NAME LOW HIGH N --y NAME LOW HIGH N [--measure M] [--workers N | --scheduler ADDR]
    orbits census MODEL [--lo v1,v2,... --hi v1,v2,... -n N] [--workers N | --scheduler ADDR] [--out FILE] [--plot FILE.png]
    orbits reproduce [--quick] [--out DIR]

MODEL is a bundled model's name (``orbits find --list``) or a Python file that defines ``system``
(a HybridSystem), ``x0`` and ``mode``. ``find`` simulates from x0 until the motion settles onto a
cycle and solves it exactly; ``continue`` follows that cycle in a parameter; ``curve`` traces an event of
such a branch (a grazing, fold, period doubling, …) in a second parameter; ``switch`` goes from a period
doubling onto the branch of the doubled orbit; ``chart`` evaluates a
measure of the settled cycle over a parameter grid, in parallel; ``census`` searches many starts (forward,
reverse time, transient near-recurrences, deflation) for every cycle, stable and unstable; ``reproduce`` runs the studies of the
three founding papers and writes ``out/report.html``.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import sys
import types
from pathlib import Path

import numpy as np

from .errors import Interrupted, ModelError, OrbitNotFound, OrbitsError
from .files import check_writable, result_path
from .find import find_orbit
from .orbit import Orbit
from .settings import integer, positive
from .system import HybridSystem

MEASURES = ("period", "stable", "max_multiplier", "exists")
SOLVERS = ("ipopt", "newton")


def main(argv: list[str] | None = None) -> int:
    """Run the command line; the exit status: 0 done, 1 no orbit or a failed computation, 2 bad input, 130 interrupted.

    No traceback reaches the terminal unless ``--debug`` is given.
    """
    parser = _parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        print("orbits: error: give a command (find, continue, curve, switch, chart, census, reproduce)", file=sys.stderr)
        return 2
    try:
        return args.run(args)
    except Interrupted as exc:
        print(f"orbits: {_interrupted(exc, args)}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("orbits: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # the reader of the output went away (orbits ... --json | head): stop quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # no second error when Python flushes stdout at exit
        return 141
    except ModelError as exc:
        print(f"orbits: error: {exc}", file=sys.stderr)
        return 2
    except OrbitNotFound as exc:
        print(f"orbits: no orbit found: {exc}", file=sys.stderr)
        return 1
    except OrbitsError as exc:
        print(f"orbits: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug of orbits or of a model file: one line, the traceback on request
        if args.debug:
            raise
        print(f"orbits: internal error: {type(exc).__name__}: {exc} (run with --debug to see the traceback)",
              file=sys.stderr)
        return 1


def _interrupted(exc: Interrupted, args) -> str:
    """The line for an interrupt: what was interrupted, and where its partial result went (saved with --out, as
    marked partial: a branch's interrupted end, a chart's rows done, a census's starts surveyed)."""
    if not hasattr(exc.partial, "save"):
        return str(exc)
    if not getattr(args, "out", None):
        return f"{exc}; nothing saved (give --out to keep the partial result)"
    saved = exc.partial.save(args.out)
    path = saved[0] if isinstance(saved, tuple) else saved
    again = f" (go on with --resume {path})" if hasattr(args, "resume") else ""
    return f"{exc}; the partial result is saved in {path}{again}"


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("orbits")
    except PackageNotFoundError:  # run from a source tree that was never installed
        return "(not installed)"


class _Parser(argparse.ArgumentParser):
    """argparse's parser with its usage errors as one line on stderr (exit 2), as every other bad input."""

    def error(self, message: str):
        self.exit(2, f"orbits: error: {self.prog}: {message} (see {self.prog} --help)\n")


def _parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="orbits", description="Periodic orbits of hybrid, piecewise-linear and "
                                     "Filippov systems, found exactly by multiple shooting.",
                                     epilog="Run 'orbits COMMAND --help' for a command's options.")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an unexpected error")
    parser.add_argument("--version", action="version", version=f"orbits {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    def model_args(p, optional: bool = False):
        p.add_argument("model", nargs="?" if optional else None, help="bundled model name (orbits find --list), or a "
                       ".py file defining system, x0 and mode")
        p.add_argument("-p", "--param", action="append", default=[], metavar="NAME=VALUE",
                       help="override a parameter (repeatable)")
        p.add_argument("--x0", help="starting state, comma-separated (default: the model's)")
        p.add_argument("--mode", help="starting mode (default: the model's)")
        p.add_argument("--t-max", type=float, help="longest simulation before giving up on settling")

    def solver_arg(p):
        p.add_argument("--solver", choices=SOLVERS, help="the shooting solver: ipopt (the default: IPOPT with the "
                       "admissibility constraints, then Newton polish) or newton (Newton alone: fast, needs a close "
                       "guess)")

    def run_args(p, what, plot, *, direction=True, signature_changes=True, multipliers=True):
        """The options every continuing verb shares: steps, solver, and where the result goes."""
        if direction:
            p.add_argument("--direction", choices=("both", "+", "-"), default="both")
        if signature_changes:
            p.add_argument("--signature-changes", action="store_true", help="go on across grazings and collapses")
        p.add_argument("--max-points", type=int, default=1000)
        solver_arg(p)
        p.add_argument("--out", help=f"save the {what} as OUT.csv and OUT.json")
        p.add_argument("--plot", help=plot)
        if multipliers:
            p.add_argument("--multipliers", action="store_true", help="add a panel of |μ_i| and the unit circle to "
                           "--plot")
        p.add_argument("--json", action="store_true", help=f"print the {what}'s events and stops as JSON")

    def source_args(p, what):
        source = p.add_mutually_exclusive_group(required=True)
        source.add_argument("--along", nargs=3, metavar=("PARAM", "LOW", "HIGH"),
                            help=f"continue the settled cycle in PARAM between LOW and HIGH first (as 'continue' "
                            f"does) and take {what} from that branch")
        source.add_argument("--branch", metavar="FILE", help=f"take {what} from a branch saved by 'orbits continue "
                            "MODEL ... --out FILE' (give the same MODEL; -p, --x0 and --mode do not apply)")

    find = sub.add_parser("find", help="find the periodic orbit a model settles onto",
                          description="Simulate MODEL from its starting state until it settles onto a cycle, solve "
                          "that cycle's shooting equations to a residual of 1e-12, verify it, and print it.")
    model_args(find, optional=True)  # not with --list
    solver_arg(find)
    find.add_argument("--json", action="store_true", help="print the orbit as JSON")
    find.add_argument("--list", action="store_true", help="list the bundled models and exit")
    find.set_defaults(run=_find)

    cont = sub.add_parser("continue", help="continue the settled cycle in a parameter",
                          description="Find the cycle as 'find' does, then continue it in PARAM between LOW and HIGH "
                          "(pseudo-arclength, both directions), locating folds, period doublings, Neimark–Sacker and "
                          "branch points, grazings, collapses, period → ∞ and amplitude → 0.")
    model_args(cont)
    cont.add_argument("parameter", help="the parameter to continue in")
    cont.add_argument("low", type=float, help="lower bound of the parameter")
    cont.add_argument("high", type=float, help="upper bound of the parameter")
    run_args(cont, "branch", "save the figure of the period along the branch (PNG), as branch.plot draws it")
    cont.add_argument("--resume", metavar="FILE", help="go on with the interrupted branch saved in FILE (by --out of "
                      "an interrupted run) from its interrupted ends, within LOW and HIGH")
    cont.set_defaults(run=_continue)

    cur = sub.add_parser("curve", help="trace an event of a branch in a second parameter (codim 2)",
                         description="Take an event of a branch (continued here with --along, or saved with --branch) "
                         "and continue it in its own parameter and SECOND, with SECOND between LOW and HIGH: the "
                         "curve of grazings, collapses, sliding conditions, folds, period doublings or Neimark–Sacker "
                         "points in the plane of the two parameters.")
    model_args(cur)
    cur.add_argument("second", help="the second parameter")
    cur.add_argument("low", type=float, help="lower bound of the second parameter")
    cur.add_argument("high", type=float, help="upper bound of the second parameter")
    source_args(cur, "the event")
    cur.add_argument("--event", required=True, metavar="INDEX|KIND", help="the event: its index in the branch's list "
                     "of events (as 'orbits continue' prints it), or a kind or label (grazing, fold, LP, PD, …) for "
                     "the first of that kind")
    cur.add_argument("--event-bounds", nargs=2, type=float, metavar=("LOW", "HIGH"),
                     help="bounds of the event's own parameter along the curve")
    run_args(cur, "curve", "save the figure of the curve in the plane of its parameters (PNG)",
             signature_changes=False, multipliers=False)
    cur.set_defaults(run=_curve)

    sw = sub.add_parser("switch", help="switch at a period doubling onto the branch of the doubled orbit",
                        description="Take a period-doubling event of a branch (continued here with --along, or saved "
                        "with --branch), switch onto the branch of the orbit of twice the period that crosses there, "
                        "and continue it in the same parameter between LOW and HIGH.")
    model_args(sw)
    sw.add_argument("low", type=float, help="lower bound of the parameter on the new branch")
    sw.add_argument("high", type=float, help="upper bound of the parameter on the new branch")
    source_args(sw, "the period doubling")
    sw.add_argument("--event", default="period_doubling", metavar="INDEX",
                    help="the period doubling: its index in the branch's list of events (default: the first period "
                    "doubling)")
    run_args(sw, "new branch", "save the figure of the period along the new branch (PNG)", direction=False)
    sw.set_defaults(run=_switch)

    ch = sub.add_parser("chart", help="a measure of the settled cycle over a 2-parameter grid, in parallel",
                        description="For every (x, y) of the grid, find the cycle the model settles onto and record a "
                        "measure: its period, whether it is stable (1/0), its largest multiplier modulus, or whether "
                        "one exists (1/0); NaN where none is found. Rows run on the local cores, or on a Dask cluster.")
    model_args(ch)
    ch.add_argument("--x", nargs=4, required=True, metavar=("NAME", "LOW", "HIGH", "N"), help="the grid's first axis")
    ch.add_argument("--y", nargs=4, required=True, metavar=("NAME", "LOW", "HIGH", "N"), help="the grid's second axis")
    ch.add_argument("--measure", choices=MEASURES, default="period")
    ch.add_argument("--workers", type=int, help="local worker processes (default: all cores; 1 = serial)")
    ch.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    ch.add_argument("--timeout", type=float, help="seconds to reach the scheduler and find a worker there (default "
                     "10)")
    ch.add_argument("--out", help="save the chart as OUT.csv and OUT.json")
    ch.add_argument("--plot", help="save a picture of the chart (PNG)")
    ch.add_argument("--json", action="store_true", help="print the chart as JSON")
    ch.add_argument("--resume", metavar="FILE", help="keep the rows of the interrupted chart saved in FILE and "
                    "compute the rest (the same grid)")
    ch.set_defaults(run=_chart)

    cen = sub.add_parser("census", help="every periodic orbit found from many starts, stable and unstable",
                         description="Simulate MODEL from a Sobol set of starts in the box LO..HI (each start's mode "
                         "from the model's declared regions), forward and in reverse time; solve every cycle reached "
                         "or passed near exactly, deflate each signature for more; report the cycles with their "
                         "stability, the equilibria, what each start did, and what the search does not exclude. "
                         "Without --lo/--hi the census runs from the model's own start alone.")
    model_args(cen)
    cen.add_argument("--lo", help="lower corner of the box of starts, comma-separated")
    cen.add_argument("--hi", help="upper corner of the box of starts, comma-separated")
    cen.add_argument("-n", "--starts", type=int, default=64, help="number of starts in the box (default 64)")
    cen.add_argument("--seed", type=int, default=0, help="seed of the Sobol set (default 0)")
    cen.add_argument("--no-reverse", action="store_true", help="do not simulate in reverse time")
    cen.add_argument("--workers", type=int, default=1, help="local worker processes (default 1 = serial)")
    cen.add_argument("--scheduler", help="address of an existing Dask scheduler, e.g. tcp://127.0.0.1:8786")
    cen.add_argument("--timeout", type=float, help="seconds to reach the scheduler and find a worker there (default "
                     "10)")
    cen.add_argument("--out", help="save the census as OUT.json")
    cen.add_argument("--plot", help="save the phase portrait (PNG) in the first two states, or --axes")
    cen.add_argument("--axes", nargs=2, metavar=("X", "Y"), help="the states of the phase portrait")
    cen.add_argument("--json", action="store_true", help="print the cycles and basin fractions as JSON")
    cen.add_argument("--resume", metavar="FILE", help="keep the starts of the interrupted census saved in FILE and "
                     "survey the rest (the same starts and options)")
    cen.set_defaults(run=_census)

    rep = sub.add_parser("reproduce", help="run the studies of the three papers and write out/report.html",
                         description="Run every study (Shen & Wang, Ruderman, Kollár & Stépán continuous and sampled), "
                         "then write a self-contained HTML report of their figures, key numbers, the papers' claims "
                         "beside what was computed, and timings.")
    rep.add_argument("--quick", action="store_true", help="the studies' short forms (minutes instead of an hour)")
    rep.add_argument("--out", default="out", help="output folder (default: out)")
    rep.add_argument("--only", nargs="*", help="run only these studies (shen_wang ruderman kollar_stepan "
                     "kollar_stepan_sampled forced describing_functions); the report covers whatever outputs exist")
    rep.add_argument("--resume", action="store_true", help="skip the studies that already ran to completion in OUT "
                     "in the same form (after an interrupted run)")
    rep.set_defaults(run=_reproduce)
    return parser


# ------------------------------------------------------------------ commands
def _find(args) -> int:
    if args.list:
        from orbits.models import BUNDLED
        for b in BUNDLED.values():
            print(f"{b.name:18s} {b.summary}")
        return 0
    system, x0, mode = _start(args)
    orbit = find_orbit(system, x0=x0, mode=mode, params=_params(args.param), t_max=args.t_max, solver=_solver(args))
    print(json.dumps(orbit.to_dict(), indent=2) if args.json else _describe(orbit))
    return 0


def _continue(args) -> int:
    from .branch import Branch
    from .continuation import continuation, resume_branch

    system, x0, mode = _start(args)
    _check_outputs(args)
    solver = _solver(args)
    options = {"solver": solver, "signature_changes": args.signature_changes, "max_points": args.max_points}
    if args.resume is not None:
        _no_start_with("--resume", args)
        branch = Branch.load(args.resume, system)
        if branch.parameter != args.parameter:
            raise ModelError(f"--resume {args.resume}: that branch is continued in {branch.parameter!r}, not "
                             f"{args.parameter!r}")
        branch = resume_branch(branch, (args.low, args.high), **options)
    else:
        orbit = find_orbit(system, x0=x0, mode=mode, params=_params(args.param), t_max=args.t_max, solver=solver)
        branch = continuation(orbit, args.parameter, (args.low, args.high), direction=_direction(args), **options)
    _report(branch, args, f"branch in {branch.parameter}: {len(branch.points)} points")
    return 0


def _curve(args) -> int:
    from .codim2 import continue_event

    solver, branch, index, event = _picked(args)
    curve = continue_event(event, args.second, (args.low, args.high), event_bounds=args.event_bounds,
                           direction=_direction(args), solver=solver, max_points=args.max_points)
    title = (f"{curve.kind} curve in ({', '.join(curve.parameters)}) from the event at {event.parameter} = "
             f"{event.value:.12g}: {len(curve.points)} points")
    _report(curve, args, title, {"kind": curve.kind, "parameters": list(curve.parameters),
                                 "from": _event_dict(event, index)})
    return 0


def _switch(args) -> int:
    from .continuation import switch_branch

    solver, branch, index, event = _picked(args)
    if event.kind != "period_doubling":
        raise ModelError(f"--event {args.event} is the {event.kind} at {event.parameter} = {event.value:.12g}; branch "
                         f"switching needs a period doubling. {_events_listed(branch)}")
    doubled = switch_branch(event, (args.low, args.high), solver=solver, signature_changes=args.signature_changes,
                            max_points=args.max_points)
    _report(doubled, args, f"branch of the doubled orbit in {doubled.parameter}, from the period doubling at "
            f"{event.parameter} = {event.value:.12g}: {len(doubled.points)} points",
            {"from": _event_dict(event, index)})
    return 0


def _picked(args):
    """(solver, branch, index, event): the event ``--event`` of the branch the verb starts from."""
    system, x0, mode = _start(args)
    _check_outputs(args)
    solver = _solver(args)
    branch = _source(args, system, x0, mode, solver)
    return (solver, branch, *_pick_event(branch, args.event))


def _source(args, system: HybridSystem, x0, mode, solver):
    """The branch an event is taken from: continued now (--along PARAM LOW HIGH) or loaded (--branch FILE)."""
    from .branch import Branch
    from .continuation import continuation

    if args.branch is not None:
        _no_start_with("--branch", args, "the event's own orbit is the start (drop them, or use --along)")
        return Branch.load(args.branch, system)
    name, lo, hi = args.along
    system.params.index(name)
    try:
        low, high = float(lo), float(hi)
    except ValueError:
        raise ModelError(f"--along {name}: LOW and HIGH must be numbers, got {lo!r} {hi!r}") from None
    orbit = find_orbit(system, x0=x0, mode=mode, params=_params(args.param), t_max=args.t_max, solver=solver)
    return continuation(orbit, name, (low, high), solver=solver, max_points=args.max_points)


def _no_start_with(flag: str, args, why: str = "the saved branch's ends are the start (drop them)") -> None:
    """Refuse -p, --x0 and --mode beside an option that takes its start from a file."""
    given = [name for name, value in (("-p", args.param), ("--x0", args.x0), ("--mode", args.mode)) if value]
    if given:
        raise ModelError(f"{', '.join(given)} set the start of a fresh branch; with {flag} {why}")


def _pick_event(branch, spec: str):
    """(index, event) of the event ``spec`` names: an index into ``branch.events``, or a kind or label (the
    first such event)."""
    events = branch.events
    if spec.isdigit():
        if int(spec) >= len(events):
            raise ModelError(f"--event {spec}: no event of that index. {_events_listed(branch)}")
        return int(spec), events[int(spec)]
    for i, e in enumerate(events):
        if spec in (e.kind, e.label):
            return i, e
    raise ModelError(f"--event {spec}: the branch has no such event. {_events_listed(branch)}")


def _events_listed(branch) -> str:
    if not branch.events:
        return f"The branch in {branch.parameter} has no events."
    return "Its events: " + "; ".join(f"{i} {e.kind} at {branch.parameter} = {e.value:.10g}"
                                      for i, e in enumerate(branch.events))


def _event_dict(e, index: int) -> dict:
    return {"index": index, "kind": e.kind, "label": e.label, "parameter": e.parameter, "value": e.value,
            "period": e.point.period, "params": e.point.params, "located": e.located, "segment": e.segment,
            "guard": e.guard, "detail": e.detail}


def _report(branch, args, title: str, extra: dict | None = None) -> None:
    """Save (--out), draw (--plot) and print (text or --json) a branch or curve."""
    if args.out:
        branch.save(args.out)
    if args.plot:
        if hasattr(branch, "parameters"):  # a codim-2 curve, in the plane of its parameters
            _save_figure(lambda: branch.plot(ax=_new_axes()).figure, args.plot)
        elif getattr(args, "multipliers", False):
            _save_figure(lambda: branch.plot("period", multipliers=True)[0], args.plot)
        else:
            _save_figure(lambda: branch.plot("period", ax=_new_axes()).figure, args.plot)
    if args.json:
        print(json.dumps({**(extra or {}), "parameter": branch.parameter, "points": len(branch.points),
                          "stops": {side: stop.to_dict() for side, stop in branch.stops.items()},
                          "events": [_event_dict(e, i) for i, e in enumerate(branch.events)]}, indent=2))
        return
    print(title)
    for i, e in enumerate(branch.events):
        lost = "" if e.located else "  (not located)"
        print(f"  {i:2d} {e.kind:18s} {e.parameter} = {e.value:.12g}  period {e.point.period:.10g}{lost}  {e.detail}")
    for side, stop in branch.stops.items():
        print(f"  {side} end: {stop}")


def _direction(args):
    return {"both": "both", "+": 1, "-": -1}[args.direction]


def _solver(args):
    from .shooting import Shooting

    return None if getattr(args, "solver", None) is None else Shooting(method=args.solver)


def _chart(args) -> int:
    from .charts import chart

    system, x0, mode = _start(args)
    _check_outputs(args)
    axes = []
    for flag_name, (name, lo, hi, n) in (("--x", args.x), ("--y", args.y)):
        system.params.index(name)
        try:
            low, high = float(lo), float(hi)
        except ValueError:
            raise ModelError(f"{flag_name} {name}: LOW and HIGH must be numbers, got {lo!r} {hi!r}") from None
        if not (math.isfinite(low) and math.isfinite(high)):
            raise ModelError(f"{flag_name} {name}: LOW and HIGH must be finite, got {lo!r} {hi!r}")
        try:
            count = int(n)
        except ValueError:
            raise ModelError(f"{flag_name} {name}: N must be a whole number of grid points ≥ 1, got {n!r}") from None
        if count < 1:
            raise ModelError(f"{flag_name} {name}: N must be a whole number of grid points ≥ 1, got {n!r}")
        axes.append((name, np.linspace(low, high, count)))
    if axes[0][0] == axes[1][0]:
        raise ModelError(f"--x and --y both vary {axes[0][0]!r}; give two different parameters")
    if args.workers is not None:
        integer(args.workers, "--workers", least=1)
    task = functools.partial(_measure_at, _model_source(args.model), tuple(x0), mode, tuple(sorted(_params(args.param).items())),
                             axes[0][0], axes[1][0], args.measure, args.t_max)
    previous = None
    if args.resume is not None:
        from .charts import Chart

        previous = Chart.load(args.resume)
    result = chart(task, axes[0], axes[1], workers=args.workers, scheduler=args.scheduler, label=args.measure,
                   resume=previous, timeout=args.timeout)
    if args.out:
        result.save(args.out)
    if args.plot:
        _save_plot(lambda ax: result.plot(ax=ax), args.plot)
    if args.json:
        print(json.dumps({"x": args.x[0], "y": args.y[0], "xs": result.xs.tolist(), "ys": result.ys.tolist(),
                          args.measure: [[None if math.isnan(v) else v for v in row] for row in result.values]}))
    else:
        found = np.isfinite(result.values)
        print(f"{args.measure} over {result.values.shape[1]} × {result.values.shape[0]} points: cycle found at "
              f"{int(found.sum())}, none at {int((~found).sum())}")
    return 0


def _census(args) -> int:
    from .census import Box, census

    system, x0, mode = _start(args)
    _check_outputs(args)
    integer(args.workers, "--workers", least=1)
    params = _params(args.param)
    if (args.lo is None) != (args.hi is None):
        raise ModelError("give both --lo and --hi (the corners of the box of starts), or neither")
    if args.lo is not None:
        starts = Box(_numbers(args.lo, "--lo"), _numbers(args.hi, "--hi"), args.starts, seed=args.seed)
    else:
        starts = [(x0, mode)]
    previous = None
    if args.resume is not None:
        from .census import Census

        previous = Census.load(args.resume, system)
    result = census(system, starts, params=params, t_max=args.t_max, reverse=not args.no_reverse,
                    workers=args.workers, scheduler=args.scheduler, resume=previous,
                    timeout=args.timeout)
    if args.out:
        result.save(args.out)
    if args.plot:
        x, y = args.axes or system.states.names[:2]
        _save_plot(lambda ax: result.plot(x, y, ax=ax), args.plot)
    if args.json:
        print(json.dumps({"cycles": [c.to_dict() for c in result.cycles], "sources": result.sources,
                          "basin_fractions": result.basin_fractions, "summary": result.summary()}, indent=2))
    else:
        print(result.summary())
        for i, (c, src) in enumerate(zip(result.cycles, result.sources)):
            print(f"  cycle {i}: period {c.period:.12g}, {'stable' if c.is_stable else 'unstable'}, "
                  f"max |μ| {np.max(np.abs(c.multipliers), initial=0.0):.6g}, {len(c.signature)} segments, "
                  f"found by {', '.join(src)}")
        for k, v in result.basin_fractions.items():
            print(f"  starts → {k}: {v:.3f}")
    return 0


def _numbers(text: str, what: str) -> list[float]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        raise ModelError(f"{what} must be comma-separated numbers, got {text!r}") from None
    if not all(math.isfinite(v) for v in values):
        raise ModelError(f"{what} must be finite numbers, got {text!r}")
    return values


def _reproduce(args) -> int:
    from .report import reproduce

    check_writable(Path(args.out) / "report.html")
    path = reproduce(Path(args.out), quick=args.quick, only=args.only, resume=args.resume)
    print(f"report: {path}")
    return 0


# ------------------------------------------------------------------ helpers
def _model_source(spec: str | None):
    """A bundled model's name as it is; a model file as (path, its text): what chart workers receive, so that a
    worker started elsewhere runs the same model, by content, not by a path it may not have."""
    if spec is None:
        raise ModelError("give a MODEL: a bundled name (orbits find --list) or a .py file")
    if not spec.endswith(".py"):
        return spec
    path = Path(spec)
    if not path.is_file():
        raise ModelError(f"model file {spec!r} does not exist")
    try:
        return spec, path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError(f"model file {spec} cannot be read: {exc}") from None


def _load_model(spec: str | None):
    """(system, x0, mode) of a bundled model or a model file."""
    return _built(_model_source(spec))


@functools.lru_cache(maxsize=8)
def _built(source):
    """(system, x0, mode) of a bundled model's name or a model file's (path, text) (cached: chart workers
    build it once)."""
    if isinstance(source, tuple):
        spec, text = source
        module = types.ModuleType(Path(spec).stem)
        module.__file__ = spec
        try:  # a model file is Python code and runs as code, like any import
            exec(compile(text, spec, "exec"), module.__dict__)
        except SystemExit as exc:
            raise ModelError(f"model file {spec} called sys.exit({exc.code!r}) while loading; a model file must "
                             "define system, x0 and mode, not exit") from None
        except SyntaxError as exc:
            raise ModelError(f"model file {spec} has a syntax error at line {exc.lineno}: {exc.msg}") from None
        except OrbitsError as exc:
            raise ModelError(f"model file {spec}: {exc}") from None
        except Exception as exc:
            raise ModelError(f"model file {spec} raised {type(exc).__name__} while loading: {exc}") from None
        missing = [a for a in ("system", "x0", "mode") if not hasattr(module, a)]
        if missing:
            raise ModelError(f"{spec} must define system (a HybridSystem), x0 and mode; missing: {missing}")
        if not isinstance(module.system, HybridSystem):
            raise ModelError(f"{spec}: system must be an orbits.HybridSystem, got {type(module.system).__name__}")
        return module.system, module.x0, module.mode
    from orbits.models import load
    bundled = load(source)
    return bundled.build(), bundled.x0, bundled.mode


def _start(args):
    system, x0, mode = _load_model(args.model)
    if args.x0 is not None:
        x0 = _numbers(args.x0, "--x0")
        system.state_vector(x0, "--x0")
    if args.mode is not None:
        system.mode(args.mode)
    if args.t_max is not None:
        positive(args.t_max, "--t-max")
    return system, x0, args.mode or mode


def _measure_at(source, x0: tuple, mode: str, base: tuple, x_name: str, y_name: str, measure: str,
                t_max: float | None, x: float, y: float) -> float:
    """One grid point of ``orbits chart`` (module level, so that worker processes can run it); ``source`` is
    the model as :func:`_model_source` gives it."""
    system, _, _ = _built(source)
    try:
        orbit = find_orbit(system, x0=list(x0), mode=mode, params={**dict(base), x_name: x, y_name: y}, t_max=t_max)
    except OrbitsError:
        return 0.0 if measure in ("exists", "stable") else math.nan
    return {"period": orbit.period, "stable": float(orbit.is_stable), "exists": 1.0,
            "max_multiplier": float(np.max(np.abs(orbit.multipliers))) if orbit.multipliers.size else 0.0}[measure]


def _check_outputs(args) -> None:
    """Refuse unwritable --out and --plot paths before any work is done."""
    for name in ("out", "plot"):
        target = getattr(args, name, None)
        if target:
            check_writable(result_path(target, ".json") if name == "out" else target)
    if getattr(args, "plot", None):
        _check_figure_name(args.plot)


def _check_figure_name(path: str) -> None:
    """Refuse a --plot file whose suffix matplotlib cannot write, before the work starts."""
    from matplotlib.backend_bases import FigureCanvasBase

    kinds = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in kinds:
        raise ModelError(f"--plot {path}: give a figure file ending in one of {', '.join('.' + k for k in sorted(kinds))}")


def _save_plot(draw, path: str) -> None:
    """Save the figure ``draw(ax)`` draws into one new axes."""
    _save_figure(lambda: (ax := _new_axes(), draw(ax))[0].figure, path)


def _new_axes():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt.subplots(figsize=(6.5, 4.5))[1]


def _save_figure(make, path: str) -> None:
    """Save the figure ``make()`` returns as ``path`` (PNG) and close it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    check_writable(path)
    fig = make()
    try:
        fig.tight_layout()
        fig.savefig(path, dpi=130)
    finally:
        plt.close(fig)


def _params(items: list[str]) -> dict[str, float]:
    out = {}
    for item in items:
        name, sep, value = item.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ModelError(f"parameter override {item!r} must look like name=value")
        if name in out:
            raise ModelError(f"parameter {name!r} is given twice (-p {name}={out[name]:g} and -p {item}); give it once")
        try:
            out[name] = float(value)
        except ValueError:
            raise ModelError(f"parameter {name!r}: {value!r} is not a number") from None
        if not math.isfinite(out[name]):
            raise ModelError(f"parameter {name!r} must be finite, got {value!r}")
    return out


def _describe(orbit: Orbit) -> str:
    mu = orbit.multipliers
    params = ", ".join(f"{k}={v:g}" for k, v in orbit.params.items())
    lines = [
        f"system       {orbit.system.name} (states {', '.join(orbit.system.states.names)}; {params})",
        f"signature    {orbit.signature}",
        f"period       {orbit.period:.12g}",
        f"durations    {'  '.join(f'{d:.12g}' for d in orbit.durations)}",
        f"multipliers  {'  '.join(_complex(m) for m in mu)}",
        f"|multiplier| {'  '.join(f'{abs(m):.6g}' for m in mu)}",
        f"stable       {'yes' if orbit.is_stable else 'no'}",
        f"residual     {orbit.residual:.1e}",
    ]
    return "\n".join(lines)


def _complex(m: complex) -> str:
    return f"{m.real:.6g}" if abs(m.imag) <= 1e-14 * max(1.0, abs(m)) else f"{m.real:.6g}{m.imag:+.6g}j"


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
