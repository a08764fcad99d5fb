"""Section 12 of `reproduce --quick` (report/fin.py), a fin at the free end: its files are written and
linked, its checks are within their tolerances, and its numbers are the solver's (recomputed here).

References: the tip-mass frequencies of the classical equation found by a grid search for sign
changes (tests/test_fin.py), the values printed in docs/model.md section 8, Euler's column (pi/2)."""
import csv
import math
import re
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import solver  # noqa: E402
from report import fin  # noqa: E402
from test_fin import _tip_mass_roots  # noqa: E402
from test_reproduce import FIN_CSVS as CSVS, FIN_FIGURES as FIGURES, NAN  # noqa: E402
from test_reproduce import Early, quick  # noqa: E402,F401  (the one `reproduce --quick` run)


def _rows(out, name):
    with open(out / name, newline="") as fh:
        return list(csv.DictReader(fh))


def test_section_files_written_and_linked(quick):
    out, code, _ = quick
    assert code == 0
    md = (out / "REPORT.md").read_text()
    assert "## 12. Beyond the study: a fin at the free end" in md
    section = md.split("## 12. Beyond the study")[1].split("\n## ")[0]
    links = set(re.findall(r"\]\(([^)]+)\)", section))
    for name in CSVS:
        path = out / name
        assert path.is_file() and name in links, name
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        assert len(rows) >= 2 and not any(NAN.search(c) for r in rows for c in r), name
    for stem in FIGURES:
        png = out / f"{stem}.png"
        assert png.is_file() and f"{stem}.png" in links, stem
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
    assert re.search(r"This section took \d+\.\d s \(\d+\.\d s of CPU", section)


def test_checks_within_their_tolerances(quick):
    """Every check of docs/model.md section 8 passes, its difference recomputed from its two values."""
    rows = _rows(quick[0], "fin_checks.csv")
    assert {r["check"][:2] for r in rows} == {"1.", "2.", "3.", "4.", "5."}
    for r in rows:
        ours, ref, tol = float(r["solver"]), float(r["reference"]), float(r["tolerance"])
        diff = abs(ours - ref) / abs(ref) if r["measure"] == "relative" else abs(ours - ref)
        assert float(r["difference"]) == pytest.approx(diff, rel=1e-12, abs=1e-300)
        assert diff <= tol and r["within"] == "1", r
    assert fin.TOL["tip"] == 1e-4 and fin.TOL["euler"] == 1e-5 and fin.TOL["energy"] == 1e-8


def test_tip_mass_rows_are_the_solver_s_and_the_classical_equation_s(quick):
    """The solver column is natural_frequencies with the tip mass; the reference column (report.fin's
    brentq on ((k-1) pi, k pi)) equals a grid search for sign changes; both to 1e-4 of the printed values."""
    rows = [r for r in _rows(quick[0], "fin_checks.csv")
            if r["check"].startswith("1.") and r["reference_from"].startswith("the classical")]
    assert len(rows) == 8
    for mu in (0.2, 1.0):
        got = [r for r in rows if f"mu = {mu:g} " in r["check"]]
        np.testing.assert_allclose([float(r["solver"]) for r in got],
                                   solver.natural_frequencies("cantilever", 4, solver.EndBody(mu=mu)), rtol=1e-12)
        np.testing.assert_allclose([float(r["reference"]) for r in got], _tip_mass_roots(mu), rtol=1e-12)
    euler = next(r for r in _rows(quick[0], "fin_checks.csv") if r["check"].startswith("2."))
    assert float(euler["reference"]) == math.pi / 2 and "divergence" in euler["quantity"]


def test_tip_mass_rows_beside_the_printed_values(quick):
    """The check table has the eight tip-mass frequencies as docs/model.md prints them, beside ours
    (within half a unit of the 4th decimal); comparison.csv holds the study's numbers only."""
    text = " ".join((ROOT / "docs" / "model.md").read_text().split())
    rows = [r for r in _rows(quick[0], "fin_checks.csv") if r["reference_from"].startswith("the value printed")]
    assert len(rows) == 8
    for mu in ("0.2", "1"):
        values = re.search(rf"mu = {re.escape(mu)}: ((?:[\d.]+, ){{3}}[\d.]+)", text).group(1).split(", ")
        got = [r for r in rows if f"mu = {mu} " in r["check"]]
        assert [float(r["reference"]) for r in got] == [float(v) for v in values]
        for r in got:
            assert abs(float(r["solver"]) - float(r["reference"])) <= 5e-5
    with open(quick[0] / "comparison.csv", newline="") as fh:
        assert not [r for r in csv.DictReader(fh) if "docs/model.md" in r["item"]]


def _mechanism(name):
    return next(m for m in solver.all_mechanisms() if name == m.key or name.endswith(f"({m.key})"))


