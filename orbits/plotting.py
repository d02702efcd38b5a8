"""Matplotlib figures of branches and codim-2 curves, readable at a glance.

Line styles tell stability (:attr:`orbits.BranchPoint.stability`): stable stretches solid, unstable
dashed, stability unknown (multipliers not finite) dotted; neutral points (|μ| = 1 within
``NEUTRAL_TOL``, as at a located fold or period doubling) are open circles. Between two points of
opposite stability with no located event between them, the line changes style where the largest
|μ|, interpolated linearly, passes 1. Located events are inserted into the line at their place
along the curve (a fold's tip is drawn where it was located, not cut off by the chord).

Events are drawn with their kind's marker (:attr:`orbits.BranchEvent.marker`) in black and labelled
with :attr:`orbits.BranchEvent.label`; events that could not be located (``located == False``) are
hollow grey markers with a ``?`` after the label. Events whose markers fall within
:data:`GROUP_PX` pixels of each other share one label (``"G, LP"``), and labels that would overlap
are moved (stacked) until they do not. The legend explains the line styles and every event kind
drawn. Axes are named with the model's units where it declares them (``HybridSystem(units=...,
time_unit=...)``): ``"c [N s/m]"``, ``"period [s]"``, ``"amplitude_x [m]"``.

On a curve of folds, period doublings or Neimark–Sacker points the critical multiplier (pair) is on
the unit circle by definition; the line style there tells the stability of the other multipliers.
"""

from __future__ import annotations

import re

import numpy as np

from .branch import NEUTRAL_TOL
from .errors import ModelError
from .events import KINDS

STYLES = {"stable": "-", "unstable": "--", "unknown": ":", "neutral": "-."}
"""Line style of a stretch of each stability (a stretch between two neutral points is dash-dotted)."""
STYLE_LABELS = {"stable": "stable", "unstable": "unstable", "unknown": "stability unknown",
                "neutral": "neutral (|μ| = 1)"}
GROUP_PX = 9.0
"""Events whose markers lie closer than this (pixels) share one label."""
CRITICAL = {"fold": 1, "period_doubling": 1, "neimark_sacker": 2}
"""How many multipliers a curve of each bifurcation kind holds on the unit circle by definition."""
_LOST = "0.55"  # the grey of events that were not located
_DARK = "0.2"  # the colour of the legend's style samples


def plot_branch(branch, y: str = "period", ax=None, label: str | None = None, *, multipliers=False,
                legend: bool = True, color=None):
    """``y`` (a column of ``branch.frame``) against the continued parameter (see the module docstring).

    Parameters
    ----------
    branch : Branch
    y : str
        the column drawn, e.g. ``"period"``, ``"amplitude_x"``, ``"max_abs_multiplier"``, ``"T1"``.
    ax : matplotlib Axes, optional
        drawn into (a new figure otherwise); several branches may share one axes and one legend.
    label : str, optional
        the branch's name in the legend (in its line colour).
    multipliers : bool or Axes
        True adds a panel below with |μ_i| of every non-trivial multiplier against the parameter
        (sorted, largest first; log scale, cut to 1e-8 … 1e8, when they span more than two decades) and
        the unit circle |μ| = 1; an Axes draws that panel there instead.
    legend : bool
        draw the legend of line styles and event kinds.
    color : matplotlib colour, optional
        of the branch's line (the next of the axes' cycle otherwise).

    Returns
    -------
    Axes, or ``(figure, (axes, multiplier_axes))`` when ``multipliers`` is asked for.

    Raises
    ------
    ModelError
        ``y`` is not a column of the frame (the columns are named), or the branch has no points.
    """
    import matplotlib.pyplot as plt

    mu_ax = None
    if multipliers is not False and multipliers is not None:
        if ax is None:
            fig, (ax, mu_ax) = plt.subplots(2, 1, sharex=True, figsize=(6, 5.6), gridspec_kw={"height_ratios": [2, 1]})
        elif multipliers is True:
            from mpl_toolkits.axes_grid1 import make_axes_locatable

            mu_ax = make_axes_locatable(ax).append_axes("bottom", size="50%", pad=0.3, sharex=ax)
        else:
            mu_ax = multipliers
    ax = ax or plt.subplots(figsize=(6, 4))[1]
    x = branch.parameter
    sequence = _draw(branch, x, y, ax, label, legend, color, critical=0)
    if mu_ax is None:
        return ax
    _multiplier_panel(branch, sequence, x, mu_ax)
    ax.tick_params(labelbottom=False)
    ax.set_xlabel("")
    return ax.figure, (ax, mu_ax)


