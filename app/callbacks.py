"""Callbacks: parse the input, ask `app.data` (the solver), draw with `app.figures`.

Each callback is a thin wrapper around a plain function (`*_view`) that unit
tests call directly.  Work past a second (a surface at a non-default beta or
without the atlas, the loci at a new point, the loci in u_e at a new beta)
goes to a background callback with progress and cancel; the fast callback
answers at once from the atlas or the on-disk memo and otherwise files a
request for the background one.
"""
from __future__ import annotations

import logging
import math
import os
import time

from dash import Input, Output, Patch, State, callback, clientside_callback, ctx, html, no_update
from dash.exceptions import PreventUpdate

import solver

from . import figures
from .beam3d import SESSION_RE, Wave
from .data import band_edges
from .jobs import server_copy
from .layout import mode_options, slider_marks
from .query import MODE_RE, Selection, from_controls, parse_query, to_query

__all__ = ["STATE", "configure", "prewarm", "watch_view", "sync_view", "surfaces_view", "surfaces_job_view", "marker_view",
           "point_view", "point_job_view", "inspector_view", "flow_view", "flow_job_view", "pin_view",
           "click_point", "click_sample", "click_flow", "flow_pick_view"]

log = logging.getLogger("app")
STATE: dict = {"data": None, "beams": None, "figures": {}}
SURFACE_FIGS = 3  # freq-map, stability, propulsion


def configure(data, beams=None) -> None:
    """Set the data source (app.data.Data) and the viser scenes (app.beam3d.BeamScenes)."""
    STATE["data"], STATE["beams"], STATE["figures"] = data, beams, {}


def _data():
    return STATE["data"]


def prewarm() -> int:
    """Build the figures of every atlas surface (and the loci in u_e, if memoised) now, so that
    no request pays for it; returns how many surfaces were built."""
    atlas, _ = _data().atlas()
    for r in (atlas or {}).values():
        _surface_figures(r, None, r.beta)
    flow_view({"beta": solver.BETA_REF})
    return len(atlas or {})


def _triggered_id():
    """The id of the input that fired (ctx.triggered_id), or None if the request's
    changedPropIds are not Dash's (a forged payload makes Dash's parser raise)."""
    try:
        return ctx.triggered_id
    except Exception:  # noqa: BLE001 - AttributeError, JSONDecodeError, ...
        return None


def _msg(lines) -> list:
    return [html.Div(m) for m in lines]


def _selection(d) -> Selection | None:
    """A Selection from the selection store (a callback payload: validated again)."""
    if not isinstance(d, dict):
        return None
    sel, msgs = from_controls(None, d.get("actuation"), d.get("sensing"), d.get("sign"), d.get("gamma"),
                              d.get("u_e"), d.get("beta"), d.get("mode"), d.get("c"))
    return None if msgs else sel


def _title(sel_or_key, beta) -> str:
    key = sel_or_key if isinstance(sel_or_key, str) else sel_or_key.key
    b = "" if beta == solver.BETA_REF else f", β = {beta:g}"
    return f"{key}{b}"


def _background(prefix: str, interval: int) -> dict:
    """The keywords of a background callback driving the job widgets of layout._job(prefix):
    progress bar, cancel button, busy indicator and the running store the watch listens to."""
    return dict(background=True, interval=interval,
                progress=[Output(f"{prefix}-progress", "value"), Output(f"{prefix}-progress", "max")],
                running=[(Output(f"{prefix}-cancel", "disabled"), False, True),
                         (Output(f"{prefix}-busy", "style"), {"visibility": "visible"},
                          {"visibility": "hidden"}),
                         (Output(f"{prefix}-running", "data"), True, False)],
                cancel=[Input(f"{prefix}-cancel", "n_clicks")])


# --- the selection: URL <-> controls <-> clicks -------------------------------------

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
    if not isinstance(bc, str) or bc not in figures.FLOW_BCS:
        return None
    return bc, mode, float(u_e)


