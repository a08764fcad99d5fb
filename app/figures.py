"""Pure figure builders: solver results in, Plotly figures out (no physics, no I/O).

Surfaces take a `solver.SweepResult` (arrays [i, j] for gamma[i], u_e[j]); the
point, loci and flow builders take the JSON-able dicts of `app.data`; the
inspector takes a `solver.Waveform`.  Each surface figure has its selected
point marker as trace 0, so a callback can move it with a `dash.Patch`.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import plotly.graph_objects as go
from plotly.subplots import make_subplots

__all__ = ["KIND_COLOURS", "placeholder", "frequency_map", "stability_surface", "propulsion_maps",
           "argand", "flow_argand", "inspector", "metrics_rows", "surface_value", "marker_3d",
           "critical_crossing", "nearest_sample", "flow_sample", "FLOW_BCS"]

FLOW_BCS = ("pinned", "cantilever")  #: the c = 0 beams of the loci in u_e (moment, angle laws)

KIND_COLOURS = {"divergence": "#3a3a3a", "unstable_without_feedback": "#d62728",
                "none": "#e6e6e6", "failed": "#9467bd"}
KIND_LABELS = {"divergence": "divergence", "unstable_without_feedback": "unstable without feedback",
               "none": "no instability (|c| within bound)", "failed": "failed (see solver)"}
FREQ_TICKS = [1, 3, 10, 30, 100, 300, 1000]
MARKER = dict(symbol="x", size=13, color="#ff7f0e", line=dict(width=2, color="white"))
_MARGIN = dict(l=60, r=20, t=50, b=50)
PLOT_POINTS = 200  #: samples per curve drawn by the inspector


def _fmt(v, digits=4) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{float(v):.{digits}g}"


def placeholder(text: str, markers: int = 1, height: int | None = None) -> go.Figure:
    """An empty figure with a centred message, keeping `markers` empty marker traces."""
    fig = go.Figure([go.Scatter(x=[], y=[], mode="markers", showlegend=False)
                     for _ in range(markers)])
    fig.update_layout(xaxis=dict(visible=False), yaxis=dict(visible=False), margin=_MARGIN,
                      annotations=[dict(text=text, x=0.5, y=0.5, xref="paper", yref="paper",
                                        showarrow=False, font=dict(size=14, color="#555"))],
                      plot_bgcolor="white", height=height)
    return fig


def _kind_layer(surface, kind: str, hover: str) -> go.Heatmap:
    mask = surface.kind == kind
    z = np.where(mask, 1.0, np.nan)
    col = KIND_COLOURS[kind]
    return go.Heatmap(x=surface.u_e, y=surface.gamma, z=z, customdata=np.abs(surface.c_cr),
                      colorscale=[[0, col], [1, col]], showscale=False, zmin=0, zmax=1,
                      hoverongaps=False, name=KIND_LABELS[kind],
                      hovertemplate=hover + f"<br>kind: {kind}<extra></extra>")


def _legend_square(name: str, colour: str) -> go.Scatter:
    return go.Scatter(x=[None], y=[None], mode="markers", name=name, showlegend=True,
                      marker=dict(symbol="square", size=12, color=colour,
                                  line=dict(width=1, color="#888")))


def frequency_map(surface, edges, gamma=None, u_e=None, title: str = "") -> go.Figure:
    """Omega_cr(gamma, u_e) coloured by frequency (log scale), band boundaries and kinds marked.

    edges: the band edges Omega_0 < Omega_1 < ... (band j = (Omega_{j-1}, Omega_j]).
    """
    r = surface
    point = "gamma = %{y:.3g}<br>u_e = %{x:.3g}"
    flutter = r.kind == "flutter"
    with np.errstate(divide="ignore", invalid="ignore"):
        zlog = np.where(flutter & (r.omega_cr > 0), np.log10(np.where(r.omega_cr > 0, r.omega_cr, 1)),
                        np.nan)
    custom = np.dstack([r.c_cr, r.omega_cr, np.where(flutter, r.band, np.nan)])
    traces = [go.Scatter(x=[u_e] if u_e is not None else [], y=[gamma] if gamma is not None else [],
                         mode="markers", marker=MARKER, name="selected point", showlegend=False,
                         hovertemplate="selected<br>" + point + "<extra></extra>")]
    traces.append(go.Heatmap(
        x=r.u_e, y=r.gamma, z=zlog, customdata=custom, colorscale="Viridis", hoverongaps=False,
        name="flutter", zmin=0, zmax=math.log10(max(edges[-1], 10)),
        colorbar=dict(title=dict(text="Ω_cr"), tickvals=[math.log10(t) for t in FREQ_TICKS],
                      ticktext=[str(t) for t in FREQ_TICKS], len=0.9),
        hovertemplate=point + "<br>c_cr = %{customdata[0]:.4g}<br>Ω_cr = %{customdata[1]:.4g}"
                      "<br>band Π%{customdata[2]}<br>kind: flutter<extra></extra>"))
    for kind in ("divergence", "unstable_without_feedback", "none", "failed"):
        if np.any(r.kind == kind):
            hover = point + ("<br>c_cr = %{customdata:.4g}" if kind != "none" and kind != "failed" else "")
            traces.append(_kind_layer(r, kind, hover))
    bands = np.where(flutter, r.band, np.nan).astype(float)
    present = sorted({int(b) for b in r.band[flutter]})
    if len(present) > 1:
        traces.append(go.Contour(
            x=r.u_e, y=r.gamma, z=bands, showscale=False, hoverinfo="skip", name="band boundary",
            contours=dict(coloring="none", start=min(present) + 0.5, end=max(present) - 0.5, size=1),
            line=dict(color="white", width=2), connectgaps=False))
    traces.append(go.Scatter(x=[None], y=[None], mode="lines", name="band boundary Π_j | Π_j+1",
                             line=dict(color="#bbbbbb", width=2)))
    for kind in ("divergence", "unstable_without_feedback", "none", "failed"):
        if np.any(r.kind == kind):
            traces.append(_legend_square(KIND_LABELS[kind], KIND_COLOURS[kind]))
    annotations = []
    for j in present:
        ii, jj = np.nonzero(flutter & (r.band == j))
        lo, hi = edges[j - 1] if j - 1 < len(edges) else math.nan, edges[j] if j < len(edges) else math.nan
        annotations.append(dict(
            x=float(np.median(r.u_e[jj])), y=float(np.median(r.gamma[ii])), text=f"Π{j}",
            showarrow=False, font=dict(color="white", size=13), bgcolor="rgba(0,0,0,0.35)",
            hovertext=f"band Π{j}: Ω in ({_fmt(lo)}, {_fmt(hi)}]"))
    fig = go.Figure(traces)
    fig.update_layout(
        title=dict(text=title or "Critical frequency Ω_cr(γ, u_e)", x=0.01),
        xaxis=dict(title="u_e (flow speed)", range=[float(r.u_e[0]), float(r.u_e[-1])],
                   constrain="domain"),
        yaxis=dict(title="γ (sensor position)", range=[float(r.gamma[0]), float(r.gamma[-1])]),
        legend=dict(orientation="h", y=-0.18, x=0), margin=dict(l=60, r=20, t=50, b=90),
        annotations=annotations, uirevision="frequency", clickmode="event", plot_bgcolor="white")
    return fig


def surface_value(surface, gamma: float, u_e: float) -> float | None:
    """|c_cr| at the surface node nearest (gamma, u_e) (for placing the 3D marker)."""
    i = int(np.argmin(np.abs(surface.gamma - gamma)))
    j = int(np.argmin(np.abs(surface.u_e - u_e)))
    v = surface.c_cr[i, j]
    return float(abs(v)) if np.isfinite(v) else None


def marker_3d(surface, gamma, u_e) -> dict:
    """x, y, z of the 3D marker: a pin from the floor to the surface at the selected point."""
    if gamma is None or u_e is None:
        return {"x": [], "y": [], "z": []}
    top = surface_value(surface, gamma, u_e)
    finite = np.abs(surface.c_cr[np.isfinite(surface.c_cr)])
    zmax = float(finite.max()) if finite.size else 1.0
    z1 = top if top is not None else zmax
    return {"x": [u_e, u_e], "y": [gamma, gamma], "z": [0.0, z1]}


def stability_surface(surface, gamma=None, u_e=None, title: str = "") -> go.Figure:
    """|c_cr|(gamma, u_e) as a 3D surface; the selected point is a pin (trace 0)."""
    r = surface
    z = np.abs(r.c_cr)
    m = marker_3d(r, gamma, u_e)
    kinds = np.asarray(r.kind, dtype=object)
    fig = go.Figure([
        go.Scatter3d(**m, mode="lines+markers", name="selected point", showlegend=False,
                     line=dict(color="#ff7f0e", width=6), marker=dict(size=[0, 6], color="#ff7f0e"),
                     hovertemplate="selected<br>γ = %{y:.3g}<br>u_e = %{x:.3g}<extra></extra>"),
        go.Surface(x=r.u_e, y=r.gamma, z=z, colorscale="Cividis", customdata=kinds,
                   colorbar=dict(title=dict(text="|c_cr|"), len=0.8),
                   hovertemplate="γ = %{y:.3g}<br>u_e = %{x:.3g}<br>|c_cr| = %{z:.4g}"
                                 "<br>kind: %{customdata}<extra></extra>"),
    ])
    fig.update_layout(
        title=dict(text=title or "Critical gain |c_cr|(γ, u_e)", x=0.01),
        scene=dict(xaxis_title="u_e", yaxis_title="γ", zaxis_title="|c_cr|",
                   camera=dict(eye=dict(x=1.55, y=-1.55, z=0.95), center=dict(x=0, y=0, z=-0.1)),
                   aspectmode="manual", aspectratio=dict(x=1.3, y=1.0, z=0.7)),
        margin=dict(l=0, r=0, t=50, b=0), uirevision="stability")
    return fig


def propulsion_maps(surface, gamma=None, u_e=None) -> go.Figure:
    """Maps of eta and PSF at the onset of flutter; markers are traces 0 and 1."""
    r = surface
    fig = make_subplots(rows=1, cols=2, subplot_titles=("Froude efficiency η", "phase smoothness PSF"),
                        horizontal_spacing=0.16)
    for col in (1, 2):
        fig.add_trace(go.Scatter(x=[u_e] if u_e is not None else [], y=[gamma] if gamma is not None else [],
                                 mode="markers", marker=MARKER, showlegend=False,
                                 hoverinfo="skip"), row=1, col=col)
    hover = "γ = %{y:.3g}<br>u_e = %{x:.3g}<br>"
    fig.add_trace(go.Heatmap(x=r.u_e, y=r.gamma, z=r.eta, customdata=r.eta, colorscale="RdYlGn",
                             zmin=0, zmax=1, hoverongaps=False, name="eta",
                             colorbar=dict(title=dict(text="η"), x=0.43, len=0.9),
                             hovertemplate=hover + "η = %{customdata:.4g}<extra></extra>"), row=1, col=1)
    fig.add_trace(go.Heatmap(x=r.u_e, y=r.gamma, z=r.psf, colorscale="Blues", zmin=0, zmax=1,
                             hoverongaps=False, name="psf", colorbar=dict(title=dict(text="PSF"), len=0.9),
                             hovertemplate=hover + "PSF = %{z:.4g}<extra></extra>"), row=1, col=2)
    for col in (1, 2):
        fig.update_xaxes(title_text="u_e", range=[float(r.u_e[0]), float(r.u_e[-1])], row=1, col=col)
        fig.update_yaxes(title_text="γ", range=[float(r.gamma[0]), float(r.gamma[-1])], row=1, col=col)
    fig.update_layout(margin=_MARGIN, uirevision="propulsion", plot_bgcolor="#f4f4f4", height=330)
    return fig


def metrics_rows(point: dict | None) -> list[tuple[str, str]]:
    """(label, value) rows of the propulsion panel for a critical point (from the solver)."""
    if not point:
        return []
    thrust = point.get("positive_thrust")
    return [
        ("kind", str(point.get("kind"))),
        ("c_cr", _fmt(point.get("c_cr"))),
        ("Ω_cr", _fmt(point.get("omega_cr"))),
        ("band", "—" if point.get("band") is None else f"Π{point['band']}"),
        ("mode", point.get("mode") or "—"),
        ("thrust", "—" if thrust is None else ("positive" if thrust else "negative (drag)")),
        ("η", _fmt(point.get("eta"))),
        ("k̄", _fmt(point.get("k_bar"))),
        ("PSF", _fmt(point.get("psf"))),
        ("wave speed Ω/k̄", _fmt(point.get("wave_speed"))),
        ("η*", _fmt(point.get("eta_star"))),
        ("source", {"atlas": "precomputed atlas", "solver": "computed"}.get(point.get("source"), "—")),
    ]


def critical_crossing(point: dict | None):
    """The crossing of a point's loci that is its critical point (nearest c to c_cr), or None."""
    if not point or not point.get("crossings"):
        return None
    c_cr = (point.get("critical") or {}).get("c_cr")
    if c_cr is None:
        return None
    bad = [x for x in point["crossings"] if x["sense"] < 0] or point["crossings"]
    best = min(bad, key=lambda x: abs(x["value"] - c_cr))
    return best if abs(best["value"] - c_cr) <= 1e-6 * max(1.0, abs(c_cr)) else None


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
        return complex(x["re"], x["im"]), x["value"], x["mode"]
    target = c if c is not None else crit.get("c_cr")
    best = None
    for lc in point.get("loci", []):
        if lc["mode"] != mode or not lc["values"]:
            continue
        v = np.asarray(lc["values"])
        k = int(np.argmin(np.abs(v - target))) if target is not None else len(v) - 1
        d = abs(v[k] - target) if target is not None else 0.0
        score = (d, lc["on_axis"])  # off-axis samples first on ties
        if best is None or score < best[0]:
            best = (score, complex(lc["re"][k], lc["im"][k]), float(v[k]))
    if best is None:
        return None
    return best[1], best[2], mode


