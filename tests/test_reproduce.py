"""`reproduce --quick` into a temporary folder: every file present, every table filled, numbers from the solver."""
import contextlib
import csv
import io
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import solver  # noqa: E402
from report import document, reproduce, videos, waveforms  # noqa: E402
from support import HANG, EarlyRun, end_group  # noqa: E402

#: section 12, a fin at the free end (report/fin.py; its own checks in tests/test_report_fin.py)
FIN_CSVS = ["fin_maps_summary.csv", "fin_checks.csv", "fin_collocation_points.csv", "fin_best.csv",
            "fin_search_candidates.csv", "fin_grid.csv", "fin_best_waveforms.csv",
            *[f"fin_surface_case{n}_phi{t}.csv" for n in (3, 6) for t in ("0p5", "m3")]]
FIN_FIGURES = ["fin_maps_case3", "fin_maps_case6", "fin_best_waveforms"]
#: section 13, how large it grows (report/growth.py; its own checks in tests/test_report_growth.py)
GROWTH_CSVS = ["growth_curve.csv", "growth.csv"]
GROWTH_FIGURES = ["growth"]
CSVS = [
    "natural_frequencies.csv", "flow_limits.csv", "argand_flow_pinned.csv", "argand_flow_cantilever.csv",
    "surfaces_summary.csv", *[f"surface_case{n}.csv" for n in range(1, 7)], "orders_of_magnitude.csv",
    "argand_gain_critical.csv", "argand_gain_case2_gamma0p2_ue8p87.csv", "argand_gain_case2_gamma0p2_ue8p93.csv",
    "argand_gain_case2_gamma0p69_ue10p6.csv", "argand_gain_case2_gamma0p7_ue10p6.csv",
    "argand_gain_case3_gamma0p85_ue5.csv", "argand_gain_case5_gamma0p85_ue5.csv", "propulsion.csv",
    "phase.csv", "phase_fit.csv", "waveform_case6_ue3p2_gamma0p3.csv", "waveform_case6_ue3p2_gamma0p9.csv",
    "waveform_case6_ue12p4_gamma0p3.csv", "waveforms_ue6p9.csv", "waveforms_ue6p9_summary.csv",
    *[f"eta_psf_case{n}.csv" for n in range(1, 7)], "eta_psf_correlation.csv", "comparison.csv",
    "finding_eta_share.csv", "finding_island_case4_loci.csv", *FIN_CSVS, *GROWTH_CSVS,
]
FIGURES = [
    "natural_frequencies", "argand_flow_pinned_axis", "argand_flow_pinned", "argand_flow_cantilever",
    *[f"{k}_surface_case{n}" for n in range(1, 7) for k in ("frequency", "stability")], "orders_of_magnitude",
    "argand_gain_case2_gamma0p2_ue8p87", "argand_gain_case2_gamma0p2_ue8p93", "argand_gain_case2_gamma0p69_ue10p6",
    "argand_gain_case2_gamma0p7_ue10p6", "argand_gain_case3_gamma0p85_ue5", "argand_gain_case5_gamma0p85_ue5",
    "propulsion", "phase", "finding_island_case4", "waveform_case6_ue3p2_gamma0p3", "waveform_case6_ue3p2_gamma0p9",
    "waveform_case6_ue12p4_gamma0p3", "waveforms_ue6p9", "eta_vs_psf", "positive_thrust", *FIN_FIGURES, *GROWTH_FIGURES,
]
NAN = re.compile(r"\bnan\b", re.IGNORECASE)


class Early(EarlyRun):
    """`reproduce --quick` (reproduce.main) in a process of its own, started at the end of
    collection (tests/conftest.py) so that its run overlaps the tests before this module."""
    fixture = "quick"  #: started when a selected test uses this fixture
    out = err = None

    @classmethod
    def launch(cls):
        cls.out = Path(tempfile.mkdtemp(prefix="reproduce-quick-"))
        cls.err = tempfile.TemporaryFile("w+")
        return subprocess.Popen(
            [sys.executable, "-c", "import sys; from report import reproduce; "
             "sys.exit(reproduce.main(sys.argv[1:]))", "--out", str(cls.out), "--quick"],
            cwd=ROOT, stdout=subprocess.DEVNULL, stderr=cls.err, start_new_session=True)

    @classmethod
    def result(cls):
        """(out, exit code, stderr) once the run has ended."""
        code = cls.proc.wait(HANG)
        cls.err.seek(0)
        return cls.out, code, cls.err.read()

    @classmethod
    def clean_up(cls):
        cls.err.close()
        shutil.rmtree(cls.out, ignore_errors=True)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """(out, exit code, stderr) of `reproduce --quick`: the early run's, or one run now in this
    process when the early run was not started (the module imported after collection)."""
    if Early.proc is not None:
        return Early.result()
    out = tmp_path_factory.mktemp("reproduce")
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
                cur.append([c.strip() for c in re.split(r"(?<!\\)\|", line.strip().strip("|"))])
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


