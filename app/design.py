"""Design answers: the design search and the physical-units panel.

The design search (solver.design) lists, at a flow speed (u_e, or a physical speed of the
beam of the units panel), the best point of each mechanism for an objective, and draws them
against their critical frequency with the Pareto set; clicking a row or a point selects that
mechanism and point everywhere (the pick changes the selection: app.common.selection_outputs).
The units panel (solver.dimensional) turns a beam in SI units into (beta, u_e, T) and shows
the selected point in SI units beside its non-dimensional values.
"""
from __future__ import annotations

import logging
import math
import re
import time
from dataclasses import replace

import plotly.graph_objects as go
from dash import ClientsideFunction, Input, Output, State, dash_table, dcc, html, no_update
from dash.exceptions import PreventUpdate

import solver

from . import jobs
from .common import selection_answer, selection_of, selection_outputs, triggered_id
from .data import critical
from .query import to_query
from .figures import GRAPH_CONFIG, SYM, fmt
from .style import AXIS_TITLES, BRANCH_COLOURS, CRITICAL_COLOUR, MARGIN_2, TITLE_2

__all__ = ["OBJECTIVE_LABELS", "BEAM_FIELDS", "design_request_view", "design_job_view", "table_view",
           "pick_view", "picked_selection", "pick_selection_view", "units_view", "beam_of", "layout", "register"]

log = logging.getLogger("app")

OBJECTIVE_LABELS = {"eta_te": "ηₜₑ: trailing-edge efficiency (≤ 1)", "eta": "η: the study's Froude efficiency",
                    "eta_star": "η*: single-wave estimate", "psf": "PSF: phase smoothness"}
#: the default flow speed: u_e = 5 (the page's default point) for the default beam below, to 3 digits
FLOW_SPEED = 0.829
#: (solver.dimensional keyword, label, default): a thin silicone strip in water (beta = 0.9821,
#: near the reference 0.9822)
BEAM_FIELDS = (("length", "L: length (m)", 0.2), ("width", "w: width (m)", 0.02),
               ("thickness", "h: thickness (m)", 0.00026), ("youngs_modulus", "E: Young's modulus (Pa)", 2e6),
               ("beam_density", "ρ_b: beam density (kg/m³)", 1100.0),
               ("fluid_density", "ρ_f: fluid density (kg/m³)", 1000.0),
               ("flow_speed", "Uₑ: flow speed (m/s)", FLOW_SPEED))
#: the table's headers (plain text: a DataTable header draws no subscripts, so c_cr and Omega_cr
#: are named in words with their base symbol)
COLUMNS = (("mechanism", "mechanism"), ("gamma", "γ"), ("c_cr", "critical gain c"),
           ("omega_cr", "critical frequency Ω"), ("mode", "mode"),
           ("eta_te", "ηₜₑ"), ("eta", "η"), ("eta_star", "η*"), ("psf", "PSF"), ("objective_value", "objective"))
DESIGN_UE = 5.0
#: an objective's axis title (symbol and meaning) and its symbol in plain text (status lines)
OBJECTIVE_AXES = {"eta_te": "η<sub>te</sub> (trailing-edge efficiency)", "eta": "η (the study's Froude efficiency)",
                  "eta_star": "η* (single-wave estimate)", "psf": "PSF (phase smoothness)"}
#: raw names the solver's messages use -> the page's symbols (whole words only)
RAW_NAMES = {"eta_te": "ηₜₑ", "thrust_te": "thrust Fₜₑ", "eta_star": "η*", "eta": "η", "psf": "PSF",
             "omega_cr": "Ω_cr", "Omega_cr": "Ω_cr", "u_e": "uₑ", "c_cr": "c_cr", "gamma": "γ", "beta": "β"}
_RAW = re.compile(r"\b(" + "|".join(sorted(RAW_NAMES, key=len, reverse=True)) + r")\b")
#: the candidates' markers: the symbol by actuation, the colour by sensing, hollow for c < 0
MARKER_SYMBOLS = {"moment": "circle", "angle": "square"}
MARKER_COLOURS = {"curvature": BRANCH_COLOURS[0], "slope": BRANCH_COLOURS[1], "displacement": BRANCH_COLOURS[2]}


def symbols(text: str) -> str:
    """text with the solver's raw names (eta_te, omega_cr, ...) written as the page's symbols."""
    return _RAW.sub(lambda m: RAW_NAMES[m.group(1)], text)


