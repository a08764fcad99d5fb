"""A non-editable install works from any folder: the shipped atlas and the page's assets are
package data, in the sdist and in the wheel built from it (issue 13, item 1).

The sdist and the wheel are built once (pypa/build, no isolation: the test extra has setuptools)
from a copy of the source tree; the wheel goes into a fresh venv with `--no-index --no-deps`.
Its dependencies come from this test's own environment through a plain path entry (not that
environment's .pth files, so the editable install there is not active): the test is about what
the wheel carries, offline and in seconds.  Everything runs from an empty temporary folder.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import site
import socket
import subprocess
import sys
import tarfile
import tempfile
import urllib.request
import zipfile
from pathlib import Path

import numpy as np
import pytest

from support import HANG, EarlyRun, answer, wait_until

ROOT = Path(__file__).resolve().parents[1]
IGNORE = shutil.ignore_patterns(".git", ".venv", "build", "dist", "*.egg-info", "__pycache__", "*.pyc",
                                ".pytest_cache", "artifacts")
#: package data that every install must have (paths inside the wheel)
DATA = ["precomputed/atlas/manifest.json", "precomputed/flow/manifest.json", "precomputed/flow/loci_u_e.json",
        "precomputed/README.md", "app/assets/style.css"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Early(EarlyRun):
    """The build (pypa/build in a process) from a copy of the source tree, started at the end of
    collection (tests/conftest.py) so that it overlaps the tests before this module."""
    fixture = "dist"  #: started when a selected test uses this fixture
    tmp = out = None

    @classmethod
    def launch(cls):
        cls.tmp = Path(tempfile.mkdtemp(prefix="beam-flutter-dist-"))
        src, cls.out = cls.tmp / "src" / "beam-flutter", cls.tmp / "dist"
        shutil.copytree(ROOT, src, ignore=IGNORE)
        return subprocess.Popen([sys.executable, "-m", "build", "--no-isolation", "--outdir", str(cls.out), str(src)],
                                stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True)

    @classmethod
    def result(cls):
        """(sdist, wheel) once the build has ended; fails with its output if it failed."""
        log, _ = cls.proc.communicate(timeout=HANG)
        assert cls.proc.returncode == 0, log[-4000:]
        (sdist,), (wheel,) = cls.out.glob("*.tar.gz"), cls.out.glob("*.whl")
        return sdist, wheel

    @classmethod
    def clean_up(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def dist():
    """(sdist, wheel) built from a copy of the source tree, the wheel from the sdist (the early
    build, or one started now when the module was imported after collection)."""
    Early.start()
    return Early.result()


@pytest.fixture(scope="module")
def installed(dist, tmp_path_factory):
    """(python, env, cwd): a fresh venv with only the wheel installed, run from an empty folder."""
    venv = tmp_path_factory.mktemp("venv")
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True)
    py = venv / "bin" / "python"
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "-q", "--no-index",
                        "--no-deps", str(dist[1])], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    purelib = subprocess.run([py, "-c", "import sysconfig; print(sysconfig.get_path('purelib'))"],
                             capture_output=True, text=True, check=True).stdout.strip()
    (Path(purelib) / "test-dependencies.pth").write_text("\n".join(site.getsitepackages()) + "\n")
    cwd = tmp_path_factory.mktemp("elsewhere")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FLUTTER_ATLAS_DIR")}
    env.update(FLUTTER_CACHE_DIR=str(cwd / "cache-solver"), FLUTTER_APP_CACHE_DIR=str(cwd / "cache-app"))
    return str(py), env, cwd


def test_sdist_and_wheel_carry_the_atlas_and_the_assets(dist):
    sdist, wheel = dist
    manifest = json.loads((ROOT / DATA[0]).read_text())
    atlas = {f"precomputed/atlas/{e['path']}" for e in manifest["mechanisms"].values()}
    assert len(atlas) == 12
    with zipfile.ZipFile(wheel) as z:
        in_wheel = set(z.namelist())
    with tarfile.open(sdist) as t:
        top = t.getnames()[0].split("/")[0]
        in_sdist = {n.split("/", 1)[1] for n in t.getnames() if "/" in n and n.startswith(top)}
    for names in (in_wheel, in_sdist):
        assert set(DATA) | atlas <= names, sorted(set(DATA) | atlas - names)
    # the wheel's top level: the four packages (the atlas in precomputed/, nowhere else) and its metadata
    top = {n.split("/")[0] for n in in_wheel}
    assert {t for t in top if not t.endswith(".dist-info")} == {"solver", "app", "report", "precomputed"}, top
    assert not any(n.startswith("solver/precomputed") for n in in_wheel | in_sdist)
    shipped = {f"precomputed/{d}/{p.name}" for d in ("atlas", "flow") for p in (ROOT / "precomputed" / d).iterdir()}
    assert {n for n in in_wheel if n.startswith(("precomputed/atlas/", "precomputed/flow/"))} == shipped


def test_installed_atlas_is_found_and_verified(installed):
    py, env, cwd = installed
    code = ("import json, numpy as np, solver, app; a = solver.load_shipped_atlas(); "
            "beta, fl = solver.load_shipped_flow(); "
            "print(json.dumps({'files': [solver.__file__, app.__file__, str(solver._atlas.ATLAS_DIR), "
            "str(solver._atlas.FLOW_DIR)], 'c_cr': {k: float(np.nansum(np.abs(r.c_cr))) for k, r in a.items()}, "
            "'flow': {bc: [x.value for x in lx[1]] for bc, lx in fl.items()}}))")
    r = subprocess.run([py, "-c", code], cwd=cwd, env=env, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[-2000:]
    got = json.loads(r.stdout)
    prefix = str(Path(py).parents[1])
    assert all(f.startswith(prefix) for f in got["files"]), got["files"]  # not the source tree
    import solver
    want = {k: float(np.nansum(np.abs(r.c_cr))) for k, r in solver.load_shipped_atlas().items()}
    assert got["c_cr"] == want and len(want) == 12
    _, flow = solver.load_shipped_flow()
    assert got["flow"] == {bc: [x.value for x in lx[1]] for bc, lx in flow.items()} and len(got["flow"]) == 2


def test_installed_app_serves_healthz_and_every_asset_of_the_page(installed):
    py, env, cwd = installed
    port = free_port()
    proc = subprocess.Popen([py, "-m", "app", "--port", str(port), "--no-3d"], cwd=cwd, env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        health = json.loads(wait_until(lambda: answer(base + "/healthz"), "the server answered", proc)[1])
        assert health["status"] == "ok" and health["atlas"] == "ok", health
        with urllib.request.urlopen(base + "/", timeout=HANG) as page:
            html = page.read().decode()
        links = re.findall(r'(?:href|src)="(/[^"]*)"', html)
        assert any(u.startswith("/assets/style.css") for u in links), links
        for url in links:
            with urllib.request.urlopen(base + url, timeout=HANG) as r:
                assert r.status == 200 and r.read(), url
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(HANG)
