"""Shared fixtures: a private, empty solver cache per test session; a tiny atlas."""
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

from support import HANG

os.environ.setdefault("FLUTTER_CACHE_DIR", tempfile.mkdtemp(prefix="flutter-cache-"))


#: the tiny atlas: case 3 on 7 x 6 and case 6 on 6 x 6 (gamma, u_e) nodes
TINY_GRIDS = {3: (np.array([0.1, 0.25, 0.4, 0.55, 0.7, 0.85, 1.0]),
                  np.array([0.1, 1.0, 3.0, 5.0, 7.0, 9.0])),
              6: (np.array([0.3, 0.44, 0.58, 0.72, 0.86, 1.0]),
                  np.array([0.1, 3.0, 5.0, 9.0, 13.0, 19.0]))}


@pytest.fixture(scope="session")
def tiny_atlas(tmp_path_factory):
    """A verified atlas folder of two mechanisms (cases 3 and 6) on the TINY_GRIDS."""
    import solver
    res = {}
    for case, (gamma, u_e) in TINY_GRIDS.items():
        res.update(solver.run_sweep([solver.CASES[case]], gamma, u_e, workers=1))
    return solver.save_atlas(res, tmp_path_factory.mktemp("atlas"), solver.__version__)


#: the modules whose long set-ups start early (see pytest_collection_finish)
LAST = ("test_dockerfile.py", "test_docs.py", "test_load_smoke.py", "test_package.py", "test_reproduce.py")


def _browser(item) -> bool:
    """Whether item is a browser test (tests/browser)."""
    return item.path.parent.name == "browser"


@pytest.hookimpl(trylast=True)  # after pytest's own grouping of the tests by session parameter
def pytest_collection_modifyitems(items):
    """Run the tests in three groups, each in its collected order: the tests that run in this
    process (one core busy, the other free for the set-ups started at collection), then the
    browser tests (Chromium and the app servers keep both cores busy), then the tests of LAST,
    whose set-ups have had all that time to finish."""
    items.sort(key=lambda i: 2 if i.path.name in LAST else 1 if _browser(i) else 0)


#: the solver's compiled kernels, each one called: numba compiles them (about 27 s of CPU) and
#: caches them beside the source, where every later process of this checkout loads them
KERNELS = """
import tempfile
from app.data import Data
from app.server import warm_up
warm_up(Data(cache_dir=tempfile.mkdtemp()))
"""


def _compile_kernels():
    """Run KERNELS in a process with a cache of its own (this session's stays empty); after a
    fresh clone, the app servers, `reproduce --quick` and this process would otherwise each
    compile the same kernels at the same time (about 25 s of CPU each). With the cache there it
    takes about 3 s. A failure is left to the tests that use the kernels to report."""
    env = {**os.environ, "FLUTTER_CACHE_DIR": tempfile.mkdtemp(prefix="flutter-kernels-")}
    subprocess.run([sys.executable, "-c", KERNELS], cwd=Path(__file__).resolve().parents[1], env=env,
                   capture_output=True, timeout=HANG)


def pytest_collection_finish(session):
    """Start the Dockerfile replay's build (a whole install as uid 10001) as soon as its test is
    selected, in a thread, and the other long set-ups in processes (class Early of a test module),
    so that they overlap the other tests instead of adding to them; before the processes that use
    the solver (those and the browser tests' servers, tests/browser/conftest.py), compile its
    kernels once (_compile_kernels)."""
    if session.testsfailed or session.config.option.collectonly:  # no tests will run
        return
    for item in session.items:
        if item.name == "test_build_and_start_as_the_image_user" and os.geteuid() == 0:
            item.module.EarlyBuild.start()  # its install compiles nothing here: started first
            break
    if any(_browser(i) or hasattr(i.module, "Early") for i in session.items):
        _compile_kernels()
    # likewise the other set-ups that take long and need nothing of the session: the wheel and
    # the sdist (test_package.py), `reproduce --quick` (test_reproduce.py) and the docs build
    # (test_docs.py), each in a process
    # and the load test (test_load_smoke.py) with the first browser test, if one is selected
    early = {id(i.module): i.module.Early for i in session.items
             if hasattr(i.module, "Early") and i.module.Early.fixture in i.fixturenames}
    browser = any(_browser(i) for i in session.items)
    for e in early.values():
        if browser and getattr(e, "with_browser", False):
            WITH_BROWSER.append(e)
        else:
            e.start()
    EARLY.extend(early.values())


EARLY = []  #: the set-ups started early (at the end of collection, or with the browser tests)
WITH_BROWSER = []  #: those of EARLY not started yet: started with the first browser test


def pytest_runtest_setup(item):
    """Start the set-ups of WITH_BROWSER with the first browser test."""
    if WITH_BROWSER and _browser(item):
        for e in WITH_BROWSER:
            e.start()
        WITH_BROWSER.clear()


def pytest_sessionfinish(session):
    """Wait for the removal of the Dockerfile replay's folder (started after its test); if the
    test never ran (the run stopped early), wait for its build, stop its server, remove the folder.
    Stop and remove what the other early set-ups left (see pytest_collection_finish)."""
    for item in getattr(session, "items", []):
        if item.name == "test_build_and_start_as_the_image_user":
            build = item.module.EarlyBuild
            if build.cleanup is not None:
                build.cleanup.join()
            elif build.started is not None:
                build.abandon()
            break
    for e in EARLY:
        e.abandon()
