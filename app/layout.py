"""The page: controls on the left, the six views in a grid (no callbacks here)."""
from __future__ import annotations

import uuid

from dash import dcc, html

import solver

from .figures import placeholder
from .query import DEFAULT

__all__ = ["serve_layout", "case_options", "mode_options", "slider_marks"]

SIGN_LABELS = {"+": "+ (positive gain)", "-": "− (negative gain)"}


def case_options() -> list[dict]:
    opts = [{"label": f"{n}: {m.actuation}/{m.sensing}/{m.sign}", "value": n}
            for n, m in solver.CASES.items()]
    return opts + [{"label": "other (choose below)", "value": "custom"}]


def mode_options(mech: solver.Mechanism, current: str | None = None) -> list[dict]:
    """The inspector's branch choices: the critical crossing, then branches k of the c = 0 beam."""
    first = 0 if mech.law.bc == "pinned" else 1
    labels = [str(k) for k in range(first, first + solver.default_branches(mech.law))]
    if current and current not in labels:
        labels.append(current)
    return [{"label": "critical crossing", "value": "crossing"}] + \
           [{"label": f"branch k = {k}", "value": k} for k in labels]


def slider_marks(lo: float, hi: float, count: int = 5) -> dict:
    step = (hi - lo) / (count - 1)
    return {round(lo + i * step, 2): f"{lo + i * step:.3g}" for i in range(count)}


def _card(title, *children, cls=""):
    return html.Section([html.H2(title), *children], className=f"card {cls}".strip())


def _job(prefix: str, what: str):
    """Progress bar, status and cancel button of a background computation, and the stores that
    notice a run ending without a result ({prefix}-running, {prefix}-watch)."""
    return html.Div([
        dcc.Store(id=f"{prefix}-running"), dcc.Store(id=f"{prefix}-watch"),
        html.Progress(id=f"{prefix}-progress", value="0", max="1"),
        html.Span(f"computing {what}…", className="busy-text"),
        html.Button("Cancel", id=f"{prefix}-cancel", n_clicks=0, disabled=True, className="cancel"),
    ], id=f"{prefix}-busy", className="job", style={"visibility": "hidden"})


def _graph(gid, height, markers=1, **kw):
    """A graph that starts as a placeholder with its marker traces (so patches always apply)."""
    return dcc.Graph(id=gid, style={"height": f"{height}px"}, figure=placeholder("loading…", markers),
                     config={"displaylogo": False, "scrollZoom": False}, **kw)


def serve_layout(viser_port: int | None = None):
    """The layout for one page load (a fresh session id, so every browser tab has its own beam)."""
    sel = DEFAULT
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    session = uuid.uuid4().hex
    stores = [dcc.Location(id="url", refresh=False), dcc.Store(id="session", data=session),
              dcc.Store(id="viser-port", data=viser_port), dcc.Store(id="selection"),
              dcc.Store(id="surface-key"), dcc.Store(id="surface-request"),
              dcc.Store(id="point-request"), dcc.Store(id="point-token"),
              dcc.Store(id="flow-request"), dcc.Store(id="flow-pick"), dcc.Store(id="current-wave"), dcc.Store(id="compare")]
    controls = html.Aside([
        html.H2("Mechanism"),
        html.Label("reference case", htmlFor="case"),
        dcc.RadioItems(id="case", options=case_options(), value=3, className="cases"),
        html.Div([
            dcc.Dropdown(id="actuation", options=list(solver.ACTUATIONS), value=sel.actuation,
                         clearable=False, searchable=False),
            dcc.Dropdown(id="sensing", options=list(solver.SENSINGS), value=sel.sensing,
                         clearable=False, searchable=False),
            dcc.Dropdown(id="sign", options=[{"label": v, "value": k} for k, v in SIGN_LABELS.items()],
                         value=sel.sign, clearable=False, searchable=False),
        ], className="mech-any", title="any of the 12 mechanisms: actuation, sensing, sign of c"),
        html.H2("Point"),
        html.Label("γ: sensor position"),
        dcc.Slider(id="gamma", min=g0, max=g1, step=0.01, value=sel.gamma, marks=slider_marks(g0, g1),
                   tooltip={"placement": "bottom", "always_visible": True}, updatemode="mouseup"),
        html.Label("u_e: flow speed"),
        dcc.Slider(id="u_e", min=u0, max=u1, step=0.1, value=sel.u_e, marks=slider_marks(u0, u1),
                   tooltip={"placement": "bottom", "always_visible": True}, updatemode="mouseup"),
        html.Label("β: mass fraction (reference 0.9822)", htmlFor="beta"),
        dcc.Input(id="beta", type="number", value=sel.beta, min=0.0001, max=0.9999, step="any",
                  debounce=True, className="beta"),
        html.Div("a non-default β is computed, not read from the atlas", className="hint"),
        html.H2("Inspector"),
        html.Label("branch / mode", htmlFor="mode"),
        dcc.Dropdown(id="mode", options=mode_options(sel.mechanism), value="crossing", clearable=False),
        html.Div("or click a point on a locus", className="hint"),
        html.Div(id="surface-status", className="status"),
    ], className="controls")
    views = html.Div([
        _card("Critical frequency", _job("surface", "the surfaces"),
              dcc.Loading(_graph("freq-map", 470), type="dot", delay_show=600),
              html.Div("click the map to select (γ, u_e)", className="hint")),
        _card("Critical gain", dcc.Loading(_graph("stability", 470), type="dot", delay_show=600)),
        _card("Argand diagram", _job("point", "the loci"), html.Div(id="point-status", className="warn"),
              dcc.Tabs(id="argand-tabs", value="c", children=[
            dcc.Tab(label="loci in c at the point", value="c", children=[_graph("argand", 470)]),
            dcc.Tab(label="loci in u_e at c = 0", value="u_e", children=[
                _job("flow", "the loci in u_e"), _graph("flow", 440),
                html.Div("click a point on a locus to inspect that eigenvalue (c = 0)",
                         className="hint")]),
        ])),
        _card("Inspector", html.Div(id="inspector-text", className="inspector-text"),
              html.Button("Pin as comparison for the 3D view", id="pin", n_clicks=0),
              _graph("inspector", 520)),
        _card("Propulsion at the critical point", html.Div([
            html.Table(id="metrics", className="metrics"),
            html.Div(_graph("propulsion", 330, markers=2), className="grow")], className="row"),
            cls="wide"),
        _card("3D waveform (viser)", html.Iframe(id="beam-frame", className="beam-frame",
                                         title="3D waveform (viser)"),
              html.Div("animation, phase, amplitude, aspect ratio and overlay: panel on the right "
                       "of the 3D view", className="hint"), cls="wide"),
    ], className="views")
    return html.Div([
        *stores,
        html.Header([html.H1("Feedback-induced flutter of a beam in axial flow"),
                     html.Div(id="message", className="message", role="alert")]),
        html.Div([controls, views], className="main"),
    ], className="page")
