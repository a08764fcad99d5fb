"""The selected point: its critical values, the Argand diagram in c, the eigenpair inspector, pin.

The loci at a point are read from the memo or computed by a background run.  The Argand
diagram is sent when the point changes; picking another eigenvalue on it only moves the
"inspected" ring (a layout shape, patched: plotly.js then redraws the shapes only, not the
loci) and redraws the inspector.  Each branch k keeps one
colour (app.figures.branch_colour) on every segment, here and in the loci in u_e.
"""
from __future__ import annotations

import functools
import logging
import math
import re
import time
from dataclasses import replace

import numpy as np
from dash import ClientsideFunction, Input, Output, Patch, State, dcc, html, no_update
from dash.exceptions import PreventUpdate
from plotly.subplots import make_subplots

import solver

from . import beam, flow, jobs
from .endbody import fin_rows
from .beam3d import Wave
from .common import (beta_text, point_token, selection_of, selection_outputs, travelling_eigenpair,
                     triggered_ids)
from .figures import (GRAPH_CONFIG, MARGIN, SYM, TEMPLATE, TITLE, branch_colour, branch_rank, fmt, kind_label,
                      placeholder, subscript)
from .query import MODE_RE, Selection, end_of, from_controls, parse_pick
from .style import AXIS_TITLES, MARGIN_2, TITLE_2, subplot_titles

__all__ = ["ready", "argand", "inspector", "metrics_rows", "metrics_notes", "critical_crossing", "nearest_sample",
           "damping_text", "point_view", "metrics_preview_view", "point_job_view", "argand_marker_view", "inspector_view",
           "pin_view", "layout", "register", "PLOT_POINTS", "mode_options", "click_sample", "argand_click_view",
           "mode_choice", "PICK_CHOICE", "point_inspector_view"]

log = logging.getLogger("app")
PLOT_POINTS = 200  #: samples per curve drawn by the inspector
DPHASE_CLIP = 50.0  #: dphi/du beyond this many times its median magnitude is drawn clipped
#: PSF = min|dphi/du| / max|dphi/du| lies in [0, 1]: below this it is a rounding zero (a node or a
#: standing wave: min|dphi/du| = 0 up to round-off) and is written 0
PSF_ZERO = 1e-12


def metrics_rows(point: dict | None) -> list[tuple[str, str]]:
    """(label, value) rows of the critical point's values (from the solver or the atlas)."""
    if not point:
        return []
    thrust, thrust_te = point.get("positive_thrust"), point.get("thrust_te")
    te = None if not isinstance(thrust_te, (int, float)) or not math.isfinite(thrust_te) else thrust_te > 0
    return [
        ("kind", kind_label(point.get("kind"))),
        ("c_cr", fmt(point.get("c_cr"))),
        ("Ω_cr", fmt(point.get("omega_cr"))),
        ("band", "—" if point.get("band") is None else f"Π{subscript(point['band'])}"),
        ("mode", point.get("mode") or "—"),
        ("thrust", "—" if thrust is None else ("positive" if thrust else "negative (drag)")),
        ("η", fmt(point.get("eta"))),
        ("thrust_te", "—" if te is None else ("positive" if te else "negative (none at the free end)")),
        ("η_te", fmt(point.get("eta_te"))),
        ("k̄", fmt(point.get("k_bar"))),
        ("PSF", fmt(point.get("psf"), zero=PSF_ZERO)),
        ("wave speed Ω/k̄", fmt(point.get("wave_speed"))),
        ("η*", fmt(point.get("eta_star"))),
        *fin_rows(point),
        ("source", {"atlas": "precomputed atlas", "solver": "computed"}.get(point.get("source"), "—")),
    ]


def metrics_notes(point: dict | None) -> list[str]:
    """Why a value a researcher will doubt is what the formula gives (eta > 1, thrust < 0, no eta*)."""
    if not point or point.get("kind") != "flutter":
        return []
    notes = []
    eta, thrust = point.get("eta"), point.get("positive_thrust")
    if thrust is False:
        notes.append("Thrust < 0: the wave pushes the fluid forward (drag), so η = F U / P is negative.")
    elif isinstance(eta, (int, float)) and math.isfinite(eta) and eta > 1:
        notes.append(f"η = {eta:.3g} > 1: the thrust term U²|f′(0)|² at the joint is not matched by a "
                     "power term there (docs/model.md §6); it is reported as the formula gives it; ηₜₑ, "
                     "with thrust and power both at the free end, is bounded by 1 where its thrust is > 0 "
                     "(see the README, Notes on the numbers).")
    if point.get("eta_star") is None:
        notes.append("η* is empty: the single-wave estimate needs positive thrust and a travelling wave "
                     "(k̄ ≠ 0)." if thrust is not False else
                     "η* is empty: the single-wave estimate is defined only with positive thrust.")
    return notes


def critical_crossing(point: dict | None):
    """The crossing of a point's loci that is its critical point (nearest c to c_cr), or None."""
    if not point or not point.get("crossings"):
        return None
    c_cr = (point.get("critical") or {}).get("c_cr")
    if c_cr is None:
        return None
    bad = [x for x in point["crossings"] if x["destabilising"]] or point["crossings"]
    best = min(bad, key=lambda x: abs(x["c"] - c_cr))
    return best if abs(best["c"] - c_cr) <= 1e-6 * max(1.0, abs(c_cr)) else None


