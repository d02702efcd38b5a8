"""Optional C code generation for the hot numeric Functions, compiled once and cached on disk.

CasADi evaluates an SX Function in its virtual machine, one instruction at a time. For the large
expression graphs that the library calls thousands of times — the exact flow map e^{A t} with its
Jacobian (≈ 4 000–9 000 instructions), the shooting residual with its Jacobian — generated C compiled
with ``gcc -O1`` runs 2–6× faster (``benchmarks/run.py`` measures it). Compiling costs one to a few
seconds per Function, so it pays for long runs (continuation, charts, studies), not for one ``find``;
and the compiled library is cached under a key of the Function's serialised graph, so a Function is
compiled once per machine, whatever the process.

Used where it pays: a Function is compiled once it has been called ``after_calls`` times in a
process (continuation re-meshes and builds short-lived shooting problems whose compile time would
never be paid back), or at once if its library is already in the cache. Functions below
``min_instructions`` stay in the virtual machine, where the call overhead dominates anyway.

Off by default. Turn it on with ``orbits.jit.enable()`` or the environment variable ``ORBITS_JIT=1``
(inherited by chart workers and study processes); ``ORBITS_JIT_CACHE`` moves the cache (default
``~/.cache/orbits/jit``). If no C compiler works, a warning says so once and everything runs in the
virtual machine.
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import tempfile
import warnings
from pathlib import Path

import casadi as ca

FLAGS = ("-O1", "-ffp-contract=off", "-fPIC", "-shared")
_settings = {"enabled": os.environ.get("ORBITS_JIT", "") == "1", "min_instructions": 2000, "after_calls": 300,
             "broken": False}


def enable(on: bool = True, min_instructions: int = 2000, after_calls: int = 300) -> None:
    """From now on, compile SX Functions of at least ``min_instructions`` instructions after ``after_calls``
    calls (``on=False``: stop). Functions already wrapped keep what they have."""
    _settings.update(enabled=bool(on), min_instructions=int(min_instructions), after_calls=int(after_calls))
    os.environ["ORBITS_JIT"] = "1" if on else "0"  # chart workers and study processes follow


def current() -> dict:
    """A copy of the JIT settings (enabled, min_instructions, after_calls) to hand back to :func:`enable`."""
    return {k: _settings[k] for k in ("enabled", "min_instructions", "after_calls")}


def enabled() -> bool:
    return bool(_settings["enabled"]) and not _settings["broken"]


def plan(fun: ca.Function) -> tuple[ca.Function | None, int]:
    """(the compiled Function if its library is cached, else None; calls to wait before compiling,
    0 = never): the policy :class:`orbits.numeric.NumericFunction` follows."""
    if not enabled() or not fun.is_a("SXFunction") or fun.n_instructions() < _settings["min_instructions"]:
        return None, 0
    library = _library(fun)
    if library.exists():
        return ca.external(fun.name(), str(library)), 0
    return None, max(1, _settings["after_calls"])


def cache_dir() -> Path:
    return Path(os.environ.get("ORBITS_JIT_CACHE", Path.home() / ".cache" / "orbits" / "jit"))


def compiled(fun: ca.Function) -> ca.Function:
    """``fun`` as a compiled external Function when JIT is on and ``fun`` is a large SX Function;
    otherwise ``fun`` itself. Same inputs, outputs and sparsity; results equal to the last bit up to
    the last bit (``-O1 -ffp-contract=off`` neither reorders nor fuses the operations)."""
    if not enabled() or not fun.is_a("SXFunction") or fun.n_instructions() < _settings["min_instructions"]:
        return fun
    library = _library(fun)
    if not library.exists():
        try:
            _build(fun, library)
        except (OSError, subprocess.CalledProcessError) as exc:
            _settings["broken"] = True
            warnings.warn(f"orbits.jit: compiling {fun.name()} failed ({exc}); running CasADi's virtual machine "
                          "instead (install gcc, or unset ORBITS_JIT)", RuntimeWarning, stacklevel=2)
            return fun
    return ca.external(fun.name(), str(library))


def _library(fun: ca.Function) -> Path:
    return cache_dir() / f"{fun.name()}_{_key(fun)}.so"


def _key(fun: ca.Function) -> str:
    digest = hashlib.sha256(fun.serialize().encode())
    digest.update(f"{ca.__version__} {' '.join(FLAGS)} {_compiler()}".encode())
    return digest.hexdigest()[:20]


def _compiler() -> str:
    return os.environ.get("CC") or shutil.which("gcc") or shutil.which("cc") or "gcc"


def _build(fun: ca.Function, library: Path) -> None:
    """Generate C for ``fun``, compile it in a scratch folder and move the library into the cache
    atomically (two processes building the same Function both succeed; one rename wins)."""
    library.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=library.parent) as scratch:
        source = f"{fun.name()}.c"
        generator = ca.CodeGenerator(source, {"with_header": False})
        generator.add(fun)
        generator.generate(scratch + os.sep)
        target = Path(scratch) / library.name
        subprocess.run([_compiler(), *FLAGS, source, "-o", str(target)], cwd=scratch, check=True,
                       capture_output=True, timeout=600)
        os.replace(target, library)