def flow_sample(flow: dict | None, bc: str, mode: str, u_e: float):
    """(omega, u_e, mode) of the loci-in-u_e sample named by a click (bc, mode, u_e), or None.

    A crossing of the axis (a flow limit) at that u_e is taken exactly; otherwise the sample
    of a locus of that branch nearest u_e, provided u_e lies within that locus' range.
    """
    if not flow or bc not in FLOW_BCS or not isinstance(flow.get(bc), dict):
        return None
    data = flow[bc]
    for x in data.get("crossings", []):
        if x["mode"] == mode and abs(x["value"] - u_e) <= 1e-9 * max(1.0, abs(u_e)):
            return complex(x["re"], x["im"]), float(x["value"]), mode
    best = None
    for lc in data.get("loci", []):
        if lc["mode"] != mode or not lc["values"]:
            continue
        v = np.asarray(lc["values"], dtype=float)
        tol = 1e-9 * max(1.0, abs(u_e))
        if not v.min() - tol <= u_e <= v.max() + tol:
            continue
        k = int(np.argmin(np.abs(v - u_e)))
        score = (abs(v[k] - u_e), lc["on_axis"])
        if best is None or score < best[0]:
            best = (score, complex(lc["re"][k], lc["im"][k]), float(v[k]))
    if best is None:
        return None
    return best[1], best[2], mode


