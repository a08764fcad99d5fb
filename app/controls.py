"""The controls: mechanism, point (gamma, u_e) and beta, and the address (URL query).

Every feature changes the selection by its own callback (the controls and the address here,
a click on a map in app.surfaces, on a locus in app.point and app.flow, a design candidate in
app.design), each with the outputs of app.common.selection_outputs: the `selection` store
(everything), the `view` (what the controls show: put into them by small clientside callbacks,
assets/controls.js, each owning its controls), and the keys that change only when a surface
(`surface-key`) or a point (`point-key`) changes, so that picking another eigenvalue sends no
surface and no Argand diagram again.
"""
from __future__ import annotations

from dataclasses import replace

from dash import ClientsideFunction, Input, Output, State, dcc, html
from dash.exceptions import PreventUpdate

import solver

from .common import point_text, selection_answer, selection_of, selection_outputs, slider_marks
from .query import DEFAULT, TABS, Selection, end_of, from_controls, parse_query, to_query

__all__ = ["controls_selection", "select_view", "case_options", "case_name", "slider_marks", "point_text",
           "layout", "register", "SENSING_WORDS", "CONTROLS"]

SIGN_LABELS = {"+": "+ (positive gain)", "-": "− (negative gain)"}
SENSING_WORDS = {"curvature": "curvature", "slope": "slope", "displacement": "displacement"}


def case_name(n: int) -> str:
    """'Case 1: moment from curvature, c < 0': a reference case named by its law."""
    m = solver.CASES[n]
    return f"Case {n}: {m.actuation} from {SENSING_WORDS[m.sensing]}, c {'>' if m.sign == '+' else '<'} 0"


def case_options() -> list[dict]:
    opts = [{"label": case_name(n), "value": n} for n in solver.CASES]
    return opts + [{"label": "other (choose below)", "value": "custom"}]


#: the controls whose changes reach the selection through the `control-change` store (the
#: page's clientside `controls.change`, assets/controls.js: a value the selection shows already,
#: put there by the page itself, is no change and never leaves the browser)
CONTROLS = ("url", "case", "actuation", "sensing", "sign", "gamma", "u_e", "beta", "mode", "tab")


def controls_selection(change, cur: Selection | None) -> tuple[Selection, list[str], bool]:
    """(Selection, messages, show) after the controls' change {name: value} (names of CONTROLS;
    a payload: never trusted) to the page's selection cur; show: the view is sent even if the
    selection does not change (a control shows something else: it is put back).

    The address (url) is read as it is; a control changes only what it names, the rest of cur
    is kept exactly (one rule, app.query: only a slider's own value is snapped to its step).
    A change of mechanism keeps the point where the new domain allows it; nothing moved keeps
    the inspected eigenvalue; any change but the tab's returns the loci in u_e to the
    selection's eigenvalue."""
    change = change if isinstance(change, dict) else {}
    if "url" in change or cur is None:
        sel, msgs = parse_query(change.get("url"))
        return sel, msgs, to_query(sel) != (change.get("url") or "?")  # an address put right: shown
    if "tab" in change and not set(change) & set(CONTROLS[:-1]):  # the tab alone
        tab = change.get("tab")
        return replace(cur, tab=tab if tab in TABS else cur.tab), [], tab not in TABS
    if "mode" in change:
        sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign, cur.gamma, cur.u_e,
                                  cur.beta, change.get("mode"), **end_of(cur), snap=())
        return replace(sel, tab=cur.tab, pick=None), msgs, bool(msgs)
    mech = {n: change.get(n, getattr(cur, n)) for n in ("actuation", "sensing", "sign")}
    case = None if set(change) & set(mech) else change.get("case", cur.case)
    snap = tuple(n for n in ("gamma", "u_e") if n in change)
    sel, msgs = from_controls(None if case == "custom" else case, *mech.values(),
                              change.get("gamma", cur.gamma), change.get("u_e", cur.u_e),
                              change.get("beta", cur.beta), **end_of(cur), snap=snap)
    if sel.point == cur.point:  # nothing moved: the inspected eigenvalue is kept
        shown = {**cur.to_dict(), "case": cur.case if cur.case is not None else "custom"}
        put_back = any(v != shown.get(n) for n, v in change.items() if n != "t")  # a control shows another value
        return cur, msgs, bool(msgs) or put_back
    return replace(sel, tab=cur.tab), msgs, bool(msgs)


