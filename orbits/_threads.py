"""Single-threaded BLAS for the small matrices of orbits, set before NumPy first loads.

Every matrix orbits multiplies is small (states n ≲ 10): a multi-threaded BLAS only adds
synchronisation, which on a loaded 2-core machine made scipy.linalg.expm of a 5 × 5 matrix 14× slower
(426 µs against 30 µs). Effective when orbits is imported before NumPy; a user's own setting wins.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")
