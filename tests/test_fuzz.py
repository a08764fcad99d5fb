"""Fuzzing (hypothesis) of every way in: the public solver API, the command line, the HTTP surface.

Bad input never gives a traceback, a hang, a crash or a number that is not one:

* the API answers with a result whose numbers are finite (or whose failure is flagged,
  success False with a message), or with a ValueError / TypeError naming the parameter
  (and, for a number out of range, the range);
* the CLI exits 0 (JSON without NaN/Infinity), 2 (one line naming the option) or 1
  (one line saying what failed);
* the server answers every request with a 2xx or 4xx, never a 500, a traceback or a path
  of this machine, and a bad URL query is reported by name.

Grids are tiny and every call runs under a time limit (a hang fails the test).  Background
callbacks only ever get payloads they reject, so no long computation starts.
"""
from __future__ import annotations

import contextlib
import io
import json
import math
import os
import re
import signal
import sys
import tempfile
from pathlib import Path
from types import SimpleNamespace
from urllib.parse import quote, urlencode

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import solver
from solver.__main__ import main as cli_main
from solver._laws import BETA_MIN, C_MAX_ABS, MAX_BRANCHES, U_E_MAX, U_E_MIN

#: deadlines catch slow examples (a shared machine: generous), the alarm of time_limit() real hangs
FAST = settings(max_examples=150, deadline=20000, suppress_health_check=[HealthCheck.too_slow])
SOLVE = settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
LIMIT_S = 60  #: a single call taking longer than this counts as a hang


class Hang(BaseException):
    """Raised by the alarm; a BaseException so that no `except Exception` can swallow it."""


@contextlib.contextmanager
def time_limit(seconds=LIMIT_S):
    def alarm(signum, frame):
        raise Hang(f"no answer within {seconds} s")

    old = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


# --- values ------------------------------------------------------------------------------------

def _around(*edges):
    """Each edge, the floats either side of it and a relative step of 1e-9 beyond it."""
    out = []
    for e in edges:
        out += [e, float(np.nextafter(e, math.inf)), float(np.nextafter(e, -math.inf)),
                e * (1 + 1e-9) + 1e-300, e * (1 - 1e-9) - 1e-300]
    return st.sampled_from(out)


SPECIAL = st.sampled_from([0, 0.0, -0.0, 1, -1, 1e-300, -1e-300, 5e-324, 1e300, -1e300, 1.7e308,
                           math.inf, -math.inf, math.nan, 2 ** 63, 2 ** 70, -(2 ** 70)])
WRONG_TYPE = st.one_of(
    st.none(), st.booleans(), st.text(max_size=6), st.binary(max_size=4),
    st.lists(st.floats(allow_nan=True), max_size=3), st.tuples(st.floats(0, 1)),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2), st.complex_numbers(max_magnitude=5),
    st.sampled_from(["0.5", "nan", "", "1e309", np.array([0.5]), np.array(0.5), np.bool_(True), object()]))


def numbers(lo, hi, *edges):
    """Real numbers in [lo, hi], at the edges of the domain, extreme and NaN/inf; numpy scalars too."""
    base = st.one_of(st.floats(lo, hi), _around(*edges), SPECIAL, st.integers(-3, 3),
                     st.floats(allow_nan=True, allow_infinity=True))
    return st.one_of(base, base.map(np.float64))


def anything(lo, hi, *edges):
    return st.one_of(numbers(lo, hi, *edges), numbers(lo, hi, *edges), WRONG_TYPE)


def counts(hi):
    return st.one_of(st.integers(-3, hi + 3), st.sampled_from([0, -1, hi, hi + 1, 10 ** 6, 2 ** 64]),
                     st.integers(1, hi).map(np.int64), WRONG_TYPE, SPECIAL)


GAMMA = anything(0.0, 1.0, 0.0, 1.0)
U_E = anything(0.0, U_E_MAX, 0.0, U_E_MIN, U_E_MAX)
BETA = anything(0.0, 1.0, 0.0, BETA_MIN, 1.0)
GAIN = anything(-60.0, 60.0, 0.0, C_MAX_ABS, -C_MAX_ABS)
MECHS = solver.all_mechanisms()
LAWS = sorted({m.law for m in MECHS}, key=lambda law: (law.actuation, law.sensing))
#: cheap valid values (the c = 0 loci are cached per beta, branch count and u_e range)
OK_GAMMA = st.floats(0.05, 1.0)
OK_U_E = st.one_of(st.floats(0.05, 19.5), st.sampled_from([U_E_MIN, 20.0]))
OK_BETA = st.sampled_from([solver.BETA_REF, 0.5])

