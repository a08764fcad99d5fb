"""One style for every figure: the Plotly template of the page, its symbols, colours and scales.

Every figure builder of app/ puts `TEMPLATE` in its layout (`layout["template"]`; the figures are
plain dicts, so plotly.js applies it in the browser) or, for a go.Figure, the registered name
`"flutter"` (plotly.io.templates).  The template sets the fonts, the margins (automargin on every
axis and colour bar, so a title or a tick label is never cut), the axes' look and the legend; a
new card gets all of it by using the template.

The symbols and colours below are plain constants (strings and tuples) so that other styles,
e.g. the report's matplotlib style, can take the same names and colours:

- `SYMBOLS`: a quantity's name in the code (solver, URL, JSON) -> its symbol in Plotly's HTML subset,
  `SYMBOLS_TEXT`: the same in plain Unicode (the page's text, 3D axis titles, tables),
  `SYMBOLS_TEX`: the same in TeX (matplotlib's mathtext);
- `AXIS_TITLES`: the title of an axis of each quantity (symbol and meaning; all the page's
  quantities are non-dimensional, docs/model.md section 1, so none has a unit);
- `BRANCH_COLOURS`, `KIND_COLOURS`, `ETA_COLOURS`: colours of branches k, kinds of instability,
  and of an efficiency outside its scale;
- `SCALES`: the colour scale of each map as (Plotly colour list, matplotlib colormap name).
"""
from __future__ import annotations

import plotly.colors as pc
import plotly.graph_objects as go
import plotly.io as pio

__all__ = ["SYMBOLS", "SYMBOLS_TEXT", "SYMBOLS_TEX", "AXIS_TITLES", "BRANCH_COLOURS", "KIND_COLOURS",
           "ETA_COLOURS", "TRUNCATION_COLOUR", "SELECTION_COLOUR", "CRITICAL_COLOUR", "SCALES", "scale",
           "FONT", "FONT_SIZE", "TITLE_SIZE", "MARGIN", "TITLE", "TITLE_2", "MARGIN_2", "TEMPLATE", "LEGEND_FONT", "subplot_titles"]

#: the quantities' symbols in Plotly's HTML subset (axis titles, hovers, legends)
SYMBOLS = {"u_e": "u<sub>e</sub>", "gamma": "γ", "beta": "β", "c": "c", "c_cr": "c<sub>cr</sub>",
           "abs_c_cr": "|c<sub>cr</sub>|", "Omega_cr": "Ω<sub>cr</sub>", "omega": "ω", "Omega": "Ω",
           "eta": "η", "eta_te": "η<sub>te</sub>", "eta_star": "η*", "thrust": "F", "thrust_te": "F<sub>te</sub>",
           "k_bar": "k̄", "psf": "PSF", "Pi": "Π", "u": "u", "tau": "τ", "f": "f", "phi": "φ", "dphi_du": "dφ/du",
           "v": "v"}
#: the same in plain Unicode (where no HTML is drawn: the page's text, tables, 3D axis titles)
SYMBOLS_TEXT = {**SYMBOLS, "u_e": "uₑ", "c_cr": "c_cr", "abs_c_cr": "|c_cr|", "Omega_cr": "Ω_cr",
                "eta_te": "ηₜₑ", "thrust_te": "Fₜₑ"}
#: the same in TeX (matplotlib's mathtext)
SYMBOLS_TEX = {"u_e": r"$u_e$", "gamma": r"$\gamma$", "beta": r"$\beta$", "c": r"$c$", "c_cr": r"$c_{cr}$",
               "abs_c_cr": r"$|c_{cr}|$", "Omega_cr": r"$\Omega_{cr}$", "omega": r"$\omega$", "Omega": r"$\Omega$",
               "eta": r"$\eta$", "eta_te": r"$\eta_{te}$", "eta_star": r"$\eta^*$", "thrust": r"$F$",
               "thrust_te": r"$F_{te}$", "k_bar": r"$\bar k$", "psf": "PSF", "Pi": r"$\Pi$", "u": r"$u$",
               "tau": r"$\tau$", "f": r"$f$", "phi": r"$\varphi$", "dphi_du": r"$d\varphi/du$", "v": r"$v$"}
#: axis titles: the symbol and its meaning (non-dimensional quantities: no unit)
AXIS_TITLES = {"u_e": "u<sub>e</sub> (flow speed)", "gamma": "γ (sensor position)",
               "abs_c_cr": "|c<sub>cr</sub>| (critical gain)", "Omega_cr": "Ω<sub>cr</sub> (critical frequency)",
               "re_omega": "Re ω", "im_omega": "Im ω  (below 0: growing)", "u": "u (position along the beam)"}

#: one colour per branch k of the c = 0 beam (k = 0..11), the same in every figure (Plotly's D3)
BRANCH_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f", "#bcbd22", "#17becf", "#393b79", "#637939")
KIND_COLOURS = {"divergence": "#3a3a3a", "unstable_without_feedback": "#d62728",
                "none": "#e6e6e6", "failed": "#9467bd"}
