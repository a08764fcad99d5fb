"""Browser-test fixtures: Debian's chromium + chromedriver, the app in a subprocess (tiny atlas).

Chromium and chromedriver are installed with apt when missing and we are root;
otherwise the session fails with a clear message (never skipped).
"""
from __future__ import annotations

import contextlib
import os
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace

import pytest

from support import HANG, free_port, wait_http

ROOT = Path(__file__).resolve().parents[2]
CHROMIUM, CHROMEDRIVER = Path("/usr/bin/chromium"), Path("/usr/bin/chromedriver")
ARTIFACTS = ROOT / "artifacts" / "browser"
WINDOW = (1600, 2400)  #: tall: every view on screen (an off-screen frame is not drawn)
CHROME_FLAGS = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                "--disable-background-networking", "--disable-component-update", "--disable-sync",
                f"--window-size={WINDOW[0]},{WINDOW[1]}")


def _install_browser():
    if CHROMIUM.exists() and CHROMEDRIVER.exists():
        return
    if os.geteuid() != 0:
        pytest.fail(f"browser tests need {CHROMIUM} and {CHROMEDRIVER} (Debian packages chromium and "
                    "chromium-driver); install them: sudo apt-get install -y chromium chromium-driver",
                    pytrace=False)
    env = {**os.environ, "DEBIAN_FRONTEND": "noninteractive"}
    for cmd in (["apt-get", "update"], ["apt-get", "install", "-y", "chromium", "chromium-driver"]):
        r = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=900)
        if r.returncode != 0:
            pytest.fail(f"{' '.join(cmd)} failed: {r.stderr[-2000:]}", pytrace=False)
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        pytest.fail("apt-get installed chromium but /usr/bin/chromium or chromedriver is missing",
                    pytrace=False)


@pytest.fixture(scope="session")
def browser_installed():
    _install_browser()
    try:
        import selenium  # noqa: F401
    except ImportError:
        pytest.fail("browser tests need selenium (pip install 'selenium>=4.20')", pytrace=False)
    return True


class Server(str):
    """The base URL of a running app; .pid is its (launcher) process id, .log() what it printed."""
    pid: int


MODES = {"dev": [], "production": ["--production", "--workers", "3"]}
#: the servers push the 3D view once every 10 s (the least --beam-fps allows), not 20 times a
#: second: headless Chromium draws WebGL in software, and every frame pushed keeps it drawing for
#: about half a second (0.5 cores of this 2-core machine for a page at rest at 1 frame a second,
#: 0.05 at 0.1), slowing every other test; a new wave is drawn at once whatever the rate, and
#: nothing here watches the animation itself (tests/test_app.py does, at the default rate)
BEAM_FPS = {"FLUTTER_BEAM_FPS": os.environ.get("FLUTTER_BEAM_FPS", "0.1")}


class Launch:
    """An app subprocess started on free loopback ports (atlas None: the shipped one), not yet
    waited for: the servers of the session start early (see pytest_collection_finish and the
    server fixture) so that their start-up overlaps collection, the tiny atlas and other tests."""

    def __init__(self, mode: str, atlas):
        self.mode, self.atlas, self.port, self.vport = mode, atlas, free_port(), free_port()
        self.cache = tempfile.mkdtemp(prefix="app-cache-")
        self.log = tempfile.TemporaryFile("w+")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "app", *MODES[mode], "--port", str(self.port),
             "--viser-port", str(self.vport), *(["--atlas", str(atlas)] if atlas else []),
             "--cache-dir", self.cache],
            cwd=ROOT, stdout=self.log, stderr=subprocess.STDOUT, env={**os.environ, **BEAM_FPS},
            start_new_session=True)  # its own process group: its jobs end with it
        self.stopped = False

    def ready(self) -> Server:
        """Wait until the page and the 3D view answer; the base URL."""
        wait_http(f"http://127.0.0.1:{self.port}/healthz", self.proc)
        wait_http(f"http://127.0.0.1:{self.vport}/", self.proc)
        url = Server(f"http://127.0.0.1:{self.port}")
        url.pid, url.log = self.proc.pid, self.output
        return url

    def output(self) -> str:
        """What the server has printed so far (its log file read from the start)."""
        fd = self.log.fileno()
        return os.pread(fd, os.fstat(fd).st_size, 0).decode(errors="replace")

    def stop(self):
        if self.stopped:
            return
        self.stopped = True
        proc = self.proc
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)
        with contextlib.suppress(ProcessLookupError):  # a background job left behind (seen: forked
            os.killpg(proc.pid, signal.SIGKILL)  # jobs stuck on a lock held at fork time) goes too
        self.log.seek(0)
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        (ARTIFACTS / f"server-{self.mode}{'' if self.atlas else '-shipped'}.log").write_text(self.log.read())
        self.log.close()
        shutil.rmtree(self.cache, ignore_errors=True)


#: the session's servers by (mode, atlas or None), started once each
LAUNCHED: dict[tuple, Launch] = {}
#: the modes of the `server` fixture that the selected tests use (set at collection)
WANTED: list[str] = []


