"""orbits.jit: compiled C gives the virtual machine's results bit for bit, is cached on disk, is swapped in
only once a Function is hot, and a broken compiler falls back with a warning."""

from __future__ import annotations

import shutil

import numpy as np
import pytest

from orbits import jit
from orbits.functions import functions_of
from orbits.models import load
from orbits.numeric import NumericFunction

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="no C compiler")


@pytest.fixture
def jit_on(tmp_path, monkeypatch):
    monkeypatch.setenv("ORBITS_JIT_CACHE", str(tmp_path / "cache"))
    saved = jit.current()
    jit.enable(True, min_instructions=100, after_calls=3)
    yield tmp_path / "cache"
    jit.enable(saved["enabled"], saved["min_instructions"], saved["after_calls"])
    monkeypatch.setenv("ORBITS_JIT", "1" if saved["enabled"] else "0")


def _flow():
    system = load("relay").build()
    return functions_of(system).flow("plus"), system


def test_compiled_equals_the_virtual_machine_bit_for_bit(jit_on):
    flow, system = _flow()
    rng = np.random.default_rng(1)
    args = [rng.random(3), 0.7, system.param_values() * (0.5 + rng.random())]
    vm = NumericFunction(flow)
    assert vm.function.is_a("SXFunction")  # not hot yet
    for _ in range(3):
        vm(*args)
    assert not vm.function.is_a("SXFunction")  # swapped after three calls
    assert list(jit_on.glob("*.so"))
    jit.enable(False)
    reference = NumericFunction(flow)
    jit.enable(True, min_instructions=100, after_calls=3)
    for _ in range(5):
        args = [rng.random(3), rng.random() * 3, system.param_values() * (0.5 + rng.random())]
        for a, b in zip(vm(*args), reference(*args)):
            assert np.array_equal(a, b)


def test_a_cached_library_is_used_at_once(jit_on):
    flow, _ = _flow()
    jit.compiled(flow)
    again = NumericFunction(flow)
    assert not again.function.is_a("SXFunction")


def test_a_broken_compiler_falls_back_with_a_warning(jit_on, monkeypatch):
    monkeypatch.setenv("CC", "/bin/false")
    flow, system = _flow()
    with pytest.warns(RuntimeWarning, match="virtual machine"):
        f = NumericFunction(jit.compiled(flow))
    assert f.function.is_a("SXFunction")
    y, Phi, fy = f([0.1, 0.0, 0.0], 0.5, system.param_values())
    assert np.all(np.isfinite(Phi))
    assert not jit.enabled()  # off for the rest of the process: one warning, not one per Function
