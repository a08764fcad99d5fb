"""python -m app [--production] [--host H] [--port P] [--viser-port Q] [--cache-dir D] [--atlas PATH]

Serve the dashboard (http://127.0.0.1:8050 by default) and its 3D view (viser,
port 8080 by default, same host).  Surfaces come from the shipped atlas
(precomputed/atlas, or --atlas / $FLUTTER_ATLAS_DIR); whatever is not
precomputed is computed in the background and memoised in the cache folder
(--cache-dir, $FLUTTER_APP_CACHE_DIR, default ~/.cache/beam-flutter-app).

--production serves through gunicorn with several worker processes that share
the cache folder (memo, background jobs) and reach the single viser server
through it.  Every flag has an environment variable (given in --help); a flag
wins over its variable.
"""
from __future__ import annotations

import argparse
import os
import signal
import socket
import subprocess
import sys
import threading

from .beam3d import BUS_FOLDER, FPS, FPS_RANGE, VISER_PORT_ENV
from .data import ATLAS_ENV, CACHE_ENV, LIMIT_ENV, MEMO_LIMIT_MB

#: flag -> environment variable giving its default
ENV = {"host": "FLUTTER_HOST", "port": "FLUTTER_PORT", "viser_port": VISER_PORT_ENV,
       "cache_dir": CACHE_ENV, "cache_limit_mb": LIMIT_ENV, "atlas": ATLAS_ENV,
       "workers": "FLUTTER_WORKERS", "beam_fps": "FLUTTER_BEAM_FPS"}
DEFAULTS = {"host": "127.0.0.1", "port": 8050, "viser_port": 8080, "cache_dir": None,
            "cache_limit_mb": float(MEMO_LIMIT_MB), "atlas": None, "workers": min(2 * (os.cpu_count() or 1) + 1, 9),
            "beam_fps": FPS}
MAX_WORKERS = 64


def _port(text: str) -> int:
    try:
        p = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer port, got {text!r}") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"must be in 0..65535, got {p}")
    return p


def _count(limit: int):
    def parse(text: str) -> int:
        try:
            n = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if not 1 <= n <= limit:
            raise argparse.ArgumentTypeError(f"must be in 1..{limit}, got {n}")
        return n
    return parse


def _megabytes(text: str) -> float:
    try:
        mb = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of MiB, got {text!r}") from None
    if not 1 <= mb <= 2 ** 20:
        raise argparse.ArgumentTypeError(f"must be in 1..1048576 MiB, got {text}")
    return mb


def _fps(text: str) -> float:
    lo, hi = FPS_RANGE
    try:
        f = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of frames per second, got {text!r}") from None
    if not lo <= f <= hi:
        raise argparse.ArgumentTypeError(f"must be in {lo:g}..{hi:g} frames per second, got {text}")
    return f


TYPES = {"port": _port, "viser_port": _port, "workers": _count(MAX_WORKERS),
         "cache_limit_mb": _megabytes, "beam_fps": _fps}


