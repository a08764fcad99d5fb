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
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st

import solver
from support import HANG
from solver.__main__ import main as cli_main
from solver._laws import BETA_MIN, C_MAX_ABS, MAX_BRANCHES, U_E_MAX, U_E_MIN

#: FUZZ_SCALE=10 runs ten times as many examples (a deeper search than the default, quick one)
SCALE = float(os.environ.get("FUZZ_SCALE", "1"))


def n(examples: int) -> int:
    return max(1, int(examples * SCALE))


#: deadlines flag slow examples (generous: a shared machine); the alarm of time_limit() real hangs
FAST = settings(max_examples=n(200), deadline=20000, suppress_health_check=[HealthCheck.too_slow])
SOLVE = settings(max_examples=n(40), deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
    assert name is not None, f"valid input rejected: {msg}"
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
    """(kwargs, name): good values with the named one replaced by a hostile one (a third: name None,
    all good)."""
    kwargs = {k: draw(s) for k, s in good.items()}
    if draw(st.integers(0, 2)) == 0:
        return kwargs, None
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
        names(exc, name, kwargs.get(name), numeric=name != "method")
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
        names(exc, "gain" if name == "c" else name, kwargs.get(name))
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
        names(exc, name, kwargs.get(name), numeric=name != "omega" or _finite_real(kwargs.get(name)))
        return
    _check_waveform(wf)
    assert len(wf.u) == kwargs["points"]


def _check_loci(loci, crossings, parameter):
    assert loci
    for lo in loci:
        assert lo.parameter == parameter and lo.mode and lo.end
        assert len(lo.values) == len(lo.omega) > 0
        assert np.isfinite(lo.values).all() and np.isfinite(lo.omega).all()
    for x in crossings:
        finite(x.value, x.omega.real, x.omega.imag)
        assert x.mode and x.sense in (-1, 1)


@settings(max_examples=n(30), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.sampled_from([solver.CASES[3], solver.CASES[6], solver.CASES[1]]), st.data())
def test_gain_loci(mech, data):
    good = {"gamma": OK_GAMMA, "u_e": st.floats(0.5, 15.0), "c_end": st.floats(-10, 10),
            "beta": st.just(solver.BETA_REF), "branches": st.sampled_from([2, 3])}
    bad = {"gamma": GAMMA, "u_e": U_E, "c_end": GAIN, "beta": BETA, "branches": counts(MAX_BRANCHES)}
    kwargs, name = one_replaced(data.draw, good, bad)
    v = kwargs.get(name)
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
        names(exc, name, kwargs.get(name))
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
        names(exc, name, kwargs.get(name))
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
        v = kwargs.get(name)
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


@settings(max_examples=n(15), deadline=None, suppress_health_check=[HealthCheck.too_slow])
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
        names(exc, name, kwargs.get(name) if _scalar(kwargs.get(name)) else None)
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


@settings(max_examples=n(40), deadline=20000)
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


# --- 2. the command line -----------------------------------------------------------------------

BAD_TEXT = st.sampled_from(["nan", "NaN", "-nan", "inf", "-inf", "Infinity", "1e309", "-1e309", "-0", "0",
                            "", " ", "abc", "1,5", "0x10", "1e-400", "\u221e", "None", "[1]", "1_0", "--",
                            "-", "\u00e9", "0.5.5", "1e", "\t", "99", "-5", "1e300", "-1e300", "5e-324",
                            "1e-9", "\x00", "'", "1:2:3", "moment", "+"])
HOSTILE_TEXT = st.one_of(BAD_TEXT, BAD_TEXT, st.text(max_size=6))
SELECTORS = {"--case": st.sampled_from("123456"), "--actuation": st.sampled_from(solver.ACTUATIONS),
             "--sensing": st.sampled_from(solver.SENSINGS), "--sign": st.sampled_from(solver.SIGNS)}
_F = lambda lo, hi: st.floats(lo, hi).map(repr)
_I = lambda lo, hi: st.integers(lo, hi).map(str)
_POINT = {"--gamma": _F(0.05, 1.0), "--ue": st.one_of(_F(0.5, 19.5), st.just("20")),
          "--beta": st.sampled_from(["0.9822", "0.5"])}
#: command: (selectors, required options, {option: valid values}); cheap valid values only
CLI = {"critical": (tuple(SELECTORS), ("--gamma", "--ue"),
                    {**_POINT, "--branches": st.sampled_from(["1", "3"]),
                     "--method": st.sampled_from(solver.METHODS)}),
       "eigs": (("--case", "--actuation", "--sensing"), ("--gamma", "--ue", "--gain"),
                {**_POINT, "--ue": st.one_of(_POINT["--ue"], st.just("0")), "--gain": _F(-50, 50),
                 "--count": _I(1, 30)}),
       "natural": ((), ("--bc",), {"--bc": st.sampled_from(["pinned", "cantilever"]), "--count": _I(1, 40)}),
       "flow-limit": ((), ("--bc",), {"--bc": st.sampled_from(["pinned", "cantilever"]),
                                      "--beta": st.sampled_from(["0.9822", "0.5"])}),
       "loci": (tuple(SELECTORS), (), {"--over": st.sampled_from(["c", "u_e"]), **_POINT,
                                       "--ue": _F(0.5, 15.0), "--to": _F(-5, 5),
                                       "--bc": st.sampled_from(["pinned", "cantilever"]),
                                       "--ue-max": st.just("20"), "--beta": st.just("0.9822")})}
CLI["waveform"] = CLI["critical"]
#: names an error message may use for an option
ALIASES = {"--ue": ("--ue", "u_e"), "--to": ("--to", "c_end"), "--ue-max": ("--ue-max", "u_e_max"),
           "--gain": ("--gain", "gain"), "--all": ("--all", "--case"), "command": ("command",)}
KIND_NAMES = {"flutter", "divergence", "unstable_without_feedback", "none"}


def _aliases(opt):
    return ALIASES.get(opt, (opt, opt.lstrip("-").replace("-", "_")))


def _put(draw, argv, opt, value):
    if draw(st.booleans()) or value.startswith("-"):
        argv.append(f"{opt}={value}")
    else:
        argv += [opt, value]


@st.composite
def cli_argv(draw, command):
    """(argv, culprits): valid, hostile or missing values; culprits are the options to blame."""
    selectors, required, options = CLI[command]
    groups, culprits = [], set()
    valid = draw(st.booleans())  # half the command lines are valid throughout
    if selectors:
        mode = draw(st.sampled_from(["case", "full"] if valid else ["case", "full", "any"]))
        chosen = (["--case"] if mode == "case" else [s for s in selectors if s != "--case"] if mode == "full"
                  else draw(st.lists(st.sampled_from(selectors), unique=True)))
        if set(chosen) not in ({"--case"}, set(selectors) - {"--case"}):
            culprits |= set(selectors)
        for opt in chosen:
            bad = not valid and draw(st.integers(0, 4)) == 0
            culprits |= {opt} if bad else set()
            groups.append((opt, draw(HOSTILE_TEXT if bad else SELECTORS[opt])))
    for opt, good in options.items():
        r = draw(st.integers(0, 9))
        if r < 6 or valid and (r < 8 or opt in required):
            groups.append((opt, draw(good)))
        elif r < 8:
            groups.append((opt, draw(HOSTILE_TEXT)))
            culprits.add(opt)
        elif opt in required:
            culprits.add(opt)
    if command == "loci":  # which options matter depends on --over
        over = dict(groups).get("--over", "c")
        need = ("--bc",) if over == "u_e" else ("--gamma", "--ue")
        culprits |= {o for o in need if o not in dict(groups)}
    argv = [command]
    for opt, value in draw(st.permutations(groups)):
        _put(draw, argv, opt, value)
    if not valid and draw(st.integers(0, 4)) == 0:
        stray = draw(st.sampled_from(["--bogus", "extra", "-x"]))
        argv.append(stray)
        culprits.add(stray)
    if draw(st.booleans()):
        argv.append("--json")
    return argv, culprits


def run_cli(argv, capsys):
    """(exit code, stdout, stderr) of solver.__main__.main, in process, under the time limit."""
    capsys.readouterr()
    with time_limit():
        try:
            code = cli_main(list(argv))
        except SystemExit as exc:
            code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


def _strict_json(text):
    def refuse(token):
        raise AssertionError(f"non-finite number {token} in the JSON output")
    return json.loads(text, parse_constant=refuse)


def _named(err, culprits) -> bool:
    return any(re.search(rf"(?<![\w-]){re.escape(a)}(?![\w])", err) for c in culprits for a in _aliases(c))


def check_exit(argv, culprits, code, out, err):
    """The CLI contract: 0 with clean output, 2 naming the culprit in one line, or 1 in one line."""
    assert "Traceback" not in out + err, err
    if code == 0:
        assert out.endswith("\n") and out.strip()
        if "--json" in argv:
            assert out.count("\n") == 1
            return _strict_json(out)
        assert not re.search(r"(?i)\b(nan|inf|infinity)\b", out), out
        return None
    assert code in (1, 2), (code, err)
    assert err.count("\n") == 1 and err.endswith("\n") and err.startswith("error: "), repr(err)
    assert not out, out
    if code == 2:
        assert culprits, f"valid input {argv} rejected: {err}"
        assert _named(err, culprits), f"{err!r} names none of {sorted(culprits)}"
    return None


def _check_cli_json(command, d):
    if command in ("critical", "waveform"):
        finite(d["gamma"], d["u_e"], d["beta"])
        assert d["kind"] in KIND_NAMES and (d["success"] or d["message"])
        if d["kind"] != "none":
            finite(d["c_cr"], d["omega_cr"])
            not_negative_zero(d["omega_cr"])
    elif command == "eigs":
        assert d["omega"] and all(None not in w for w in d["omega"]) and (d["success"] or d["message"])
    elif command == "natural":
        assert d["omega"] and None not in d["omega"]
    elif command == "flow-limit":
        finite(d["beta"], d["u_e_cr"], d["omega_cr"])
    elif command == "loci":
        assert d["loci"] and all(lo[d["parameter"]] and None not in sum(lo["omega"], []) for lo in d["loci"])


CLI_SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture,
                                                          HealthCheck.too_slow])


