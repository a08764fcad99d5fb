"""The design search (issue 11, part 1) against a brute-force grid over gamma for every mechanism.

Reference: for every mechanism, the critical point on a gamma grid twice as fine as the design's
(step 0.005, by `solver.sweep`, every node of the design's grid included) and its trailing-edge
efficiency from the onset waveform; each candidate is checked again by the per-point
`solver.waveform`.  The design's resolution is its grid (step 0.01) refined continuously around
the best node: a mode island narrower than a grid cell (a third mode between two nodes of other
modes) can be missed, and the test checks that this is the only way the brute force beats it.
"""
import json
from pathlib import Path

import numpy as np
import pytest

import solver
from solver._waveform import onset_metrics
from support import cli

ROOT = Path(__file__).resolve().parents[1]
U_E = 5.0  # an atlas column: the design takes its grid from the shipped atlas


def brute(mech, u_e, beta, objective="eta_te"):
    """gamma, objective (NaN where infeasible), mode on the step-0.005 grid."""
    g0, g1 = solver.gamma_domain(mech.sensing)
    g = np.round(np.linspace(g0, g1, int(round((g1 - g0) / 0.005)) + 1), 10)
    r = solver.sweep([mech], g, [u_e], beta)[mech.key]
    fl = r.kind[:, 0] == "flutter"
    v = np.full(len(g), np.nan)
    if fl.any():
        m = onset_metrics(mech.law, g[fl], u_e, beta, r.omega_cr[fl, 0], r.c_cr[fl, 0], 1001)
        ok = m["thrust_te"] > 0 if objective == "eta_te" else m["positive_thrust"]
        v[fl] = np.where(ok & np.isfinite(m[objective]), m[objective], np.nan)
    return g, v, r.mode[:, 0]


def check_against_brute(d, mechs, u_e, beta):
    found = {c.mechanism.key: c for c in d.candidates}
    for mech in mechs:
        g, v, mode = brute(mech, u_e, beta, d.objective)
        c = found.get(mech.key)
        if not np.isfinite(v).any():
            assert c is None and mech.key in d.message, mech.key
            continue
        assert c is not None, mech.key
        k = int(np.nanargmax(v))
        if c.objective_value < v[k] - 1e-7:
            # only a mode island inside one of the design's cells may beat it: the brute-force
            # optimum's mode is on neither node of the design grid (step 0.01) around it
            lo, hi = np.floor(g[k] / 0.01 + 1e-9) * 0.01, np.ceil(g[k] / 0.01 - 1e-9) * 0.01
            nodes = [mode[int(np.argmin(np.abs(g - x)))] for x in (lo, hi)]
            assert hi > lo and mode[k] not in nodes, (mech.key, v[k], c.objective_value, g[k])
        # the candidate is at least as good as every brute-force node of its own mode
        same = (mode == c.mode) & np.isfinite(v)
        assert c.objective_value >= np.max(v[same]) - 1e-7, mech.key
        # and is a real critical point with the values reported (per-point method)
        cp, wf = solver.waveform(mech, c.gamma, u_e, beta)
        assert cp.kind == "flutter" and cp.mode == c.mode and cp.band == c.band
        assert c.c_cr == pytest.approx(cp.c_cr, rel=1e-9) and c.omega_cr == pytest.approx(cp.omega_cr, rel=1e-9)
        assert c.eta_te == pytest.approx(wf.eta_te, rel=1e-6) and c.eta == pytest.approx(wf.eta, rel=1e-6)
        assert c.objective_value == getattr(c, d.objective) and wf.thrust_te > 0
        assert c.k_bar == pytest.approx(wf.k_bar, rel=1e-6) and c.psf == pytest.approx(wf.psf, rel=1e-3)


@pytest.fixture(scope="module")
def reference_design():
    return solver.design(U_E)


