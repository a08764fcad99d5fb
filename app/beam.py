"""The 3D view: the session's beam in viser, embedded as a frame, and what it shows.

`show` hands the inspected eigenpair (and the pinned comparison) to the app's scenes at once:
app.beam3d.BeamScenes in this process, or a BeamBus read by the launcher's viser server.
"""
from __future__ import annotations

from dash import ClientsideFunction, Input, Output, html

from .beam3d import SESSION_RE

__all__ = ["show", "layout", "register"]


def show(ctx, session, wave, compare=None) -> None:
    """Show wave (and compare) in the 3D view of `session` (a page's id), if there is one."""
    if ctx.beams is not None and isinstance(session, str) and SESSION_RE.match(session):
        ctx.beams.show(session, wave, compare)


def layout() -> dict:
    return {"beam": html.Section([
        html.H2("3D waveform (viser)"),
        html.Iframe(id="beam-frame", className="beam-frame", title="3D waveform (viser)"),
        html.Div("play/pause, speed, phase, amplitude, aspect ratio and the comparison overlay: "
                 "\u201canimation and overlay\u201d in the 3D view's panel", className="hint"),
    ], className="card area-beam")}


def register(app, ctx) -> None:
    # the address is set once the page's figures are drawn (assets/flutter.js)
    app.clientside_callback(ClientsideFunction("flutter", "frame"),
                            Output("beam-frame", "src"), Input("session", "data"), Input("viser-port", "data"))