def plot_curve(curve, x: str | None = None, y: str | None = None, ax=None, label: str | None = None, *,
               legend: bool = True, color=None):
    """A codim-2 curve in the plane of its two parameters (second on x, the event's on y, by default) or of
    any two frame columns, with the line styles, markers and labels of :func:`plot_branch`. Returns the axes.

    Raises
    ------
    ModelError
        ``x`` or ``y`` is not a column of the frame.
    """
    import matplotlib.pyplot as plt

    ax = ax or plt.subplots(figsize=(6, 4))[1]
    x = x or curve.parameters[1]
    y = y or curve.parameters[0]
    _draw(curve, x, y, ax, label, legend, color, critical=CRITICAL.get(getattr(curve, "kind", ""), 0))
    return ax


# ------------------------------------------------------------------ the line
def _draw(branch, x: str, y: str, ax, label, legend: bool, color, critical: int) -> list:
    """Draw the line, neutral points, events and legend of ``y`` against ``x``; return the points drawn."""
    if not branch.points:
        raise ModelError("the branch has no points to plot")
    rows = [branch.row(p, i) for i, p in enumerate(branch.points)]
    columns = list(dict.fromkeys(k for r in rows for k in r))
    for name in (x, y):
        if name not in columns:
            raise ModelError(f"no column {name!r} in the frame of this {type(branch).__name__.lower()}; columns: "
                             f"{columns}")
    sequence = _with_events(list(branch.points), branch.events)
    xs, ys = _coordinates(branch, sequence, x, y)
    states = [_stability(p, critical) for p in sequence]
    vx, vy, styles = _pieces(xs, ys, [s for s, _ in states], [m for _, m in states])
    entries = _legend_entries(ax)
    used = []
    start = 0
    for i in range(1, len(styles) + 1):
        if i == len(styles) or styles[i] != styles[start]:
            line, = ax.plot(vx[start:i + 1], vy[start:i + 1], linestyle=STYLES[styles[start]], color=color)
            color = line.get_color()
            used.append(styles[start])
            start = i
    if not styles:  # a single point
        line, = ax.plot(vx, vy, "o", color=color, ms=3)
        color = line.get_color()
    from matplotlib.lines import Line2D

    suffix = " (critical μ aside)" if critical else ""
    for style in STYLES:
        if style in used:
            entries.setdefault(STYLE_LABELS[style] + suffix,
                               Line2D([], [], color=_DARK, linestyle=STYLES[style], label=STYLE_LABELS[style] + suffix))
    at_events = [_u(e.point) for e in branch.events if e.located]
    neutral = [i for i, (s, _) in enumerate(states) if s == "neutral"  # not under an event's marker
               and not any(u.size == _u(sequence[i]).size and np.allclose(u, _u(sequence[i]), rtol=0, atol=1e-12)
                           for u in at_events)]
    if neutral:
        ax.plot(xs[neutral], ys[neutral], linestyle="none", marker="o", ms=5, mfc="white", mec=color, mew=1.2,
                zorder=2.5)
        entries.setdefault("neutral point (|μ| = 1)", Line2D([], [], linestyle="none", marker="o", ms=5, mfc="white",
                                                             mec=_DARK, mew=1.2, label="neutral point (|μ| = 1)"))
    if label is not None:
        entries.setdefault(label, Line2D([], [], color=color, label=label))
    _events(branch, x, y, ax, entries)
    ax.set_xlabel(axis_label(branch.system, x))
    ax.set_ylabel(axis_label(branch.system, y))
    if legend:
        ax.legend(handles=list(entries.values()), fontsize=8, framealpha=0.85)
    return sequence