def test_best_fins_are_the_solver_s(quick):
    """Every mechanism has a row; each best fin's waveform recomputed from its row (eta_te, F_te as written,
    the energy balance holding), at least as efficient as the study's end of the same search; the most
    efficient one's critical point is solver.critical's."""
    rows = _rows(quick[0], "fin_best.csv")
    assert [r["mechanism"].split("(")[-1].rstrip(")") for r in rows] == [m.key for m in solver.all_mechanisms()]
    found = [r for r in rows if r["mu"] != "no fin of the grid"]
    assert found
    for r in found:
        m, end = _mechanism(r["mechanism"]), solver.EndBody(float(r["mu"]), float(r["j"]), float(r["phi"]))
        wf = solver.waveform_at(m.law, float(r["gamma"]), fin.DESIGN_U_E, complex(float(r["omega_cr"]), 0.0),
                                float(r["c_cr"]), end=end)
        assert wf.eta_te == pytest.approx(float(r["eta_te"]), rel=1e-9) and 0 < wf.eta_te <= 1
        assert wf.thrust_te == pytest.approx(float(r["thrust_te"]), rel=1e-9) and wf.thrust_te > 0
        assert wf.energy_residual <= 1e-8 and float(r["energy_residual"]) <= 1e-8
        if r["eta_te_free_end"] not in ("", "none"):
            assert float(r["eta_te"]) >= float(r["eta_te_free_end"])
    r = max(found, key=lambda r: float(r["eta_te"]))
    end = solver.EndBody(float(r["mu"]), float(r["j"]), float(r["phi"]))
    cp = solver.critical(_mechanism(r["mechanism"]), float(r["gamma"]), fin.DESIGN_U_E, end=end)
    assert cp.kind == "flutter" and cp.omega_cr == pytest.approx(float(r["omega_cr"]), rel=1e-6)
    assert cp.c_cr == pytest.approx(float(r["c_cr"]), rel=1e-6)


@pytest.mark.parametrize("n, tag, phi", [(3, "0p5", 0.5), (6, "m3", -3.0)])
def test_map_points_are_the_solver_s(quick, n, tag, phi):
    """Points of the maps with an end force: solver.critical with EndBody(phi=phi) gives the same kind and
    c_cr; the grid is section 3's (surface_caseN.csv)."""
    out = quick[0]
    rows = _rows(out, f"fin_surface_case{n}_phi{tag}.csv")
    base = _rows(out, f"surface_case{n}.csv")
    assert [(r["gamma"], r["u_e"]) for r in rows] == [(r["gamma"], r["u_e"]) for r in base]
    flutter = [r for r in rows if r["kind"] == "flutter"]
    assert flutter
    for r in (flutter[0], flutter[len(flutter) // 2], rows[-1]):
        cp = solver.critical(solver.CASES[n], float(r["gamma"]), float(r["u_e"]), end=solver.EndBody(phi=phi))
        assert cp.kind == r["kind"]
        if r["c_cr"]:
            assert cp.c_cr == pytest.approx(float(r["c_cr"]), rel=1e-9)


def test_tip_mass_roots_against_a_grid_search():
    """report.fin's bracketing ((k-1) pi, k pi) finds the k-th root: the same as a search for sign changes."""
    for mu in (0.0, 0.05, 0.2, 1.0, 10.0):
        np.testing.assert_allclose(fin.tip_mass_roots(mu), _tip_mass_roots(mu), rtol=1e-12)
    np.testing.assert_allclose(np.sqrt(fin.tip_mass_roots(0.0)), [1.8751, 4.6941, 7.8548, 10.9955], atol=1e-4)


def test_a_best_fin_on_the_grids_edge_is_said_with_the_next_wider_fin(quick):
    """A best fin that is the grid's widest (phi = its smallest) is said so in the report, with
    eta_te at phi twice as wide for the same mu, recomputed here from that fin's critical point
    and waveform (the grid's optimum on its edge is not the fins' optimum)."""
    md = (quick[0] / "REPORT.md").read_text()
    rows = [r for r in _rows(quick[0], "fin_best.csv") if r["mu"] != "no fin of the grid"]
    edge = min(fin.FIN_GRID[True][1])
    on_edge = [r for r in rows if float(r["phi"]) == edge]
    assert on_edge  # the angle laws' best fin is the widest of the grid at u_e = 5
    said = re.findall(r"at phi = (-?[\d.]+): eta_te = ([\d.]+), (higher|lower)", md)
    assert len(said) == len(on_edge)
    for r, (phi, eta, trend) in zip(sorted(on_edge, key=lambda r: -float(r["eta_te"])), said):
        assert float(phi) == 2 * edge
        m, mu = _mechanism(r["mechanism"]), float(r["mu"])
        end = solver.EndBody(mu, mu * fin.FIN_CHORD ** 2 / 3, 2 * edge)
        d = solver.design(fin.DESIGN_U_E, objective="eta_te", mechanisms=[m], end=end)
        assert d.candidates and d.candidates[0].eta_te == pytest.approx(float(eta), abs=5e-4)
        assert (trend == "higher") is (d.candidates[0].eta_te > float(r["eta_te"]))
