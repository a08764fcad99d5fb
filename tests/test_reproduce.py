"""`reproduce --quick` into a temporary folder: every file present, every table filled, numbers from the solver."""
import csv
import pathlib
import re
import sys

import pytest

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import solver  # noqa: E402
from report import reproduce  # noqa: E402

CSVS = [
    "natural_frequencies.csv", "flow_limits.csv", "argand_flow_pinned.csv", "argand_flow_cantilever.csv",
    "surfaces_summary.csv", *[f"surface_case{n}.csv" for n in range(1, 7)], "orders_of_magnitude.csv",
    "argand_gain_critical.csv", "argand_gain_case2_gamma0p2_ue8p87.csv", "argand_gain_case2_gamma0p2_ue8p93.csv",
    "argand_gain_case2_gamma0p69_ue10p6.csv", "argand_gain_case2_gamma0p7_ue10p6.csv",
    "argand_gain_case3_gamma0p85_ue5.csv", "argand_gain_case5_gamma0p85_ue5.csv", "propulsion.csv",
    "phase.csv", "phase_fit.csv", "waveform_case6_ue3p2_gamma0p3.csv", "waveform_case6_ue3p2_gamma0p9.csv",
    "waveform_case6_ue12p4_gamma0p3.csv", "waveforms_ue6p9.csv", "waveforms_ue6p9_summary.csv",
    *[f"eta_psf_case{n}.csv" for n in range(1, 7)], "eta_psf_correlation.csv",
]
FIGURES = [
    "natural_frequencies", "argand_flow_pinned", "argand_flow_cantilever",
    *[f"{k}_surface_case{n}" for n in range(1, 7) for k in ("frequency", "stability")], "orders_of_magnitude",
    "argand_gain_case2_gamma0p2_ue8p87", "argand_gain_case2_gamma0p2_ue8p93", "argand_gain_case2_gamma0p69_ue10p6",
    "argand_gain_case2_gamma0p7_ue10p6", "argand_gain_case3_gamma0p85_ue5", "argand_gain_case5_gamma0p85_ue5",
    "propulsion", "phase", "waveform_case6_ue3p2_gamma0p3", "waveform_case6_ue3p2_gamma0p9",
    "waveform_case6_ue12p4_gamma0p3", "waveforms_ue6p9", "eta_vs_psf", "positive_thrust",
]
NAN = re.compile(r"\bnan\b", re.IGNORECASE)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    import contextlib
    import io
    err = io.StringIO()
    with contextlib.redirect_stderr(err):
        code = reproduce.main(["--out", str(out), "--quick"])
    return out, code, err.getvalue()


def _tables(md):
    """Markdown tables as lists of rows (lists of cells), header included, separator dropped."""
    tables, cur = [], []
    for line in md.splitlines() + [""]:
        if line.startswith("|"):
            if not set(line) <= set("|-"):
                cur.append([c.strip() for c in line.strip().strip("|").split("|")])
        elif cur:
            tables.append(cur)
            cur = []
    return tables


def test_exit_code_and_report(quick):
    out, code, _ = quick
    assert code == 0
    assert (out / "REPORT.md").stat().st_size > 0


def test_every_data_file_present_and_filled(quick):
    out, _, _ = quick
    for name in CSVS:
        path = out / name
        assert path.is_file() and path.stat().st_size > 0, name
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
        assert len(rows) >= 2, f"{name} has no data rows"
        assert not any(NAN.search(c) for r in rows for c in r), f"NaN in {name}"


def test_figures_exported_or_failure_reported(quick):
    out, _, err = quick
    md = (out / "REPORT.md").read_text()
    if reproduce.EXPORT_FAILED in err:            # kaleido / Chromium could not start: data only
        assert reproduce.EXPORT_FAILED in md
        return
    assert reproduce.EXPORT_FAILED not in md
    for stem in FIGURES:
        png = out / f"{stem}.png"
        assert png.is_file() and png.stat().st_size > 0, stem
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", stem
    assert not list(out.glob("*.gif")), "--quick makes no animations"


def test_report_links_every_file(quick):
    out, _, err = quick
    md = (out / "REPORT.md").read_text()
    links = set(re.findall(r"\]\(([^)]+)\)", md))
    for name in CSVS:
        assert name in links, f"{name} not linked"
    for stem in FIGURES:
        assert f"{stem}.png" in links, f"{stem}.png not linked"
    exported = reproduce.EXPORT_FAILED not in err
    for link in links:
        assert "/" not in link and ":" not in link, f"non-relative link {link}"
        path = out / link
        if link.endswith(".csv") or exported:
            assert path.is_file() and path.stat().st_size > 0, link


def test_every_table_filled_without_nan(quick):
    out, _, _ = quick
    md = (out / "REPORT.md").read_text()
    assert not NAN.search(md)
    tables = _tables(md)
    assert len(tables) >= 9
    for t in tables:
        assert len(t) >= 2, f"empty table {t[0]}"
        for row in t:
            assert len(row) == len(t[0]) and all(row), f"unfilled row {row} in table {t[0]}"


def test_numbers_are_the_solver_s(quick):
    out, _, _ = quick
    md = (out / "REPORT.md").read_text()
    rows = [r for t in _tables(md) for r in t]
    f = reproduce.fmt
    for bc in ("pinned", "cantilever"):
        fl = solver.flow_limit(bc)
        assert [bc, f(solver.BETA_REF), f(fl.u_e_cr), f(fl.omega_cr), fl.mode] in rows
    pinned = solver.natural_frequencies("pinned", 11)
    cant = solver.natural_frequencies("cantilever", 10)
    assert ["3", f(pinned[3]), f(cant[2])] in rows
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert ["3", "0.85", "5", f(cp.c_cr), f(cp.omega_cr), "flutter", f(cp.band), reproduce.mode_name(cp),
            str(cp.branches)] in rows
    cp, wf = solver.waveform(solver.CASES[6], 0.9, 3.2)
    assert ["6", "3.2", "0.9", f(cp.c_cr), f(cp.omega_cr), f(wf.eta), f(wf.k_bar), f(wf.psf), f(wf.wave_speed),
            f(wf.eta_star), reproduce.mode_name(cp)] in rows


def test_bad_input_exit_code(tmp_path, capsys):
    assert reproduce.main(["--out", str(tmp_path), "--beta", "1.5"]) == 2
    assert reproduce.main(["--quick"]) == 2
    assert "--out" in capsys.readouterr().err
