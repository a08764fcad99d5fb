"""The simulate card: how large the flutter grows at the selected point, in the time domain.

At c = c_ratio c_cr, with the command saturated at the actuator limit S (none: the linear law),
the beam is simulated from its least stable mode (solver.simulate, through app.data's
`compute_simulation`, memoised by point, c_ratio and limit) as a background run with progress
and cancel (app.jobs).  The figure shows the tip displacement and the command against time with
the envelope e^{sigma tau} of the linear eigenvalue and, with a limit, the harmonic balance's
limit-cycle amplitude (solver.limit_cycle); a time slider (and play) shows the simulated beam at
that time in the 3D view (app.beam3d.Shape).

c_ratio and limit are part of the selection and of the URL (app.query); a link with them runs
the simulation (memoised: shown at once the second time).  A change of point drops them (the
card then asks for Run again).  With the physical-units card open, the limit is typed in SI: a
torque limit in N m for moment actuation, an angle limit in degrees for angle actuation,
converted by the solver (`Dimensional.torque_limit`, `Dimensional.angle_limit`) on the units
card's beam at the page's beta; the URL keeps the non-dimensional S.
"""
from __future__ import annotations

import logging
import math
import time

import numpy as np
from dash import ClientsideFunction, Input, Output, Patch, State, dcc, html, no_update
from dash.exceptions import PreventUpdate

import solver
from solver import codec

from . import beam, jobs
from .beam3d import Shape
from .common import selection_answer, selection_of, selection_outputs
from .design import BEAM_FIELDS, at_beta
from .figures import GRAPH_CONFIG, MARGIN, TEMPLATE, fmt, placeholder, typed
from .query import C_RATIO_RANGE, END_NAMES, Selection, with_simulation

__all__ = ["records", "envelope", "time_figure", "status_lines", "result_view", "limit_of", "limit_shown", "run_view",
           "card_view", "job_view", "frame_view", "inputs_view", "ready", "layout", "register", "IDLE",
           "FIGURE_HEIGHT"]

log = logging.getLogger("app")

IDLE = "press Run to simulate the selected point"
FIGURE_HEIGHT = 560
LEGEND_B, LEGEND_ROW = 52, 19  #: the bottom margin: the x axis' ticks and title, and a legend row
ENVELOPE_CLIP = 1.5  #: the envelope is drawn while below this times the largest |value| drawn
COLOURS = {"tip": "#1f77b4", "command": "#2ca02c", "envelope": "#7f7f7f", "df": "#d62728", "limit": "#ff7f0e"}
LIMIT_WORDS = {"S": "S: saturation level of the command (none: the linear law)",
               "moment": "T_max: torque limit of the motor (N m; none: the linear law)",
               "angle": "θ_max: angle limit of the servo (degrees; none: the linear law)"}


def _token(sel: Selection) -> dict:
    """What names a simulation: the point (key, gamma, u_e, beta, mu, j, phi), c_ratio and limit."""
    return {"key": sel.key, "gamma": sel.gamma, "u_e": sel.u_e, "beta": sel.beta, **dict(zip(END_NAMES, sel.end)),
            "c_ratio": sel.c_ratio, "limit": sel.limit}


def _same(token, sel: Selection) -> bool:
    return isinstance(token, dict) and all(token.get(k) == v for k, v in _token(sel).items())


def records(got: dict) -> tuple:
    """(Simulation or None, LimitCycle or None) of a memoised payload (app.data.compute_simulation)."""
    sim = codec.decode("Simulation", got["simulation"]) if got.get("simulation") else None
    lc = codec.decode("LimitCycle", got["limit_cycle"]) if got.get("limit_cycle") else None
    return sim, lc


def _limited(sim) -> bool:
    """Whether the run's command was saturated at a limit (S = inf: the linear law)."""
    return math.isfinite(sim.limit)