def test_design_against_brute_force_every_mechanism(reference_design):
    d = reference_design
    assert d.u_e == U_E and d.beta == solver.BETA_REF and d.objective == "eta_te"
    assert all(c.grid == "atlas" for c in d.candidates)
    check_against_brute(d, solver.all_mechanisms(), U_E, solver.BETA_REF)
    vals = [c.objective_value for c in d.candidates]
    assert vals == sorted(vals, reverse=True) and len(d.candidates) <= 10
    assert any(c.refined for c in d.candidates)  # a continuous optimum, not only grid nodes
    assert all(0 < c.eta_te <= 1 for c in d.candidates)  # bounded where F_te > 0


def test_pareto_set(reference_design):
    d = reference_design
    front = set(d.pareto)
    for a in d.candidates:
        dominated = any(b.objective_value >= a.objective_value and b.omega_cr <= a.omega_cr and b != a
                        and (b.objective_value > a.objective_value or b.omega_cr < a.omega_cr)
                        for b in d.candidates)
        assert (a in front) == (not dominated)
    assert d.candidates[0] in front  # the best is never dominated
    assert [c.omega_cr for c in d.pareto] == sorted(c.omega_cr for c in d.pareto)


def test_computed_grid_other_beta_and_objective():
    """Off the atlas (beta 0.5) the grid is computed; objective psf (study's thrust > 0)."""
    mechs = [solver.CASES[3], solver.CASES[6]]
    d = solver.design(3.0, beta=0.5, objective="psf", mechanisms=mechs)
    assert all(c.grid == "computed" for c in d.candidates)
    found = {c.mechanism.key: c for c in d.candidates}
    for mech in mechs:
        g, v, mode = brute(mech, 3.0, 0.5, "psf")
        if np.isfinite(v).any():
            c = found[mech.key]
            same = (mode == c.mode) & np.isfinite(v)
            # psf is sampled on 1001 points: the brute force and the design agree to that
            assert c.objective_value >= np.max(v[same]) - 1e-4, mech.key


def test_design_cli_json():
    rc, out, err = cli("design", "--ue", "5", "--mechanisms", "3,angle/slope/-", "--top", "2", "--json",
                       process=True, cwd=ROOT)  # the one real process: the command as a user runs it
    assert rc == 0, err
    d = json.loads(out)
    assert {"u_e", "beta", "objective", "candidates", "pareto"} <= set(d)
    keys = {"actuation", "sensing", "sign", "gamma", "c_cr", "omega_cr", "band", "mode", "eta", "eta_te",
            "eta_star", "psf", "k_bar", "wave_speed", "objective_value", "mu", "j", "phi"}
    assert d["candidates"] and all(set(c) == keys for c in d["candidates"] + d["pareto"])
    ref = solver.design(5.0, mechanisms=[solver.CASES[3], solver.Mechanism("angle", "slope", "-")], top=2)
    assert [c["gamma"] for c in d["candidates"]] == [c.gamma for c in ref.candidates]


@pytest.mark.parametrize("kwargs, name", [
    ({"u_e": 0.0}, "u_e"), ({"u_e": -1.0}, "u_e"), ({"u_e": 5.0, "objective": "speed"}, "objective"),
    ({"u_e": 5.0, "top": 0}, "top"), ({"u_e": 5.0, "beta": 1.0}, "beta"), ({"u_e": 5.0, "mechanisms": []}, "mechanisms"),
])
def test_bad_input(kwargs, name):
    with pytest.raises(ValueError, match=name):
        solver.design(**kwargs)
    with pytest.raises(TypeError, match="mechanisms"):
        solver.design(5.0, mechanisms="moment/slope/+")


@pytest.mark.parametrize("args, name", [(["--ue", "5", "--mechanisms", "9"], "case"),
                                        (["--ue", "5", "--mechanisms", "moment-slope"], "--mechanisms"),
                                        (["--ue", "5", "--objective", "x"], "objective")])
def test_cli_bad_input_one_line(args, name):
    rc, out, err = cli("design", *args)
    assert rc == 2 and out == "" and name in err and len(err.strip().splitlines()) == 1
