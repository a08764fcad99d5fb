"""The surfaces of a mechanism: frequency map, stability surface, propulsion maps.

Figures are built once per surface (per app) from an app.data.Surface and sent as float32
typed arrays.  The selected point is not part of the 2D figures: the browser draws it over them
(assets/flutter.js), so a new point redraws no surface.  |c_cr| is shown as a map; its 3D
surface travels with it and is drawn only when asked (its pin, moved by the browser, redraws the
whole WebGL scene: seconds in a software renderer).  A surface
at another beta (or without the atlas) is computed by a background run.
"""
from __future__ import annotations

import logging
import math
import time
from dataclasses import replace

import numpy as np
from dash import ClientsideFunction, Input, Output, State, dcc, html, no_update
from dash.exceptions import PreventUpdate
from plotly.subplots import make_subplots
from scipy import ndimage

import solver

from . import jobs
from .common import (beta_text, end_text, selection_answer, selection_of, selection_outputs, surface_name,
                     triggered_id)
from .data import Surface, band_edges, end_body as data_end_body
from .query import END_NAMES, end_of, from_controls
from .figures import GRAPH_CONFIG, KIND_COLOURS, KIND_LABELS, MARGIN, SYM, TEMPLATE, placeholder, typed
from .style import MARGIN_2, TITLE_2, AXIS_TITLES, ETA_COLOURS, SYMBOLS_TEXT, TRUNCATION_COLOUR, scale, subplot_titles

__all__ = ["EFFICIENCIES", "EFFICIENCY_WORDS", "TRUNCATION_WORDS", "ready", "frequency_map", "stability_surface",
           "propulsion_maps", "band_segments", "band_labels",
           "surfaces_view", "surfaces_job_view", "cache_name", "SURFACE_NODES", "layout", "register", "click_point",
           "map_click_view", "ETA_COLOURS", "FREQ_TICKS"]

log = logging.getLogger("app")

FREQ_TICKS = [1, 3, 10, 30, 100, 300, 1000]
KIND_CODES = ("divergence", "unstable_without_feedback", "none", "failed")  #: z = 1..4 of the kind layer
ETA_LABELS = {"eta_above_1": "η > 1 (joint term, see the README)", "negative_thrust": "thrust < 0 (drag)"}
LABEL_MIN_CELLS = 12  #: a band smaller than this many grid cells gets no Π_j label
LABEL_MIN_GAP = 0.12  #: labels closer than this (fraction of the axes) are not both drawn
#: a map's legend along the bottom edge of the figure (in its margin, below the axis title and any
#: colour bar there, whatever the figure's height: a fraction of the plot's height had put it
#: over the axis title or the colour bars at some widths)
BOTTOM_LEGEND = dict(orientation="h", x=0, yref="container", y=0, yanchor="bottom", font=dict(size=11))
#: the propulsion card's horizontal colour bars, below their plot and above the legend
H_COLORBAR = dict(orientation="h", len=0.4, thickness=10, y=-0.27, yanchor="top", ypad=2,
                  ticklabelposition="outside")
LABEL_EDGE = 0.06  #: a label this close to an edge of the map (fraction of the axis) is drawn inward of its point


def _point_hover() -> str:
    return f"{SYM['gamma']} = %{{y:.3g}}<br>{SYM['u_e']} = %{{x:.3g}}"


def _legend_square(name: str, colour: str, legendrank: int = 1000) -> dict:
    return dict(type="scatter", x=[None], y=[None], mode="markers", name=name, showlegend=True,
                hoverinfo="skip", legendrank=legendrank,
                marker=dict(symbol="square", size=12, color=colour, line=dict(width=1, color="#888")))


def band_edges_of(s: Surface) -> set[tuple[tuple[int, int], tuple[int, int]]]:
    """The cell edges between neighbouring grid cells of two different flutter bands, each as its
    two corners (i, j) on the lattice of cell edges (gamma edge i, u_e edge j), the smaller first."""
    band = np.where(s.kind == "flutter", s.band, 0)
    a, b = band[:, :-1], band[:, 1:]  # neighbours along u_e: an edge along gamma at u_e edge j + 1
    edges = {((i, j + 1), (i + 1, j + 1)) for i, j in zip(*np.nonzero((a > 0) & (b > 0) & (a != b)))}
    a, b = band[:-1, :], band[1:, :]  # neighbours along gamma: an edge along u_e at gamma edge i + 1
    edges |= {((i + 1, j), (i + 1, j + 1)) for i, j in zip(*np.nonzero((a > 0) & (b > 0) & (a != b)))}
    return {((int(p[0]), int(p[1])), (int(q[0]), int(q[1]))) for p, q in edges}