def _zoom(points, crossing) -> list[float]:
    """A Re(omega) range showing the start of the lowest branches and the crossing."""
    starts = sorted(p for p in points if p >= 0)
    x = max([*starts[:3], 10.0])
    if crossing is not None:
        x = max(x, 1.4 * crossing["re"])
    return [-0.05 * x, 1.1 * x]


def argand(point: dict | None, selected=None, title: str = "") -> dict | go.Figure:
    """Loci of every considered branch as c goes from 0 past c_cr, in the complex omega plane.

    selected: (omega, c, mode) of the inspected sample.  Each locus point carries
    customdata [c, mode] so a click names the sample.  A figure dict: the traces are plain dicts
    (plotly's per-property validation of every locus is most of the cost of a go.Figure).
    """
    if not point or "loci" not in point:
        return placeholder("no loci")
    fig, traces = go.Figure(), []
    seen = set()
    starts_x, starts_y, starts_txt = [], [], []
    for lc in point["loci"]:
        mode = lc["mode"]
        custom = [[v, mode] for v in lc["values"]]
        traces.append(dict(type="scatter",
            x=lc["re"], y=lc["im"], mode="lines+markers", name=f"k = {mode}", legendgroup=mode,
            showlegend=mode not in seen, customdata=custom, marker=dict(size=4),
            line=dict(dash="dot" if lc["on_axis"] else "solid", width=2),
            hovertemplate="branch k = %{customdata[1]}<br>c = %{customdata[0]:.5g}"
                          "<br>ω = %{x:.5g} %{y:+.5g} i<extra></extra>"))
        seen.add(mode)
        if lc["values"] and lc["values"][0] == 0.0:
            starts_x.append(lc["re"][0])
            starts_y.append(lc["im"][0])
            starts_txt.append(mode)
    traces.append(dict(type="scatter", x=starts_x, y=starts_y, mode="markers+text", text=starts_txt,
                       textposition="top center", name="c = 0", hoverinfo="skip",
                       marker=dict(symbol="circle-open", size=11, color="black", line=dict(width=2))))
    crossing = critical_crossing(point)
    xs = point.get("crossings", [])
    if xs:
        traces.append(dict(type="scatter",
            x=[x["re"] for x in xs], y=[x["im"] for x in xs], mode="markers", name="crossing",
            customdata=[[x["value"], x["mode"]] for x in xs],
            marker=dict(symbol="x", size=10, color="#444"),
            hovertemplate="crossing, branch k = %{customdata[1]}<br>c = %{customdata[0]:.5g}"
                          "<br>ω = %{x:.5g}<extra></extra>"))
    if crossing is not None:
        traces.append(dict(type="scatter",
            x=[crossing["re"]], y=[crossing["im"]], mode="markers+text", name="critical c_cr",
            text=[f"c_cr = {crossing['value']:.4g}"], textposition="bottom right",
            customdata=[[crossing["value"], crossing["mode"]]],
            marker=dict(symbol="star", size=16, color="#d62728", line=dict(width=1, color="black")),
            hovertemplate="critical crossing<br>c_cr = %{customdata[0]:.5g}<br>Ω_cr = %{x:.5g}"
                          "<extra></extra>"))
    if selected is not None:
        w, c, mode = selected
        traces.append(dict(type="scatter", x=[w.real], y=[w.imag], mode="markers", name="inspected",
                           marker=dict(symbol="circle-open", size=20, color="#ff7f0e", line=dict(width=3)),
                           hoverinfo="skip"))
    res = [r for lc in point["loci"] for r in lc["re"]]
    xr = _zoom(starts_x, crossing)
    ims = [i for lc in point["loci"] for r, i in zip(lc["re"], lc["im"]) if xr[0] <= r <= xr[1]]
    lo, hi = (min(ims + [0.0]), max(ims + [1.0])) if ims else (-1.0, 1.0)
    pad = 0.08 * (hi - lo or 1.0)
    fig.add_hrect(y0=lo - pad, y1=0, fillcolor="#d62728", opacity=0.06, line_width=0)
    fig.add_hline(y=0, line=dict(color="#d62728", width=1, dash="dash"))
    crit = point.get("critical", {})
    fig.update_layout(
        title=dict(text=title or "Argand diagram: ω as c grows from 0", x=0.01),
        xaxis=dict(title="Re ω", range=xr if res else None, zeroline=True),
        yaxis=dict(title="Im ω  (below 0: growing)", range=[lo - pad, hi + pad]),
        margin=_MARGIN, legend=dict(font=dict(size=10)), clickmode="event",
        uirevision=f"argand {crit.get('gamma')} {crit.get('u_e')}", plot_bgcolor="white")
    return {"data": traces, "layout": fig.to_plotly_json()["layout"]}


