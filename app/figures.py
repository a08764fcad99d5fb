"""What every figure of the page shares: placeholders, number formats, symbols, colours.

The style itself (template, symbols, colours, margins) is app.style's; it is re-exported here
under the names the figure builders have used.

The figures themselves live with their feature (app.surfaces, app.point, app.flow); they take
the plain records of app.data and return Plotly figure dicts.  Symbols are typeset with
Plotly's HTML subset (u<sub>e</sub>), so axis titles, hovers and legends read as in the study.
"""
from __future__ import annotations

import base64
import math
import textwrap

import numpy as np

from .style import BRANCH_COLOURS, KIND_COLOURS, MARGIN, SYMBOLS, TEMPLATE, TITLE

__all__ = ["placeholder", "fmt", "SYM", "KIND_COLOURS", "KIND_LABELS", "kind_label", "branch_colour",
           "branch_rank", "subscript", "MARGIN", "TITLE", "TEMPLATE", "GRAPH_CONFIG", "typed", "untyped"]

#: typeset symbols (Plotly's HTML subset; the page's text uses the same glyphs): app.style's
SYM = SYMBOLS

KIND_LABELS = {"flutter": "flutter", "divergence": "divergence",
               "unstable_without_feedback": "unstable without feedback",
               "none": "no instability (|c| within bound)", "failed": "failed (see solver)"}

GRAPH_CONFIG = {"displaylogo": False, "scrollZoom": False, "responsive": True}


def subscript(n) -> str:
    """An integer in Unicode subscript digits (Π₃ for band 3), for plain-text labels."""
    return str(n).translate(str.maketrans("0123456789-", "₀₁₂₃₄₅₆₇₈₉₋"))


def kind_label(kind) -> str:
    """The words for a kind code ('unstable_without_feedback' -> 'unstable without feedback')."""
    return KIND_LABELS.get(str(kind), str(kind).replace("_", " "))


def branch_rank(mode: str) -> tuple[int, int]:
    """Sort key of a branch label: k, or (k1, k2) for a coupled pair k1-k2."""
    try:
        parts = [int(p) for p in str(mode).split("-")]
    except ValueError:
        return (99, 99)
    return (parts[0], parts[1] if len(parts) > 1 else -1)


def branch_colour(mode: str) -> str:
    """The colour of branch k (a coupled pair k1-k2 takes the colour of k1)."""
    k = branch_rank(mode)[0]
    return BRANCH_COLOURS[k % len(BRANCH_COLOURS)]


def fmt(v, digits=4, zero: float = 0.0) -> str:
    """A number in `digits` significant digits ("—" for None or not finite); |v| < zero (a
    rounding zero of a quantity of order 1, e.g. PSF = 1.6e-17) is written 0."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if abs(float(v)) < zero:
        return "0"
    return f"{float(v):.{digits}g}"


def typed(a, dtype="f4") -> dict:
    """An array as Plotly's typed-array spec (base64 of little-endian float32, or dtype 'f8'),
    decoded by plotly.js without parsing a JSON number per value; NaN is a gap."""
    a = np.ascontiguousarray(a, dtype="<" + dtype)
    spec = {"dtype": dtype, "bdata": base64.b64encode(a.tobytes()).decode("ascii")}
    if a.ndim > 1:
        spec["shape"] = ", ".join(str(n) for n in a.shape)
    return spec


def untyped(spec) -> np.ndarray:
    """The array of a typed-array spec (the inverse of typed); anything else as an array."""
    if not isinstance(spec, dict):
        return np.asarray(spec)
    a = np.frombuffer(base64.b64decode(spec["bdata"]), dtype="<" + spec["dtype"])
    return a.reshape([int(n) for n in spec["shape"].split(",")]) if "shape" in spec else a


#: a placeholder's message is broken into lines of at most this many characters (at 14 px, about
#: 300 px: the width of a figure on a phone; Plotly does not wrap an annotation's text)
PLACEHOLDER_LINE = 38


def _lines(text: str, width: int = PLACEHOLDER_LINE) -> str:
    """text broken at spaces into lines of at most width characters (a longer word stays whole),
    joined by <br> (its own <br> kept)."""
    return "<br>".join("<br>".join(textwrap.wrap(part, width, break_long_words=False, break_on_hyphens=False))
                       or part for part in text.split("<br>"))


def placeholder(text: str, markers: int = 1, height: int | None = None) -> dict:
    """An empty figure (a plain dict: no go.Figure validation, so that a layout with six of them
    builds in about a millisecond) with a centred message (in lines that fit a phone's width),
    keeping `markers` empty marker traces."""
    layout = dict(template=TEMPLATE, xaxis=dict(visible=False), yaxis=dict(visible=False), margin=dict(MARGIN),
                  annotations=[dict(text=_lines(text), x=0.5, y=0.5, xref="paper", yref="paper", showarrow=False,
                                    font=dict(size=14, color="#555"))],
                  plot_bgcolor="white")
    if height is not None:
        layout["height"] = height
    return {"data": [dict(type="scatter", x=[], y=[], mode="markers", showlegend=False) for _ in range(markers)],
            "layout": layout}