RANGE_RE = re.compile(r"[\[(][^\])]*,[^\])]*[\])]|\d\.\.\d|[<>]=?\s*[-\d]")


def _finite_real(x) -> bool:
    return (isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))
            and math.isfinite(float(x)))


def _is_number(x) -> bool:
    return isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, (bool, np.bool_))


def names(exc: Exception, name: str, value=None, numeric=True):
    """The error names the parameter and, for a finite number out of range, the range."""
    msg = str(exc)
    assert isinstance(exc, (ValueError, TypeError)), repr(exc)
    assert name in msg, f"{type(exc).__name__} does not name {name!r}: {msg}"
    if numeric and _finite_real(value):
        assert RANGE_RE.search(msg), f"no allowed range in: {msg}"


def attempt(fn, *args, **kwargs):
    """(result, None) or (None, the ValueError / TypeError); any other exception fails the test."""
    with time_limit():
        try:
            return fn(*args, **kwargs), None
        except (ValueError, TypeError) as exc:
            return None, exc


def finite(*xs):
    for x in xs:
        assert x is not None and math.isfinite(x), xs


def finite_or_none(*xs):
    for x in xs:
        assert x is None or math.isfinite(x), xs


def not_negative_zero(x):
    assert x is None or math.copysign(1.0, x) > 0 or x != 0, f"{x!r} (negative zero)"


def one_replaced(draw, good: dict, bad: dict):
    """good values with one of them (named) replaced by a hostile one: (kwargs, name)."""
    kwargs = {k: draw(s) for k, s in good.items()}
    name = draw(st.sampled_from(sorted(bad)))
    kwargs[name] = draw(bad[name])
    return kwargs, name


# --- 1. the public Python API ------------------------------------------------------------------

@FAST
@given(st.one_of(counts(8), WRONG_TYPE), st.one_of(st.sampled_from(solver.ACTUATIONS), WRONG_TYPE),
       st.one_of(st.sampled_from(solver.SENSINGS), WRONG_TYPE), st.one_of(st.sampled_from(solver.SIGNS),
                                                                         WRONG_TYPE))
def test_mechanism_and_law(case, actuation, sensing, sign):
    m, exc = attempt(solver.mechanism, case=case)
    if exc is None:
        assert m is solver.CASES[case] and isinstance(case, int) and not isinstance(case, bool)
    else:
        names(exc, "case", case)
    m, exc = attempt(solver.mechanism, actuation=actuation, sensing=sensing, sign=sign)
    triple = (("actuation", actuation, solver.ACTUATIONS), ("sensing", sensing, solver.SENSINGS),
              ("sign", sign, solver.SIGNS))
    if exc is None:
        assert (m.actuation, m.sensing, m.sign) == (actuation, sensing, sign) and m in MECHS
    elif None in (actuation, sensing, sign):
        assert "actuation, sensing and sign" in str(exc), str(exc)
    else:  # the first bad one is named with its allowed values
        name, _, allowed = next(t for t in triple if not (isinstance(t[1], str) and t[1] in t[2]))
        names(exc, name, numeric=False)
        assert all(repr(a) in str(exc) for a in allowed), str(exc)
    _, exc = attempt(solver.mechanism, case=3, actuation=actuation)
    if actuation is not None:
        names(exc, "case")
    law, exc = attempt(solver.Law, actuation, sensing)
    if exc is None:
        assert law in LAWS
    else:
        assert "actuation" in str(exc) or "sensing" in str(exc), str(exc)


@FAST
@given(st.one_of(st.sampled_from(solver.SENSINGS + solver.ACTUATIONS), WRONG_TYPE),
       st.one_of(st.sampled_from(LAWS + MECHS), WRONG_TYPE))
