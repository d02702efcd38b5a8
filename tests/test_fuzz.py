"""Fuzzing the settings, the model-building API, find, continuation, census, saved files and the command line's
argument handling (issue 17): whatever is given, the outcome is a correct result or a named OrbitsError with one
line (a ModelError for bad input), never another exception or a traceback. Results are checked against the
closed form of a relay with hysteresis: ẋ = −x ± a switching at ±a/2 has durations ln 3 each, for every a > 0.
The default profile is small (the fast tier); ``ORBITS_FUZZ=long`` runs 50 times as many
examples: ``ORBITS_FUZZ=long .venv/bin/python -m pytest -q tests/test_fuzz.py``."""

import dataclasses
import json
import math
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import orbits
from helpers import relay1
from orbits.cli import main

EXAMPLES = 2500 if os.environ.get("ORBITS_FUZZ") == "long" else 50
PROFILE = settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

ODD = st.one_of(st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                st.text(max_size=8), st.lists(st.integers(), max_size=3), st.tuples(st.text(max_size=3)),
                st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))


@PROFILE
@given(field=st.sampled_from([f.name for f in dataclasses.fields(orbits.Continuation)]), value=ODD)
def test_continuation_settings(field, value):
    try:
        made = orbits.Continuation(**{field: value})
    except orbits.ModelError as exc:
        assert "\n" not in str(exc)
        return
    got = getattr(made, field)
    if isinstance(got, float):
        assert not math.isnan(got)


@PROFILE
@given(field=st.sampled_from([f.name for f in dataclasses.fields(orbits.Shooting)]), value=ODD)
def test_shooting_settings(field, value):
    try:
        orbits.Shooting(**{field: value})
    except orbits.ModelError as exc:
        assert "\n" not in str(exc)


@PROFILE
@given(states=st.one_of(st.lists(st.text(max_size=6), max_size=3), ODD), params=st.one_of(
    st.dictionaries(st.text(max_size=5), st.one_of(st.floats(), st.text(max_size=3)), max_size=3), ODD))
def test_building_a_system(states, params):
    try:
        system = orbits.HybridSystem(states, params)
        system.add_mode("m", [0] * system.n)
    except orbits.ModelError as exc:
        assert "\n" not in str(exc)


TOKENS = st.sampled_from(["find", "continue", "curve", "switch", "chart", "census", "relay", "belt", "nope",
                          "model.py", "-p", "d=", "d=x", "=1", "vb", "k", "--x0", "", "1,2", "nan", "--mode",
                          "zz", "--x", "--y", "-3", "2.5", "--workers", "-1", "--json", "--out", "--event", "PD",
                          "--scheduler", "tcp://", "--t-max", "-1"])


@PROFILE
@given(argv=st.lists(TOKENS, min_size=1, max_size=7))
def test_command_line_arguments(argv, capsys):
    """Malformed command lines (a model named but no valid work to do: every mode of failure before a long
    computation starts) end with exit 2 (bad input) or 1 and one line; never a traceback."""
    if any(t in argv for t in ("relay", "belt")) and not any(bad in argv for bad in ("nope", "model.py", "-3", "2.5",
                                                                                       "nan", "=1", "d=x", "zz")):
        argv = argv + ["--mode", "zz"]  # keep a valid model from starting real work: an unknown mode is bad input
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own usage errors exit with 2
        code = exc.code
    captured = capsys.readouterr()
    assert code in (0, 1, 2), (argv, code, captured.err)
    assert "Traceback" not in captured.err, (argv, captured.err)
    if code == 2:
        assert captured.err.startswith("orbits:") and len(captured.err.strip().splitlines()) == 1, captured.err


@pytest.mark.parametrize("argv", [["find", "relay", "--mode", "zz"], ["chart", "relay"]])
def test_the_guard_of_the_fuzz_holds(argv, capsys):
    """The fuzz relies on an unknown mode or a missing argument failing before any computation."""
    try:
        code = main(argv)
    except SystemExit as exc:
        code = exc.code
    assert code == 2