def test_figures_drawn(quick):
    """Every figure drawn by matplotlib in the run's process (no browser): a PNG of matplotlib's, none failed."""
    out, _, err = quick
    md = (out / "REPORT.md").read_text()
    assert reproduce.EXPORT_FAILED not in md and reproduce.EXPORT_FAILED not in err
    for stem in FIGURES:
        png = out / f"{stem}.png"
        assert png.is_file() and png.stat().st_size > 0, stem
        head = png.read_bytes()[:4096]
        assert head[:8] == b"\x89PNG\r\n\x1a\n" and b"matplotlib" in head.lower(), stem
    assert not list(out.glob("*.svg")), "--quick writes PNG only"
    assert not list(out.glob("*.gif")) and not list(out.glob("*.mp4")), "--quick makes no videos"


def test_report_links_every_file(quick):
    out, _, err = quick
    md = (out / "REPORT.md").read_text()
    links = set(re.findall(r"\]\(([^)]+)\)", md))
    for name in CSVS:
        assert name in links, f"{name} not linked"
    for stem in FIGURES:
        assert f"{stem}.png" in links, f"{stem}.png not linked"
    for link in links:
        assert "/" not in link and ":" not in link, f"non-relative link {link}"
        path = out / link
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
        band = {"pinned": "1", "cantilever": "4"}[bc]           # Pi_1 and Pi_4: the study's Sec. 4.3
        assert [bc, f(solver.BETA_REF), f(fl.u_e_cr), f(fl.omega_cr), fl.mode, band] in rows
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


def test_python_m_report_is_the_reproduce_command(tmp_path):
    """`python -m report` runs through the command line's main (its interrupts and its stopped
    resource tracker): the same one-line error and exit code 2 as `python -m solver reproduce`."""
    runs = [subprocess.run([sys.executable, "-m", *m, "--out", str(tmp_path), "--beta", "1.5"], cwd=ROOT,
                           capture_output=True, text=True, timeout=120) for m in (["report"], ["solver", "reproduce"])]
    assert [r.returncode for r in runs] == [2, 2]
    assert runs[0].stderr == runs[1].stderr and runs[0].stderr.startswith("error: --beta must be in")


# --- the comparison with the study -------------------------------------------

def _comparison(out):
    with open(out / "comparison.csv", newline="") as fh:
        reader = csv.DictReader(fh)
        assert tuple(reader.fieldnames) == ("item", "quantity", "study", "ours", "rel_diff", "note")
        return list(reader)


def test_comparison_rows_complete(quick):
    """Every row has the printed value and ours; rel_diff = ours/study - 1; every difference has a note."""
    from report.comparison import TOLERANCE
    rows = _comparison(quick[0])
    assert len(rows) > 100
    for r in rows:
        assert r["study"] and r["ours"] and r["item"] and r["quantity"], r
        if _is_label(r):                                  # mode, sign, band: equal or explained
            assert r["rel_diff"] == ""
            if r["study"] != r["ours"]:
                assert r["note"], r
            continue
        s, o = float(r["study"]), float(r["ours"])
        if s == 0:
            assert r["rel_diff"] == "" and abs(o) < 1e-9, r
            continue
        assert float(r["rel_diff"]) == pytest.approx(o / s - 1, rel=1e-12, abs=1e-15)
        if abs(o / s - 1) > TOLERANCE:
            assert r["note"], r


def _is_label(r):
    return re.search(r"\b(mode|sign|band)\b", r["quantity"]) is not None


def test_comparison_covers_the_study(quick):
    """Tables 2, 4 and 5, the flow limits and the quoted Argand points are all present."""
    from report import study
    rows = _comparison(quick[0])
    keys = {(r["item"], r["quantity"]) for r in rows}
    items = [r["item"] for r in rows]
    for n in range(11):
        assert ("Table 2, pinned", f"Omega_{n}") in keys
    for n in range(1, 11):
        assert ("Table 2, cantilevered", f"Omega_{n}") in keys
    for table, points in (("Table 4", study.TABLE4), ("Table 5", study.TABLE5)):
        got = [r for r in rows if r["item"].startswith(table) and "variant" not in r["quantity"]]
        assert len(got) == len(points) * len(study.TABLE_COLUMNS)
        printed = sorted(v for p in points.values() for v in p)
        assert sorted(r["study"] for r in got) == printed
    for fig, n in (("Fig. 5(a)", 2), ("Fig. 5(b)", 2), ("Fig. 9", 2)):
        assert sum(i.startswith(fig) for i in items) >= 2 * n
    for bc in ("pinned", "cantilever"):
        assert sum(i.startswith("Sec. 4.3") and bc in i for i in items) == 3
    assert sum(i.startswith("Table 3") for i in items) == 6
    assert sum(i == "Table 1" for i in items) == 6