def _num(v):
    """A finite float from a callback value, else None."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    return float(v) if math.isfinite(v) else None


def beam_of(values) -> tuple[solver.Dimensional | None, str]:
    """solver.dimensional of the units panel's values, or (None, the reason)."""
    kw = {}
    for (name, label, _), v in zip(BEAM_FIELDS, values):
        x = _num(v)
        if x is None:
            return None, f"{label.split(':')[0]} must be a number"
        kw[name] = x
    try:
        return solver.dimensional(**kw), ""
    except (ValueError, TypeError) as exc:
        return None, str(exc)


def design_request_view(kind, u_e, speed, objective, beam_values) -> tuple:
    """(design-request, status) of a click on Search: validated (u_e, beta, objective)."""
    if objective not in solver.OBJECTIVES:
        return no_update, f"objective must be one of {', '.join(symbols(o) for o in solver.OBJECTIVES)}"
    if kind == "physical":
        v = _num(speed)
        if v is None or v <= 0:
            return no_update, "the physical flow speed must be a number > 0 (m/s)"
        beam, why = beam_of(list(beam_values[:-1]) + [v])
        if beam is None:
            return no_update, f"the beam of the physical-units panel: {why}"
        u, beta = beam.u_e, beam.beta
    else:
        u, beta = _num(u_e), solver.BETA_REF
        if u is None:
            return no_update, "uₑ must be a number"
    if u <= 0:
        return no_update, f"uₑ must be > 0, got {u:.4g}"
    return {"u_e": u, "beta": beta, "objective": objective, "t": time.time()}, \
        f"searching at uₑ = {u:.4g}, β = {beta:.4g}…"


def _encode(d: solver.Design) -> dict:
    cand = lambda c: {**c.to_dict(), "mechanism": c.mechanism.key}
    return {"u_e": d.u_e, "beta": d.beta, "objective": d.objective, "message": d.message,
            "candidates": [cand(c) for c in d.candidates],
            "pareto": [d.candidates.index(c) for c in d.pareto]}


def design_job_view(ctx, set_progress, request) -> tuple:
    """(design-result, status) of a background search for `request` (memoised)."""
    if not isinstance(request, dict) or request.get("objective") not in solver.OBJECTIVES:
        raise PreventUpdate
    u, beta = _num(request.get("u_e")), _num(request.get("beta"))
    if u is None or beta is None:
        raise PreventUpdate
    set_progress(("0", "1"))
    got = ctx.data.memo_get("design", u, beta, request["objective"])
    if not isinstance(got, dict):
        try:
            got = ctx.data.memo_set(_encode(solver.design(u, beta, request["objective"])), "design", u, beta,
                                    request["objective"])
        except (ValueError, TypeError) as exc:
            return no_update, f"the design search refused its input: {exc}"
        except Exception as exc:  # noqa: BLE001 - reported on the page, logged with its traceback
            log.exception("design search %s", request)
            return no_update, f"the design search failed: {type(exc).__name__}"
    set_progress(("1", "1"))
    n = len(got["candidates"])
    return got, (f"{n} candidates at uₑ = {got['u_e']:.4g}, β = {got['beta']:.4g} (best first; click a row "
                 "or a point to select it)" + (f"; {symbols(got['message'])}" if got["message"] else ""))


RESULT_HINT = "run a search: its candidates are listed and their Pareto set drawn here"


def result_box(rows, fig):
    """The children of the design card's result: the candidates' table (rows) and the Pareto
    graph of fig, or (fig None: no result yet) the hint.  Neither is in the layout before a
    result: the empty plot cost a Plotly draw at every page load, often the load's last, and
    the empty table loaded and ran the table's scripts (~0.5 MB) in every page."""
    if fig is None:
        return html.Div(RESULT_HINT, className="hint")
    return [dash_table.DataTable(id="design-table", columns=[{"id": k, "name": n} for k, n in COLUMNS], data=rows,
                                 style_table={"overflowX": "auto"}, style_cell={"fontSize": "13px"},
                                 style_data_conditional=[{"if": {"state": "active"},
                                                          "backgroundColor": "#fde8e4"}]),
            dcc.Graph(id="design-pareto", className="graph", style={"height": "380px"}, figure=fig,
                      config=GRAPH_CONFIG)]