def sync_view(trigger, search, case, actuation, sensing, sign, gamma, u_e, beta, mode,
              map_click=None, argand_click=None, current=None, surface_key=None) -> tuple:
    """Outputs of the selection callback; trigger is the id of the input that fired."""
    msgs: list[str] = []
    cur = _selection(current)
    if trigger in (None, "url") or cur is None:
        sel, msgs = parse_query(search)
    elif trigger in ("freq-map", "stability", "propulsion"):
        pt = click_point(map_click)
        if pt is None:
            sel, msgs = cur, ["could not read the clicked point; the selection is unchanged"]
        else:
            sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign,
                                      pt[0], pt[1], cur.beta)
    elif trigger == "argand":
        pick = click_sample(argand_click)
        if pick is None:
            sel, msgs = cur, ["click a point on a locus to inspect it"]
        else:
            sel = Selection(cur.actuation, cur.sensing, cur.sign, cur.gamma, cur.u_e, cur.beta, *pick)
    elif trigger == "mode":
        sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign,
                                  cur.gamma, cur.u_e, cur.beta, mode)
    else:
        if trigger == "case" and case == "custom":
            case = None
        elif trigger in ("actuation", "sensing", "sign"):
            case = None
        sel, msgs = from_controls(case, actuation, sensing, sign, gamma, u_e, beta)
        if cur is not None and (sel.key, sel.gamma, sel.u_e, sel.beta) == \
                (cur.key, cur.gamma, cur.u_e, cur.beta):
            sel = cur  # nothing moved: keep the inspected eigenvalue
    query = to_query(sel)
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    skey = {"key": sel.key, "beta": sel.beta}
    return (query if query != search else no_update,
            sel.case if sel.case is not None else "custom", sel.actuation, sel.sensing, sel.sign,
            sel.gamma, g0, g1, slider_marks(g0, g1), sel.u_e, u0, u1, slider_marks(u0, u1),
            sel.beta, sel.mode or "crossing", mode_options(sel.mechanism, sel.mode),
            _msg(msgs), sel.to_dict(), skey if skey != surface_key else no_update)


@callback(
    Output("url", "search"), Output("case", "value"), Output("actuation", "value"),
    Output("sensing", "value"), Output("sign", "value"),
    Output("gamma", "value"), Output("gamma", "min"), Output("gamma", "max"), Output("gamma", "marks"),
    Output("u_e", "value"), Output("u_e", "min"), Output("u_e", "max"), Output("u_e", "marks"),
    Output("beta", "value"), Output("mode", "value"), Output("mode", "options"),
    Output("message", "children"), Output("selection", "data"), Output("surface-key", "data"),
    Input("url", "search"), Input("case", "value"), Input("actuation", "value"),
    Input("sensing", "value"), Input("sign", "value"), Input("gamma", "value"), Input("u_e", "value"),
    Input("beta", "value"), Input("mode", "value"), Input("freq-map", "clickData"),
    Input("stability", "clickData"), Input("propulsion", "clickData"), Input("argand", "clickData"),
    State("selection", "data"), State("surface-key", "data"))
def sync(search, case, actuation, sensing, sign, gamma, u_e, beta, mode, map_click, surf_click,
         prop_click, argand_click, current, surface_key):
    trigger = _triggered_id()
    click = {"freq-map": map_click, "stability": surf_click, "propulsion": prop_click}.get(trigger)
    return sync_view(trigger, search, case, actuation, sensing, sign, gamma, u_e, beta, mode,
                     click, argand_click, current, surface_key)


# --- surfaces -----------------------------------------------------------------------------

