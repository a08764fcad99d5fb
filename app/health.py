"""python -m app.health: exit 0 if the dashboard on $FLUTTER_PORT answers GET /healthz with 200.

The container's HEALTHCHECK; it asks 127.0.0.1 whatever $FLUTTER_HOST binds (0.0.0.0 inside).
"""
from __future__ import annotations

import os
import sys
import urllib.request


def main() -> int:
    port = os.environ.get("FLUTTER_PORT", "8050")
    try:
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/healthz", timeout=4) as r:
            print(r.read().decode()[:300])
            return 0 if r.status == 200 else 1
    except Exception as exc:  # noqa: BLE001 - any failure is "unhealthy"
        print(f"unhealthy: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