def test_domains_and_bounds(text, law):
    for fn, name, choices in ((solver.gamma_domain, "sensing", solver.SENSINGS),
                              (solver.u_e_domain, "actuation", solver.ACTUATIONS)):
        dom, exc = attempt(fn, text)
        if exc is None:
            assert text in choices and 0 < dom[0] < dom[1] <= U_E_MAX
        else:
            names(exc, name, numeric=False)
            assert all(c in str(exc) for c in choices), str(exc)
    for fn, check in ((solver.default_branches, lambda v: v in (10, 11)),
                      (solver.gain_bound, lambda v: v > 0 and math.isfinite(v))):
        v, exc = attempt(fn, law)
        if exc is None:
            assert isinstance(law, solver.Law) and check(v)
        else:
            names(exc, "law", numeric=False)
    for act in solver.ACTUATIONS:
        grid, exc = attempt(solver.atlas_grid, act, text)
        if exc is None:
            assert all(np.isfinite(a).all() and len(a) > 1 for a in grid)
        else:
            names(exc, "sensing", numeric=False)


@FAST
@given(st.one_of(st.sampled_from(["pinned", "cantilever"]), WRONG_TYPE), counts(40), BETA)
def test_natural_frequencies_and_flow_limit(bc, count, beta):
    w, exc = attempt(solver.natural_frequencies, bc, count)
    if exc is None:
        assert len(w) == count and np.isfinite(w).all() and (np.diff(w) > 0).all() and w[0] >= 0
    else:
        names(exc, "bc" if bc not in ("pinned", "cantilever") else "count", count,
              numeric=bc in ("pinned", "cantilever"))
    # a new beta costs a c = 0 tracing: only the reference one or a rejected one
    if _finite_real(beta) and BETA_MIN <= beta < 1 and beta != solver.BETA_REF:
        beta = solver.BETA_REF
    bc = bc if isinstance(bc, str) else "pinned"
    fl, exc = attempt(solver.flow_limit, bc, beta)
    if exc is None:
        finite(fl.u_e_cr, fl.omega_cr, fl.beta)
        assert 0 < fl.u_e_cr <= 20 and fl.mode
    else:
        names(exc, "bc" if bc not in ("pinned", "cantilever") else "beta", beta,
              numeric=bc in ("pinned", "cantilever"))


def _check_critical(cp, mech):
    assert isinstance(cp, solver.CriticalPoint)
    assert cp.kind in ("flutter", "divergence", "unstable_without_feedback", "none")
    finite(cp.gamma, cp.u_e, cp.beta)
    assert (cp.actuation, cp.sensing, cp.sign) == (mech.actuation, mech.sensing, mech.sign)
    if not cp.success:
        assert cp.message
    if cp.kind == "none":
        assert cp.c_cr is None and cp.omega_cr is None
    else:
        finite(cp.c_cr, cp.omega_cr)
        assert cp.omega_cr >= 0 and cp.mode
        not_negative_zero(cp.omega_cr)
    if cp.kind == "flutter":
        assert cp.c_cr * mech.s > 0 and cp.omega_cr > 0 and cp.band >= 1


@st.composite
def critical_calls(draw):
    good = {"gamma": OK_GAMMA, "u_e": OK_U_E, "beta": OK_BETA,
            "branches": st.sampled_from([None, 1, 3]), "method": st.sampled_from(solver.METHODS)}
    bad = {"gamma": GAMMA, "u_e": U_E, "beta": BETA, "branches": counts(MAX_BRANCHES),
           "method": st.one_of(st.text(max_size=8), WRONG_TYPE)}
    kwargs, name = one_replaced(draw, good, bad)
    # valid but costly replacements (a new beta, branch count or u_e range) stay cheap ones
    if name == "beta" and _finite_real(kwargs["beta"]) and BETA_MIN <= kwargs["beta"] < 1:
        kwargs["beta"] = solver.BETA_REF
    if name == "u_e" and _finite_real(kwargs["u_e"]) and 20 < kwargs["u_e"] <= U_E_MAX:
        kwargs["u_e"] = U_E_MAX
    if name == "branches" and _is_number(kwargs["branches"]) and 1 <= kwargs["branches"] <= MAX_BRANCHES:
        kwargs["branches"] = MAX_BRANCHES
    return draw(st.sampled_from(MECHS)), kwargs, name


