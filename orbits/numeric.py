"""Low-overhead numeric calls of CasADi Functions.

Calling a CasADi Function from Python converts every argument to a DM and back, about 10-20 µs per
argument; for the small, hot functions of shooting and continuation that is most of the cost. A
:class:`NumericFunction` binds preallocated NumPy buffers to the Function once (``Function.buffer``)
and then only copies numbers in and out. With :mod:`orbits.jit` on, a large SX Function that turns
out to be hot is swapped for compiled C.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from . import interrupts, jit
from .errors import SimulationError


class NumericFunction:
    """Call ``fun`` with NumPy arrays at the cost of a few copies; returns dense NumPy arrays.

    Outputs are densified at construction, so every result has the Function's declared shape;
    column vectors come back 1-D, except the outputs listed in ``matrices`` (by index), which stay
    2-D even when they are n × 1 (an n × n Jacobian of a one-state system).
    """

    def __init__(self, fun: ca.Function, matrices: tuple[int, ...] = ()):
        if any(not fun.sparsity_out(i).is_dense() for i in range(fun.n_out())):
            fun = _densified(fun)
        self._source = fun
        self._shapes = [fun.size_out(i) if i in matrices else _shape(fun.size_out(i)) for i in range(fun.n_out())]
        self._in_sizes = [fun.nnz_in(i) for i in range(fun.n_in())]
        self._args = [np.zeros(fun.nnz_in(i)) for i in range(fun.n_in())]
        self._res = [np.zeros(fun.nnz_out(i)) for i in range(fun.n_out())]
        ready, self._countdown = jit.plan(fun)
        self._bind(ready if ready is not None else fun)

    def _bind(self, fun: ca.Function) -> None:
        self.function = fun
        self._buffer, self._trigger = fun.buffer()
        for i, a in enumerate(self._args):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._res):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, *args) -> tuple[np.ndarray, ...]:
        for buf, value, size in zip(self._args, args, self._in_sizes):
            v = np.asarray(value, dtype=float)
            if v.ndim > 1:
                v = v.ravel(order="F")
            if v.size != size:
                raise ValueError(f"{self.function.name()}: argument of size {v.size}, expected {size}")
            buf[:] = v.reshape(-1)
        if self._countdown:
            self._countdown -= 1
            if not self._countdown:  # hot: swap in compiled C (same buffers, same results)
                self._bind(jit.compiled(self._source))
        interrupts.shield()
        try:
            self._trigger()
        except RuntimeError as exc:
            raise self._failure(exc) from None
        finally:
            interrupts.unshield()
        return tuple(r.reshape(s, order="F").copy() for r, s in zip(self._res, self._shapes))


    def _failure(self, exc: RuntimeError) -> SimulationError:
        """The evaluation error as a SimulationError naming the Function, its inputs and the solver's words."""
        fun = self.function
        lines = [ln.strip() for ln in str(exc).splitlines() if ln.strip()]
        cause = next((ln.split(": ", 1)[-1] for ln in reversed(lines) if "returned" in ln or "failed" in ln), lines[-1])
        inputs = ", ".join(f"{fun.name_in(i)} = {np.round(a, 10).tolist()}" for i, a in enumerate(self._args))
        return SimulationError(f"evaluating {fun.name()!r} failed: {cause} — for an integrated mode the usual cause is "
                               f"a right-hand side that is not finite (NaN or ∞) along the segment, or a segment far "
                               f"too long or stiff; inputs: {inputs}")


def _shape(size: tuple[int, int]) -> tuple[int, ...]:
    rows, cols = size
    return (rows,) if cols == 1 else (rows, cols)


def _densified(fun: ca.Function) -> ca.Function:
    args = fun.mx_in() if not fun.is_a("SXFunction") else fun.sx_in()
    outs = [ca.densify(o) for o in fun(*args)]
    dense = ca.Function(fun.name(), args, outs, fun.name_in(), fun.name_out())
    return dense.expand() if fun.is_a("SXFunction") else dense
