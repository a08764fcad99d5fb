"""Faults: damaged, deleted, planted and overflowing cache entries, a damaged or missing atlas, a
background run that ends without a result.  Each time the app keeps answering, says what
happened, recomputes what it can, and a result it had finished is not lost.

Reference values are the solver's own (a recomputation must equal the first computation).
"""
from __future__ import annotations

import json
import logging
import os
import shutil
import sqlite3
import time
from pathlib import Path

import diskcache
import psutil
import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

import solver
from solver.store import open_cache
from app import flow, jobs, point, surfaces
from app.common import Context
from app.data import Data
from app.query import DEFAULT, Point
from app.server import health
from support import wait_until

KEY, G, U = DEFAULT.key, DEFAULT.gamma, DEFAULT.u_e  # case 3 at (0.85, 5), a tiny-atlas node
B = solver.BETA_REF
P = DEFAULT.point


class Planted:
    """Unpickling this creates `marker` (a stand-in for code planted in a cache)."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


@pytest.fixture
def data(tiny_atlas, tmp_path):
    return Data(tiny_atlas, tmp_path / "cache")


def _memo_files(d: Data) -> list[Path]:
    return [p for p in (d.cache_dir / "memo").rglob("*.val")]


def _selection(**kw) -> dict:
    return {**DEFAULT.to_dict(), **kw}


def test_damaged_memo_entries_are_discarded_reported_and_recomputed(data, caplog):
    first = data.compute_point(P)
    files = _memo_files(data)
    assert files, "the loci are stored as a file of the memo"
    for f in files:
        f.write_bytes(b"\x00\xffnot json")
    with caplog.at_level(logging.WARNING, logger="app"):
        assert data.point(P) is None
    assert "damaged memo entry" in caplog.text
    # the page says so once, and files the recomputation (a background run)
    fig, rows, status, request, token = point.point_view(Context(data), _selection(), compute=False)
    assert "damaged" in status and request["key"] == KEY and token is None
    assert not data.discarded("point", *P.memo)
    again = data.compute_point(P)
    assert again == first and data.point(P) == first
    # computed in the request, and the page says so
    for f in _memo_files(data):
        f.write_bytes(b"\x00\xffnot json")
    fig, rows, status, request, token = point.point_view(Context(data), _selection())
    assert "damaged" in status and "computed again" in status and request is no_update and token["key"] == KEY
    assert data.point(P) == first


def test_damaged_inline_entries_and_deleted_files(data):
    """Small values live in the sqlite file, large ones in files: damage the first, delete the
    second; both are recomputed to the same numbers."""
    flow = data.compute_flow(B)  # large: a file
    data.memo_set({"x": 1}, "small")
    with sqlite3.connect(data.cache_dir / "memo" / "cache.db") as db:
        db.execute("UPDATE Cache SET value = ? WHERE value IS NOT NULL", ("{not json",))
    assert data.memo_get("small") is None and data.discarded("small")
    for f in _memo_files(data):
        f.unlink()
    assert data.memo_get("flow", B) is None  # (data.flow(B) is the shipped one at the atlas' beta)
    assert data.compute_flow(B) == flow == data.flow(B)


def test_memo_folder_deleted_while_serving(data):
    first = data.compute_point(P)
    shutil.rmtree(data.cache_dir / "memo")
    got = data.point(P)
    assert got is None or got == first
    assert data.compute_point(P) == first
    body, status = health(data)
    assert status in (200, 503) and body["atlas"] == "ok"


def test_planted_pickle_is_refused_not_unpickled(data, tmp_path):
    marker = tmp_path / "unpickled"
    raw = diskcache.Cache(str(data.cache_dir / "memo"))  # diskcache's default Disk pickles
    raw.set(data._memo_key("point", *P.memo), Planted(marker))
    raw.close()
    assert data.point(P) is None and data.discarded("point", *P.memo)
    assert not marker.exists()
    # the solver's cache too
    from solver import _cache
    cache = _cache.SolverCache().store()
    assert cache is not None
    full = json.dumps(["v", _cache.FORMAT, "planted"])
    plain = diskcache.Cache(cache.directory)
    plain.set(full, Planted(marker))
    plain.close()
    assert _cache.cached_json(("planted",), lambda: 7, lambda v: v, lambda v: v) == 7
    assert not marker.exists()
    with pytest.raises(TypeError, match="cache values must be str"):
        open_cache(tmp_path / "c", 2 ** 20).set("k", {"a": 1})


def test_solver_caches_share_no_state(tmp_path, monkeypatch):
    """No module state in solver._cache (issue 27, item 3): each SolverCache owns its folder and
    connection; cached_json reads $FLUTTER_CACHE_DIR when called (a changed folder is used, 'off'
    stores nothing); a sweep's chunks go to the folder named when it runs."""
    import numpy as np

    import solver
    from solver import _cache
    key, calls = ("share-no-state",), []

    def compute():
        calls.append(1)
        return 7

    with _cache.SolverCache(tmp_path / "a") as a, _cache.SolverCache(tmp_path / "b") as b:
        assert a.cached_json(key, compute, int, int) == 7 and b.cached_json(key, compute, int, int) == 7
        assert len(calls) == 2  # b did not see a's entry
        assert a.cached_json(key, compute, int, int) == 7 and len(calls) == 2  # a did
        assert a.store().directory != b.store().directory
    for folder in ("c", "off", "c"):
        monkeypatch.setenv("FLUTTER_CACHE_DIR", str(tmp_path / folder) if folder != "off" else "off")
        _cache.cached_json(key, compute, int, int)
    assert len(calls) == 4  # c computed once, off once, c again from its entry
    assert not (tmp_path / "off").exists() and not hasattr(_cache, "_cache")
    monkeypatch.setenv("FLUTTER_CACHE_DIR", str(tmp_path / "sweeps"))
    solver.run_sweep([solver.CASES[3]], np.array([0.85]), np.array([5.0]), workers=1)
    assert any((tmp_path / "sweeps").iterdir())