# ---------------------------------------------------------------------- find, continuation, census, files
LN3 = math.log(3.0)
SIG = [("up", "hi"), ("down", "lo")]
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-10, 10), st.integers(-3, 3))


RELAY = relay1()


def one_line_error(exc: orbits.OrbitsError) -> None:
    assert str(exc) and "\n" not in str(exc), str(exc)


def is_the_relay_cycle(orbit) -> None:
    a = orbit.params["a"]
    assert a > 0 and orbit.residual <= 1e-10
    np.testing.assert_allclose(orbit.durations, [LN3, LN3], rtol=1e-9)
    np.testing.assert_allclose(sorted(orbit.states.ravel()), [-a / 2, a / 2], rtol=1e-9, atol=1e-12 * a)


@PROFILE
@given(states=st.one_of(st.lists(st.lists(NUMBERS, min_size=0, max_size=2), max_size=3), ODD),
       durations=st.one_of(st.lists(NUMBERS, max_size=3), ODD), a=NUMBERS)
def test_find_from_any_guess(states, durations, a):
    try:
        orbit = orbits.find_orbit(RELAY, signature=SIG, states=states, durations=durations, params={"a": a})
    except orbits.OrbitsError as exc:
        one_line_error(exc)
        return
    is_the_relay_cycle(orbit)


START = orbits.find_orbit(RELAY, x0=[0.0], mode="up")


@PROFILE
@given(bounds=st.one_of(st.tuples(NUMBERS, NUMBERS), ODD), direction=st.one_of(st.sampled_from(["both", 1, -1]), ODD),
       parameter=st.sampled_from(["a", "x", "nope", ""]))
def test_continuation_from_any_bounds(bounds, direction, parameter):
    try:
        branch = orbits.continuation(START, parameter, bounds, direction=direction, max_points=3, progress=False)
    except orbits.OrbitsError as exc:
        one_line_error(exc)
        return
    lo, hi = sorted(bounds)
    for point in branch.points:
        assert lo - 1e-12 <= point.value <= hi + 1e-12
        assert point.period == pytest.approx(2 * LN3, rel=1e-10)


@PROFILE
@given(lo=st.one_of(st.lists(NUMBERS, max_size=2), ODD), hi=st.one_of(st.lists(NUMBERS, max_size=2), ODD),
       n=st.one_of(st.integers(-2, 3), ODD), seed=st.one_of(st.integers(-2, 5), ODD))
def test_census_from_any_box(lo, hi, n, seed):
    try:
        found = orbits.census(RELAY, orbits.Box(lo, hi, n, seed=seed), t_max=50.0, reverse=False, progress=False)
    except orbits.OrbitsError as exc:
        one_line_error(exc)
        return
    for cycle in found.cycles:
        is_the_relay_cycle(cycle)


BRANCH = orbits.continuation(START, "a", (0.5, 2.0), max_points=4, progress=False)


def paths(data, prefix=()):
    """Every key path into a JSON value."""
    yield prefix
    if isinstance(data, dict):
        for k, v in data.items():
            yield from paths(v, prefix + (k,))
    elif isinstance(data, list):
        for i, v in enumerate(data[:2]):
            yield from paths(v, prefix + (i,))


with tempfile.TemporaryDirectory() as folder:
    SAVED = json.loads(BRANCH.save(Path(folder) / "branch")[0].read_text())
PATHS = [p for p in paths(SAVED) if p]


@PROFILE
@given(where=st.sampled_from(PATHS), value=st.one_of(ODD, st.just(float("nan"))))
def test_loading_a_damaged_branch_file(where, value):
    data = json.loads(json.dumps(SAVED))
    *parents, last = where
    holder = data
    for key in parents:
        holder = holder[key]
    holder[last] = value
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "branch.json"
        path.write_text(json.dumps(data))
        try:
            loaded = orbits.Branch.load(path, RELAY)
        except orbits.ModelError as exc:
            one_line_error(exc)
            return
    for point in loaded.points:  # what loads is a branch of finite numbers
        assert np.all(np.isfinite(point.states)) and np.all(np.isfinite(point.durations))