def _chains(edges) -> list[list[tuple[int, int]]]:
    """The edges joined into polylines (each edge in one of them once), straight on where a
    corner allows it, and only the corners where a polyline turns kept."""
    adj: dict = {}
    for p, q in edges:
        adj.setdefault(p, []).append(q)
        adj.setdefault(q, []).append(p)
    used, lines = set(), []
    for start in [n for n in adj if len(adj[n]) % 2] + list(adj):  # ends of lines first
        while True:
            free = [m for m in adj[start] if (min(start, m), max(start, m)) not in used]
            if not free:
                break
            path, prev, cur, nxt = [start], None, start, free[0]
            while nxt is not None:
                used.add((min(cur, nxt), max(cur, nxt)))
                prev, cur = cur, nxt
                free = [m for m in adj[cur] if (min(cur, m), max(cur, m)) not in used]
                ahead = [m for m in free if (m[0] - cur[0], m[1] - cur[1]) == (cur[0] - prev[0], cur[1] - prev[1])]
                path.append(cur)
                nxt = (ahead or free or [None])[0]
            turns = [k for k in range(1, len(path) - 1) if (path[k][0] - path[k - 1][0], path[k][1] - path[k - 1][1])
                     != (path[k + 1][0] - path[k][0], path[k + 1][1] - path[k][1])]
            lines.append([path[k] for k in [0, *turns, len(path) - 1]])
    return lines


def band_segments(s: Surface) -> tuple[dict, dict]:
    """(x, y) of the band boundaries Pi_j | Pi_j+1 (the edges of band_edges_of) as polylines with
    NaN between them, for one line trace: joined, a boundary is a few long lines rather than
    thousands of cell-sized pieces (plotly.js draws it in about a tenth of the time)."""
    g, u = s.gamma, s.u_e
    ug = np.r_[u[0], (u[1:] + u[:-1]) / 2, u[-1]]  # cell edges
    gg = np.r_[g[0], (g[1:] + g[:-1]) / 2, g[-1]]
    xs, ys = [], []
    for line in _chains(band_edges_of(s)):
        xs += [ug[j] for _, j in line] + [np.nan]
        ys += [gg[i] for i, _ in line] + [np.nan]
    return typed(xs), typed(ys)


def band_labels(s: Surface) -> list[tuple[int, float, float]]:
    """(j, u_e, gamma) of the Pi_j labels: each band at its cell farthest from the other bands,
    the largest bands first, none closer than LABEL_MIN_GAP to another, none on tiny bands."""
    flutter = s.kind == "flutter"
    out, placed = [], []
    sizes = {int(j): int(np.sum(flutter & (s.band == j))) for j in np.unique(s.band[flutter])}
    span_u = float(s.u_e[-1] - s.u_e[0]) or 1.0
    span_g = float(s.gamma[-1] - s.gamma[0]) or 1.0
    for j in sorted(sizes, key=lambda j: -sizes[j]):
        if sizes[j] < LABEL_MIN_CELLS and len(sizes) > 1:
            continue
        mask = flutter & (s.band == j)
        dist = ndimage.distance_transform_edt(np.pad(mask, 1))[1:-1, 1:-1]
        i, k = np.unravel_index(int(np.argmax(dist)), dist.shape)
        x, y = float(s.u_e[k]), float(s.gamma[i])
        if any(math.hypot((x - px) / span_u, (y - py) / span_g) < LABEL_MIN_GAP for px, py in placed):
            continue
        placed.append((x, y))
        out.append((j, x, y))
    return sorted(out)


def _inward(v: float, axis, name: str, low: str, high: str) -> dict:
    """The anchor of a label at v on `axis` that keeps it inside the map: its edge at v where v is
    within LABEL_EDGE of the axis' low or high end (a centred label there would cross the edge
    onto the tick labels), else centred."""
    f = (v - float(axis[0])) / (float(axis[-1] - axis[0]) or 1.0)
    side = low if f < LABEL_EDGE else high if f > 1 - LABEL_EDGE else None
    return {f"{name}anchor": side} if side else {}


TRUNCATION_WORDS = ("truncation-sensitive: with two more branches c<sub>cr</sub> changes by > 1 % "
                    "or the kind or mode changes")


def _truncation_traces(s: Surface, x, y) -> list:
    """The shade over the truncation-sensitive cells and its legend entry (trace group
    'truncation', hidden: the page's toggle shows them); where the surface has no truncation
    check, only a legend entry that says so."""
    group = dict(meta={"group": "truncation"}, visible=False)
    if s.truncation_sensitive is None:
        return [dict(_legend_square("no truncation check on this surface (computed on demand)", "#ffffff"),
                     **group)]
    mask = np.asarray(s.truncation_sensitive, bool)
    share = 100.0 * mask.mean()  # of every node of the map, as the README's table
    return [dict(type="heatmap", x=x, y=y, z=typed(np.where(mask, 1.0, np.nan)), hoverongaps=False,
                 colorscale=[[0, TRUNCATION_COLOUR], [1, TRUNCATION_COLOUR]], showscale=False,
                 name="truncation-sensitive", showlegend=False, hoverinfo="skip", **group),
            dict(_legend_square(f"truncation-sensitive ({share:.1f} % of the map):<br>with two more branches "
                                "c<sub>cr</sub> changes<br>by > 1 % or the kind or mode changes", TRUNCATION_COLOUR, 2),
                 **group)]  # on three lines: whole at a phone's width