def _coordinates(branch, points, x: str, y: str) -> tuple[np.ndarray, np.ndarray]:
    rows = [branch.row(p) for p in points]
    return (np.array([r.get(x, np.nan) for r in rows], float), np.array([r.get(y, np.nan) for r in rows], float))


def _u(point) -> np.ndarray:
    return np.concatenate([np.ravel(point.z), np.ravel(point.p)])


def _with_events(points: list, events) -> list:
    """``points`` with the point of every located event inserted where it lies along the curve: on the
    segment (a, b) for which |u_e − u_a| + |u_e − u_b| − |u_a − u_b| is least (u = (z, p)), unless it is
    one of the points already."""
    for e in events:
        if not e.located:
            continue
        ue = _u(e.point)
        best, where = np.inf, None
        for i, (a, b) in enumerate(zip(points[:-1], points[1:])):
            ua, ub = _u(a), _u(b)
            if ua.size != ue.size or ub.size != ue.size:
                continue
            da, db, ab = np.linalg.norm(ue - ua), np.linalg.norm(ue - ub), np.linalg.norm(ua - ub)
            if min(da, db) <= 1e-12 * max(1.0, np.linalg.norm(ue)):
                where = None
                break
            if da + db - ab < best and da + db - ab <= 0.5 * ab:
                best, where = da + db - ab, i
        if where is not None:
            points.insert(where + 1, e.point)
    return points


def _stability(point, critical: int) -> tuple[str, float]:
    """(stability, largest |μ|) of a point, leaving out the ``critical`` multipliers nearest the unit circle."""
    mu = np.abs(np.asarray(point.multipliers, dtype=complex))
    if critical and mu.size:
        mu = np.sort(mu[np.argsort(np.abs(mu - 1.0))[critical:]])
    if mu.size == 0:
        return "stable", 0.0
    if not np.all(np.isfinite(mu)):
        return "unknown", np.nan
    top = float(np.max(mu))
    return ("stable" if top < 1.0 - NEUTRAL_TOL else "unstable" if top > 1.0 + NEUTRAL_TOL else "neutral"), top


def _pieces(xs, ys, stability: list[str], top: list[float]):
    """The vertices of the line and the style of each edge between them: an edge takes its ends' common
    stability, the other end's when one end is neutral, and is split where the largest |μ| passes 1 when
    one end is stable and the other unstable."""
    vx, vy, styles = [xs[0]], [ys[0]], []
    for i in range(len(xs) - 1):
        a, b = stability[i], stability[i + 1]
        if a == b or b == "neutral":
            style = a
        elif a == "neutral":
            style = b
        elif "unknown" in (a, b):
            style = "unknown"
        else:  # stable to unstable or back: split where the interpolated largest |μ| passes 1
            ma, mb = top[i], top[i + 1]
            t = float(np.clip((1.0 - ma) / (mb - ma), 0.0, 1.0)) if mb != ma else 0.5
            vx.append(xs[i] + t * (xs[i + 1] - xs[i]))
            vy.append(ys[i] + t * (ys[i + 1] - ys[i]))
            styles.append(a)
            style = b
        vx.append(xs[i + 1])
        vy.append(ys[i + 1])
        styles.append(style)
    return np.array(vx), np.array(vy), styles


def _legend_entries(ax) -> dict:
    """The legend entries of ``ax`` so far (kept on the axes, so that branches drawn into it share one legend)."""
    return ax.__dict__.setdefault("_orbits_legend", {})


# ------------------------------------------------------------------ events
def _events(branch, x: str, y: str, ax, entries: dict) -> None:
    from matplotlib.lines import Line2D

    drawn = []
    for e in branch.events:
        row = branch.row(e.point)
        ex, ey = row.get(x), row.get(y)
        if ex is None or ey is None or not (np.isfinite(ex) and np.isfinite(ey)):
            continue
        face, edge = ("k", "k") if e.located else ("none", _LOST)
        ax.plot([ex], [ey], linestyle="none", marker=e.marker, ms=7, mfc=face, mec=edge, mew=1.3, zorder=3)
        text = f"{e.label}: {_kind_words(e)}" + ("" if e.located else " (not located)")
        entries.setdefault(text, Line2D([], [], linestyle="none", marker=e.marker, ms=7, mfc=face, mec=edge, mew=1.3,
                                        label=text))
        drawn.append((ex, ey, e))
    if drawn:
        _label_events(ax, drawn)


