"""Notebook display (``_repr_html_``) of results: a summary table and a small figure, inline.

Jupyter calls ``obj._repr_html_()`` on the last value of a cell. Orbit, Branch, Curve and Census return
:func:`card`: a table of what the result is, in the model's names, beside a figure drawn on a
``matplotlib.figure.Figure`` of its own (not pyplot's, so nothing is shown twice or left open), embedded as
a base64 PNG so that the notebook file holds it.
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Callable, Sequence

FIGURE_SIZE = (4.2, 3.0)
"""Inches of the inline figure (at 90 dpi: about 380 × 270 pixels)."""


def card(title: str, rows: Sequence[tuple[str, str]], draw: Callable | None = None) -> str:
    """The HTML of one result: ``title``, the (label, value) ``rows`` (escaped) and the figure ``draw(ax)`` makes
    (left out when it fails: a display never raises)."""
    cells = "".join(f"<tr><th style='text-align:left;padding-right:1em'>{html.escape(k)}</th>"
                    f"<td style='text-align:left'>{html.escape(v)}</td></tr>" for k, v in rows)
    table = f"<table>{cells}</table>"
    image = ""
    if draw is not None:
        try:
            image = f"<img src='data:image/png;base64,{figure_png(draw)}' style='margin-left:1em'/>"
        except Exception:  # noqa: BLE001  (a summary without its figure rather than no summary)
            image = ""
    return (f"<div><strong>{html.escape(title)}</strong><div style='display:flex;align-items:flex-start'>"
            f"{table}{image}</div></div>")


def figure_png(draw: Callable) -> str:
    """``draw(ax)`` on a fresh figure, as base64 PNG."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=FIGURE_SIZE)
    ax = fig.subplots()
    draw(ax)
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=90)
    return base64.b64encode(buffer.getvalue()).decode("ascii")


def numbers(values, form: str = ".6g", most: int = 6) -> str:
    """At most ``most`` numbers, formatted, then an ellipsis."""
    values = list(values)
    text = ", ".join(format(complex(v).real if complex(v).imag == 0 else complex(v), form) for v in values[:most])
    return text + (", …" if len(values) > most else "")
