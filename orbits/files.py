"""Writing and reading result files: whole names, atomic writes, permissions from the umask, and every
malformed or foreign file refused with a :class:`~orbits.errors.ModelError`.

Names are kept whole: ``save("runs/belt_c0.1")`` writes ``runs/belt_c0.1.json`` (and ``.csv``), never
``runs/belt_c0.json``; only a suffix the file type itself uses (``.json``, ``.csv``) is recognised and
replaced. A saved file carries the fingerprint of its system (names of states, parameters, modes and
events), so that it is not loaded into another.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np

from .errors import ModelError

SUFFIXES = (".json", ".jsonl", ".csv")


def result_path(path: str | os.PathLike, suffix: str) -> Path:
    """``path`` with ``suffix`` appended, unless it already ends in one of :data:`SUFFIXES` (then replaced)."""
    if not isinstance(path, (str, os.PathLike)):
        raise ModelError(f"a file name must be a string or a path, got {path!r}")
    text = os.fspath(path)
    for known in SUFFIXES:
        if text.endswith(known):
            text = text[: -len(known)]
            break
    if not text or text.endswith(("/", os.sep)):
        raise ModelError(f"{os.fspath(path)!r} names a folder, not a file: give a file name such as out/branch")
    return Path(text + suffix)


def check_writable(path: str | os.PathLike) -> None:
    """Raise :class:`ModelError` now, before any work, when ``path`` (a file to be written) cannot be written:
    its folder is made if missing and a probe file is created in it and removed."""
    target = Path(path)
    if target.is_dir():
        raise ModelError(f"{target} is a folder; give a file name inside it")
    try:
        target.parent.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ModelError(f"cannot write {target}: {exc.strerror or exc}") from None


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to a temporary file beside ``path``, flush it to disk and rename it over ``path``
    (``os.replace`` is atomic on POSIX and Windows): readers see the old file or the new one, never a mix.
    The file gets the permissions an ordinary ``open`` would give (0666 less the umask)."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    except OSError as exc:
        raise ModelError(f"cannot write {path}: {exc.strerror or exc}") from None
    try:
        os.fchmod(fd, 0o666 & ~_umask())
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
    missing, unreadable, corrupt (for example truncated or absurdly nested) or foreign file."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ModelError(f"no saved {what} at {path}") from None
    except IsADirectoryError:
        raise ModelError(f"{path} is a folder, not a saved {what}") from None
    except PermissionError:
        raise ModelError(f"{path} cannot be read (permission denied)") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ModelError(f"{path} is not a saved {what} (corrupt JSON: {exc})") from None
    except RecursionError:
        raise ModelError(f"{path} is not a saved {what} (nested too deeply to be one)") from None
    found = data.get("format") if isinstance(data, dict) else None
    if found != fmt:
        raise ModelError(f"{path} is not a saved {what} (format {found!r}, expected {fmt!r})")
    return data


def check_fingerprint(data: dict, system, path: Path, what: str) -> None:
    """Refuse (ModelError) a saved file whose system fingerprint differs from ``system.fingerprint()``."""
    saved = data.get("fingerprint")
    if saved is None:
        raise ModelError(f"{path} carries no system fingerprint: it was not saved by this version of orbits")
    if not isinstance(saved, dict):
        raise ModelError(f"{path}: its system fingerprint is damaged ({saved!r}, expected the names of states, "
                         "parameters, modes and events)")
    if saved != system.fingerprint():
        diff = [k for k in ("states", "params", "modes", "events") if saved.get(k) != system.fingerprint()[k]]
        raise ModelError(f"{path} holds a {what} of another system (its {', '.join(diff)} differ from those of "
                         f"{system.name!r}); load it with the system it was made of")


def finite_array(values, path: Path) -> np.ndarray:
    """``values`` of a saved file as a float array; a ModelError when any is not a finite number."""
    array = np.array(values, dtype=float)
    if not np.all(np.isfinite(array)):
        raise ModelError(f"{path} holds non-finite states or times; the file is damaged")
    return array
