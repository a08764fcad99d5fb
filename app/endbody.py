"""The end body card: a fin at the free end (mu, j, phi), the study's named future work.

Three sliders set the end body of solver.EndBody (docs/model.md section 8): its mass mu, its
rotary inertia j about the free end and its end-force coefficient phi = 1 - m_TE / m_e.  They
are part of the selection (the URL's `mu`, `j`, `phi`, app.query), so every solver call of the
page takes them (app.data, its section "solver calls"): a non-zero end body's surfaces are
computed on demand for the selected mechanism, as a new beta's are (app.surfaces), and the loci,
the inspector, the metrics and the 3D beam follow.  With the units card open, a fin in SI units
(span, chord, mass) sets them through solver.fin_end_body on the units card's beam.  A toggle
draws the study's beam's critical curve (its band boundaries, as the frequency map draws them)
over the fin's map (assets/endbody.js shows or hides it in the browser).
"""
from __future__ import annotations

import math

from dash import ClientsideFunction, Input, Output, State, dcc, html, no_update
from dash.exceptions import PreventUpdate

import solver

from .common import end_text, selection_answer, selection_of, selection_outputs, slider_marks, triggered_id
from .figures import fmt
from .query import DEFAULT, END_NAMES, END_RANGES, Selection, from_controls

__all__ = ["SLIDERS", "SI_FIELDS", "STUDY_GROUP", "layout", "register", "end_change_view", "fin_end",
           "with_study", "fin_rows", "end_view_of"]

#: (name, symbol, one line on what it is, slider step); ranges: app.query.END_RANGES
SLIDERS = (
    ("mu", "μ", "mass of the end body, its fluid added mass included: M / ((mₑ + m_b) L)", 0.01),
    ("j", "j", "its rotary inertia about the free end, added inertia included: J / ((mₑ + m_b) L³)", 0.0005),
    ("phi", "φ", "end force 1 − m_TE / mₑ: 0 the study's free end, 1 streamlined (no wake), "
                 "< 0 a fin wider than the beam", 0.05),
)
#: the fin in SI units (solver.fin_end_body keyword, label, default: a 3 cm fin of 5 g and 1 cm chord)
SI_FIELDS = (("fin_span", "s_f: fin span (m)", 0.03), ("fin_chord", "c_f: fin chord (m)", 0.01),
             ("fin_mass", "m_f: fin mass (kg)", 0.005))
STUDY_GROUP = "study"  #: the trace group of the study's beam's critical curve on a fin's map
STUDY_COLOUR = "#111111"


def end_view_of(sel: Selection) -> dict:
    """What the card shows for sel: {mu, j, phi, text} (the `view` store's `end`)."""
    return {**dict(zip(END_NAMES, sel.end)),
            "text": ("the study's beam: a free end without a body (μ = j = φ = 0)" if not any(sel.end)
                     else "end body: " + end_text(sel.end)[len(", end body "):])}


# --- the selection ------------------------------------------------------------------------------

def _with_end(cur: Selection, mu, j, phi) -> tuple[Selection, list[str]]:
    """cur with the end body (mu, j, phi) (a payload: validated, clamped into the page's range)."""
    sel, msgs = from_controls(cur.case or "custom", cur.actuation, cur.sensing, cur.sign, cur.gamma, cur.u_e,
                              cur.beta, cur.mode, cur.c, cur.tab, cur.pick, mu, j, phi, snap=())
    return sel, msgs


def fin_end(values, beam_values, beta: float) -> tuple[solver.Fin | None, str]:
    """(the solver's Fin of the card's SI fields on the units card's beam at the page's beta,
    '') or (None, why not): solver.fin_end_body on app.design.at_beta's beam."""
    from .design import BEAM_FIELDS, at_beta  # the units card's beam
    beam, rho_f = at_beta(beam_values, beta)
    if beam is None:
        return None, "the beam of the physical-units card is not a beam: see that card"
    kw = dict(zip([n for n, _, _ in BEAM_FIELDS], beam_values))
    fin = {}
    for (name, label, _), v in zip(SI_FIELDS, values):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            return None, f"{label.split(':')[0]} must be a number"
        fin[name] = float(v)
    try:
        return solver.fin_end_body(beam, float(kw["width"]), float(kw["thickness"]), rho_f, **fin), ""
    except (ValueError, TypeError) as exc:
        return None, str(exc)


