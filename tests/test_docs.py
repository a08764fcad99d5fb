"""The documentation: every public name of solver has a numpydoc docstring whose examples run,
and the Sphinx site (user guide, API reference, executed gallery) builds with warnings as errors
(issue 26, items 2 and 3)."""
from __future__ import annotations

import dataclasses
import html
import inspect
import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc  # numpydoc is in the test extra
from numpydoc.validate import validate

from support import HANG, end_group

import solver

ROOT = Path(__file__).resolve().parents[1]

#: numpydoc's checks every public name must pass: a docstring (GL08) with a one-line summary
#: (SS01-SS03, SS06), every parameter documented as the signature has it and described
#: (PR01-PR03, PR07), a Returns section where the function returns something (RT01, RT03),
#: an Examples section (EX01), and sections in the standard order (GL07)
CHECKS = {"GL07", "GL08", "SS01", "SS02", "SS03", "SS06", "PR01", "PR02", "PR03", "PR07", "RT01", "RT03", "EX01"}
#: a record (frozen dataclass) documents its fields under Attributes, not as constructor
#: parameters; the check below makes sure every field is there
RECORD_SKIPS = {"PR01", "PR02", "PR03"}


def public_objects():
    """(qualified name, object) of every public callable of solver, and of solver.codec's."""
    out = []
    for name in solver.__all__:
        obj = getattr(solver, name)
        if inspect.ismodule(obj):
            out += [(f"solver.{name}.{n}", getattr(obj, n)) for n in obj.__all__
                    if callable(getattr(obj, n)) and getattr(obj, n) is not getattr(solver, n, None)]
        elif callable(obj):
            out.append((f"solver.{name}", obj))
    return out


def is_record(obj) -> bool:
    return inspect.isclass(obj) and dataclasses.is_dataclass(obj)


def problems(qualname: str, obj) -> list[str]:
    """The numpydoc problems of one public name, as 'CODE message' strings."""
    skip = RECORD_SKIPS if is_record(obj) else set()
    report = validate(qualname)
    found = [f"{code} {msg}" for code, msg in report["errors"] if code in CHECKS - skip]
    if is_record(obj):
        documented = {n.strip() for p in ClassDoc(obj)["Attributes"] for n in p.name.split(",")}
        missing = [f.name for f in dataclasses.fields(obj) if f.name not in documented]
        if missing:
            found.append(f"ATTR fields not under Attributes: {missing}")
    elif inspect.isfunction(obj):
        doc = FunctionDoc(obj)
        raises = "raise " in inspect.getsource(obj) or "check_" in inspect.getsource(obj)
        if raises and not doc["Raises"]:
            found.append("RAISES the function validates its input but has no Raises section")
    return found


def test_every_public_name_has_a_numpydoc_docstring():
    names = public_objects()
    assert len(names) >= 50, [n for n, _ in names]  # everything in solver.__all__ and codec.__all__
    bad = {name: p for name, obj in names if (p := problems(name, obj))}
    assert not bad, "public names without a complete numpydoc docstring:\n" + "\n".join(
        f"{name}: {'; '.join(p)}" for name, p in sorted(bad.items()))


def test_the_check_fails_on_a_bare_docstring():
    """The validation is not vacuous: a one-line docstring fails it, naming what is missing."""
    def bare(gamma: float, u_e: float) -> float:
        """Something."""
        return gamma * u_e
    bare.__module__ = __name__
    globals()["bare"] = bare
    found = problems(f"{__name__}.bare", bare)
    codes = {p.split()[0] for p in found}
    assert {"PR01", "RT01", "EX01"} <= codes, found


def test_doctests_of_the_docstrings_run(tmp_path):
    """Every Examples section runs and prints what it says (pytest --doctest-modules solver)."""
    env = dict(os.environ, FLUTTER_CACHE_DIR=os.environ.get("FLUTTER_CACHE_DIR", str(tmp_path / "cache")))
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:randomly", "-p", "no:cacheprovider",
                        "--doctest-modules", "--rootdir", str(tmp_path), str(ROOT / "solver")],
                       cwd=tmp_path, capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stdout[-6000:] + r.stderr[-2000:]
    assert " passed" in r.stdout and " failed" not in r.stdout, r.stdout[-2000:]


class Early:
    """The docs build (a minute of one core) in a process of its own, started at the end of
    collection (tests/conftest.py) so that it overlaps the tests before this module:
    sphinx-build -W --keep-going (warnings are errors) with every gallery example executed, even
    one whose output a previous build left, into a temporary folder."""
    fixture = "docs_build"  #: started when a selected test uses this fixture
    proc = out = log = None

    @classmethod
    def start(cls):
        if cls.proc is None:
            cls.out = Path(tempfile.mkdtemp(prefix="docs-build-"))
            cls.log = tempfile.TemporaryFile("w+")
            cls.proc = subprocess.Popen(
                [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                 "-D", "sphinx_gallery_conf.run_stale_examples=True",
                 "-d", str(cls.out / "doctrees"), str(ROOT / "docs"), str(cls.out / "html")],
                cwd=ROOT, stdout=cls.log, stderr=subprocess.STDOUT, start_new_session=True)

    @classmethod
    def result(cls):
        """(html folder, exit code, output) once the build has ended."""
        code = cls.proc.wait(HANG)
        cls.log.seek(0)
        return cls.out / "html", code, cls.log.read()

    @classmethod
    def abandon(cls):
        """At the session's end: stop the build if it is still going, remove its folder."""
        if cls.proc is not None:
            end_group(cls.proc)
            cls.log.close()
            shutil.rmtree(cls.out, ignore_errors=True)


@pytest.fixture(scope="module")
def docs_build():
    """(html folder, exit code, output) of the docs build: the early one's, or one started now
    (the module imported after collection)."""
    Early.start()
    return Early.result()


def test_the_docs_build_with_warnings_as_errors(docs_build):
    """The user guide, the API reference of every public name and the executed gallery, built
    with warnings as errors."""
    out, code, log = docs_build
    assert code == 0, log[-8000:]
    for page in ("index", "model", "cli", "dashboard", "report", "api", "gallery/index"):
        assert (out / f"{page}.html").is_file(), page
    generated = {p.stem for p in (out / "generated").glob("solver.*.html")}
    expected = {n for n, _ in public_objects()}
    assert expected <= generated, sorted(expected - generated)
    examples = sorted(p.name for p in (ROOT / "docs" / "examples").glob("*/plot_*.py"))
    assert len(examples) >= 6, examples
    for ex in examples:  # executed: each example's page shows its figure
        (page,) = (out / "gallery").glob(f"*/{ex[:-3]}.html")
        assert "sphx_glr_" + ex[:-3] in page.read_text(), ex
    cli = html.unescape(re.sub(r"<[^>]+>", "", (out / "cli.html").read_text()))  # the page's text
    for sub in ("critical", "waveform", "eigs", "natural", "flow-limit", "loci", "dimensional", "design",
                "sweep", "atlas", "simulate", "limit-cycle"):  # usage and options come from the parser
        assert f"usage: python -m solver {sub} [-h]" in cli, sub
    assert "--ue-max" in cli and "--no-truncation" in cli and "|c| <= 1e6" in cli
    assert "--fin-span" in cli and "--torque-limit" in cli and "--angle-limit" in cli and "--verify" in cli
