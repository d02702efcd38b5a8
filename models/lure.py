"""Lur'e systems, the loops of the bundled models and the studies: see :mod:`orbits.lure`, where they live
as part of the library (``orbits.from_control`` builds on them)."""

from orbits.lure import (  # noqa: F401  (re-exported)
    HarmonicBalance,
    Plant,
    Value,
    deadzone_loop,
    describing_function,
    describing_function_seeds,
    harmonic_balance,
    pwl_loop,
    relay_hysteresis_loop,
    relay_loop,
    saturation_loop,
)
