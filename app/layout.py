"""The page: a two-line introduction, the controls and the cards of every feature (no callbacks).

The cards are placed by CSS grid areas (assets/style.css): one column on a phone, two on a
laptop, and on a wide screen the map, the Argand diagram and the 3D beam side by side.
"""
from __future__ import annotations

import uuid
from urllib.parse import urlsplit

import flask
from dash import dcc, html

from . import beam, controls, design, endbody, point, simulate, surfaces
from .common import messages, point_token, surface_token, view_of
from .point import mode_choice
from .query import DEFAULT, parse_query, to_query

__all__ = ["serve_layout", "INTRO"]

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


def serve_layout(viser_port: int | None = None, address: tuple[str, str] | None = None):
    """The layout for one page load (a fresh session id, so every browser tab has its own beam),
    showing the selection of the page's address ((path, query); by default page_address()).

    The controls show the address' selection and the `boot` store holds it with its canonical
    query and view: the page's clientside boot puts them in the features' stores at once, so
    that they ask for the page's figures without the controls' callback's round trip (the
    figures are not built into the layout: the page loads plotly.js while the server answers
    its callbacks; a layout holding the figures was slower in bench/browser.py).  Where the
    address is not canonical (a query put right, the message says why) or not known (no
    Referer: `boot` is None), the boot has the controls' callback read the address (url-check)."""
    address = page_address() if address is None else address
    sel, msgs = parse_query(address[1]) if address is not None else (DEFAULT, [])
    boot = None if address is None else {
        "query": to_query(sel), "selection": sel.to_dict(), "view": view_of(sel), "surface-key": surface_token(sel),
        "point-key": point_token(sel)}
    # the address as the page has it: dcc.Location then sets no prop as it mounts (which would
    # call the controls' callback)
    url = dcc.Location(id="url", refresh=False, **({} if address is None else
                                                    {"pathname": address[0], "search": address[1]}))
    cards = {**surfaces.layout(), **beam.layout(), **design.layout(), **endbody.layout(sel),
             **point.layout(*mode_choice(sel), sel.tab), **simulate.layout(sel)}
    stores = [url, dcc.Store(id="session", data=uuid.uuid4().hex), dcc.Store(id="viser-port", data=viser_port),
              dcc.Store(id="boot", data=boot), *(dcc.Store(id=s) for s in STORES)]
    order = ("map", "argand", "beam", "inspector", "metrics", "propulsion", "stability", "design", "units", "endbody",
             "simulate")
    return html.Div([
        *stores,
        html.Header([html.H1("Feedback-induced flutter of a beam in axial flow"),
                     html.P(INTRO[0], className="intro"), html.P(INTRO[1], className="intro"),
                     html.Div(messages(msgs), id="message", className="message", role="alert")]),
        html.Div([controls.layout(sel), html.Div([cards[k] for k in order], className="views")],
                 className="main"),
    ], className="page")