def envelope(t: np.ndarray, y: np.ndarray, omega: complex) -> np.ndarray:
    """A0 e^{sigma t}, sigma = -Im omega, through the start: A0 the largest |y| e^{-sigma t} over
    the first period 2 pi / Re omega (the amplitude of a single mode Re[A e^{i omega t}]: |A|);
    NaN once it exceeds ENVELOPE_CLIP times the largest |y| (off the figure's scale)."""
    sigma = -complex(omega).imag
    period = 2 * math.pi / omega.real if omega.real > 0 else 0.0
    first = t <= period * (1 + 1e-9) if period > 0 else t <= t[0]
    a0 = float(np.max(np.abs(y[first]) * np.exp(-sigma * t[first])))
    with np.errstate(over="ignore"):
        env = a0 * np.exp(sigma * t)
    top = ENVELOPE_CLIP * float(np.max(np.abs(y)))
    return np.where(env <= top, env, np.nan)


def _pm(t0: float, t1: float, a: float) -> dict:
    """x, y of the two horizontal lines +a and -a over [t0, t1] (one trace, a gap between)."""
    return dict(x=[t0, t1, None, t0, t1], y=[a, a, None, -a, -a])


def time_figure(sim: solver.Simulation, lc: solver.LimitCycle | None) -> dict:
    """The tip displacement v(1, tau) and the command h(tau) against tau, with the envelope
    e^{sigma tau} of the least stable eigenvalue, the harmonic balance's tip amplitude (lc,
    where it predicts a cycle) and the actuator limit +-S."""
    t = np.asarray(sim.time, dtype=float)
    tip, command = np.asarray(sim.displacement, float)[:, -1], np.asarray(sim.command, float)
    w = complex(sim.omega_discrete)
    sigma = -w.imag
    t0, t1 = float(t[0]), float(t[-1])
    h = "v''(0)" if sim.actuation == "moment" else "v'(0)"
    env_name = f"±A<sub>0</sub> e<sup>στ</sup>: linear, σ = {sigma:.4g}"
    line = lambda colour, dash="solid", width=1.5: dict(color=colour, dash=dash, width=width)  # noqa: E731
    data = [dict(type="scatter", x=typed(t, "f8"), y=typed(tip, "f8"), mode="lines", name="v(1, τ): tip displacement",
                 line=line(COLOURS["tip"]), xaxis="x", yaxis="y", legendrank=1)]
    for y, axis, show in ((tip, "y", True), (command, "y2", False)):
        env = envelope(t, y, w)
        both = np.concatenate([env, [np.nan], -env])
        data.append(dict(type="scatter", x=typed(np.concatenate([t, [np.nan], t]), "f8"), y=typed(both, "f8"),
                         mode="lines", name=env_name, legendgroup="envelope", showlegend=show,
                         line=line(COLOURS["envelope"], "dash", 1.2), xaxis="x", yaxis=axis, legendrank=2,
                         hoverinfo="skip"))
    if lc is not None and lc.exists:
        data.append(dict(type="scatter", **_pm(t0, t1, lc.tip_amplitude), mode="lines",
                         name=f"±limit cycle (harmonic balance): {lc.tip_amplitude:.4g}",
                         line=line(COLOURS["df"], "dot", 2), xaxis="x", yaxis="y", legendrank=3))
    data.append(dict(type="scatter", x=typed(t, "f8"), y=typed(command, "f8"), mode="lines",
                     name="h(τ): command", line=line(COLOURS["command"]), xaxis="x", yaxis="y2", legendrank=4))
    if _limited(sim):
        data.append(dict(type="scatter", **_pm(t0, t1, sim.limit), mode="lines", name=f"±S: actuator limit {sim.limit:.4g}",
                         line=line(COLOURS["limit"], "dashdot", 1.2), xaxis="x", yaxis="y2", legendrank=5))
    rows = sum(1 for d in data if d.get("showlegend", True))
    layout = dict(
        template=TEMPLATE, height=FIGURE_HEIGHT, margin=dict(MARGIN, t=36, b=LEGEND_B + LEGEND_ROW * rows), hovermode="x",
        xaxis=dict(title=dict(text="τ (time)"), anchor="y2", domain=[0, 1]),
        yaxis=dict(title=dict(text="v(1, τ) (tip displacement / L)"), domain=[0.56, 1.0]),
        yaxis2=dict(title=dict(text=f"h = {h} (command)"), domain=[0.0, 0.44], anchor="x"),
        # one entry a row along the bottom edge, in a margin made for them: the same rows at every
        # width (a legend above the plot grew into the mode bar's strip on a phone)
        legend=dict(orientation="h", x=0, yref="container", y=0, yanchor="bottom", entrywidth=1,
                    entrywidthmode="fraction"),
        shapes=[], uirevision="simulate")
    return {"data": data, "layout": layout}  # two panels on one x axis, drawn below the lower one