@pytest.mark.parametrize("command, examples", [("critical", 20), ("waveform", 12), ("eigs", 60),
                                               ("natural", 60), ("flow-limit", 25), ("loci", 12)])
def test_cli_subcommands(command, examples, capsys):
    @settings(max_examples=n(examples), **CLI_SETTINGS)
    @given(cli_argv(command))
    def run(call):
        argv, culprits = call
        code, out, err = run_cli(argv, capsys)
        event(f"exit {code}")
        d = check_exit(argv, culprits, code, out, err)
        if d is not None:
            _check_cli_json(command, d)
    run()


@st.composite
def sure_bad(draw, command, folder):
    """argv of a slow subcommand with at least one invalid value that is found before any work."""
    tmp = str(folder)
    if command == "reproduce":
        groups = {"--out": tmp}
        if draw(st.booleans()):
            groups["--beta"] = draw(HOSTILE_TEXT)
        bad = draw(st.sampled_from(["--beta", "--workers", "--out", "--bogus", "--quick"]))
        if bad == "--beta":
            groups["--beta"] = draw(st.sampled_from(["0", "1", "-0.5", "1.5", "nan", "inf", "1e309", "x", ""]))
        elif bad == "--workers":
            groups["--workers"] = draw(st.sampled_from(["x", "1.5", "", "one"]))
        elif bad == "--out":
            del groups["--out"]
        elif bad == "--quick":
            groups["--quick"] = "yes"
        else:
            groups["--bogus"] = "1"
        flags = draw(st.lists(st.sampled_from(["--quick", "--recompute", "--json"]), unique=True))
        argv = [command] + [f"{k}={v}" for k, v in groups.items()] + [f for f in flags if f not in groups]
        return argv, {bad, "--json"} | ({"--beta"} if "--beta" in groups else set())
    if command == "atlas":
        groups = {"--out": str(Path(tmp) / "atlas"), "--beta": "0.9822", "--workers": "1"}
        if draw(st.booleans()):
            groups["--scheduler"] = draw(st.text(max_size=8))
        bad = draw(st.sampled_from(["--beta", "--workers"]))
        groups[bad] = draw(st.sampled_from(
            ["0", "1", "-0.5", "1.5", "nan", "inf", "x", "", "1e-9"] if bad == "--beta"
            else ["0", "-2", "2000", "x", "1.5", ""]))
        return [command] + [f"{k}={v}" for k, v in groups.items()] + draw(st.sampled_from([[], ["--json"]])), \
            {bad}
    # sweep
    groups = {"--case": "3", "--gamma": "0.5:0.5:1", "--ue": "5:5:1", "--beta": "0.9822", "--branches": "2",
              "--out": str(Path(tmp) / "s.npz"), "--format": draw(st.sampled_from(["npz", "csv", "json"])),
              "--workers": "1"}
    hostile = draw(st.lists(st.sampled_from(sorted(groups)), max_size=3, unique=True))
    for opt in hostile:
        groups[opt] = draw(HOSTILE_TEXT)  # maybe bad, maybe not
    bad = draw(st.sampled_from(["--gamma", "--ue", "--beta", "--branches", "--workers", "--out", "--case",
                                "--all", "missing"]))
    grids = {"--gamma": ["", "0.1:0.9", "a:b:c", "0:1:3", "0.1:0.9:0", "0.1:0.9:100001", "nan:1:2", "0.1:2:2",
                         "-1:1:2", "0.1:0.9:2.5", "1e309:1:2", "1:1:1:1", "0.5:0.5:-1", "0.5:0.5:1e9"],
             "--ue": ["", "0.1:9", "a:b:c", "0:5:3", "0.1:9:0", "0.1:9:100001", "nan:1:2", "0.1:41:2", "-1:1:2",
                      "0.1:9:2.5", "1e309:1:2", "1:1:1:1", "5:5:-1", "1e-7:1:2", "5:inf:2"]}
    culprits = {bad}
    if bad in grids:
        groups[bad] = draw(st.sampled_from(grids[bad]))
    elif bad == "--beta":
        groups[bad] = draw(st.sampled_from(["0", "1", "-0.5", "1.5", "nan", "inf", "x", "", "1e-9"]))
    elif bad == "--branches":
        groups[bad] = draw(st.sampled_from(["0", "-1", "15", "x", "1.5", ""]))
    elif bad == "--workers":
        groups[bad] = draw(st.sampled_from(["0", "-2", "2000", "x", ""]))
    elif bad == "--out":
        groups[bad] = draw(st.sampled_from([str(Path(tmp) / "missing" / "s.npz"), tmp, ""]))
    elif bad == "--case":
        groups["--sign"] = "+"
        culprits = {"--case", "--sign"}
    elif bad == "--all":
        groups["--all"] = None
    else:
        missing = draw(st.sampled_from(["--gamma", "--ue", "--out"]))
        del groups[missing]
        culprits = {missing}
    argv = [command] + [k if v is None else f"{k}={v}" for k, v in groups.items()]
    return argv + draw(st.sampled_from([[], ["--json"]])), culprits | set(hostile)


