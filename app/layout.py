"""The page: a two-line introduction, the controls and the cards of every feature (no callbacks).

The cards are placed by CSS grid areas (assets/style.css): one column on a phone, two on a
laptop, and on a wide screen the map, the Argand diagram and the 3D beam side by side.
"""
from __future__ import annotations

import uuid

from dash import dcc, html

from . import beam, controls, design, point, surfaces
from .point import mode_options
from .query import DEFAULT

__all__ = ["serve_layout", "INTRO"]

INTRO = ("Where a flexible beam in axial flow, pinned at an actively driven joint, loses stability "
         "under feedback: choose a mechanism, then click the frequency map to pick a point (γ, uₑ).",
         "The Argand diagram shows how its eigenvalues move as the gain c grows; click a locus point to "
         "inspect that eigenpair and watch its waveform in 3D.")

STORES = ("selection", "surface-key", "surface-data", "surface-cached", "point-key", "surface-request", "point-request", "point-token", "argand-key",
          "flow-request", "flow-shown", "current-wave", "compare", "marker-sink", "design-pick", "slider-drag")


def serve_layout(viser_port: int | None = None):
    """The layout for one page load (a fresh session id, so every browser tab has its own beam)."""
    cards = {**surfaces.layout(), **point.layout(mode_options(DEFAULT.mechanism)), **beam.layout(), **design.layout()}
    stores = [dcc.Location(id="url", refresh=False), dcc.Store(id="session", data=uuid.uuid4().hex),
              dcc.Store(id="viser-port", data=viser_port), *(dcc.Store(id=s) for s in STORES)]
    order = ("map", "argand", "beam", "inspector", "metrics", "propulsion", "stability", "design", "units")
    return html.Div([
        *stores,
        html.Header([html.H1("Feedback-induced flutter of a beam in axial flow"),
                     html.P(INTRO[0], className="intro"), html.P(INTRO[1], className="intro"),
                     html.Div(id="message", className="message", role="alert")]),
        html.Div([controls.layout(), html.Div([cards[k] for k in order], className="views")],
                 className="main"),
    ], className="page")
