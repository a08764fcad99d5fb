"""Background jobs and SQLite across fork(): why the servers fork their jobs from a job host.

SQLite forbids carrying a connection across fork().  A job forked from the threaded server
inherits the state of the connections its other threads have open; forked while one of them
writes, the job can never write (the first test shows it on a bare diskcache).  The job host
(app.server.JobManager.start_host) is a copy of the server made when it had nothing open: its
jobs write while the server writes.
"""
from __future__ import annotations

import os
import threading
import time

import diskcache
import psutil
from dash import Input, Output

from support import HANG, wait_until


def _hold_a_write(cache, release):
    """A thread in a write transaction on cache until release is set; returns (thread, held)."""
    held = threading.Event()

    def hold():
        with cache.transact():
            cache.set("server", "writing")
            held.set()
            release.wait(HANG)

    t = threading.Thread(target=hold)
    t.start()
    held.wait(HANG)
    return t


def test_a_child_forked_during_a_write_can_never_write(tmp_path):
    """The hazard itself (the control of the test below): a plain fork while another thread of
    the parent holds a write transaction; the child's write times out although the parent's
    transaction ends 0.3 s after the fork."""
    cache = diskcache.Cache(str(tmp_path / "c"), timeout=3)
    release = threading.Event()
    t = _hold_a_write(cache, release)
    pid = os.fork()
    if pid == 0:
        try:
            cache.set("child", "wrote")
            os._exit(0)
        except diskcache.Timeout:
            os._exit(3)
        except BaseException:  # noqa: BLE001
            os._exit(4)
    time.sleep(0.3)
    release.set()
    t.join()
    _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 3  # diskcache.Timeout: the lock is never free
    assert cache.get("child") is None


def test_a_job_from_the_host_writes_while_the_server_writes(tiny_atlas, tmp_path):
    """A background job started (through Dash's manager) while a server thread holds a write
    transaction on the memo: its memo write and its result land, and the server reads both."""
    from app.data import Data
    from app.server import create_app

    data = Data(tiny_atlas, tmp_path / "cache")
    app = create_app(data, warm=False)
    manager = app._background_manager

    @app.callback(Output("jobhost-out", "data"), Input("jobhost-in", "data"), background=True,
                  prevent_initial_call=True)
    def job(value):
        data.memo_set({"pid": os.getpid(), "value": value}, "jobhost-test")
        return value * 2

    @app.callback(Output("jobhost-slow", "data"), Input("jobhost-slow-in", "data"), background=True,
                  prevent_initial_call=True)
    def slow(value):
        time.sleep(HANG)

    manager.start_host()
    host = manager._host[0]
    assert psutil.Process(host).ppid() == os.getpid()
    job_fn, slow_fn = list(manager.func_registry.values())[-2:]  # the callbacks registered last
    release = threading.Event()
    t = _hold_a_write(data.memo(), release)
    pid = manager.call_job_fn("jobhost-key", job_fn, [21], {})
    assert psutil.Process(pid).ppid() == host  # forked by the host, not by this process
    time.sleep(0.3)
    release.set()
    t.join()
    end = time.monotonic() + HANG
    while manager.job_running(pid) and time.monotonic() < end:
        time.sleep(0.05)
    assert data.memo_get("jobhost-test") == {"pid": pid, "value": 21}
    assert manager.get_result("jobhost-key", pid) == 42
    assert manager.returned(pid)  # marked before it ended: its answer was kept (jobs.delivered)
    killed = manager.call_job_fn("jobhost-slow", slow_fn, [1], {})
    psutil.Process(killed).kill()
    wait_until(lambda: not manager.job_running(killed), "the killed job gone")
    assert not manager.returned(killed)  # ended without returning
    assert manager.stop_host() == 0  # the host ends with its server's pipe, waited for
    assert not psutil.pid_exists(host)


def test_two_managers_share_no_state(tiny_atlas, tmp_path):
    """No shared mutable state (issue 27, item 3): what one JobManager's get_result saw is told
    to its own next job_running only, and `hosted` (set in a job its host forked) is the
    manager's own: jobs.started notes the flag of the context's manager."""
    from app import jobs
    from app.common import Context
    from app.data import Data
    from app.server import JobManager
    first, second = (JobManager(diskcache.Cache(str(tmp_path / n))) for n in ("a", "b"))
    gone = psutil.Popen(["true"])  # a pid that no longer runs a copy of this server
    gone.wait()
    assert first.get_result("k", os.getpid()) is first.UNDEFINED  # running: a copy of this process
    assert second.job_running(gone.pid) is False  # not told what the first one saw
    assert first.job_running(os.getpid()) is True and getattr(first._seen, "answer", 1) is None
    assert not hasattr(jobs, "HOSTED")
    first.hosted = True  # as in a job its host forked
    data = Data(tiny_atlas, tmp_path / "cache")
    for manager, hosted in ((first, True), (second, False), (None, False)):
        jobs.started(Context(data, None, manager), "flow", {"beta": 0.5, "t": 1.0})
        assert data.memo_get("job", "flow", 0.5, 0.0, 0.0, 0.0)["hosted"] is hosted  # (beta, mu, j, phi)