@SOLVE
@given(critical_calls())
def test_critical_and_waveform(call):
    mech, kwargs, name = call
    cp, exc = attempt(solver.critical, mech, **kwargs)
    if exc is not None:
        names(exc, name, kwargs[name], numeric=name != "method")
        return
    _check_critical(cp, mech)
    if cp.kind == "flutter":
        wf, exc = attempt(solver.waveform_at, mech.law, cp.gamma, cp.u_e, complex(cp.omega_cr), cp.c_cr,
                          cp.beta, points=101)
        assert exc is None, exc
        _check_waveform(wf)


@pytest.mark.parametrize("bad", [None, "moment/slope/+", 3, {"case": 3}, solver.CASES])
def test_what_is_not_a_mechanism_or_law_is_named(bad):
    for fn, args, name in ((solver.critical, (bad, 0.5, 5.0), "mech"),
                           (solver.gain_loci, (bad, 0.5, 5.0, 1.0), "mech"),
                           (solver.critical, (solver.Law("moment", "slope"), 0.5, 5.0), "mech"),
                           (solver.eigenvalues, (bad, 0.5, 5.0, 1.0), "law"),
                           (solver.eigenvalues, (solver.CASES[3], 0.5, 5.0, 1.0), "law"),
                           (solver.waveform_at, (bad, 0.5, 5.0, 3.0, 1.0), "law"),
                           (solver.sweep, ([bad], [0.5], [5.0]), "mechanisms"),
                           (solver.sweep, (bad, [0.5], [5.0]), "mechanisms"),
                           (solver.run_sweep, ([bad], [0.5], [5.0]), "mechanisms")):
        _, exc = attempt(fn, *args)
        names(exc, name, numeric=False)


def test_tiny_beta_is_rejected_not_computed_in_round_off():
    """As beta -> 0 the coupling 2 i sqrt(beta) u_e omega vanishes: results would be round-off
    (this used to raise scipy's 'f(a) and f(b) must have different signs' or min() of nothing)."""
    for beta in (1e-300, 1e-30, 1e-20, 1e-12, np.nextafter(BETA_MIN, 0)):
        for mech, u_e in ((solver.CASES[3], 0.5), (solver.CASES[6], 40.0)):
            _, exc = attempt(solver.critical, mech, 0.85, u_e, beta)
            names(exc, "beta", beta)
    cp, exc = attempt(solver.critical, solver.CASES[3], 0.85, 0.1, BETA_MIN)
    assert exc is None and cp.kind == "flutter" and cp.success


@FAST
@given(st.sampled_from(LAWS), st.data())
def test_eigenvalues(law, data):
    good = {"gamma": OK_GAMMA, "u_e": st.one_of(st.just(0.0), OK_U_E), "c": st.floats(-50, 50),
            "beta": OK_BETA, "count": st.integers(1, 30), "n": st.sampled_from([24, 48])}
    bad = {"gamma": GAMMA, "u_e": U_E, "c": GAIN, "beta": BETA, "count": counts(30), "n": counts(400)}
    kwargs, name = one_replaced(data.draw, good, bad)
    if name == "n" and _is_number(kwargs["n"]) and 8 <= kwargs["n"] <= 400:
        kwargs["n"] = 8  # keep it cheap (8 is the smallest order accepted)
    ev, exc = attempt(solver.eigenvalues, law, **kwargs)
    if exc is not None:
        names(exc, "gain" if name == "c" else name, kwargs[name])
        return
    assert 0 < len(ev.omega) <= kwargs["count"] and len(ev.omega) == len(ev.collocation)
    assert np.isfinite(ev.omega).all() and np.isfinite(ev.collocation).all()
    assert (ev.omega.real >= -1e-6 * (1 + abs(ev.omega))).all()
    assert math.isfinite(ev.max_rel_change) and (ev.success or ev.message)