def table_view(result) -> tuple:
    """(table rows, Pareto figure or None) of a design result."""
    if not isinstance(result, dict) or not isinstance(result.get("candidates"), list):
        return [], None
    cands = result["candidates"]
    cell = lambda k, v: v if isinstance(v, str) else fmt(v, 5 if k == "gamma" else 4)
    rows = [{k: cell(k, c.get(k)) for k, _ in COLUMNS} for c in cands]
    front = [i for i in result.get("pareto", []) if isinstance(i, int) and 0 <= i < len(cands)]
    obj = result.get("objective", "")
    axis = OBJECTIVE_AXES.get(obj, symbols(str(obj)))
    # each candidate its own trace, named in the legend (labels on the points ran into each other)
    traces = [go.Scatter(
        x=[c["omega_cr"]], y=[c["objective_value"]], mode="markers", name=c["mechanism"], customdata=[i],
        marker=_marker(c), legendrank=i, hovertemplate=f"{c['mechanism']}<br>{SYM['Omega_cr']} = %{{x:.4g}}<br>"
                                                       f"{axis} = %{{y:.4g}}<extra></extra>")
        for i, c in enumerate(cands)]
    traces.append(go.Scatter(
        x=[cands[i]["omega_cr"] for i in front], y=[cands[i]["objective_value"] for i in front],
        mode="lines+markers", name="Pareto set", customdata=front, legendrank=-1, hoverinfo="skip",
        marker={"size": 18, "symbol": "circle-open", "color": CRITICAL_COLOUR},
        line={"dash": "dot", "color": CRITICAL_COLOUR, "width": 2}))
    fig = go.Figure(traces)
    fig.update_layout(template="flutter", margin=MARGIN_2, uirevision="design",
                      title=dict(TITLE_2, text=f"{axis.split(' (')[0]} against the critical frequency "
                                             f"{SYM['Omega_cr']}<br>(low {SYM['Omega_cr']}: easier to actuate)"),
                      xaxis={"title": {"text": AXIS_TITLES["Omega_cr"]}, "type": "log"},
                      yaxis={"title": {"text": axis}})
    return rows, fig


def _marker(c: dict) -> dict:
    """A candidate's marker (MARKER_SYMBOLS, MARKER_COLOURS; hollow for a negative gain)."""
    hollow = c.get("sign") == "-"
    return {"size": 11, "symbol": MARKER_SYMBOLS.get(c.get("actuation"), "diamond") + ("-open" if hollow else ""),
            "color": MARKER_COLOURS.get(c.get("sensing"), "#888"), "line": {"width": 2 if hollow else 0}}


def pick_view(trigger, active_cell, click, result) -> dict:
    """The design-pick store of a click on a table row or a Pareto-plot point."""
    if not isinstance(result, dict) or not isinstance(result.get("candidates"), list):
        raise PreventUpdate
    i = None
    if trigger == "design-table" and isinstance(active_cell, dict):
        i = active_cell.get("row")
    elif trigger == "design-pareto":
        try:
            i = click["points"][0]["customdata"]
        except (TypeError, KeyError, IndexError):
            i = None
    cands = result["candidates"]
    if isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(cands):
        raise PreventUpdate
    c = cands[i]
    return {"actuation": c.get("actuation"), "sensing": c.get("sensing"), "sign": c.get("sign"),
            "gamma": c.get("gamma"), "u_e": result.get("u_e"), "beta": result.get("beta"), "t": time.time()}


def picked_selection(pick):
    """(Selection, messages) of a design-pick payload (validated: never trusted), or (None, messages).

    The candidate's gamma and u_e are kept as they are (a continuous optimum is not on the
    sliders' steps)."""
    from .query import Selection
    if not isinstance(pick, dict):
        return None, []
    try:
        mech = solver.Mechanism(pick.get("actuation"), pick.get("sensing"), pick.get("sign"))
    except (ValueError, TypeError):
        return None, ["the picked design candidate names no mechanism; the selection is unchanged"]
    g, u, b = _num(pick.get("gamma")), _num(pick.get("u_e")), _num(pick.get("beta"))
    g0, g1 = solver.gamma_domain(mech.sensing)
    u0, u1 = solver.u_e_domain(mech.actuation)
    if g is None or not g0 <= g <= g1 or u is None or not u0 <= u <= u1 or b is None \
            or not solver.BETA_MIN <= b < 1:
        return None, [f"the picked design candidate is outside the reference domain of {mech.key} "
                      f"(γ in [{g0:g}, {g1:g}], uₑ in [{u0:g}, {u1:g}]); the selection is unchanged"]
    return Selection(mech.actuation, mech.sensing, mech.sign, g, u, b), []