def _surface_figures(r, sel: Selection | None, beta):
    """(frequency map, stability surface, propulsion maps) of a surface with the selection's
    markers.  The figures without markers are built once per surface and kept (as JSON-able
    dicts) while `r` is the same object (the atlas); the markers are set on a shallow copy."""
    cache = STATE["figures"]
    got = cache.get(("surface", r.mechanism.key, beta))
    if got is None or got[0] is not r:
        edges = band_edges(r.mechanism.law.bc)
        title = _title(r.mechanism.key, beta)
        got = (r, tuple(f.to_plotly_json() for f in (
            figures.frequency_map(r, edges, None, None, f"Critical frequency Ω_cr(γ, u_e): {title}"),
            figures.stability_surface(r, None, None, f"Critical gain |c_cr|(γ, u_e): {title}"),
            figures.propulsion_maps(r, None, None))))
        cache[("surface", r.mechanism.key, beta)] = got
    fmap, stab, prop = got[1]
    if sel is None or sel.key != r.mechanism.key:
        return fmap, stab, prop
    at = {"x": [sel.u_e], "y": [sel.gamma]}
    return (_with_traces(fmap, {0: at}), _with_traces(stab, {0: figures.marker_3d(r, sel.gamma, sel.u_e)}),
            _with_traces(prop, {0: at, 1: at}))


def _with_traces(fig: dict, changes: dict) -> dict:
    """A shallow copy of a figure dict with traces {index: {property: value}} updated."""
    data = list(fig["data"])
    for i, props in changes.items():
        data[i] = {**data[i], **props}
    return {**fig, "data": data}


def _placeholders(text):
    return (figures.placeholder(text), figures.placeholder(text), figures.placeholder(text, markers=2))


def surfaces_view(surface_key, selection) -> tuple:
    """(freq-map, stability, propulsion figures, status, surface-request)."""
    if not isinstance(surface_key, dict):
        raise PreventUpdate
    sel = _selection(selection)
    key, beta = surface_key.get("key"), surface_key.get("beta")
    if sel is None or key != sel.key or beta != sel.beta:
        raise PreventUpdate  # a stale or forged key: the selection decides
    data = _data()
    _, atlas_msg = data.atlas()
    try:
        r, source = data.surface(key, beta)
    except Exception:  # noqa: BLE001 - reported, never a traceback on the page
        log.exception("surface %s %s", key, beta)
        r, source = None, ""
    if r is not None:
        status = ("surfaces from the precomputed atlas" if source == "atlas"
                  else f"surfaces computed on a coarse grid (β = {beta:g})")
        return (*_surface_figures(r, sel, beta), _status(atlas_msg, status), no_update)
    why = (atlas_msg if atlas_msg and beta == solver.BETA_REF
           else f"β = {beta:g} is not the atlas' β: computing the surfaces")
    if data.discarded("surface", key, beta):
        why += "; the stored surfaces were damaged and have been discarded"
    return (*_placeholders("computing the surfaces…"), _status(atlas_msg, why),
            {"key": key, "beta": beta, "t": time.time()})


def _status(atlas_msg, text):
    return [html.Div(text)] + ([html.Div(atlas_msg, className="warn")] if atlas_msg else [])


def surfaces_job_view(set_progress, request, selection) -> tuple:
    if not isinstance(request, dict):
        raise PreventUpdate
    sel = _selection(selection)
    key, beta = request.get("key"), request.get("beta")
    if sel is None or key != sel.key or beta != sel.beta:
        raise PreventUpdate
    data = _data()
    _job_started("surface", request)
    try:
        r = data.compute_surface(key, beta, progress=lambda i, n: set_progress((str(i), str(n))))
    except Exception as exc:  # noqa: BLE001
        log.exception("compute surface %s %s", key, beta)
        text = f"the surfaces could not be computed: {exc}"
        return (*_placeholders(text), text)
    _, atlas_msg = data.atlas()
    return (*_surface_figures(r, sel, beta),
            _status(atlas_msg, _retried(request, f"surfaces computed on a coarse grid (β = {beta:g})")))


@callback(Output("freq-map", "figure"), Output("stability", "figure"), Output("propulsion", "figure"),
          Output("surface-status", "children"), Output("surface-request", "data"),
          Input("surface-key", "data"), State("selection", "data"))
def surfaces(surface_key, selection):
    return surfaces_view(surface_key, selection)


