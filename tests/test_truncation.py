"""The truncation check: every critical point again with two more branches (issue 11, part 3).

Reference values: the per-point `critical(..., branches=K + 2)` (itself checked against
`tracking` and collocation in test_critical.py), and the example of issue 11 (case 1 at
gamma 0.1, u_e 0.5: c_cr -1.954 with 11 branches, -1.151 with 13).
"""
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import solver
from solver._truncation import REL_TOL, sensitive

ROOT = Path(__file__).resolve().parents[1]

POINTS = [(solver.CASES[1], 0.1, 0.5), (solver.CASES[3], 0.85, 5.0), (solver.CASES[6], 0.9, 3.4),
          (solver.CASES[2], 0.2, 8.87), (solver.CASES[4], 0.5, 10.0),
          (solver.Mechanism("moment", "slope", "-"), 0.5, 3.0)]


def _rule(cp, cp2):
    """The definition of issue 11 written out: kind or mode class differs, or c_cr moves > 1 %."""
    if not (cp.success and cp2.success) or cp.kind != cp2.kind:
        return True
    if ("-" in (cp.mode or "")) != ("-" in (cp2.mode or "")):
        return True
    if cp.c_cr is None or cp2.c_cr is None:
        return (cp.c_cr is None) != (cp2.c_cr is None)
    return abs(cp2.c_cr - cp.c_cr) > 0.01 * abs(cp.c_cr)


@pytest.mark.parametrize("mech, gamma, u_e", POINTS, ids=lambda v: getattr(v, "key", str(v)))
def test_c_cr_k2_is_critical_with_two_more_branches(mech, gamma, u_e):
    tc = solver.truncation_check(mech, gamma, u_e)
    k = solver.default_branches(mech.law)
    assert tc.critical == solver.critical(mech, gamma, u_e)
    ref = solver.critical(mech, gamma, u_e, branches=k + 2)
    assert tc.branches_k2 == k + 2 and tc.critical_k2 == ref and tc.c_cr_k2 == ref.c_cr
    assert tc.truncation_sensitive == _rule(tc.critical, ref)


def test_issue_example_case_1_walks_up_to_the_highest_branch():
    tc = solver.truncation_check(solver.CASES[1], 0.1, 0.5)
    assert tc.critical.c_cr == pytest.approx(-1.954, abs=5e-4) and tc.critical.mode == "10"
    assert tc.c_cr_k2 == pytest.approx(-1.151, abs=5e-4) and tc.critical_k2.mode == "12"
    assert tc.truncation_sensitive is True


def test_model_check_point_is_not_truncation_sensitive():
    tc = solver.truncation_check(solver.CASES[3], 0.85, 5.0)  # mode 0: far below the cut
    assert tc.truncation_sensitive is False
    assert abs(tc.c_cr_k2 - tc.critical.c_cr) <= REL_TOL * abs(tc.critical.c_cr)


def test_top_of_the_branch_range_is_capped_then_unchecked():
    m = solver.CASES[3]
    tc = solver.truncation_check(m, 0.85, 5.0, branches=13)
    assert tc.branches_k2 == 14 and tc.critical_k2 == solver.critical(m, 0.85, 5.0, branches=14)
    tc = solver.truncation_check(m, 0.85, 5.0, branches=14)
    assert tc.branches_k2 is None and tc.critical_k2 is None and tc.c_cr_k2 is None
    assert tc.truncation_sensitive is None


def test_sensitive_rule_on_arrays():
    kind = ["flutter", "flutter", "flutter", "flutter", "none", "failed", "flutter"]
    mode = ["3", "3", "3", "3", "", "", "2-3"]
    c = [1.0, 1.0, -2.0, 1.0, np.nan, np.nan, 1.0]
    kind2 = ["flutter", "flutter", "flutter", "divergence", "none", "failed", "flutter"]
    mode2 = ["5", "3", "3", "3", "", "", "4"]
    c2 = [1.0 + 0.9 * REL_TOL, 1.0 + 1.1 * REL_TOL, -2.0 * (1 + 1.1 * REL_TOL), 1.0, np.nan, np.nan, 1.0]
    got = sensitive(kind, mode, c, kind2, mode2, c2)
    assert got.tolist() == [False, True, True, True, False, True, True]


def test_sweep_truncation_flags_equal_the_per_point_check():
    m = solver.CASES[1]
    gamma, u_e = np.array([0.1, 0.5, 0.9]), np.array([0.5, 4.0, 8.0])
    r = solver.sweep([m], gamma, u_e, truncation=True)[m.key]
    plain = solver.sweep([m], gamma, u_e)[m.key]
    assert plain.truncation_sensitive is None
    assert np.array_equal(plain.c_cr, r.c_cr, equal_nan=True)
    for i, g in enumerate(gamma):
        for j, u in enumerate(u_e):
            tc = solver.truncation_check(m, float(g), float(u))
            assert bool(r.truncation_sensitive[i, j]) == tc.truncation_sensitive, (g, u)
    assert r.truncation_sensitive[0, 0]  # the issue's example point
    with pytest.raises(TypeError, match="truncation"):
        solver.sweep([m], gamma, u_e, truncation="yes")


def test_run_sweep_carries_truncation_through_chunks(monkeypatch, tmp_path):
    monkeypatch.setattr("solver._runner.CHUNK_ROWS", 2)
    m = solver.CASES[6]
    gamma, u_e = np.array([0.3, 0.6, 0.9]), np.array([3.4, 12.0])
    got = solver.run_sweep([m], gamma, u_e, workers=1, use_cache=False, truncation=True)[m.key]
    ref = solver.sweep([m], gamma, u_e, truncation=True)[m.key]
    assert np.array_equal(got.truncation_sensitive, ref.truncation_sensitive)
    np.testing.assert_allclose(got.eta_te, ref.eta_te, rtol=1e-6, equal_nan=True)


def test_critical_cli_json():
    out = subprocess.run([sys.executable, "-m", "solver", "critical", "--case", "1", "--gamma", "0.1",
                          "--ue", "0.5", "--json"], capture_output=True, text=True, cwd=ROOT, check=True)
    d = json.loads(out.stdout)
    tc = solver.truncation_check(solver.CASES[1], 0.1, 0.5)
    assert d["c_cr"] == tc.critical.c_cr and d["c_cr_k2"] == tc.c_cr_k2
    assert d["branches"] == 11 and d["branches_k2"] == 13 and d["truncation_sensitive"] is True