def frequency_map(s: Surface, edges, title: str = "") -> dict:
    """Omega_cr(gamma, u_e) of flutter coloured by frequency (log scale), the other kinds in their
    colours, band boundaries and Pi_j labels.  edges: Omega_0 < Omega_1 < ... (band j =
    (Omega_{j-1}, Omega_j]).  Hover: gamma, u_e, c_cr, Omega_cr, band and mode."""
    flutter = s.kind == "flutter"
    with np.errstate(divide="ignore", invalid="ignore"):
        zlog = np.where(flutter & (s.omega_cr > 0), np.log10(np.where(s.omega_cr > 0, s.omega_cr, 1)), np.nan)
    custom = typed(np.dstack([s.c_cr, s.omega_cr, np.where(flutter, s.band, np.nan)]))
    point = _point_hover()
    x, y = typed(s.u_e, "f8"), typed(s.gamma, "f8")
    traces = [dict(
        type="heatmap", x=x, y=y, z=typed(zlog), customdata=custom,
        text=np.where(flutter, s.mode, "").tolist(), colorscale=scale("Omega_cr"), hoverongaps=False,
        name="flutter", zmin=0, zmax=math.log10(max(edges[-1], 10)), showlegend=False,
        colorbar=dict(title=dict(text=SYM["Omega_cr"]), tickvals=[math.log10(t) for t in FREQ_TICKS],
                      ticktext=[str(t) for t in FREQ_TICKS], len=0.8, thickness=14),
        hovertemplate=point + f"<br>{SYM['c_cr']} = %{{customdata[0]:.4g}}<br>{SYM['Omega_cr']} = "
                      "%{customdata[1]:.4g}<br>band Π<sub>%{customdata[2]}</sub>, mode k = %{text}"
                      "<br>flutter<extra></extra>")]
    present = [k for k in KIND_CODES if np.any(s.kind == k)]
    for k in present:  # each kind its colour; z = |c_cr| where there is one (hover), else 0
        mask = s.kind == k
        c = np.abs(s.c_cr)
        traces.append(dict(
            type="heatmap", x=x, y=y, z=typed(np.where(mask, np.where(np.isfinite(c), c, 0.0), np.nan)),
            colorscale=[[0, KIND_COLOURS[k]], [1, KIND_COLOURS[k]]], showscale=False, hoverongaps=False,
            name=f"kind: {k}", showlegend=False,
            hovertemplate=point + (f"<br>|{SYM['c_cr']}| = %{{z:.4g}}" if k in ("divergence",) else "")
                          + f"<br>{KIND_LABELS[k]}<extra></extra>"))
    traces += _truncation_traces(s, x, y)
    bx, by = band_segments(s)
    traces.append(dict(type="scatter", x=bx, y=by, mode="lines", name="band boundary Π<sub>j</sub> | "
                       "Π<sub>j+1</sub>", hoverinfo="skip", line=dict(color="white", width=2),
                       showlegend=True, legendrank=1))
    for n, k in enumerate(present):
        traces.append(_legend_square(KIND_LABELS[k], KIND_COLOURS[k], 10 + n))
    annotations = []
    for j, x, y in band_labels(s):  # no hover text: a label never takes the click from the map
        annotations.append(dict(x=x, y=y, text=f"Π<sub>{j}</sub>", showarrow=False,
                                font=dict(color="white", size=13), bgcolor="rgba(0,0,0,0.35)",
                                **_inward(x, s.u_e, "x", "left", "right"),
                                **_inward(y, s.gamma, "y", "bottom", "top")))
    layout = dict(
        template=TEMPLATE, title=dict(TITLE_2, text=title or f"Critical frequency {SYM['Omega_cr']}(γ, {SYM['u_e']})"),
        **_map_axes(s), legend=dict(BOTTOM_LEGEND),
        margin=dict(MARGIN_2, l=MAP_MARGIN_L, b=100), annotations=annotations, uirevision="frequency", clickmode="event",
        meta={"marker": "map"})
    return {"data": traces, "layout": layout}


def _zmax(s: Surface) -> float:
    finite = np.abs(s.c_cr[np.isfinite(s.c_cr)])
    return float(finite.max()) if finite.size else 1.0


SURFACE_NODES = 45  #: the 3D surface shows at most this many nodes along each axis (every k-th)
GAIN_TICKS = [m * 10.0 ** e for e in range(-6, 6) for m in (1, 3)]  #: colour-bar ticks of |c_cr|


def _gain_tick(v: float) -> str:
    return f"{v:g}" if 1e-3 <= v < 1e4 else f"{v:.0e}".replace("e-0", "e-").replace("e+0", "e")


