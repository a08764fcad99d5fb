"""The app for a benchmark: `python -m app` on free loopback ports with a fresh cache folder.

    with App(production=True, workers=3) as app:   # or App() for the development server
        app.base, app.port, app.viser_port, app.ready_s, app.log_tail()

The app runs in its own process group; leaving the block (also on Ctrl-C or an error) stops
the whole group (SIGTERM, then SIGKILL) and deletes the cache folder.  Waiting for it polls
/healthz and the viser port with the tests' helper (tests/support.py), failing at once if the
app exits.
"""
from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))
from support import free_port, wait_http  # noqa: E402

__all__ = ["App", "ROOT", "free_port", "boot"]


class App:
    """`python -m app` (production: through gunicorn with `workers`) on free loopback ports,
    the shipped atlas or `atlas`, a fresh cache folder and a server log in it."""

    def __init__(self, production: bool = False, workers: int | None = None, atlas: str | None = None,
                 startup_timeout: float = 180.0, env_drop=("FLUTTER_ATLAS_DIR",)):
        self.production, self.workers, self.atlas = production, workers, atlas
        self.startup_timeout = startup_timeout
        self.env_drop = env_drop
        self.proc, self.tmp = None, None

    def start(self) -> "App":
        self.tmp = tempfile.mkdtemp(prefix="bench-app-")
        self.port = free_port()
        self.viser_port = free_port()
        while self.viser_port == self.port:
            self.viser_port = free_port()
        cmd = [sys.executable, "-m", "app", *(["--production"] if self.production else []),
               "--host", "127.0.0.1", "--port", str(self.port), "--viser-port", str(self.viser_port),
               "--cache-dir", str(Path(self.tmp) / "cache")]
        if self.production and self.workers:
            cmd += ["--workers", str(self.workers)]
        if self.atlas:
            cmd += ["--atlas", str(self.atlas)]
        self.log_path = Path(self.tmp) / "server.log"
        env = {k: v for k, v in os.environ.items() if k not in self.env_drop}
        with open(self.log_path, "wb") as log:
            self.proc = subprocess.Popen(cmd, cwd=ROOT, stdin=subprocess.DEVNULL, stdout=log,
                                         stderr=subprocess.STDOUT, env=env, start_new_session=True)
        self.base = f"http://127.0.0.1:{self.port}"
        t0 = time.monotonic()
        try:
            for url in (self.base + "/healthz", f"http://127.0.0.1:{self.viser_port}/"):
                wait_http(url, self.proc, timeout=max(1.0, self.startup_timeout - (time.monotonic() - t0)))
        except AssertionError as exc:
            raise RuntimeError(f"the app did not start: {exc}\n{self.log_tail()}") from None
        self.ready_s = time.monotonic() - t0
        return self

    def log_tail(self, n: int = 40) -> str:
        try:
            lines = self.log_path.read_text(errors="replace").splitlines()
        except OSError:
            return ""
        return "\n".join(lines[-n:])

    def stop(self) -> None:
        """SIGTERM to the whole process group, SIGKILL to whatever is left; delete the cache."""
        if self.proc is not None:
            for sig, wait in ((signal.SIGTERM, 20), (signal.SIGKILL, 10)):
                try:
                    os.killpg(self.proc.pid, sig)
                    self.proc.wait(timeout=wait)
                except (ProcessLookupError, subprocess.TimeoutExpired):
                    pass
            self.proc = None
        if self.tmp is not None:
            shutil.rmtree(self.tmp, ignore_errors=True)
            self.tmp = None

    def __enter__(self) -> "App":
        try:
            return self.start()
        except BaseException:
            self.stop()
            raise

    def __exit__(self, *exc) -> None:
        self.stop()


def boot(props: dict, search: str) -> set:
    """What the page's clientside boot (app/assets/controls.js) sets as its layout arrives, applied
    to a simulated page's props {(id, prop): value}: the layout's selection and its view into the
    features' stores, and url-check where the address (search) is not the layout's canonical
    query (the controls' callback then reads the address).  Returns the (id, prop) set."""
    got = props.get(("boot", "data"))
    changed = set()
    if isinstance(got, dict):
        for k in ("selection", "view", "surface-key", "point-key"):
            props[(k, "data")] = got[k]
            changed.add((k, "data"))
    if not isinstance(got, dict) or got.get("query") != search:
        props[("url-check", "data")] = {"search": search}
        changed.add(("url-check", "data"))
    return changed
