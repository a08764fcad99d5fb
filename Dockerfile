# The dashboard in a container: python -m app --production (gunicorn workers + one viser
# server) on 0.0.0.0:8050 (dashboard) and 0.0.0.0:8080 (3D view), shipped atlas inside.
#   docker build -t beam-flutter . && docker run --rm -p 8050:8050 -p 8080:8080 beam-flutter
# The install is the README's command; tests/test_dockerfile.py lints this file and replays it
# outside a container: the tree owned as the image would own it, RUN, CMD and HEALTHCHECK as 10001.
FROM python:3.11-slim-bookworm

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    FLUTTER_HOST=0.0.0.0 \
    FLUTTER_PORT=8050 \
    FLUTTER_VISER_PORT=8080 \
    FLUTTER_APP_CACHE_DIR=/home/app/cache/app \
    FLUTTER_CACHE_DIR=/home/app/cache/solver

# WORKDIR would create a missing folder owned by root, and COPY --chown does not change an
# existing one: the folder is made here, owned by the user who installs into it.
RUN groupadd --gid 10001 app \
    && useradd --create-home --uid 10001 --gid 10001 --shell /usr/sbin/nologin app \
    && install -d -o 10001 -g 10001 /home/app/beam-flutter
WORKDIR /home/app/beam-flutter
COPY --chown=10001:10001 pyproject.toml constraints.txt README.md ./
COPY --chown=10001:10001 solver ./solver
COPY --chown=10001:10001 precomputed ./precomputed
COPY --chown=10001:10001 app ./app
COPY --chown=10001:10001 report ./report
USER 10001:10001
RUN python3 -m venv .venv && .venv/bin/pip install -c constraints.txt -e .

EXPOSE 8050 8080
HEALTHCHECK --interval=30s --timeout=5s --start-period=60s --retries=3 \
    CMD [".venv/bin/python", "-m", "app.health"]
CMD [".venv/bin/python", "-m", "app", "--production"]
