"""The command line with an end body: --mu --j --phi on every subcommand that describes a beam,
the fin of `dimensional` in SI units, `design --fin-search`; bad values: one line, exit 2."""
import json
import math

import pytest

import solver
from support import cli as run

END = ["--mu", "0.05", "--j", "1e-4", "--phi", "-0.2"]

#: one quick example of each subcommand that takes the end flags (sweep: a tiny grid)
COMMANDS = {
    "critical": ["critical", "--case", "6", "--gamma", "0.7", "--ue", "5"],
    "waveform": ["waveform", "--case", "6", "--gamma", "0.7", "--ue", "5"],
    "loci": ["loci", "--case", "6", "--gamma", "0.7", "--ue", "5"],
    "loci-u_e": ["loci", "--over", "u_e", "--bc", "cantilever", "--ue-max", "3"],
    "eigs": ["eigs", "--case", "6", "--gamma", "0.7", "--ue", "5", "--gain", "-1", "--count", "4"],
    "natural": ["natural", "--bc", "cantilever", "--count", "4"],
    "flow-limit": ["flow-limit", "--bc", "cantilever"],
    "design": ["design", "--ue", "5", "--mechanisms", "6", "--top", "1"],
}


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_end_flags_in_json(name):
    rc, out, err = run(*COMMANDS[name], *END, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert (d["mu"], d["j"], d["phi"]) == (0.05, 1e-4, -0.2)


def test_critical_with_end_flags_equals_the_api():
    rc, out, err = run(*COMMANDS["critical"], *END, "--json")
    d = json.loads(out)
    cp = solver.critical(solver.CASES[6], 0.7, 5.0, end=solver.EndBody(0.05, 1e-4, -0.2))
    assert d["c_cr"] == cp.c_cr and d["omega_cr"] == cp.omega_cr and d["kind"] == cp.kind


def test_zero_flags_are_the_study():
    a = json.loads(run(*COMMANDS["critical"], "--json")[1])
    b = json.loads(run(*COMMANDS["critical"], "--mu", "0", "--j", "0", "--phi", "0", "--json")[1])
    assert a == b and a["mu"] == a["j"] == a["phi"] == 0.0


def test_flow_limit_streamlined_end():
    rc, out, err = run("flow-limit", "--bc", "cantilever", "--phi", "1", "--json")
    d = json.loads(out)
    assert rc == 0 and d["kind"] == "divergence" and d["u_e_cr"] == pytest.approx(math.pi / 2, rel=1e-5)


def test_natural_tip_mass():
    rc, out, err = run("natural", "--bc", "cantilever", "--mu", "1", "--count", "4", "--json")
    assert rc == 0, err
    assert json.loads(out)["omega"] == pytest.approx([1.5573, 16.2501, 50.8958, 105.1983], rel=1e-4)


def test_sweep_with_end_flags(tmp_path):
    out_file = tmp_path / "s.json"
    rc, out, err = run("sweep", "--case", "6", "--gamma", "0.6:0.7:2", "--ue", "5:5:1", "--out", str(out_file),
                       "--format", "json", "--no-truncation", *END, "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert (d["mu"], d["j"], d["phi"]) == (0.05, 1e-4, -0.2) and out_file.exists()


BAD = [("--mu", "-1", "mu must be in [0, 1000]"), ("--mu", "nan", "mu must be finite"),
       ("--mu", "inf", "mu must be finite"), ("--mu", "1e9", "mu must be in"),
       ("--j", "-0.5", "j must be in [0, 1000]"), ("--j", "-inf", "j must be finite"),
       ("--phi", "1.5", "phi must be in [-1000, 1]"), ("--phi", "-1e6", "phi must be in"),
       ("--phi", "nan", "phi must be finite"),
       ("--mu", "abc", "argument --mu: invalid float value"), ("--j", "", "argument --j: invalid float value"),
       ("--phi", "0x", "argument --phi: invalid float value")]


@pytest.mark.parametrize("name", ["critical", "waveform", "loci", "loci-u_e", "eigs", "natural", "flow-limit",
                                  "design"])
@pytest.mark.parametrize("flag, value, text", BAD)
def test_bad_end_flags(name, flag, value, text):
    rc, out, err = run(*COMMANDS[name], f"{flag}={value}", "--json")
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and text in lines[0] and "Traceback" not in err, err


def test_bad_end_flags_on_sweep(tmp_path):
    for flag, value, text in BAD:
        rc, out, err = run("sweep", "--case", "6", "--gamma", "0.6:0.7:2", "--ue", "5:5:1", "--out",
                           str(tmp_path / "x.npz"), f"{flag}={value}")
        assert rc == 2 and len(err.strip().splitlines()) == 1 and text in err, err
        assert not (tmp_path / "x.npz").exists()


DIM = ["dimensional", "--length", "0.2", "--width", "0.01", "--thickness", "0.001", "--youngs-modulus", "2e9",
       "--beam-density", "1200", "--fluid-density", "1000", "--flow-speed", "0.5"]
FIN = ["--fin-span", "0.03", "--fin-chord", "0.01", "--fin-mass", "0.005"]


def test_dimensional_fin():
    """The fin's numbers from the flat-plate formulas of docs/model.md section 8, by hand."""
    rc, out, err = run(*DIM, *FIN, "--json")
    assert rc == 0, err
    d = json.loads(out)
    w, h, rho, L = 0.01, 0.001, 1000.0, 0.2
    m_e, m_b = rho * math.pi * (w * w + h * h) / 4, 1200 * w * h
    s, c, m_f = 0.03, 0.01, 0.005
    m_a = rho * math.pi * s * s / 4 * c
    assert d["fin_added_mass"] == pytest.approx(m_a, rel=1e-12)
    assert d["mu"] == pytest.approx((m_f + m_a) / ((m_e + m_b) * L), rel=1e-12)
    assert d["j"] == pytest.approx((m_f * c * c / 3 + m_a * c * c / 3) / ((m_e + m_b) * L ** 3), rel=1e-12)
    assert d["phi"] == pytest.approx(1 - s * s / (w * w + h * h), rel=1e-12)


def test_dimensional_fin_critical_point():
    rc, out, err = run(*DIM, *FIN, "--case", "3", "--gamma", "0.85", "--json")
    assert rc == 0, err
    d = json.loads(out)
    end = solver.EndBody(d["mu"], d["j"], d["phi"])
    cp = solver.critical(solver.CASES[3], 0.85, d["u_e"], d["beta"], end=end)
    assert d["kind"] == cp.kind and d["c_cr"] == cp.c_cr and d["mu"] == cp.mu


@pytest.mark.parametrize("args, text", [
    (["--fin-span", "0.03"], "give all of --fin-span, --fin-chord and --fin-mass"),
    (["--fin-span", "-0.03", "--fin-chord", "0.01", "--fin-mass", "0.005"], "--fin-span must be a finite number > 0"),
    (["--fin-span", "0.03", "--fin-chord", "nan", "--fin-mass", "0.005"], "--fin-chord must be a finite number > 0"),
    (["--fin-span", "0.03", "--fin-chord", "0.01", "--fin-mass", "-1"], "--fin-mass must be a finite number >= 0"),
    (["--fin-span", "0.03", "--fin-chord", "0.5", "--fin-mass", "0.005"], "--fin-chord must be smaller than"),
    (["--fin-span", "1", "--fin-chord", "0.01", "--fin-mass", "0.005"], "phi must be in [-1000, 1]"),
    (["--fin-span", "x", "--fin-chord", "0.01", "--fin-mass", "0.005"], "argument --fin-span: invalid float"),
])
def test_dimensional_bad_fin(args, text):
    rc, out, err = run(*DIM, *args, "--json")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and text in err, err


def test_design_fin_search():
    rc, out, err = run("design", "--ue", "5", "--mechanisms", "6", "--fin-search", "--fin-mu", "0,0.05",
                       "--fin-phi=-1,0", "--fin-chord", "0.1", "--top", "4", "--json")
    assert rc == 0, err
    d = json.loads(out)
    cands = d["candidates"]
    assert 1 <= len(cands) <= 4 and d["fin_chord"] == 0.1
    values = [c["objective_value"] for c in cands]
    assert values == sorted(values, reverse=True)
    for c in cands:
        assert c["j"] == pytest.approx(c["mu"] * 0.01 / 3, rel=1e-12) and c["phi"] in (-1.0, 0.0)
        # each candidate is the design of its own fin
        one = solver.design(5.0, mechanisms=[solver.CASES[6]], end=solver.EndBody(c["mu"], c["j"], c["phi"]))
        assert one.candidates[0].objective_value == pytest.approx(c["objective_value"], rel=1e-12)


@pytest.mark.parametrize("args, text", [
    (["--fin-mu", "0,a"], "--fin-mu must be a comma list of numbers"),
    (["--fin-mu", "-1"], "--fin-mu values must be in [0, 1000]"),
    (["--fin-phi", "2"], "--fin-phi values must be in [-1000, 1]"),
    (["--fin-phi", "nan"], "--fin-phi values must be finite"),
    (["--fin-chord", "0"], "--fin-chord must be in (0, 1)"),
    (["--fin-chord", "inf"], "--fin-chord must be finite"),
    (["--mu", "0.1"], "give --fin-search or --mu/--j/--phi, not both"),
])
def test_design_fin_search_bad_input(args, text):
    rc, out, err = run("design", "--ue", "5", "--mechanisms", "6", "--fin-search", *args, "--json")
    assert rc == 2 and len(err.strip().splitlines()) == 1 and text in err, err
