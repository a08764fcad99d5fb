"""Property-based checks of the public API over the whole input space (hypothesis).

Every input either gives a result or a ValueError that names the parameter;
valid inputs give self-consistent results (the sign of c_cr is the
mechanism's, omega_cr > 0 for flutter, a message whenever success is False).
"""
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import solver
from solver._laws import check_beta, check_gamma, check_u_e

anything = st.one_of(st.none(), st.booleans(), st.integers(-10 ** 6, 10 ** 6),
                     st.floats(allow_nan=True, allow_infinity=True), st.text(max_size=5),
                     st.lists(st.floats(), max_size=2))


@settings(max_examples=300, deadline=None)
@given(anything)
def test_validators_accept_or_name_the_parameter(x):
    for name, check, lo, hi in (("gamma", check_gamma, 0.0, 1.0), ("u_e", check_u_e, 0.0, 40.0),
                                ("beta", check_beta, 0.0, 1.0)):
        try:
            v = check(x)
        except ValueError as exc:
            assert name in str(exc)
        else:
            assert isinstance(v, float) and math.isfinite(v) and lo <= v <= hi


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from(solver.all_mechanisms()), st.floats(0.05, 1.0), st.floats(0.05, 19.5))
def test_critical_results_are_consistent(mech, gamma, u_e):
    cp = solver.critical(mech, gamma, u_e)
    assert cp.kind in ("flutter", "divergence", "unstable_without_feedback", "none")
    if not cp.success:
        assert cp.message
    if cp.kind == "flutter":
        assert cp.c_cr * mech.s > 0 and math.isfinite(cp.c_cr)
        assert cp.omega_cr > 0 and math.isfinite(cp.omega_cr) and cp.band >= 1 and cp.mode
        assert abs(cp.c_cr) <= solver.gain_bound(mech.law)
    if cp.kind == "divergence":
        assert cp.omega_cr == 0 and (cp.c_cr == 0 or cp.c_cr * mech.s > 0)
    if cp.kind == "unstable_without_feedback":
        assert cp.c_cr == 0
    if cp.kind == "none":
        assert cp.c_cr is None


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(solver.all_mechanisms()), anything, anything)
def test_critical_bad_input_is_a_value_error(mech, gamma, u_e):
    try:
        g, u = check_gamma(gamma), check_u_e(u_e)
    except ValueError:
        with pytest.raises(ValueError):
            solver.critical(mech, gamma, u_e)
        return
    if u == 0:
        with pytest.raises(ValueError, match="u_e"):
            solver.critical(mech, g, u)


@settings(max_examples=30, deadline=None)
@given(st.sampled_from([solver.Law(a, s) for a in solver.ACTUATIONS for s in solver.SENSINGS]),
       st.floats(0.05, 1.0), st.one_of(st.just(0.0), st.floats(1e-6, 15.0)), st.floats(-50.0, 50.0))
def test_eigenvalues_right_half_plane_sorted_and_reported(law, gamma, u_e, c):
    ev = solver.eigenvalues(law, gamma, u_e, c, count=6)
    assert len(ev.omega) == 6
    assert all(w.real >= 0 for w in ev.omega)
    re = np.round(ev.omega.real, 9)  # sorted by Re to 1e-9; a near-tie is ordered by Im
    assert np.all(np.diff(re) >= 0)
    assert ev.success or ev.message
