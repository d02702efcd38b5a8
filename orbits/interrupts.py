"""Ctrl-C that reaches the user as an interrupt, not as a failure of their model.

CasADi polls for a pending SIGINT inside long evaluations (CVODES right-hand sides, IPOPT iterations)
by running Python's signal handler. Python's default handler raises KeyboardInterrupt there, inside
the C++ call; CasADi catches it, fails in its own words (CVODES' ``CV_RHSFUNC_FAIL``, a dump of the
inputs on stdout), and the interrupt would surface as a failed integration of the user's model.

So orbits replaces Python's *default* SIGINT handler (never one the user installed) by one that acts
exactly like it, except inside a :func:`shield`-ed CasADi call: there it only records the interrupt,
CasADi sees no exception and the call runs to its end (one segment, one solve: milliseconds to a
fraction of a second), and :func:`unshield` raises the KeyboardInterrupt as soon as it returns.

Worker processes of charts and censuses ignore SIGINT (:func:`ignore_in_worker`): the parent stops
them, so a terminal's Ctrl-C, which reaches the whole process group, prints no worker tracebacks.
"""

from __future__ import annotations

import signal
import threading

_state = {"depth": 0, "pending": False}


def _handler(signum, frame):
    if _state["depth"] > 0:
        _state["pending"] = True
        return
    raise KeyboardInterrupt


def install() -> None:
    """Put :func:`_handler` in place of Python's default SIGINT handler (in the main thread only; a handler
    someone else installed is left alone)."""
    if threading.current_thread() is threading.main_thread() and signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _handler)


def shield() -> None:
    """Enter a CasADi call: an interrupt from here to :func:`unshield` is held until the call returns."""
    _state["depth"] += 1


def unshield() -> None:
    """Leave a CasADi call; raise the KeyboardInterrupt held meanwhile, if any (outermost call only)."""
    _state["depth"] -= 1
    if _state["depth"] == 0 and _state["pending"]:
        _state["pending"] = False
        raise KeyboardInterrupt


def ignore_in_worker() -> None:
    """Initializer of worker processes: SIGINT ignored (the parent process decides when they stop)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