def nearest_sample(point: dict, mode: str | None, c: float | None):
    """(omega, c, mode) of the loci sample picked by (mode, c); the crossing for mode None.

    For a branch without c, the sample nearest c_cr (or the end of the locus).  Returns
    None when the branch is not among the loci.
    """
    crit = point.get("critical") or {}
    if mode is None:
        x = critical_crossing(point)
        if x is None:
            return None
        return complex(*x["omega"]), x["c"], x["mode"]
    target = c if c is not None else crit.get("c_cr")
    best = None
    for lc in point.get("loci", []):
        if lc["mode"] != mode or not lc["c"]:
            continue
        v = np.asarray(lc["c"])
        k = int(np.argmin(np.abs(v - target))) if target is not None else len(v) - 1
        d = abs(v[k] - target) if target is not None else 0.0
        score = (d, lc["on_axis"])  # off-axis samples first on ties
        if best is None or score < best[0]:
            best = (score, complex(*lc["omega"][k]), float(v[k]))
    if best is None:
        return None
    return best[1], best[2], mode


def _zoom(points, crossing) -> list[float]:
    """A Re(omega) range showing the start of the lowest branches and the crossing."""
    starts = sorted(p for p in points if p >= 0)
    x = max([*starts[:3], 10.0])
    if crossing is not None:
        x = max(x, 1.4 * crossing["omega"][0])
    return [-0.05 * x, 1.1 * x]


def _whole_loci(loci, xr) -> list[float]:
    """The Re(omega) range xr widened to the right to the whole of every locus that enters it (a
    locus ran out of the view at its edge: case 5's branch 2), to at most ZOOM_GROWTH times its width."""
    inside = [lc for lc in loci if any(xr[0] <= w[0] <= xr[1] for w in lc["omega"])]
    far = max([w[0] for lc in inside for w in lc["omega"]], default=xr[1])
    width = xr[1] - xr[0]
    return [xr[0], min(max(xr[1], far + 0.05 * width), xr[0] + ZOOM_GROWTH * width)]


ZOOM_GROWTH = 3.0
INSPECTED = 2  #: the index of the inspected ring among the Argand diagram's layout shapes


def _inspected(selected) -> dict:
    """The ring around the inspected eigenvalue: a layout shape of 20 px at omega (hidden when
    there is none), so that moving it redraws the shapes only (Plotly's arraydraw), not the loci."""
    w = selected[0] if selected is not None else 0j
    return dict(type="circle", name="inspected", xref="x", yref="y", xsizemode="pixel",
                ysizemode="pixel", xanchor=w.real, yanchor=w.imag, x0=-10, x1=10, y0=-10, y1=10,
                line=dict(color="#ff7f0e", width=3), visible=selected is not None)


#: the Argand diagram's plot area at its smallest (the page at 390 px: about 190 x 300 px; less
#: here, so that the labels placed for it are apart at every width) and a label's size in px
LABEL_AREA = (170.0, 260.0)
LABEL_H, LABEL_CHAR, LABEL_GAP = 16.0, 7.5, 8.0


def _label_width(text: str) -> float:
    """A label's width in px (12 px font), over-estimated: HTML tags and sub/superscripts left out."""
    plain = re.sub(r"<[^>]+>", "", text)
    return LABEL_CHAR * len(plain) + 4.0