@pytest.mark.parametrize("command, examples", [("sweep", 25), ("atlas", 10), ("reproduce", 10)])
def test_cli_slow_subcommands_reject_bad_input_at_once(command, examples, capsys, tmp_path_factory):
    folder = tmp_path_factory.mktemp(f"cli-{command}")

    @settings(max_examples=n(examples), **CLI_SETTINGS)
    @given(sure_bad(command, folder))
    def run(call):
        argv, culprits = call
        before = sorted(folder.rglob("*"))
        with time_limit(20):  # bad input is found before any computation starts
            code, out, err = run_cli(argv, capsys)
        assert code == 2, (argv, code, err)
        check_exit(argv, culprits, code, out, err)
        assert sorted(folder.rglob("*")) == before  # nothing written
    run()


#: a silicone strip in water (tests/test_dimensional.py): u_e = 0.307, beta = 0.935
BEAM = {"--length": "0.2", "--width": "0.02", "--thickness": "0.001", "--youngs-modulus": "2e6",
        "--beam-density": "1100", "--fluid-density": "1000", "--flow-speed": "0.1"}
_NOT_POSITIVE = ["0", "-1", "nan", "inf", "-inf", "", "x", "1e309", "1,5", "--"]
#: values that are wrong whatever else the command line says: (option, values)
DESIGN_BAD = {"--ue": ["0", "-1", "41", "nan", "inf", "", "x", "1e309", "1e-300"],
              "--beta": ["0", "1", "1.5", "nan", "", "1e-9", "x"], "--top": ["0", "13", "-1", "1.5", "x", ""],
              "--objective": ["x", "", "ETA", "eta te"],
              "--mechanisms": ["7", "0", ",", "", "1/2/3", "x/y/z", "moment/slope", "\u0661", "1,,3", "3;6"]}
DIMENSIONAL_BAD = {**{k: _NOT_POSITIVE for k in BEAM if k != "--flow-speed"},
                   "--flow-speed": ["-1", "nan", "inf", "", "x", "1e309"],
                   "--gamma": ["0", "2", "-0.5", "nan", "", "x"], "--case": ["0", "7", "x", ""]}