@callback(Output("freq-map", "figure", allow_duplicate=True),
          Output("stability", "figure", allow_duplicate=True),
          Output("propulsion", "figure", allow_duplicate=True),
          Output("surface-status", "children", allow_duplicate=True),
          Input("surface-request", "data"), State("selection", "data"),
          prevent_initial_call=True, **_background("surface", interval=300))
def surfaces_job(set_progress, request, selection):
    return surfaces_job_view(set_progress, request, selection)


def marker_view(selection, surface_key) -> tuple:
    """Patches moving the selected-point markers (trace 0) without resending the surfaces."""
    sel = _selection(selection)
    if sel is None or not isinstance(surface_key, dict) or surface_key.get("key") != sel.key:
        raise PreventUpdate
    r, _ = _data().surface(sel.key, sel.beta)
    p2, p3, pp = Patch(), Patch(), Patch()
    p2["data"][0]["x"], p2["data"][0]["y"] = [sel.u_e], [sel.gamma]
    for k in (0, 1):
        pp["data"][k]["x"], pp["data"][k]["y"] = [sel.u_e], [sel.gamma]
    if r is None:
        return p2, no_update, pp
    m = figures.marker_3d(r, sel.gamma, sel.u_e)
    p3["data"][0]["x"], p3["data"][0]["y"], p3["data"][0]["z"] = m["x"], m["y"], m["z"]
    return p2, p3, pp


@callback(Output("freq-map", "figure", allow_duplicate=True),
          Output("stability", "figure", allow_duplicate=True),
          Output("propulsion", "figure", allow_duplicate=True),
          Input("selection", "data"), State("surface-key", "data"), prevent_initial_call=True)
def marker(selection, surface_key):
    return marker_view(selection, surface_key)


# --- the selected point: critical point, loci -------------------------------------------

def _metrics(point):
    rows = figures.metrics_rows(point)
    return [html.Tr([html.Th(k), html.Td(v)]) for k, v in rows]


def _point_outputs(sel: Selection, pt: dict, atlas_pt: dict | None):
    sample = figures.nearest_sample(pt, sel.mode, sel.c)
    crit = atlas_pt or pt["critical"]
    title = f"Argand diagram, {sel.key} at γ = {sel.gamma:g}, u_e = {sel.u_e:g}"
    if sel.beta != solver.BETA_REF:
        title += f", β = {sel.beta:g}"
    msg = pt["critical"].get("message") or ""
    return figures.argand(pt, sample, title), _metrics(crit), msg


def _token(sel: Selection) -> dict:
    return {"key": sel.key, "gamma": sel.gamma, "u_e": sel.u_e, "beta": sel.beta}


def point_view(selection) -> tuple:
    """(argand figure, metrics rows, point status, point-request, point-token)."""
    sel = _selection(selection)
    if sel is None:
        raise PreventUpdate
    data = _data()
    atlas_pt = data.atlas_point(sel.key, sel.gamma, sel.u_e, sel.beta)
    pt = data.point(sel.key, sel.gamma, sel.u_e, sel.beta)
    if pt is not None:
        fig, rows, msg = _point_outputs(sel, pt, atlas_pt)
        return fig, rows, msg, no_update, _token(sel)
    note = ("the stored loci of this point were damaged and have been discarded; computing them "
            "again" if data.discarded("point", sel.key, sel.gamma, sel.u_e, sel.beta) else "")
    return (figures.placeholder("computing the loci at this point…"),
            _metrics(atlas_pt) if atlas_pt else [html.Tr(html.Td("computing…"))], note,
            {**_token(sel), "t": time.time()}, None)


def point_job_view(set_progress, request, selection) -> tuple:
    sel = _selection(selection)
    if sel is None or not isinstance(request, dict) or \
            {k: request.get(k) for k in ("key", "gamma", "u_e", "beta")} != _token(sel):
        raise PreventUpdate
    data = _data()
    _job_started("point", request)
    try:
        pt = data.compute_point(sel.key, sel.gamma, sel.u_e, sel.beta,
                                progress=lambda i, n: set_progress((str(i), str(n))))
    except Exception as exc:  # noqa: BLE001
        log.exception("compute point %s", sel)
        text = f"the loci could not be computed: {exc}"
        return figures.placeholder(text), [html.Tr(html.Td(text))], text, None
    atlas_pt = data.atlas_point(sel.key, sel.gamma, sel.u_e, sel.beta)
    fig, rows, msg = _point_outputs(sel, pt, atlas_pt)
    return fig, rows, _retried(request, msg), _token(sel)


