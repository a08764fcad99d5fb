"""A process forked while another thread holds numba's compiler lock (the dashboard's background
jobs are forks of a threaded server, forked while other requests compile or load kernels) must
not inherit the lock held: it would block for ever at its first compile (seen: a u_e-loci job
polled 1940 times).  Each case runs in a fresh interpreter."""
from __future__ import annotations

import subprocess
import sys
import textwrap

from support import HANG

SCRIPT = textwrap.dedent("""
    import os, sys, threading, time
    {imports}
    from numba import njit
    from numba.core.compiler_lock import global_compiler_lock

    held = threading.Event()

    def hold():  # a thread in the middle of a compile
        with global_compiler_lock:
            held.set()
            time.sleep(1.0)

    threading.Thread(target=hold).start()
    held.wait()
    pid = os.fork()
    if pid == 0:  # the child compiles a function of its own
        f = njit(lambda x: x + 1)
        os._exit(0 if f(1) == 2 else 3)
    end = time.monotonic() + float(sys.argv[1])
    while time.monotonic() < end:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            print("exit", os.waitstatus_to_exitcode(status))
            break
        time.sleep(0.05)
    else:
        os.kill(pid, 9)
        os.waitpid(pid, 0)
        print("blocked")
""")


def _run(imports: str, wait_s: float) -> str:
    r = subprocess.run([sys.executable, "-c", SCRIPT.format(imports=imports), str(wait_s)],
                       capture_output=True, text=True, timeout=HANG)
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.strip()


def test_a_fork_during_a_compile_waits_for_it_and_the_child_compiles():
    # solver registers the fork hook; the child must finish (a generous bound: a busy machine)
    assert _run("import solver", 600) == "exit 0"


def test_without_the_hook_the_forked_child_blocks():
    # the control: numba alone, the child inherits the lock held and never compiles
    assert _run("", 5) == "blocked"