@st.composite
def design_or_dimensional(draw, command):
    """(argv, culprits, sure): a valid command line of `design` or `dimensional` with up to two
    options replaced by a value that is wrong whatever the rest says (sure) and maybe one by any
    hostile text; culprits: the options an error may name."""
    if command == "design":
        groups = {"--ue": draw(st.sampled_from(["2", "5"])), "--objective": draw(st.sampled_from(solver.OBJECTIVES)),
                  "--mechanisms": draw(st.sampled_from(["all", "3", "1,6", "angle/slope/+", "3,moment/slope/+"])),
                  "--top": str(draw(st.integers(1, 12))), "--beta": "0.9822"}
        bad_values = DESIGN_BAD
    else:
        groups = dict(BEAM)
        if draw(st.booleans()):  # with a mechanism and gamma: the critical point in SI units too
            groups["--gamma"] = draw(st.sampled_from(["0.5", "0.85", "1"]))
            if draw(st.booleans()):
                groups["--case"] = draw(st.sampled_from("123456"))
            else:
                groups.update({"--actuation": draw(st.sampled_from(solver.ACTUATIONS)),
                               "--sensing": draw(st.sampled_from(solver.SENSINGS)),
                               "--sign": draw(st.sampled_from(solver.SIGNS))})
        bad_values = DIMENSIONAL_BAD
    sure = draw(st.lists(st.sampled_from(sorted(bad_values)), max_size=2, unique=True))
    for opt in sure:
        groups[opt] = draw(st.sampled_from(bad_values[opt]))
    culprits = set(sure)
    if draw(st.integers(0, 3)) == 0:
        opt = draw(st.sampled_from(sorted(groups)))
        groups[opt] = draw(HOSTILE_TEXT)
        culprits.add(opt)
    if command == "dimensional" and culprits & {"--gamma", "--case", "--actuation", "--sensing", "--sign"}:
        culprits |= {"--gamma", "--case", "--actuation", "--sensing", "--sign"}  # which one is missing
    if draw(st.integers(0, 5)) == 0:  # a required option left out
        opt = draw(st.sampled_from(["--ue"] if command == "design" else sorted(BEAM)))
        groups.pop(opt, None)
        sure.append(opt)
        culprits.add(opt)
    argv = [command]
    for opt, value in draw(st.permutations(list(groups.items()))):
        _put(draw, argv, opt, value)
    return argv + draw(st.sampled_from([[], ["--json"]])), culprits, bool(sure)


@pytest.mark.parametrize("command, examples", [("design", 25), ("dimensional", 40)])
def test_cli_design_and_dimensional(command, examples, capsys):
    """Bad input to design and dimensional: one line naming the option (or the quantity it gives)
    and its range, exit 2, never a traceback; valid lines give clean output."""
    @settings(max_examples=n(examples), **CLI_SETTINGS)
    @given(design_or_dimensional(command))
    def run(call):
        argv, culprits, sure = call
        code, out, err = run_cli(argv, capsys)
        event(f"exit {code}")
        if sure:
            assert code == 2, (argv, code, out[-300:], err)
        d = check_exit(argv, culprits, code, out, err)
        if d is not None and command == "design":
            assert d["candidates"] and all(c["objective_value"] is not None for c in d["candidates"])
        elif d is not None:
            finite(d["EI"], d["m_b"], d["m_e"], d["beta"], d["u_e"], d["time_scale"])
    run()


@pytest.mark.parametrize("argv, names", [
    # quantities the flags give together: named by the flags, with the range of what they give
    (["--flow-speed=100", "--case=3", "--gamma=0.5"], ["--flow-speed", "u_e = 307.4", "[1e-06, 40]"]),
    (["--flow-speed=0", "--case=3", "--gamma=0.5"], ["--flow-speed", "u_e = 0", "[1e-06, 40]"]),
    (["--fluid-density=1e-300", "--case=3", "--gamma=0.5"], ["--fluid-density", "beta = 1.432e-302", "[1e-06, 1)"]),
    (["--case=3"], ["--gamma"]), (["--gamma=0.5"], ["--case"]),
    (["--case=3", "--sign=+", "--gamma=0.5"], ["--case", "--actuation/--sensing/--sign"]),
])
def test_cli_dimensional_derived_values_are_named(argv, names, capsys):
    given = {a.split("=")[0] for a in argv}
    full = ["dimensional"] + [f"{k}={v}" for k, v in BEAM.items() if k not in given] + argv
    code, out, err = run_cli(full, capsys)
    assert code == 2 and not out and err.count("\n") == 1 and "Traceback" not in err, (code, err)
    for name in names:
        assert name in err, err


def test_cli_design_names_the_mechanisms_option(capsys):
    for item, why in (("7", "case must be an integer in 1..6"), ("1/2/3", "actuation must be one of"),
                      ("\u0661", "comma list of case numbers")):  # a non-ASCII digit is no case number
        code, out, err = run_cli(["design", "--ue", "5", "--mechanisms", item], capsys)
        assert code == 2 and err.startswith("error: --mechanisms") and why in err and err.count("\n") == 1, err


def test_cli_reproduce_with_a_beta_the_solver_refuses(capsys, tmp_path):
    """beta < BETA_MIN is refused in one line, exit 2, before any work (it used to end the study in a
    traceback)."""
    argv = ["reproduce", "--out", str(tmp_path), "--quick", "--beta", repr(BETA_MIN / 10)]
    code, out, err = run_cli(argv, capsys)
    assert code == 2, (code, err[-500:])
    check_exit(argv, {"--beta"}, code, out, err)


def test_cli_sweep_valid_tiny(capsys, tmp_path):
    out = tmp_path / "s.json"
    argv = ["sweep", "--case", "3", "--gamma", "0.5:0.6:2", "--ue", "5:5:1", "--branches", "2", "--workers", "1",
            "--out", str(out), "--format", "json", "--json"]
    code, stdout, err = run_cli(argv, capsys)
    d = check_exit(argv, set(), code, stdout, err)
    assert d["points"] == 2 and d["mechanisms"] == ["moment/slope/+"]
    _strict_json(out.read_text())


@settings(max_examples=n(60), **CLI_SETTINGS)
@given(st.lists(st.one_of(HOSTILE_TEXT, st.sampled_from(["critical", "--json", "--case", "3", "sweep",
                                                         "reproduce ", "Critical", "--gamma"])), max_size=4))
def test_cli_garbage_command_lines(capsys, argv):
    assume(argv[:1] != ["reproduce"] and not any(a.startswith("-h") or a.startswith("--h") for a in argv))
    code, out, err = run_cli(argv, capsys)
    assert "Traceback" not in out + err
    if code == 0:  # only a complete, valid command line
        assert argv and argv[0] in CLI and out.strip()
        return
    assert code in (1, 2) and err.count("\n") == 1 and err.startswith("error: "), (argv, code, err)


# --- 3. the HTTP surface -----------------------------------------------------------------------

