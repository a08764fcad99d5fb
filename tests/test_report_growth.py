"""The report's section "Beyond the study: how large it grows" (report/growth.py), in quick mode.

Provenance: the harmonic balance's rows against solver.limit_cycle called afresh and against the bound
X >= S / |c| of any cycle (below it the law is linear at |c| > |c_cr| and grows); the
simulated rows against solver.simulate called afresh; the trailing-edge means against the waveform's
closed forms (docs/model.md section 6) on a harmonic motion; the per-unit-S display against two
simulations at limits 100 times apart.
"""
import csv
import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

import solver
from report import document, growth, videos


@pytest.fixture(scope="module")
def section(tmp_path_factory):
    """(out, report, videos written, figures failed) of the section in quick mode."""
    out = tmp_path_factory.mktemp("growth")
    rep = document.Report(out, svg=False)
    made = growth.section_growth(rep, quick=True)
    _, failed = document.export(rep.figures, out)
    rep.write()
    return out, rep, made, failed


def _csv(out, name):
    with open(out / name, newline="") as fh:
        return list(csv.DictReader(fh))


def _f(x):
    return None if x == "" else float(x)


def test_files_written_linked_and_no_video_in_quick(section):
    out, rep, made, failed = section
    assert failed == [] and made == 0
    md = (out / "REPORT.md").read_text()
    assert md.startswith("## ") and md.splitlines()[0].endswith("Beyond the study: how large it grows")
    for name in ("growth.csv", "growth_curve.csv", "growth.png"):
        assert (out / name).stat().st_size > 0 and f"]({name})" in md, name
    assert b"matplotlib" in (out / "growth.png").read_bytes()[:4096].lower()
    assert not list(out.glob("*.mp4")) and "skipped in quick mode" in md
    assert not re.search(r"\bnan\b", md, re.IGNORECASE)
    rows = _csv(out, "growth.csv")
    assert [(int(r["case"]), float(r["c_ratio"])) for r in rows] == [(n, r) for n, _, _ in growth.POINTS
                                                                     for r in growth.QUICK_RATIOS]


def test_curve_rows_are_limit_cycles(section):
    out = section[0]
    rows = _csv(out, "growth_curve.csv")
    assert len(rows) == len(growth.POINTS) * len(growth.CURVE)
    where = {n: (g, u) for n, g, u in growth.POINTS}
    for r in rows:
        c, X, S = float(r["c"]), float(r["amplitude_sensed"]), float(r["limit"])
        assert S / abs(c) <= X
    for r in rows[::37]:                          # a few, both cases: solver.limit_cycle afresh
        n = int(r["case"])
        lc = solver.limit_cycle(solver.CASES[n], *where[n], limit=growth.LIMIT, c_ratio=float(r["c_ratio"]))
        for key in ("amplitude_sensed", "tip_amplitude", "thrust_te", "power_te", "omega"):
            assert float(r[key]) == pytest.approx(getattr(lc, key), rel=1e-12), key


def test_table_rows_are_computed(section):
    out = section[0]
    where = {n: (g, u) for n, g, u in growth.POINTS}
    for r in _csv(out, "growth.csv"):
        n, ratio = int(r["case"]), float(r["c_ratio"])
        lc = solver.limit_cycle(solver.CASES[n], *where[n], limit=growth.LIMIT, c_ratio=ratio)
        assert float(r["hb_amplitude_sensed"]) == pytest.approx(lc.amplitude_sensed, rel=1e-12)
        assert float(r["hb_tip_amplitude"]) == pytest.approx(lc.tip_amplitude, rel=1e-12)
        assert float(r["hb_thrust_te"]) == pytest.approx(lc.thrust_te, rel=1e-12)
        assert float(r["hb_frequency"]) == pytest.approx(lc.omega, rel=1e-12)
        assert r["settled"] == "1" and r["success"] == "1"
        for _, key, _ in growth.QUANTITIES:
            assert float(r[f"error_{key}"]) == pytest.approx(float(r[f"hb_{key}"]) / float(r[f"sim_{key}"]) - 1,
                                                             rel=1e-12, abs=1e-15), key
        # the trailing edge's power from the stored field against the simulation's own quadrature
        assert float(r["sim_power_te"]) == pytest.approx(float(r["simulate_power_te"]), rel=1e-3)


