"""Robustness probe of orbits: careless or hostile input, as a user would try it, through the Python API and the
command line. A standalone script, not a pytest module. From the repository root:

    .venv/bin/python tests/probes.py              # every case: writes out/probes.csv, prints the summary table
    .venv/bin/python tests/probes.py find cli-    # only the cases whose id starts with one of these prefixes

Every case declares what is right:

- ``error`` (bad input): the API must raise an ``orbits.OrbitsError`` whose message is one non-empty line; the
  command line must exit with 1 or 2 and print exactly one line on stderr, starting ``orbits:``.
- ``result`` (odd but valid input): the answer must come back and pass a check against something independent
  (a closed form, a reference computation written here, an obvious invariant).

Outcomes: ``clear error`` and ``correct result`` are what was expected; ``traceback`` is any other exception
(API) or a traceback, an ``internal error`` line, or any other failure than one ``orbits:`` line (CLI; argparse's
usage errors land here too); ``hang`` is no answer within :data:`CASE_TIMEOUT` s; ``silent`` is a result (or
exit 0) where an error was due, a result that fails its check, or NaN in the output; ``refused`` is a clean
error where a result was due.

API cases run in worker subprocesses (this file with ``--worker``), each case under ``signal.alarm``; a worker
that stops answering is killed, its case counted as a hang, and a new worker takes the rest. Each CLI case runs
``orbits ...`` in its own subprocess. Scratch files go to /tmp/probe_work/.
"""

from __future__ import annotations

import csv
import functools
import inspect
import json
import math
import os
import queue
import re
import shlex
import signal
import subprocess
import sys
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from helpers import relay1

ROOT = Path(__file__).resolve().parent.parent
ORBITS = ROOT / ".venv" / "bin" / "orbits"
SCRATCH = Path("/tmp/probe_work")
CLI_DIR = SCRATCH / "cli"
MODELS = SCRATCH / "models"
CASE_TIMEOUT = 60
GRACE = 20  # seconds beyond CASE_TIMEOUT before a silent worker is killed
LANES = 2  # API workers and CLI cases run this many at a time
OUTCOMES = ("clear error", "correct result", "traceback", "hang", "silent", "refused")
NAN = float("nan")
INF = float("inf")


class Timeout(BaseException):
    """Raised by the alarm in a worker (a BaseException, so that no ``except Exception`` swallows it)."""


@dataclass
class Case:
    id: str
    surface: str  # "api" or "cli"
    description: str
    expected: str  # "error" or "result"
    run: Callable | list  # api: a function of no arguments; cli: the argv after `orbits`
    check: Callable | None = None  # api: check(value); cli: check(stdout); True when the result is right


def E(description: str, run) -> tuple:
    """A bad-input case: must end in a clear error."""
    return description, "error", run, None


def R(description: str, run, check: Callable) -> tuple:
    """An odd-but-valid case: must give a result that passes ``check``."""
    return description, "result", run, check


# ====================================================================== systems with known answers
LN3 = math.log(3.0)


SIG = [("up", "hi"), ("down", "lo")]


def two_states():
    """An empty system of states x, v and parameter k, to build wrongly."""
    import orbits

    return orbits.HybridSystem(("x", "v"), {"k": 1.0})


def built(step: Callable):
    """A two-state system with ``step(s, x, v, k)`` applied to it."""
    s = two_states()
    x, v = s.states
    step(s, x, v, s.params.k)
    return s


def on_relay(step: Callable):
    """relay1() with ``step(s, x, a)`` applied to it."""
    s = relay1()
    step(s, s.states[0], s.params.a)
    return s


def one_mode(rhs: Callable, guard: Callable | None = None):
    """A one-state system with mode m, ẋ = rhs(x) and, if given, an event e on guard(x) back into m."""
    import orbits

    s = orbits.HybridSystem(("x",), {"k": 1.0}, name="one_mode")
    x = s.states[0]
    s.add_mode("m", [rhs(x)])
    if guard is not None:
        s.add_event("e", guard(x), +1)
        s.add_transition("m", "e", "m", reset={"x": 0.0})
    return s


def centre():
    """ẋ = v, v̇ = −x with a section x = 0 back into the same mode: a continuum of cycles."""
    import orbits

    s = orbits.HybridSystem(("x", "v"), {"k": 1.0}, name="centre")
    x, v = s.states
    s.add_mode("m", [v, -s.params.k * x])
    s.add_event("cross", x, +1)
    s.add_transition("m", "cross", "m")
    return s


def belt(**params):
    from orbits.models.belt import coulomb_belt

    return coulomb_belt(**params)


def belt_period(vb: float, m: float = 1.0, k: float = 1.0, Fs: float = 1.5, Fk: float = 1.0) -> float:
    """Undamped stick–slip period in closed form: 2Δ/vb + (π + 2 atan(vb/(ωΔ)))/ω (models/belt.py)."""
    w, d = math.sqrt(k / m), (Fs - Fk) / k
    return 2 * d / vb + (math.pi + 2 * math.atan(vb / (w * d))) / w


def relay3():
    from orbits.models import BUNDLED

    return BUNDLED["relay"].build()


@functools.cache
def relay3_period() -> float:
    """The bundled relay around 1/(s+1)^3, computed here: the symmetric cycle's half period h solves C x0(h) = 0
    with x0 = −(I + e^{Ah})^{-1} A^{-1}(e^{Ah} − I) B (−d), in the plant's own canonical form."""
    from scipy.linalg import expm
    from scipy.optimize import brentq

    A = np.array([[0.0, 1, 0], [0, 0, 1], [-1, -3, -3]])
    B, C = np.array([0.0, 0, 1]), np.array([1.0, 0, 0])

    def crossing(h):
        e = expm(A * h)
        return C @ -np.linalg.solve(np.eye(3) + e, np.linalg.solve(A, (e - np.eye(3)) @ B * -1.0))

    return 2 * brentq(crossing, 1.0, 2.5, xtol=1e-15)


def close(a, b, rel: float = 1e-9) -> bool:
    return bool(np.isfinite(a)) and abs(a - b) <= rel * abs(b)


def is_relay1(orbit, w: float = 1.0) -> bool:
    return close(orbit.period, 2 * LN3 / w) and orbit.residual <= 1e-10 and bool(np.all(np.isfinite(orbit.states)))


def product(x: float, y: float) -> float:
    return x * y


def small_product(x: float, y: float) -> float:
    """x·y below 5, NaN from there on (a chart task where some points find nothing)."""
    return x * y if x * y < 5 else NAN


# fixtures, built once per worker
def scratch() -> Path:
    path = SCRATCH / f"api-{os.getpid()}"
    path.mkdir(parents=True, exist_ok=True)
    return path


def write(name: str, content: str | bytes | None) -> Path:
    """``content`` in a scratch file ``name`` (None: ``name`` made a folder)."""
    return put(scratch() / name, content)


def put(target: Path, content: str | bytes | None) -> Path:
    """``content`` written to ``target`` (None: ``target`` made a folder)."""
    if content is None:
        target.mkdir(exist_ok=True)
    elif isinstance(content, bytes):
        target.write_bytes(content)
    else:
        target.write_text(content)
    return target


@functools.cache
def belt_orbit():
    import orbits

    return orbits.find_orbit(belt(), x0=[0.0, 0.5], mode="stick")


@functools.cache
def belt_branch():
    import orbits

    return orbits.continuation(belt_orbit(), "vb", (0.45, 0.55), max_points=3, progress=False)


@functools.cache
def saved(kind: str) -> Path:
    """The JSON file of a saved branch (of the belt), chart or census (of relay1)."""
    import orbits

    if kind == "branch":
        return belt_branch().save(scratch() / "belt_branch")[0]
    if kind == "chart":
        return orbits.chart(small_product, ("a", [1.0, 2.0]), ("b", [3.0, 4.0]), workers=1).save(scratch() / "chart")[0]
    return orbits.census(relay1(), [([0.0], "up")], progress=False).save(scratch() / "census")


def edited(kind: str, change: Callable, name: str) -> Path:
    """A copy of the saved ``kind`` file with ``change(data)`` applied to its JSON."""
    data = json.loads(saved(kind).read_text())
    change(data)
    return write(name, json.dumps(data))


def load(kind: str, path):
    import orbits

    if kind == "branch":
        return orbits.Branch.load(path)
    if kind == "chart":
        return orbits.Chart.load(path)
    return orbits.Census.load(path, relay1())


def cont(*args, **options):
    import orbits

    return orbits.continuation(belt_orbit(), *args, **{"progress": False, **options})


def find(**options):
    import orbits

    return orbits.find_orbit(relay1(), **options)


def sim(*args, **options):
    import orbits

    return orbits.simulate(relay1(), *args, **options)


def nan_state(data: dict) -> None:
    data["points"][0]["states"][0][0] = NAN


def nan_census_state(data: dict) -> None:
    data["cycles"][0]["states"][0][0] = NAN