def flow_argand(flow: dict | None) -> go.Figure:
    """Loci versus u_e at c = 0 for the pinned-free beam and the cantilever (two panels)."""
    if not flow:
        return placeholder("no loci")
    fig = make_subplots(rows=1, cols=2, subplot_titles=("pinned-free beam (moment laws)",
                                                        "cantilever (angle laws)"))
    for col, bc in ((1, "pinned"), (2, "cantilever")):
        data = flow.get(bc) or {"loci": [], "crossings": []}
        seen = set()
        for lc in data["loci"]:
            mode = lc["mode"]
            fig.add_trace(go.Scatter(
                x=lc["re"], y=lc["im"], mode="lines", name=f"k = {mode}", legendgroup=f"{bc}{mode}",
                showlegend=False, customdata=[[v, mode, bc] for v in lc["values"]],
                line=dict(dash="dot" if lc["on_axis"] else "solid", width=2),
                hovertemplate=f"{bc}, branch k = {mode}" + "<br>u_e = %{customdata[0]:.4g}"
                              "<br>ω = %{x:.5g} %{y:+.5g} i<extra></extra>"), row=1, col=col)
            seen.add(mode)
        bad = [x for x in data["crossings"] if x["sense"] < 0]
        if bad:
            fig.add_trace(go.Scatter(
                x=[x["re"] for x in bad], y=[x["im"] for x in bad], mode="markers+text",
                text=[f"u_e = {x['value']:.4g}" for x in bad], textposition="bottom right",
                customdata=[[x["value"], x["mode"], bc] for x in bad],
                marker=dict(symbol="star", size=14, color="#d62728"), showlegend=False,
                hovertemplate="flow limit: %{text}<extra></extra>"), row=1, col=col)
        fig.update_xaxes(title_text="Re ω", range=[-5, 130], row=1, col=col)
        fig.update_yaxes(title_text="Im ω", row=1, col=col)
        fig.add_hline(y=0, line=dict(color="#d62728", width=1, dash="dash"), row=1, col=col)
    fig.update_layout(margin=_MARGIN, uirevision="flow", plot_bgcolor="white", clickmode="event")
    return fig