def _check_waveform(wf):
    assert isinstance(wf, solver.Waveform)
    finite(wf.k_bar, wf.psf, wf.thrust, wf.power, wf.residual, wf.c, wf.u_e, wf.beta)
    finite_or_none(wf.wave_speed, wf.eta, wf.eta_star)
    assert 0 <= wf.psf <= 1 and wf.residual >= 0 and wf.positive_thrust == (wf.thrust > 0)
    for a in (wf.u, wf.f, wf.df, wf.d2f, wf.phase, wf.dphase):
        assert np.isfinite(a).all()
    assert 0 < np.abs(wf.f).max() <= 1 + 1e-9  # max|f| = 1 at an eigenpair, with f(0) = 0 set exactly


OMEGA = st.one_of(anything(0.0, 100.0, 0.0, 1e-9, 1e5),
                  st.complex_numbers(allow_nan=True, allow_infinity=True),
                  st.builds(complex, numbers(-10.0, 10.0, 0.0, 1e-9), numbers(-2e5, 2e5, 0.0, 1e5)),
                  st.sampled_from([1e-9 + 0j, 1e5 + 0j, 1e6, 3 - 1e5j, 5e-324, 1e-310 + 5j, "3.9", "1+2j"]))


@FAST
@given(st.sampled_from(LAWS), st.data())
def test_waveform_at(law, data):
    good = {"gamma": OK_GAMMA, "u_e": st.one_of(st.just(0.0), OK_U_E),
            "omega": st.builds(complex, st.floats(0.01, 500), st.floats(-50, 50)),
            "c": st.floats(-50, 50), "beta": OK_BETA, "points": st.integers(2, 300)}
    bad = {"gamma": GAMMA, "u_e": U_E, "omega": OMEGA, "c": GAIN, "beta": BETA, "points": counts(100001)}
    kwargs, name = one_replaced(data.draw, good, bad)
    if name == "points" and _is_number(kwargs["points"]) and kwargs["points"] > 300:
        kwargs["points"] = 300
    wf, exc = attempt(solver.waveform_at, law, **kwargs)
    if exc is not None:
        names(exc, name, kwargs[name], numeric=name != "omega" or _finite_real(kwargs[name]))
        return
    _check_waveform(wf)
    assert len(wf.u) == kwargs["points"]


def _check_loci(loci, crossings, parameter):
    assert loci
    for lo in loci:
        assert lo.parameter == parameter and lo.mode and lo.end
        assert len(lo.values) == len(lo.omega) > 0
        assert np.isfinite(lo.values).all() and np.isfinite(lo.omega).all()
    for p, w, mode, sense in crossings:
        finite(p, w.real, w.imag)
        assert mode and sense in (-1, 1)


@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([solver.CASES[3], solver.CASES[6], solver.CASES[1]]), st.data())
def test_gain_loci(mech, data):
    good = {"gamma": OK_GAMMA, "u_e": st.floats(0.5, 15.0), "c_end": st.floats(-10, 10),
            "beta": st.just(solver.BETA_REF), "branches": st.sampled_from([2, 3])}
    bad = {"gamma": GAMMA, "u_e": U_E, "c_end": GAIN, "beta": BETA, "branches": counts(MAX_BRANCHES)}
    kwargs, name = one_replaced(data.draw, good, bad)
    v = kwargs[name]
    if _finite_real(v):  # valid but costly values (long loci, a new beta or branch count): cheap ones
        if name == "c_end":
            kwargs[name] = float(np.clip(v, -1e3, 1e3))
        elif name == "u_e" and 20 < v <= U_E_MAX:
            kwargs[name] = 20.0
        elif name == "beta" and BETA_MIN <= v < 1:
            kwargs[name] = solver.BETA_REF
        elif name == "branches" and _is_number(v) and 1 <= v <= MAX_BRANCHES:
            kwargs[name] = 2
    res, exc = attempt(solver.gain_loci, mech, **kwargs)
    if exc is not None:
        names(exc, name, kwargs[name])
        return
    _check_loci(*res, "c")


@FAST
@given(st.one_of(st.sampled_from(["pinned", "cantilever"]), WRONG_TYPE),
       anything(0.0, 40.0, 0.0, 20.0, 40.0), BETA, counts(MAX_BRANCHES))
