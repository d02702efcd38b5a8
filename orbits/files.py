"""Writing result files so that a crash or a full disk never leaves half a file behind."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

from .errors import ModelError


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, flush it to disk and rename it over ``path``
    (``os.replace`` is atomic on POSIX and Windows): readers see the old file or the new one, never a mix."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def read_saved(path: Path, fmt: str, what: str) -> dict:
    """The JSON object at ``path`` written with ``"format": fmt``; a ModelError naming the problem for a
    missing, corrupt (for example truncated) or foreign file."""
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise ModelError(f"no saved {what} at {path}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path} is not a saved {what} (corrupt JSON: {exc})") from None
    found = data.get("format") if isinstance(data, dict) else None
    if found != fmt:
        raise ModelError(f"{path} is not a saved {what} (format {found!r}, expected {fmt!r})")
    return data