def nan_chart_axis(data: dict) -> None:
    data["xs"][0] = NAN


def chart_wrong_shape(data: dict) -> None:
    data["values"] = [[1.0, 2.0, 3.0]]


def round_trip_branch():
    import orbits

    return orbits.Branch.load(saved("branch"), belt())


def round_trip_chart():
    saved("chart")
    return load("chart", scratch() / "chart")


def round_trip_census():
    return load("census", saved("census"))


def api_groups():
    import casadi as ca

    import orbits

    Sh, Co, Box = orbits.Shooting, orbits.Continuation, orbits.Box
    stray = ca.SX.sym("z")  # a symbol no system declares
    files = {
        "missing": lambda kind: scratch() / f"no_such_{kind}.json",
        "a folder": lambda kind: write(f"folder_{kind}.json", None),
        "an empty file": lambda kind: write(f"empty_{kind}.json", ""),
        "truncated JSON": lambda kind: write(f"cut_{kind}.json", saved(kind).read_text()[: saved(kind).stat().st_size // 2]),
        "JSON of the wrong format": lambda kind: write(f"wrong_{kind}.json", '{"format": "orbits.nothing/9"}'),
        "a JSON list": lambda kind: write(f"list_{kind}.json", "[1, 2, 3]"),
        "deeply nested JSON": lambda kind: write(f"deep_{kind}.json", "[" * 100000 + "]" * 100000),
        "binary garbage": lambda kind: write(f"bin_{kind}.json", bytes(range(256)) * 4),
        "the right format, no fields": lambda kind: write(f"bare_{kind}.json", json.dumps(
            {"format": json.loads(saved(kind).read_text())["format"]})),
    }
    file_cases = [E(f"{kind.capitalize()}.load on {what}", functools.partial(
        lambda make, kind: load(kind, make(kind)), make, kind)) for what, make in files.items()
        for kind in ("branch", "chart", "census")]

    return {
        "build": [
            E("states empty", lambda: orbits.HybridSystem((), {})),
            E("states one string", lambda: orbits.HybridSystem("xv", {})),
            E("states a number", lambda: orbits.HybridSystem(42, {})),
            E("states duplicate", lambda: orbits.HybridSystem(("x", "x"), {})),
            E("state name starts with a digit", lambda: orbits.HybridSystem(("1x",), {})),
            E("state name with a space", lambda: orbits.HybridSystem(("x y",), {})),
            E("state name None", lambda: orbits.HybridSystem((None,), {})),
            E("state name empty", lambda: orbits.HybridSystem(("",), {})),
            E("state and parameter of the same name", lambda: orbits.HybridSystem(("x",), {"x": 1.0})),
            E("parameter NaN", lambda: orbits.HybridSystem(("x",), {"k": NAN})),
            E("parameter inf", lambda: orbits.HybridSystem(("x",), {"k": INF})),
            E("parameter a string", lambda: orbits.HybridSystem(("x",), {"k": "abc"})),
            E("parameter None", lambda: orbits.HybridSystem(("x",), {"k": None})),
            E("parameter a list", lambda: orbits.HybridSystem(("x",), {"k": [1, 2]})),
            E("parameter name empty", lambda: orbits.HybridSystem(("x",), {"": 1.0})),
            E("parameter name not an identifier", lambda: orbits.HybridSystem(("x",), {"k-1": 1.0})),
            E("params a list", lambda: orbits.HybridSystem(("x",), ["k"])),
            E("name empty", lambda: orbits.HybridSystem(("x",), {}, name="")),
            E("name a number", lambda: orbits.HybridSystem(("x",), {}, name=5)),
            E("affine_flow unknown", lambda: orbits.HybridSystem(("x",), {}, affine_flow="magic")),
            E("mode with too few entries", lambda: built(lambda s, x, v, k: s.add_mode("m", [v]))),
            E("mode with too many entries", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, -x, 0]))),
            E("mode in an undeclared symbol", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, -stray]))),
            E("mode entry a string", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, "x"]))),
            E("mode entry NaN", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, NAN]))),
            E("mode rhs None", lambda: built(lambda s, x, v, k: s.add_mode("m", None))),
            E("mode defined twice", lambda: built(lambda s, x, v, k: (s.add_mode("m", [v, -x]), s.add_mode("m", [v, x])))),
            E("mode name empty", lambda: built(lambda s, x, v, k: s.add_mode("", [v, -x]))),
            E("mode name a number", lambda: built(lambda s, x, v, k: s.add_mode(3, [v, -x]))),
            E("mode region in an undeclared symbol", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, -x], region=stray))),
            E("mode region an empty list", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, -x], region=[]))),
            E("mode region a string", lambda: built(lambda s, x, v, k: s.add_mode("m", [v, -x], region="x > 0"))),
            E("event guard in an undeclared symbol", lambda: built(lambda s, x, v, k: s.add_event("e", stray, 1))),
            E("event direction 2", lambda: built(lambda s, x, v, k: s.add_event("e", x, 2))),
            E("event direction 'up'", lambda: built(lambda s, x, v, k: s.add_event("e", x, "up"))),
            E("event direction NaN", lambda: built(lambda s, x, v, k: s.add_event("e", x, NAN))),
            E("event guard a vector", lambda: built(lambda s, x, v, k: s.add_event("e", ca.vertcat(x, v), 1))),
            E("event defined twice", lambda: built(lambda s, x, v, k: (s.add_event("e", x, 1), s.add_event("e", v, 1)))),
            E("transition from an unknown mode", lambda: on_relay(lambda s, x, a: s.add_transition("nope", "hi", "up"))),
            E("transition on an unknown event", lambda: on_relay(lambda s, x, a: s.add_transition("up", "nope", "down"))),
            E("transition to an unknown mode", lambda: on_relay(lambda s, x, a: s.add_transition("up", "lo", "nope"))),
            E("reset of an unknown state", lambda: on_relay(lambda s, x, a: s.add_transition("up", "lo", "down",
                                                                                             reset={"zz": 0}))),
            E("reset in an undeclared symbol", lambda: on_relay(lambda s, x, a: s.add_transition("up", "lo", "down",
                                                                                                 reset={"x": stray}))),
            E("reset of the wrong length", lambda: on_relay(lambda s, x, a: s.add_transition("up", "lo", "down",
                                                                                             reset=[1.0, 2.0]))),
            E("transition defined twice", lambda: on_relay(lambda s, x, a: s.add_transition("up", "hi", "down"))),
            E("condition a vector", lambda: on_relay(lambda s, x, a: s.add_transition("up", "lo", "down",
                                                                                      condition=ca.vertcat(x, x)))),
            E("sliding mode with an unknown neighbour", lambda: on_relay(lambda s, x, a: s.add_sliding_mode(
                "sl", x, "nope", "down"))),
            E("sliding surface in an undeclared symbol", lambda: on_relay(lambda s, x, a: s.add_sliding_mode(
                "sl", stray, "up", "down"))),
            E("units for an unknown name", lambda: relay1(units={"zz": "m"})),
            E("unit a number", lambda: relay1(units={"x": 5})),
            E("units a string", lambda: relay1(units="m")),
            E("time_unit a number", lambda: relay1(time_unit=5)),
            E("forcing_period 0", lambda: relay1(forcing_period=0)),
            E("forcing_period negative", lambda: relay1(forcing_period=-1.0)),
            E("forcing_period NaN", lambda: relay1(forcing_period=NAN)),
            E("forcing_period inf", lambda: relay1(forcing_period=INF)),
            E("forcing_period an unknown parameter", lambda: relay1(forcing_period="nope")),
            E("forcing_period a list", lambda: relay1(forcing_period=[1.0])),
            E("phase name clashes with a state", lambda: relay1(state="phase", forcing_period=1.0)),
            E("system.time without forcing", lambda: relay1().time),
            R("a unicode state name", lambda: orbits.find_orbit(relay1(state="x_é"), x0=[0.0], mode="up"), is_relay1),
            R("a state called 'time'", lambda: orbits.find_orbit(relay1(state="time"), x0=[0.0], mode="up"), is_relay1),
            R("units and time_unit declared", lambda: orbits.find_orbit(relay1(units={"x": "m", "a": "m"}, time_unit="s"),
                                                                       x0=[0.0], mode="up"), is_relay1),
            R("integer x0 and an integer parameter", lambda: find(x0=[0], mode="up", params={"a": 2}), is_relay1),
        ],
        "sim": [
            E("x0 of the wrong length", lambda: sim([0.0, 1.0], "up", 5.0)),
            E("x0 NaN", lambda: sim([NAN], "up", 5.0)),
            E("x0 inf", lambda: sim([INF], "up", 5.0)),
            E("x0 a string", lambda: sim("abc", "up", 5.0)),
            E("x0 None", lambda: sim(None, "up", 5.0)),
            E("x0 empty", lambda: sim([], "up", 5.0)),
            E("t_end negative", lambda: sim([0.0], "up", -1.0)),
            E("t_end NaN", lambda: sim([0.0], "up", NAN)),
            E("t_end inf", lambda: sim([0.0], "up", INF)),
            E("t_end a word", lambda: sim([0.0], "up", "ten")),
            E("t_end None", lambda: sim([0.0], "up", None)),
            E("unknown mode", lambda: sim([0.0], "nope", 5.0)),
            E("mode None", lambda: sim([0.0], None, 5.0)),
            E("params with an unknown name", lambda: sim([0.0], "up", 5.0, params={"zz": 1.0})),
            E("params with a NaN value", lambda: sim([0.0], "up", 5.0, params={"a": NAN})),
            E("max_events 0", lambda: sim([0.0], "up", 5.0, max_events=0)),
            E("max_events negative", lambda: sim([0.0], "up", 5.0, max_events=-1)),
            E("a field that is NaN (sqrt of a negative state)", lambda: orbits.simulate(
                one_mode(lambda x: ca.sqrt(x) - 2.0), [1.0], "m", 5.0)),
            E("a field that blows up in finite time", lambda: orbits.simulate(one_mode(lambda x: x * x), [1.0], "m", 5.0)),
            R("t_end 0: the start alone", lambda: sim([0.25], "up", 0.0),
              lambda s: s.final_time == 0.0 and float(s.final_state[0]) == 0.25),
            R("event times in closed form (ln 2, ln 2 + ln 3)", lambda: sim([0], "up", 3.0),
              lambda s: close(s.crossings[0].t, math.log(2)) and close(s.crossings[1].t, math.log(6))
              and [c.event for c in s.crossings[:2]] == ["hi", "lo"]),
        ],
        "find": [
            E("signature a number", lambda: find(signature=42, x0=[0.0])),
            E("signature a string", lambda: find(signature="up", x0=[0.0])),
            E("signature empty", lambda: find(signature=[], x0=[0.0])),
            E("signature entry of one name", lambda: find(signature=[("up",)], x0=[0.0])),
            E("signature entry of three names", lambda: find(signature=[("up", "hi", "x")], x0=[0.0])),
            E("signature with an unknown event", lambda: find(signature=[("up", "nope"), ("down", "lo")], x0=[-0.5])),
            E("signature with an unknown mode", lambda: find(signature=[("nope", "hi"), ("down", "lo")], x0=[-0.5])),
            E("signature that does not close", lambda: find(signature=[("up", "hi")], x0=[-0.5])),
            E("signature with events not live in their modes", lambda: find(signature=[("up", "lo"), ("down", "hi")], x0=[0.0])),
            E("signature and neither x0 nor states", lambda: find(signature=SIG)),
            E("states of the wrong shape", lambda: find(signature=SIG, states=[[0.0]], durations=[1.0, 1.0])),
            E("states of the wrong width", lambda: find(signature=SIG, states=[[0.0, 1.0], [1.0, 0.0]], durations=[1.0, 1.0])),
            E("durations of the wrong length", lambda: find(signature=SIG, states=[[-0.5], [0.5]], durations=[1.0])),
            R("durations negative (a guess: repaired to the orbit)",
              lambda: find(signature=SIG, states=[[-0.5], [0.5]], durations=[-1.0, 1.0]), is_relay1),
            E("durations NaN", lambda: find(signature=SIG, states=[[-0.5], [0.5]], durations=[NAN, 1.0])),
            R("durations all zero (a guess: repaired to the orbit)",
              lambda: find(signature=SIG, states=[[-0.5], [0.5]], durations=[0.0, 0.0]), is_relay1),
            E("durations strings", lambda: find(signature=SIG, states=[[-0.5], [0.5]], durations=["a", "b"])),
            E("states NaN", lambda: find(signature=SIG, states=[[NAN], [0.5]], durations=[1.0, 1.0])),
            E("states a string", lambda: find(signature=SIG, states="abc", durations=[1.0, 1.0])),
            E("durations without states", lambda: find(signature=SIG, durations=[1.0, 1.0])),
            E("x0 of the wrong length", lambda: find(x0=[0.0, 1.0], mode="up")),
            E("x0 NaN", lambda: find(x0=[NAN], mode="up")),
            E("unknown mode", lambda: find(x0=[0.0], mode="nope")),
            E("no mode, and no regions to pick one", lambda: find(x0=[0.0])),
            E("neither x0 nor mode", lambda: find()),
            E("params with an unknown name", lambda: find(x0=[0.0], mode="up", params={"zz": 1.0})),
            E("params with a string value", lambda: find(x0=[0.0], mode="up", params={"a": "big"})),
            E("params with a NaN value", lambda: find(x0=[0.0], mode="up", params={"a": NAN})),
            E("params with an inf value", lambda: find(x0=[0.0], mode="up", params={"a": INF})),
            E("params with a None value", lambda: find(x0=[0.0], mode="up", params={"a": None})),
            E("params a list", lambda: find(x0=[0.0], mode="up", params=[1.0])),
            E("solver a string", lambda: find(x0=[0.0], mode="up", solver="ipopt")),
            E("t_max inf", lambda: find(x0=[0.0], mode="up", t_max=INF)),
            E("t_max a string", lambda: find(x0=[0.0], mode="up", t_max="10")),
            E("t_max negative", lambda: find(x0=[0.0], mode="up", t_max=-5.0)),
            E("t_max too short to settle", lambda: find(x0=[0.0], mode="up", t_max=1e-6)),
            E("a negative a: the motion comes to rest", lambda: find(x0=[0.0], mode="up", params={"a": -1.0})),
            E("solver time limit 1e-9 s", lambda: find(signature=SIG, x0=[-0.4], solver=orbits.Shooting(time_limit=1e-9))),
            E("a guard never reached", lambda: orbits.find_orbit(one_mode(lambda x: -x + 1, lambda x: x - 2), x0=[0.0],
                                                                  mode="m")),
            E("a guard never reached, with a signature", lambda: orbits.find_orbit(
                one_mode(lambda x: -x + 1, lambda x: x - 2), [("m", "e")], x0=[0.0])),
            E("no events at all", lambda: orbits.find_orbit(one_mode(lambda x: -x), x0=[1.0], mode="m")),
            E("a centre (a continuum of cycles)", lambda: orbits.find_orbit(centre(), x0=[0.0, 1.0], mode="m")),
            E("a field that is NaN", lambda: orbits.find_orbit(one_mode(lambda x: ca.sqrt(x) - 2.0, lambda x: x - 5),
                                                                x0=[1.0], mode="m")),
            E("a field that blows up in finite time", lambda: orbits.find_orbit(
                one_mode(lambda x: x * x, lambda x: x - 1e9), x0=[1.0], mode="m")),
            R("settling from x0 = 0", lambda: find(x0=[0.0], mode="up"), is_relay1),
            R("x0 an integer NumPy array", lambda: find(x0=np.array([0]), mode="up"), is_relay1),
            R("params as NumPy floats, a = 3", lambda: find(x0=(0,), mode="up", params={"a": np.float64(3.0)}),
              lambda o: is_relay1(o) and close(float(np.max(np.abs(o.states))), 1.5)),
            R("a tiny amplitude, a = 1e-9", lambda: find(x0=[0.0], mode="up", params={"a": 1e-9}), is_relay1),
            R("a huge amplitude, a = 1e9", lambda: find(x0=[0.0], mode="up", params={"a": 1e9}), is_relay1),
            R("a fast time scale, w = 1e6", lambda: orbits.find_orbit(relay1(w=1e6), x0=[0.0], mode="up"),
              lambda o: is_relay1(o, w=1e6)),
            R("a signature and x0", lambda: find(signature=SIG, x0=[-0.5]), is_relay1),
            R("a signature as lists, not tuples", lambda: find(signature=[list(s) for s in SIG], x0=[-0.5]), is_relay1),
            R("a signature rotated to start in down", lambda: find(signature=SIG[::-1], x0=[0.5]), is_relay1),
            R("a rough guess of states and durations", lambda: find(signature=SIG, states=[[-0.45], [0.52]],
                                                                   durations=[1.0, 1.2]), is_relay1),
            R("Newton alone", lambda: find(x0=[0.0], mode="up", solver=orbits.Shooting(method="newton")), is_relay1),
            R("the belt at vb = 0.3 (closed form)", lambda: orbits.find_orbit(belt(), x0=[0.0, 0.3], mode="stick",
                                                                              params={"vb": 0.3}),
              lambda o: close(o.period, belt_period(0.3))),
        ],
        "shoot": [
            E("method unknown", lambda: Sh(method="foo")),
            E("method None", lambda: Sh(method=None)),
            E("tol 0", lambda: Sh(tol=0)),
            E("tol negative", lambda: Sh(tol=-1e-12)),
            E("tol NaN", lambda: Sh(tol=NAN)),
            E("tol inf", lambda: Sh(tol=INF)),
            E("tol a string", lambda: Sh(tol="1e-9")),
            E("samples 0", lambda: Sh(samples=0)),
            E("samples 2.5", lambda: Sh(samples=2.5)),
            E("samples True", lambda: Sh(samples=True)),
            E("max_newton 0", lambda: Sh(max_newton=0)),
            E("max_newton 3.0", lambda: Sh(max_newton=3.0)),
            E("max_ipopt_iter 0", lambda: Sh(max_ipopt_iter=0)),
            E("max_ipopt_iter a string", lambda: Sh(max_ipopt_iter="500")),
            E("time_limit 0", lambda: Sh(time_limit=0)),
            E("time_limit negative", lambda: Sh(time_limit=-1)),
            E("time_limit NaN", lambda: Sh(time_limit=NAN)),
            E("time_limit None", lambda: Sh(time_limit=None)),
            E("ipopt_options a string", lambda: Sh(ipopt_options="max_iter=5")),
            E("ipopt_options an unknown option", lambda: Sh(ipopt_options={"nonsense": 1})),
            E("ipopt_options a bad value", lambda: Sh(ipopt_options={"max_iter": "abc"})),
            E("an unknown keyword", lambda: Sh(foo=1)),
            E("replace with an unknown keyword", lambda: Sh().replace(foo=1)),
            E("replace with a bad value", lambda: Sh().replace(tol=-1)),
            E("replace(**bad) with a bad method", lambda: Sh().replace(**{"method": 3})),
            R("samples a NumPy integer", lambda: Sh(samples=np.int64(4)), lambda s: s.samples == 4),
            R("a loose tolerance and one sample", lambda: find(x0=[0.0], mode="up", solver=Sh(tol=1e-9, samples=1)),
              lambda o: close(o.period, 2 * LN3, 1e-8)),
        ],
        "cset": [
            E("ds 0", lambda: Co(ds=0)),
            E("ds negative", lambda: Co(ds=-0.1)),
            E("ds NaN", lambda: Co(ds=NAN)),
            E("ds a string", lambda: Co(ds="0.1")),
            E("ds below ds_min", lambda: Co(ds=1e-12)),
            E("ds above ds_max", lambda: Co(ds=1.0)),
            E("ds_min 0", lambda: Co(ds_min=0)),
            E("ds_max inf", lambda: Co(ds_max=INF)),
            E("tol 0", lambda: Co(tol=0)),
            E("max_corrector 0", lambda: Co(max_corrector=0)),
            E("max_points 1", lambda: Co(max_points=1)),
            E("max_points NaN", lambda: Co(max_points=NAN)),
            E("samples 0", lambda: Co(samples=0)),
            E("detect an unknown kind", lambda: Co(detect=("nope",))),
            E("detect a number", lambda: Co(detect=5)),
            E("locate_tol 0", lambda: Co(locate_tol=0)),
            E("signature_changes a string", lambda: Co(signature_changes="yes")),
            E("max_signature_changes -1", lambda: Co(max_signature_changes=-1)),
            E("period_limit 1", lambda: Co(period_limit=1)),
            E("period_limit NaN", lambda: Co(period_limit=NAN)),
            E("amplitude_limit negative", lambda: Co(amplitude_limit=-1)),
            E("amplitude_growth 0", lambda: Co(amplitude_growth=0)),
            E("time_limit 0", lambda: Co(time_limit=0)),
            E("time_limit NaN", lambda: Co(time_limit=NAN)),
            E("progress a string", lambda: Co(progress="yes")),
            E("points_at strings", lambda: Co(points_at=("a",))),
            E("points_at NaN", lambda: Co(points_at=(NAN,))),
            E("an unknown keyword", lambda: Co(foo=1)),
            E("replace with an unknown keyword", lambda: Co().replace(foo=1)),
            E("replace(**bad) with bad values", lambda: Co().replace(**{"ds": -1, "max_points": 0})),
            R("points_at one number", lambda: Co(points_at=0.3), lambda c: c.points_at == (0.3,)),
            R("ds a NumPy float", lambda: Co(ds=np.float64(0.01)), lambda c: c.ds == 0.01),
        ],
        "cont": [
            E("unknown parameter", lambda: cont("zz", (0.4, 0.6))),
            E("a state as the parameter", lambda: cont("x", (0.4, 0.6))),
            E("bounds reversed", lambda: cont("vb", (0.6, 0.4))),
            E("bounds equal", lambda: cont("vb", (0.5, 0.5))),
            E("bounds NaN", lambda: cont("vb", (NAN, 0.6))),
            E("bounds to infinity", lambda: cont("vb", (0.0, INF))),
            E("start outside the bounds", lambda: cont("vb", (0.6, 0.9))),
            E("bounds a string", lambda: cont("vb", "ab")),
            E("bounds of one number", lambda: cont("vb", (0.4,))),
            E("bounds None", lambda: cont("vb", None)),
            E("direction 2", lambda: cont("vb", (0.4, 0.6), direction=2)),
            E("direction 'up'", lambda: cont("vb", (0.4, 0.6), direction="up")),
            E("orbit a string", lambda: orbits.continuation("belt", "vb", (0.4, 0.6))),
            E("settings a string", lambda: cont("vb", (0.4, 0.6), settings="fast")),
            E("solver a string", lambda: cont("vb", (0.4, 0.6), solver="newton")),
            E("an unknown keyword", lambda: cont("vb", (0.4, 0.6), nonsense=1)),
            E("max_points 1 as a keyword", lambda: cont("vb", (0.4, 0.6), max_points=1)),
            E("events a list", lambda: cont("vb", (0.4, 0.6), events=[1], max_points=3)),
            E("an event that is not callable", lambda: cont("vb", (0.4, 0.6), events={"e": "x"}, max_points=3)),
            E("branch.at outside the branch", lambda: belt_branch().at(0.9)),
            E("branch.at NaN", lambda: belt_branch().at(NAN)),
            E("branch.at a string", lambda: belt_branch().at("x")),
            E("branch.plot of an unknown column", lambda: belt_branch().plot("nope")),
            E("continue_event of a number", lambda: orbits.continue_event(42, "c", (0.0, 1.0))),
            E("switch_branch of a string", lambda: orbits.switch_branch("pd", (0.0, 1.0))),
            E("continue_period bounds reversed", lambda: orbits.continue_period(belt_orbit(), "vb", (7.0, 6.0))),
            E("continue_period in an unknown parameter", lambda: orbits.continue_period(belt_orbit(), "zz", (6.5, 8.0))),
            R("a short branch matches the closed form", lambda: cont("vb", (0.45, 0.55), max_points=3),
              lambda b: len(b.points) >= 3 and all(close(p.period, belt_period(p.value), 1e-10) for p in b.points)),
            R("one direction only", lambda: cont("vb", (0.45, 0.55), max_points=3, direction=+1),
              lambda b: all(p.value >= 0.5 - 1e-12 for p in b.points)
              and all(close(p.period, belt_period(p.value), 1e-10) for p in b.points)),
            R("points_at lands a point exactly", lambda: cont("vb", (0.45, 0.55), points_at=(0.52,), max_points=10),
              lambda b: any(abs(p.value - 0.52) < 1e-12 and close(p.period, belt_period(0.52), 1e-10) for p in b.points)),
            R("branch.at inside the branch", lambda: belt_branch().at(0.5),
              lambda o: close(o.period, belt_period(0.5), 1e-10)),
        ],
        "census": [
            E("Box lo > hi", lambda: Box([1.0], [0.0], 4)),
            E("Box lo and hi of different sizes", lambda: Box([0.0, 0.0], [1.0], 4)),
            E("Box empty", lambda: Box([], [], 4)),
            E("Box n 0", lambda: Box([0.0], [1.0], 0)),
            E("Box n negative", lambda: Box([0.0], [1.0], -3)),
            E("Box n 2.5", lambda: Box([0.0], [1.0], 2.5)),
            E("Box n a string", lambda: Box([0.0], [1.0], "4")),
            E("Box lo NaN", lambda: Box([NAN], [1.0], 4)),
            E("Box lo strings", lambda: Box(["a"], [1.0], 4)),
            E("Box seed a string", lambda: Box([0.0], [1.0], 4, seed="abc").points()),
            E("Box seed negative", lambda: Box([0.0], [1.0], 4, seed=-1).points()),
            E("Box seed 2.5", lambda: Box([0.0], [1.0], 4, seed=2.5).points()),
            E("census with a Box seed negative", lambda: orbits.census(relay3(), Box([-1] * 3, [1] * 3, 2, seed=-1),
                                                                        progress=False)),
            E("census with a Box of the wrong size", lambda: orbits.census(relay3(), Box([-1] * 2, [1] * 2, 2),
                                                                           progress=False)),
            E("census with a Box but no regions", lambda: orbits.census(relay1(), Box([-1.0], [1.0], 2), progress=False)),
            E("census start of the wrong length", lambda: orbits.census(relay1(), [([0.0, 1.0], "up")], progress=False)),
            E("census start in an unknown mode", lambda: orbits.census(relay1(), [([0.0], "nope")], progress=False)),
            E("census starts empty", lambda: orbits.census(relay1(), [], progress=False)),
            E("census starts a number", lambda: orbits.census(relay1(), 5, progress=False)),
            E("census t_max 0", lambda: orbits.census(relay1(), [([0.0], "up")], t_max=0, progress=False)),
            E("census rtol 2", lambda: orbits.census(relay1(), [([0.0], "up")], rtol=2, progress=False)),
            E("census workers 0", lambda: orbits.census(relay1(), [([0.0], "up")], workers=0, progress=False)),
            E("census workers a string", lambda: orbits.census(relay1(), [([0.0], "up")], workers="two", progress=False)),
            E("census params with an unknown name", lambda: orbits.census(relay1(), [([0.0], "up")], params={"zz": 1},
                                                                          progress=False)),
            E("census folds in an unknown parameter", lambda: orbits.census(relay1(), [([0.0], "up")],
                                                                            folds=("zz", (0.0, 1.0)), progress=False)),
            E("census seeds not Guesses", lambda: orbits.census(relay1(), [([0.0], "up")], seeds=[42], progress=False)),
            E("census scheduler malformed", lambda: orbits.census(relay1(), [([0.0], "up")], scheduler="nonsense",
                                                                  progress=False)),
            E("CensusMeasure with an unknown measure", lambda: orbits.CensusMeasure(relay1(), "a", "a", (), "nope")),
            E("CensusMeasure with an unknown parameter", lambda: orbits.CensusMeasure(relay1(), "zz", "a", ())),
            R("Box with lo = hi in one state", lambda: Box([0.5, -1.0], [0.5, 1.0], 4).points(),
              lambda pts: pts.shape == (4, 2) and np.all(pts[:, 0] == 0.5) and np.all(np.abs(pts[:, 1]) <= 1)),
            R("census of one start", lambda: orbits.census(relay1(), [([0.0], "up")], progress=False),
              lambda c: len(c.cycles) == 1 and is_relay1(c.cycles[0])),
            R("census of the relay from a box of 2", lambda: orbits.census(relay3(), Box([-1] * 3, [1] * 3, 2, seed=1),
                                                                           progress=False),
              lambda c: any(close(o.period, relay3_period(), 1e-9) for o in c.cycles)
              and all(np.isfinite(o.period) for o in c.cycles)),
        ],
        "chart": [
            E("an empty axis", lambda: orbits.chart(product, ("a", []), ("b", [1.0]), workers=1)),
            E("a 2-D axis", lambda: orbits.chart(product, ("a", [[1.0, 2.0], [3.0, 4.0]]), ("b", [1.0]), workers=1)),
            E("an axis of strings", lambda: orbits.chart(product, ("a", ["x"]), ("b", [1.0]), workers=1)),
            E("an axis with NaN", lambda: orbits.chart(product, ("a", [1.0, NAN]), ("b", [1.0]), workers=1)),
            E("an axis not a (name, values) pair", lambda: orbits.chart(product, [1.0, 2.0], ("b", [1.0]), workers=1)),
            E("the same name on both axes", lambda: orbits.chart(product, ("a", [1.0]), ("a", [2.0]), workers=1)),
            E("workers 0", lambda: orbits.chart(product, ("a", [1.0]), ("b", [1.0]), workers=0)),
            E("workers negative", lambda: orbits.chart(product, ("a", [1.0]), ("b", [1.0]), workers=-1)),
            E("workers a string", lambda: orbits.chart(product, ("a", [1.0]), ("b", [1.0]), workers="2")),
            E("workers 2.5", lambda: orbits.chart(product, ("a", [1.0]), ("b", [1.0]), workers=2.5)),
            E("scheduler malformed", lambda: orbits.chart(product, ("a", [1.0]), ("b", [1.0]), scheduler="nonsense")),
            E("task not callable", lambda: orbits.chart(42, ("a", [1.0]), ("b", [1.0]), workers=1)),
            R("serial chart of x·y", lambda: orbits.chart(product, ("a", [1, 2, 3]), ("b", [10, 20]), workers=1),
              lambda c: np.array_equal(c.values, np.outer([10, 20], [1, 2, 3]))),
            R("chart of x·y on 2 processes", lambda: orbits.chart(product, ("a", [1, 2, 3]), ("b", [10, 20]), workers=2),
              lambda c: np.array_equal(c.values, np.outer([10, 20], [1, 2, 3]))),
            R("a 1 × 1 chart", lambda: orbits.chart(product, ("a", [2.0]), ("b", [3.0])),
              lambda c: c.values.shape == (1, 1) and c.values[0, 0] == 6.0),
        ],
        "file": file_cases + [
            E("Branch.load with NaN states", lambda: orbits.Branch.load(edited("branch", nan_state, "nan_branch.json"), belt())),
            E("Census.load with NaN states", lambda: load("census", edited("census", nan_census_state, "nan_census.json"))),
            E("Chart.load with a NaN axis", lambda: load("chart", edited("chart", nan_chart_axis, "nan_chart.json"))),
            E("Chart.load with values of the wrong shape", lambda: load("chart", edited("chart", chart_wrong_shape,
                                                                                         "shape_chart.json"))),
            E("Branch.load of another system", lambda: orbits.Branch.load(saved("branch"), relay3())),
            E("Census.load of another system", lambda: orbits.Census.load(saved("census"), belt())),
            E("Branch.load of a chart file", lambda: orbits.Branch.load(saved("chart"))),
            E("Census.load of a branch file", lambda: orbits.Census.load(saved("branch"), belt())),
            E("Branch.load(None)", lambda: orbits.Branch.load(None)),
            E("Branch.load(42)", lambda: orbits.Branch.load(42)),
            E("Branch.load of a folder name with a slash", lambda: orbits.Branch.load(str(scratch()) + "/")),
            E("Branch.save under /proc", lambda: belt_branch().save("/proc/no/such/branch")),
            E("Chart.save to a folder name", lambda: orbits.Chart.load(saved("chart")).save(str(scratch()) + "/")),
            R("Branch save and load back", round_trip_branch,
              lambda b: len(b.points) == len(belt_branch().points)
              and all(close(p.period, belt_period(p.value), 1e-10) for p in b.points)),
            R("Chart save and load back, NaN kept", round_trip_chart,
              lambda c: c.values[:, 0].tolist() == [3.0, 4.0] and bool(np.all(np.isnan(c.values[:, 1])))),
            R("Census save and load back", round_trip_census, lambda c: len(c.cycles) == 1 and is_relay1(c.cycles[0])),
        ],
    }


