"""The end body (a fin at the free end): the checks of docs/model.md, "A fin at the free end".

Reference values come from outside the determinant: the classical tip-mass frequency equation
solved here by scipy's brentq, Euler's cantilever column (u_e = pi/2), the rigid rotation
f = u, Chebyshev collocation with the same end rows (an independent discretisation), and the
energy balance of the end conditions.
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
import pytest
from scipy.optimize import brentq

import solver
from solver import EndBody, Law
from solver._collocation import collocation_eigenvalues

BETA = solver.BETA_REF


# --- the record -------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    ({"mu": -0.1}, r"mu must be in \[0, 1000\]"), ({"j": -1e-9}, r"j must be in \[0, 1000\]"),
    ({"phi": 1.5}, r"phi must be in \[-1000, 1\]"), ({"phi": -2000.0}, r"phi must be in \[-1000, 1\]"),
    ({"mu": 2e3}, r"mu must be in"), ({"j": 1e4}, r"j must be in"),
    ({"mu": float("nan")}, "mu must be finite"), ({"j": float("inf")}, "j must be finite"),
    ({"phi": float("-inf")}, "phi must be finite"), ({"mu": "0.1"}, "mu must be a real number"),
    ({"phi": True}, "phi must be a real number"), ({"j": None}, "j must be a real number"),
])
def test_end_body_rejects_bad_values(kwargs, match):
    with pytest.raises(ValueError, match=match):
        EndBody(**kwargs)


def test_end_body_record():
    e = EndBody(mu=1, j=0, phi=-3)
    assert (e.mu, e.j, e.phi) == (1.0, 0.0, -3.0) and isinstance(e.mu, float)
    assert EndBody().free and not e.free
    assert e.to_dict() == {"mu": 1.0, "j": 0.0, "phi": -3.0}
    with pytest.raises(Exception):
        e.mu = 2.0  # frozen
    assert solver.codec.decode("EndBody", solver.codec.encode(e)) == e
    with pytest.raises(TypeError, match="end must be a solver.EndBody"):
        solver.critical(solver.CASES[3], 0.85, 5.0, end=(0.1, 0.0, 0.0))


# --- zero flow: the classical tip-mass equation ---------------------------------------

def _tip_mass_roots(mu: float, count: int = 4) -> np.ndarray:
    """Omega = L^2 for the roots L of 1 + cos L cosh L + mu L (cos L sinh L - sin L cosh L) = 0."""
    f = lambda x: 1 + math.cos(x) * math.cosh(x) + mu * x * (math.cos(x) * math.sinh(x) - math.sin(x) * math.cosh(x))
    grid = np.linspace(0.05, 15.0, 15000)
    vals = np.array([f(x) for x in grid])
    idx = np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0][:count]
    return np.array([brentq(f, grid[i], grid[i + 1], xtol=1e-14) for i in idx]) ** 2


@pytest.mark.parametrize("mu, printed", [(0.2, [2.6127, 18.2078, 53.5586, 108.1925]),
                                         (1.0, [1.5573, 16.2501, 50.8958, 105.1983])])
def test_tip_mass_frequencies(mu, printed):
    """Cantilever (angle laws), u_e = 0, c = 0, j = phi = 0: four roots each to 1e-4 relative of
    the classical equation (and of the values printed in MODEL.md, 4 decimals)."""
    got = solver.natural_frequencies("cantilever", 4, EndBody(mu=mu))
    ref = _tip_mass_roots(mu)
    assert len(ref) == 4
    np.testing.assert_allclose(got, ref, rtol=1e-4)
    np.testing.assert_allclose(got, printed, rtol=1e-4)
    # and the collocation eigenvalues of the same beam (u_e = 0, c = 0): the same four
    col = collocation_eigenvalues("angle", "slope", 0.5, 0.0, 0.0, BETA, n=40, end=EndBody(mu=mu))
    col = np.sort(col[col.real > 1e-6].real)[:4]
    np.testing.assert_allclose(col, ref, rtol=1e-8)


def test_natural_frequencies_with_rotary_inertia_against_collocation():
    for bc, act in (("cantilever", "angle"), ("pinned", "moment")):
        end = EndBody(mu=0.3, j=0.01)
        got = solver.natural_frequencies(bc, 6, end)
        col = collocation_eigenvalues(act, "slope", 0.5, 0.0, 0.0, BETA, n=48, end=end)
        col = np.sort(col[col.real > -1e-9].real)
        if bc == "pinned":  # the rigid rotation: omega = 0 double at u_e = 0 (F is even in omega)
            assert got[0] == 0.0 and np.all(np.abs(col[:2]) < 1e-6)
            got, col = got[1:], col[2:]
        np.testing.assert_allclose(got, col[:len(got)], rtol=1e-7)


# --- the rigid rotation of the pinned beam ---------------------------------------------

@pytest.mark.parametrize("mu, j", [(0.2, 0.0), (0.0, 0.05), (1.0, 0.01)])
def test_rigid_rotation_stays_at_zero(mu, j):
    """Moment laws, c = 0, u_e = 0: f = u satisfies the end rows at omega = 0 for any mu and j;
    without an end force (phi = 0) it stays at omega = 0 under flow too.  Collocation (which
    knows nothing of the deflation the determinant uses) has it."""
    for u_e, phi in ((0.0, 0.0), (0.0, 0.7), (3.0, 0.0)):
        col = collocation_eigenvalues("moment", "slope", 0.5, u_e, 0.0, BETA, n=40, end=EndBody(mu, j, phi))
        assert np.min(np.abs(col)) < 1e-7
    assert solver.natural_frequencies("pinned", 2, EndBody(mu, j))[0] == 0.0
    # with an end force under flow it moves: f = u fails f'''(1) + phi u_e^2 f'(1) = 0
    col = collocation_eigenvalues("moment", "slope", 0.5, 3.0, 0.0, BETA, n=40, end=EndBody(mu, j, -1.0))
    assert np.min(np.abs(col)) > 1e-2


# --- phi = 1: Euler's cantilever column ------------------------------------------------

def test_streamlined_end_diverges_at_euler_load():
    """phi = 1, c = 0, angle laws: the end force is the fluid's dead compressive load and the
    cantilever buckles (divergence) at u_e = pi / 2."""
    fl = solver.flow_limit("cantilever", end=EndBody(phi=1.0))
    assert fl.kind == "divergence" and fl.omega_cr == 0.0
    assert abs(fl.u_e_cr - math.pi / 2) <= 1e-5 * math.pi / 2
    assert (fl.mu, fl.j, fl.phi) == (0.0, 0.0, 1.0)
    # collocation: an eigenvalue on the imaginary axis below 0 just past pi / 2, none before
    for u, unstable in ((math.pi / 2 * 0.99, False), (math.pi / 2 * 1.01, True)):
        col = collocation_eigenvalues("angle", "slope", 0.5, u, 0.0, BETA, n=40, end=EndBody(phi=1.0))
        assert bool(np.any(col.imag < -1e-8 * (1 + np.abs(col)))) is unstable


def test_free_end_flow_limit_unchanged():
    a, b = solver.flow_limit("pinned"), solver.flow_limit("pinned", end=EndBody())
    assert a == b and abs(a.u_e_cr - 8.99) < 0.01 and a.kind == "flutter"


# --- (0, 0, 0) is the study's beam --------------------------------------------------------

def test_zero_end_body_is_the_study():
    for case, g, u in ((3, 0.85, 5.0), (6, 0.6, 7.0), (1, 0.4, 3.0)):
        m = solver.CASES[case]
        a = solver.critical(m, g, u)
        b = solver.critical(m, g, u, end=EndBody())
        assert a == b and (a.mu, a.j, a.phi) == (0.0, 0.0, 0.0)
    assert not solver._kernel.rows_for(2, 1, 5.0, BETA, EndBody()).fin
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert abs(cp.omega_cr - 3.94) < 0.02 and abs(cp.c_cr - 2.28) < 0.02  # MODEL.md's check, 3 figures


# --- determinant against collocation at random points ---------------------------------

def _mechanisms():
    return solver.all_mechanisms()


@lru_cache(maxsize=1)
def _random_points(n: int = 20, seed: int = 29):
    """(flutter points, other points met on the way): random (mechanism, gamma, u_e, mu, j, phi)
    drawn until n of them flutter; each as (mechanism, gamma, u_e, end, critical point)."""
    rng = np.random.default_rng(seed)
    mechs = _mechanisms()
    flutter, other = [], []
    while len(flutter) < n:
        m = mechs[int(rng.integers(len(mechs)))]
        g0, g1 = solver.gamma_domain(m.sensing)
        u0, u1 = solver.u_e_domain(m.actuation)
        end = EndBody(mu=float(rng.uniform(0, 0.1)), j=float(rng.uniform(0, 1e-4)), phi=float(rng.uniform(-0.5, 0.5)))
        g, u = float(rng.uniform(g0, g1)), float(rng.uniform(u0, min(u1, 9.0)))
        cp = solver.critical(m, g, u, end=end)
        (flutter if cp.kind == "flutter" else other).append((m, g, u, end, cp))
    return tuple(flutter), tuple(other)


def _collocation(m, g, u, c, end):
    return collocation_eigenvalues(m.actuation, m.sensing, g, u, c, BETA, n=48, end=end)


def _crossing_gain(m, g, u, end, omega, c_cr):
    """The gain at which the collocation eigenvalue nearest omega crosses Im = 0 (bisection in c)."""
    def im(c):
        ev = _collocation(m, g, u, c, end)
        return ev[np.argmin(np.abs(ev - omega))].imag
    lo, hi = 0.98 * c_cr, 1.02 * c_cr
    flo, fhi = im(lo), im(hi)
    assert flo > 0 > fhi, (flo, fhi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        if im(mid) > 0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _no_earlier_crossing(m, g, u, end, cp):
    """Collocation at 0.999 c_cr: every eigenvalue below half the top considered natural
    frequency is stable (no crossing of the considered branches before the determinant's)."""
    top = solver.natural_frequencies(m.law.bc, cp.branches, end)[-1]
    ev = _collocation(m, g, u, 0.999 * cp.c_cr, end)
    low = ev[np.abs(ev) < 0.5 * top]
    assert np.all(low.imag > -1e-7 * (1 + np.abs(low))), low[low.imag <= 0]


@pytest.mark.parametrize("k", range(20))
def test_determinant_against_collocation(k):
    """20 random (mechanism, gamma, u_e, mu, j, phi) with flutter: the determinant's crossing is
    one of collocation's (omega_cr to 1e-6, c_cr to 1e-4 relative by bisection on collocation's
    Im omega), and collocation finds no crossing before it."""
    m, g, u, end, cp = _random_points()[0][k]
    assert cp.success, cp.message
    assert (cp.mu, cp.j, cp.phi) == (end.mu, end.j, end.phi)
    _no_earlier_crossing(m, g, u, end, cp)
    ev = _collocation(m, g, u, cp.c_cr, end)
    near = ev[np.argmin(np.abs(ev - cp.omega_cr))]
    assert abs(near - cp.omega_cr) <= 1e-6 * (1 + cp.omega_cr)
    c_col = _crossing_gain(m, g, u, end, cp.omega_cr, cp.c_cr)
    # where Im omega moves slowly with c (weakly damped high branches) collocation's own error
    # (n = 48 against n = 64) maps to a larger error in c: the bound is the larger of the two
    fine = collocation_eigenvalues(m.actuation, m.sensing, g, u, cp.c_cr, BETA, n=64, end=end)
    err = abs(fine[np.argmin(np.abs(fine - cp.omega_cr))] - near)
    im = [_collocation(m, g, u, s * cp.c_cr, end) for s in (0.999, 1.001)]
    slope = abs(np.diff([e[np.argmin(np.abs(e - cp.omega_cr))].imag for e in im])[0]) / (0.002 * abs(cp.c_cr))
    assert abs(c_col - cp.c_cr) <= max(1e-4 * abs(cp.c_cr), 5 * err / slope), (c_col, cp.c_cr, err, slope)


def test_determinant_against_collocation_other_kinds():
    """The random points met on the way that do not flutter: unstable without feedback
    (collocation has Im omega < 0 at c = 0), divergence (collocation has omega = 0 at c_cr and
    nothing before), none (skipped)."""
    other = _random_points()[1]
    assert other
    for m, g, u, end, cp in other:
        assert cp.success, cp.message
        if cp.kind == "unstable_without_feedback":
            ev = _collocation(m, g, u, 0.0, end)
            assert np.any(ev.imag < -1e-8 * (1 + np.abs(ev)))
        elif cp.kind == "divergence":
            _no_earlier_crossing(m, g, u, end, cp)
            ev = _collocation(m, g, u, cp.c_cr, end)
            assert np.min(np.abs(ev)) < 1e-5 * (1 + abs(cp.c_cr))


# --- energy: actuator power = trailing-edge power with m_TE ------------------------------

@pytest.mark.parametrize("k", range(20))
def test_energy_balance_at_neutral_points(k):
    """MODEL.md section 8: at a neutral point the joint's mean power equals the trailing-edge
    power with m_TE = (1 - phi) m_e, to 1e-8 relative; the result's residual says so."""
    m, g, u, end, cp = _random_points()[0][k]
    wf = solver.waveform_at(m.law, g, u, complex(cp.omega_cr, 0.0), cp.c_cr, end=end)
    assert abs(wf.actuator_power - wf.power_te) <= 1e-8 * abs(wf.power_te)
    assert wf.energy_residual <= 1e-8 and wf.message == ""
    # Lighthill's trailing-edge formulas with m_TE, from the waveform's own edge values
    U = wf.u_e / math.sqrt(wf.beta)
    f1, d1 = wf.f[-1], wf.df[-1]
    assert math.isclose(wf.thrust_te, (1 - end.phi) / 4 * (wf.omega.real ** 2 * abs(f1) ** 2 - U ** 2 * abs(d1) ** 2),
                        rel_tol=1e-12, abs_tol=1e-12 * abs(wf.power_te))
    assert (wf.mu, wf.j, wf.phi) == (end.mu, end.j, end.phi)


def test_energy_balance_fails_off_an_eigenpair():
    law = Law("moment", "slope")
    wf = solver.waveform_at(law, 0.85, 5.0, 4.0 + 0j, 2.0, end=EndBody(mu=0.1))
    assert wf.energy_residual > 1e-3 and "energy balance fails" in wf.message


def test_free_end_energy_balance():
    cp, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    assert wf.energy_residual <= 1e-8 and wf.mu == 0.0
    assert abs(wf.actuator_power - wf.power_te) <= 1e-8 * abs(wf.power_te)


# --- every public function takes the end body and says so on its result ---------------------

def test_public_functions_carry_the_end_body():
    end = EndBody(mu=0.2, j=1e-3, phi=-1.0)
    m = solver.CASES[6]
    ev = solver.eigenvalues(m.law, 0.7, 5.0, -1.0, end=end)
    assert ev.success and (ev.mu, ev.j, ev.phi) == (0.2, 1e-3, -1.0)
    loci, _ = solver.gain_loci(m, 0.7, 5.0, end=end)
    assert loci
    floci, _ = solver.flow_loci("cantilever", 5.0, end=end)
    assert floci
    res = solver.sweep([m], [0.6, 0.7], [5.0], end=end)[m.key]
    one = solver.critical(m, 0.7, 5.0, end=end)
    assert res.phi == -1.0 and res.c_cr[1, 0] == pytest.approx(one.c_cr, rel=1e-9)
    assert one.band == int(np.searchsorted(np.r_[0.0, solver.natural_frequencies("cantilever", 30, end)],
                                           one.omega_cr)) or one.kind != "flutter"
    d = solver.design(5.0, mechanisms=[m], end=end)
    assert d.phi == -1.0 and all(c.phi == -1.0 for c in d.candidates)


@pytest.mark.parametrize("bc, act, end, u_e", [
    ("pinned", "moment", EndBody(phi=-3.0), 0.5), ("pinned", "moment", EndBody(phi=-3.0), 3.3),
    ("pinned", "moment", EndBody(0.1, 1e-4, 0.3), 2.0), ("pinned", "moment", EndBody(0.08, 1.6e-5, 0.16), 8.5),
    ("cantilever", "angle", EndBody(phi=1.0), 2.0), ("cantilever", "angle", EndBody(0.2, 1e-3, -1.0), 4.0),
    ("pinned", "moment", EndBody(phi=0.5), 5e-4),
])
def test_c0_spectrum_against_collocation(bc, act, end, u_e):
    """The labelled c = 0 spectrum the loci start from is collocation's, both ways, below half the
    top natural frequency: the pinned beam's pair from omega = 0 with an end force, and
    eigenvalues whose locus the tracer lost where they met at omega = 0."""
    from solver._spectrum import c0_spectrum
    spec = np.array([s.omega for s in c0_spectrum(bc, u_e, BETA, None, end)])
    top = solver.natural_frequencies(bc, 10, end)[-1]
    col = collocation_eigenvalues(act, "slope", 0.5, u_e, 0.0, BETA, n=48, end=end)
    col = col[col.real >= -1e-6 * (1 + np.abs(col))]
    for a, b in ((col, spec), (spec, col)):
        for w in a[np.abs(a) < 0.45 * top]:
            assert np.min(np.abs(b - w)) <= 1e-6 * (1 + abs(w)), (w, b)


@pytest.mark.parametrize("end", [solver.EndBody(0.05, 0.0, 0.5), solver.EndBody(0.05, 4.17e-5, 0.5),
                                 solver.EndBody(0.2, 0.0, 0.5)])
def test_pinned_beam_with_end_mass_and_end_force_diverges_at_once(end):
    """A pinned beam with an end force phi > 0 is unstable at any flow (its rigid rotation
    diverges), with an end mass too: the flow limit is divergence at u_e = 0.  Independent check:
    Chebyshev collocation at c = 0 and u_e = 0.05 has an eigenvalue with Im omega < 0 on the
    imaginary axis.  (The c = 0 spectrum at u_e = 1e-3 had dropped branch 0's eigenvalues where
    another branch's locus ended at that u_e, and a flutter far up was reported instead.)"""
    col = collocation_eigenvalues("moment", "curvature", 0.5, 0.05, 0.0, solver.BETA_REF, n=48, end=end)
    assert any(w.imag < -1e-3 and abs(w.real) < 1e-6 for w in col)
    fl = solver.flow_limit("pinned", end=end)
    assert (fl.kind, fl.u_e_cr, fl.omega_cr) == ("divergence", 0.0, 0.0)
    assert solver.critical(solver.CASES[3], 0.85, 0.05, end=end).kind == "unstable_without_feedback"