def _retried(request: dict, msg: str) -> str:
    """msg, noting a result computed on a second or later attempt (see watch_view)."""
    tries = request.get("retry")
    if not isinstance(tries, int) or isinstance(tries, bool) or tries < 1:
        return msg
    note = f"computed on attempt {tries + 1}: an earlier run stopped without a result"
    return f"{msg} ({note})" if msg else note


@callback(Output("argand", "figure"), Output("metrics", "children"), Output("point-status", "children"),
          Output("point-request", "data"), Output("point-token", "data"),
          Input("selection", "data"))
def point(selection):
    return point_view(selection)


@callback(Output("argand", "figure", allow_duplicate=True),
          Output("metrics", "children", allow_duplicate=True),
          Output("point-status", "children", allow_duplicate=True),
          Output("point-token", "data", allow_duplicate=True),
          Input("point-request", "data"), State("selection", "data"),
          prevent_initial_call=True, **_background("point", interval=200))
def point_job(set_progress, request, selection):
    return point_job_view(set_progress, request, selection)


# --- the inspector and the 3D view -------------------------------------------------------

def _eigenpair(sel: Selection, mode, c):
    """(omega, c, mode, Waveform) of a loci sample at the selection, or (None, message)."""
    data = _data()
    pt = data.point(sel.key, sel.gamma, sel.u_e, sel.beta)
    if pt is None:
        return None, "waiting for the loci at this point…"
    sample = figures.nearest_sample(pt, mode, c)
    if sample is None:
        if mode is None:
            kind = pt["critical"].get("kind")
            return None, (f"no crossing to inspect here (kind: {kind}); pick a branch or click a "
                          "point on a locus")
        return None, f"branch k = {mode} is not among the loci at this point"
    w, cs, m = sample
    if not w.real > 0:
        return None, (f"branch k = {m} at c = {cs:.5g}: ω = {w.imag:.5g} i is on the imaginary axis, "
                      "not a travelling wave; pick a point with Re ω > 0")
    try:
        wf = data.waveform(sel.key, sel.gamma, sel.u_e, sel.beta, w, cs)
    except ValueError as exc:
        return None, f"cannot show this eigenpair: {exc}"
    return (w, cs, m, wf), ""


def _label(sel: Selection, w, c, mode) -> str:
    return (f"{sel.key}, γ = {sel.gamma:g}, u_e = {sel.u_e:g}: branch k = {mode}, "
            f"ω = {w.real:.5g} {w.imag:+.4g} i, c = {c:.5g}")


BC_NAMES = {"pinned": "pinned-free beam", "cantilever": "cantilever"}


def _flow_pick(d, sel: Selection):
    """(bc, mode, u_e) of the flow-pick store (a payload: validated again) for the selection's beta."""
    if not isinstance(d, dict) or d.get("beta") != sel.beta:
        return None
    return click_flow({"points": [{"customdata": [d.get("u_e"), d.get("mode"), d.get("bc")]}]})


def _flow_eigenpair(sel: Selection, bc: str, mode: str, u_e: float):
    """(omega, u_e, mode, Waveform) of a point of the loci in u_e at c = 0, or (None, message)."""
    data = _data()
    fl = data.flow(sel.beta)
    if fl is None:
        return None, "waiting for the loci in u_e…"
    sample = figures.flow_sample(fl, bc, mode, u_e)
    if sample is None:
        return None, f"branch k = {mode} of the {BC_NAMES[bc]} has no point at u_e = {u_e:.4g}"
    w, ue, m = sample
    if not w.real > 0:
        return None, (f"{BC_NAMES[bc]}, branch k = {m} at u_e = {ue:.4g}, c = 0: ω = {w.imag:.5g} i "
                      "is on the imaginary axis, not a travelling wave; pick a point with Re ω > 0")
    try:
        wf = data.flow_waveform(bc, sel.sensing, sel.gamma, ue, sel.beta, w)
    except ValueError as exc:
        return None, f"cannot show this eigenpair: {exc}"
    return (w, ue, m, wf), ""