def _fin_text(fin: solver.Fin) -> str:
    e = fin.end
    return (f"this fin: μ = {e.mu:.4g}, j = {e.j:.4g}, φ = {e.phi:.4g} (added mass {fin.added_mass:.4g} kg, "
            f"added inertia {fin.added_inertia:.4g} kg m², by strip theory; docs/model.md section 8)")


def end_change_view(trigger, change, current, fin_values=(), beam_values=(), message=None) -> tuple:
    """The selection's outputs (app.common.selection_outputs) and the fin's line for a change of
    the card: its sliders' change {mu, j, phi} (end-change; only what the page did not put
    there), the reset to the study's beam (end-reset), or the fin in SI units (end-fin)."""
    cur = selection_of(current)
    if cur is None:
        raise PreventUpdate
    fin_line = no_update
    if trigger == "end-reset":
        sel, msgs = _with_end(cur, 0.0, 0.0, 0.0)
    elif trigger == "end-fin":
        fin, why = fin_end(fin_values, beam_values, cur.beta)
        if fin is None:
            return (*selection_answer(None, [f"the fin: {why}; the end body is unchanged"], cur, message), why)
        sel, msgs = _with_end(cur, fin.end.mu, fin.end.j, fin.end.phi)
        fin_line = _fin_text(fin)
    elif trigger == "end-change" and isinstance(change, dict):
        sel, msgs = _with_end(cur, *(change.get(n, v) for n, v in zip(END_NAMES, cur.end)))
    else:
        raise PreventUpdate
    return (*selection_answer(sel, msgs, cur, message, show=bool(msgs)), fin_line)


# --- figures ------------------------------------------------------------------------------------

def with_study(ctx, s, fmap: dict) -> dict:
    """The frequency map `fmap` of surface s with, for an end body, the study's beam's critical
    curve: the band boundaries of the (0, 0, 0) surface of the same mechanism and beta, as its
    map draws them (hidden, trace group STUDY_GROUP: the card's toggle shows it, with its legend
    entry); where that surface is not at hand (a beta not computed yet), a legend entry says so."""
    from .surfaces import band_segments  # (app.surfaces builds the maps and calls this)
    if not any(float(getattr(s.result, n)) for n in END_NAMES):
        return fmap
    study, _ = ctx.data.surface(s.key, s.beta)
    group = dict(meta={"group": STUDY_GROUP}, visible=False, showlegend=True, hoverinfo="skip", legendrank=2)
    if study is None:
        trace = dict(type="scatter", x=[None], y=[None], mode="lines", line=dict(color=STUDY_COLOUR, width=2, dash="dot"),
                     name="the study's beam: not computed at this β (open it without the end body)", **group)
    else:
        bx, by = band_segments(study)
        trace = dict(type="scatter", x=bx, y=by, mode="lines", line=dict(color=STUDY_COLOUR, width=2, dash="dot"),
                     name="the study's beam: band boundaries", **group)
    return {**fmap, "data": [*fmap["data"], trace]}


def fin_rows(point: dict | None) -> list[tuple[str, str]]:
    """The metrics card's rows of an end body's point: mu, j, phi, the trailing-edge thrust and
    power with m_TE = (1 - phi) m_e, the actuator's mean power at the joint and the energy
    balance's residual (the solver's Waveform fields; docs/model.md section 8); [] without one."""
    if not point or not any(isinstance(point.get(n), (int, float)) and point.get(n) != 0 for n in END_NAMES):
        return []
    rows = [("end body μ, j, φ", ", ".join(f"{point[n]:.4g}" for n in END_NAMES)),
            ("thrust_te value (m_TE = (1 − φ) mₑ)", fmt(point.get("thrust_te"))),
            ("power_te (m_TE = (1 − φ) mₑ)", fmt(point.get("power_te"))),
            ("actuator power (mean, at the joint)", fmt(point.get("actuator_power")))]
    res, msg = point.get("energy_residual"), point.get("wave_message") or ""
    if isinstance(res, (int, float)):
        rows.append(("energy balance residual", fmt(res) + (f": {msg}" if msg else " (balanced)")))
    return rows