def _kind_words(event) -> str:
    if event.kind == "user":
        return "user event"
    return event.kind.replace("_", " ") if event.kind in KINDS else event.kind


def _label_events(ax, drawn: list) -> None:
    """One label per group of events within GROUP_PX of each other, beside its markers; labels that would
    overlap (each other, other events' markers, labels of branches drawn before) are stacked in the order
    of their markers, above them (below, when the stack would leave the axes at the top), with a leader
    line to the markers of a label that had to move."""
    ax.autoscale_view()
    screen = ax.transData.transform(np.array([(ex, ey) for ex, ey, _ in drawn], float))
    groups: list[list[int]] = []
    for i, s in enumerate(screen):
        for g in groups:
            if np.min(np.hypot(*(screen[g] - s).T)) < GROUP_PX:
                g.append(i)
                break
        else:
            groups.append([i])
    fig = ax.figure
    renderer = _renderer(fig)
    frame = ax.get_window_extent(renderer)
    scale = fig.dpi / 72.0  # pixels per point
    gap, pad, marker = 3.0 * scale, 6.0 * scale, 4.5 * scale
    middle = 0.5 * (frame.x0 + frame.x1)
    obstacles = list(_placed_labels(ax)) + [(x - marker, y - marker, x + marker, y + marker) for x, y in screen]
    notes = []
    for g in groups:
        events = [drawn[i][2] for i in g]
        text = ", ".join(dict.fromkeys(e.label + ("" if e.located else "?") for e in events))
        colour = _LOST if not any(e.located for e in events) else "k"
        anchor = (float(np.mean([drawn[i][0] for i in g])), float(np.mean([drawn[i][1] for i in g])))
        at = screen[g].mean(axis=0)
        side = 1 if at[0] < middle else -1  # the label points into the axes
        w, h = _text_size(ax, text, renderer, scale)
        notes.append((text, colour, anchor, at, side, w, h))
    best = None
    for above in (True, False):
        boxes = _stack(notes, obstacles, gap, pad, above)
        spill = sum(max(0.0, b[3] - frame.y1) + max(0.0, frame.y0 - b[1]) + max(0.0, b[2] - frame.x1)
                    + max(0.0, frame.x0 - b[0]) for b in boxes)
        if best is None or spill < best[0]:
            best = (spill, boxes, above)
        if spill == 0:
            break
    _, boxes, above = best
    for (text, colour, anchor, at, side, _w, h), box in zip(notes, boxes):
        home = at[1] + gap if above else at[1] - gap - h
        moved = abs(box[1] - home) > 1.5 * scale
        lead = dict(arrowstyle="-", color="0.5", lw=0.6, shrinkA=1, shrinkB=5) if moved else None
        ax.annotate(text, anchor, xytext=(side * pad / scale, (box[1] - at[1]) / scale), textcoords="offset points",
                    ha="left" if side > 0 else "right", va="bottom", fontsize=8, color=colour, zorder=4,
                    arrowprops=lead)
    _placed_labels(ax).extend(boxes)


def _stack(notes: list, obstacles: list, gap: float, pad: float, above: bool) -> list:
    """Screen boxes (x0, y0, x1, y1) of the labels: each beside its markers, pushed up (or down) past every
    box in its way, the lowest (highest) first, so that the labels keep the order of their markers."""
    order = sorted(range(len(notes)), key=lambda i: notes[i][3][1], reverse=not above)
    boxes: list = [None] * len(notes)
    done = list(obstacles)
    for i in order:
        _, _, _, at, side, w, h = notes[i]
        x0 = at[0] + pad if side > 0 else at[0] - pad - w
        y0 = at[1] + gap if above else at[1] - gap - h
        moved = True
        while moved:
            moved = False
            for b in done:
                if _overlap((x0, y0, x0 + w, y0 + h), b):
                    y0 = b[3] + 1.0 if above else b[1] - 1.0 - h
                    moved = True
        boxes[i] = (x0, y0, x0 + w, y0 + h)
        done.append(boxes[i])
    return boxes