def place_labels(points, xr, yr, markers=()) -> list[dict]:
    """Annotations labelling points [(x, y, text, colour)] of a plot with ranges xr, yr: each
    beside its point (on the side with more room, else the other, else centred above or below
    it), nudged up or down until it meets no label placed before it and stays inside the plot
    area.  Placed for the smallest plot area (LABEL_AREA): the plot's height is the same at every
    width and its width only grows, and a label keeps its offset in px from its point, so the x
    gap between the labels of two points grows with the width when their order is the points'
    (labels apart there are apart at every width; labels in the other order could meet as the
    plot widens, and are kept apart in height).  markers [(x, y, size px)]: the plot's markers,
    which no label covers (by the same rule).  Points outside the ranges get no label, nor a label
    with no room left."""
    (w_px, h_px), dx, dy = LABEL_AREA, (xr[1] - xr[0]) or 1.0, (yr[1] - yr[0]) or 1.0
    lo, hi = LABEL_H / 2 + 2, h_px - LABEL_H / 2 - 2  # a label's centre stays this far inside (px)
    # placed: (point's x px, box x0, x1, centre y, half height) at the smallest size: labels and markers
    placed, out = [], []
    for x, y, size in markers:
        mx, my = (x - xr[0]) / dx * w_px, (y - yr[0]) / dy * h_px
        placed.append((mx, mx - size / 2, mx + size / 2, my, size / 2))
    for x, y, text, colour in points:
        fx, fy = (x - xr[0]) / dx, (y - yr[0]) / dy
        if not (0.0 <= fx <= 1.0 and 0.0 <= fy <= 1.0):
            continue
        width, px, py = _label_width(text), fx * w_px, fy * h_px
        beside = {"left": (px + LABEL_GAP, px + LABEL_GAP + width, LABEL_GAP),
                  "right": (px - LABEL_GAP - width, px - LABEL_GAP, -LABEL_GAP)}
        order = ("left", "right") if fx <= 0.5 else ("right", "left")  # xanchor: the label right of the point
        rise = LABEL_H / 2 + LABEL_GAP  # a centred label's centre above or below its point
        cands = [(k, *beside[k], (py,)) for k in order] + \
            [("center", px - width / 2, px + width / 2, 0.0, (py + rise, py - rise))]
        spot = None
        for anchor, x0, x1, shift, wants in cands:
            if x0 < 0 or x1 > w_px:
                continue  # no room there at the smallest width
            # the labels it could meet: overlapping in x here, or in the other order than their points'
            others = [q for q in placed if (q[1] < x1 + 2 and x0 - 2 < q[2]) or (q[0] <= px) != (q[1] <= x0)]
            for want in wants:
                sign = 1.0 if anchor != "center" or want >= py else -1.0  # a centred label moves away from its point
                for step in range(int(h_px // 2) + 1):  # the nearest free height, in 2 px steps
                    tries = (want,) if step == 0 else \
                        ((want + 2 * step, want - 2 * step) if anchor != "center" else (want + sign * 2 * step,))
                    spot = next((cy for cy in tries if lo <= cy <= hi
                                 and all(abs(cy - q[3]) >= LABEL_H / 2 + q[4] + 2 for q in others)), None)
                    if spot is not None:
                        break
                if spot is not None:
                    break
            if spot is not None:
                break
        if spot is None:
            continue
        placed.append((px, x0, x1, spot, LABEL_H / 2))
        out.append(dict(x=x, y=yr[0] + spot / h_px * dy, xref="x", yref="y", text=text, showarrow=False,
                        xanchor=anchor, xshift=shift, yanchor="middle", font=dict(size=12, color=colour),
                        name="label"))
    return out


def argand(point: dict | None, selected=None, title: str = "") -> dict:
    """Loci of every considered branch as c goes from 0 past c_cr, in the complex omega plane.

    selected: (omega, c, mode) of the inspected sample (its ring: layout shape INSPECTED).  Each locus point carries
    customdata [c, mode] so a click names the sample; every segment of branch k has k's colour
    and the legend lists the branches in order.  A figure dict of plain traces.
    """
    if not point or "loci" not in point:
        return placeholder("no loci")
    traces = []
    seen = set()
    starts_x, starts_y, starts_txt = [], [], []
    for lc in sorted(point["loci"], key=lambda lc: branch_rank(lc["mode"])):
        mode = lc["mode"]
        rank = branch_rank(mode)
        traces.append(dict(
            # lines only: hover and click still pick the nearest sample, and a redraw of the
            # diagram costs about half of what it did with a marker at every one of ~800 samples
            type="scatter", x=[w[0] for w in lc["omega"]], y=[w[1] for w in lc["omega"]], mode="lines",
            name=f"k = {mode}", legendgroup=mode, showlegend=mode not in seen,
            legendrank=10 + 20 * rank[0] + rank[1], customdata=[[v, mode] for v in lc["c"]],
            marker=dict(color=branch_colour(mode)),
            line=dict(dash="dot" if lc["on_axis"] else "solid", width=2, color=branch_colour(mode)),
            hovertemplate="branch k = %{customdata[1]}<br>c = %{customdata[0]:.5g}"
                          "<br>ω = %{x:.5g} %{y:+.5g} i<extra></extra>"))
        seen.add(mode)
        if lc["c"] and lc["c"][0] == 0.0:
            starts_x.append(lc["omega"][0][0])
            starts_y.append(lc["omega"][0][1])
            starts_txt.append(mode)
    # the labels are annotations (place_labels, below): Plotly's text positions cannot move them apart
    traces.append(dict(type="scatter", x=starts_x, y=starts_y, mode="markers", text=starts_txt, name="c = 0",
                       hoverinfo="skip", legendrank=900,
                       marker=dict(symbol="circle-open", size=11, color="black", line=dict(width=2))))
    crossing = critical_crossing(point)
    xs = point.get("crossings", [])
    if xs:
        traces.append(dict(
            type="scatter", x=[x["omega"][0] for x in xs], y=[x["omega"][1] for x in xs], mode="markers",
            name="crossing", legendrank=901, customdata=[[x["c"], x["mode"]] for x in xs],
            marker=dict(symbol="x", size=10, color="#444"),
            hovertemplate="crossing, branch k = %{customdata[1]}<br>c = %{customdata[0]:.5g}"
                          "<br>ω = %{x:.5g}<extra></extra>"))
    res = [w[0] for lc in point["loci"] for w in lc["omega"]]
    xr = _whole_loci(point["loci"], _zoom(starts_x, crossing))
    ims = [i for lc in point["loci"] for r, i in lc["omega"] if xr[0] <= r <= xr[1]]
    lo, hi = (min(ims + [0.0]), max(ims + [1.0])) if ims else (-1.0, 1.0)
    pad = 0.08 * (hi - lo or 1.0)
    yr = [lo - pad, hi + pad]
    if crossing is not None:
        traces.append(dict(
            type="scatter", x=[crossing["omega"][0]], y=[crossing["omega"][1]], mode="markers",
            name=f"critical {SYM['c_cr']}", legendrank=902, text=[f"c<sub>cr</sub> = {crossing['c']:.4g}"],
            customdata=[[crossing["c"], crossing["mode"]]],
            marker=dict(symbol="star", size=16, color="#d62728", line=dict(width=1, color="black")),
            hovertemplate=f"critical crossing<br>{SYM['c_cr']} = %{{customdata[0]:.5g}}<br>"
                          f"{SYM['Omega_cr']} = %{{x:.5g}}<extra></extra>"))
    crit = point.get("critical", {})
    labels = ([(crossing["omega"][0], crossing["omega"][1], f"c<sub>cr</sub> = {crossing['c']:.4g}", "#d62728")]
              if crossing is not None else [])  # first: the crossing's label nearest its star
    # a mode's label in its branch's colour: nudged away from its point, it still names its locus
    labels += [(x, y, t, branch_colour(t)) for x, y, t in zip(starts_x, starts_y, starts_txt)]
    markers = [(x, y, 13.0) for x, y in zip(starts_x, starts_y)] + [(x["omega"][0], x["omega"][1], 12.0) for x in xs]
    if crossing is not None:
        markers.append((crossing["omega"][0], crossing["omega"][1], 18.0))
    layout = dict(
        template=TEMPLATE, title=dict(TITLE_2, text=title or "Argand diagram: ω as c grows from 0"),
        xaxis=dict(title=dict(text=AXIS_TITLES["re_omega"]), range=xr if res else None, zeroline=True),
        yaxis=dict(title=dict(text=AXIS_TITLES["im_omega"]), range=yr),
        margin=dict(MARGIN_2), clickmode="event",
        legend=dict(itemclick="toggleothers"), annotations=place_labels(labels, xr, yr, markers),
        shapes=[dict(type="rect", xref="paper", x0=0, x1=1, y0=lo - pad, y1=0, fillcolor="#d62728",
                     opacity=0.06, line=dict(width=0), layer="below"),
                dict(type="line", xref="paper", x0=0, x1=1, y0=0, y1=0,
                     line=dict(color="#d62728", width=1, dash="dash")),
                _inspected(selected)],
        uirevision=f"argand {crit.get('gamma')} {crit.get('u_e')}")
    return {"data": traces, "layout": layout}


@functools.lru_cache(maxsize=1)
def _inspector_layout() -> dict:
    """The inspector's 2 x 2 subplot layout (built once: make_subplots is slow)."""
    fig = make_subplots(rows=2, cols=2, vertical_spacing=0.18, horizontal_spacing=0.24,
                        subplot_titles=("mode shape", "phase", "phase gradient", "Re v over a cycle"))
    for (row, col), name in zip(((1, 1), (1, 2), (2, 1), (2, 2)), ("|f(u)|", "φ(u)", "dφ/du", "Re v(u, τ)")):
        fig.update_xaxes(title_text="u", row=row, col=col, range=[0, 1])
        fig.update_yaxes(title=dict(text=name, standoff=2), row=row, col=col)  # between the panels on a phone
    # the title takes two lines (see inspector); Re v's curves are named by Ωτ
    fig.update_layout(template=TEMPLATE, margin=dict(MARGIN, t=100), height=540,
                      legend=dict(font=dict(size=9), title=dict(text="Ωτ =", font=dict(size=9))))
    return subplot_titles(fig.to_plotly_json()["layout"])


def damping_text(omega: complex) -> str:
    """Words for how the waveform grows or decays over one cycle (exp(-2 pi Im omega / Re omega))."""
    omega = complex(omega)
    if not omega.real > 0 or not math.isfinite(omega.imag):
        return "no period (Re ω ≤ 0): not a travelling wave"
    ln_g = -2 * math.pi * omega.imag / omega.real  # the factor's logarithm: no overflow to 0 or inf
    if abs(ln_g) < 1e-6:
        return "neutral: the amplitude is the same after every cycle (a critical point)"
    a = abs(ln_g)
    factor = fmt(math.exp(a), 3) if a < 700 else f"about 10^{a / math.log(10):.0f}"
    if ln_g > 0:
        return f"growing: the amplitude grows by a factor of {factor} per cycle"
    return f"damped: the waveform decays by a factor of {factor} per cycle"


#: Omega tau of the inspector's eight snapshots of Re v, as fractions of pi
PHASES = ("0", "π/4", "π/2", "3π/4", "π", "5π/4", "3π/2", "7π/4")


def inspector(wf, label: str = "") -> dict:
    """Mode shape |f(u)|, phase phi(u), dphi/du and Re v over one cycle at pi/4 steps (a figure
    dict of plain traces on the cached layout).  Where dphi/du has spikes (a node of f, e.g. a
    strongly damped eigenvalue) its axis shows the bulk of the curve and says it is clipped."""
    every = max(1, (len(wf.u) - 1) // PLOT_POINTS)  # plotting resolution only
    u = wf.u[::every].tolist()

    def line(y, axes, name, colour, **kw):
        return {"type": "scatter", "mode": "lines", "x": u, "y": np.asarray(y)[::every].tolist(),
                "xaxis": f"x{axes}", "yaxis": f"y{axes}", "name": name,
                "line": {"color": colour, **kw.pop("line", {})}, **kw}

    data = [line(np.abs(wf.f), "", "|f|", "#1f77b4", showlegend=False),
            line(wf.phase, "2", "φ", "#2ca02c", showlegend=False),
            line(wf.dphase, "3", "dφ/du", "#9467bd", showlegend=False)]
    data += [line(snap, "4", PHASES[k], f"hsl({int(360 * k / 8)}, 65%, 45%)", showlegend=True,
                  legendgroup="snap", line={"width": 1.5})
             for k, snap in enumerate(wf.snapshots(8))]
    # two lines (the point; the eigenpair): Plotly lifts a title's first line by the lines below
    # it, so its pad puts the first line below the mode bar's strip still
    layout = {**_inspector_layout(), "title": {**TITLE, "text": label.replace(": ", ":<br>", 1),
                                               "font": {"size": 12}, "pad": {"t": TITLE["pad"]["t"] + 16}}}
    d = np.asarray(wf.dphase, float)
    d = d[np.isfinite(d)]
    if d.size:
        scale = max(float(np.median(np.abs(d))), 1e-9)
        lo, hi = float(np.percentile(d, 2)), float(np.percentile(d, 98))
        if float(np.max(np.abs(d))) > DPHASE_CLIP * scale and hi > lo:
            pad = 0.15 * (hi - lo)
            layout["yaxis3"] = {**layout.get("yaxis3", {}), "range": [lo - pad, hi + pad]}
            anns = list(layout.get("annotations", []))
            # short lines: one line ran out of the panel (about 80 px wide on a phone and in the
            # three-column page) into the next panel's tick labels
            anns.append(dict(text=f"clipped:<br>{fmt(float(d.min()), 3)} …<br>{fmt(float(d.max()), 3)}",
                             xref="x3 domain", yref="y3 domain", x=0.02, y=0.02, showarrow=False,
                             font=dict(size=10, color="#8a4b00"), xanchor="left", yanchor="bottom"))
            layout["annotations"] = anns
    return {"data": data, "layout": layout}


def mode_options(mech: solver.Mechanism, current: str | None = None) -> list[dict]:
    """The inspector's branch choices: the critical crossing, then branches k of the c = 0 beam."""
    first = 0 if mech.law.bc == "pinned" else 1
    labels = [str(k) for k in range(first, first + solver.default_branches(mech.law))]
    if current and current not in labels:
        labels.append(current)
    return [{"label": "critical crossing", "value": "crossing"}] + \
           [{"label": f"branch k = {k}", "value": k} for k in labels]


PICK_CHOICE = "pick"  #: the branch dropdown's value while it shows an eigenvalue picked on the loci in u_e


def mode_choice(sel: Selection) -> tuple[list[dict], str]:
    """(options, value) of the inspector's branch dropdown for sel: mode_options and the
    selection's branch (or the crossing), or, while sel has an eigenvalue picked on the loci in
    u_e (what the inspector then shows), that pick as an option of its own, chosen (PICK_CHOICE)."""
    options = mode_options(sel.mechanism, sel.mode)
    got = parse_pick(sel.pick)
    if got is None:
        return options, sel.mode or "crossing"
    bc, mode, u_e = got
    return options + [{"label": f"branch k = {mode} of the {flow.BC_NAMES[bc]} (loci in uₑ, uₑ = {u_e:.4g})",
                       "value": PICK_CHOICE}], PICK_CHOICE


# --- callbacks ------------------------------------------------------------------------------

#: the metrics' labels as the page typesets them
LABELS = {"c_cr": ["c", html.Sub("cr")], "Ω_cr": ["Ω", html.Sub("cr")], "η_te": ["η", html.Sub("te")],
          "thrust": "thrust F (of η)", "thrust_te": ["thrust F", html.Sub("te"), " (of η", html.Sub("te"), ")"]}


def _metrics(point):
    rows = [html.Tr([html.Th(LABELS.get(k, k)), html.Td(v)], **{"data-name": k}) for k, v in metrics_rows(point)]
    notes = [html.Tr(html.Td(n, colSpan=2, className="note")) for n in metrics_notes(point)]
    return rows + notes


def _title(sel: Selection) -> str:
    return f"Argand diagram,<br>{sel.key} at γ = {sel.gamma:g}, {SYM['u_e']} = {sel.u_e:g}{beta_text(sel.beta)}"


def _point_outputs(sel: Selection, pt: dict, atlas_pt: dict | None):
    sample = nearest_sample(pt, sel.mode, sel.c)
    crit = atlas_pt or pt["critical"]
    msg = pt["critical"].get("message") or ""
    return argand(pt, sample, _title(sel)), _metrics(crit), msg


def loci(ctx, sel: Selection, compute: bool = True) -> dict | None:
    """The loci at the selection's point: from the memo, or (compute) computed now, in this
    request: a point takes tens of ms with the compiled engine, so no background process is
    forked for it (forking while another thread computes could copy a held lock into the job).
    Callbacks asking at once (threads of one server) share one computation; None without them."""
    data, p = ctx.data, sel.point
    pt = data.point(p)
    if pt is not None or not compute:
        return pt
    with ctx.lock("point", *p.memo):
        return data.point(p) or data.compute_point(p)


def point_view(ctx, selection, compute: bool = True) -> tuple:
    """(argand figure, metrics rows, point status, point-request, point-token); loci not in the
    memo are computed now (compute), else by a background run (its progress bar and Cancel)."""
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    data = ctx.data
    atlas_pt = data.atlas_point(sel.point)
    try:
        pt = loci(ctx, sel, compute)
    except Exception as exc:  # noqa: BLE001 - reported on the page, never a traceback
        log.exception("compute point %s", sel)
        text = f"the loci could not be computed: {exc}"
        return placeholder(text), [html.Tr(html.Td(text))], text, no_update, None
    damaged = "the stored loci of this point were damaged and have been discarded; " if data.discarded(
        "point", *sel.point.memo) else ""
    if pt is not None:
        fig, rows, msg = _point_outputs(sel, pt, atlas_pt)
        return fig, rows, (f"{damaged}computed again. {msg}" if damaged else msg).strip(), no_update, \
            point_token(sel)
    note = f"{damaged}computing them again" if damaged else ""
    return (placeholder("computing the loci at this point…"),
            _metrics(atlas_pt) if atlas_pt else [html.Tr(html.Td("computing…"))], note,
            {**point_token(sel), "t": time.time()}, None)


def point_job_view(ctx, set_progress, request, selection) -> tuple:
    sel = selection_of(selection)
    if sel is None or not isinstance(request, dict) or \
            {k: v for k, v in request.items() if k in jobs.JOB_TOKENS["point"]} != point_token(sel):
        raise PreventUpdate
    data = ctx.data
    jobs.started(ctx, "point", request)
    try:
        pt = data.point(sel.point) or data.compute_point(
            sel.point, progress=lambda i, n: set_progress((str(i), str(n))))
    except Exception as exc:  # noqa: BLE001
        log.exception("compute point %s", sel)
        text = f"the loci could not be computed: {exc}"
        return placeholder(text), [html.Tr(html.Td(text))], text, None
    atlas_pt = data.atlas_point(sel.point)
    fig, rows, msg = _point_outputs(sel, pt, atlas_pt)
    return fig, rows, jobs.retried(request, msg), point_token(sel)


def argand_marker_view(ctx, selection, shown=None) -> Patch:
    """A Patch moving the inspected ring (layout shape INSPECTED) to the selection's eigenvalue; shown: the
    point of the Argand diagram the page has (argand-key: a new point's diagram comes with its
    marker, and is not drawn twice)."""
    sel = selection_of(selection)
    if sel is None or shown != point_token(sel):
        raise PreventUpdate  # no diagram yet, or another point's: the point's own comes with its marker
    p = _marker(ctx, sel)
    if p is no_update:
        raise PreventUpdate
    return p


def metrics_preview_view(ctx, gamma, u_e, selection):
    """The metrics rows of the atlas node under a slider being dragged (before it is released)."""
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    gamma, u_e = sel.gamma if gamma is None else gamma, sel.u_e if u_e is None else u_e
    if (gamma, u_e) == (sel.gamma, sel.u_e):  # a slider at rest (its drag_value is set as it mounts)
        raise PreventUpdate
    moved, msgs = from_controls(None, sel.actuation, sel.sensing, sel.sign, gamma, u_e, sel.beta, **end_of(sel))
    atlas_pt = None if msgs else ctx.data.atlas_point(moved.point)
    if atlas_pt is None:
        raise PreventUpdate
    return _metrics(atlas_pt)


def _eigenpair(ctx, sel: Selection, mode, c, compute: bool = True):
    """(omega, c, mode, Waveform) of a loci sample at the selection, or (None, message); loci
    not in the memo as in loci()."""
    try:
        pt = loci(ctx, sel, compute)
    except Exception as exc:  # noqa: BLE001 - logged by the Argand diagram's callback
        return None, f"the loci could not be computed: {exc}"
    if pt is None:
        return None, "waiting for the loci at this point…"
    sample = nearest_sample(pt, mode, c)
    if sample is None:
        if mode is None:
            kind = kind_label(pt["critical"].get("kind"))
            return None, (f"no crossing to inspect here ({kind}); pick a branch or click a "
                          "point on a locus")
        return None, f"branch k = {mode} is not among the loci at this point"
    _, cs, m = sample
    return travelling_eigenpair(sample, f"branch k = {m} at c = {cs:.5g}",
                                lambda w, c: ctx.data.waveform(sel.point, w, c))


def _wave_end(wf) -> tuple:
    """(mu, j, phi) of a Waveform's end body (the 3D beam draws it)."""
    return (wf.mu, wf.j, wf.phi)


def _label(sel: Selection, w, c, mode) -> str:
    return (f"{sel.key}, γ = {sel.gamma:g}, uₑ = {sel.u_e:g}: branch k = {mode}, "
            f"ω = {w.real:.5g} {w.imag:+.4g} i, c = {c:.5g}")


def _wave_text(wf, w) -> list:
    return [html.Br(), f"k̄ = {wf.k_bar:.4g}, PSF = {fmt(wf.psf, 3, zero=PSF_ZERO)}, wave speed = "
            f"{fmt(wf.wave_speed)}, η = {fmt(wf.eta)}, thrust F (of η) "
            f"{'positive' if wf.positive_thrust else 'negative'}", html.Br(), damping_text(w)]


#: said under an eigenvalue picked on the loci in u_e: the branch / mode choice is not what is shown
PICK_NOTE = ("picked on the loci in uₑ at c = 0; choose a branch or the critical crossing above to inspect "
             "the loci in c again")


def inspector_view(ctx, selection, token, session, compare, flow_pick=None, compute: bool = True) -> tuple:
    """(inspector figure, text, current-wave) and, first, the session's 3D beam.

    It runs beside the Argand diagram's callback (not after it); token (point-token) changes
    when a background run has put the loci of a new point in the memo, and it runs again.

    flow_pick (a pick on the loci in u_e, app.flow.pick_dict; by default the selection's) shows
    that c = 0 eigenvalue instead of the selection's.  Loci not in the memo: as in loci() (the
    Argand diagram's callback, asking at once, shares the computation; without compute, it
    waits for the background run's point-token).
    """
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    pick = flow.pick_of(flow_pick if flow_pick is not None else flow.pick_dict(sel), sel)
    if pick is not None:
        got, why = flow.eigenpair(ctx, sel, *pick)
        if got is None:
            return placeholder(why, height=520), why, None
        w, ue, mode, wf = got
        c = 0.0
        label = flow.label(pick[0], ue, mode, w)
        text = [html.B(f"branch k = {mode}"), f" of the {flow.BC_NAMES[pick[0]]} (loci in uₑ): "
                f"Ω = Re ω = {w.real:.6g}, Im ω = {w.imag:.4g}, c = 0, uₑ = {ue:.6g}", *_wave_text(wf, w),
                html.Br(), html.I(PICK_NOTE)]
        current = None  # not a selection: cannot be pinned
    else:
        got, why = _eigenpair(ctx, sel, sel.mode, sel.c, compute)
        if got is None:
            return placeholder(why, height=520), why, None
        w, c, mode, wf = got
        label = _label(sel, w, c, mode)
        text = [html.B(f"branch k = {mode}"), f": Ω = Re ω = {w.real:.6g}, Im ω = {w.imag:.4g}, "
                f"c = {c:.6g}", *_wave_text(wf, w)]
        current = {**point_token(sel), "mode": sel.mode, "c": sel.c}  # None, None: the crossing
    cmp_wave = None
    pinned = selection_of(compare)
    if pinned is not None:
        got2, _ = _eigenpair(ctx, pinned, pinned.mode, pinned.c, compute=False)  # its loci were shown
        if got2 is not None:
            cmp_wave = Wave(got2[3].u, got2[3].f, got2[0], got2[1], _label(pinned, *got2[:3]), _wave_end(got2[3]))
    beam.show(ctx, session, Wave(wf.u, wf.f, w, c, label, _wave_end(wf)), cmp_wave)  # before drawing the figure
    return inspector(wf, label), text, current


def pin_view(n_clicks, current, selection):
    """The pinned comparison: the inspected eigenpair (its selection, mode and c)."""
    sel = selection_of(selection)
    if not n_clicks or sel is None or not isinstance(current, dict):
        raise PreventUpdate
    return {**sel.to_dict(), "mode": current.get("mode"), "c": current.get("c")}


def layout(mode_choices, mode: str = "crossing", tab: str = "c") -> dict:
    """The cards of this feature by name; mode_choices, mode: the branch dropdown's first options
    and value; tab: the Argand card's tab shown ('c' or 'u_e')."""
    return {
        "argand": html.Section([
            html.H2("Argand diagram"), jobs.widget("point", "the loci"),
            html.Div(id="point-status", className="warn"),
            dcc.Tabs(id="argand-tabs", value=tab, children=[
                dcc.Tab(label="loci in c at the point", value="c", id="tab-c",
                        children=[dcc.Graph(id="argand", className="graph", style={"height": "440px"},
                                            figure=placeholder("loading…"), config=GRAPH_CONFIG)]),
                dcc.Tab(label="loci in uₑ at c = 0", value="u_e", id="tab-u_e", children=flow.tab()),
            ])], className="card area-argand"),
        "inspector": html.Section([
            html.H2("Inspector"),
            html.Div([html.Label("branch / mode", htmlFor="mode"),
                      dcc.Dropdown(id="mode", options=mode_choices, value=mode, clearable=False,
                                   className="mode-pick"),
                      html.Button("Pin as comparison for the 3D view", id="pin", n_clicks=0)],
                     className="row inspector-controls"),
            html.Div(id="inspector-text", className="inspector-text"),
            dcc.Graph(id="inspector", className="graph", style={"height": "540px"},
                      figure=placeholder("loading…"), config=GRAPH_CONFIG)], className="card area-inspector"),
        "metrics": html.Section([html.H2("Critical point"), html.Table(id="metrics", className="metrics")],
                                className="card area-metrics"),
    }


def ready(ctx, sel) -> bool:
    """Whether the result of this feature's background run for the selection is there."""
    return ctx.data.point(sel.point) is not None


def click_sample(click) -> tuple[str, float] | None:
    """(mode, c) of a click on a locus point (customdata [c, mode]), or None."""
    try:
        c, mode = click["points"][0]["customdata"][:2]
    except (TypeError, KeyError, IndexError, ValueError):
        return None
    if isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c):
        return None
    if not isinstance(mode, str) or not MODE_RE.match(mode):
        return None
    return mode, float(c)


def argand_click_view(click, current, message=None) -> tuple:
    """The selection's outputs (app.common.selection_outputs) for a click on a locus point of
    the Argand diagram: the eigenvalue (mode, c) at the selection's point."""
    return flow.locus_click_answer(current, message, click_sample(click),
                                   lambda cur, pick: replace(cur, mode=pick[0], c=pick[1], pick=None))


def _marker(ctx, sel: Selection):
    """A Patch moving the inspected ring to sel's eigenvalue, or no_update without its loci."""
    pt = ctx.data.point(sel.point)
    if pt is None:
        return no_update
    p = Patch()
    p["layout"]["shapes"][INSPECTED] = _inspected(nearest_sample(pt, sel.mode, sel.c))
    return p


def point_inspector_view(ctx, selection, shown, session, compare=None, fired=("selection",)) -> tuple:
    """(argand figure, metrics rows, point status, point-request, argand-key, inspector figure,
    inspector text, current-wave): one answer for the Argand diagram and the inspector.

    A new point (shown, the point of the diagram the page has, is another: argand-key) sends
    its diagram (point_view); the same point only moves the inspected ring (a Patch: the loci
    are not sent again); the inspector (inspector_view) follows the selection, the end of a
    background run for the loci (point-token) and the pinned comparison.  fired: the ids of the
    inputs that fired."""
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    if "selection" not in fired:
        diagram = (no_update,) * 5
    elif shown != point_token(sel):
        fig, rows, status, request, token = point_view(ctx, selection)
        diagram = (fig, rows, status, request, token or no_update)
    else:
        diagram = (_marker(ctx, sel),) + (no_update,) * 4
    return (*diagram, *inspector_view(ctx, selection, None, session, compare))


def register(app, ctx) -> None:
    @app.callback(Output("argand", "figure"), Output("metrics", "children"),
                  Output("point-status", "children"), Output("point-request", "data"),
                  Output("argand-key", "data"), Output("inspector", "figure"), Output("inspector-text", "children"),
                  Output("current-wave", "data"),
                  Input("selection", "data"), Input("point-token", "data"), Input("compare", "data"),
                  State("argand-key", "data"), State("session", "data"), prevent_initial_call=True)
    def point(selection, _token, compare, shown, session):
        return point_inspector_view(ctx, selection, shown, session, compare, triggered_ids() or ("selection",))

    @app.callback(Output("argand", "figure", allow_duplicate=True),
                  Output("metrics", "children", allow_duplicate=True),
                  Output("point-status", "children", allow_duplicate=True),
                  Output("point-token", "data", allow_duplicate=True),
                  Output("argand-key", "data", allow_duplicate=True),
                  Input("point-request", "data"), State("selection", "data"),
                  prevent_initial_call=True, **jobs.background("point", interval=100))
    def point_job(set_progress, request, selection):
        out = point_job_view(ctx, set_progress, request, selection)
        return (*out, out[-1] or no_update)

    @app.callback(*selection_outputs(), Input("argand", "clickData"), State("selection", "data"),
                  State("message", "children"), prevent_initial_call=True)
    def argand_click(click, current, message):
        return argand_click_view(click, current, message)

    # the view's branch picker and tab into the inspector's controls (assets/controls.js)
    app.clientside_callback(ClientsideFunction("controls", "inspector"), Output("mode", "value"),
                            Output("mode", "options"), Output("argand-tabs", "value"), Input("view", "data"),
                            State("mode", "value"), State("mode", "options"), State("argand-tabs", "value"),
                            prevent_initial_call=True)

    # the metrics under a slider's thumb while it is dragged (assets/controls.js: drag)
    app.clientside_callback(ClientsideFunction("controls", "drag"), Output("slider-drag", "data"),
                            Input("gamma", "drag_value"), Input("u_e", "drag_value"), State("selection", "data"),
                            prevent_initial_call=True)

    @app.callback(Output("metrics", "children", allow_duplicate=True), Input("slider-drag", "data"),
                  State("selection", "data"), prevent_initial_call=True)
    def metrics_preview(drag, selection):
        if not isinstance(drag, dict):
            raise PreventUpdate
        return metrics_preview_view(ctx, drag.get("gamma"), drag.get("u_e"), selection)

    @app.callback(Output("compare", "data"), Input("pin", "n_clicks"), State("current-wave", "data"),
                  State("selection", "data"), prevent_initial_call=True)
    def pin(n_clicks, current, selection):
        return pin_view(n_clicks, current, selection)

    jobs.register_watch(app, ctx, "point", Output("point-status", "children", allow_duplicate=True), ready)
