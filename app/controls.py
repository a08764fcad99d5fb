"""The selection: URL query <-> controls <-> clicks on the figures, in one callback.

`sync_view` turns whichever input fired into a validated Selection and writes it back to the
URL, the controls and the stores the features listen to: `selection` (everything), and the
keys that change only when a surface (`surface-key`) or a point (`point-key`) changes, so that
picking another eigenvalue sends no surface and no Argand diagram again.
"""
from __future__ import annotations

import math
from dataclasses import replace

from dash import Input, Output, State, dcc, html, no_update

import solver

from .common import (keep_exact, messages, point_text, point_token, selection_of, surface_token, triggered_id,
                     triggered_ids)
from .design import picked_selection
from .flow import click_flow
from .point import mode_options
from .query import DEFAULT, MODE_RE, TABS, Selection, from_controls, parse_query, pick_text, to_query

__all__ = ["click_point", "click_sample", "sync_view", "case_options", "case_name", "slider_marks",
           "layout", "register", "SENSING_WORDS"]

SIGN_LABELS = {"+": "+ (positive gain)", "-": "− (negative gain)"}
SENSING_WORDS = {"curvature": "curvature", "slope": "slope", "displacement": "displacement"}


def case_name(n: int) -> str:
    """'Case 1: moment from curvature, c < 0': a reference case named by its law."""
    m = solver.CASES[n]
    return f"Case {n}: {m.actuation} from {SENSING_WORDS[m.sensing]}, c {'>' if m.sign == '+' else '<'} 0"


def case_options() -> list[dict]:
    opts = [{"label": case_name(n), "value": n} for n in solver.CASES]
    return opts + [{"label": "other (choose below)", "value": "custom"}]


def slider_marks(lo: float, hi: float, count: int = 5) -> dict:
    """Marks at the ends of [lo, hi] and at round values between (multiples of 1, 2, 2.5 or 5 times
    a power of ten, the finest step giving at most `count` marks); an inner mark closer to an
    end than 40 % of the step is left out (its label would run into the end's)."""
    span = hi - lo
    for step in sorted(m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 2.5, 5)):
        inner = [k * step for k in range(math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9) + 1)]
        inner = [v for v in inner if v - lo >= 0.4 * step and hi - v >= 0.4 * step]
        if len(inner) + 2 <= count or step >= span:
            break
    values = [lo, *inner, hi]
    return {round(v, 6): f"{v:.6g}" for v in values}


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