def test_comparison_values_are_the_solver_s(quick):
    """Spot checks: 'ours' is what the public API computes, the study's value as printed."""
    rows = {(r["item"], r["quantity"]): r for r in _comparison(quick[0])}
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    r = rows[("Fig. 9, case 3, gamma = 0.85, u_e = 5", "Omega_cr")]
    assert (r["study"], float(r["ours"])) == ("3.94", pytest.approx(cp.omega_cr, rel=1e-12))
    cp, wf = solver.waveform(solver.CASES[6], 0.30, 3.2)
    r = rows[("Table 4, Point 1 (case 6, u_e = 3.2, gamma = 0.3)", "k_bar")]
    assert (r["study"], float(r["ours"])) == ("13.40", pytest.approx(wf.k_bar, rel=1e-12))
    assert r["note"]                                            # 12 % apart: explained
    r = rows[("Sec. 5.4, case 4's island, gamma = 0.85, u_e = 9", "mode k")]
    assert r["study"] == "9" and r["ours"] == solver.critical(solver.CASES[4], 0.85, 9.0).mode


def test_report_opens_with_the_agreement_summary(quick):
    out = quick[0]
    md = (out / "REPORT.md").read_text()
    first = md.split("\n## ")[1]
    assert first.startswith("Agreement with the study")
    rows = _comparison(out)
    n_num = sum(1 for r in rows if "variant" not in r["quantity"] and not _is_label(r))
    assert re.search(rf"\*\*\d+ of {n_num} numbers agree within 1 %\*\*", first)


@pytest.mark.parametrize("case, gamma, u_e", [(3, 0.85, 5.0), (6, 0.3, 3.2), (2, 0.5, 4.0), (6, 0.9, 3.4)])
def test_eta_above_one_criterion(case, gamma, u_e):
    """The findings' claim: eta > 1 exactly when U abs(f'(0)) > abs(i Omega f(1) + U f'(1)) (P > 0),
    because F = F_te + U^2 abs(f'(0))^2 / 4 while P has no joint term (checked on the solver's waveform)."""
    cp, wf = solver.waveform(solver.CASES[case], gamma, u_e)
    U = u_e / wf.beta ** 0.5
    w = 1j * wf.omega.real * wf.f[-1]
    assert wf.thrust == pytest.approx(wf.thrust_te + 0.25 * U ** 2 * abs(wf.df[0]) ** 2, rel=1e-9)
    assert wf.power == pytest.approx(wf.power_te, rel=1e-12)
    assert wf.power - wf.thrust_te * U == pytest.approx(0.25 * U * abs(w + U * wf.df[-1]) ** 2, rel=1e-9, abs=1e-12)
    if wf.power > 0:
        assert (wf.eta > 1) == (U * abs(wf.df[0]) > abs(w + U * wf.df[-1]))


def test_video_is_h264_at_30_fps(tmp_path):
    """The video writer: PNG frames of one period (matplotlib) -> MP4, H.264, 30 frames a second, looped (read
    back by ffmpeg)."""
    n, _, draws = videos.videos(waveforms.waveforms(solver.BETA_REF)[3:], frames=3)[0]
    assert n == "video2_ue6p9" and len(draws) == 3
    videos.write_frames(draws, tmp_path)
    made, why = videos.encode(tmp_path, tmp_path / "v", loops=2)
    assert why is None and made == tmp_path / "v.mp4"
    meta = videos.probe(made)
    assert meta["codec"] == "h264" and meta["fps"] == videos.FPS == 30
    assert meta["frames"] == 6 and meta["size"] == (720, 500)


