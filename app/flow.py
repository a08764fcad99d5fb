"""The loci in u_e at c = 0 (pinned-free beam and cantilever) and picking an eigenvalue on them.

The figure of a beta is built once per app; a click on it names (bc, mode, u_e), which the
inspector (app.point) shows instead of the selection's eigenvalue until the selection changes.
"""
from __future__ import annotations

import functools
import logging
import math
import time
from dataclasses import replace

import numpy as np
from dash import ClientsideFunction, Input, Output, State, dcc, html, no_update
from dash.exceptions import PreventUpdate
from plotly.subplots import make_subplots

import solver

from . import jobs
from .common import selection_answer, selection_of, selection_outputs, travelling_eigenpair
from .figures import GRAPH_CONFIG, MARGIN, SYM, TEMPLATE, branch_colour, branch_rank, placeholder
from .query import END_NAMES, MODE_RE, Selection, parse_pick, pick_text
from .style import AXIS_TITLES, CRITICAL_COLOUR, subplot_titles

__all__ = ["ready", "flow_argand", "flow_sample", "click_flow", "pick_of", "eigenpair", "label", "flow_view",
           "flow_job_view", "flow_pick_view", "flow_click_view", "pick_dict", "tab", "register", "FLOW_BCS", "BC_NAMES"]

log = logging.getLogger("app")
FLOW_BCS = ("pinned", "cantilever")  #: the c = 0 beams of the loci in u_e (moment, angle laws)
BC_NAMES = {"pinned": "pinned-free beam", "cantilever": "cantilever"}


def flow_sample(flow: dict | None, bc: str, mode: str, u_e: float):
    """(omega, u_e, mode) of the loci-in-u_e sample named by a click (bc, mode, u_e), or None.

    A crossing of the axis (a flow limit) at that u_e is taken exactly; otherwise the sample
    of a locus of that branch nearest u_e, provided u_e lies within that locus' range.
    """
    if not flow or bc not in FLOW_BCS or not isinstance(flow.get(bc), dict):
        return None
    data = flow[bc]
    for x in data.get("crossings", []):
        if x["mode"] == mode and abs(x["u_e"] - u_e) <= 1e-9 * max(1.0, abs(u_e)):
            return complex(*x["omega"]), float(x["u_e"]), mode
    best = None
    for lc in data.get("loci", []):
        if lc["mode"] != mode or not lc["u_e"]:
            continue
        v = np.asarray(lc["u_e"], dtype=float)
        tol = 1e-9 * max(1.0, abs(u_e))
        if not v.min() - tol <= u_e <= v.max() + tol:
            continue
        k = int(np.argmin(np.abs(v - u_e)))
        score = (abs(v[k] - u_e), lc["on_axis"])
        if best is None or score < best[0]:
            best = (score, complex(*lc["omega"][k]), float(v[k]))
    if best is None:
        return None
    return best[1], best[2], mode


@functools.lru_cache(maxsize=1)
def _flow_layout() -> dict:
    """The two panels' layout, the same for every flow (built once: make_subplots is slow, ~25 ms
    a call); shared, never changed: a figure takes a shallow copy."""
    # the subplot titles on two lines: a panel is about 150 px wide on a phone
    layout = make_subplots(rows=1, cols=2, horizontal_spacing=0.16, subplot_titles=(
        "pinned-free beam<br>(moment laws)", "cantilever<br>(angle laws)")).to_plotly_json()["layout"]
    subplot_titles(layout)
    for n in ("", "2"):
        layout[f"xaxis{n}"].update(title=dict(text=AXIS_TITLES["re_omega"]), range=list(RE_RANGE))
        layout[f"yaxis{n}"].update(title=dict(text="Im ω"))
    layout.update(template=TEMPLATE, margin=dict(MARGIN, t=78, b=150), clickmode="event", uirevision="flow",
                  legend=dict(orientation="h", x=0, yref="container", y=0, yanchor="bottom"),
                  shapes=[dict(type="line", xref=f"x{n} domain", x0=0, x1=1, yref=f"y{n}", y0=0, y1=0,
                               line=dict(color="#d62728", width=1, dash="dash")) for n in ("", "2")])
    return layout


