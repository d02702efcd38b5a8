"""Validation of the fields of settings values (:class:`orbits.Shooting`, :class:`orbits.Continuation`, census
options): each check names the field, what it got and what is accepted, as a :class:`~orbits.errors.ModelError`.

Settings are frozen dataclasses; :func:`with_options` is ``dataclasses.replace`` that names an unknown option
instead of raising a bare ``TypeError``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
from typing import Any, TypeVar

from .errors import ModelError

S = TypeVar("S")


def integer(value: Any, what: str, *, least: int) -> int:
    """``value`` as an int ≥ ``least`` (bools and non-integral numbers refused)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < least:
        raise ModelError(f"{what} must be an integer ≥ {least}, got {value!r}")
    return int(value)


def positive(value: Any, what: str, *, allow_none: bool = False) -> float | None:
    """``value`` as a finite float > 0 (or None when allowed)."""
    if value is None and allow_none:
        return None
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) or value <= 0:
        extra = " or None" if allow_none else ""
        raise ModelError(f"{what} must be a positive finite number{extra}, got {value!r}")
    return float(value)


def flag(value: Any, what: str, *, allow_none: bool = False) -> bool | None:
    """``value`` as a bool (or None when allowed)."""
    if value is None and allow_none:
        return None
    if not isinstance(value, bool):
        raise ModelError(f"{what} must be True or False{' or None' if allow_none else ''}, got {value!r}")
    return value


def named_fields(cls: type) -> type:
    """Class decorator for a settings dataclass: an unknown keyword given to its constructor is a ModelError
    that names the fields it has (the generated ``__init__`` would raise a bare TypeError)."""
    generated = cls.__init__

    @functools.wraps(generated)
    def checked_init(self, *args, **kwargs):
        known = [f.name for f in dataclasses.fields(cls)]
        unknown = sorted(set(kwargs) - set(known))
        if unknown:
            raise ModelError(f"unknown option{'s' if len(unknown) > 1 else ''} {unknown} for {cls.__name__}; "
                             f"known: {known}")
        if len(args) > len(known):
            raise ModelError(f"{cls.__name__} takes at most {len(known)} values ({', '.join(known)}), got {len(args)}")
        generated(self, *args, **kwargs)

    cls.__init__ = checked_init
    return cls


def with_options(settings: S, options: dict) -> S:
    """``dataclasses.replace(settings, **options)``, with a ModelError naming any option the settings do not have."""
    known = [f.name for f in dataclasses.fields(settings)]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ModelError(f"unknown option{'s' if len(unknown) > 1 else ''} {unknown} for {type(settings).__name__}; "
                         f"known: {known}")
    return dataclasses.replace(settings, **options)


def interval(bounds: Any, value: float, name: str) -> tuple[float, float]:
    """(low, high) from ``bounds``, finite with low < high and holding ``value`` (the start's ``name``)."""
    try:
        lo, hi = (float(b) for b in bounds)
    except (TypeError, ValueError):
        raise ModelError(f"bounds must be (low, high), got {bounds!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ModelError(f"bounds must be finite with low < high, got {bounds!r}")
    if not lo <= value <= hi:
        raise ModelError(f"the start's {name} = {value} lies outside the bounds ({lo}, {hi})")
    return lo, hi
