"""The Dash app: layout, callbacks, background-callback manager, the viser scenes and a warm-up."""
from __future__ import annotations

import atexit
import contextlib
import functools
import logging
import os
import signal
import stat
import sys
import threading
from importlib import resources
from multiprocessing.connection import Connection
from pathlib import Path

import diskcache
import multiprocess.util  # noqa: F401 - its exit handler (which joins the jobs Dash forked) is
import psutil             # registered before JobManager.shutdown's, so it runs after it
from dash import Dash, DiskcacheManager, html

import solver
from solver.store import close_tracked, track

from . import beam, controls, design, endbody, flow, jobs, point, simulate, surfaces
from .common import Context
from .jobs import server_copy
from .data import Data
from .layout import serve_layout
from .query import DEFAULT

__all__ = ["create_app", "warm_up", "prewarm", "health", "JobManager", "FEATURES"]

log = logging.getLogger("app")


def warm_up(data: Data) -> None:
    """Load the atlas and fill the memo for the default view (c = 0 spectra, loci in u_e)."""
    try:
        data.atlas()
        if data.flow(solver.BETA_REF) is None:
            data.compute_flow(solver.BETA_REF)
        d = DEFAULT
        if data.point(d.point) is None:
            data.compute_point(d.point)
    except Exception:  # noqa: BLE001 - a failed warm-up only costs time later
        log.exception("warm-up failed")


def on_callback_error(err: Exception):
    """Any unexpected error in a callback: logged, shown as a message, outputs left unchanged."""
    from dash import set_props
    log.error("callback failed: %r", err, exc_info=err)
    set_props("message", {"children": f"That could not be shown ({type(err).__name__}: "
                                      f"{str(err)[:200]}); the rest of the page is unchanged."})


def _bad_request(exc):
    """Malformed requests (e.g. a forged callback payload): a 400 with a message, never a 500."""
    from werkzeug.exceptions import HTTPException
    if isinstance(exc, HTTPException):
        return exc
    log.warning("bad request: %r", exc)
    return {"error": f"the request could not be handled ({type(exc).__name__})"}, 400


def health(data: Data) -> tuple[dict, int]:
    """(body, status) of GET /healthz: 200 while the app can answer (the atlas may be missing:
    then surfaces are computed, "degraded"); 503 if the cache folder cannot be written."""
    atlas, atlas_msg = data.atlas()
    try:
        data.memo().set("healthz", "ok", expire=60)
        cache = "ok"
    except Exception as exc:  # noqa: BLE001
        cache = f"cannot write the cache ({type(exc).__name__})"
    body = {"status": "ok" if atlas is not None and cache == "ok" else "degraded",
            "version": solver.__version__, "atlas": "ok" if atlas is not None else atlas_msg,
            "cache": cache}
    return body, 200 if cache == "ok" else 503


