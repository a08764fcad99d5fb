"""What the features of the page share: the app's context and the selection payload.

Each feature (app.controls, app.surfaces, app.point, app.flow, app.beam, app.jobs) owns its
piece of the layout, its callbacks and its figures, and registers its callbacks on one Dash app
(`register(app, ctx)`), so that every app has its own: no state lives in a module.
"""
from __future__ import annotations

import functools
import math
import threading
from dataclasses import dataclass, field, replace

from dash import Output, ctx as dash_ctx, html, no_update

import solver

from .query import GAMMA_STEP, U_E_STEP, Selection, end_of, from_store, to_query

__all__ = ["Context", "selection_of", "off_step", "point_text", "messages", "triggered_id",
           "triggered_ids", "beta_text", "point_token", "surface_token", "surface_name", "end_text", "travelling_eigenpair", "slider_marks",
           "view_of", "selection_outputs", "selection_answer"]


@dataclass
class Context:
    """One app's data (app.data.Data), its 3D scenes (app.beam3d.BeamScenes or BeamBus, or None),
    its background-callback manager and the figures it has built (kept per app, built once per
    surface)."""

    data: object
    beams: object = None
    manager: object = None  #: the background-callback manager (app.server.JobManager), once made
    figures: dict = field(default_factory=dict)
    _locks: dict = field(default_factory=dict, repr=False)
    _guard: threading.Lock = field(default_factory=threading.Lock, repr=False)

    def lock(self, *key) -> threading.Lock:
        """One lock per key in this app, so that callbacks running at once (threads of one
        server process) share one computation of the same result."""
        with self._guard:
            return self._locks.setdefault(key, threading.Lock())


def selection_of(d) -> Selection | None:
    """A Selection from the selection store (a callback payload: validated again, nothing
    snapped: app.query.from_store), or None."""
    return from_store(d)


def off_step(sel: Selection) -> list[str]:
    """The names of the selection's coordinates that are not on the sliders' steps."""
    return [name for name, step in (("gamma", GAMMA_STEP), ("u_e", U_E_STEP))
            if abs(getattr(sel, name) / step - round(getattr(sel, name) / step)) > 1e-6]


def point_text(sel: Selection | None) -> str:
    """The selected point in words, exactly (10 significant digits), and why it is between the
    sliders' steps when it is."""
    if sel is None:
        return ""
    text = f"selected: γ = {sel.gamma:.10g}, uₑ = {sel.u_e:.10g}"
    off = off_step(sel)
    if off:
        text += (f" ({' and '.join('γ' if n == 'gamma' else 'uₑ' for n in off)} between the sliders' steps, "
                 "e.g. a design candidate's continuous optimum: computed at this exact value, not read "
                 "from the atlas; the slider shows the nearest position)")
    return text


def _end_token(sel: Selection) -> dict:
    """{mu, j, phi} of an end body, {} for the study's free end (its tokens are as they were)."""
    return end_of(sel) if any(sel.end) else {}


def point_token(sel: Selection) -> dict:
    """What names the loci of a point: (key, gamma, u_e, beta) and, with an end body, (mu, j, phi)."""
    return {"key": sel.key, "gamma": sel.gamma, "u_e": sel.u_e, "beta": sel.beta, **_end_token(sel)}


def surface_name(key, beta, end=(0.0, 0.0, 0.0)) -> str:
    """The name of a surface in the page's cache of figures (the surface-cached store): 'key|beta',
    and '|mu,j,phi' with an end body."""
    fin = "" if all(v == 0.0 for v in end) else "|" + ",".join(repr(float(v)) for v in end)
    return f"{key}|{beta!r}{fin}"


def surface_token(sel: Selection) -> dict:
    """What names the surfaces of a selection: (key, beta) and, with an end body, (mu, j, phi)
    and their name in the page's cache (surface_name; the surface-key store)."""
    end = _end_token(sel)
    return {"key": sel.key, "beta": sel.beta, **end, **({"name": surface_name(sel.key, sel.beta, sel.end)} if end else {})}


def end_text(end) -> str:
    """', fin μ = 0.5, j = 0, φ = −1' for an end body (mu, j, phi) other than the study's, else ''."""
    if all(v == 0.0 for v in end):
        return ""
    return ", end body " + ", ".join(f"{s} = {v:.4g}" for s, v in zip(("μ", "j", "φ"), end))


def travelling_eigenpair(sample, where: str, waveform):
    """((omega, value, mode, Waveform), '') of a loci sample (omega, value, mode), or (None, message):
    an eigenvalue on the imaginary axis is no travelling wave (`where` names it in the message);
    waveform(omega, value) computes the Waveform (a ValueError is the message)."""
    w, value, mode = sample
    if not w.real > 0:
        return None, (f"{where}: ω = {w.imag:.5g} i is on the imaginary axis, not a travelling wave; "
                      "pick a point with Re ω > 0")
    try:
        wf = waveform(w, value)
    except ValueError as exc:
        return None, f"cannot show this eigenpair: {exc}"
    return (w, value, mode, wf), ""


