"""Background runs: their widgets, their Dash keywords, and what happens when one stops.

Background jobs are forked copies of the server process (Dash's background callbacks).  A
feature with a background run uses `widget(prefix)` in its layout, `background(prefix)` as the
keywords of its background callback, `started(ctx, kind, request)` inside it, and registers a
watch with `register_watch`: when the run stops without a result (killed, out of memory, a
worker restart) it is filed again, at most JOB_RETRIES times, and the page says so.
"""
from __future__ import annotations

import logging
import os
import time

import psutil
from dash import Input, Output, State, dcc, html, no_update
from dash.exceptions import PreventUpdate

from .common import selection_of

__all__ = ["server_copy", "widget", "background", "started", "alive", "delivered", "retried", "watch_view",
           "register_watch", "JOB_RETRIES", "JOB_START_WAIT_S", "JOB_START_MAX_S", "JOB_WHAT", "JOB_TOKENS"]

log = logging.getLogger("app")

JOB_RETRIES = 2  #: a run whose process ended without a result is started again this many times
JOB_START_WAIT_S = 2.0  #: how long the watch waits for a just-filed run to say it has started
JOB_START_MAX_S = 120.0  #: ... and, while a copy of the server forked since it was filed lives, at most
JOB_WHAT = {"surface": "the computation of the surfaces", "point": "the computation of the loci",
            "flow": "the computation of the loci in u_e", "simulate": "the simulation"}
JOB_TOKENS = {"point": ("key", "gamma", "u_e", "beta", "mu", "j", "phi"), "surface": ("key", "beta", "mu", "j", "phi"),
              "flow": ("beta", "mu", "j", "phi"), "simulate": ("key", "gamma", "u_e", "beta", "mu", "j", "phi", "c_ratio", "limit")}


def _is_copy(status, cmdline) -> bool:
    """Whether a process of this status and command line is a live copy of this server."""
    return status != psutil.STATUS_ZOMBIE and cmdline == psutil.Process().cmdline()


def server_copy(pid) -> psutil.Process | None:
    """The process `pid` if it is alive (not a zombie) and runs this server's command line (a
    forked job, or a worker of the same server), else None (gone, or a reused pid)."""
    try:
        proc = psutil.Process(int(pid))
        return proc if _is_copy(proc.status(), proc.cmdline()) else None
    except (psutil.Error, TypeError, ValueError, OverflowError):
        return None


def widget(prefix: str, what: str):
    """Progress bar, status and cancel button of a background computation, and the stores that
    notice a run ending without a result ({prefix}-running, {prefix}-watch)."""
    return html.Div([
        dcc.Store(id=f"{prefix}-running"), dcc.Store(id=f"{prefix}-watch"),
        html.Progress(id=f"{prefix}-progress", value="0", max="1"),
        html.Span(f"computing {what}…", className="busy-text"),
        html.Button("Cancel", id=f"{prefix}-cancel", n_clicks=0, disabled=True, className="cancel"),
    ], id=f"{prefix}-busy", className="job", style={"display": "none"})


def background(prefix: str, interval: int, stream: Output | None = None) -> dict:
    """The keywords of a background callback driving the widgets of widget(prefix): progress
    bar, cancel button, busy indicator and the running store the watch listens to.  With
    stream, set_progress((done, total, value)) also sets that property (a part of the result
    shown while the run goes on; its observers run as for any update)."""
    return dict(background=True, interval=interval,
                progress=[Output(f"{prefix}-progress", "value"), Output(f"{prefix}-progress", "max")]
                + ([stream] if stream is not None else []),
                running=[(Output(f"{prefix}-cancel", "disabled"), False, True),
                         (Output(f"{prefix}-busy", "style"), {"display": "flex"}, {"display": "none"}),
                         (Output(f"{prefix}-running", "data"), True, False)],
                cancel=[Input(f"{prefix}-cancel", "n_clicks")])


def _token(kind, request: dict) -> list:
    """What names a run's result: the request's fields of JOB_TOKENS[kind], e.g. (key, gamma, u_e,
    beta, mu, j, phi); an end body's parameter a request does not carry is 0 (the study's)."""
    return [request.get(k, 0.0 if k in ("mu", "j", "phi") else None) for k in JOB_TOKENS[kind]]


def started(ctx, kind, request: dict) -> None:
    """Note in the memo that this process (a background job) works on `request`, and whether the
    job host forked it (ctx.manager.hosted: then its return is marked, see delivered)."""
    hosted = bool(getattr(ctx.manager, "hosted", False))
    ctx.data.memo_set({"pid": os.getpid(), "t": request.get("t"), "hosted": hosted},
                      "job", kind, *_token(kind, request))


def _forked_since(t) -> bool:
    """Whether a live copy of this server (a background job) was forked at or after time t."""
    if not isinstance(t, (int, float)) or isinstance(t, bool):
        return False
    return any(p.pid != os.getpid() and (p.info["create_time"] or 0.0) >= t - 1.0
               and _is_copy(p.info["status"], p.info["cmdline"])
               for p in psutil.process_iter(["cmdline", "create_time", "status"]))