def test_simulated_row_is_solver_simulate_s(section):
    """Case 3's row: solver.simulate afresh (it settles at its default t_end there) gives the same cycle."""
    r = next(r for r in _csv(section[0], "growth.csv") if r["case"] == "3")
    sim = solver.simulate(solver.CASES[3].law, 0.85, 5.0, float(r["c"]), limit=growth.LIMIT,
                          samples_per_period=growth.SAMPLES)
    assert sim.settled and sim.t_end == pytest.approx(float(r["t_end"]), rel=1e-12)
    assert float(r["sim_amplitude_sensed"]) == pytest.approx(sim.amplitude_sensed, rel=1e-9)
    assert float(r["sim_tip_amplitude"]) == pytest.approx(sim.tip_amplitude, rel=1e-9)
    assert float(r["sim_frequency"]) == pytest.approx(sim.frequency, rel=1e-9)


def test_errors_are_what_the_table_and_text_say(section):
    """Each Markdown cell shows the CSV's error; the text's per-case line gives the same; the harmonic
    balance meets the simulated sensed amplitude within 2 % and frequency within 0.1 % at both points
    (docs/model.md section 9: within 0.4 % and 1.3 % at the 12 points of its check; measured here -0.05 %
    for case 3 and -1.2 % for case 6 at Table 4's point 1, whose cycle at Omega = 193 the simulation's
    default grid resolves less well: with degree 24 and rtol 1e-6 the error is +0.3 %)."""
    out = section[0]
    md = (out / "REPORT.md").read_text()
    for r in _csv(out, "growth.csv"):
        cells = [f"({growth._pct(float(r[f'error_{key}']))})" for _, key, _ in growth.QUANTITIES]
        start = f"| {r['case']} | {document.fmt(float(r['c_ratio']))} |"
        line = next(ln for ln in md.splitlines() if ln.startswith(start))
        for cell in cells:
            assert cell in line
        text = next(ln for ln in md.splitlines() if ln.startswith(f"- **Case {r['case']}**"))
        assert f"sensed amplitude {growth._pct(float(r['error_amplitude_sensed']))}" in text
        assert abs(float(r["error_amplitude_sensed"])) < 0.02 and abs(float(r["error_frequency"])) < 1e-3


def test_trailing_edge_means_of_a_harmonic_motion_are_the_waveforms():
    """v = Re[f(u) e^{i Omega tau}] with the onset waveform f of case 6 at Table 4's point 1: the time-domain
    means equal the closed forms thrust_te and power_te of docs/model.md section 6."""
    n, gamma, u_e = growth.POINTS[1]
    _, wf = solver.waveform(solver.CASES[n], gamma, u_e)
    om = wf.omega.real
    t = np.arange(0, 6 * 2 * math.pi / om, 2 * math.pi / om / 64)
    v = (wf.f[None, :] * np.exp(1j * om * t)[:, None]).real
    sim = SimpleNamespace(time=t, u=wf.u, displacement=v, frequency=om, t_end=float(t[-1]), degree=40, u_e=u_e,
                          beta=solver.BETA_REF, phi=0.0)
    thrust, power = growth.trailing_edge(sim)
    assert thrust == pytest.approx(wf.thrust_te, rel=1e-5)
    assert power == pytest.approx(wf.power_te, rel=1e-5)


def test_the_cycle_scales_with_the_limit():
    """The saturated linear beam is homogeneous in S: limits 100 times apart give the same motion per unit S
    (the section shows its numbers per unit S), to the integrator's tolerance (rtol 1e-4: its steps and
    event times differ by rounding between the two runs; measured 3e-5 of max |s| here)."""
    law, c = solver.CASES[3].law, 2 * solver.critical(solver.CASES[3], 0.85, 5.0).c_cr
    small = solver.simulate(law, 0.85, 5.0, c, limit=0.01, t_end=12.0)
    big = solver.simulate(law, 0.85, 5.0, c, limit=1.0, t_end=12.0)
    np.testing.assert_allclose(big.sensed, 100 * small.sensed, rtol=0, atol=3e-4 * np.abs(big.sensed).max())
    assert big.switches == small.switches > 0


def test_transient_video(tmp_path, monkeypatch):
    """The transient's frames drawn by matplotlib and encoded by the report's video machinery (H.264)."""
    monkeypatch.setattr(growth, "VIDEO_FRAMES", 4)
    n, ratio = growth.VIDEO
    gamma, u_e = next((g, u) for m, g, u in growth.POINTS if m == n)
    lc = solver.limit_cycle(solver.CASES[n], gamma, u_e, limit=growth.LIMIT, c_ratio=ratio)
    sim = solver.simulate(solver.CASES[n].law, gamma, u_e, lc.c, limit=growth.LIMIT, t_end=15.0)
    rep = document.Report(tmp_path)
    assert growth._video(rep, sim, lc, timeout=videos.FFMPEG_TIMEOUT) == 1
    meta = videos.probe(tmp_path / "growth_transient_case3.mp4")
    assert meta["codec"] == "h264" and meta["frames"] == 4
    assert "[growth_transient_case3.mp4](growth_transient_case3.mp4)" in "\n".join(rep.md)