def status_lines(got: dict, sel: Selection) -> list:
    """The card's status: the gain, the fitted growth rate and frequency, whether the run
    settled, the eigenvalue's and the harmonic balance's prediction, or why there is none
    (a failed run or fit: its message, never its numbers)."""
    if got.get("message"):
        return [html.Div(got["message"], className="warn")]
    sim, lc = records(got)
    c_cr = got.get("c_cr")
    head = f"c = {sel.c_ratio:g} c_cr = {sim.c:.6g} (c_cr = {c_cr:.6g}), " + (
        f"the command saturated at S = {sim.limit:.4g}" if _limited(sim) else "the linear law (no limit)")
    lines = [html.Div(head)]
    if not sim.success:
        lines.append(html.Div(f"the simulation failed: {sim.message}; no growth rate, frequency or amplitude "
                              "is shown", className="warn"))
        return lines
    w = complex(sim.omega_discrete)
    fit = (f"fitted after the transient: growth rate σ = {fmt(sim.growth_rate)}, frequency Ω = {fmt(sim.frequency)}"
           if sim.growth_rate is not None and sim.frequency is not None else "no growth rate or frequency fitted")
    if sim.settled:
        state = (f"settled on a cycle: tip amplitude |v(1)| = {fmt(sim.tip_amplitude)} L, sensed amplitude "
                 f"{fmt(sim.amplitude_sensed)}")
    else:
        trend = "still growing" if (sim.growth_rate or 0) > 0 else "decaying"
        state = (f"not settled by τ = {sim.t_end:.4g} ({trend}): tip amplitude {fmt(sim.tip_amplitude)} L "
                 "in the last period")
    lines += [html.Div(f"{fit}; {state}"),
              html.Div(f"the linear eigenvalue at this c: σ = −Im ω = {-w.imag:.4g}, Ω = Re ω = {w.real:.4g}")]
    if lc is not None:
        if lc.exists:
            ratio = (f" (simulated / predicted: {sim.tip_amplitude / lc.tip_amplitude:.3g})"
                     if sim.settled and sim.tip_amplitude else "")
            lines.append(html.Div(f"harmonic balance: tip amplitude {lc.tip_amplitude:.4g} L at Ω = {lc.omega:.4g}"
                                  f"{ratio}"))
        if lc.message:
            lines.append(html.Div(f"limit cycle: {lc.message}", className="warn"))
    elif not _limited(sim):
        lines.append(html.Div("no limit: the linear law grows or decays as e^{στ} for ever; set a limit S for a "
                              "limit cycle", className="hint"))
    return lines


def result_view(got: dict, sel: Selection, retried: dict | None = None) -> tuple:
    """(figure, status, shown, slider max, slider marks, slider value) of a memoised payload."""
    status = status_lines(got, sel)
    if retried is not None:
        status.append(html.Div(jobs.retried(retried, ""), className="hint"))
    sim, lc = records(got) if not got.get("message") else (None, None)
    if sim is None or not sim.success:
        why = got.get("message") or (sim.message if sim is not None else "")
        return placeholder(f"no figure: {why}", height=FIGURE_HEIGHT), status, None, 0, {}, 0
    n = len(sim.time)
    marks = {int(k): f"{sim.time[k]:.3g}" for k in np.linspace(0, n - 1, 5).round().astype(int)}
    return time_figure(sim, lc), status, {**_token(sel), "n": n}, n - 1, marks, n - 1


def _num(v) -> float | None:
    if isinstance(v, bool):
        return None
    if isinstance(v, str):
        try:
            v = float(v.strip())
        except ValueError:
            return None
    return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None


def _units_open(n_clicks) -> bool:
    """The units card is open: its summary clicked an odd number of times (as assets/design.js)."""
    return isinstance(n_clicks, int) and not isinstance(n_clicks, bool) and n_clicks % 2 == 1


