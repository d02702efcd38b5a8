"""Streamed continuation: the file holds the branch continuation() computes, in flat memory, and survives Ctrl-C.

Reference: the in-memory branch of the same run, and the undamped belt's period in closed form,
T = 2D/v_b + (π + 2 arctan(v_b/(ωD)))/ω (models/belt.py).
"""

import json
import tracemalloc

import numpy as np
import pytest

import orbits
from orbits.models.belt import coulomb_belt


def belt_period(vb: float, w: float = 1.0, D: float = 0.5) -> float:
    return 2 * D / vb + (np.pi + 2 * np.arctan(vb / (w * D))) / w


@pytest.fixture(scope="module")
def start():
    return orbits.find_orbit(coulomb_belt(vb=0.5), x0=[0.0, 0.5], mode="stick")


def test_the_streamed_branch_is_the_branch(start, tmp_path):
    settings = orbits.Continuation(ds_max=0.05, progress=False)
    branch = orbits.continuation(start, "vb", (0.1, 1.5), settings=settings)
    streamed = orbits.stream_branch(start, "vb", tmp_path / "belt", (0.1, 1.5), settings=settings)
    assert len(streamed) == len(branch.points)
    got = list(streamed)
    np.testing.assert_array_equal([p.value for p in got], [p.value for p in branch.points])
    np.testing.assert_allclose([p.period for p in got], [belt_period(p.value) for p in got], rtol=1e-11)
    assert [(e.kind, e.value) for e in streamed.events] == [(e.kind, e.value) for e in branch.events]
    assert {k: v.reason for k, v in streamed.stops.items()} == {k: v.reason for k, v in branch.stops.items()}
    reopened = orbits.BranchFile(tmp_path / "belt.jsonl", start.system)
    assert len(reopened.load().points) == len(branch.points)


def peak_bytes(call) -> int:
    tracemalloc.start()
    try:
        call()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


@pytest.mark.slow  # a few seconds: the slow tier
def test_streaming_memory_does_not_grow_with_the_branch(start, tmp_path):
    def run(n, stream):
        settings = orbits.Continuation(ds=0.002, ds_max=0.002, max_points=n, progress=False)
        if stream:
            return lambda: orbits.stream_branch(start, "vb", tmp_path / f"b{n}", (0.1, 1e6), settings=settings,
                                                direction=1)
        return lambda: orbits.continuation(start, "vb", (0.1, 1e6), settings=settings, direction=1)

    run(20, True)()  # Functions built before anything is measured
    small, large = peak_bytes(run(150, True)), peak_bytes(run(600, True))
    held_small, held_large = peak_bytes(run(150, False)), peak_bytes(run(600, False))
    assert held_large > 3 * held_small  # in memory the branch grows with its points (about 2 kB each) ...
    # ... streamed, 450 more points cost less than a quarter as much: what grows is the file's 8-byte index and
    # interpreter caches that stop growing after a few thousand points (100,000 streamed points peak at 3.6 MB in
    # benchmarks/bench_memory.py, against 205 MB held)
    assert large - small < 0.25 * (held_large - held_small)


def test_an_interrupted_stream_is_a_readable_partial_file(start, tmp_path):
    calls = []

    def ctrl_c(point):
        calls.append(1)
        if len(calls) == 8:
            raise KeyboardInterrupt
        return 1.0

    with pytest.raises(orbits.Interrupted) as caught:
        orbits.stream_branch(start, "vb", tmp_path / "cut", (0.1, 1.5), events={"watch": ctrl_c}, progress=False)
    partial = caught.value.partial
    assert isinstance(partial, orbits.BranchFile) and partial.stops["forward"].reason == "interrupted"
    assert 2 <= len(partial) <= 8
    for p in partial:
        assert p.period == pytest.approx(belt_period(p.value), rel=1e-11)


def test_a_stream_file_of_another_system_or_damaged_is_refused(start, tmp_path):
    orbits.stream_branch(start, "vb", tmp_path / "b", (0.45, 0.55), progress=False)
    with pytest.raises(orbits.ModelError, match="another system"):
        orbits.BranchFile(tmp_path / "b.jsonl", orbits.find_orbit(
            orbits.models.load("relay").build(), x0=[0.1, 0, 0], mode="plus").system)
    lines = (tmp_path / "b.jsonl").read_text().splitlines()
    (tmp_path / "c.jsonl").write_text("\n".join(lines[:1] + ['{"leg": "forward", "stop": 42}']))
    with pytest.raises(orbits.ModelError, match="not a complete streamed branch"):
        orbits.BranchFile(tmp_path / "c.jsonl")
    (tmp_path / "d.jsonl").write_text(json.dumps({"format": "nope"}))
    with pytest.raises(orbits.ModelError, match="not a streamed branch"):
        orbits.BranchFile(tmp_path / "d.jsonl")