# ====================================================================== the command line
RELAY_FILE = """\
import orbits

system = orbits.HybridSystem(("x",), {"a": 1.0, "w": 1.0}, name="relay1")
x, p = system.states[0], system.params
system.add_mode("up", [p.w * (-x + p.a)])
system.add_mode("down", [p.w * (-x - p.a)])
system.add_event("hi", x - p.a / 2, +1)
system.add_event("lo", x + p.a / 2, -1)
system.add_transition("up", "hi", "down")
system.add_transition("down", "lo", "up")
"""

MODEL_FILES: dict[str, str | bytes | None] = {
    "good.py": RELAY_FILE + "x0, mode = [0.0], 'up'\n",
    "raises.py": "raise RuntimeError('boom')\n",
    "syntax.py": "def f(:\n    pass\n",
    "system42.py": "system = 42\nx0, mode = [0.0], 'a'\n",
    "exit0.py": "import sys\nsys.exit(0)\n",
    "exit3.py": "raise SystemExit(3)\n",
    "no_x0.py": RELAY_FILE + "mode = 'up'\n",
    "bad_x0.py": RELAY_FILE + "x0, mode = [0.0, 1.0], 'up'\n",
    "nan_x0.py": RELAY_FILE + "x0, mode = [float('nan')], 'up'\n",
    "word_x0.py": RELAY_FILE + "x0, mode = 'abc', 'up'\n",
    "bad_mode.py": RELAY_FILE + "x0, mode = [0.0], 'nope'\n",
    "empty.py": "",
    "latin1.py": b"# caf\xe9 \xff\nx = 1\n",
    "import_missing.py": "import no_such_module_xyz\n",
    "model_error.py": "import orbits\nsystem = orbits.HybridSystem(('x', 'x'), {})\n",
    "not_python.txt": RELAY_FILE + "x0, mode = [0.0], 'up'\n",
    "folder.py": None,
}
TAKEN = "taken.json"  # a folder in CLI_DIR where `--out CLI_DIR/taken` would write its JSON


