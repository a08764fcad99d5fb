"""What the features of the page share: the app's context and the selection payload.

Each feature (app.controls, app.surfaces, app.point, app.flow, app.beam, app.jobs) owns its
piece of the layout, its callbacks and its figures, and registers its callbacks on one Dash app
(`register(app, ctx)`), so that every app has its own: no state lives in a module.
"""
from __future__ import annotations

import math
import threading
from dataclasses import dataclass, field, replace

from dash import ctx as dash_ctx, html

import solver

from .query import GAMMA_STEP, U_E_STEP, Selection, from_controls

__all__ = ["Context", "selection_of", "keep_exact", "off_step", "point_text", "messages", "triggered_id",
           "triggered_ids", "beta_text", "point_token", "surface_token", "travelling_eigenpair"]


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


def keep_exact(sel: Selection, values: dict) -> Selection:
    """sel with the exact gamma / u_e of `values` where from_controls only snapped them to the
    sliders' steps (within half a step, inside the mechanism's domain): a point off the steps (a
    design candidate's continuous optimum) is kept as it is, never moved to the nearest step."""
    exact = {}
    for name, step, (lo, hi) in (("gamma", GAMMA_STEP, solver.gamma_domain(sel.sensing)),
                                 ("u_e", U_E_STEP, solver.u_e_domain(sel.actuation))):
        v = values.get(name)
        if isinstance(v, float) and math.isfinite(v) and lo <= v <= hi and abs(v - getattr(sel, name)) <= step / 2:
            exact[name] = v
    return replace(sel, **exact)


def selection_of(d) -> Selection | None:
    """A Selection from the selection store (a callback payload: validated again), or None."""
    if not isinstance(d, dict):
        return None
    sel, msgs = from_controls(None, d.get("actuation"), d.get("sensing"), d.get("sign"), d.get("gamma"),
                              d.get("u_e"), d.get("beta"), d.get("mode"), d.get("c"), d.get("tab"),
                              d.get("pick"))
    if msgs:
        return None
    return keep_exact(sel, d)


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


def point_token(sel: Selection) -> dict:
    """What names the loci of a point: (key, gamma, u_e, beta)."""
    return {"key": sel.key, "gamma": sel.gamma, "u_e": sel.u_e, "beta": sel.beta}


def surface_token(sel: Selection) -> dict:
    """What names the surfaces of a selection: (key, beta) (the surface-key store)."""
    return {"key": sel.key, "beta": sel.beta}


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