def test_cache_size_limit_evicts_old_entries_and_keeps_serving(tiny_atlas, tmp_path):
    """Past the limit the oldest entries go, only as many as needed, never the one just written."""
    d = Data(tiny_atlas, tmp_path / "cache", memo_limit_mb=0.3)
    points = [(g, u) for g in (0.85, 0.7, 0.55) for u in (3.0, 5.0, 7.0)]  # ~45 kB of loci each
    results = []
    for g, u in points:
        results.append(d.compute_point(Point(DEFAULT.mechanism, g, u, B)))
        assert d.memo().volume() <= d.memo_limit
        assert d.point(Point(DEFAULT.mechanism, g, u, B)) == results[-1]
    kept = [d.point(Point(DEFAULT.mechanism, g, u, B)) is not None for g, u in points]
    assert kept == sorted(kept) and 3 <= sum(kept) < len(points)  # the oldest went first
    assert not d.discarded("point", KEY, *points[0], B)  # evicted, not damaged
    fig, rows, status, request, token = point.point_view(Context(d), _selection(gamma=0.85, u_e=3.0), compute=False)
    assert request["gamma"] == 0.85 and status == ""  # an evicted point is simply recomputed
    assert d.compute_point(Point(DEFAULT.mechanism, *points[0], B)) == results[0]


def test_failed_memo_write_still_returns_the_result(data, monkeypatch, caplog):
    def full(*_a, **_k):
        raise OSError(28, "No space left on device")
    monkeypatch.setattr(data.memo(), "set", full)
    with caplog.at_level(logging.WARNING, logger="app"):
        out = data.compute_point(P)
    assert out["critical"]["success"] and "could not memoise" in caplog.text
    cp = solver.critical(solver.CASES[3], G, U)
    assert out["critical"]["c_cr"] == pytest.approx(cp.c_cr, rel=1e-12)