def parse_args(argv=None, environ=None):
    """The options: flag, else its environment variable, else the default (errors exit 2)."""
    environ = os.environ if environ is None else environ
    p = argparse.ArgumentParser(prog="python -m app", description=__doc__.split("\n\n")[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--production", action="store_true",
                   help="serve with gunicorn worker processes (not on Windows)")
    p.add_argument("--host", help="address to bind (default 127.0.0.1; $FLUTTER_HOST)")
    p.add_argument("--port", type=_port, help="dashboard port (default 8050; $FLUTTER_PORT)")
    p.add_argument("--viser-port", type=_port, help="3D view port (default 8080; $FLUTTER_VISER_PORT)")
    p.add_argument("--cache-dir", help="folder of the app's caches ($FLUTTER_APP_CACHE_DIR)")
    p.add_argument("--cache-limit-mb", type=_megabytes,
                   help="size limit of the memo; the oldest entries go beyond it (default 1024; "
                        "$FLUTTER_APP_CACHE_LIMIT_MB)")
    p.add_argument("--atlas", help="atlas folder (default: the shipped atlas, precomputed/atlas; $FLUTTER_ATLAS_DIR)")
    p.add_argument("--workers", type=TYPES["workers"],
                   help=f"--production: worker processes, 1..{MAX_WORKERS} (default 2 x cores + 1, "
                        "at most 9; $FLUTTER_WORKERS)")
    p.add_argument("--beam-fps", type=TYPES["beam_fps"],
                   help=f"frames per second the 3D view's animation is sent, {FPS_RANGE[0]:g}..{FPS_RANGE[1]:g} "
                        f"(default {FPS:g}; lower it where the browser draws WebGL in software; "
                        "$FLUTTER_BEAM_FPS)")
    p.add_argument("--no-3d", action="store_true", help="do not start the viser server")
    p.add_argument("--debug", action="store_true", help="Dash debug mode (never on by default; "
                                                        "not with --production)")
    a = p.parse_args(argv)
    for name, var in ENV.items():
        if getattr(a, name) is not None:
            continue
        text = environ.get(var, "")
        if not text:
            setattr(a, name, DEFAULTS[name])
            continue
        try:
            setattr(a, name, TYPES[name](text) if name in TYPES else text)
        except argparse.ArgumentTypeError as exc:
            p.error(f"environment variable {var}: {exc}")
    if a.production and a.debug:
        p.error("--debug is for the development server, not --production")
    return a


def _bindable(host: str, port: int) -> str:
    """'' if (host, port) can be bound now, else the reason."""
    try:
        with socket.create_server((host, port)):
            return ""
    except OSError as exc:
        return exc.strerror or str(exc)


def serve_production(a, data, beams) -> int:
    """Run gunicorn (a child process) on app.wsgi:application until it ends or we are signalled."""
    if sys.platform == "win32":
        print("python -m app: --production needs gunicorn, which does not run on Windows; "
              "use the development server (without --production)", file=sys.stderr)
        return 2
    why = _bindable(a.host, a.port)
    if why:
        print(f"python -m app: --port {a.port} on {a.host}: {why}", file=sys.stderr)
        return 2
    env = dict(os.environ, **{ENV["cache_dir"]: str(data.cache_dir.resolve()),
                              ENV["cache_limit_mb"]: str(a.cache_limit_mb),
                              ENV["viser_port"]: str(beams.port) if beams else ""})
    if data.atlas_path is not None:
        env[ENV["atlas"]] = str(data.atlas_path.resolve())
    if beams is not None:
        beams.follow(data.cache_dir / BUS_FOLDER)
    # sync workers: one request at a time per process, so a background job is forked from a
    # single-threaded process (forking a threaded one can copy SQLite or other locks mid-use)
    cmd = [sys.executable, "-m", "gunicorn", "--bind", f"{a.host}:{a.port}",
           "--workers", str(a.workers), "--worker-class", "sync", "--timeout", "120",
           "--graceful-timeout", "10", "--log-level", "warning", "app.wsgi:application"]
    child = subprocess.Popen(cmd, env=env)

    def forward(signum, _frame):
        child.send_signal(signum)

    for sig in (signal.SIGTERM, signal.SIGINT, signal.SIGHUP):
        signal.signal(sig, forward)
    return child.wait()


def main(argv=None):
    a = parse_args(argv)
    from .beam3d import BeamScenes
    from .data import Data
    from .server import create_app, warm_up

    try:
        data = Data(a.atlas, a.cache_dir, a.cache_limit_mb)
    except OSError as exc:
        print(f"python -m app: cannot use the cache folder: {exc.strerror or exc}", file=sys.stderr)
        return 2
    beams = None
    if not a.no_3d:
        try:
            beams = BeamScenes(a.host, a.viser_port, a.beam_fps)
        except OSError as exc:
            print(f"python -m app: --viser-port {a.viser_port}: {exc.strerror or exc}", file=sys.stderr)
            return 2
    print(f"dashboard on http://{a.host}:{a.port}" + (f", 3D view on port {beams.port}" if beams else "")
          + (f" ({a.workers} gunicorn workers)" if a.production else ""),
          flush=True)
    try:
        if a.production:
            threading.Thread(target=warm_up, args=(data,), name="warm-up", daemon=True).start()
            return serve_production(a, data, beams)
        # SIGTERM ends the server as Ctrl-C does: through its clean-up, which ends the background
        # jobs and their host (JobManager.shutdown, at exit); by default it would skip it
        signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(128 + signum))
        create_app(data, beams, job_host=True).run(host=a.host, port=a.port, debug=a.debug)
    finally:
        if beams is not None:
            beams.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