def _callback(dep: dict) -> SimpleNamespace:
    out = dep["output"]
    parts = out[2:-2].split("...") if out.startswith("..") else [out]
    outputs = [dict(zip(("id", "property"), p.split("@")[0].rsplit(".", 1))) for p in parts]
    return SimpleNamespace(output=out, outputs=outputs, multi=out.startswith(".."), inputs=dep["inputs"],
                           state=dep["state"], background=bool(dep.get("background")),
                           clientside=bool(dep.get("clientside_function")),
                           name=" ".join(f"{i['id']}.{i['property']}" for i in dep["inputs"]))


def _reap_jobs(timeout=HANG) -> int:
    """Wait for the processes of background callbacks started by the tests; how many still run."""
    import time
    import multiprocess
    end = time.monotonic() + timeout
    while multiprocess.active_children() and time.monotonic() < end:
        time.sleep(0.1)
    return len(multiprocess.active_children())


class Site(SimpleNamespace):
    def __init__(self, client, callbacks, forbidden):
        super().__init__(client=client, callbacks=callbacks, forbidden=forbidden)

    def __repr__(self):  # short in hypothesis' reports
        return f"<site: {len(self.callbacks)} callbacks>"


@pytest.fixture(scope="module")
def site(tiny_atlas, tmp_path_factory):
    """The Dash app on the tiny atlas with a private cache, its test client and its callbacks."""
    from app.data import Data
    from app.server import create_app
    from app.query import DEFAULT
    cache = tmp_path_factory.mktemp("fuzz-app-cache")
    data = Data(tiny_atlas, cache)
    app = create_app(data, warm=False)
    # the loci of the default point and the loci in u_e in the memo: the inspector, the Argand
    # diagrams and the flow pick then draw real data for the (hostile) selections below
    data.compute_point(DEFAULT.point)
    data.compute_flow(solver.BETA_REF)
    client = app.server.test_client()
    deps = client.get("/_dash-dependencies").get_json()
    home = os.path.expanduser("~")
    forbidden = {str(Path(__file__).resolve().parents[1]), str(tiny_atlas), str(cache), sys.prefix,
                 "site-packages", tempfile.gettempdir().rstrip(os.sep) + os.sep}
    forbidden |= {home + os.sep} if len(home) > 1 else set()
    yield Site(client, [_callback(d) for d in deps], forbidden)
    _reap_jobs()


def test_a_second_app_has_the_callbacks(tiny_atlas, tmp_path):
    from app.data import Data
    from app.server import create_app
    """Each app registers its own callbacks (no process-wide registry): a second app in the same
    process serves them all, and answers them from its own data."""
    first = create_app(Data(tiny_atlas, tmp_path / "a"), warm=False).server.test_client()
    second_app = create_app(Data(tiny_atlas, tmp_path / "b"), warm=False)
    second = second_app.server.test_client()
    deps = first.get("/_dash-dependencies").get_json()
    assert len(deps) >= 5
    assert second.get("/_dash-dependencies").get_json() == deps
    sync = next(d for d in deps if d["inputs"] == [{"id": "control-change", "property": "data"}])
    outs = [{"id": o.rsplit("@", 1)[0].rsplit(".", 1)[0], "property": o.rsplit("@", 1)[0].rsplit(".", 1)[1]}
            for o in sync["output"][2:-2].split("...")]
    values = {"control-change": {"url": "?case=6&gamma=0.72&u_e=13"}}
    body = {"output": sync["output"], "outputs": outs,
            "inputs": [{**i, "value": values.get(i["id"])} for i in sync["inputs"]],
            "state": [{**x, "value": None} for x in sync["state"]], "changedPropIds": ["control-change.data"]}
    r = second.post("/_dash-update-component", json=body)
    assert r.status_code == 200
    assert r.get_json()["response"]["selection"]["data"]["sensing"] == "displacement"
    assert second_app.ctx.data.cache_dir == tmp_path / "b"


def clean(resp, site, redirect=False):
    """A 2xx or 4xx (or a redirect) whose body holds no traceback and no path of this machine."""
    ok = (200, 300) + ((300, 400) if redirect else ()) + (400, 500)
    assert any(lo <= resp.status_code < hi for lo, hi in zip(ok[::2], ok[1::2])), (resp.status_code,
                                                                                    resp.get_data()[:300])
    body = resp.get_data().decode("utf-8", "replace")
    assert "Traceback" not in body and not re.search(r'File "[/\\]', body), body[:500]
    for p in site.forbidden:
        assert p not in body, f"{p!r} in the response: {body[:300]}"
    return body


def _payload(cb, values=None, changed=None):
    values = values if values is not None else [None] * (len(cb.inputs) + len(cb.state))
    k = len(cb.inputs)
    return {"output": cb.output, "outputs": cb.outputs if cb.multi else cb.outputs[0],
            "inputs": [dict(d, value=v) for d, v in zip(cb.inputs, values[:k])],
            "state": [dict(d, value=v) for d, v in zip(cb.state, values[k:])],
            "changedPropIds": changed if changed is not None else
            [f"{cb.inputs[0]['id']}.{cb.inputs[0]['property']}"]}


def post(site, body, raw=False, content_type="application/json"):
    data = body if raw else json.dumps(body)  # NaN and Infinity tokens included
    return site.client.post("/_dash-update-component", data=data, content_type=content_type)


def _sync(site):
    """The controls' callback (the address reaches it as control-change: assets/controls.js)."""
    return next(cb for cb in site.callbacks if {"id": "control-change", "property": "data"} in cb.inputs)


def _texts(children) -> list[str]:
    if isinstance(children, str):
        return [children]
    if isinstance(children, dict):
        return _texts(children.get("props", {}).get("children"))
    if isinstance(children, list):
        return [t for c in children for t in _texts(c)]
    return []


_NUMBER_BAD = ["nan", "NaN", "inf", "-inf", "1e309", "-1e309", "abc", "<script>alert(1)</script>", "\u00e9",
               "1,5", "0x10", "[1]", "None", "\u221e", "1e400", "1e300", "-1e300", "1" * 50, "\u00b3", "1e"]