def limit_of(text, si: bool, sel: Selection, beam_values) -> tuple[float | None, str]:
    """(S, '') of the card's limit field (empty or 'none': None, the linear law), or (None, why).
    In SI (si): a torque limit in N m (moment actuation) or an angle limit in degrees (angle),
    converted by the solver on the units card's beam at the page's beta."""
    if text is None or (isinstance(text, str) and text.strip().lower() in ("", "none")):
        return None, ""
    v = _num(text)
    if v is None:
        return None, f"the limit must be a number > 0 or none (the linear law), got {str(text)[:40]!r}"
    if not si:
        return v, ""
    dim, _ = at_beta(beam_values, sel.beta)
    if dim is None:
        return None, "the limit in SI needs the beam of the physical-units card: its values are not a beam"
    try:
        if sel.actuation == "moment":
            return dim.torque_limit(v), ""
        return dim.angle_limit(math.radians(v)), ""
    except ValueError as exc:
        what = "torque limit (N m)" if sel.actuation == "moment" else "angle limit (degrees)"
        return None, f"the {what} must be a number > 0: {exc}"


def limit_shown(sel: Selection, si: bool, beam_values) -> str:
    """The text of the limit field for the selection's S: in SI when si (N m or degrees)."""
    if sel.limit is None:
        return "none"
    if not si:
        return f"{sel.limit:.6g}"
    dim, _ = at_beta(beam_values, sel.beta)
    if dim is None:
        return f"{sel.limit:.6g}"
    value = sel.limit * dim.EI / dim.length if sel.actuation == "moment" else math.degrees(sel.limit)
    return f"{value:.6g}"


def run_view(n_clicks, c_ratio, text, units_n, beam_values, current, message) -> tuple:
    """(selection outputs..., simulate-request, status) of a click on Run."""
    cur = selection_of(current)
    if not n_clicks or cur is None:
        raise PreventUpdate
    limit, why = limit_of(text, _units_open(units_n), cur, beam_values)
    if why:
        return (*selection_answer(None, [], cur), no_update, html.Div(why, className="warn"))
    sel, msgs = with_simulation(cur, c_ratio, limit)
    if sel.c_ratio is None:
        return (*selection_answer(None, msgs, cur, message), no_update, html.Div("; ".join(msgs), className="warn"))
    return (*selection_answer(sel, msgs, cur, message), {**_token(sel), "t": time.time()}, "")


def card_view(ctx, selection, request, shown) -> tuple:
    """(figure, status, shown, slider max, marks, value, simulate-request) for a new selection:
    the memoised result at once, else a background run filed (unless one is filed already);
    without c_ratio the card is idle."""
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    if sel.c_ratio is None:
        if shown is None and not isinstance(request, dict):
            raise PreventUpdate  # idle already
        return placeholder(IDLE, height=FIGURE_HEIGHT), "", None, 0, {}, 0, no_update
    if _same(shown, sel):
        raise PreventUpdate
    got = ctx.data.simulation(sel.point, sel.c_ratio, sel.limit)
    if isinstance(got, dict):
        return (*result_view(got, sel), no_update)
    wait = (placeholder("simulating…", height=FIGURE_HEIGHT), "simulating…", None, 0, {}, 0)
    if _same(request, sel):
        return (*wait, no_update)  # Run filed it
    return (*wait, {**_token(sel), "t": time.time()})


def job_view(ctx, set_progress, request, selection) -> tuple:
    """result_view of the simulation of `request`, computed in the background (memoised);
    set_progress((tau, t_end)) as it advances."""
    sel = selection_of(selection)
    if not isinstance(request, dict) or sel is None or sel.c_ratio is None or not _same(request, sel):
        raise PreventUpdate
    jobs.started(ctx, "simulate", request)
    got = ctx.data.simulation(sel.point, sel.c_ratio, sel.limit)
    if not isinstance(got, dict):
        set_progress(("0", "1"))
        try:
            got = ctx.data.compute_simulation(sel.point, sel.c_ratio, sel.limit,
                                              progress=lambda t, t_end: set_progress((f"{t:.6g}", f"{t_end:.6g}")))
        except Exception as exc:  # noqa: BLE001 - reported, never a traceback on the page
            log.exception("simulate %s", request)
            return placeholder("no figure", height=FIGURE_HEIGHT), html.Div(
                f"the simulation could not be run: {exc}", className="warn"), None, 0, {}, 0
    return result_view(got, sel, request if request.get("retry") else None)