def _damage(atlas: Path, how: str) -> Path:
    manifest = json.loads((atlas / "manifest.json").read_text())
    npz = atlas / Path(next(iter(manifest["mechanisms"].values()))["path"]).name
    if how == "checksum":
        b = bytearray(npz.read_bytes())
        b[len(b) // 2] ^= 0xFF
        npz.write_bytes(bytes(b))
    elif how == "missing":
        npz.unlink()
    elif how == "manifest":
        (atlas / "manifest.json").write_text('{"format": "beam-flutter-atlas", "version": 1}')
    elif how == "no-manifest":
        (atlas / "manifest.json").unlink()
    return atlas


@pytest.mark.parametrize("how, says", [("checksum", "fails its checksum"), ("missing", "is missing"),
                                       ("manifest", "malformed"), ("no-manifest", "cannot read")])
def test_damaged_atlas_is_reported_and_surfaces_are_computed(tiny_atlas, tmp_path, how, says):
    cache = tmp_path / "cache"
    good = Data(tiny_atlas, cache)
    finished = good.compute_point(P)  # a result finished before the damage
    atlas = _damage(Path(shutil.copytree(tiny_atlas, tmp_path / "atlas")), how)
    d = Data(atlas, cache)
    got, msg = d.atlas()
    assert got is None and says in msg and str(tmp_path) not in msg
    body, status = health(d)
    assert status == 200 and body["status"] == "degraded" and says in body["atlas"]
    ctx = Context(d)
    sel = _selection()
    *figs, status_div, request = surfaces.surfaces_view(ctx, {"key": KEY, "beta": B}, sel)
    assert request["key"] == KEY and says in json.dumps(status_div, default=str)
    assert d.point(P) == finished  # not lost
    fig, rows, status_text, request, token = point.point_view(ctx, sel)
    assert request is no_update and token["key"] == KEY  # answered from the memo


def test_atlas_errors_never_leak_paths(tmp_path):
    with pytest.raises(solver.AtlasError) as e:
        solver.load_atlas(tmp_path / "nowhere")
    assert str(tmp_path) not in str(e.value) and "No such file" in str(e.value)


# --- a background run whose process ends without a result --------------------------------

@pytest.fixture
def quick_watch(monkeypatch):
    monkeypatch.setattr(jobs, "JOB_START_WAIT_S", 0.2)


def test_watch_refiles_a_run_that_ended_without_a_result(data, quick_watch):
    sel = _selection()
    request = {"key": KEY, "gamma": G, "u_e": U, "beta": B, "t": 1.0}
    assert data.point(P) is None
    req, text, seen = jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)
    assert req["retry"] == 1 and req["t"] > 1.0 and "stopped before it finished" in text \
        and "attempt 2 of 3" in text and seen is no_update
    req2, text2, _ = jobs.watch_view(Context(data), "point", point.ready, False, req, sel, 0, None)
    assert req2["retry"] == 2 and "attempt 3 of 3" in text2
    req3, text3, _ = jobs.watch_view(Context(data), "point", point.ready, False, req2, sel, 0, None)
    assert req3 is no_update and "stopped 3 times" in text3
    # the re-filed run is accepted by the job and says it was retried
    fig, rows, status, token = point.point_job_view(Context(data), lambda _p: None, req, sel)
    assert "attempt 2" in status and token["key"] == KEY


class _Marks:
    """A job manager's marks of the hosted jobs that returned (app.server.JobManager.returned)."""

    def __init__(self):
        self.pids = set()

    def returned(self, pid):
        return pid in self.pids


def test_watch_refiles_a_run_killed_after_storing_its_result(data, quick_watch):
    """A hosted run that stored its result and was killed before Dash kept its answer: the page
    got nothing (it said "computing" for ever, seen in the browser's fault test); filed again.
    The same run having returned, still alive, or not forked by the job host: nothing to do."""
    sel = _selection()
    request = {"key": KEY, "gamma": G, "u_e": U, "beta": B, "t": 1.0}
    data.compute_point(P)  # the result is stored
    marks, gone = _Marks(), 2 ** 22 + 12345
    ctx = Context(data, None, marks)
    data.memo_set({"pid": gone, "t": 1.0, "hosted": True}, "job", "point", *P.memo)
    req, text, _ = jobs.watch_view(ctx, "point", point.ready, False, request, sel, 0, None)
    assert req["retry"] == 1 and req["t"] > 1.0 and "stopped before it finished" in text
    assert not jobs.delivered(ctx, "point", request) and jobs.delivered(ctx, "point", req)  # another run's note
    marks.pids.add(gone)  # it returned: its answer reached the page
    with pytest.raises(PreventUpdate):
        jobs.watch_view(ctx, "point", point.ready, False, request, sel, 0, None)
    marks.pids.clear()
    data.memo_set({"pid": os.getpid(), "t": 1.0, "hosted": True}, "job", "point", *P.memo)
    with pytest.raises(PreventUpdate):  # alive: still handing it on
        jobs.watch_view(ctx, "point", point.ready, False, request, sel, 0, None)
    data.memo_set({"pid": gone, "t": 1.0}, "job", "point", *P.memo)
    with pytest.raises(PreventUpdate):  # forked by the server (no job host): as stored
        jobs.watch_view(ctx, "point", point.ready, False, request, sel, 0, None)