RE_RANGE = (-5.0, 130.0)  #: the Re omega range of both panels


def flow_argand(flow: dict | None) -> dict:
    """Loci versus u_e at c = 0 for the pinned-free beam and the cantilever (two panels); branch k
    has the colour it has in the Argand diagram in c, and the legend names the branches in order."""
    if not flow:
        return placeholder("no loci")
    traces, seen = [], set()
    for col, bc in ((1, "pinned"), (2, "cantilever")):
        axes = dict(xaxis="x" if col == 1 else "x2", yaxis="y" if col == 1 else "y2")
        data = flow.get(bc) or {"loci": [], "crossings": []}
        for lc in sorted(data["loci"], key=lambda lc: branch_rank(lc["mode"])):
            mode = lc["mode"]
            rank = branch_rank(mode)
            traces.append(dict(
                type="scatter", x=[w[0] for w in lc["omega"]], y=[w[1] for w in lc["omega"]], mode="lines", name=f"k = {mode}", legendgroup=mode,
                showlegend=mode not in seen, legendrank=10 + 20 * rank[0] + rank[1],
                customdata=[[v, mode, bc] for v in lc["u_e"]],
                line=dict(dash="dot" if lc["on_axis"] else "solid", width=2, color=branch_colour(mode)),
                hovertemplate=f"{BC_NAMES[bc]}, branch k = {mode}" + f"<br>{SYM['u_e']} = %{{customdata[0]:.4g}}"
                              "<br>ω = %{x:.5g} %{y:+.5g} i<extra></extra>", **axes))
            seen.add(mode)
        bad = [x for x in data["crossings"] if x["destabilising"]]
        if bad:
            traces.append(dict(
                type="scatter", x=[x["omega"][0] for x in bad], y=[x["omega"][1] for x in bad], mode="markers",
                text=[f"u<sub>e</sub> = {x['u_e']:.4g}" for x in bad],
                customdata=[[x["u_e"], x["mode"], bc] for x in bad], name="flow limit",
                legendgroup="flow limit", showlegend="flow limit" not in seen, legendrank=900,
                marker=dict(symbol="star", size=14, color=CRITICAL_COLOUR),
                hovertemplate="flow limit: %{text}<extra></extra>", **axes))
            seen.add("flow limit")
    layout = dict(_flow_layout())
    # the flow limits' u_e under each panel's title (a label beside a star did not fit a narrow panel)
    layout["annotations"] = [dict(a, text=a["text"] + "<br>" + _limits(flow.get(bc) or {}))
                             for a, bc in zip(layout["annotations"], ("pinned", "cantilever"))]
    return {"data": traces, "layout": layout}


def _limits(data: dict) -> str:
    """The words for a panel's flow limits: '★ u_e = 8.987, 18.12' (or that there is none); more
    than two (an end body's beam): the lowest and the highest (a list of them all ran out of a
    narrow panel; each star says its u_e on hover)."""
    u = sorted(x["u_e"] for x in data.get("crossings", []) if x["destabilising"])
    if len(u) > 2:
        return f"★ {SYM['u_e']} = {u[0]:.4g} … {u[-1]:.4g}"
    return f"★ {SYM['u_e']} = {', '.join(f'{v:.4g}' for v in u)}" if u else "no flow limit"


def click_flow(click) -> tuple[str, str, float] | None:
    """(bc, mode, u_e) of a click on a locus in u_e (customdata [u_e, mode, bc]), or None."""
    try:
        u_e, mode, bc = click["points"][0]["customdata"][:3]
    except (TypeError, KeyError, IndexError, ValueError):
        return None
    if isinstance(u_e, bool) or not isinstance(u_e, (int, float)) or not math.isfinite(u_e) \
            or not 0.0 <= u_e <= 1e3:
        return None
    if not isinstance(mode, str) or not MODE_RE.match(mode):
        return None
    if not isinstance(bc, str) or bc not in FLOW_BCS:
        return None
    return bc, mode, float(u_e)