QUERY_BAD = {
    "case": ["0", "7", "99", "-3", "3.0", "abc", "", "<script>alert(1)</script>", "nan", "\u00b3", "1e309",
             "\u00e9", "3 4", "0x3"],
    "actuation": ["Moment", "moments", "<script>", "", "\u00e9", "0", "angle "],
    "sensing": ["Slope", "slopes", "<script>", "", "\u00e9", "0", "null"],
    "sign": ["x", "++", "<script>", "0", "", "--", "+-", "pluss"],
    "gamma": _NUMBER_BAD + ["", "0", "1.5", "7", "-0.5"],
    "u_e": _NUMBER_BAD + ["", "0", "40", "1000", "-5"],
    "beta": _NUMBER_BAD + ["", "0", "1", "1.5", "-0.5"],
    "mode": ["<script>", "123", "a", "1-", "-1", "1--2", "1-2-3", "x1", "\u0663", "3\n", "1 2", "0-"],
    "c": _NUMBER_BAD + ["2e6", "-1e7"],
}
QUERY_MESSAGE = {"case": "case must be an integer in 1..6", "mode": "mode must be a branch label",
                 **{k: "a mechanism needs actuation" for k in ("actuation", "sensing", "sign")},
                 **{k: f"{k} must be a number in " for k in ("gamma", "u_e", "beta")}}


@st.composite
def tampered_query(draw):
    """(query string, text one of the messages must contain)."""
    mech = draw(st.sampled_from([[], [("case", "3")], [("case", "6")],
                                 [("actuation", "angle"), ("sensing", "slope"), ("sign", "-")]]))
    point = draw(st.lists(st.sampled_from([("gamma", "0.5"), ("u_e", "5"), ("beta", "0.5")]), unique=True))
    kind = draw(st.sampled_from(["value"] * 6 + ["unknown", "twice", "long", "many", "both"]))
    if kind == "value":
        key = draw(st.sampled_from(sorted(QUERY_BAD)))
        value = draw(st.sampled_from(QUERY_BAD[key]))
        if key in ("actuation", "sensing", "sign"):
            mech = [("actuation", "moment"), ("sensing", "slope"), ("sign", "+")]
            mech = [(k, value if k == key else v) for k, v in mech]
            pairs = mech + point
        else:
            pairs = [p for p in mech + point if p[0] != key] + [(key, value)]
        if key == "c" and draw(st.booleans()):
            pairs.append(("mode", "2"))
            expected = "c must be a number in"
        elif key == "c":
            expected = "c without mode ignored"
        else:
            expected = QUERY_MESSAGE[key]
    elif kind == "unknown":
        key = draw(st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=30))
        assume(key not in ("case", "actuation", "sensing", "sign", "gamma", "u_e", "beta", "mode", "c"))
        pairs, expected = mech + point + [(key, draw(st.text(max_size=5)))], "unknown URL query key"
    elif kind == "twice":
        pairs = mech + point
        assume(pairs)
        key, value = draw(st.sampled_from(pairs))
        pairs, expected = pairs + [(key, value)], f"{key!r} given twice"
    elif kind == "long":
        pairs, expected = mech + [("gamma", "0." + "5" * 2100)], "longer than"
    elif kind == "many":
        pairs, expected = mech + [("gamma", "0.5")] * 16, "too many fields"  # > MAX_FIELDS (15)
    else:
        pairs, expected = [("case", "3"), ("actuation", "angle"), ("sensing", "slope"), ("sign", "-")], \
            "not both"
    order = draw(st.permutations(pairs))
    return "?" + urlencode(order), expected


def _sync_response(site, search):
    from app.query import parse_query
    resp = post(site, _payload(_sync(site), [{"url": search}] + [None] * 30, changed=["control-change.data"]))
    clean(resp, site)
    assert resp.status_code == 200
    out = resp.get_json()["response"]
    assert "selection" in out, f"the URL callback failed: {resp.get_json()}"
    texts = _texts(out["message"]["children"]) if "message" in out else []  # no message: none sent
    sel = out["selection"]["data"]
    canonical = out["view"]["data"]["query"] if "view" in out else search
    again, msgs = parse_query(canonical)  # the URL the page moves to is clean and is the selection
    assert not msgs and again.to_dict() == sel, (canonical, msgs, sel)
    g0, g1 = solver.gamma_domain(sel["sensing"])
    u0, u1 = solver.u_e_domain(sel["actuation"])
    assert g0 <= sel["gamma"] <= g1 and u0 <= sel["u_e"] <= u1 and 0 < sel["beta"] < 1
    return texts


@pytest.mark.parametrize("search, expected", [
    ("?case=99", "case must be an integer in 1..6, got '99'"),
    ("?gamma=nan", "gamma must be a number in [0.1, 1] for slope sensing, got 'nan'"),
    ("?u_e=1e309", "u_e must be a number in [0.1, 9] for moment actuation, got '1e309'"),
    ("?actuation=<script>alert(1)</script>&sensing=slope&sign=%2B", "a mechanism needs actuation"),
    ("?case=%C2%B3", "case must be an integer in 1..6, got '\u00b3'"),
    ("?case=3&mode=%D9%A3", "mode must be a branch label"),
    ("?case=3&mode=2%0A", "mode must be a branch label"),
    ("?gamma=%E2%88%9E", "gamma must be a number in [0.1, 1]"),
    ("?case=3&gamma=" + "9" * 3000, "longer than 2000 characters"),
    ("?case=3&beta=" + "1" * 100, "beta must be a number in [1e-06, 1)"),
    ("?case=3&case=4", "'case' given twice"),
    ("?gamma=0.5&gamma=0.6", "'gamma' given twice"),
    ("?" + "&".join(["gamma=0.5"] * 20), "too many fields"),
    ("?%00=1", "unknown URL query key '\\x00'"),
])
def test_url_sync_examples(site, search, expected):
    texts = _sync_response(site, search)
    assert any(expected in t for t in texts), texts