def test_watch_waits_for_a_run_slow_to_start(data, quick_watch):
    """A run forked after its request but slow to write its note (niced, on a busy machine) is
    still starting, not stopped: the watch waits for its note instead of filing it again."""
    sel = _selection()
    request = {"key": KEY, "gamma": G, "u_e": U, "beta": B, "t": time.time()}
    pid = os.fork()
    if pid == 0:  # the job: a copy of this process that says it has started only after 1 s
        try:
            time.sleep(1.0)
            jobs.started(Context(data), "point", request)
            time.sleep(2.0)
        finally:
            os._exit(0)
    try:
        t0 = time.monotonic()
        with pytest.raises(PreventUpdate):  # still at work: nothing to do
            jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)
        assert time.monotonic() - t0 >= 0.9  # it waited for the note (JOB_START_WAIT_S is 0.2 here)
    finally:
        os.waitpid(pid, 0)
    # once that copy has ended, the same request is a run that stopped: filed again
    assert jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)[0]["retry"] == 1


def test_watch_leaves_finished_cancelled_and_still_working_runs_alone(data, quick_watch):
    sel = _selection()
    request = {"key": KEY, "gamma": G, "u_e": U, "beta": B, "t": 1.0}
    # an older run of the same point ended, the run of this request is still at work (its note
    # names a live copy of the server: this process)
    jobs.started(Context(data), "point", request)
    with pytest.raises(PreventUpdate):
        jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)
    data.memo_set({"pid": 2 ** 22 + 12345, "t": 1.0}, "job", "point", *P.memo)  # gone
    assert jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)[0]["retry"] == 1
    data.memo_set({"pid": os.getpid(), "t": 0.5}, "job", "point", *P.memo)  # an older run's
    assert jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)[0]["retry"] == 1
    with pytest.raises(PreventUpdate):  # still running
        jobs.watch_view(Context(data), "point", point.ready, True, request, sel, 0, None)
    req, text, seen = jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 1, {"cancels": 0})
    assert req is no_update and "cancelled" in text and seen == {"cancels": 1}
    # a cancel whose run stopped after the page moved on to another point: no "cancelled" under it
    req, text, seen = jobs.watch_view(Context(data), "point", point.ready, False, {**request, "gamma": 0.7},
                                      sel, 1, {"cancels": 0})
    assert req is no_update and text is no_update and seen == {"cancels": 1}
    with pytest.raises(PreventUpdate):  # a stale request (the selection moved on)
        jobs.watch_view(Context(data), "point", point.ready, False, {**request, "gamma": 0.7}, sel, 0, None)
    data.compute_point(P)
    with pytest.raises(PreventUpdate):  # finished: nothing to do
        jobs.watch_view(Context(data), "point", point.ready, False, request, sel, 0, None)
    for forged in (None, "x", [], {"retry": "many"}):  # forged payloads: no update, no error
        with pytest.raises(PreventUpdate):
            jobs.watch_view(Context(data), "point", point.ready, False, forged, sel, "9", forged)
    data.compute_flow(B)
    with pytest.raises(PreventUpdate):
        jobs.watch_view(Context(data), "flow", flow.ready, False, {"beta": B}, sel, 0, None)


def test_watch_after_results_arrived_neither_retries_nor_says_cancelled(data, quick_watch):
    """Two races of issue 14: a run that finished (its note names a process that has exited)
    while the watch waited for its note is not filed again ("attempt 2 of 3" beside the results),
    and a Cancel pressed as the result arrived does not put "cancelled" beside it."""
    ctx = Context(data)
    sel = _selection()
    request = {"key": KEY, "gamma": G, "u_e": U, "beta": B, "t": 1.0}
    data.memo_set({"pid": 2 ** 22 + 12345, "t": 1.0}, "job", "point", *P.memo)  # has exited
    calls = []

    def arrives_meanwhile(ctx_, sel_):  # not there at the first look, there after the wait
        calls.append(1)
        return len(calls) > 1
    with pytest.raises(PreventUpdate):
        jobs.watch_view(ctx, "point", arrives_meanwhile, False, request, sel, 0, None)
    req, text, seen = jobs.watch_view(ctx, "point", lambda *_: True, False, request, sel, 1, {"cancels": 0})
    assert req is no_update and text is no_update and seen == {"cancels": 1}
    req, text, seen = jobs.watch_view(ctx, "point", lambda *_: False, False, request, sel, 2, seen)
    assert "cancelled" in text and seen == {"cancels": 2}  # a real cancel is still reported