#: an efficiency outside [0, 1] is not clipped into its scale: it is marked by its own colour
ETA_COLOURS = {"eta_above_1": "#7b3294", "negative_thrust": "#5e5e5e"}
#: the shade over truncation-sensitive cells: a colour no map scale or kind uses
TRUNCATION_COLOUR = "rgba(255, 0, 170, 0.55)"
SELECTION_COLOUR = "#ff7f0e"  #: the selected point (the cross on the maps, the pin, the inspected ring)
CRITICAL_COLOUR = "#d62728"  #: the critical crossing and the flow limits (stars)

#: colour scales as (Plotly colour list, matplotlib colormap of the same colours): the names
#: plotly.js knows are few (an unknown one, e.g. "RdYlGn", silently falls back to its default),
#: so every scale travels as its list of colours
SCALES = {"Omega_cr": (pc.sequential.Viridis, "viridis"), "abs_c_cr": (pc.sequential.Cividis, "cividis"),
          "eta": (pc.sequential.YlGnBu, "YlGnBu"), "psf": (pc.sequential.YlOrRd, "YlOrRd")}


def scale(name: str, reverse: bool = False) -> list[list]:
    """The Plotly colorscale [[0, c0], ..., [1, cn]] of SCALES[name] (reversed: from the last colour)."""
    colours = list(SCALES[name][0])
    colours = colours[::-1] if reverse else colours
    n = len(colours) - 1
    return [[round(i / n, 6), c] for i, c in enumerate(colours)]


FONT = 'system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif'  #: as the page's CSS
FONT_SIZE, TITLE_SIZE = 12, 13
LEGEND_FONT = dict(size=10)
#: margins (the floor automargin grows from): the top strip (28 px) is left to Plotly's mode bar
#: and the title is put below it
MARGIN = dict(l=10, r=10, t=64, b=10)
TITLE = dict(x=0.01, xanchor="left", yref="container", y=1, yanchor="top", pad=dict(t=30),
             font=dict(size=TITLE_SIZE))

_AXIS = dict(automargin=True, title=dict(standoff=8, font=dict(size=FONT_SIZE)),
             linecolor="#888", ticks="outside", ticklen=4, tickcolor="#888", gridcolor="#ececec",
             zerolinecolor="#c8c8c8")
_SCENE_AXIS = dict(title=dict(font=dict(size=FONT_SIZE)), gridcolor="#dcdcdc", backgroundcolor="white",
                   showbackground=True, tickfont=dict(size=10))
#: a vertical colour bar's tick labels below their ticks: the top one then stays clear of the title
_COLORBAR = dict(thickness=14, outlinewidth=0, title=dict(font=dict(size=FONT_SIZE)), tickfont=dict(size=10),
                 ticklabelposition="outside bottom")

#: a title on two lines (name; mechanism and point): Plotly lifts a title's first line by the lines
#: below it, so its pad keeps the first line below the mode bar's strip; its figures take MARGIN_2
TITLE_2 = dict(TITLE, pad=dict(t=TITLE["pad"]["t"] + 16))
MARGIN_2 = dict(MARGIN, t=84)
SUBPLOT_TITLE = dict(font=dict(size=FONT_SIZE), yshift=8)  #: clear of the top tick label below it


def subplot_titles(layout: dict) -> dict:
    """A make_subplots layout (plotly.py's JSON) with its subplot titles in the template's font,
    lifted clear of the tick labels at the top of their panels (changed in place; returned)."""
    for a in layout.get("annotations", []):
        a.update(SUBPLOT_TITLE)
    return layout


#: the page's template: a plain dict (plotly.js applies it to a figure dict) ...
TEMPLATE = {"layout": {
    "font": dict(family=FONT, size=FONT_SIZE, color="#222"), "title": dict(TITLE),
    "margin": dict(MARGIN), "colorway": list(BRANCH_COLOURS), "plot_bgcolor": "white", "paper_bgcolor": "white",
    "xaxis": dict(_AXIS), "yaxis": dict(_AXIS), "legend": dict(font=LEGEND_FONT, tracegroupgap=0),
    "scene": dict(xaxis=dict(_SCENE_AXIS), yaxis=dict(_SCENE_AXIS), zaxis=dict(_SCENE_AXIS)),
    "coloraxis": dict(colorbar=dict(_COLORBAR)), "hoverlabel": dict(font=dict(family=FONT, size=12)),
    "annotationdefaults": dict(font=dict(size=FONT_SIZE)),
}, "data": {"heatmap": [dict(colorbar=dict(_COLORBAR))], "surface": [dict(colorbar=dict(_COLORBAR))]}}
#: ... and registered with plotly.py for the figures built as go.Figure (template="flutter")
pio.templates["flutter"] = go.layout.Template(TEMPLATE)