def pick_of(d, sel: Selection):
    """(bc, mode, u_e) of the flow-pick store (a payload: validated again) for the selection's beta."""
    if not isinstance(d, dict) or d.get("beta") != sel.beta:
        return None
    return click_flow({"points": [{"customdata": [d.get("u_e"), d.get("mode"), d.get("bc")]}]})


def label(bc, u_e, mode, w) -> str:
    return f"{BC_NAMES[bc]}, c = 0, uₑ = {u_e:.5g}: branch k = {mode}, ω = {w.real:.5g} {w.imag:+.4g} i"


def eigenpair(ctx, sel: Selection, bc: str, mode: str, u_e: float):
    """(omega, u_e, mode, Waveform) of a point of the loci in u_e at c = 0, or (None, message)."""
    fl = ctx.data.flow(sel.beta, sel.end)
    if fl is None:
        return None, "waiting for the loci in uₑ…"
    sample = flow_sample(fl, bc, mode, u_e)
    if sample is None:
        return None, f"branch k = {mode} of the {BC_NAMES[bc]} has no point at uₑ = {u_e:.4g}"
    _, ue, m = sample
    return travelling_eigenpair(sample, f"{BC_NAMES[bc]}, branch k = {m} at uₑ = {ue:.4g}, c = 0",
                                lambda w, ue: ctx.data.flow_waveform(bc, replace(sel.point, u_e=ue), w))


def flow_pick_view(trigger, click, selection):
    """(bc, mode, u_e, beta) of a click on the loci in u_e, as the inspector takes it, or None
    when the selection changed instead (the inspector returns to the selection's eigenvalue); a
    click that names no locus point changes nothing."""
    if trigger != "flow":
        return None
    sel = selection_of(selection)
    pick = click_flow(click)
    if sel is None or pick is None:
        raise PreventUpdate
    bc, mode, u_e = pick
    return {"bc": bc, "mode": mode, "u_e": u_e, "beta": sel.beta}


def flow_click_view(click, current, message=None) -> tuple:
    """The selection's outputs (app.common.selection_outputs) for a click on the loci in u_e:
    the eigenvalue picked there (the inspector shows it; the Argand card stays on its tab)."""
    return locus_click_answer(current, message, click_flow(click),
                              lambda cur, pick: replace(cur, pick=pick_text(*pick), tab="u_e"))


def locus_click_answer(current, message, pick, picked) -> tuple:
    """The selection's outputs for a click on a locus (here and in the Argand diagram, app.point):
    picked(cur, pick) is the new selection; a click beside every locus (pick None) says so."""
    cur = selection_of(current)
    if cur is None:
        raise PreventUpdate
    if pick is None:
        return selection_answer(None, ["click a point on a locus to inspect it"], cur, message)
    return selection_answer(picked(cur, pick), [], cur, message)


def pick_dict(sel: Selection) -> dict | None:
    """The selection's pick on the loci in u_e as the inspector takes it (see flow_pick_view)."""
    got = parse_pick(sel.pick) if sel is not None else None
    return None if got is None else {"bc": got[0], "mode": got[1], "u_e": got[2], "beta": sel.beta}


def _beta_ok(beta) -> bool:
    """Whether a payload's beta is one the solver takes."""
    return not isinstance(beta, bool) and isinstance(beta, (int, float)) and solver.BETA_MIN <= beta < 1


def _end_of(token: dict) -> tuple | None:
    """(mu, j, phi) of a payload (0 where it has none: the study's free end), or None if it is not
    an end body the solver takes."""
    end = tuple(token.get(n, 0.0) for n in END_NAMES)
    try:
        solver.EndBody(*end)
    except (TypeError, ValueError):
        return None
    return end


