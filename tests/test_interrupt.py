"""Ctrl-C and SIGTERM during the long commands (sweep, atlas, reproduce): real signals to a real
process; it stops its workers, says in one line how many chunks are saved, exits 130 / 143 and
leaves no process behind; a rerun resumes from the saved chunks (issue 13, item 4).  "No process
behind" is checked right after the exit, not seconds later: every descendant the command had
(its workers, multiprocessing's resource tracker) has ended by then (issue 26, item 5).

Every wait is on an event (a progress bar showing a saved chunk, worker processes existing, the
process ending); the time bounds are only safety nets against a hang.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

import psutil
import pytest

from support import HANG, Descendants, end_group, free_port, wait_http  # HANG: a safety net against a hang, far above what any step takes on a busy machine
#: spawned workers of `--workers 2`: the command computes beside them, so one
SPAWNED = 1
LINE = re.compile(r"^interrupted: (\d+) of (\d+) chunks saved; run the same command to resume$", re.M)


class Run:
    """`python -m solver ARGS` (or `python -c CODE ARGS`) in its own session, stderr collected as
    it comes, its descendants watched."""

    def __init__(self, args, cache, cwd, code=None):
        env = {**os.environ, "FLUTTER_CACHE_DIR": str(cache)}
        start = ["-m", "solver"] if code is None else ["-c", code]
        self.proc = subprocess.Popen([sys.executable, *start, *args], cwd=cwd, env=env,
                                     stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                     start_new_session=True)
        self.err, self.changed = b"", threading.Condition()
        self.family = Descendants(self.proc.pid)
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        while chunk := self.proc.stderr.read1(4096):
            with self.changed:
                self.err += chunk
                self.changed.notify_all()
        with self.changed:
            self.changed.notify_all()

    @property
    def text(self) -> str:
        return self.err.decode(errors="replace")

    def wait_for(self, predicate, what):
        """Block until predicate() holds (checked on every output and every second)."""
        deadline = time.monotonic() + HANG
        with self.changed:
            while not predicate():
                assert self.proc.poll() is None, f"ended before {what}: {self.text[-2000:]}"
                assert time.monotonic() < deadline, f"never saw {what}: {self.text[-2000:]}"
                self.changed.wait(1.0)

    def bar(self, desc):
        """(done, total) of the last state of the progress bar named desc, or None."""
        states = re.findall(rf"{desc}:\s+\d+%\|[^|]*\|\s*(\d+)/(\d+)", self.text)
        return tuple(map(int, states[-1])) if states else None

    def workers(self):
        return [p for p in psutil.Process(self.proc.pid).children(recursive=True)
                if "spawn_main" in " ".join(p.cmdline())]  # not the resource tracker

    def stop(self, signum, group=False):
        """Send signum (to the whole process group: a terminal's Ctrl-C); then the exit code,
        the seconds to exit, and the descendants still running right after it exited."""
        t0 = time.monotonic()
        (os.killpg if group else os.kill)(self.proc.pid, signum)
        code = self.proc.wait(HANG)
        alive = self.family.outlived()
        took = time.monotonic() - t0
        self.family.sweep_up(alive)
        return code, took, alive


def check_stopped(run, code, took, alive, expect_code):
    assert code == expect_code, run.text[-2000:]
    assert not alive, f"left behind: {alive}"
    assert took < 60, took  # "within a few seconds"; the margin is for a loaded machine
    assert "Traceback" not in run.text, run.text[-3000:]
    lines = [ln for ln in run.text.replace("\r", "\n").splitlines() if ln.startswith("interrupted")]
    assert len(lines) == 1, run.text[-2000:]
    return lines[0]


def test_sweep_ctrl_c_stops_workers_and_resumes(tmp_path):
    args = ["sweep", "--case", "1", "--gamma", "0.1:0.9:240", "--ue", "1:8:8", "--workers", "2",
            "--out", str(tmp_path / "s.npz")]
    run = Run(args, tmp_path / "cache", tmp_path)
    run.wait_for(lambda: (run.bar("sweep") or (0,))[0] >= 1, "a chunk saved")
    assert len(run.workers()) == SPAWNED
    code, took, alive = run.stop(signal.SIGINT, group=True)  # as a terminal's Ctrl-C
    line = check_stopped(run, code, took, alive, 130)
    saved, total = map(int, LINE.match(line).groups())
    assert total == 10 and 1 <= saved < total, line
    assert not (tmp_path / "s.npz").exists()

    again = Run(args, tmp_path / "cache", tmp_path)  # resumes: its bar starts at the saved chunks
    again.wait_for(lambda: again.bar("sweep") is not None, "the progress bar")
    assert again.bar("sweep")[0] >= saved
    code, took, alive = again.stop(signal.SIGTERM)
    line = check_stopped(again, code, took, alive, 143)
    assert int(LINE.match(line).group(1)) >= saved


@pytest.mark.parametrize("when", ["computing", "starting"])
def test_sweep_all_ctrl_c_leaves_no_process_at_the_exit(tmp_path, when):
    """The issue's run: Ctrl-C on `sweep --all --workers 2` while its worker computes, and while
    it still starts up (a Ctrl-C then is raised once the pool has started); no descendant
    (the worker, multiprocessing's resource tracker) runs when the command has exited."""
    args = ["sweep", "--all", "--gamma", "0.1:0.9:48", "--ue", "1:8:8", "--workers", "2",
            "--out", str(tmp_path / "s.npz")]
    run = Run(args, tmp_path / "cache", tmp_path)
    if when == "computing":
        run.wait_for(lambda: (run.bar("sweep") or (0,))[0] >= 1 and len(run.workers()) == SPAWNED,
                     "a chunk saved and the worker")
    else:
        run.wait_for(lambda: len(run.workers()) == SPAWNED, "the worker started")
    code, took, alive = run.stop(signal.SIGINT, group=True)
    line = check_stopped(run, code, took, alive, 130)
    assert LINE.match(line), line
    assert len(run.family.seen) >= SPAWNED  # the watch saw the worker


def test_a_finished_parallel_sweep_leaves_no_process_at_the_exit(tmp_path):
    """Without an interrupt too: the worker and the resource tracker have ended when the
    command exits, and the tracker had nothing to clean up (no 'leaked semaphore' warning)."""
    run = Run(["sweep", "--case", "1", "--gamma", "0.1:0.9:48", "--ue", "1:2:2", "--workers", "2",
               "--out", str(tmp_path / "s.npz")], tmp_path / "cache", tmp_path)
    code = run.proc.wait(HANG)
    alive = run.family.outlived()
    run.family.sweep_up(alive)
    assert code == 0 and not alive, (alive, run.text[-2000:])
    assert any("spawn_main" in w for w in run.family.what.values()), run.family.what  # it had a worker
    assert "leaked" not in run.text and "Traceback" not in run.text, run.text[-2000:]


#: `python -m solver` with a Ctrl-C (SIGINT to the process group) sent as the design search
#: starts its first sweep: the search is over in about a second, too soon to be hit from outside
DESIGN_HIT = """
import os, signal, sys
import solver._design as design
from solver.__main__ import main
sweep = design.sweep
def hit(*args, **kwargs):
    os.killpg(0, signal.SIGINT)
    return sweep(*args, **kwargs)
design.sweep = hit
sys.exit(main(sys.argv[1:]))
"""


def test_design_ctrl_c_exits_130_and_leaves_nothing(tmp_path):
    """`design` at a beta off the atlas computes its columns in its own process: a Ctrl-C there
    exits 130 with the one line and leaves nothing running."""
    run = Run(["design", "--ue", "5", "--beta", "0.7"], tmp_path / "cache", tmp_path, code=DESIGN_HIT)
    code = run.proc.wait(HANG)
    alive = run.family.outlived()
    run.family.sweep_up(alive)
    line = check_stopped(run, code, 0.0, alive, 130)
    assert line == "interrupted; run the same command to resume (finished results are cached)", line


def test_atlas_sigterm_one_bar_for_everything(tmp_path):
    run = Run(["atlas", "--out", str(tmp_path / "atlas"), "--workers", "2"], tmp_path / "cache", tmp_path)
    run.wait_for(lambda: run.bar("atlas") is not None and len(run.workers()) == SPAWNED, "the bar and the workers")
    import solver
    from solver._runner import CHUNK_ROWS
    chunks = sum(-(-len(solver.atlas_grid(a, s)[0]) // CHUNK_ROWS)
                 for a in solver.ACTUATIONS for s in solver.SENSINGS)
    assert run.bar("atlas")[1] == chunks  # one bar over all 12 mechanisms
    code, took, alive = run.stop(signal.SIGTERM)
    line = check_stopped(run, code, took, alive, 143)
    assert LINE.match(line) and int(LINE.match(line).group(2)) == chunks, line
    assert "sweep:" not in run.text and not (tmp_path / "atlas").exists()


@pytest.mark.parametrize("signum, code", [(signal.SIGTERM, 143), (signal.SIGINT, 130)])
def test_reproduce_stops_cleanly(tmp_path, signum, code):
    """During its parallel sweep (--recompute: full grids, several chunks) with SIGTERM; Ctrl-C
    (to the group) while it computes in its own process."""
    args = ["reproduce", "--out", str(tmp_path / "out"), "--recompute", "--workers", "2"]
    run = Run(args, tmp_path / "cache", tmp_path)
    if signum == signal.SIGTERM:
        run.wait_for(lambda: len(run.workers()) == SPAWNED, "the sweep's workers")
    else:
        run.wait_for(lambda: (tmp_path / "out").is_dir(), "the report started")
    got, took, alive = run.stop(signum, group=signum == signal.SIGINT)
    line = check_stopped(run, got, took, alive, code)
    if signum == signal.SIGTERM:
        assert LINE.match(line), line
    else:
        assert line == "interrupted; run the same command to resume (finished results are cached)" \
            or LINE.match(line), line


def test_ctrl_c_while_the_pool_starts_is_raised_not_lost(monkeypatch):
    """A Ctrl-C that lands while the worker processes are being started (reproduce starts a pool
    per case, so a terminal's Ctrl-C can fall in that window) is raised once the pool has
    started; the workers ignore SIGINT and do not keep it blocked."""
    import multiprocessing as mp

    from solver import Interrupted, interrupts
    from solver._runner import local_pool

    spawn = type(mp.get_context("spawn"))
    start = spawn.Pool

    def pool_hit_by_ctrl_c(self, *args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)  # arrives during the pool's start
        return start(self, *args, **kwargs)

    monkeypatch.setattr(spawn, "Pool", pool_hit_by_ctrl_c)
    seen = []
    with pytest.raises(Interrupted) as stopped, interrupts():
        with local_pool(1) as pool:
            seen.append(pool.apply(signal.getsignal, (signal.SIGINT,)))
            seen.append(pool.apply(signal.pthread_sigmask, (signal.SIG_BLOCK, ())))
    assert stopped.value.signum == signal.SIGINT
    assert seen == [], "the Ctrl-C was held until the pool ran a task"
    monkeypatch.setattr(spawn, "Pool", start)
    before = signal.getsignal(signal.SIGINT)  # another test's library may have set its own
    with local_pool(1) as pool:  # no signal: the workers ignore SIGINT, with it unblocked
        assert pool.apply(signal.getsignal, (signal.SIGINT,)) == signal.SIG_IGN
        assert signal.SIGINT not in pool.apply(signal.pthread_sigmask, (signal.SIG_BLOCK, ()))
    assert signal.getsignal(signal.SIGINT) is before  # restored


def test_a_ctrl_c_while_a_worker_is_spawned_is_not_lost(monkeypatch):
    """A SIGINT that reaches the parent while it spawns a worker (the worker must start with
    SIGINT kept from it) is raised once the pool has started, not dropped: the parent blocks it
    for those milliseconds instead of ignoring it (ignored, `reproduce` once ran to its end
    after a Ctrl-C and exited 0)."""
    import multiprocessing.context as mpc

    from solver import Interrupted, interrupts
    from solver._runner import local_pool

    popen = mpc.SpawnProcess._Popen

    def spawn_hit_by_ctrl_c(process_obj):
        os.kill(os.getpid(), signal.SIGINT)  # inside the spawn
        return popen(process_obj)

    monkeypatch.setattr(mpc.SpawnProcess, "_Popen", staticmethod(spawn_hit_by_ctrl_c))
    with pytest.raises(Interrupted) as stopped, interrupts():
        with local_pool(1) as pool:
            pool.apply(int, ("1",))
    assert stopped.value.signum == signal.SIGINT


def test_a_signal_in_a_deferred_block_waits_for_the_checkpoint():
    """Inside `deferred()` (a sweep's chunk computed in this process) a SIGTERM is raised at the
    next checkpoint (the sweep's next column), not inside whatever runs, e.g. compiled code
    (numba turns an exception raised there by the handler into a SystemError: seen as
    'computation failed: SystemError' after a Ctrl-C)."""
    from solver import Interrupted, interrupts
    from solver._interrupt import checkpoint, deferred, interrupt_in

    reached = []
    with pytest.raises(Interrupted) as stopped, interrupts():
        with deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler has run by now (it runs between bytecodes)
                pass
            reached.append("after the signal")
            checkpoint()
            reached.append("after the checkpoint")
    assert reached == ["after the signal"] and stopped.value.signum == signal.SIGTERM
    try:  # the SystemError numba raises carries the interrupt as its cause
        try:
            raise Interrupted(signal.SIGINT)
        except Interrupted as exc:
            raise SystemError("returned a result with an exception set") from exc
    except SystemError as exc:
        assert isinstance(interrupt_in(exc), Interrupted)
    assert interrupt_in(ValueError("no")) is None


#: a safety net for a server's exit (a second or two): one that waits for jobs that never end
EXIT_S = 120

#: a server process with two background jobs that never end, one forked by the server itself
#: (Dash's own way) and one by its job host; prints their pids and waits to be stopped
JOBS = """
import sys, time
from dash import Input, Output
from app.data import Data
from app.server import create_app
app = create_app(Data(None, sys.argv[1]), warm=False)
manager = app._background_manager

@app.callback(Output("slow-out", "data"), Input("slow-in", "data"), background=True,
              prevent_initial_call=True)
def slow(value):
    time.sleep(3600)

slow_fn = list(manager.func_registry.values())[-1]
here = manager.call_job_fn("here", slow_fn, [1], {})
manager.start_host()
hosted = manager.call_job_fn("hosted", slow_fn, [1], {})
print(here, hosted, manager._host[0], flush=True)
time.sleep(3600)
"""


def test_dashboard_jobs_end_with_the_server(tmp_path):
    """The dashboard's background runs: a server stopped by a signal (to it alone: the jobs do
    not get it) has ended its jobs, those it forked and those of its job host, and the host,
    when it exits."""
    proc = subprocess.Popen([sys.executable, "-c", JOBS, str(tmp_path / "cache")], cwd=tmp_path,
                            stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True,
                            start_new_session=True)
    family = Descendants(proc.pid)
    try:
        here, hosted, host = map(int, proc.stdout.readline().split())
        assert psutil.Process(here).ppid() == proc.pid and psutil.Process(hosted).ppid() == host
        deadline = time.monotonic() + HANG
        while not {here, hosted, host} <= set(family.seen):
            assert time.monotonic() < deadline, family.seen
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGINT)
        try:  # a server that waits for its jobs (multiprocessing joins them at exit) never ends
            proc.wait(EXIT_S)
        except subprocess.TimeoutExpired:
            pytest.fail(f"the server did not exit in {EXIT_S} s (waiting for its jobs?)")
        alive = family.outlived()
    finally:
        end_group(proc)
    family.sweep_up(alive)
    assert not alive, f"left behind: {alive}"


def test_dashboard_sigterm_ends_the_job_host_first(tmp_path):
    """`python -m app` stopped with SIGTERM (as `docker stop` does) exits 143 through its
    clean-up: its job host (a forked copy of the server) has ended when it exits."""
    port = free_port()
    env = {**os.environ, "FLUTTER_CACHE_DIR": str(tmp_path / "solver-cache")}
    proc = subprocess.Popen([sys.executable, "-m", "app", "--port", str(port), "--no-3d", "--cache-dir",
                             str(tmp_path / "cache")], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    family = Descendants(proc.pid)
    try:
        wait_http(f"http://127.0.0.1:{port}/healthz", proc)
        deadline = time.monotonic() + HANG
        while not family.seen:  # the job host
            assert time.monotonic() < deadline
            time.sleep(0.05)
        os.kill(proc.pid, signal.SIGTERM)
        code = proc.wait(HANG)
        alive = family.outlived()
    finally:
        end_group(proc)
    family.sweep_up(alive)
    assert code == 143 and not alive, (code, alive)
    assert "Traceback" not in proc.stderr.read()