def _wave_text(wf) -> list:
    return [html.Br(), f"k̄ = {wf.k_bar:.4g}, PSF = {wf.psf:.3g}, wave speed = "
            f"{figures._fmt(wf.wave_speed)}, η = {figures._fmt(wf.eta)}, thrust "
            f"{'positive' if wf.positive_thrust else 'negative'}"]


def inspector_view(selection, token, session, compare, flow_pick=None) -> tuple:
    """(inspector figure, text, current-wave) and, as a side effect, the session's 3D beam.

    flow_pick (the flow-pick store: a click on the loci in u_e, session-only) shows that c = 0
    eigenvalue instead of the selection's; it is cleared whenever the selection changes.
    """
    sel = _selection(selection)
    if sel is None:
        raise PreventUpdate
    pick = _flow_pick(flow_pick, sel)
    if pick is not None:
        got, why = _flow_eigenpair(sel, *pick)
        if got is None:
            return figures.placeholder(why, height=520), why, None
        w, ue, mode, wf = got
        c = 0.0
        label = (f"{BC_NAMES[pick[0]]}, c = 0, u_e = {ue:.5g}: branch k = {mode}, "
                 f"ω = {w.real:.5g} {w.imag:+.4g} i")
        text = [html.B(f"branch k = {mode}"), f" of the {BC_NAMES[pick[0]]} (loci in u_e): "
                f"Ω = Re ω = {w.real:.6g}, Im ω = {w.imag:.4g}, c = 0, u_e = {ue:.6g}", *_wave_text(wf)]
        current = None  # not a selection: cannot be pinned
    else:
        if token != _token(sel):
            return figures.placeholder("waiting for the loci at this point…", height=520), \
                "waiting for the loci at this point…", None
        got, why = _eigenpair(sel, sel.mode, sel.c)
        if got is None:
            return figures.placeholder(why, height=520), why, None
        w, c, mode, wf = got
        label = _label(sel, w, c, mode)
        text = [html.B(f"branch k = {mode}"), f": Ω = Re ω = {w.real:.6g}, Im ω = {w.imag:.4g}, "
                f"c = {c:.6g}", *_wave_text(wf)]
        current = {**_token(sel), "mode": sel.mode, "c": sel.c}  # None, None: the crossing
    beams = STATE.get("beams")
    if beams is not None and isinstance(session, str) and SESSION_RE.match(session):
        cmp_wave = None
        pinned = _pinned(compare)
        if pinned is not None:
            got2, _ = _eigenpair(pinned, pinned.mode, pinned.c)
            if got2 is not None:
                cmp_wave = Wave(got2[3].u, got2[3].f, got2[0], got2[1], _label(pinned, *got2[:3]))
        beams.show(session, Wave(wf.u, wf.f, w, c, label), cmp_wave)
    return figures.inspector(wf, label), text, current


def _pinned(compare):
    if not isinstance(compare, dict):
        return None
    return _selection(compare)


def pin_view(n_clicks, current, selection):
    """The pinned comparison: the inspected eigenpair (its selection, mode and c)."""
    sel = _selection(selection)
    if not n_clicks or sel is None or not isinstance(current, dict):
        raise PreventUpdate
    return {**sel.to_dict(), "mode": current.get("mode"), "c": current.get("c")}


@callback(Output("inspector", "figure"), Output("inspector-text", "children"),
          Output("current-wave", "data"),
          Input("selection", "data"), Input("point-token", "data"), Input("compare", "data"),
          Input("flow-pick", "data"), State("session", "data"))
def inspector(selection, token, compare, flow_pick, session):
    return inspector_view(selection, token, session, compare, flow_pick)