@settings(max_examples=n(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(tampered_query())
def test_url_sync_names_the_bad_parameter(site, query):
    search, expected = query
    texts = _sync_response(site, search)
    assert any(expected in t for t in texts), (search, expected, texts)


@settings(max_examples=n(100), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.one_of(st.text(max_size=60), st.lists(st.tuples(st.text(max_size=8), st.text(max_size=12)),
                                                 max_size=12).map(lambda p: "?" + urlencode(p)),
                 st.text(max_size=3000).map(lambda t: "?gamma=" + quote(t))))
def test_url_sync_any_query(site, search):
    texts = _sync_response(site, search)
    assert all(isinstance(t, str) and "Traceback" not in t for t in texts)
    assert not any(t.startswith("That could not be shown") for t in texts), texts  # no error in a callback


JSON_JUNK = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-10 ** 20, 10 ** 20), st.floats(allow_nan=True),
              st.text(max_size=20), st.sampled_from(["", "custom", "moment", "+", "?case=3", "nan"])),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(
        st.sampled_from(["key", "beta", "gamma", "u_e", "actuation", "sensing", "sign", "mode", "c", "points",
                         "customdata", "x", "y", "t", "retry", "bc"]) | st.text(max_size=5), inner, max_size=6)),
    max_leaves=12)
#: values that every background callback rejects at once (its request must be a dict)
NOT_A_DICT = st.one_of(st.none(), st.booleans(), st.integers(), st.text(max_size=10),
                       st.lists(st.integers(), max_size=3))


@st.composite
def tampered_payload(draw, cb):
    """(body, raw): a callback payload with wrong types, missing or extra parts, forged ids, huge values."""
    values = [draw(NOT_A_DICT if cb.background else JSON_JUNK) for _ in cb.inputs + cb.state]
    body = _payload(cb, values)
    for tamper in draw(st.lists(st.sampled_from(
            ["none", "drop_input", "drop_key", "extra_key", "extra_in_input", "huge", "changed", "output",
             "outputs", "not_json", "form", "nested"]), min_size=1, max_size=3, unique=True)):
        if tamper == "drop_input" and body.get("inputs"):
            body["inputs"].pop(draw(st.integers(0, len(body["inputs"]) - 1)))
        elif tamper == "drop_key":
            body.pop(draw(st.sampled_from(["output", "outputs", "inputs", "state", "changedPropIds"])), None)
        elif tamper == "extra_key":
            body[draw(st.text(max_size=8))] = draw(JSON_JUNK)
        elif tamper == "extra_in_input" and body.get("inputs"):
            body["inputs"][0][draw(st.sampled_from(["id", "property", "value", "extra"]))] = draw(JSON_JUNK)
        elif tamper == "huge" and not cb.background:
            big = draw(st.sampled_from([list(range(20000)), "x" * 200000, {str(i): i for i in range(5000)}]))
            if body.get("inputs"):
                body["inputs"][0]["value"] = big
        elif tamper == "changed":  # forged, but strings: see test_forged_changed_prop_ids_of_another_type
            body["changedPropIds"] = draw(st.one_of(st.text(max_size=10), st.lists(st.sampled_from(
                [f"{d['id']}.{d['property']}" for c in [cb] for d in c.inputs + c.state] + ["url.search", "x.y",
                                                                                          "..", ""]))))
        elif tamper == "output":
            body["output"] = draw(st.one_of(st.text(max_size=20), JSON_JUNK, st.just("..x.y...z.w..")))
        elif tamper == "outputs":
            body["outputs"] = draw(st.one_of(JSON_JUNK, st.just([{"id": "nope", "property": "children"}])))
        elif tamper == "not_json":
            return draw(st.one_of(st.binary(max_size=50), st.text(max_size=50).map(str.encode),
                                  st.just(b'{"output": '), st.just(b"\xff\xfe"))), "raw"
        elif tamper == "form":
            return urlencode({"output": cb.output, "inputs": "[]"}), "form"
        elif tamper == "nested":
            return ("[" * 20000 + "]" * 20000).encode(), "raw"
    if draw(st.integers(0, 9)) == 0:  # not an object at all
        body = draw(st.sampled_from([[body], "body", 3, None, {"output": body}]))
    return body, "json"


def _selection_values():
    """Selections as the page stores them: the default point (in the memo) with hostile picks."""
    from app.query import DEFAULT
    mode = st.one_of(st.none(), st.sampled_from(["0", "1", "2", "3", "10", "0-1", "1-2", "13", "99", "crossing"]),
                     st.text(max_size=4))
    c = st.one_of(st.none(), numbers(-10.0, 10.0, 0.0, 1e6, -1e6), st.text(max_size=4))
    base = DEFAULT.to_dict()
    return st.fixed_dictionaries({}, optional={
        "actuation": st.sampled_from([base["actuation"], "angle", "x"]),
        "sensing": st.sampled_from([base["sensing"], "displacement", None]),
        "sign": st.sampled_from([base["sign"], "-", " "]), "gamma": st.sampled_from([base["gamma"], 0.1, 1.0, 0.3]),
        "u_e": st.sampled_from([base["u_e"], 0.1, 9.0, 19.0]), "beta": st.sampled_from([base["beta"], 0.5]),
        "mode": mode, "c": c}).map(lambda d: {**base, **d})


