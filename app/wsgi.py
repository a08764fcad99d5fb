"""WSGI entry point: `application`, the dashboard configured from the environment.

`python -m app --production` runs it under gunicorn (several worker processes); any
other WSGI server can serve `app.wsgi:application` the same way.  Each worker reads

- FLUTTER_ATLAS_DIR: the atlas folder (default: the shipped atlas),
- FLUTTER_APP_CACHE_DIR: the app's cache folder, shared by all workers (memo, background
  jobs, the 3D-view bus),
- FLUTTER_VISER_PORT: the port of the viser server the page embeds, which runs in one
  other process (`BeamScenes.follow`); unset or empty: no 3D view.
"""
from __future__ import annotations

import os

from .beam3d import BUS_FOLDER, VISER_PORT_ENV, BeamBus
from .data import Data
from .server import create_app


def build():
    """The Dash app of one worker (the atlas and its figures are loaded now, so that the first
    requests are fast)."""
    data = Data()
    port = os.environ.get(VISER_PORT_ENV, "")
    beams = BeamBus(data.cache_dir / BUS_FOLDER, int(port)) if port else None
    return create_app(data, beams, warm=False, prewarmed=True, job_host=True)


application = build().server