class JobManager(DiskcacheManager):
    """Dash's DiskcacheManager (background jobs as forked processes, results in a diskcache) made
    safe for several worker processes.

    Dash's terminate_job holds a cache-wide write transaction while it waits up to 1 s for the
    job to exit; a job forked by another worker stays a zombie until that worker reaps it, so
    every poll answered by another worker took 1 s and blocked all writers.  Here a finished job
    (gone or a zombie) is left alone, a running one is killed without waiting, and only a
    process that is a copy of this server (same command line) is ever killed: a job's pid that
    has been reused by an unrelated process is not.  psutil errors (the job exiting meanwhile)
    never escape, and a result written as its job ends is not lost (get_result).

    Jobs are forked by a job host (start_host): a copy of the server made once, when it had no
    database connection open, that does nothing but fork.  A job forked from the threaded
    server itself inherited the state of the SQLite connections its other threads had open
    (SQLite forbids carrying a connection across fork()): a job forked while a request wrote to
    the memo could never write (tests/test_jobhost.py), and a job's committed surface was seen
    by the job alone, so the page filed it again and again.

    The server's exit ends its jobs: `shutdown` (run at exit) kills the jobs it forked and
    closes the job host's pipe, upon which the host kills the jobs it forked; both are waited
    for, so that no job outlives the server (a Ctrl-C on `python -m app` left them running).
    """

    def __init__(self, cache=None, cache_by=None, expire=None):
        super().__init__(cache, cache_by, expire)
        self._seen = threading.local()  #: per thread: what get_result saw, for the next job_running
        self.hosted = False  #: True in a job forked by the job host, which marks its return
        self._host = None  #: (pid, requests, replies, lock) of the job host, once started
        self._forked: set[int] = set()  #: pids of the jobs forked by this process (no job host)
        self._owner = os.getpid()  #: the server process (a forked copy never runs shutdown)
        atexit.register(self.shutdown)

    def start_host(self) -> None:
        """Fork the job host now; this thread's connections are closed first (they reopen when
        next used), so call it before other threads use a cache (create_app does)."""
        close_tracked()
        req_r, req_w = os.pipe()  # pipes, not sockets: _in_forked_job leaves them alone
        rep_r, rep_w = os.pipe()
        pid = os.fork()
        if pid == 0:
            code = 1
            try:
                os.close(req_w)
                os.close(rep_r)
                self._serve(Connection(req_r, writable=False), Connection(rep_w, readable=False))
                code = 0
            finally:
                os._exit(code)
        os.close(req_r)
        os.close(rep_w)
        self._host = (pid, Connection(req_w, readable=False), Connection(rep_r, writable=False),
                      threading.Lock())

    def stop_host(self, timeout: float = 10.0) -> int | None:
        """Close the job host's pipe: it kills its running jobs and ends; wait for it (at most
        timeout s, then it and its jobs are killed) and return its exit code (None: no host)."""
        host, self._host = self._host, None
        if host is None:
            return None
        host[1].close()
        host[2].close()
        try:
            proc = psutil.Process(host[0])
            try:
                return proc.wait(timeout)
            except psutil.TimeoutExpired:
                log.error("the job host did not end in %g s; it and its jobs are killed", timeout)
                _kill(proc.children(recursive=True) + [proc])
                return proc.wait(timeout)
        except (psutil.Error, ChildProcessError):  # already gone
            return None

    def shutdown(self, timeout: float = 10.0) -> None:
        """End every job of this server and its job host, and wait for them (see the class doc);
        run at exit.  Nothing in any other process than the server (a forked copy)."""
        if os.getpid() != self._owner:
            return
        import multiprocess  # Dash forks a job (no job host) as a multiprocess.Process
        mine = [p for p in multiprocess.active_children() if p.pid in self._forked]
        for p in mine:
            with contextlib.suppress(psutil.Error):
                _kill(psutil.Process(p.pid).children(recursive=True))
            p.kill()
        for p in mine:
            p.join(timeout)
        self._forked.clear()
        self.stop_host(timeout)

    def _serve(self, requests: Connection, replies: Connection) -> None:
        """The job host: fork a job for every request until the server closes its end.  The
        requests are pickles, written by the server process itself on a pipe only it holds."""
        signal.signal(signal.SIGCHLD, signal.SIG_IGN)  # the kernel reaps its jobs
        try:
            solver.load_kernels()  # loaded (or compiled) once here, not in every job
        except Exception:  # noqa: BLE001 - a job compiles what it needs
            log.exception("the job host could not load the compiled kernels")
        while True:
            try:
                bkey, *args = requests.recv()
            except EOFError:  # the server has closed its end (or gone): its jobs go too
                running = psutil.Process().children(recursive=True)
                _kill(running)
                psutil.wait_procs(running, timeout=10.0)
                return
            pid = os.fork()
            if pid == 0:
                code = 1
                try:
                    signal.signal(signal.SIGCHLD, signal.SIG_DFL)
                    requests.close()
                    replies.close()
                    self.hosted = True  # its note says so (jobs.started): returned() applies
                    *args, expire = args
                    self.func_registry[bkey](*args, expire=expire)  # Dash's: keeps the answer
                    self.handle.set((RETURNED, os.getpid()), True, expire=RETURNED_S)
                    code = 0
                finally:
                    sys.stdout.flush()
                    sys.stderr.flush()
                    os._exit(code)
            replies.send(pid)

    def returned(self, pid) -> bool:
        """Whether the job `pid`, forked by the job host, returned (Dash had kept its answer for
        the page) before it ended; False for one that ended without (killed)."""
        try:
            return self.handle.get((RETURNED, int(pid))) is not None
        except (TypeError, ValueError, OverflowError):
            return False

    def call_job_fn(self, key, job_fn, args, context):
        """Start a job (Dash's call): by the job host if there is one, else forked here."""
        bkey = next((k for k, f in self.func_registry.items() if f is job_fn), None)
        if self._host is None or bkey is None:
            return self._fork_here(key, job_fn, args, context)
        expire = self.expire
        if expire is None and self.cache_by is None:
            expire = self.UNCACHED_RESULT_EXPIRE
        _, requests, replies, lock = self._host
        try:
            with lock:
                requests.send((bkey, key, self._make_progress_key(key), args, context, expire))
                if replies.poll(HOST_REPLY_MAX_S):
                    return replies.recv()
            why = f"did not answer in {HOST_REPLY_MAX_S:g} s"
        except (OSError, EOFError) as exc:
            why = f"has gone ({type(exc).__name__})"
        log.error("the job host %s; background jobs are forked by the server from now on", why)
        self.stop_host()
        return self._fork_here(key, job_fn, args, context)

    def _fork_here(self, key, job_fn, args, context):
        """Dash's own start of a job: forked by this process (noted, for shutdown)."""
        import multiprocess
        pid = super().call_job_fn(key, job_fn, args, context)
        self._forked.intersection_update({p.pid for p in multiprocess.active_children()})  # ended ones go
        self._forked.add(pid)
        return pid

    def get_result(self, key, job):
        """The result, also of a job that finished between Dash's read and its job_running
        check (Dash reads first, then asks job_running, and takes "not running, no result"
        for a cancelled job: the result written meanwhile would be lost)."""
        result = super().get_result(key, job)
        if result is self.UNDEFINED and job is not None:
            running = server_copy(job) is not None
            if not running:
                result = super().get_result(key, job)  # written just before the job ended
            self._seen.answer = (job, running)  # what Dash's next job_running(job) is told
        return result

    def terminate_job(self, job):
        proc = server_copy(job) if job is not None else None
        if proc is None:
            return
        try:
            for child in proc.children(recursive=True):
                child.kill()
            proc.kill()
            if proc.ppid() == os.getpid():
                proc.wait(1)  # our own child: reap it
        except psutil.Error:
            pass

    def terminate_unhealthy_job(self, job):
        return False  # a dead job is detected by job_running; nothing to kill

    def job_running(self, job):
        seen = getattr(self._seen, "answer", None)
        self._seen.answer = None
        if seen is not None and seen[0] == job:
            return seen[1]
        return job is not None and server_copy(job) is not None