def alive(ctx, kind, request: dict) -> bool:
    """Whether a job still works on `request`: its note names a live copy of the server.  A run
    superseded by a newer one ends (running turns False) while the newer one goes on; a run
    filed a moment ago may not have written its note yet: wait JOB_START_WAIT_S for it, and
    longer (at most JOB_START_MAX_S) while a copy of the server forked since the request lives
    (a niced job on a busy machine can take seconds to start: a fixed wait took it for a run
    that had stopped and filed the run again)."""
    start = time.monotonic()
    while True:
        note = ctx.data.memo_get("job", kind, *_token(kind, request))
        if isinstance(note, dict) and note.get("t") == request.get("t"):
            return server_copy(note.get("pid")) is not None
        waited = time.monotonic() - start
        if waited > JOB_START_WAIT_S and (waited > JOB_START_MAX_S or not _forked_since(request.get("t"))):
            return False
        time.sleep(0.1)


def delivered(ctx, kind, request: dict) -> bool:
    """Whether a result that is there reached the page: not when this request's run, forked by
    the job host, stored it and then ended without returning (killed before Dash kept its
    answer: the page got none, and would say "computing" for ever).  A run still alive is
    finishing; a run's own return is marked before it ends, so a run that has ended without the
    mark never returned."""
    note = ctx.data.memo_get("job", kind, *_token(kind, request))
    if not (isinstance(note, dict) and note.get("t") == request.get("t") and note.get("hosted")):
        return True  # not this request's run, or one whose return is not marked: as stored
    if server_copy(note.get("pid")) is not None or ctx.manager is None:
        return True
    return ctx.manager.returned(note.get("pid"))


def retried(request: dict, msg: str) -> str:
    """msg, noting a result computed on a second or later attempt (see watch_view)."""
    tries = request.get("retry")
    if not isinstance(tries, int) or isinstance(tries, bool) or tries < 1:
        return msg
    note = f"computed on attempt {tries + 1}: an earlier run stopped without a result"
    return f"{msg} ({note})" if msg else note


def _count(v) -> int:
    return v if isinstance(v, int) and not isinstance(v, bool) and v >= 0 else 0


def watch_view(ctx, kind, ready, running, request, selection, cancels, watch) -> tuple:
    """(request, status, watch) when a background run of `kind` stops (running turns False).

    ready(ctx, sel) says whether the selection's result is there.  A run that the user cancelled is
    reported as cancelled unless its result arrived all the same or the page has moved on to
    another selection (the run's request is not the page's).  A run whose process ended
    without a result, or without handing on the result it stored (see delivered), is filed
    again, at most JOB_RETRIES times, and the status says so; a
    finished run, or one still at work (a newer run replaced an older one), changes nothing.
    """
    if running is not False or not isinstance(request, dict):
        raise PreventUpdate
    seen, cancels = _count(watch.get("cancels") if isinstance(watch, dict) else 0), _count(cancels)
    what = JOB_WHAT[kind]
    sel = selection_of(selection)
    matches = sel is not None and _token(kind, request) == [getattr(sel, k) for k in JOB_TOKENS[kind]]
    if cancels > seen:
        if not matches or ready(ctx, sel):  # cancelled too late (the result is shown), or the
            return no_update, no_update, {"cancels": cancels}  # page has moved on: nothing to report
        return no_update, f"{what} was cancelled; change the selection and back to start it again", \
            {"cancels": cancels}
    def shown():  # the result is there, and its run did not end without handing it on
        return ready(ctx, sel) and delivered(ctx, kind, request)

    if not matches or shown() or alive(ctx, kind, request) or shown():
        raise PreventUpdate  # shown again: a run that finished while alive() waited for its note
    tries = _count(request.get("retry"))
    if tries >= JOB_RETRIES:
        log.error("%s stopped %d times without a result: %s", what, tries + 1, sel)
        return no_update, (f"{what} stopped {tries + 1} times without a result (see the server log); "
                           "change the selection and back to try again"), no_update
    log.warning("%s stopped without a result, starting it again: %s", what, sel)
    return {**request, "t": time.time(), "retry": tries + 1}, \
        (f"{what} stopped before it finished (its process ended without a result); computing it "
         f"again (attempt {tries + 2} of {JOB_RETRIES + 1})"), no_update


def register_watch(app, ctx, kind: str, status: Output, ready, as_status=lambda text: text) -> None:
    """The watch of a feature's background run of `kind` (see watch_view)."""
    @app.callback(Output(f"{kind}-request", "data", allow_duplicate=True), status,
                  Output(f"{kind}-watch", "data"), Input(f"{kind}-running", "data"),
                  State(f"{kind}-request", "data"), State("selection", "data"),
                  State(f"{kind}-cancel", "n_clicks"), State(f"{kind}-watch", "data"),
                  prevent_initial_call=True)
    def watch(running, request, selection, cancels, seen):
        req, text, seen = watch_view(ctx, kind, ready, running, request, selection, cancels, seen)
        return req, (text if text is no_update else as_status(text)), seen