def test_job_manager_kills_only_live_copies_of_the_server_and_never_waits_on_zombies(tmp_path):
    """Dash's job handles carry a pid: a job that finished (a zombie of another worker) is left
    alone at once, and a pid reused by an unrelated process is never killed."""
    import multiprocessing
    import subprocess
    import time

    from app.server import JobManager
    m = JobManager(diskcache.Cache(str(tmp_path / "jobs")))
    stranger = subprocess.Popen(["sleep", "30"])
    try:
        assert m.job_running(stranger.pid) is False
        m.terminate_job(stranger.pid)
        assert stranger.poll() is None
    finally:
        stranger.kill()
        stranger.wait()
    fork = multiprocessing.get_context("fork")
    job = fork.Process(target=time.sleep, args=(30,))
    job.start()
    assert m.job_running(job.pid)
    m.terminate_job(job.pid)  # killed and, being our child, reaped
    assert not psutil.pid_exists(job.pid)
    done = fork.Process(target=int)
    done.start()
    wait_until(lambda: psutil.Process(done.pid).status() == psutil.STATUS_ZOMBIE, "the job exited (a zombie)")
    waits = []  # a zombie of another worker is not waited for (it was a 1 s wait each time)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(psutil.Process, "wait", lambda self, *a, **k: waits.append(self.pid))
        m.terminate_job(done.pid)
    assert not waits and m.job_running(done.pid) is False
    done.join()
    for junk in (None, "x", -1, 2 ** 40):
        assert m.job_running(junk) is False
        m.terminate_job(junk)


def test_job_manager_keeps_a_result_written_as_its_job_ends(tmp_path, monkeypatch):
    """Dash reads the result, then asks job_running; a job ending in between must neither lose
    its result nor be taken for a cancelled one."""
    import multiprocessing
    import time

    from app.server import JobManager
    m = JobManager(diskcache.Cache(str(tmp_path / "jobs")))
    gone = multiprocessing.get_context("fork").Process(target=int)
    gone.start()
    gone.join()
    m.handle.set("k", {"out": 1})
    real_get, calls = m.handle.get, []

    def late_get(key, default=None, *a, **kw):  # the first read comes before the job's write
        calls.append(key)
        return m.UNDEFINED if len(calls) == 1 else real_get(key, default, *a, **kw)

    monkeypatch.setattr(m.handle, "get", late_get)
    assert m.get_result("k", gone.pid) == {"out": 1}
    monkeypatch.undo()
    job = multiprocessing.get_context("fork").Process(target=time.sleep, args=(30,))
    job.start()
    assert m.get_result("none", job.pid) is m.UNDEFINED
    job.kill()
    job.join()
    assert m.job_running(job.pid) is True  # what get_result saw: Dash polls again
    assert m.job_running(job.pid) is False


def test_jobs_run_at_lower_priority_without_the_servers_sockets(data):
    """A forked background job must not hold the server's sockets (client keep-alive connections
    were left unanswered) and yields the CPU to the page's requests."""
    import socket
    import stat

    from app import server
    server.create_app(data, warm=False)  # registers the fork hook (once per process)
    listener = socket.create_server(("127.0.0.1", 0))
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:  # the job
        try:
            ok = os.nice(0) >= server.JOB_NICENESS and stat.S_ISCHR(os.fstat(listener.fileno()).st_mode)
            os.write(w, b"1" if ok else b"0")
        finally:
            os._exit(0)
    os.waitpid(pid, 0)
    assert os.read(r, 1) == b"1"
    assert stat.S_ISSOCK(os.fstat(listener.fileno()).st_mode)  # the server keeps its own
    listener.close()
    os.close(r)
    os.close(w)