def model(name: str) -> str:
    return str(MODELS / name)


def out(name: str) -> str:
    return str(CLI_DIR / name)


def relay_period_in(stdout: str, period: float | None = None) -> bool:
    """The `period` line of `orbits find` (12 significant digits) against ``period`` (default: the bundled relay's)."""
    found = re.search(r"^period\s+(\S+)", stdout, re.M)
    return bool(found) and close(float(found.group(1)), period or relay3_period(), 1e-10)


def json_period(stdout: str, period: float) -> bool:
    return close(json.loads(stdout)["period"], period, 1e-10)


def branch_csv_matches_belt(path: str) -> Callable[[str], bool]:
    def check(stdout: str) -> bool:
        with open(path) as f:
            rows = list(csv.DictReader(f))
        data = json.loads(stdout)
        return len(rows) == data["points"] >= 3 and all(
            close(float(r["period"]), belt_period(float(r["vb"])), 1e-10) for r in rows)
    return check


def belt_chart_matches(stdout: str) -> bool:
    data = json.loads(stdout)
    return all(close(data["period"][j][i], belt_period(vb, Fs=fs), 1e-10)
               for j, fs in enumerate(data["ys"]) for i, vb in enumerate(data["xs"]))


def relay1_chart_matches(stdout: str) -> bool:
    data = json.loads(stdout)
    return all(close(data["period"][j][i], 2 * LN3 / w, 1e-10) for j, w in enumerate(data["ys"]) for i in
               range(len(data["xs"])))