@functools.lru_cache(maxsize=1)
def _inspector_layout() -> dict:
    """The inspector's 2 x 2 subplot layout (built once: make_subplots is slow)."""
    fig = make_subplots(rows=2, cols=2, vertical_spacing=0.16, horizontal_spacing=0.12,
                        subplot_titles=("mode shape |f(u)|", "phase φ(u)", "dφ/du",
                                        "Re v(u, τ) at τ = kπ/(4Ω), k = 0..7"))
    for row, col in ((1, 1), (1, 2), (2, 1), (2, 2)):
        fig.update_xaxes(title_text="u", row=row, col=col, range=[0, 1])
    fig.update_layout(margin=_MARGIN, legend=dict(font=dict(size=9), x=1.0, y=0.0), height=520,
                      plot_bgcolor="white")
    return fig.to_plotly_json()["layout"]


def inspector(wf, label: str = "") -> dict:
    """Mode shape |f(u)|, phase phi(u), dphi/du and Re v over one cycle at pi/4 steps (a figure
    dict: traces on the cached layout, without plotly's per-property validation)."""
    every = max(1, (len(wf.u) - 1) // PLOT_POINTS)  # plotting resolution only
    u = wf.u[::every].tolist()

    def line(y, axes, name, colour, **kw):
        return {"type": "scatter", "mode": "lines", "x": u, "y": np.asarray(y)[::every].tolist(),
                "xaxis": f"x{axes}", "yaxis": f"y{axes}", "name": name,
                "line": {"color": colour, **kw.pop("line", {})}, **kw}

    data = [line(np.abs(wf.f), "", "|f|", "#1f77b4", showlegend=False),
            line(wf.phase, "2", "φ", "#2ca02c", showlegend=False),
            line(wf.dphase, "3", "dφ/du", "#9467bd", showlegend=False)]
    data += [line(snap, "4", f"{k}π/4", f"hsl({int(360 * k / 8)}, 65%, 45%)", showlegend=True,
                  legendgroup="snap", line={"width": 1.5})
             for k, snap in enumerate(wf.snapshots(8))]
    return {"data": data, "layout": {**_inspector_layout(),
                                     "title": {"text": label, "x": 0.01, "font": {"size": 13}}}}