def _shown(beta, end) -> object:
    """What names the figure a page has (the flow-shown store): its beta, and [beta, mu, j, phi]
    with an end body (assets/flutter.js flowAsk compares it)."""
    return beta if not any(end) else [beta, *end]


def flow_view(ctx, surface_key, shown=None, tab="u_e") -> tuple:
    """(flow figure, flow-request, flow-shown); shown: the beta (and end body, _shown) whose
    figure the page has (then nothing is sent again: the loci in u_e depend on beta and the end
    body alone).  Nothing either while another tab than theirs (tab, the Argand card's) is
    shown: the figure is ~430 kB of JSON, and it came with every page load for a tab not shown;
    it is sent when its tab is opened."""
    if not isinstance(surface_key, dict) or tab != "u_e":
        raise PreventUpdate
    beta, end = surface_key.get("beta"), _end_of(surface_key)
    if not _beta_ok(beta) or end is None or _shown(beta, end) == shown:
        raise PreventUpdate
    fig = ctx.figures.get(("flow", beta, *end))
    if fig is None:
        fl = ctx.data.flow(beta, end)
        if fl is not None:  # the loci in u_e of a beta and end body never change: built once
            fig = ctx.figures[("flow", beta, *end)] = flow_argand(fl)
    if fig is not None:
        return fig, no_update, _shown(beta, end)
    fin = dict(zip(END_NAMES, end)) if any(end) else {}
    return placeholder("computing the loci in uₑ…"), {"beta": beta, **fin, "t": time.time()}, None


def flow_job_view(ctx, set_progress, request) -> object:
    if not isinstance(request, dict):
        raise PreventUpdate
    beta, end = request.get("beta"), _end_of(request)
    if not _beta_ok(beta) or end is None:
        raise PreventUpdate
    jobs.started(ctx, "flow", request)
    try:
        fl = ctx.data.compute_flow(beta, progress=lambda i, n: set_progress((str(i), str(n))), end=end)
    except Exception as exc:  # noqa: BLE001
        log.exception("flow loci %s", beta)
        return placeholder(f"the loci in uₑ could not be computed: {exc}")
    return flow_argand(fl)


def tab() -> list:
    """The children of the 'loci in u_e' tab."""
    return [jobs.widget("flow", "the loci in uₑ"),
            dcc.Graph(id="flow", className="graph", style={"height": "440px"},
                      figure=placeholder("loading…"), config=GRAPH_CONFIG),
            html.Div("click a point on a locus to inspect that eigenvalue (c = 0)", className="hint")]


def ready(ctx, sel) -> bool:
    """Whether the result of this feature's background run for the selection is there."""
    return ctx.data.flow(sel.beta, sel.end) is not None


def register(app, ctx) -> None:
    # asked only while its tab is shown and the page has another beta's figure (assets/flutter.js)
    app.clientside_callback(ClientsideFunction("flutter", "flowAsk"), Output("flow-ask", "data"),
                            Input("surface-key", "data"), Input("argand-tabs", "value"), State("flow-shown", "data"),
                            prevent_initial_call=True)

    @app.callback(Output("flow", "figure"), Output("flow-request", "data"), Output("flow-shown", "data"),
                  Input("flow-ask", "data"), State("flow-shown", "data"), prevent_initial_call=True)
    def flow(ask, shown):
        return flow_view(ctx, ask, shown, "u_e")

    @app.callback(*selection_outputs(), Input("flow", "clickData"), State("selection", "data"),
                  State("message", "children"), prevent_initial_call=True)
    def flow_click(click, current, message):
        return flow_click_view(click, current, message)

    @app.callback(Output("flow", "figure", allow_duplicate=True), Input("flow-request", "data"),
                  prevent_initial_call=True, **jobs.background("flow", interval=300))
    def flow_job(set_progress, request):
        return flow_job_view(ctx, set_progress, request)


    jobs.register_watch(app, ctx, "flow", Output("flow", "figure", allow_duplicate=True), ready, placeholder)