def _launch(mode: str, atlas) -> Launch:
    key = (mode, str(atlas) if atlas else None)
    if key not in LAUNCHED:
        LAUNCHED[key] = Launch(mode, atlas)
    return LAUNCHED[key]


@pytest.hookimpl(trylast=True)  # after tests/conftest.py's, which compiles the solver's kernels
def pytest_collection_finish(session):
    """Start the shipped-atlas server now if a selected test uses it (it needs no tiny atlas),
    and note which modes of `server` are used (they start together once the tiny atlas exists)."""
    if session.testsfailed or session.config.option.collectonly:  # no tests will run
        return
    items = [i for i in session.items if i.path.parent == Path(__file__).parent]
    WANTED[:] = [m for m in MODES if any(getattr(i, "callspec", None) is not None
                                         and i.callspec.params.get("server") == m for i in items)]
    if any("page_server" in i.fixturenames for i in items):
        _launch("dev", None)


def pytest_sessionfinish(session):
    """Stop every server started early that no fixture stopped (the run ended before its tests)."""
    for launch in LAUNCHED.values():
        launch.stop()


def _serve(mode: str, atlas):
    """The app in a subprocess (atlas None: the shipped one), started now or earlier; yields its URL."""
    launch = _launch(mode, atlas)
    try:
        yield launch.ready()
    finally:
        launch.stop()


@pytest.fixture(scope="session", params=list(MODES))
def server(request, browser_installed, tiny_atlas):
    """The app on the tiny atlas, as the development server and as the production server
    (gunicorn workers, viser in the launcher); yields its base URL. Every mode the selected
    tests use is started at the first request, so the later ones start while the first is used."""
    for mode in WANTED or [request.param]:
        _launch(mode, tiny_atlas)
    yield from _serve(request.param, tiny_atlas)


@pytest.fixture(scope="session")
def page_server(browser_installed):
    """The development server on the shipped atlas (the page as a researcher first sees it)."""
    yield from _serve("dev", None)


class Browsers:
    """Headless Chromiums shared by the whole session: a test takes one (a new one only when none
    is free) and gives it back at its end, on a blank page with its console log read."""

    def __init__(self):
        self.free, self.all, self.dirs = [], [], []

    def take(self):
        return self.free.pop() if self.free else self._new()

    def give(self, drv):
        try:
            drv.get("about:blank")
            drv.get_log("browser")  # read: the next test sees only its own messages
            drv.set_window_size(*WINDOW)
            self.free.append(drv)
        except Exception:  # noqa: BLE001 - a browser that went wrong is not reused
            self._quit(drv)

    @contextlib.contextmanager
    def held(self, **state):
        """A Chromium of the pool for as long as the block lasts (a fixture shared by several
        tests), as .d of a namespace that also carries state (what the shared page shows);
        given back after."""
        drv = self.take()
        try:
            yield SimpleNamespace(d=drv, **state)
        finally:
            self.give(drv)

    def _new(self):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        opts = webdriver.ChromeOptions()
        opts.binary_location = str(CHROMIUM)
        for flag in CHROME_FLAGS:
            opts.add_argument(flag)
        d = tempfile.mkdtemp(prefix="chromium-profile-")
        self.dirs.append(d)
        opts.add_argument(f"--user-data-dir={d}")
        opts.set_capability("goog:loggingPrefs", {"browser": "ALL"})
        drv = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=opts)
        drv.set_page_load_timeout(HANG)  # safety nets against a hang, not bounds for a quiet machine
        drv.set_script_timeout(HANG)
        self.all.append(drv)
        return drv

    def _quit(self, drv):
        try:
            drv.quit()
        except Exception:  # noqa: BLE001
            pass

    def close(self):
        for drv in self.all:
            self._quit(drv)
        for d in self.dirs:
            shutil.rmtree(d, ignore_errors=True)


@pytest.fixture(scope="session")
def browsers(browser_installed):
    b = Browsers()
    yield b
    b.close()


@pytest.fixture
def make_driver(browsers):
    """make_driver() -> a headless Chromium of the session's pool, given back after the test."""
    taken = []

    def make():
        drv = browsers.take()
        taken.append(drv)
        return drv

    yield make
    for drv in taken:
        browsers.give(drv)


@pytest.fixture(scope="session")
def shared_page(server, browsers):
    """One Chromium per server mode for the tests that start on the page as first opened (HOME):
    loaded once (.loaded), and brought back to HOME by navigating within the page (pages.goto)
    rather than by loading it again (a load costs Chromium 10-20 s of CPU). A test that loads
    another page in it sets .loaded False."""
    with browsers.held(loaded=False) as holder:
        yield holder


@pytest.fixture
def home(shared_page, server):
    """The shared Chromium showing HOME (loaded now, or navigated back to it)."""
    from pages import HOME, at_home, goto, open_page
    d = shared_page.d
    if not shared_page.loaded:
        open_page(d, server + HOME)
        shared_page.loaded = True
    elif not at_home(d):
        goto(d, HOME, at_home)
    return d  # its console log: what came since the last test read it (severe)


@pytest.fixture(scope="session")
def artifacts():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