def sync_view(trigger, search, case, actuation, sensing, sign, gamma, u_e, beta, mode,
              map_click=None, argand_click=None, current=None, surface_key=None, point_key=None,
              tab=None, flow_click=None, design_pick=None, message=None) -> tuple:
    """Outputs of the selection callback; trigger is the id of the input that fired.  The tab
    of the Argand diagram is kept, a pick on the loci in u_e only until the selection changes.

    An output the page shows already (the controls' values as they came in, the sliders' ranges
    and the branch options of the current selection, an empty message: `message` is the one
    shown) is no_update: the page then redraws only what changed."""
    case_shown = case  # the control's value as it came in (the branch below rewrites `case`)
    msgs: list[str] = []
    cur = selection_of(current)
    if trigger in (None, "url") or cur is None:
        sel, msgs = parse_query(search)
    elif trigger == "argand-tabs":
        sel = replace(cur, tab=tab if tab in TABS else cur.tab)
    elif trigger == "flow":
        pick = click_flow(flow_click)
        if pick is None:
            sel, msgs = cur, ["click a point on a locus to inspect it"]
        else:
            sel = replace(cur, pick=pick_text(*pick), tab="u_e")
    elif trigger in ("freq-map", "stability", "propulsion"):
        pt = click_point(map_click)
        g0, g1 = solver.gamma_domain(cur.sensing)
        u0, u1 = solver.u_e_domain(cur.actuation)
        if pt is not None and not (g0 - 0.05 <= pt[0] <= g1 + 0.05 and u0 - 0.5 <= pt[1] <= u1 + 0.5):
            pt = None  # not a point of the map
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
    elif trigger == "design-pick":
        sel, msgs = picked_selection(design_pick)
        sel = sel or cur
    elif trigger == "mode":
        sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign,
                                  cur.gamma, cur.u_e, cur.beta, mode)
        sel = keep_exact(sel, cur.to_dict())
    else:
        if trigger == "case" and case == "custom":
            case = None
        elif trigger in ("actuation", "sensing", "sign"):
            case = None
        sel, msgs = from_controls(case, actuation, sensing, sign, gamma, u_e, beta)
        # a coordinate whose slider did not move keeps its exact value (an off-step candidate's)
        sel = keep_exact(sel, {n: getattr(cur, n) for n in ("gamma", "u_e") if n != trigger})
        if cur is not None and (sel.key, sel.gamma, sel.u_e, sel.beta) == \
                (cur.key, cur.gamma, cur.u_e, cur.beta):
            sel = cur  # nothing moved: keep the inspected eigenvalue
    if cur is not None and trigger not in (None, "url", "argand-tabs", "flow"):
        sel = replace(sel, tab=cur.tab, pick=None)

    def changed(value, before):
        return value if value != before or isinstance(value, bool) != isinstance(before, bool) else no_update

    query = to_query(sel)
    shown = cur if cur is not None else DEFAULT  # before the first selection: the layout's
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    gamma_range = (g0, g1, slider_marks(g0, g1))
    u_e_range = (u0, u1, slider_marks(u0, u1))
    if shown.sensing == sel.sensing:  # the gamma slider's range is the shown one
        gamma_range = (no_update,) * 3
    if shown.actuation == sel.actuation:
        u_e_range = (no_update,) * 3
    options = mode_options(sel.mechanism, sel.mode)
    if options == mode_options(shown.mechanism, shown.mode):
        options = no_update
    skey = surface_token(sel)
    pkey = point_token(sel)
    data = sel.to_dict()
    return (changed(query, search),
            changed(sel.case if sel.case is not None else "custom", case_shown),
            changed(sel.actuation, actuation), changed(sel.sensing, sensing), changed(sel.sign, sign),
            changed(sel.gamma, gamma), *gamma_range, changed(sel.u_e, u_e), *u_e_range,
            changed(sel.beta, beta), changed(sel.mode or "crossing", mode), options,
            messages(msgs) if msgs or message else no_update, changed(data, current),
            changed(skey, surface_key), changed(pkey, point_key), changed(sel.tab, tab),
            changed(point_text(sel), point_text(shown)))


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
    @app.callback(
        Output("url", "search"), Output("case", "value"), Output("actuation", "value"),
        Output("sensing", "value"), Output("sign", "value"),
        Output("gamma", "value"), Output("gamma", "min"), Output("gamma", "max"), Output("gamma", "marks"),
        Output("u_e", "value"), Output("u_e", "min"), Output("u_e", "max"), Output("u_e", "marks"),
        Output("beta", "value"), Output("mode", "value"), Output("mode", "options"),
        Output("message", "children"), Output("selection", "data"), Output("surface-key", "data"),
        Output("point-key", "data"), Output("argand-tabs", "value"), Output("point-text", "children"),
        Input("url", "search"), Input("case", "value"), Input("actuation", "value"),
        Input("sensing", "value"), Input("sign", "value"), Input("gamma", "value"), Input("u_e", "value"),
        Input("beta", "value"), Input("mode", "value"), Input("freq-map", "clickData"),
        Input("stability", "clickData"), Input("propulsion", "clickData"), Input("argand", "clickData"),
        Input("argand-tabs", "value"), Input("flow", "clickData"), Input("design-pick", "data"),
        Input("url-check", "data"),
        State("selection", "data"), State("surface-key", "data"), State("point-key", "data"),
        State("message", "children"),
        prevent_initial_call=True)  # the layout shows the page's selection (layout.serve_layout, boot)
    def sync(search, case, actuation, sensing, sign, gamma, u_e, beta, mode, map_click, surf_click,
             prop_click, argand_click, tab, flow_click, design_pick, url_check, current, surface_key,
             point_key, message):
        fired = triggered_ids()
        trigger = triggered_id()
        if "url-check" in fired:  # the page's address is not what its layout was built for
            trigger, search = "url", url_check.get("search") if isinstance(url_check, dict) else search
        elif "url" in fired:  # the address wins over inputs that changed with it (a control mounting)
            trigger = "url"
        click = {"freq-map": map_click, "stability": surf_click, "propulsion": prop_click}.get(trigger)
        return sync_view(trigger, search, case, actuation, sensing, sign, gamma, u_e, beta, mode,
                         click, argand_click, current, surface_key, point_key, tab, flow_click, design_pick,
                         message)

    # once, at the page's load: the selection of the layout (layout.serve_layout's boot) into the
    # features' stores, and where the page's address is not the layout's canonical query (or the
    # layout did not know it), the selection callback reads the address
    app.clientside_callback(
        """function (boot) {
            var nu = window.dash_clientside.no_update;
            var search = window.location.search === '?' ? '' : window.location.search;
            var check = boot && boot.query === search ? nu : {search: search};
            if (!boot) { return [nu, nu, nu, check]; }
            return [boot.selection, boot['surface-key'], boot['point-key'], check];
        }""", Output("selection", "data", allow_duplicate=True), Output("surface-key", "data", allow_duplicate=True),
        Output("point-key", "data", allow_duplicate=True), Output("url-check", "data"), Input("boot", "data"),
        prevent_initial_call="initial_duplicate")
