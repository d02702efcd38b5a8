"""The optional dependency groups of ``pyproject.toml``, imported when a feature needs them.

``pip install 'orbits[dask]'`` (charts and censuses on a Dask cluster), ``'orbits[report]'`` (``orbits reproduce``'s
HTML report), ``'orbits[control]'`` (python-control loops, :func:`orbits.from_control`), ``'orbits[docs]'`` (the
documentation site). Without the group, the feature ends in one :class:`~orbits.errors.ModelError` that says
what to install.
"""

from __future__ import annotations

import importlib
from types import ModuleType

from .errors import ModelError


def require(module: str, extra: str, what: str) -> ModuleType:
    """``import module``, or a ModelError naming ``what`` needs it and the group that installs it."""
    try:
        return importlib.import_module(module)
    except ImportError:
        raise ModelError(f"{what} needs {module.split('.')[0]}, which is not installed: pip install "
                         f"'orbits[{extra}]'") from None