def test_flow_loci_bad_input(bc, u_e_max, beta, branches):
    """Only rejected inputs (a new u_e range or beta would trace the c = 0 loci again)."""
    ok = dict(bc="pinned", u_e_max=20.0, beta=solver.BETA_REF, branches=None)
    for name, value in (("bc", bc), ("u_e_max", u_e_max), ("beta", beta), ("branches", branches)):
        if (name, value) in (("bc", "cantilever"), ("bc", "pinned")) or \
                (name == "u_e_max" and _finite_real(value) and 0 < value <= 40) or \
                (name == "beta" and _finite_real(value) and BETA_MIN <= value < 1) or \
                (name == "branches" and (value is None or _is_number(value) and 1 <= value <= MAX_BRANCHES)):
            continue
        _, exc = attempt(solver.flow_loci, **{**ok, name: value})
        names(exc, name, value, numeric=name != "bc")


def test_flow_loci_valid():
    for bc in ("pinned", "cantilever"):
        res, exc = attempt(solver.flow_loci, bc, 20.0)
        assert exc is None
        _check_loci(*res, "u_e")


SI = {"length": (0.2, (1e-3, 10.0)), "width": (0.02, (1e-3, 1.0)), "thickness": (1e-3, (1e-5, 0.1)),
      "youngs_modulus": (2e9, (1e6, 1e12)), "beam_density": (1200.0, (10.0, 2e4)),
      "fluid_density": (1000.0, (0.1, 2e4)), "flow_speed": (1.0, (0.0, 100.0))}


@FAST
@given(st.data())
def test_dimensional(data):
    good = {k: st.floats(*r) for k, (_, r) in SI.items()}
    bad = {k: anything(r[0], r[1], 0.0, 1e-300, 1e300) for k, (_, r) in SI.items()}
    kwargs, name = one_replaced(data.draw, good, bad)
    d, exc = attempt(solver.dimensional, **kwargs)
    if exc is not None:
        names(exc, name, kwargs[name])
        return
    finite(d.length, d.EI, d.m_b, d.m_e, d.beta, d.u_e, d.time_scale)
    assert d.EI > 0 and d.m_b > 0 and d.m_e > 0 and 0 < d.beta < 1 and d.u_e >= 0 and d.time_scale > 0
    omega = data.draw(anything(0.0, 100.0, 0.0))
    f, exc = attempt(d.frequency_hz, omega)
    if exc is None:
        finite(f)
    else:
        names(exc, "omega", numeric=False)
    law = data.draw(st.sampled_from(LAWS))
    g, exc = attempt(d.gain, law, omega)
    if exc is None:
        finite(g[0])
        assert g[1]
    else:
        names(exc, "c", numeric=False)


@st.composite
def sweep_calls(draw):
    grid = lambda s: st.lists(s, min_size=1, max_size=2)
    good = {"gamma": grid(st.floats(0.2, 1.0)), "u_e": grid(st.floats(0.5, 15.0)),
            "beta": st.just(solver.BETA_REF), "branches": st.sampled_from([2, 3])}
    bad = {"gamma": st.one_of(grid(GAMMA), GAMMA, st.just([]), st.just(np.zeros((1, 2)) + 0.5)),
           "u_e": st.one_of(grid(U_E), U_E, st.just([]), st.just([5.0, 0.0])),
           "beta": BETA, "branches": counts(MAX_BRANCHES)}
    kwargs, name = one_replaced(draw, good, bad)
    if name in ("beta", "branches"):  # a valid new beta or branch count: the cheap one instead
        v = kwargs[name]
        if (name == "beta" and _finite_real(v) and BETA_MIN <= v < 1) or \
                (name == "branches" and _is_number(v) and 1 <= v <= MAX_BRANCHES):
            kwargs[name] = solver.BETA_REF if name == "beta" else 2
    mechs = draw(st.lists(st.sampled_from(MECHS), min_size=1, max_size=2, unique=True))
    return mechs, kwargs, name


def _scalar(v) -> bool:
    return not isinstance(v, (list, tuple, np.ndarray))


