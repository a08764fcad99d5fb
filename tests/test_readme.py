"""The documents a clone has: README and docs link only what the repository holds, the licence and
the citation file are what they claim, the README is a front door (issue 26, item 2), and the
cluster recipe of docs/surfaces.md runs as written, bound to 127.0.0.1 (issue 13, items 5 and 7)."""
from __future__ import annotations

import re
import shlex
import socket
import subprocess
import sys
from pathlib import Path

import psutil
import pytest
import yaml

from support import HANG

import solver

ROOT = Path(__file__).resolve().parents[1]
DOCS = ["README.md", "CONTRIBUTING.md", "CHANGELOG.md", "bench/RESULTS.md", "precomputed/README.md",
        *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md"))]
LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")
STUDY = "Feedback-Induced Flutter Instability of a Flexible Beam in Fluid Flow"


def slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    s = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return s.replace(" ", "-")


def anchors(path: Path) -> set[str]:
    return {slug(m.group(1)) for m in re.finditer(r"^#+ (.*)$", path.read_text(), re.M)}


@pytest.mark.parametrize("doc", DOCS)
def test_links_point_into_the_repository(doc):
    """Every relative link names a tracked-looking file of this repository (and an existing
    heading); none leaves it. Web links are allowed only where they cite a standard."""
    path = ROOT / doc
    text = path.read_text()
    links = [a or b for a, b in LINK.findall(text)]
    for link in links:
        if link.startswith(("http://", "https://")):
            assert doc == "CHANGELOG.md" and "semver.org" in link, link
            continue
        target, _, anchor = link.partition("#")
        dest = (path.parent / target).resolve() if target else path
        assert dest.is_file(), f"{doc}: {link} is not a file of the repository"
        assert ROOT in dest.parents, f"{doc}: {link} leaves the repository"
        if anchor:
            assert anchor in anchors(dest), f"{doc}: no heading #{anchor} in {target or doc}"
    assert "MODEL.md" not in text.replace("MODEL.md section N", "") or doc == "docs/model.md", doc
    assert "shared/" not in text, doc


def test_readme_and_model_cite_the_study():
    for doc in ("README.md", "docs/model.md"):
        text = " ".join(re.sub(r"^> ?", "", (ROOT / doc).read_text(), flags=re.M).split())  # no quote marks
        assert STUDY in text and all(n in text for n in ("Aspelund", "Mukherjee", "Hellum")), doc
    model = (ROOT / "docs/model.md").read_text()
    # the physics is there: the equation, the four boundary conditions, the six laws, the cases
    assert "v'''' + u_e^2 v'' + 2 sqrt(beta) u_e v'_tau + v_tautau = 0" in model
    assert all(bc in model for bc in ("v(0) = 0", "v''(1) = 0", "v'''(1) = 0"))
    laws = re.findall(r"^\| (moment|angle) \| (curvature|slope|displacement) \| (v'+\(0\) = c v'*\(gamma\))", model, re.M)
    assert len(laws) == 6 and len({(a, s) for a, s, _ in laws}) == 6
    for n, m in solver.CASES.items():
        assert re.search(rf"^\| {n} \| {m.actuation} / {m.sensing} / \{m.sign}? \|", model, re.M), n
    assert {"## Methods", "## Nomenclature"} <= set(re.findall(r"^## \w+", model, re.M))


def test_license_is_bsd_3_clause():
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("BSD 3-Clause License")
    assert "Redistributions of source code must retain" in text and "Neither the name" in text


def test_citation_cff_parses_and_describes_this_tool():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    assert isinstance(cff, dict) and cff["cff-version"] == "1.2.0"
    assert {"cff-version", "message", "title", "authors"} <= set(cff)  # required by CFF 1.2.0
    assert cff["type"] == "software" and "beam-flutter" in cff["title"]
    assert str(cff["version"]) == solver.__version__ and cff["license"] == "BSD-3-Clause"
    assert all(isinstance(a, dict) and (a.get("name") or a.get("family-names")) for a in cff["authors"])
    (study,) = cff["references"]
    assert study["title"] == STUDY
    assert [a["family-names"] for a in study["authors"]] == ["Aspelund", "Mukherjee", "Hellum"]


README_LIMIT = 150  #: lines of the README (issue 26: a front door, not a manual)
MONTHS = ("January", "February", "March", "April", "May", "June", "July", "August", "September",
          "October", "November", "December")


def test_readme_is_a_front_door():
    """At most 150 lines; what it answers and the screenshot; the two set-up commands; three first
    uses with one command each; links into every page of the user guide; how to build and open
    the docs; how to cite; the licence. No dates, no change history, no benchmark diary."""
    text = (ROOT / "README.md").read_text()
    lines = text.splitlines()
    assert len(lines) <= README_LIMIT, len(lines)
    assert "![" in text and "(docs/screenshot.png)" in text
    headings = re.findall(r"^## (.*)$", text, re.M)
    assert headings[:2] == ["Quick start", "First uses"], headings
    assert not {"Benchmarks", "Changes", "History"} & set(headings), headings
    assert not [m for m in MONTHS if re.search(rf"\b\d{{1,2}} {m}\b|\b{m} \d{{4}}\b", text)], "a date"
    assert not re.search(r"\b(19|20)\d\d\b", text), "a year"
    assert not re.search(r"\bload (average )?\d", text), "a benchmark diary"
    first_uses = text.split("## First uses", 1)[1].split("\n## ", 1)[0]
    for command in ("python -m solver critical --case 3", "python -m app", "python -m solver reproduce --out"):
        assert command in first_uses, command
    # the docs: every user-guide page of the site's index is linked, and the build command is the
    # one tests/test_docs.py runs (warnings as errors, into docs/_build/html, opened from there)
    index = (ROOT / "docs" / "index.md").read_text()
    pages = re.findall(r"^(\w+)$", index.split(":caption: User guide", 1)[1].split("```", 1)[0], re.M)
    assert len(pages) >= 8, pages
    for page in pages:
        assert f"(docs/{page}.md" in text, page
    assert ".venv/bin/python -m sphinx -W --keep-going -b html docs docs/_build/html" in text
    assert "docs/_build/html/index.html" in text and '-e ".[docs]"' in text
    assert "[CITATION.cff](CITATION.cff)" in text and "[LICENSE](LICENSE)" in text
    assert "BSD 3-Clause" in text
    assert "/docs/_build/" in (ROOT / ".gitignore").read_text().split()


def test_the_readme_says_why_each_dependency_is_there():
    """Every runtime dependency and extra of pyproject.toml is named in the README's
    Dependencies list (a short reason each), and the docs page repeats them at length."""
    import tomllib
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    section = (ROOT / "README.md").read_text().split("## Dependencies", 1)[1].split("\n## ", 1)[0]
    about = (ROOT / "docs" / "about.md").read_text().split("## Dependencies", 1)[1]
    names = [re.split(r"[\[<>=;! ]", req, maxsplit=1)[0] for req in project["dependencies"]]
    names += [re.split(r"[\[<>=;! ]", req, maxsplit=1)[0] for reqs in project["optional-dependencies"].values()
              for req in reqs]
    missing = [n for n in dict.fromkeys(names) if n.lower() not in section.lower()]
    assert not missing, missing
    assert not [n for n in dict.fromkeys(names) if n.lower() not in about.lower()]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def cluster_commands() -> list[list[str]]:
    section = (ROOT / "docs" / "surfaces.md").read_text().split("## On a cluster", 1)[1]
    block = re.search(r"```sh\n(.*?)```", section, re.S).group(1)
    return [shlex.split(ln.rstrip(" &")) for ln in block.splitlines() if ln.strip()]


def test_cluster_recipe_runs_as_written_on_loopback(tmp_path):
    """The cluster recipe's commands use the venv's executables, name the [cluster] extra, and, run as
    written (ports moved to free ones, a small grid), serve a sweep with every socket of the
    scheduler and the workers on 127.0.0.1."""
    install, scheduler, worker, sweep = cluster_commands()
    assert install[:3] == ["python3", "-m", "venv"] and '.[cluster]' in install[-1]
    for cmd in (scheduler, worker, sweep):
        assert cmd[0].startswith(".venv/bin/"), cmd
    addresses = [w for cmd in (scheduler, worker, sweep) for w in cmd if re.match(r"(tcp://)?\d+\.\d+\.\d+\.\d+", w)]
    assert addresses and all("127.0.0.1" in a for a in addresses), addresses
    assert "--host" in scheduler and "--host" in worker and "--dashboard-address" in worker
    bin_dir = Path(sys.executable).parent  # this test's venv stands for .venv
    port, dash = str(free_port()), str(free_port())

    def local(cmd):
        return [str(bin_dir / Path(cmd[0]).name), *(w.replace("8786", port).replace("8787", dash) for w in cmd[1:])]

    procs = [subprocess.Popen(local(scheduler), cwd=tmp_path, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)]
    try:
        procs.append(subprocess.Popen(local(worker), cwd=tmp_path, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))
        from distributed import Client
        with Client(f"tcp://127.0.0.1:{port}", timeout=f"{HANG}s") as client:  # safety nets
            client.wait_for_workers(int(worker[worker.index("--nworkers") + 1]), timeout=HANG)
        small = local(sweep)
        small[small.index("--gamma") + 1], small[small.index("--ue") + 1] = "0.5:0.9:2", "2:4:2"
        small[small.index("--out") + 1] = str(tmp_path / "small.npz")
        r = subprocess.run(small + ["--json"], cwd=tmp_path, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr[-2000:]
        assert (tmp_path / "small.npz").is_file()
        listening = []
        for p in procs:
            for q in [psutil.Process(p.pid), *psutil.Process(p.pid).children(recursive=True)]:
                listening += [c.laddr for c in q.net_connections("tcp") if c.status == psutil.CONN_LISTEN]
        assert len(listening) >= 4 and all(a.ip == "127.0.0.1" for a in listening), listening
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(60)
            except subprocess.TimeoutExpired:
                p.kill()