def select_view(change, current, message=None) -> tuple:
    """The outputs of the controls' callback (app.common.selection_outputs) for a change of the
    controls (see controls_selection) to the page's selection `current` (its store)."""
    if not isinstance(change, dict):
        raise PreventUpdate
    cur = selection_of(current)
    sel, msgs, show = controls_selection(change, cur)
    return selection_answer(sel, msgs, cur, message, show)


def layout(sel: Selection = DEFAULT) -> html.Aside:
    """The controls (mechanism, point and beta) showing sel."""
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    slider = dict(updatemode="mouseup", tooltip={"placement": "top", "always_visible": False})
    return html.Aside([
        html.H2("Mechanism"),
        html.Label("reference case", htmlFor="case"),
        dcc.RadioItems(id="case", options=case_options(), value=sel.case if sel.case is not None else "custom",
                       className="cases"),
        html.Div([
            dcc.Dropdown(id="actuation", options=list(solver.ACTUATIONS), value=sel.actuation,
                         clearable=False, searchable=False),
            dcc.Dropdown(id="sensing", options=list(solver.SENSINGS), value=sel.sensing,
                         clearable=False, searchable=False),
            dcc.Dropdown(id="sign", options=[{"label": v, "value": k} for k, v in SIGN_LABELS.items()],
                         value=sel.sign, clearable=False, searchable=False),
        ], className="mech-any", title="any of the 12 mechanisms: actuation, sensing, sign of c"),
        html.H2("Point"),
        html.Label("γ: sensor position", htmlFor="gamma"),
        dcc.Slider(id="gamma", min=g0, max=g1, step=0.01, value=sel.gamma, marks=slider_marks(g0, g1),
                   **slider),
        html.Label(["u", html.Sub("e"), ": flow speed"], htmlFor="u_e"),
        dcc.Slider(id="u_e", min=u0, max=u1, step=0.1, value=sel.u_e, marks=slider_marks(u0, u1), **slider),
        html.Div(point_text(sel), id="point-text", className="hint"),
        html.Label("β: mass fraction (reference 0.9822)", htmlFor="beta"),
        dcc.Input(id="beta", type="number", value=sel.beta, min=solver.BETA_MIN, max=0.999999, step="any",
                  debounce=True, className="beta"),
        html.Div("a non-default β is computed, not read from the atlas", className="hint"),
    ], className="controls")


def register(app, ctx) -> None:
    # each control's change, unless the page put it there (the view's value), as control-change
    app.clientside_callback(ClientsideFunction("controls", "change"), Output("control-change", "data"),
                            Input("url", "search"), Input("url-check", "data"),
                            *[Input(n, "value") for n in CONTROLS[1:-1]], Input("argand-tabs", "value"),
                            State("view", "data"), prevent_initial_call=True)

    @app.callback(*selection_outputs(), Input("control-change", "data"), State("selection", "data"),
                  State("message", "children"), prevent_initial_call=True)
    def select(change, current, message):
        return select_view(change, current, message)

    # the view into the controls (each value only where the control shows another)
    app.clientside_callback(ClientsideFunction("controls", "mechanism"), Output("case", "value"),
                            Output("actuation", "value"), Output("sensing", "value"), Output("sign", "value"),
                            Input("view", "data"), State("case", "value"), State("actuation", "value"),
                            State("sensing", "value"), State("sign", "value"), prevent_initial_call=True)
    for name in ("gamma", "u_e"):
        app.clientside_callback(ClientsideFunction("controls", "slider"), Output(name, "value"),
                                Output(name, "min"), Output(name, "max"), Output(name, "marks"),
                                Input("view", "data"), State(name, "id"), State(name, "value"),
                                State(name, "min"), State(name, "max"), prevent_initial_call=True)
    app.clientside_callback(ClientsideFunction("controls", "point"), Output("url", "search"), Output("beta", "value"),
                            Output("point-text", "children"), Input("view", "data"), State("url", "search"),
                            State("beta", "value"), State("point-text", "children"), prevent_initial_call=True)

    # once, at the page's load: the selection of the layout (layout.serve_layout's boot) into the
    # features' stores, and where the page's address is not the layout's canonical query (or the
    # layout did not know it), the controls' callback reads the address (url-check)
    app.clientside_callback(ClientsideFunction("controls", "boot"), Output("selection", "data", allow_duplicate=True),
                            Output("view", "data", allow_duplicate=True), Output("surface-key", "data", allow_duplicate=True),
                            Output("point-key", "data", allow_duplicate=True), Output("url-check", "data"),
                            Input("boot", "data"), prevent_initial_call="initial_duplicate")
