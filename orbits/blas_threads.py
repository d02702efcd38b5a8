"""Single-threaded BLAS for the small matrices of orbits.

Every matrix orbits multiplies is small (states n ≲ 10): a multi-threaded BLAS only adds
synchronisation, which on a loaded 2-core machine made scipy.linalg.expm of a 5 × 5 matrix 14× slower
(426 µs against 30 µs), and a serial census 10–20× slower. Before NumPy first loads, the environment
variables do it; when a user's script imported NumPy first, threadpoolctl limits the loaded BLAS at run
time. A user's own setting of the variables wins either way.
"""

import os
import sys

_VARS = ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
_user_set = any(v in os.environ for v in _VARS)
for _var in _VARS:
    os.environ.setdefault(_var, "1")

if "numpy" in sys.modules and not _user_set:
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