@callback(Output("compare", "data"), Input("pin", "n_clicks"), State("current-wave", "data"),
          State("selection", "data"), prevent_initial_call=True)
def pin(n_clicks, current, selection):
    return pin_view(n_clicks, current, selection)


clientside_callback(
    """function(session, port) {
        if (!session || !port) { return ""; }
        var h = window.location.hostname, base = window.location.protocol + "//" + h + ":" + port;
        return base + "/?websocket=" + encodeURIComponent("ws://" + h + ":" + port + "/session/" + session);
    }""",
    Output("beam-frame", "src"), Input("session", "data"), Input("viser-port", "data"))


# --- loci in u_e at c = 0 -------------------------------------------------------------------

def flow_pick_view(trigger, click, selection):
    """The flow-pick store: (bc, mode, u_e, beta) of a click on the loci in u_e (session-only).

    Any change of the selection clears it (the inspector returns to the selection's eigenvalue);
    a click that names no locus point changes nothing.
    """
    if trigger != "flow":
        return None
    sel = _selection(selection)
    pick = click_flow(click)
    if sel is None or pick is None:
        raise PreventUpdate
    bc, mode, u_e = pick
    return {"bc": bc, "mode": mode, "u_e": u_e, "beta": sel.beta}


@callback(Output("flow-pick", "data"), Input("flow", "clickData"), Input("selection", "data"))
def flow_pick(click, selection):
    return flow_pick_view(_triggered_id(), click, selection)


def _beta_ok(beta) -> bool:
    """Whether a payload's beta is one the solver takes."""
    return not isinstance(beta, bool) and isinstance(beta, (int, float)) and solver.BETA_MIN <= beta < 1


def flow_view(surface_key) -> tuple:
    if not isinstance(surface_key, dict):
        raise PreventUpdate
    beta = surface_key.get("beta")
    if not _beta_ok(beta):
        raise PreventUpdate
    fig = STATE["figures"].get(("flow", beta))
    if fig is None:
        fl = _data().flow(beta)
        if fl is not None:  # the loci in u_e of a beta never change: built once
            fig = STATE["figures"][("flow", beta)] = figures.flow_argand(fl).to_plotly_json()
    if fig is not None:
        return fig, no_update
    return figures.placeholder("computing the loci in u_e…"), {"beta": beta, "t": time.time()}


def flow_job_view(set_progress, request) -> object:
    if not isinstance(request, dict):
        raise PreventUpdate
    beta = request.get("beta")
    if not _beta_ok(beta):
        raise PreventUpdate
    _job_started("flow", request)
    try:
        fl = _data().compute_flow(beta, progress=lambda i, n: set_progress((str(i), str(n))))
    except Exception as exc:  # noqa: BLE001
        log.exception("flow loci %s", beta)
        return figures.placeholder(f"the loci in u_e could not be computed: {exc}")
    return figures.flow_argand(fl)


@callback(Output("flow", "figure"), Output("flow-request", "data"), Input("surface-key", "data"))
def flow(surface_key):
    return flow_view(surface_key)


@callback(Output("flow", "figure", allow_duplicate=True), Input("flow-request", "data"),
          prevent_initial_call=True, **_background("flow", interval=300))
def flow_job(set_progress, request):
    return flow_job_view(set_progress, request)


# --- background runs that end without a result -----------------------------------------------

JOB_RETRIES = 2  #: a run whose process ended without a result is started again this many times
JOB_START_WAIT_S = 2.0  #: how long the watch waits for a just-filed run to say it has started
JOB_WHAT = {"surface": "the computation of the surfaces", "point": "the computation of the loci",
            "flow": "the computation of the loci in u_e"}
JOB_TOKENS = {"point": ("key", "gamma", "u_e", "beta"), "surface": ("key", "beta"), "flow": ("beta",)}


def _job_token(kind, request: dict) -> list:
    """What names a run's result: the request's (key, gamma, u_e, beta), (key, beta) or (beta,)."""
    return [request.get(k) for k in JOB_TOKENS[kind]]


