"""Shared fixtures: a private, empty solver cache per test session; a tiny atlas."""
import os
import tempfile
from pathlib import Path

import numpy as np
import pytest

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


def pytest_collection_finish(session):
    """Note the long set-ups that need nothing of the session: the Dockerfile replay's build (a
    whole install as uid 10001, in a thread), the wheel and the sdist (test_package.py) and
    `reproduce --quick` (test_reproduce.py), each in a process (class Early of a test module).
    They start with the first test that is not a browser test (pytest_runtest_setup), so that
    they overlap the other tests instead of adding to them: the browser tests, which run first,
    keep both cores busy, while the tests after them leave about a third of the machine idle."""
    if session.testsfailed or session.config.option.collectonly:  # no tests will run
        return
    for item in session.items:
        if item.name == "test_build_and_start_as_the_image_user" and os.geteuid() == 0:
            PENDING.append(item.module.EarlyBuild)
            break
    early = {id(i.module): i.module.Early for i in session.items
             if hasattr(i.module, "Early") and i.module.Early.fixture in i.fixturenames}
    PENDING.extend(early.values())
    EARLY.extend(early.values())


def pytest_runtest_setup(item):
    """Start the noted long set-ups (see pytest_collection_finish) at the first test that is not
    a browser test."""
    if PENDING and Path(__file__).parent / "browser" not in Path(item.path).parents:
        for e in PENDING:
            e.start()
        PENDING.clear()


PENDING = []  #: the long set-ups not started yet
EARLY = []  #: the set-ups of the Early classes (pytest_collection_finish)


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