def _log_gain(s: Surface):
    """(|c_cr|, where it is on the log scale (finite, > 0), log10 |c_cr| there else NaN)."""
    c = np.abs(np.asarray(s.c_cr, float))
    on_scale = np.isfinite(c) & (c > 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        zlog = np.where(on_scale, np.log10(np.where(on_scale, c, 1.0)), np.nan)
    return c, on_scale, zlog


def _gain_scale(s: Surface) -> dict:
    """The log colour scale of |c_cr| shared by the map and the 3D surface: colorscale, cmin and
    cmax (whole decades around log10 |c_cr|) and its colour bar (ticks at 1 and 3 per decade)."""
    _, on_scale, zlog = _log_gain(s)
    lo = float(np.floor(np.nanmin(zlog))) if on_scale.any() else -1.0
    hi = float(np.ceil(np.nanmax(zlog))) if on_scale.any() else 1.0
    hi = hi if hi > lo else lo + 1.0
    ticks = [t for t in GAIN_TICKS if lo - 1e-9 <= math.log10(t) <= hi + 1e-9]
    return dict(colorscale=scale("abs_c_cr"), cmin=lo, cmax=hi, colorbar=dict(
        title=dict(text=SYM["abs_c_cr"]), tickvals=[math.log10(t) for t in ticks],
        ticktext=[_gain_tick(t) for t in ticks]))


#: a map's left margin: its gamma axis' tick labels (0.2 ... 0.8: one digit after the point at the
#: maps' fixed heights) and title at the template's fonts, as automargin made it (measured in
#: Chromium); the map's gamma axis takes it without automargin, whose measuring of every tick
#: label (a forced layout of the page each) is much of the time Plotly takes to draw a map.  The
#: u_e axis keeps automargin: the legend below it and its title share the bottom margin
MAP_MARGIN_L = 53


def _map_axes(s: Surface) -> dict:
    """The u_e and gamma axes of a map of the surface (titles of app.style, the grid's ranges),
    the gamma axis without automargin (the map's left margin is MAP_MARGIN_L)."""
    return dict(xaxis=dict(title=dict(text=AXIS_TITLES["u_e"]), range=[float(s.u_e[0]), float(s.u_e[-1])]),
                yaxis=dict(title=dict(text=AXIS_TITLES["gamma"]), range=[float(s.gamma[0]), float(s.gamma[-1])],
                           automargin=False))


def stability_map(s: Surface, title: str = "") -> dict:
    """|c_cr|(gamma, u_e) as a map on every node, on the frequency map's axes: a positive |c_cr|
    coloured on a log scale (it spans orders of magnitude), c_cr = 0 and the kinds without a
    c_cr in the frequency map's kind colours.  Hover: gamma, u_e, |c_cr| and the kind.  The
    selected point is drawn over it by the browser (layout.meta.marker, as on the frequency map)."""
    c, on_scale, zlog = _log_gain(s)
    point = _point_hover()
    x, y = typed(s.u_e, "f8"), typed(s.gamma, "f8")
    traces = []
    for k in ("flutter", "divergence"):  # a positive |c_cr|: on the shared log scale (coloraxis)
        mask = on_scale & (s.kind == k)
        if mask.any():
            traces.append(dict(
                type="heatmap", x=x, y=y, z=typed(np.where(mask, zlog, np.nan)),
                customdata=typed(np.where(mask, c, np.nan)), coloraxis="coloraxis", hoverongaps=False,
                name=f"|c_cr|: {k}", showlegend=False,
                hovertemplate=point + f"<br>|{SYM['c_cr']}| = %{{customdata:.4g}}<br>{KIND_LABELS[k]}<extra></extra>"))
    off = ~on_scale
    present = [k for k in KIND_CODES if np.any(off & (s.kind == k))]
    for n, k in enumerate(present):  # c_cr = 0 or none: the kind's colour, as on the frequency map
        mask = off & (s.kind == k)
        words = KIND_LABELS[k] + (f", |{SYM['c_cr']}| = 0" if k in ("divergence", "unstable_without_feedback") else "")
        traces.append(dict(
            type="heatmap", x=x, y=y, z=typed(np.where(mask, 0.0, np.nan)),
            colorscale=[[0, KIND_COLOURS[k]], [1, KIND_COLOURS[k]]], showscale=False, hoverongaps=False,
            name=f"kind: {k}", showlegend=False, hovertemplate=point + f"<br>{words}<extra></extra>"))
        traces.append(_legend_square(words, KIND_COLOURS[k], 10 + n))
    layout = dict(
        template=TEMPLATE, title=dict(TITLE_2, text=title or f"Critical gain |{SYM['c_cr']}|(γ, {SYM['u_e']})"),
        **_map_axes(s), legend=dict(BOTTOM_LEGEND),
        margin=dict(MARGIN_2, l=MAP_MARGIN_L, b=100), uirevision="stability-map", clickmode="event",
        coloraxis=dict(_gain_scale(s), colorbar=dict(_gain_scale(s)["colorbar"], len=0.8)),
        meta={"marker": "map"})
    return {"data": traces, "layout": layout}


def stability_surface(s: Surface, title: str = "") -> dict:
    """|c_cr|(gamma, u_e) as a 3D surface on every k-th node of the grid (an overview: the map
    has every node; at most SURFACE_NODES a side, so that a software renderer redraws it fast),
    coloured on the map's log scale (_gain_scale); the selected point is a pin (trace 0) from
    the floor to the top of the surface's range (layout.meta.zmax), which the browser moves.
    Its axes are titled in Unicode (a WebGL scene draws no HTML subscripts)."""
    zmax = _zmax(s)
    gi = np.unique(np.r_[np.arange(0, len(s.gamma), -(-len(s.gamma) // SURFACE_NODES)), len(s.gamma) - 1])
    uj = np.unique(np.r_[np.arange(0, len(s.u_e), -(-len(s.u_e) // SURFACE_NODES)), len(s.u_e) - 1])
    _, _, zlog = _log_gain(s)
    gain = _gain_scale(s)
    traces = [
        dict(type="scatter3d", x=[], y=[], z=[], mode="lines+markers", name="selected point",
             showlegend=False, line=dict(color="#ff7f0e", width=6), marker=dict(size=[0, 6], color="#ff7f0e"),
             hovertemplate=f"selected<br>γ = %{{y:.3g}}<br>{SYM['u_e']} = %{{x:.3g}}<extra></extra>"),
        dict(type="surface", x=typed(s.u_e[uj], "f8"), y=typed(s.gamma[gi], "f8"),
             z=typed(np.abs(s.c_cr[np.ix_(gi, uj)])), surfacecolor=typed(zlog[np.ix_(gi, uj)]),
             colorscale=gain["colorscale"], cmin=gain["cmin"], cmax=gain["cmax"],
             colorbar=dict(gain["colorbar"], len=0.7),
             hovertemplate=f"γ = %{{y:.3g}}<br>{SYM['u_e']} = %{{x:.3g}}<br>|{SYM['c_cr']}| = %{{z:.4g}}"
                           "<extra></extra>")]
    axis = lambda name: dict(title=dict(text=SURFACE_TITLES[name]))  # noqa: E731
    layout = dict(
        template=TEMPLATE, title=dict(TITLE_2, text=title or f"Critical gain |{SYM['c_cr']}|(γ, {SYM['u_e']})"),
        scene=dict(xaxis=axis("u_e"), yaxis=axis("gamma"), zaxis=axis("abs_c_cr"),
                   camera=dict(eye=dict(x=1.6, y=-1.6, z=0.9), center=dict(x=0.05, y=0, z=-0.12)),
                   aspectmode="manual", aspectratio=dict(x=1.2, y=1.0, z=0.65)),
        margin=dict(MARGIN_2), uirevision="stability", meta={"zmax": zmax})
    return {"data": traces, "layout": layout}


#: the 3D surface's axis titles (Unicode: see stability_surface)
SURFACE_TITLES = {"u_e": f"{SYMBOLS_TEXT['u_e']} (flow speed)", "gamma": "γ (sensor position)",
                  "abs_c_cr": f"{SYMBOLS_TEXT['abs_c_cr']} (critical gain)"}


#: the efficiencies the propulsion panel offers: (field, thrust field, subplot title, symbol)
#: (the subplot titles on two lines: a panel is about 150 px wide on a phone)
EFFICIENCIES = {"eta": ("eta", None, "Froude efficiency η<br>(the study's)", "η"),
                "eta_te": ("eta_te", "thrust_te", "trailing-edge<br>efficiency η<sub>te</sub>", "η<sub>te</sub>")}
EFFICIENCY_WORDS = {
    "eta": "η = F U / P, the study's Froude efficiency: its thrust F counts a joint term U²|f′(0)|²/4 "
           "that no power term matches, so η exceeds 1 in large regions (in purple on the map).",
    "eta_te": "ηₜₑ = Fₜₑ U / Pₜₑ, the trailing-edge efficiency of elongated-body theory (thrust and power "
              "both at the free end): Pₜₑ − Fₜₑ U = (U/4)|iΩf(1) + U f′(1)|² ≥ 0, so ηₜₑ ≤ 1 wherever "
              "the trailing-edge thrust Fₜₑ > 0."}


def _efficiency_traces(s: Surface, which: str, hover: str) -> list:
    """The heatmaps of one efficiency (group `which`): inside [0, 1] on the scale, above 1 and
    negative thrust in their own colours; visible only for the study's eta (the page switches)."""
    field, thrust_field, _, sym = EFFICIENCIES[which]
    eta = np.asarray(getattr(s, field), float)
    thrust = s.positive_thrust if thrust_field is None else np.asarray(getattr(s, thrust_field), float) > 0
    drag = np.isfinite(eta) & ~thrust
    above = np.isfinite(eta) & thrust & (eta > 1)
    inside = np.isfinite(eta) & ~drag & ~above
    x, y = typed(s.u_e, "f8"), typed(s.gamma, "f8")
    group = dict(meta={"group": which}, visible=which == "eta")
    traces = [dict(type="heatmap", x=x, y=y, z=typed(np.where(inside, eta, np.nan)), colorscale=scale("eta"),
                   zmin=0, zmax=1, hoverongaps=False, name=sym, xaxis="x", yaxis="y",
                   colorbar=dict(H_COLORBAR, title=dict(text=sym, side="top"), x=0.0, xanchor="left"),
                   hovertemplate=hover + sym + " = %{z:.4g}<extra></extra>", **group)]
    labels = dict(ETA_LABELS) if thrust_field is None else \
        dict(ETA_LABELS, negative_thrust="thrust F<sub>te</sub> ≤ 0 (none at the free end)")
    for what, mask in (("eta_above_1", above), ("negative_thrust", drag)):
        if mask.any():
            name = what if which == "eta" else f"{which}_{what}"
            traces.append(dict(
                type="heatmap", x=x, y=y, z=typed(np.where(mask, eta, np.nan)),
                colorscale=[[0, ETA_COLOURS[what]], [1, ETA_COLOURS[what]]], showscale=False,
                hoverongaps=False, name=name, xaxis="x", yaxis="y", showlegend=False,
                hovertemplate=hover + sym + " = %{z:.4g}<br>" + labels[what] + "<extra></extra>", **group))
            traces.append(dict(_legend_square(labels[what], ETA_COLOURS[what]), **group))
    return traces


def propulsion_maps(s: Surface) -> dict:
    """Maps of an efficiency and PSF at the onset of flutter: the study's eta (shown) and the
    trailing-edge eta_te (trace group 'eta_te', hidden: the page switches, layout.meta.titles
    gives each its subplot title).  An efficiency in [0, 1] is coloured on its scale; above 1
    and negative thrust are marked in their own colours, never clipped into the scale."""
    fig = make_subplots(rows=1, cols=2, subplot_titles=(EFFICIENCIES["eta"][2], "phase smoothness<br>PSF"),
                        horizontal_spacing=0.16)
    layout = subplot_titles(fig.to_plotly_json()["layout"])
    hover = f"γ = %{{y:.3g}}<br>{SYM['u_e']} = %{{x:.3g}}<br>"
    traces = _efficiency_traces(s, "eta", hover)
    titles = {"eta": EFFICIENCIES["eta"][2]}
    if s.eta_te is not None and s.thrust_te is not None:
        traces += _efficiency_traces(s, "eta_te", hover)
        titles["eta_te"] = EFFICIENCIES["eta_te"][2]
    else:
        titles["eta_te"] = "η<sub>te</sub>: not in this surface<br>(an atlas of format version 1)"
    x, y = typed(s.u_e, "f8"), typed(s.gamma, "f8")
    traces.append(dict(type="heatmap", x=x, y=y, z=typed(s.psf), colorscale=scale("psf"), zmin=0, zmax=1,
                       hoverongaps=False, name="PSF", xaxis="x2", yaxis="y2",
                       colorbar=dict(H_COLORBAR, title=dict(text="PSF", side="top"), x=1.0, xanchor="right"),
                       hovertemplate=hover + "PSF = %{z:.4g}<extra></extra>"))
    for ax in ("xaxis", "xaxis2"):
        layout[ax].update(_map_axes(s)["xaxis"])
    for ax in ("yaxis", "yaxis2"):
        layout[ax].update(_map_axes(s)["yaxis"])
    layout["yaxis2"]["title"] = dict(text="γ")  # its meaning is on the left panel's (room on a phone)
    layout.update(template=TEMPLATE, margin=dict(MARGIN_2, l=MAP_MARGIN_L, b=140), uirevision="propulsion", plot_bgcolor="#f4f4f4",
                  legend=dict(BOTTOM_LEGEND, x=0.5, xanchor="center"),
                  meta={"marker": "propulsion", "titles": titles}, clickmode="event")
    return {"data": traces, "layout": layout}


def _end(s: Surface) -> tuple[float, float, float]:
    """(mu, j, phi) of a surface's end body."""
    return tuple(float(getattr(s.result, n)) for n in END_NAMES)


def _map(s: Surface) -> dict:
    """The frequency map of a surface, titled with its mechanism, beta and end body."""
    return frequency_map(s, band_edges(s.bc, data_end_body(_end(s))),
                         f"Critical frequency {SYM['Omega_cr']}(γ, {SYM['u_e']}):<br>"
                         f"{s.key}{beta_text(s.beta)}{end_text(_end(s))}")


def _stability(s: Surface) -> dict:
    """The stability figure of a surface: the |c_cr| map, carrying the 3D surface under
    'surface3d' (the page shows one of them, its toggle decides; assets/flutter.js)."""
    title = f"Critical gain |{SYM['c_cr']}|(γ, {SYM['u_e']}):<br>{s.key}{beta_text(s.beta)}{end_text(_end(s))}"
    return {**stability_map(s, title), "surface3d": stability_surface(s, title)}


def _figures(ctx, s: Surface) -> tuple[dict, dict, dict]:
    """The three figures of a surface, built once per surface object (per app); an end body's
    frequency map carries the study's beam's critical curve (app.endbody.with_study)."""
    from .endbody import with_study  # (app.endbody draws on this module's figures)

    def build():
        return (s, (with_study(ctx, s, _map(s)), _stability(s), propulsion_maps(s)))
    name = ("surface", s.key, s.beta, *_end(s))
    got = ctx.figures.get(name)
    if got is None or got[0] is not s:
        got = build()
        ctx.figures[name] = got
    return got[1]


def _with_pin(figs, sel, zmax) -> tuple:
    """The figures with the 3D surface's pin at the selection (shallow copies)."""
    fmap, stab, prop = figs
    if sel is None:
        return figs
    surf = stab["surface3d"]
    data = list(surf["data"])
    data[0] = {**data[0], "x": [sel.u_e, sel.u_e], "y": [sel.gamma, sel.gamma], "z": [0.0, zmax]}
    return fmap, {**stab, "surface3d": {**surf, "data": data}}, prop


def _placeholders(text):
    return placeholder(text), placeholder(text), placeholder(text)


def _status(atlas_msg, text):
    return [html.Div(text)] + ([html.Div(atlas_msg, className="warn")] if atlas_msg else [])


def prewarm(ctx) -> int:
    """Build the figures of every atlas surface now, so that no request pays for it."""
    atlas, _ = ctx.data.atlas()
    for key, r in (atlas or {}).items():
        s, _ = ctx.data.surface(key, r.beta)
        if s is not None:
            _figures(ctx, s)
    return len(atlas or {})


def cache_name(key, beta, end=(0.0, 0.0, 0.0)) -> str:
    """The name of a surface in the page's cache of figures (app.common.surface_name)."""
    return surface_name(key, beta, end)


def _token_end(token: dict) -> tuple:
    """(mu, j, phi) of a surface key or request (0 where it has none: the study's free end)."""
    return tuple(token.get(n, 0.0) for n in END_NAMES)


def surfaces_view(ctx, surface_key, selection, cached=None) -> tuple:
    """(freq-map, stability, propulsion figures, status, surface-request); nothing when the page
    has the figures of this surface already (cached: the names it holds, see cache_name)."""
    if not isinstance(surface_key, dict):
        raise PreventUpdate
    sel = selection_of(selection)
    key, beta, end = surface_key.get("key"), surface_key.get("beta"), _token_end(surface_key)
    if sel is None or key != sel.key or beta != sel.beta or end != sel.end:
        raise PreventUpdate  # a stale or forged key: the selection decides
    if isinstance(cached, list) and cache_name(key, beta, end) in cached:
        raise PreventUpdate  # the browser shows its copy
    data = ctx.data
    _, atlas_msg = data.atlas()
    try:
        s, source = data.surface(key, beta, end)
    except Exception:  # noqa: BLE001 - reported, never a traceback on the page
        log.exception("surface %s %s", key, beta)
        s, source = None, ""
    if s is not None:
        status = "surfaces from the precomputed atlas" if source == "atlas" else _computed(beta, end)
        return (*_with_pin(_figures(ctx, s), sel, _zmax(s)), _status(atlas_msg, status), no_update)
    why = (f"the atlas has no end body{end_text(end)}: computing the surfaces of {key} with it"
           if any(end) else atlas_msg if atlas_msg and beta == solver.BETA_REF
           else f"β = {beta:g} is not the atlas' β: computing the surfaces")
    if data.discarded(*data.surface_memo(key, beta, end)):
        why += "; the stored surfaces were damaged and have been discarded"
    return (*_placeholders("computing the surfaces…"), _status(atlas_msg, why),
            {"key": key, "beta": beta, **dict(zip(END_NAMES, end)), "t": time.time()})


def _computed(beta, end=(0.0, 0.0, 0.0)) -> str:
    return f"surfaces computed at the atlas' resolution (β = {beta:g}{end_text(end)})"


def surfaces_job_view(ctx, set_progress, request, selection) -> tuple:
    """(figures..., status) of the surfaces computed in the background at full resolution.

    set_progress((done, total, surface-data)) while it runs: the frequency map of the u_e
    columns done so far, after the first block and then at most every app.data.STREAM_S seconds
    (not kept in the page's cache).
    A part carries the map only: the 3D surface and the propulsion maps come with the whole
    (drawing the WebGL surface of every part kept a software-rendered page busy for seconds,
    so that no part was drawn before the end)."""
    if not isinstance(request, dict):
        raise PreventUpdate
    sel = selection_of(selection)
    key, beta, end = request.get("key"), request.get("beta"), _token_end(request)
    if sel is None or key != sel.key or beta != sel.beta or end != sel.end:
        raise PreventUpdate
    jobs.started(ctx, "surface", request)
    count = {"done": "0", "total": "1"}

    def progress(done, total):
        count.update(done=str(done), total=str(total))

    def partial(s):
        text = f"computing the surfaces at the atlas' resolution: {count['done']} of {count['total']} uₑ columns"
        set_progress((count["done"], count["total"], _data(request, (_map(s), None, None), text, final=False)))

    try:
        s = ctx.data.compute_surface(key, beta, progress=progress, partial=partial, end=end)
    except Exception as exc:  # noqa: BLE001
        log.exception("compute surface %s %s", key, beta)
        text = f"the surfaces could not be computed: {exc}"
        return (*_placeholders(text), text)
    _, atlas_msg = ctx.data.atlas()
    return (*_with_pin(_figures(ctx, s), sel, _zmax(s)),
            _status(atlas_msg, jobs.retried(request, _computed(beta, end))))


def click_point(click) -> tuple[float, float] | None:
    """(gamma, u_e) of a click on a surface map, or None if the payload is not one."""
    try:
        p = click["points"][0]
        x, y = p["x"], p["y"]
    except (TypeError, KeyError, IndexError):
        return None
    if isinstance(x, bool) or isinstance(y, bool) or not isinstance(x, (int, float)) \
            or not isinstance(y, (int, float)) or not (math.isfinite(x) and math.isfinite(y)):
        return None
    return float(y), float(x)


def map_click_view(click, current, message=None) -> tuple:
    """The selection's outputs (app.common.selection_outputs) for a click on a map: the point
    (gamma, u_e) of the cell clicked, on the sliders' steps (the atlas grid)."""
    cur = selection_of(current)
    if cur is None:
        raise PreventUpdate
    pt = click_point(click)
    g0, g1 = solver.gamma_domain(cur.sensing)
    u0, u1 = solver.u_e_domain(cur.actuation)
    if pt is None or not (g0 - 0.05 <= pt[0] <= g1 + 0.05 and u0 - 0.5 <= pt[1] <= u1 + 0.5):
        return selection_answer(None, ["could not read the clicked point; the selection is unchanged"], cur, message)
    sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign, pt[0], pt[1], cur.beta,
                              **end_of(cur))
    return selection_answer(replace(sel, tab=cur.tab), msgs, cur, message)


def _graph(gid, height, config=None):
    return dcc.Graph(id=gid, className="graph", style={"height": f"{height}px"},
                     figure=placeholder("loading…"), config={**GRAPH_CONFIG, **(config or {})})


def layout() -> dict:
    """The cards of this feature by name."""
    return {
        "map": html.Section([
            html.H2("Critical frequency map"), jobs.widget("surface", "the surfaces"),
            _graph("freq-map", 460),
            dcc.Checklist(id="truncation-shade", value=[], inline=True, className="view-option",
                          options=[{"label": " shade the truncation-sensitive regions", "value": "on"}]),
            html.Div("click the map to select (γ, uₑ); shaded (when ticked): " + TRUNCATION_WORDS.replace(
                "c<sub>cr</sub>", "c_cr") + " (K + 2, see the README)", className="hint"),
            html.Div(id="surface-status", className="status")], className="card area-map"),
        "stability": html.Section([
            html.H2(["Critical gain |c", html.Sub("cr"), "|"]),
            dcc.RadioItems(id="stability-view", value="map", inline=True, className="view-option",
                           options=[{"label": " map (log scale)", "value": "map"},
                                    {"label": " 3D surface", "value": "surface"}]),
            _graph("stability", 430, {"plotGlPixelRatio": 1})], className="card area-stability"),
        "propulsion": html.Section([
            html.H2("Propulsion at the onset of flutter"),
            dcc.RadioItems(id="propulsion-eta", value="eta", inline=True, className="view-option",
                           options=[{"label": " η (the study's)", "value": "eta"},
                                    {"label": " ηₜₑ (trailing edge)", "value": "eta_te"}]),
            html.Div([html.Div(EFFICIENCY_WORDS[k]) for k in EFFICIENCIES], id="propulsion-eta-words",
                     className="hint"),
            _graph("propulsion", 410)], className="card area-propulsion"),
    }


def ready(ctx, sel) -> bool:
    """Whether the result of this feature's background run for the selection is there."""
    return ctx.data.surface(sel.key, sel.beta, sel.end)[0] is not None


def _data(surface_key, figs, status, final: bool) -> dict:
    """The surface-data store: a surface's figures for the page (and its cache, when final);
    None for a figure a part does not carry (the page leaves it as it is)."""
    return {"name": cache_name(surface_key.get("key"), surface_key.get("beta"), _token_end(surface_key)),
            "figures": list(figs),
            "status": _text(status), "final": final}


def _text(status) -> str:
    if isinstance(status, list):
        return "; ".join(str(getattr(d, "children", d)) for d in status)
    return str(status)


def register(app, ctx) -> None:
    @app.callback(*selection_outputs(), Input("freq-map", "clickData"), Input("stability", "clickData"),
                  Input("propulsion", "clickData"), State("selection", "data"), State("message", "children"),
                  prevent_initial_call=True)
    def map_click(freq_click, stability_click, propulsion_click, current, message):
        click = {"freq-map": freq_click, "stability": stability_click,
                 "propulsion": propulsion_click}.get(triggered_id())
        return map_click_view(click, current, message)

    # asked by the page only for a surface it has no copy of (assets/flutter.js)
    app.clientside_callback(ClientsideFunction("flutter", "surfaceAsk"), Output("surface-ask", "data"),
                            Input("surface-key", "data"), prevent_initial_call=True)

    @app.callback(Output("surface-data", "data"), Output("surface-status", "children"),
                  Output("surface-request", "data"),
                  Input("surface-ask", "data"), State("selection", "data"), State("surface-cached", "data"),
                  prevent_initial_call=True)
    def surfaces(surface_key, selection, cached):
        *figs, status, request = surfaces_view(ctx, surface_key, selection, cached)
        return _data(surface_key, figs, status, request is no_update), status, request

    @app.callback(Output("surface-data", "data", allow_duplicate=True),
                  Output("surface-status", "children", allow_duplicate=True),
                  Input("surface-request", "data"), State("selection", "data"),
                  prevent_initial_call=True,
                  **jobs.background("surface", interval=300, stream=Output("surface-data", "data")))
    def surfaces_job(set_progress, request, selection):
        *figs, status = surfaces_job_view(ctx, set_progress, request, selection)
        return _data(request, figs, status, not isinstance(status, str)), status

    # the figures of every surface seen are kept in the page: showing one again sends nothing
    app.clientside_callback(ClientsideFunction("flutter", "surfaces"),
                            Output("freq-map", "figure"), Output("stability", "figure"),
                            Output("propulsion", "figure"), Output("surface-cached", "data"),
                            Output("surface-status", "children", allow_duplicate=True),
                            Input("surface-key", "data"), Input("surface-data", "data"),
                            Input("propulsion-eta", "value"), Input("truncation-shade", "value"),
                            Input("stability-view", "value"),
                            State("surface-cached", "data"), State("selection", "data"),
                            prevent_initial_call="initial_duplicate")

    # the selected point over the maps and, while the 3D surface is shown, its pin: moved in the
    # browser (assets/flutter.js)
    app.clientside_callback(ClientsideFunction("flutter", "markers"), Output("marker-sink", "data"),
                            Input("selection", "data"), Input("freq-map", "figure"),
                            Input("propulsion", "figure"), Input("stability", "figure"),
                            Input("gamma", "drag_value"), Input("u_e", "drag_value"))


    jobs.register_watch(app, ctx, "surface", Output("surface-status", "children", allow_duplicate=True),
                        ready, lambda text: html.Div(text, className="warn"))