def _kill(procs) -> None:
    """SIGKILL every process of procs that is still there."""
    for p in procs:
        with contextlib.suppress(psutil.Error):
            p.kill()


HOST_REPLY_MAX_S = 120.0  #: the longest wait for the job host to fork a job (it loads the kernels first)
RETURNED = "job-returned"  #: key (with the pid) of the mark a hosted job leaves when it returns
RETURNED_S = 3600  #: how long that mark is kept, s
JOB_NICENESS = 5  #: background jobs run at a lower priority than the requests of the page


def _in_forked_job(niceness: int) -> None:
    """In a forked background job (or the job host): run at `niceness` (the server's plus
    JOB_NICENESS), and point every inherited socket at /dev/null, so that a client connection,
    a listening port or a websocket of the server is never held open by a job."""
    try:
        os.setpriority(os.PRIO_PROCESS, 0, niceness)
    except OSError:
        pass
    try:
        fds = [int(n) for n in os.listdir("/proc/self/fd")]
    except OSError:
        fds = list(range(3, 1024))
    null = os.open(os.devnull, os.O_RDWR)
    for fd in fds:
        try:
            if fd != null and stat.S_ISSOCK(os.fstat(fd).st_mode):
                os.dup2(null, fd)
        except OSError:
            continue
    os.close(null)


@functools.cache
def _register_fork_hook() -> None:
    """Once per process: every child forked from now on is a background job (_in_forked_job)."""
    niceness = os.getpriority(os.PRIO_PROCESS, 0) + JOB_NICENESS
    os.register_at_fork(after_in_child=lambda: _in_forked_job(niceness))


FEATURES = (controls, surfaces, point, flow, beam, design, endbody, simulate)  #: each registers its callbacks on the app


def prewarm(ctx: Context) -> int:
    """Build the figures of every atlas surface (and the loci in u_e, if memoised) now, so that
    no request pays for it; returns how many surfaces were built."""
    n = surfaces.prewarm(ctx)
    try:
        flow.flow_view(ctx, {"beta": solver.BETA_REF})
    except Exception:  # noqa: BLE001 - PreventUpdate or a missing memo: built on demand later
        pass
    return n


def create_app(data: Data, beams=None, warm: bool = True, prewarmed: bool = False,
               job_host: bool = False):
    """The Dash app serving `data`; beams is an app.beam3d.BeamScenes (or None: no 3D view).
    Its figures are built at once (prewarmed) or, with warm, after the warm-up in a thread.
    With job_host (the servers: python -m app, app.wsgi), background jobs are forked by a job
    host started here, with the atlas loaded (JobManager.start_host); without it (an app in a
    test's process), by the server."""
    _register_fork_hook()
    folder = Path(data.cache_dir) / "jobs"  # Dash pickles job results here: private, ours only
    folder.mkdir(mode=0o700, exist_ok=True)
    manager = JobManager(track(diskcache.Cache(str(folder))))
    ctx = Context(data, beams, manager)
    app = Dash(__name__, title="Beam flutter", update_title=None,
               background_callback_manager=manager,
               assets_folder=str(resources.files(__package__) / "assets"), on_error=on_callback_error,
               compress=True)
    app.ctx = ctx  # for tests and the WSGI entry point
    for feature in FEATURES:
        feature.register(app, ctx)
    app.server.register_error_handler(Exception, _bad_request)
    app.server.add_url_rule("/healthz", "healthz", lambda: health(data))
    app.layout = functools.partial(serve_layout, beams.port if beams is not None else None)
    # what callbacks add to the page (the design table and graph, once a search has a result),
    # for Dash's checks of the callbacks' ids in debug mode
    app.validation_layout = html.Div([app.layout(), *design.result_box([], {})])
    if prewarmed:
        prewarm(ctx)
    if job_host:
        data.atlas()
        manager.start_host()
    if warm:
        threading.Thread(target=lambda: warm_up(data) or prewarm(ctx), name="warm-up",
                         daemon=True).start()
    return app