def _placed_labels(ax) -> list:
    return ax.__dict__.setdefault("_orbits_labels", [])


def _renderer(fig):
    try:
        return fig.canvas.get_renderer()
    except AttributeError:  # a backend without one: text sizes are estimated
        return None


def _text_size(ax, text: str, renderer, scale: float) -> tuple[float, float]:
    """(width, height) in pixels of a label of ``text`` at font size 8."""
    if renderer is not None:
        t = ax.text(0, 0, text, fontsize=8)
        b = t.get_window_extent(renderer)
        t.remove()
        return b.width, b.height
    return 0.6 * 8 * scale * len(text), 1.2 * 8 * scale


def _overlap(a, b) -> bool:
    return a[0] < b[2] and b[0] < a[2] and a[1] < b[3] and b[1] < a[3]


# ------------------------------------------------------------------ multipliers
def _multiplier_panel(branch, points: list, x: str, ax) -> None:
    """|μ_i| (sorted, largest first) of every point against ``x``, with the unit circle |μ| = 1."""
    xs = np.array([branch.row(p).get(x, np.nan) for p in points], float)
    width = max((np.size(p.multipliers) for p in points), default=0)
    mods = np.full((len(points), width), np.nan)
    for i, p in enumerate(points):
        m = np.sort(np.abs(np.asarray(p.multipliers, dtype=complex)))[::-1]
        mods[i, :m.size] = m
    values = mods[np.isfinite(mods)]
    positive = values[values > 1e-14]
    log = positive.size > 0 and positive.max() / positive.min() > 100
    if log:
        mods = np.where(mods > 1e-14, mods, np.nan)
        ax.set_yscale("log")
    for e in branch.events:
        if e.located:
            ex = branch.row(e.point).get(x)
            if ex is not None and np.isfinite(ex):
                ax.axvline(ex, color="0.85", lw=0.8, zorder=0)
    for j in range(width):
        ax.plot(xs, mods[:, j], lw=1.2, label=f"|μ|{_subscript(j + 1)}")
    ax.axhline(1.0, color="k", lw=0.9, zorder=1)
    ax.annotate("|μ| = 1", (1.0, 1.0), xycoords=("axes fraction", "data"), xytext=(-3, 3), textcoords="offset points",
                ha="right", fontsize=8)
    low, high = ax.get_ylim()
    if log:  # at most 1e-8 … 1e8: a multiplier that blows up (as at a grazing) leaves the panel at the top
        ax.set_ylim(min(max(low, 1e-8), 0.5), max(min(high, 1e8), 2.0))
    else:
        ax.set_ylim(min(low, 0.0), max(high, 1.1))
    ax.set_xlabel(axis_label(branch.system, x))
    ax.set_ylabel("|μ|, largest first" if width > 1 else "|μ|")
    if 1 < width <= 6:
        ax.legend(fontsize=7, ncol=min(width, 3), framealpha=0.85)


def _subscript(k: int) -> str:
    return str(k).translate(str.maketrans("0123456789", "₀₁₂₃₄₅₆₇₈₉"))


# ------------------------------------------------------------------ units
def column_unit(system, column: str) -> str:
    """The unit of a frame column from the system's declared units: a parameter's own, the time unit for
    ``period`` and the durations ``T1``…, a state's for ``amplitude_<state>``; ``""`` otherwise."""
    if system is None:
        return ""
    if column in system.params.names:
        return system.unit(column)
    if column == "period" or re.fullmatch(r"T\d+", column):
        return getattr(system, "time_unit", "")
    if column.startswith("amplitude_") and column[len("amplitude_"):] in system.states.names:
        return system.unit(column[len("amplitude_"):])
    return ""


def axis_label(system, column: str) -> str:
    """``"name [unit]"`` when the column has a unit (:func:`column_unit`), else the name."""
    unit = column_unit(system, column)
    return f"{column} [{unit}]" if unit else column
