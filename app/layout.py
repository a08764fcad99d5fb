"""The page: a two-line introduction, the controls and the cards of every feature (no callbacks).

The cards are placed by CSS grid areas (assets/style.css): one column on a phone, two on a
laptop, and on a wide screen the map, the Argand diagram and the 3D beam side by side.
"""
from __future__ import annotations

import uuid
from urllib.parse import urlsplit

import dash
import flask
from dash import dcc, html, no_update
from dash.exceptions import PreventUpdate

from . import beam, controls, design, flow, point, surfaces
from .common import messages, point_token, surface_token, view_of
from .point import mode_options
from .query import DEFAULT, Selection, parse_query, to_query

__all__ = ["serve_layout", "drawn", "app_context", "INTRO"]

INTRO = ("Where a flexible beam in axial flow, pinned at an actively driven joint, loses stability "
         "under feedback: choose a mechanism, then click the frequency map to pick a point (γ, uₑ).",
         "The Argand diagram shows how its eigenvalues move as the gain c grows; click a locus point to "
         "inspect that eigenpair and watch its waveform in 3D.")

STORES = ("selection", "view", "control-change", "surface-key", "point-key", "surface-ask", "surface-data",
          "surface-cached", "surface-request", "point-request", "point-token", "argand-key", "flow-ask", "flow-request",
          "flow-shown", "current-wave", "compare", "marker-sink", "slider-drag", "url-check")


def page_address() -> tuple[str, str] | None:
    """(path, query) of the page asking for its layout: from the layout request's Referer (the
    page's own address, sent by the browser with its same-origin requests), or None (no request,
    no Referer, another site's)."""
    if not flask.has_request_context():
        return None
    ref = flask.request.referrer
    try:
        parts = urlsplit(ref) if ref else None
    except ValueError:
        return None
    if parts is None or parts.netloc != flask.request.host:
        return None
    return parts.path or "/", "?" + parts.query if parts.query else ""


def app_context():
    """The Context of the Dash app serving this request (app.ctx, see app.server.create_app), or None."""
    if not flask.has_request_context():
        return None
    try:
        return getattr(dash.get_app(), "ctx", None)
    except Exception:  # noqa: BLE001 - no app: nothing drawn in the layout
        return None


def drawn(ctx, sel: Selection, session: str) -> dict | None:
    """{(id, prop): value} of the page showing sel as its callbacks would draw it, if all of it is
    at hand (the atlas' surfaces, the memoised loci, the loci in u_e if their tab is shown), else
    None (the features' callbacks then draw it).  The 3D view of `session` shows the inspected
    eigenpair (as the inspector's callback does)."""
    selection, skey = sel.to_dict(), surface_token(sel)
    try:
        *figs, status, request = surfaces.surfaces_view(ctx, skey, selection)
        if request is not no_update:
            return None
        fig, rows, pstatus, prequest, token = point.point_view(ctx, selection, compute=False)
        if token is None:
            return None
        flow_fig = None
        if sel.tab == "u_e":
            flow_fig, frequest, _ = flow.flow_view(ctx, skey, None, "u_e")
            if frequest is not no_update:
                return None
        ifig, itext, current = point.inspector_view(ctx, selection, None, session, None, compute=False)
    except PreventUpdate:
        return None
    out = {("selection", "data"): selection, ("view", "data"): view_of(sel), ("surface-key", "data"): skey,
           ("point-key", "data"): point_token(sel), ("surface-data", "data"): surfaces.surface_data(skey, figs, status),
           ("surface-status", "children"): status, ("argand", "figure"): fig, ("metrics", "children"): rows,
           ("point-status", "children"): pstatus, ("argand-key", "data"): token, ("inspector", "figure"): ifig,
           ("inspector-text", "children"): itext, ("current-wave", "data"): current}
    if flow_fig is not None:
        out.update({("flow", "figure"): flow_fig, ("flow-shown", "data"): sel.beta})
    return out


def serve_layout(viser_port: int | None = None, address: tuple[str, str] | None = None, ctx=None):
    """The layout for one page load (a fresh session id, so every browser tab has its own beam),
    showing the selection of the page's address ((path, query); by default page_address()).

    The controls show the address' selection and the `boot` store holds it with its canonical
    query.  With the app's context (ctx; by default the app serving the request) and the
    selection's results at hand, the layout holds the page's figures and stores (drawn): no
    callback runs as the page loads.  Otherwise the page's clientside boot puts the selection
    in the features' stores at once, so that they ask for the page's figures without the
    controls' callback's round trip.  Where the address is not canonical (a query put right, the
    message says why) or not known (no Referer: `boot` is None), the boot has the controls'
    callback read the address (url-check)."""
    address = page_address() if address is None else address
    sel, msgs = parse_query(address[1]) if address is not None else (DEFAULT, [])
    session = uuid.uuid4().hex
    ctx = ctx if ctx is not None else app_context()
    shown = drawn(ctx, sel, session) if ctx is not None and address is not None else None
    boot = None if address is None else {
        "query": to_query(sel), "selection": sel.to_dict(), "view": view_of(sel), "surface-key": surface_token(sel),
        "point-key": point_token(sel), **({"drawn": True} if shown else {})}
    # the address as the page has it: dcc.Location then sets no prop as it mounts (which would
    # call the controls' callback)
    url = dcc.Location(id="url", refresh=False, **({} if address is None else
                                                    {"pathname": address[0], "search": address[1]}))
    cards = {**surfaces.layout(), **beam.layout(), **design.layout(),
             **point.layout(mode_options(sel.mechanism, sel.mode), sel.mode or "crossing", sel.tab)}
    stores = [url, dcc.Store(id="session", data=session), dcc.Store(id="viser-port", data=viser_port),
              dcc.Store(id="boot", data=boot), *(dcc.Store(id=s) for s in STORES)]
    order = ("map", "argand", "beam", "inspector", "metrics", "propulsion", "stability", "design", "units")
    page = html.Div([
        *stores,
        html.Header([html.H1("Feedback-induced flutter of a beam in axial flow"),
                     html.P(INTRO[0], className="intro"), html.P(INTRO[1], className="intro"),
                     html.Div(messages(msgs), id="message", className="message", role="alert")]),
        html.Div([controls.layout(sel), html.Div([cards[k] for k in order], className="views")],
                 className="main"),
    ], className="page")
    if shown:
        for c in page._traverse():
            for prop, value in ((p, v) for (i, p), v in shown.items() if i == getattr(c, "id", None)):
                setattr(c, prop, value)
    return page
