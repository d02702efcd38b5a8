"""Signatures: the cyclic sequence of segments a periodic orbit visits.

A signature [(m_1, e_1), …, (m_N, e_N)] says that segment k flows in mode m_k and ends when event
e_k fires; the transition (m_k, e_k) → m_{k+1} (with m_{N+1} = m_1) must exist. A signature
*closes* when every one of those transitions does.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass

from .errors import SignatureError
from .system import HybridSystem, Transition


@dataclass(frozen=True)
class Segment:
    """Flow in ``mode`` until ``event`` fires."""

    mode: str
    event: str

    def __str__(self) -> str:
        return f"{self.mode}[{self.event}]"


class Signature(tuple):
    """A cyclic sequence of :class:`Segment`; build one from ``[(mode, event), ...]``."""

    def __new__(cls, segments: Iterable):
        items = []
        if isinstance(segments, (str, bytes)) or not isinstance(segments, Iterable):
            raise SignatureError(f"a signature is a sequence of (mode, event) pairs, got {segments!r}")
        for seg in segments:
            if isinstance(seg, Segment):
                items.append(seg)
                continue
            try:
                mode, event = seg
            except (TypeError, ValueError):
                raise SignatureError(f"a signature entry must be a (mode, event) pair, got {seg!r}") from None
            items.append(Segment(str(mode), str(event)))
        if not items:
            raise SignatureError("a signature needs at least one segment")
        return super().__new__(cls, items)

    @property
    def modes(self) -> tuple[str, ...]:
        return tuple(s.mode for s in self)

    @property
    def events(self) -> tuple[str, ...]:
        return tuple(s.event for s in self)

    def rotated(self, k: int) -> Signature:
        """The same cycle started at segment k."""
        k %= len(self)
        return Signature(self[k:] + self[:k])

    def offset(self, other: Signature) -> int | None:
        """The k with ``other == self.rotated(k)`` (the same cycle started elsewhere), or None."""
        other = other if isinstance(other, Signature) else Signature(other)
        if len(other) != len(self):
            return None
        return next((k for k in range(len(self)) if self.rotated(k) == other), None)

    def as_list(self) -> list[list[str]]:
        return [[s.mode, s.event] for s in self]

    def __str__(self) -> str:
        return " → ".join(str(s) for s in self)

    def __repr__(self) -> str:
        return f"Signature({self.as_list()})"


def transitions_of(system: HybridSystem, signature: Signature) -> tuple[Transition, ...]:
    """The transition that ends each segment, checking that the signature closes on ``system``."""
    out = []
    N = len(signature)
    for k, seg in enumerate(signature):
        system.mode(seg.mode)
        system.event(seg.event)
        nxt = signature[(k + 1) % N].mode
        if seg.event not in system.live_events(seg.mode):
            raise SignatureError(
                f"segment {k + 1} flows in mode {seg.mode!r} and ends on event {seg.event!r}, but that event is not "
                f"live there (no transition leaves {seg.mode!r} on it); live events: {list(system.live_events(seg.mode))}"
            )
        match = [t for t in system.transitions_from(seg.mode, seg.event) if t.to == nxt]
        if not match:
            targets = [t.to for t in system.transitions_from(seg.mode, seg.event)]
            raise SignatureError(
                f"the signature does not close: segment {k + 1} ends on ({seg.mode!r}, {seg.event!r}), which leads to "
                f"{targets}, but the next segment flows in {nxt!r}"
            )
        out.append(match[0])
    return tuple(out)