def _running(pid: int) -> bool:
    """Whether process pid exists and is not a zombie (Linux /proc)."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] != "Z"
    except FileNotFoundError:
        return False


def test_stuck_ffmpeg_is_reported_not_waited_for(tmp_path, monkeypatch, capsys):
    """An ffmpeg that never ends (a fake one that sleeps, with a child of its own) is stopped after the time
    limit, with its child; section 9 says so on REPORT.md and stderr and goes on, no video file left."""
    fake = tmp_path / "ffmpeg"
    pids = tmp_path / "pids"
    fake.write_text(f"#!/bin/sh\necho $$ >> {pids}\nsleep {10 * HANG} &\necho $! >> {pids}\nwait\n")
    fake.chmod(0o755)
    monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", str(fake))
    rep = document.Report(tmp_path)
    start = time.monotonic()
    made = videos.section_videos(rep, waveforms.waveforms(solver.BETA_REF)[3:], frames=2, timeout=2)
    assert time.monotonic() - start < HANG, "waited for the fake ffmpeg"
    assert made == 0
    md, err = "\n".join(rep.md), capsys.readouterr().err
    for text in (md, err):
        assert "video2_ue6p9" in text and "ffmpeg did not finish within 2 s and was stopped" in text
    assert "**video2_ue6p9.mp4 not written**" in md and "no video written" in md
    assert not list(tmp_path.glob("video2_ue6p9.*"))
    started = [int(p) for p in pids.read_text().split()]
    assert len(started) == 2                                       # the fake and its sleeping child
    assert not any(_running(p) for p in started), "a process of the stopped ffmpeg is still running"


def test_ffmpeg_error_falls_back_to_gif_with_the_reason(tmp_path, monkeypatch):
    """An ffmpeg that fails on H.264 (exit 1 with a message) gives its message as the reason; a fake that
    then writes the GIF is reported as the fallback written."""
    fake = tmp_path / "ffmpeg"
    fake.write_text("#!/bin/sh\nfor a; do last=$a; done\ncase $last in *.gif) printf GIF89a > $last; exit 0;; esac\n"
                    "echo 'Unknown encoder libx264' >&2\nexit 1\n")
    fake.chmod(0o755)
    monkeypatch.setenv("IMAGEIO_FFMPEG_EXE", str(fake))
    made, why = videos.encode(tmp_path, tmp_path / "v")
    assert made == tmp_path / "v.gif" and why == "H.264 not written (Unknown encoder libx264)"


def test_figure_stage_ten_times_never_hangs(tmp_path):
    """The figure stage of `reproduce --quick` ten times in a row, in a process of its own under a time limit
    (support.HANG): each time every figure written, none failed, the same bytes as the first time.

    The hang this guards against was in the static export (kaleido waiting for ever on its server, one run in
    three); the figures are drawn by matplotlib in the process now. Ten whole `reproduce --quick` processes
    took 565 s on a loaded 2-core machine where this test took 228 s (each process pays its imports and
    numba's cache loading again), so: the data of one quick run (`build`; the whole run is this module's
    `quick` fixture) and its every figure drawn and written ten times into ten folders."""
    script = ("import sys, pathlib\n"
              "from report import reproduce, document\n"
              "out = pathlib.Path(sys.argv[1])\n"
              "rep, _ = reproduce.build(reproduce.parse(['--out', str(out / 'data'), '--quick']), out / 'data')\n"
              "for k in range(10):\n"
              "    (out / str(k)).mkdir()\n"
              "    n, failed = document.export(rep.figures, out / str(k))\n"
              "    print(k, n, len(failed), *failed, flush=True)\n")
    (tmp_path / "data").mkdir()
    run = subprocess.run([sys.executable, "-c", script, str(tmp_path)], cwd=ROOT, capture_output=True, text=True,
                         timeout=HANG)
    assert run.returncode == 0, run.stderr[-3000:]
    lines = [line.split() for line in run.stdout.splitlines()]
    assert [(int(k), int(n), int(f)) for k, n, f in lines] == [(k, len(FIGURES), 0) for k in range(10)]
    first = {p.name: p.read_bytes() for p in (tmp_path / "0").iterdir()}
    assert sorted(first) == sorted(f"{stem}.png" for stem in FIGURES)
    for k in range(1, 10):
        assert {p.name: p.read_bytes() for p in (tmp_path / str(k)).iterdir()} == first, k


def test_a_figure_that_cannot_be_drawn_is_reported(tmp_path, capsys):
    """export goes on past a figure whose drawing raises, and the report says which and why (REPORT.md,
    stderr); the other figures are written, PNG and SVG."""
    from report import tables

    def bad():
        raise ValueError("no data to draw")
    pinned, cant = solver.natural_frequencies("pinned", 11), solver.natural_frequencies("cantilever", 10)
    n, failed = document.export([(bad, "bad", False), (lambda: tables.natural_figure(pinned, cant), "good", True)],
                                tmp_path)
    assert (n, failed) == (2, ["bad: ValueError: no data to draw"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["good.png", "good.svg"]
    assert (tmp_path / "good.svg").read_text().count("<svg") == 1
    rep = document.Report(tmp_path)
    rep.text("# Reproduction report\n")
    reproduce.finish(rep, "test", reproduce.parse(["--out", str(tmp_path)]), failed, time.perf_counter())
    md, err = (tmp_path / "REPORT.md").read_text(), capsys.readouterr().err
    for text in (md, err):
        assert f"{reproduce.EXPORT_FAILED}" in text and "bad: ValueError: no data to draw" in text