def _near_valid(prop_id):
    """Values of the shape the page sends for an input (then a hostile detail), else JSON junk."""
    from app.query import DEFAULT
    token = {"key": DEFAULT.key, "gamma": DEFAULT.gamma, "u_e": DEFAULT.u_e, "beta": DEFAULT.beta}
    num = numbers(-20.0, 40.0, 0.0, 1e3)
    click = st.fixed_dictionaries({"points": st.lists(st.fixed_dictionaries({}, optional={
        "x": num, "y": num, "customdata": st.lists(st.one_of(num, st.sampled_from(["0", "2", "0-1", "pinned",
                                                                                   "cantilever"])), max_size=4)}),
        max_size=2)})
    shaped = {"selection.data": _selection_values(), "compare.data": _selection_values(),
              "point-token.data": st.sampled_from([token, {**token, "gamma": 0.5}, {}]),
              "surface-key.data": st.fixed_dictionaries({"key": st.sampled_from([DEFAULT.key, "angle/slope/-",
                                                                                 "x/y/z", ""]),
                                                        "beta": st.sampled_from([DEFAULT.beta, 0.5, -1, None])}),
              "argand-tabs.value": st.sampled_from(["c", "u_e", "x"]),
              "flow-pick.data": st.fixed_dictionaries({"bc": st.sampled_from(["pinned", "cantilever", "x"]),
                                                       "mode": st.sampled_from(["0", "1", "2", "9", "0-1", "x"]),
                                                       "u_e": num, "beta": st.sampled_from([DEFAULT.beta, 0.5])}),
              "current-wave.data": st.sampled_from([{**token, "mode": None, "c": None}, {**token, "mode": "2",
                                                                                         "c": 1.0}]),
              "url.search": st.sampled_from(["?case=3", "?case=3&mode=2&c=1", "?case=6", ""]),
              "control-change.data": st.fixed_dictionaries({}, optional={
                  "url": st.sampled_from(["?case=3", "?case=3&mode=2&c=1", "?case=6", ""]),
                  "case": st.sampled_from([1, 3, 6, "custom", 0, "3"]), "actuation": st.sampled_from(["angle", "x"]),
                  "sign": st.sampled_from(["+", "-", " ", None]), "gamma": num, "u_e": num,
                  "beta": st.sampled_from([DEFAULT.beta, 0.5, -1, "x"]), "mode": st.sampled_from(["2", "crossing", "x"]),
                  "tab": st.sampled_from(["c", "u_e", "x"]), "t": num}),
              "pin.n_clicks": st.integers(-1, 3), "session.data": st.text(max_size=12)}
    for k in ("freq-map.clickData", "stability.clickData", "propulsion.clickData", "argand.clickData",
              "flow.clickData"):
        shaped[k] = click
    return st.one_of(shaped[prop_id], shaped[prop_id], JSON_JUNK) if prop_id in shaped else JSON_JUNK


@settings(max_examples=n(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_callbacks_with_page_shaped_values(site, data):
    """Payloads shaped like the page's (a selection, a token, a click) with hostile details: every
    fast callback answers without an exception (no on_callback_error message)."""
    cb = data.draw(st.sampled_from([cb for cb in _fast_and_background(site) if not cb.background]))
    deps = cb.inputs + cb.state
    values = [data.draw(_near_valid(f"{d['id']}.{d['property']}")) for d in deps]
    trigger = data.draw(st.sampled_from(cb.inputs))
    resp = post(site, _payload(cb, values, changed=[f"{trigger['id']}.{trigger['property']}"]))
    body = clean(resp, site)
    assert "could not be shown" not in body, (cb.name, body[:600])


def _fast_and_background(site):
    cbs = [cb for cb in site.callbacks if not cb.clientside]
    assert len(cbs) >= 5 and any(cb.background for cb in cbs)
    return cbs


def test_every_server_callback_is_fuzzed(site):
    """The callbacks below are found in /_dash-dependencies: a new one is fuzzed without a change here."""
    names_ = {cb.name for cb in _fast_and_background(site)}
    for name in ("control-change.data", "freq-map.clickData stability.clickData propulsion.clickData",
                 "argand.clickData", "flow.clickData", "design-table.active_cell design-pareto.clickData",
                 "selection.data point-token.data compare.data", "surface-ask.data", "flow-ask.data"):
        assert name in names_, (name, names_)


@settings(max_examples=n(300), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.data())
def test_tampered_callback_payloads(site, data):
    cbs = [cb for cb in _fast_and_background(site) if not cb.background]
    cb = data.draw(st.sampled_from(cbs))
    body, how = data.draw(tampered_payload(cb))
    if how == "raw":
        resp = post(site, body, raw=True)
    elif how == "form":
        resp = post(site, body, raw=True, content_type="application/x-www-form-urlencoded")
    else:
        resp = post(site, body)
    body = clean(resp, site)
    assert "could not be shown" not in body, (cb.name, body[:600])  # an exception in the callback


def test_tampered_background_callback_payloads(site):
    """A handful per background callback (each request starts a process): all rejected at once."""
    cbs = [cb for cb in _fast_and_background(site) if cb.background]

    @settings(max_examples=4 * len(cbs), deadline=None, database=None,
              suppress_health_check=[HealthCheck.too_slow])
    @given(st.data())
    def run(data):
        cb = data.draw(st.sampled_from(cbs))
        body, how = data.draw(tampered_payload(cb))
        with time_limit(20):
            resp = post(site, body, raw=how != "json",
                        content_type="application/x-www-form-urlencoded" if how == "form" else "application/json")
        clean(resp, site)
    run()
    assert _reap_jobs() == 0  # every job it started stopped at once: none computes


PATHS = st.sampled_from(["/", "/_dash-layout", "/_dash-dependencies", "/_dash-update-component", "/healthz",
                         "/_reload-hash", "/assets/", "/_dash-component-suites/", "/_dash-component-suites/dash/",
                         "/_favicon.ico", "/..", "/%2e%2e/", "/static/", "/%2F", "/_dash-"])


@settings(max_examples=n(150), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(PATHS, st.lists(st.text(min_size=1, max_size=12), max_size=3), st.one_of(
    st.text(max_size=40), st.lists(st.tuples(st.sampled_from(["gamma", "u_e", "case", "beta", "x", ""]),
                                             st.text(max_size=20)), max_size=5).map(urlencode)),
       st.sampled_from(["GET", "GET", "GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS"]))
def test_random_paths_and_queries(site, prefix, segments, query, method):
    path = prefix + "/".join(quote(s, safe="") for s in segments)
    resp = site.client.open(path + "?" + quote(query, safe="=&"), method=method)
    clean(resp, site, redirect=True)


@pytest.mark.parametrize("forged", [[None], [3], ["{.search"], ["{url.search"]])
@pytest.mark.parametrize("callback", ["control-change.data", "flow.clickData"])
def test_forged_changed_prop_ids_of_another_type(site, callback, forged):
    cb = next(c for c in site.callbacks if callback in c.name.split())
    body = clean(post(site, _payload(cb, changed=forged)), site)
    assert "could not be shown" not in body, body[:300]