def _valid_grid(v, check):
    try:
        vals = [check(x) for x in np.atleast_1d(np.asarray(v, dtype=object))]
    except ValueError:
        return False
    return bool(vals) and 0.0 not in vals


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(sweep_calls())
def test_sweep(call):
    from solver._laws import check_gamma, check_u_e
    mechs, kwargs, name = call
    if name in ("gamma", "u_e"):  # a valid replacement grid is at most 2 x 2
        v = kwargs[name]
        if _valid_grid(v, check_gamma if name == "gamma" else check_u_e):
            kwargs[name] = [float(x) for x in np.atleast_1d(v)][:2]
            if name == "u_e" and any(u > 20 for u in kwargs[name]):
                kwargs[name] = [min(u, 20.0) for u in kwargs[name]]
    res, exc = attempt(solver.sweep, mechs, **kwargs)
    if exc is not None:
        names(exc, name, kwargs[name] if _scalar(kwargs[name]) else None)
        return
    assert sorted(res) == sorted(m.key for m in mechs)
    for r in res.values():
        shape = (len(r.gamma), len(r.u_e))
        assert r.c_cr.shape == r.omega_cr.shape == r.kind.shape == shape
        solved = np.isin(r.kind, ("flutter", "divergence", "unstable_without_feedback"))
        assert np.isfinite(r.c_cr[solved]).all() and (r.omega_cr[solved] >= 0).all()
        assert not np.signbit(r.omega_cr[solved]).any()  # no -0.0
        assert np.isnan(r.c_cr[~solved]).all()  # undefined is NaN, and says so in kind
        assert set(r.kind.ravel()) <= {"flutter", "divergence", "unstable_without_feedback", "none",
                                        "failed"}
        fl = r.kind == "flutter"
        assert np.isfinite(r.k_bar[fl]).all() and np.isfinite(r.psf[fl]).all()
        assert (r.band[fl] >= 1).all()


@settings(max_examples=40, deadline=2000)
@given(st.data())
def test_run_sweep_rejects_bad_input_before_any_work(data):
    bad = {"gamma": st.one_of(st.just([]), st.lists(GAMMA, min_size=1, max_size=2)),
           "u_e": st.one_of(st.just([]), st.just([0.0]), st.lists(U_E, min_size=1, max_size=2)),
           "beta": BETA, "branches": counts(MAX_BRANCHES), "workers": counts(1024)}
    name = data.draw(st.sampled_from(sorted(bad)))
    value = data.draw(bad[name])
    kwargs = dict(gamma=[0.5], u_e=[5.0], beta=solver.BETA_REF, branches=2, workers=1, use_cache=False)
    kwargs[name] = value
    from solver._laws import check_beta, check_gamma, check_u_e, check_count
    valid = {"gamma": lambda v: _valid_grid(v, check_gamma), "u_e": lambda v: _valid_grid(v, check_u_e),
             "beta": lambda v: _ok(check_beta, v),
             "branches": lambda v: v is None or _ok(lambda x: check_count(x, "b", 1, MAX_BRANCHES), v),
             "workers": lambda v: v is None or _ok(lambda x: check_count(x, "w", 1, 1024), v)}[name](value)
    assume(not valid)
    with time_limit(10):
        _, exc = attempt(solver.run_sweep, [solver.CASES[3]], **kwargs)
    names(exc, name, value if _scalar(value) else None)


def _ok(check, v) -> bool:
    try:
        check(v)
    except ValueError:
        return False
    return True


@FAST
@given(st.one_of(st.text(max_size=6), WRONG_TYPE), st.one_of(st.text(max_size=8), WRONG_TYPE))
def test_write_sweep_format_and_load_atlas_folder(fmt, folder):
    with tempfile.TemporaryDirectory() as tmp:
        if fmt not in ("npz", "csv", "json"):
            _, exc = attempt(solver.write_sweep, _tiny_result(), Path(tmp) / "out", fmt)
            names(exc, "format", numeric=False)
        with time_limit():
            try:
                solver.load_atlas(Path(tmp) / folder if isinstance(folder, str) else folder)
            except solver.AtlasError as exc:
                assert "atlas" in str(exc) and tmp not in str(exc)  # no absolute path in the message
            except TypeError as exc:
                names(exc, "folder", numeric=False)
            else:
                pytest.fail(f"{folder!r} loaded as an atlas")


_TINY = {}


def _tiny_result():
    if not _TINY:
        _TINY.update(solver.sweep([solver.CASES[3]], [0.5], [5.0], branches=2))
    return _TINY