def at_beta(values, beta: float) -> tuple[solver.Dimensional | None, float | None]:
    """(the beam of the units panel's values with its fluid density set so that its beta is
    `beta`, that fluid density in kg/m^3), or (None, None) where the values are not a beam:
    beta = m_e / (m_e + m_b) gives m_e = m_b beta / (1 - beta), and m_e = rho_f pi (w^2 + h^2) / 4."""
    beam, _ = beam_of(values)
    if beam is None:
        return None, None
    kw = {name: float(v) for (name, _, _), v in zip(BEAM_FIELDS, values)}
    rho_f = beam.m_b * beta / (1.0 - beta) / (math.pi * (kw["width"] ** 2 + kw["thickness"] ** 2) / 4)
    try:
        return solver.dimensional(**{**kw, "fluid_density": rho_f}), rho_f
    except (ValueError, TypeError):
        return None, None


def pick_selection_view(pick, current, message=None) -> tuple:
    """The selection's outputs (app.common.selection_outputs) for a picked design candidate (a
    pick_view payload): its mechanism and point, exactly (the tab kept)."""
    cur = selection_of(current)
    sel, msgs = picked_selection(pick)
    if sel is not None and cur is not None:
        sel = replace(sel, tab=cur.tab)
    return selection_answer(sel, msgs, cur, message)


def units_view(values, selection) -> tuple:
    """(groups rows, point rows) of the units panel for the beam `values` and the selection.

    The rule: the card's beam takes the page's beta (its fluid density is set from it, see
    at_beta), so that its SI values are those of the point the page shows; the fluid density of
    the field is said where it differs, with a link to the page at the beta it gives."""
    beam, why = beam_of(values)
    if beam is None:
        return [html.Tr(html.Td(why, className="warn"))], []
    sel = selection_of(selection)
    own = beam
    if sel is not None:
        beam, rho_f = at_beta(values, sel.beta)
        if beam is None:
            return [html.Tr(html.Td(f"no fluid density gives this beam the page's β = {sel.beta:.4g}",
                                    className="warn"))], []
    groups = [("EI", beam.EI, "N m²"), ("m_b", beam.m_b, "kg/m"), ("m_e", beam.m_e, "kg/m"),
              ("β", beam.beta, ""), ("uₑ (at the Uₑ above)", beam.u_e, ""), ("T (τ = t/T)", beam.time_scale, "s")]
    grows = [html.Tr([html.Th(k), html.Td(f"{v:.5g} {u}".strip())]) for k, v, u in groups]
    if sel is None:
        return grows, []
    grows.insert(0, html.Tr([html.Th("ρ_f (from the page's β)"), html.Td(f"{rho_f:.5g} kg/m³")]))
    if abs(own.beta - sel.beta) > 1e-9:
        grows.append(html.Tr(html.Td([
            f"the page's β = {sel.beta:.4g} sets the fluid density of this beam to {rho_f:.5g} kg/m³ (the field's "
            f"{float(values[5]):.5g} kg/m³ gives β = {own.beta:.4g}: ",
            dcc.Link("show the page at that β", href="/" + to_query(replace(sel, beta=float(f"{own.beta:.6g}"))),
                     id="units-beta-link"), ")"], colSpan=2, className="hint")))
    try:
        cp, wf = critical(sel.point)
    except (ValueError, TypeError) as exc:
        return grows, [html.Tr(html.Td(str(exc), className="warn"))]
    speed = sel.u_e * math.sqrt(beam.EI / beam.m_e) / beam.length  # U_e = u_e sqrt(EI / m_e) / L
    rows = [("uₑ", sel.u_e, f"{speed:.4g} m/s (flow speed Uₑ of this beam)")]
    if cp.c_cr is not None:
        gain, unit = beam.gain(sel.mechanism.law, cp.c_cr)
        rows.append(("c_cr", cp.c_cr, f"{gain:.4g} {unit}"))
    if cp.omega_cr is not None:
        rows.append(("Ω_cr", cp.omega_cr, f"{beam.frequency_hz(cp.omega_cr):.4g} Hz"))
    if wf is not None and wf.wave_speed is not None:
        rows.append(("wave speed", wf.wave_speed, f"{beam.speed_m_s(wf.wave_speed):.4g} m/s"))
    prow = [html.Tr([html.Th("selected point"), html.Th("non-dimensional"), html.Th("SI")])]
    prow += [html.Tr([html.Th(k), html.Td(f"{v:.5g}"), html.Td(s)]) for k, v, s in rows]
    return grows, prow


