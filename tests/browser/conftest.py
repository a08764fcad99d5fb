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
    """The base URL of a running app; .pid is its (launcher) process id."""
    pid: int


MODES = {"dev": [], "production": ["--production", "--workers", "3"]}


def _serve(mode: str, atlas, tmp_path_factory):
    """The app in a subprocess on free loopback ports (atlas None: the shipped one); yields its URL."""
    port, vport = free_port(), free_port()
    cache = tmp_path_factory.mktemp("app-cache")
    log = open(tmp_path_factory.mktemp("log") / "server.log", "w+")
    proc = subprocess.Popen([sys.executable, "-m", "app", *MODES[mode], "--port", str(port),
                             "--viser-port", str(vport), *(["--atlas", str(atlas)] if atlas else []),
                             "--cache-dir", str(cache)],
                            cwd=ROOT, stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ),
                            start_new_session=True)  # its own process group: its jobs end with it
    try:
        wait_http(f"http://127.0.0.1:{port}/healthz", proc)
        wait_http(f"http://127.0.0.1:{vport}/", proc)
        url = Server(f"http://127.0.0.1:{port}")
        url.pid = proc.pid
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(timeout=15)
        with contextlib.suppress(ProcessLookupError):  # a background job left behind (seen: forked
            os.killpg(proc.pid, signal.SIGKILL)  # jobs stuck on a lock held at fork time) goes too
        log.seek(0)
        ARTIFACTS.mkdir(parents=True, exist_ok=True)
        (ARTIFACTS / f"server-{mode}{'' if atlas else '-shipped'}.log").write_text(log.read())
        log.close()


@pytest.fixture(scope="session", params=list(MODES))
def server(request, browser_installed, tiny_atlas, tmp_path_factory):
    """The app on the tiny atlas, as the development server and as the production server
    (gunicorn workers, viser in the launcher); yields its base URL."""
    yield from _serve(request.param, tiny_atlas, tmp_path_factory)


@pytest.fixture(scope="session")
def page_server(browser_installed, tmp_path_factory):
    """The development server on the shipped atlas (the page as a researcher first sees it)."""
    yield from _serve("dev", None, tmp_path_factory)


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
def artifacts():
    ARTIFACTS.mkdir(parents=True, exist_ok=True)
    return ARTIFACTS