BELT_BRANCH = out("beltvb")  # made by CLI_SETUP
CHART_FILE = out("chart")
CLI_SETUP = [["continue", "belt", "vb", "0.4", "0.6", "--out", BELT_BRANCH],
             ["chart", "belt", "--x", "vb", "0.3", "0.5", "2", "--y", "Fs", "1.5", "2", "2", "--workers", "1",
              "--out", CHART_FILE]]
CHART = ["--x", "vb", "0.3", "0.5", "2", "--y", "Fs", "1.5", "2", "2"]
BOX = ["--lo=-1,-1,-1", "--hi=1,1,1", "-n", "2"]


def cli_groups() -> dict[str, list[tuple]]:
    along = ["--along", "vb", "0.45", "0.55", "--max-points", "3"]
    return {
        "cli-find": [
            E("unknown model", ["find", "nope"]),
            E("no model", ["find"]),
            E("-p without =", ["find", "relay", "-p", "d"]),
            E("-p without a name", ["find", "relay", "-p", "=1"]),
            E("-p not a number", ["find", "relay", "-p", "d=abc"]),
            E("-p NaN", ["find", "relay", "-p", "d=nan"]),
            E("-p inf", ["find", "relay", "-p", "d=inf"]),
            E("-p empty value", ["find", "relay", "-p", "d="]),
            E("-p overflowing to inf", ["find", "relay", "-p", "d=1e400"]),
            E("-p unknown parameter", ["find", "relay", "-p", "zz=1"]),
            E("-p a state", ["find", "relay", "-p", "x1=1"]),
            E("same parameter twice", ["find", "relay", "-p", "d=1", "-p", "d=2"]),
            E("--x0 of the wrong length", ["find", "relay", "--x0", "1,2"]),
            E("--x0 empty", ["find", "relay", "--x0", ""]),
            E("--x0 NaN", ["find", "relay", "--x0", "nan,0,0"]),
            E("--x0 words", ["find", "relay", "--x0", "a,b,c"]),
            E("--x0 with an empty entry", ["find", "relay", "--x0", "1,,0"]),
            E("--x0 overflowing to inf", ["find", "relay", "--x0", "1e400,0,0"]),
            E("unknown --mode", ["find", "relay", "--mode", "zz"]),
            E("--t-max 0", ["find", "relay", "--t-max", "0"]),
            E("--t-max -1", ["find", "relay", "--t-max", "-1"]),
            E("--t-max nan", ["find", "relay", "--t-max", "nan"]),
            E("--t-max inf", ["find", "relay", "--t-max", "inf"]),
            E("--t-max a word", ["find", "relay", "--t-max", "abc"]),
            E("--t-max too short to settle", ["find", "relay", "--t-max", "1e-6"]),
            E("--solver unknown", ["find", "relay", "--solver", "magic"]),
            E("relay with d = 0: no orbit", ["find", "relay", "-p", "d=0"]),
            E("belt with mass 0", ["find", "belt", "-p", "m=0"]),
            E("a model path that does not exist", ["find", model("missing.py")]),
            E("a folder as the model", ["find", str(MODELS)]),
            E("a folder named .py as the model", ["find", model("folder.py")]),
            E("a model file of another suffix", ["find", model("not_python.txt")]),
            E("--debug with an unknown model", ["--debug", "find", "nope"]),
            R("the bundled relay (reference period)", ["find", "relay"], relay_period_in),
            R("the relay with d = 2.5: same period", ["find", "relay", "-p", "d=2.5"], relay_period_in),
            R("the relay with d = 1e-6: same period", ["find", "relay", "-p", "d=1e-6"], relay_period_in),
            R("-p with spaces around the name", ["find", "relay", "-p", " d = 2"], relay_period_in),
            R("--x0 with spaces", ["find", "relay", "--x0", " 1, 0 ,0 "], relay_period_in),
            R("--t-max large", ["find", "relay", "--t-max", "1e4"], relay_period_in),
            R("--json", ["find", "relay", "--json"], lambda s: json_period(s, relay3_period())),
            R("the belt at vb = 0.3, --json", ["find", "belt", "-p", "vb=0.3", "--x0", "0,0.3", "--json"],
              lambda s: json_period(s, belt_period(0.3))),
            R("the belt by Newton alone", ["find", "belt", "--solver", "newton", "--json"],
              lambda s: json_period(s, belt_period(0.5))),
            R("--list", ["find", "--list"], lambda s: "relay" in s and "belt" in s),
        ],
        "cli-file": [
            E("a model file that raises", ["find", model("raises.py")]),
            E("a model file with a syntax error", ["find", model("syntax.py")]),
            E("a model file with system = 42", ["find", model("system42.py")]),
            E("a model file calling sys.exit(0)", ["find", model("exit0.py")]),
            E("a model file raising SystemExit(3)", ["find", model("exit3.py")]),
            E("a model file without x0", ["find", model("no_x0.py")]),
            E("a model file with x0 of the wrong length", ["find", model("bad_x0.py")]),
            E("a model file with x0 NaN", ["find", model("nan_x0.py")]),
            E("a model file with x0 a word", ["find", model("word_x0.py")]),
            E("a model file with an unknown mode", ["find", model("bad_mode.py")]),
            E("an empty model file", ["find", model("empty.py")]),
            E("a model file not in UTF-8", ["find", model("latin1.py")]),
            E("a model file importing a missing module", ["find", model("import_missing.py")]),
            E("a model file whose system is malformed", ["find", model("model_error.py")]),
            E("a broken model file in chart", ["chart", model("raises.py"), "--x", "a", "1", "2", "2", "--y", "w", "1",
                                               "2", "2"]),
            R("a model file (period 2 ln 3)", ["find", model("good.py")], lambda s: relay_period_in(s, 2 * LN3)),
            R("a model file, -p w=4 --json", ["find", model("good.py"), "-p", "w=4", "--json"],
              lambda s: json_period(s, 2 * LN3 / 4)),
            R("a model file charted in a and w", ["chart", model("good.py"), "--x", "a", "1", "2", "2", "--y", "w", "1",
                                                  "3", "2", "--workers", "1", "--json"], relay1_chart_matches),
        ],
        "cli-continue": [
            E("unknown model", ["continue", "nope", "vb", "0", "1"]),
            E("unknown parameter", ["continue", "belt", "zz", "0", "1"]),
            E("a state as the parameter", ["continue", "belt", "x", "0", "1"]),
            E("bounds reversed", ["continue", "belt", "vb", "0.6", "0.4"]),
            E("bounds equal", ["continue", "belt", "vb", "0.5", "0.5"]),
            E("bound NaN", ["continue", "belt", "vb", "nan", "1"]),
            E("start outside the bounds", ["continue", "belt", "vb", "0.6", "0.9"]),
            E("bound a word", ["continue", "belt", "vb", "abc", "1"]),
            E("a bound missing", ["continue", "belt", "vb", "0"]),
            E("--out under /proc", ["continue", "belt", "vb", "0.4", "0.6", "--out", "/proc/x/y"]),
            E("--out whose .json is a folder", ["continue", "belt", "vb", "0.4", "0.6", "--out", out("taken")]),
            E("--out ending in a slash", ["continue", "belt", "vb", "0.4", "0.6", "--out", str(CLI_DIR) + "/"]),
            E("--plot under /proc", ["continue", "belt", "vb", "0.4", "0.6", "--plot", "/proc/x.png"]),
            E("--plot a folder", ["continue", "belt", "vb", "0.4", "0.6", "--plot", str(CLI_DIR)]),
            E("--plot of an unknown image type", ["continue", "belt", "vb", "0.45", "0.55", "--max-points", "3",
                                                  "--plot", out("fig.nope")]),
            E("--max-points 0", ["continue", "belt", "vb", "0.4", "0.6", "--max-points", "0"]),
            E("--max-points 1", ["continue", "belt", "vb", "0.4", "0.6", "--max-points", "1"]),
            E("--max-points -5", ["continue", "belt", "vb", "0.4", "0.6", "--max-points", "-5"]),
            E("--max-points 2.5", ["continue", "belt", "vb", "0.4", "0.6", "--max-points", "2.5"]),
            E("--direction unknown", ["continue", "belt", "vb", "0.4", "0.6", "--direction", "up"]),
            E("-p the continued parameter NaN", ["continue", "belt", "vb", "0.4", "0.6", "-p", "vb=nan"]),
            R("a short branch, saved and checked in closed form",
              ["continue", "belt", "vb", "0.45", "0.55", "--max-points", "3", "--json", "--out", out("short")],
              branch_csv_matches_belt(out("short") + ".csv")),
        ],
        "cli-curve": [
            E("--branch of a missing file", ["curve", "belt", "c", "0", "0.6", "--branch", out("missing"), "--event", "0"]),
            E("--branch of a chart file", ["curve", "belt", "c", "0", "0.6", "--branch", CHART_FILE, "--event", "0"]),
            E("--branch of another model's branch", ["curve", "relay", "d", "0.5", "2", "--branch", BELT_BRANCH,
                                                     "--event", "0"]),
            E("--branch with -p", ["curve", "belt", "c", "0", "0.6", "--branch", BELT_BRANCH, "-p", "c=0.1", "--event",
                                   "0"]),
            E("--event index past the end", ["curve", "belt", "c", "0", "0.6", "--branch", BELT_BRANCH, "--event", "99"]),
            E("--event unknown kind", ["curve", "belt", "c", "0", "0.6", *along, "--event", "nope"]),
            E("--event -1", ["curve", "belt", "c", "0", "0.6", *along, "--event", "-1"]),
            E("--event grazing on a branch without one", ["curve", "belt", "c", "0", "0.6", *along, "--event", "grazing"]),
            E("--along in an unknown parameter", ["curve", "belt", "c", "0", "0.6", "--along", "zz", "0", "1", "--event",
                                                  "0"]),
            E("--along bounds words", ["curve", "belt", "c", "0", "0.6", "--along", "vb", "a", "b", "--event", "0"]),
            E("unknown second parameter", ["curve", "belt", "zz", "0", "1", "--branch", BELT_BRANCH, "--event", "0"]),
            E("neither --along nor --branch", ["curve", "belt", "c", "0", "0.6", "--event", "0"]),
            E("both --along and --branch", ["curve", "belt", "c", "0", "0.6", *along, "--branch", BELT_BRANCH,
                                            "--event", "0"]),
            E("no --event", ["curve", "belt", "c", "0", "0.6", "--branch", BELT_BRANCH]),
        ],
        "cli-switch": [
            E("--branch of a missing file", ["switch", "belt", "0", "1", "--branch", out("missing")]),
            E("no period doubling on the branch", ["switch", "belt", "0", "1", *along]),
            E("--event index past the end", ["switch", "belt", "0", "1", "--branch", BELT_BRANCH, "--event", "5"]),
            E("bounds reversed", ["switch", "belt", "1", "0", "--branch", BELT_BRANCH]),
            E("--out under /proc", ["switch", "belt", "0", "1", "--branch", BELT_BRANCH, "--out", "/proc/x/y"]),
        ],
        "cli-chart": [
            E("unknown model", ["chart", "nope", *CHART]),
            E("N = 0", ["chart", "belt", "--x", "vb", "0.3", "0.5", "0", "--y", "Fs", "1.5", "2", "2"]),
            E("N = -3", ["chart", "belt", "--x", "vb", "0.3", "0.5", "-3", "--y", "Fs", "1.5", "2", "2"]),
            E("N = 2.5", ["chart", "belt", "--x", "vb", "0.3", "0.5", "2.5", "--y", "Fs", "1.5", "2", "2"]),
            E("LOW NaN", ["chart", "belt", "--x", "vb", "nan", "0.5", "2", "--y", "Fs", "1.5", "2", "2"]),
            E("HIGH a word", ["chart", "belt", "--x", "vb", "0.3", "high", "2", "--y", "Fs", "1.5", "2", "2"]),
            E("the same parameter on both axes", ["chart", "belt", "--x", "vb", "0.3", "0.5", "2", "--y", "vb", "1", "2",
                                                  "2"]),
            E("an unknown parameter on an axis", ["chart", "belt", "--x", "zz", "0", "1", "2", "--y", "Fs", "1.5", "2",
                                                  "2"]),
            E("--x with too few numbers", ["chart", "belt", "--x", "vb", "0.3", "--y", "Fs", "1.5", "2", "2"]),
            E("no --y", ["chart", "belt", "--x", "vb", "0.3", "0.5", "2"]),
            E("--workers 0", ["chart", "belt", *CHART, "--workers", "0"]),
            E("--workers -1", ["chart", "belt", *CHART, "--workers", "-1"]),
            E("--workers abc", ["chart", "belt", *CHART, "--workers", "abc"]),
            E("--scheduler malformed", ["chart", "belt", *CHART, "--scheduler", "nonsense"]),
            E("--scheduler with nothing listening", ["chart", "belt", *CHART, "--scheduler", "tcp://127.0.0.1:1"]),
            E("--measure unknown", ["chart", "belt", *CHART, "--measure", "beauty"]),
            E("--out under /proc", ["chart", "belt", *CHART, "--out", "/proc/x/y"]),
            E("--plot a folder", ["chart", "belt", *CHART, "--plot", str(CLI_DIR)]),
            E("--x0 of the wrong length", ["chart", "belt", *CHART, "--x0", "1,2,3"]),
            R("a 2 × 2 chart in closed form", ["chart", "belt", *CHART, "--workers", "1", "--json"], belt_chart_matches),
            R("axes running downwards", ["chart", "belt", "--x", "vb", "0.5", "0.3", "2", "--y", "Fs", "2", "1.5", "2",
                                         "--workers", "1", "--json"], belt_chart_matches),
            R("a 1 × 1 chart", ["chart", "belt", "--x", "vb", "0.4", "0.4", "1", "--y", "Fs", "1.6", "1.6", "1",
                                "--json"], belt_chart_matches),
        ],
        "cli-census": [
            E("--lo without --hi", ["census", "relay", "--lo=-1,-1,-1"]),
            E("--hi without --lo", ["census", "relay", "--hi=1,1,1"]),
            E("--lo and --hi of different lengths", ["census", "relay", "--lo=-1,-1,-1", "--hi=1,1"]),
            E("a box of the wrong size for the model", ["census", "relay", "--lo=-1,-1", "--hi=1,1", "-n", "2"]),
            E("--lo above --hi", ["census", "relay", "--lo=1,1,1", "--hi=-1,-1,-1", "-n", "2"]),
            E("-n 0", ["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "0"]),
            E("-n -4", ["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "-4"]),
            E("-n abc", ["census", "relay", "--lo=-1,-1,-1", "--hi=1,1,1", "-n", "abc"]),
            E("--lo words", ["census", "relay", "--lo=a,b,c", "--hi=1,1,1", "-n", "2"]),
            E("--lo NaN", ["census", "relay", "--lo=nan,0,0", "--hi=1,1,1", "-n", "2"]),
            E("--seed -1", ["census", "relay", *BOX, "--seed", "-1"]),
            E("--workers 0", ["census", "relay", "--workers", "0"]),
            E("--workers -1", ["census", "relay", "--workers", "-1"]),
            E("--scheduler with nothing listening", ["census", "relay", "--scheduler", "tcp://127.0.0.1:1"]),
            E("--out under /proc", ["census", "relay", "--out", "/proc/x/y"]),
            E("--plot with an unknown state on --axes", ["census", "relay", "--plot", out("census.png"), "--axes", "x1",
                                                         "zz"]),
            E("unknown --mode", ["census", "relay", "--mode", "zz"]),
            R("the relay's own start", ["census", "relay"],
              lambda s: re.search(r"cycle 0: period (\S+),", s) is not None
              and close(float(re.search(r"cycle 0: period (\S+),", s).group(1)), relay3_period(), 1e-10)),
            R("a box of 2 starts, --json", ["census", "relay", *BOX, "--json"],
              lambda s: any(close(c["period"], relay3_period(), 1e-9) for c in json.loads(s)["cycles"])),
        ],
        "cli-misc": [
            E("no command", []),
            E("unknown command", ["nope"]),
            E("reproduce --only an unknown study", ["reproduce", "--only", "nope"]),
            E("reproduce --out under /proc", ["reproduce", "--only", "shen_wang", "--out", "/proc/x/y"]),
            R("--help", ["--help"], lambda s: "usage" in s.lower()),
        ],
    }


# ====================================================================== running
def all_cases() -> list[Case]:
    cases = []
    for surface, groups in (("api", api_groups()), ("cli", cli_groups())):
        for group, rows in groups.items():
            for n, (description, expected, run, check) in enumerate(rows, 1):
                cases.append(Case(f"{group}-{n:02d}", surface, description, expected, run, check))
    return cases


def first_line(text: str) -> str:
    lines = text.strip().splitlines()
    return lines[0].strip() if lines else ""


def short(value) -> str:
    try:
        text = " ".join(repr(value).split())
    except Exception as exc:  # a result whose repr fails is itself a finding
        return f"a {type(value).__name__} whose repr raised {type(exc).__name__}: {first_line(str(exc))}"
    return text if len(text) <= 160 else text[:157] + "..."


def judge_api(case: Case) -> tuple[str, str]:
    """(outcome, first line of output) of one API case, in this process."""
    import orbits

    def alarm(signum, frame):
        raise Timeout

    signal.signal(signal.SIGALRM, alarm)
    signal.alarm(CASE_TIMEOUT)
    try:
        try:
            value = case.run()
        finally:
            signal.alarm(0)
    except Timeout:
        return "hang", f"no answer within {CASE_TIMEOUT} s"
    except orbits.OrbitsError as exc:
        text, line = str(exc).strip(), f"{type(exc).__name__}: {first_line(str(exc))}"
        if case.expected == "result":
            return "refused", line
        if text and "\n" not in text:
            return "clear error", line
        return "traceback", line + " [the message is not one non-empty line]"
    except (Exception, SystemExit) as exc:
        return "traceback", f"{type(exc).__name__}: {first_line(str(exc))}"
    if case.expected == "error":
        return "silent", f"returned {short(value)}"
    try:
        passed = bool(case.check(value))
    except Exception as exc:
        return "silent", f"check raised {type(exc).__name__}: {exc} on {short(value)}"
    return ("correct result" if passed else "silent"), short(value)


def worker(ids: list[str]) -> None:
    """Run the API cases ``ids``, one JSON line per event on the original stdout (the library's own output goes
    to stderr)."""
    proto = os.fdopen(os.dup(1), "w", buffering=1)
    os.dup2(2, 1)
    cases = {c.id: c for c in all_cases() if c.surface == "api"}
    for case_id in ids:
        proto.write(json.dumps({"start": case_id}) + "\n")
        outcome, output = judge_api(cases[case_id])
        proto.write(json.dumps({"id": case_id, "outcome": outcome, "output": output}) + "\n")


def pump(stream, lines: queue.Queue) -> None:
    for line in stream:
        lines.put(line)
    lines.put(None)


def run_api_group(cases: list[Case], log: Path) -> dict[str, tuple[str, str]]:
    """Run ``cases`` in worker subprocesses: a worker that is silent past the timeout is killed (its case a hang),
    one that dies takes its case with it (a traceback); a fresh worker takes the rest."""
    results: dict[str, tuple[str, str]] = {}
    pending = [c.id for c in cases]
    with open(log, "a") as err:
        while pending:
            proc = subprocess.Popen([sys.executable, __file__, "--worker", *pending], stdout=subprocess.PIPE,
                                    stderr=err, text=True, cwd=SCRATCH, start_new_session=True,
                                    env={**os.environ, "MPLBACKEND": "Agg"})
            lines: queue.Queue = queue.Queue()
            threading.Thread(target=pump, args=(proc.stdout, lines), daemon=True).start()
            current, before = None, len(results)
            while True:
                try:
                    line = lines.get(timeout=CASE_TIMEOUT + GRACE)
                except queue.Empty:
                    os.killpg(proc.pid, signal.SIGKILL)
                    results[current or pending[0]] = ("hang", f"the worker did not answer within {CASE_TIMEOUT + GRACE} s")
                    break
                if line is None:
                    code = proc.wait()
                    if current is not None:
                        results[current] = ("traceback", f"the worker died (exit status {code})")
                    elif len(results) == before:  # no case began: the worker cannot start, give up on the rest
                        results.update({i: ("traceback", f"the worker did not start (exit status {code}; see {log})")
                                        for i in pending})
                    break
                msg = json.loads(line)
                if "start" in msg:
                    current = msg["start"]
                else:
                    results[msg["id"]] = (msg["outcome"], msg["output"])
                    current = None
            proc.wait()
            pending = [i for i in pending if i not in results]
    return results


def judge_cli(case: Case) -> tuple[str, str]:
    proc = subprocess.Popen([str(ORBITS), *case.run], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=CLI_DIR, start_new_session=True, env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        stdout, stderr = proc.communicate(timeout=CASE_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        return "hang", f"no exit within {CASE_TIMEOUT} s"
    lines = stderr.strip().splitlines()
    shown = f"[exit {proc.returncode}] " + (lines[0] if lines else first_line(stdout))
    if len(lines) > 1:
        shown += f" … ({len(lines)} lines on stderr; last: {lines[-1].strip()})"
    clean = proc.returncode in (1, 2) and len(lines) == 1 and lines[0].startswith("orbits:")
    if "Traceback" in stderr or "internal error" in stderr:
        return "traceback", shown
    if case.expected == "error":
        if proc.returncode == 0:
            return "silent", shown + " | stdout: " + first_line(stdout)
        return ("clear error" if clean else "traceback"), shown
    if proc.returncode != 0:
        return ("refused" if clean else "traceback"), shown
    if re.search(r"\bnan\b", stdout, re.I):
        return "silent", shown + " [NaN in the output]"
    try:
        passed = bool(case.check(stdout))
    except Exception as exc:
        return "silent", f"{shown} [check raised {type(exc).__name__}: {exc}]"
    return ("correct result" if passed else "silent"), shown


def prepare_cli() -> None:
    CLI_DIR.mkdir(parents=True, exist_ok=True)
    MODELS.mkdir(parents=True, exist_ok=True)
    (CLI_DIR / TAKEN).mkdir(exist_ok=True)
    for name, content in MODEL_FILES.items():
        put(MODELS / name, content)
    for argv in CLI_SETUP:
        done = subprocess.run([str(ORBITS), *argv], capture_output=True, text=True, cwd=CLI_DIR, timeout=120)
        if done.returncode != 0:
            print(f"warning: setup `orbits {shlex.join(argv)}` failed: {done.stderr.strip()}", file=sys.stderr)


def source_of(case: Case) -> str:
    if case.surface == "cli":
        return "orbits " + shlex.join(case.run)
    try:
        return " ".join(inspect.getsource(case.run).split())
    except (OSError, TypeError):
        return repr(case.run)


def main(prefixes: list[str]) -> int:
    cases = [c for c in all_cases() if not prefixes or c.id.startswith(tuple(prefixes))]
    SCRATCH.mkdir(parents=True, exist_ok=True)
    results: dict[str, tuple[str, str]] = {}

    api_groups_run: dict[str, list[Case]] = {}
    for c in cases:
        if c.surface == "api":
            api_groups_run.setdefault(c.id.rsplit("-", 1)[0], []).append(c)
    with ThreadPoolExecutor(LANES) as pool:
        for part in pool.map(lambda g: run_api_group(g, SCRATCH / "api_workers.log"), api_groups_run.values()):
            results.update(part)

    cli = [c for c in cases if c.surface == "cli"]
    if cli:
        prepare_cli()
        with ThreadPoolExecutor(LANES) as pool:
            for c, judged in zip(cli, pool.map(judge_cli, cli)):
                results[c.id] = judged

    (ROOT / "out").mkdir(exist_ok=True)
    with open(ROOT / "out" / "probes.csv", "w", newline="") as f:
        table = csv.writer(f)
        table.writerow(["id", "surface", "description", "expected", "outcome", "output", "input"])
        for c in cases:
            outcome, output = results.get(c.id, ("hang", "never reported"))
            table.writerow([c.id, c.surface, c.description, c.expected, outcome, output, source_of(c)])

    print("| surface | tried | " + " | ".join(OUTCOMES) + " |")
    print("|---" * (len(OUTCOMES) + 2) + "|")
    for surface in ("api", "cli", "all"):
        mine = [results.get(c.id, ("hang", ""))[0] for c in cases if surface in ("all", c.surface)]
        print(f"| {surface} | {len(mine)} | " + " | ".join(str(mine.count(o)) for o in OUTCOMES) + " |")
    bad = [c for c in cases if results.get(c.id, ("hang",))[0] not in ("clear error", "correct result")]
    if bad:
        print("\nNot as expected:")
        for c in bad:
            outcome, output = results.get(c.id, ("hang", "never reported"))
            print(f"- {c.id} [{outcome}] {c.description}\n    input:  {source_of(c)}\n    output: {output}")
    print(f"\n{len(cases)} cases; details in {ROOT / 'out' / 'probes.csv'}")
    return 0


if __name__ == "__main__":
    if sys.argv[1:2] == ["--worker"]:
        worker(sys.argv[2:])
    else:
        sys.exit(main(sys.argv[1:]))
