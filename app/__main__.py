"""python -m app [--host H] [--port P] [--viser-port Q] [--cache-dir D] [--atlas PATH] [--debug]

Serve the dashboard (http://127.0.0.1:8050 by default) and its 3D view (viser,
port 8080 by default, same host).  Surfaces come from the atlas in
precomputed/atlas (or --atlas / $FLUTTER_ATLAS_DIR); whatever is not
precomputed is computed in the background and memoised in the cache folder
(--cache-dir, $FLUTTER_APP_CACHE_DIR, default ~/.cache/beam-flutter-app).
"""
from __future__ import annotations

import argparse
import sys


def _port(text: str) -> int:
    try:
        p = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer port, got {text!r}") from None
    if not 0 <= p <= 65535:
        raise argparse.ArgumentTypeError(f"must be in 0..65535, got {p}")
    return p


def parse_args(argv=None):
    p = argparse.ArgumentParser(prog="python -m app", description=__doc__.split("\n\n")[1],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--host", default="127.0.0.1", help="address to bind (default 127.0.0.1)")
    p.add_argument("--port", type=_port, default=8050, help="dashboard port (default 8050)")
    p.add_argument("--viser-port", type=_port, default=8080, help="3D view port (default 8080)")
    p.add_argument("--cache-dir", default=None, help="folder of the app's caches")
    p.add_argument("--atlas", default=None, help="atlas folder (default precomputed/atlas)")
    p.add_argument("--no-3d", action="store_true", help="do not start the viser server")
    p.add_argument("--debug", action="store_true", help="Dash debug mode (never on by default)")
    return p.parse_args(argv)


def main(argv=None):
    a = parse_args(argv)
    from .beam3d import BeamScenes
    from .data import Data
    from .server import create_app

    try:
        data = Data(a.atlas, a.cache_dir)
    except OSError as exc:
        print(f"python -m app: cannot use the cache folder: {exc}", file=sys.stderr)
        return 2
    beams = None
    if not a.no_3d:
        try:
            beams = BeamScenes(a.host, a.viser_port)
        except OSError as exc:
            print(f"python -m app: --viser-port {a.viser_port}: {exc}", file=sys.stderr)
            return 2
    app = create_app(data, beams)
    print(f"dashboard on http://{a.host}:{a.port}" +
          (f", 3D view on port {beams.port}" if beams else ""), flush=True)
    try:
        app.run(host=a.host, port=a.port, debug=a.debug)
    finally:
        if beams is not None:
            beams.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