# --- layout and callbacks -------------------------------------------------------------------------

def _slider(name, symbol, words, step, value):
    lo, hi = END_RANGES[name]
    return [html.Label(f"{symbol}: {words}", htmlFor=f"end-{name}"),
            dcc.Slider(id=f"end-{name}", min=lo, max=hi, step=step, value=value, marks=slider_marks(lo, hi),
                       updatemode="mouseup", tooltip={"placement": "top", "always_visible": False})]


def layout(sel: Selection = DEFAULT) -> dict:
    """The card of this feature by name, showing sel's end body."""
    sliders = [el for (n, sym, words, step), v in zip(SLIDERS, sel.end) for el in _slider(n, sym, words, step, v)]
    si = [el for name, label, default in SI_FIELDS
          for el in (html.Label(label, htmlFor=f"end-{name}"),
                     dcc.Input(id=f"end-{name}", type="number", value=default, min=0, step="any", debounce=True))]
    return {"endbody": html.Section([
        html.H2("End body: a fin at the free end"),
        html.Div("beyond the study: a short rigid body at u = 1 (docs/model.md section 8); its surfaces and "
                 "its loci in uₑ (the Argand card's uₑ tab) are computed on demand", className="hint"),
        *sliders,
        html.Div(end_view_of(sel)["text"], id="end-text", className="status"),
        html.Div([html.Button("reset to the study's beam", id="end-reset", n_clicks=0),
                  dcc.Checklist(id="end-overlay", value=[], inline=True, className="view-option",
                                options=[{"label": " overlay the study's beam's critical curve on the map",
                                          "value": "on"}])], className="end-actions"),
        html.Div([html.Div("a fin in SI units on the physical-units card's beam (strip theory):", className="hint"),
                  html.Div(si, className="units-inputs"),
                  html.Button("set μ, j, φ from this fin", id="end-fin", n_clicks=0),
                  html.Div(id="end-fin-text", className="status")], id="end-si", style={"display": "none"}),
        dcc.Store(id="end-change"), dcc.Store(id="end-sink")], className="card area-endbody")}


def register(app, ctx) -> None:
    # the sliders' changes, unless the page put them there (the view's values), as end-change
    app.clientside_callback(ClientsideFunction("endbody", "change"), Output("end-change", "data"),
                            *[Input(f"end-{n}", "value") for n in END_NAMES], State("view", "data"),
                            prevent_initial_call=True)

    @app.callback(*selection_outputs(), Output("end-fin-text", "children"), Input("end-change", "data"),
                  Input("end-reset", "n_clicks"), Input("end-fin", "n_clicks"), State("selection", "data"),
                  State("message", "children"), *[State(f"end-{n}", "value") for n, _, _ in SI_FIELDS],
                  *[State(f"units-{n}", "value") for n in _beam_names()], prevent_initial_call=True)
    def end_change(change, _reset, _fin, current, message, *values):
        k = len(SI_FIELDS)
        return end_change_view(triggered_id(), change, current, values[:k], values[k:], message)

    # the view into the sliders and the card's line (each value only where it shows another)
    app.clientside_callback(ClientsideFunction("endbody", "sliders"),
                            *[Output(f"end-{n}", "value") for n in END_NAMES], Output("end-text", "children"),
                            Input("view", "data"), *[State(f"end-{n}", "value") for n in END_NAMES],
                            State("end-text", "children"), prevent_initial_call=True)
    # the fin in SI units while the units card is open
    app.clientside_callback(ClientsideFunction("endbody", "units"), Output("end-si", "style"),
                            Input("units-summary", "n_clicks"), prevent_initial_call=True)
    # the study's beam's critical curve over the map, shown or hidden in the browser
    app.clientside_callback(ClientsideFunction("endbody", "overlay"), Output("end-sink", "data"),
                            Input("end-overlay", "value"), Input("freq-map", "figure"))


def _beam_names() -> list[str]:
    from .design import BEAM_FIELDS
    return [n for n, _, _ in BEAM_FIELDS]