def layout() -> dict:
    beam_inputs = []
    for name, label, default in BEAM_FIELDS:
        beam_inputs += [html.Label(label, htmlFor=f"units-{name}"),
                        dcc.Input(id=f"units-{name}", type="number", value=default, step="any", debounce=True)]
    return {
        "design": html.Section([
            html.H2("Design search"),
            html.Div([
                html.Span("search at", className="design-at"),
                dcc.RadioItems(id="design-speed-kind", value="u_e", inline=True,
                               options=[{"label": " uₑ (non-dimensional)", "value": "u_e"},
                                        {"label": " Uₑ in m/s (the beam of the physical-units card)",
                                         "value": "physical"}]),
                html.Div([html.Label("uₑ =", htmlFor="design-ue"),
                          dcc.Input(id="design-ue", type="number", value=DESIGN_UE, min=0, step="any",
                                    debounce=True)], className="design-field design-field-ue"),
                html.Div([html.Label("Uₑ (m/s) =", htmlFor="design-speed"),
                          dcc.Input(id="design-speed", type="number", value=BEAM_FIELDS[-1][2], min=0, step="any",
                                    debounce=True)], className="design-field design-field-speed"),
                dcc.Dropdown(id="design-objective", value="eta_te", clearable=False, searchable=False,
                             options=[{"label": v, "value": k} for k, v in OBJECTIVE_LABELS.items()]),
                html.Button("Search", id="design-run", n_clicks=0)], className="row design-controls"),
            html.Div("the search uses the speed chosen above (the other field is dimmed and ignored)",
                     className="hint"),
            jobs.widget("design", "the design search"),
            html.Div(id="design-status", className="hint"),
            html.Div(result_box([], None), id="design-result-box"),
            dcc.Store(id="design-request"), dcc.Store(id="design-result")], className="card area-design"),
        "units": html.Section([html.Details([
            html.Summary("Physical units (SI)", id="units-summary", n_clicks=0),
            html.Div(beam_inputs, className="units-inputs"),
            html.Table(id="units-groups", className="metrics"),
            html.Table(id="units-point", className="metrics")], id="units-details"),
            dcc.Store(id="units-key")], className="card area-units"),
    }


def register(app, ctx) -> None:
    beam_states = [Input(f"units-{name}", "value") for name, _, _ in BEAM_FIELDS]

    @app.callback(Output("design-request", "data"), Output("design-status", "children"),
                  Input("design-run", "n_clicks"), State("design-speed-kind", "value"), State("design-ue", "value"),
                  State("design-speed", "value"), State("design-objective", "value"),
                  *[State(f"units-{name}", "value") for name, _, _ in BEAM_FIELDS], prevent_initial_call=True)
    def request(_n, kind, u_e, speed, objective, *beam):
        return design_request_view(kind, u_e, speed, objective, beam)

    @app.callback(Output("design-result", "data"), Output("design-status", "children", allow_duplicate=True),
                  Input("design-request", "data"), prevent_initial_call=True,
                  **jobs.background("design", interval=200))
    def search(set_progress, req):
        return design_job_view(ctx, set_progress, req)

    # no initial call: the layout starts with the hint (nothing drawn at load)
    @app.callback(Output("design-result-box", "children"), Input("design-result", "data"), prevent_initial_call=True)
    def table(result):
        return result_box(*table_view(result))

    @app.callback(*selection_outputs(), Input("design-table", "active_cell"), Input("design-pareto", "clickData"),
                  State("design-result", "data"), State("selection", "data"), State("message", "children"),
                  prevent_initial_call=True)
    def pick(active_cell, click, result, current, message):
        return pick_selection_view(pick_view(triggered_id(), active_cell, click, result), current, message)

    # The panel is computed only while it is open (a click on its summary, or Enter on it, opens
    # and closes it): closed, a new point asks nothing (the panel's request and its ~40 table
    # cells came with every point).  Its SI values change with the point (point-key), not with
    # the eigenvalue inspected there; a closed panel is emptied, so that it never opens on
    # another point's values.
    app.clientside_callback(ClientsideFunction("design", "units"), Output("units-key", "data"),
                            Output("units-point", "children"),
                            Input("point-key", "data"), Input("units-summary", "n_clicks"),
                            State("units-point", "children"), prevent_initial_call=True)

    @app.callback(Output("units-groups", "children"), Output("units-point", "children", allow_duplicate=True),
                  *beam_states, Input("units-key", "data"), State("selection", "data"), prevent_initial_call=True)
    def units(*args):
        return units_view(args[:-2], args[-1])
