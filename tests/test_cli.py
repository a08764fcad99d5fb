"""The command line contract: JSON keys, exit codes, one-line errors naming the parameter."""
import json

import pytest

from support import cli

CRIT_KEYS = {"actuation", "sensing", "sign", "gamma", "u_e", "beta", "c_cr", "omega_cr", "kind",
             "band", "mode", "branches", "method"}
WAVE_KEYS = CRIT_KEYS | {"thrust", "power", "eta", "k_bar", "psf", "wave_speed", "eta_star",
                         "positive_thrust", "thrust_te", "power_te", "eta_te"}


run = cli  #: (exit code, stdout, stderr) of `python -m solver ARGS` (support.cli)


def test_critical_case3_json():
    rc, out, err = run("critical", "--case", "3", "--gamma", "0.85", "--ue", "5.0", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert CRIT_KEYS | {"c_cr_k2", "branches_k2", "truncation_sensitive"} <= set(d)
    # docs/model.md check (case 3, u_e = 5.0, gamma = 0.85): c_cr = 2.28, Omega_cr = 3.94
    assert d["c_cr"] == pytest.approx(2.28, abs=0.005)
    assert d["omega_cr"] == pytest.approx(3.94, rel=5e-3)
    assert d["kind"] == "flutter" and d["sign"] == "+" and d["branches"] == 11


def test_waveform_json_keys():
    rc, out, err = run("waveform", "--actuation", "angle", "--sensing", "displacement", "--sign", "-",
                       "--gamma", "0.9", "--ue", "3.4", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert WAVE_KEYS <= set(d)
    assert d["c_cr"] < 0 and isinstance(d["positive_thrust"], bool)


def test_natural_and_flow_limit():
    rc, out, _ = run("natural", "--bc", "cantilever", "--json")
    # docs/model.md: cantilever 3.52, 22.0, 61.7, ... (10 by default)
    w = json.loads(out)["omega"]
    assert rc == 0 and len(w) == 10 and w[0] == pytest.approx(3.52, abs=0.005)
    rc, out, _ = run("flow-limit", "--bc", "pinned", "--json")
    d = json.loads(out)
    assert rc == 0 and d["u_e_cr"] == pytest.approx(8.99, abs=0.005)  # docs/model.md check


def test_eigs_sorted_right_half_plane():
    rc, out, err = run("eigs", "--case", "5", "--gamma", "0.6", "--ue", "2.0", "--gain", "10",
                       "--count", "6", "--json")
    assert rc == 0, err
    w = json.loads(out)["omega"]
    assert len(w) == 6 and all(re >= 0 for re, _ in w)
    assert [re for re, _ in w] == sorted(re for re, _ in w)


def test_human_output():
    rc, out, _ = run("natural", "--bc", "pinned", process=True)  # the module runs as a program
    assert rc == 0 and "omega" in out and not out.lstrip().startswith("{")


@pytest.mark.parametrize("args, name", [
    (["critical", "--case", "3", "--gamma", "1.5", "--ue", "5"], "gamma"),
    (["critical", "--case", "3", "--gamma", "0", "--ue", "5"], "gamma"),
    (["critical", "--case", "3", "--gamma", "nan", "--ue", "5"], "gamma"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "-1"], "u_e"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "inf"], "u_e"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "0"], "u_e"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "5", "--beta", "1"], "beta"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "5", "--branches", "0"], "branches"),
    (["critical", "--case", "7", "--gamma", "0.5", "--ue", "5"], "case"),
    (["critical", "--gamma", "0.5", "--ue", "5"], "case"),
    (["critical", "--case", "3", "--sign", "+", "--gamma", "0.5", "--ue", "5"], "case"),
    (["critical", "--actuation", "twist", "--sensing", "slope", "--sign", "+", "--gamma", "0.5",
      "--ue", "5"], "actuation"),
    (["critical", "--case", "3", "--gamma", "x", "--ue", "5"], "gamma"),
    (["critical", "--case", "3", "--gamma", "0.5", "--ue", "5", "--method", "magic"], "method"),
    (["eigs", "--case", "3", "--gamma", "0.5", "--ue", "5", "--gain", "1", "--count", "0"], "count"),
    (["eigs", "--case", "3", "--gamma", "0.5", "--ue", "5", "--gain", "nan"], "gain"),
    (["natural", "--bc", "free"], "bc"),
    (["natural", "--bc", "pinned", "--count", "0"], "count"),
    (["flow-limit", "--bc", "pinned", "--beta", "0"], "beta"),
    (["loci", "--over", "u_e"], "bc"),
])
def test_bad_input_exit_2_one_line(args, name):
    rc, out, err = run(*args)
    assert rc == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in err


def test_sweep_cli_json(tmp_path):
    out = tmp_path / "s.json"
    rc, stdout, err = run("sweep", "--case", "6", "--gamma", "0.5:0.9:2", "--ue", "2:4:2",
                          "--out", str(out), "--format", "json", "--workers", "1", "--json")
    assert rc == 0, err
    d = json.loads(out.read_text())
    assert d["gamma"] == [0.5, 0.9] and d["u_e"] == [2.0, 4.0]
    assert len(d["c_cr"]) == 2 and len(d["c_cr"][0]) == 2 and d["kind"][0][0] == "flutter"
    assert json.loads(stdout)["points"] == 4


@pytest.mark.parametrize("args, name", [
    (["--gamma", "0.5:0.9", "--ue", "2:4:2"], "gamma"),
    (["--gamma", "0:0.9:3", "--ue", "2:4:2"], "gamma"),
    (["--gamma", "0.5:0.9:2", "--ue=-1:4:2"], "u_e"),
    (["--gamma", "0.5:0.9:2", "--ue", "2:4:x"], "u_e"),
    (["--gamma", "0.5:0.9:2", "--ue", "2:4:2", "--workers", "0"], "workers"),
    (["--gamma", "0.5:0.9:2", "--ue", "2:4:2", "--format", "xml"], "format"),
])
def test_sweep_cli_bad_input(tmp_path, args, name):
    rc, out, err = run("sweep", "--case", "6", "--out", str(tmp_path / "x.json"), *args)
    assert rc == 2 and len(err.strip().splitlines()) == 1 and name in err