def _job_matches(kind, request: dict, sel: Selection) -> bool:
    """Whether a job request (a payload) is the selection's."""
    return _job_token(kind, request) == [getattr(sel, k) for k in JOB_TOKENS[kind]]


def _job_done(kind, sel: Selection) -> bool:
    data = _data()
    if kind == "point":
        return data.point(sel.key, sel.gamma, sel.u_e, sel.beta) is not None
    if kind == "surface":
        return data.surface(sel.key, sel.beta)[0] is not None
    return data.flow(sel.beta) is not None


def _job_started(kind, request: dict) -> None:
    """Note in the memo that this process (a background job) works on `request`."""
    _data().memo_set({"pid": os.getpid(), "t": request.get("t")}, "job", kind, *_job_token(kind, request))


def _job_alive(kind, request: dict) -> bool:
    """Whether a job still works on `request`: its note names a live copy of the server.  A run
    superseded by a newer one ends (running turns False) while the newer one goes on; a run
    filed a moment ago may not have written its note yet: wait JOB_START_WAIT_S for it."""
    end = time.monotonic() + JOB_START_WAIT_S
    while True:
        note = _data().memo_get("job", kind, *_job_token(kind, request))
        if isinstance(note, dict) and note.get("t") == request.get("t"):
            return server_copy(note.get("pid")) is not None
        if time.monotonic() > end:
            return False
        time.sleep(0.1)


def watch_view(kind, running, request, selection, cancels, watch) -> tuple:
    """(request, status, watch) when a background run of `kind` stops (running turns False).

    A run that stopped because the user cancelled it is reported as cancelled.  A run whose
    process ended without a result (killed, out of memory, a worker restart) is filed again, at
    most JOB_RETRIES times, and the status says so; a finished run, or one still at work (a
    newer run replaced an older one), changes nothing.
    """
    if running is not False or not isinstance(request, dict):
        raise PreventUpdate
    count = lambda v: v if isinstance(v, int) and not isinstance(v, bool) and v >= 0 else 0
    seen, cancels = count(watch.get("cancels") if isinstance(watch, dict) else 0), count(cancels)
    what = JOB_WHAT[kind]
    if cancels > seen:
        return no_update, f"{what} was cancelled; change the selection and back to start it again", \
            {"cancels": cancels}
    sel = _selection(selection)
    if sel is None or not _job_matches(kind, request, sel) or _job_done(kind, sel) \
            or _job_alive(kind, request):
        raise PreventUpdate
    tries = count(request.get("retry"))
    if tries >= JOB_RETRIES:
        log.error("%s stopped %d times without a result: %s", what, tries + 1, sel)
        return no_update, (f"{what} stopped {tries + 1} times without a result (see the server log); "
                           "change the selection and back to try again"), no_update
    log.warning("%s stopped without a result, starting it again: %s", what, sel)
    return {**request, "t": time.time(), "retry": tries + 1}, \
        (f"{what} stopped before it finished (its process ended without a result); computing it "
         f"again (attempt {tries + 2} of {JOB_RETRIES + 1})"), no_update


def _watch(kind: str, status: Output, as_status=lambda text: text):
    @callback(Output(f"{kind}-request", "data", allow_duplicate=True), status,
              Output(f"{kind}-watch", "data"), Input(f"{kind}-running", "data"),
              State(f"{kind}-request", "data"), State("selection", "data"),
              State(f"{kind}-cancel", "n_clicks"), State(f"{kind}-watch", "data"),
              prevent_initial_call=True)
    def watch(running, request, selection, cancels, seen):
        req, text, seen = watch_view(kind, running, request, selection, cancels, seen)
        return req, as_status(text), seen


_watch("surface", Output("surface-status", "children", allow_duplicate=True),
       lambda text: html.Div(text, className="warn"))
_watch("point", Output("point-status", "children", allow_duplicate=True))
_watch("flow", Output("flow", "figure", allow_duplicate=True), figures.placeholder)