def frame_view(ctx, index, shown, selection, session) -> tuple:
    """(the figure's time marker, the time text) for frame `index` of the shown simulation (the
    selection's), and that frame in the session's 3D view (a Shape)."""
    sel = selection_of(selection)
    if sel is None or sel.c_ratio is None or not _same(shown, sel) or not isinstance(index, int) \
            or isinstance(index, bool):
        raise PreventUpdate
    got = ctx.data.simulation(sel.point, sel.c_ratio, sel.limit)
    try:
        d = got["simulation"]
        t, u = d["time"], np.asarray(d["u"], dtype=float)
        k = min(max(index, 0), len(t) - 1)
        v = np.asarray(d["displacement"][k], dtype=float)
        peak = float(np.nanmax(np.abs(np.asarray(d["displacement"], dtype=float))))
    except (KeyError, TypeError, ValueError, IndexError):
        raise PreventUpdate from None
    limit = "the linear law" if sel.limit is None else f"S = {sel.limit:g}"
    label = (f"simulated transient: {sel.key}, γ = {sel.gamma:g}, uₑ = {sel.u_e:g}, "
             f"c = {sel.c_ratio:g} c_cr, {limit}; τ = {t[k]:.4g} of {t[-1]:.4g} (the largest |v| of the run at "
             "the display amplitude)")
    beam.show(ctx, session, Shape(u, v, peak, label, sel.end))
    marker = Patch()
    marker["layout"]["shapes"] = [dict(type="line", xref="x", yref="paper", x0=t[k], x1=t[k], y0=0, y1=1,
                                       line=dict(color="#555", width=1))]
    return marker, f"τ = {t[k]:.4g} of {t[-1]:.4g}: shown in the 3D view"


def inputs_view(selection, units_n, beam_values, c_ratio, text) -> tuple:
    """(c/c_cr slider, limit field, limit label) showing the selection's simulation (left as they
    are when it has none: the next Run uses them) in the units the card takes."""
    sel = selection_of(selection)
    if sel is None:
        raise PreventUpdate
    si = _units_open(units_n)
    label = LIMIT_WORDS[sel.actuation] if si else LIMIT_WORDS["S"]
    if sel.c_ratio is None:
        return no_update, no_update, label
    shown = limit_shown(sel, si, beam_values)
    same_limit = (limit_of(text, si, sel, beam_values)[0] == sel.limit) if sel.limit is not None else \
        (text is None or str(text).strip().lower() in ("", "none"))
    ratio = no_update if _num(c_ratio) == sel.c_ratio else sel.c_ratio
    return ratio, (no_update if same_limit else shown), label


def ready(ctx, sel) -> bool:
    """Whether the simulation of the selection is in the memo."""
    return sel.c_ratio is not None and ctx.data.simulation(sel.point, sel.c_ratio, sel.limit) is not None


def layout(sel: Selection) -> dict:
    lo, hi = C_RATIO_RANGE
    return {"simulate": html.Section([
        html.H2("Simulate: how large the flutter grows (time domain, actuator limit)"),
        html.Div([
            html.Div([html.Label("c / c_cr: the gain over the critical gain", htmlFor="simulate-c-ratio"),
                      dcc.Slider(id="simulate-c-ratio", min=lo, max=hi, step=0.05,
                                 value=sel.c_ratio if sel.c_ratio is not None else 1.5,
                                 marks={v: f"{v:g}" for v in (0.5, 1, 1.5, 2, 2.5, 3)},
                                 tooltip={"placement": "top", "always_visible": False})],
                     className="simulate-ratio"),
            html.Div([html.Label(LIMIT_WORDS["S"], htmlFor="simulate-limit", id="simulate-limit-label"),
                      dcc.Input(id="simulate-limit", type="text", debounce=True, placeholder="none",
                                value="none" if sel.limit is None else f"{sel.limit:.6g}", className="simulate-limit")],
                     className="simulate-field"),
            html.Button("Run", id="simulate-run", n_clicks=0)], className="row simulate-controls"),
        jobs.widget("simulate", "the simulation"),
        html.Div(id="simulate-status", className="status"),
        dcc.Graph(id="simulate-figure", className="graph", style={"height": f"{FIGURE_HEIGHT}px"},
                  figure=placeholder(IDLE, height=FIGURE_HEIGHT), config=GRAPH_CONFIG),
        html.Div([html.Button("Play", id="simulate-play", n_clicks=0),
                  html.Div(dcc.Slider(id="simulate-time", min=0, max=0, step=1, value=0, marks={},
                                      updatemode="drag", allow_direct_input=False), className="simulate-time"),
                  html.Span(id="simulate-time-text", className="hint")], className="row simulate-player"),
        html.Div("the time slider shows the simulated beam at that time in the 3D view", className="hint"),
        dcc.Interval(id="simulate-tick", interval=200, disabled=True),
        dcc.Store(id="simulate-request"), dcc.Store(id="simulate-shown")], className="card area-simulate")}