def messages(lines) -> list:
    return [html.Div(m) for m in lines]


def beta_text(beta) -> str:
    """', β = 0.5' for a beta other than the reference, else ''."""
    return "" if beta == solver.BETA_REF else f", β = {beta:g}"


def triggered_ids() -> list[str]:
    """The ids of every input that fired (Dash merges the inputs that changed while a call was
    pending), [] if the request's changedPropIds are not Dash's."""
    try:
        return [str(t["prop_id"]).rsplit(".", 1)[0] for t in dash_ctx.triggered]
    except Exception:  # noqa: BLE001
        return []


def triggered_id():
    """The id of the input that fired (ctx.triggered_id), or None if the request's
    changedPropIds are not Dash's (a forged payload makes Dash's parser raise)."""
    try:
        return dash_ctx.triggered_id
    except Exception:  # noqa: BLE001 - AttributeError, JSONDecodeError, ...
        return None


def slider_marks(lo: float, hi: float, count: int = 5) -> dict:
    """Marks at the ends of [lo, hi] and at round values between (multiples of 1, 2, 2.5 or 5 times
    a power of ten, the finest step giving at most `count` marks); an inner mark closer to an
    end than 40 % of the step is left out (its label would run into the end's).  A new dict each
    call; the marks of a range are found once (the search took most of a selection's answer)."""
    return dict(_slider_marks(lo, hi, count))


@functools.lru_cache(maxsize=256, typed=True)  # typed: 0 and 0.0 are other keys in JSON
def _slider_marks(lo: float, hi: float, count: int) -> tuple:
    span = hi - lo
    for step in sorted(m * 10.0 ** e for e in range(-3, 4) for m in (1, 2, 2.5, 5)):
        inner = [k * step for k in range(math.ceil(lo / step - 1e-9), math.floor(hi / step + 1e-9) + 1)]
        inner = [v for v in inner if v - lo >= 0.4 * step and hi - v >= 0.4 * step]
        if len(inner) + 2 <= count or step >= span:
            break
    values = [lo, *inner, hi]
    return tuple((round(v, 6), f"{v:.6g}") for v in values)


def view_of(sel: Selection) -> dict:
    """What the page's controls show for sel (the `view` store, put into the controls by the
    features' clientside callbacks, assets/controls.js): the canonical query, the mechanism's
    controls, the sliders' values, ranges and marks, beta, the point in words, the inspector's
    branch picker, the Argand card's tab and the end body card's values."""
    from .point import mode_choice  # the inspector's (app.point imports this module)
    from .endbody import end_view_of  # the end body card's
    g0, g1 = solver.gamma_domain(sel.sensing)
    u0, u1 = solver.u_e_domain(sel.actuation)
    choice = mode_choice(sel)
    return {"query": to_query(sel), "case": sel.case if sel.case is not None else "custom",
            "actuation": sel.actuation, "sensing": sel.sensing, "sign": sel.sign,
            "gamma": {"value": sel.gamma, "min": g0, "max": g1, "marks": slider_marks(g0, g1)},
            "u_e": {"value": sel.u_e, "min": u0, "max": u1, "marks": slider_marks(u0, u1)},
            "beta": sel.beta, "point_text": point_text(sel), "mode": choice[1], "mode_options": choice[0],
            "tab": sel.tab, "end": end_view_of(sel)}


def selection_outputs() -> list:
    """The outputs of every callback that changes the selection (each feature's, on its own
    inputs): the selection store, what the controls show (view), the features' keys and the
    message line."""
    return [Output("selection", "data", allow_duplicate=True), Output("view", "data", allow_duplicate=True),
            Output("surface-key", "data", allow_duplicate=True), Output("point-key", "data", allow_duplicate=True),
            Output("message", "children", allow_duplicate=True)]


def selection_answer(sel: Selection | None, msgs, cur: Selection | None, message=None, show=False) -> tuple:
    """The outputs of selection_outputs for a new selection sel (None: unchanged) with messages,
    cur the page's: what did not change is no_update (the page then redraws only what changed),
    the message line is cleared by the next good input (message: the one shown).  show: send
    the view even if the selection did not change (a control shows something else: put back)."""
    sel = sel if sel is not None else cur
    text = messages(msgs) if msgs or message else no_update
    if sel is None:
        return no_update, no_update, no_update, no_update, text
    same = cur is not None and sel == cur
    view = view_of(sel) if show or not same else no_update
    if same:
        return no_update, view, no_update, no_update, text
    keep = lambda new, old: new if old is None or new != old else no_update  # noqa: E731
    return (sel.to_dict(), view, keep(surface_token(sel), cur and surface_token(cur)),
            keep(point_token(sel), cur and point_token(cur)), text)