def register(app, ctx) -> None:
    beam_states = [State(f"units-{name}", "value") for name, _, _ in BEAM_FIELDS]
    card = [Output("simulate-figure", "figure", allow_duplicate=True),
            Output("simulate-status", "children", allow_duplicate=True),
            Output("simulate-shown", "data", allow_duplicate=True), Output("simulate-time", "max", allow_duplicate=True),
            Output("simulate-time", "marks", allow_duplicate=True),
            Output("simulate-time", "value", allow_duplicate=True)]

    @app.callback(*selection_outputs(), Output("simulate-request", "data", allow_duplicate=True),
                  Output("simulate-status", "children", allow_duplicate=True),
                  Input("simulate-run", "n_clicks"), State("simulate-c-ratio", "value"), State("simulate-limit", "value"),
                  State("units-summary", "n_clicks"), *beam_states, State("selection", "data"),
                  State("message", "children"), prevent_initial_call=True)
    def run(n, c_ratio, text, units_n, *rest):
        return run_view(n, c_ratio, text, units_n, rest[:-2], rest[-2], rest[-1])

    @app.callback(*card, Output("simulate-request", "data", allow_duplicate=True), Input("selection", "data"),
                  State("simulate-request", "data"), State("simulate-shown", "data"), prevent_initial_call=True)
    def follow(selection, request, shown):
        return card_view(ctx, selection, request, shown)

    @app.callback(*card, Input("simulate-request", "data"), State("selection", "data"), prevent_initial_call=True,
                  **jobs.background("simulate", interval=200))
    def simulate_job(set_progress, request, selection):
        return job_view(ctx, set_progress, request, selection)

    @app.callback(Output("simulate-figure", "figure", allow_duplicate=True), Output("simulate-time-text", "children"),
                  Input("simulate-time", "value"), Input("simulate-shown", "data"), State("selection", "data"),
                  State("session", "data"), prevent_initial_call=True)
    def frame(index, shown, selection, session):
        return frame_view(ctx, index, shown, selection, session)

    @app.callback(Output("simulate-c-ratio", "value"), Output("simulate-limit", "value"),
                  Output("simulate-limit-label", "children"), Input("selection", "data"),
                  Input("units-summary", "n_clicks"), *beam_states, State("simulate-c-ratio", "value"),
                  State("simulate-limit", "value"), prevent_initial_call=True)
    def inputs(selection, units_n, *rest):
        return inputs_view(selection, units_n, rest[:-2], rest[-2], rest[-1])

    # play: the time slider advanced in the browser (assets/simulate.js)
    app.clientside_callback(ClientsideFunction("simulate", "play"), Output("simulate-tick", "disabled"),
                            Output("simulate-play", "children"), Output("simulate-time", "value", allow_duplicate=True),
                            Input("simulate-play", "n_clicks"), Input("simulate-tick", "n_intervals"),
                            State("simulate-tick", "disabled"), State("simulate-time", "value"),
                            State("simulate-time", "max"), prevent_initial_call=True)

    jobs.register_watch(app, ctx, "simulate", Output("simulate-status", "children", allow_duplicate=True), ready,
                        lambda text: html.Div(f"{text} (or press Run)", className="warn"))
