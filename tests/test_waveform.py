"""Tests of the onset waveform and its propulsion metrics (docs/model.md sections 5 and 6).

Provenance of every reference value is given next to it.  Values printed by the
solver are never used as expected values: the mode shape is rebuilt independently
(numpy.roots + the null vector of the three law-independent boundary rows), the ODE
and boundary conditions are checked by finite differences on the returned grid, and
the metrics are recomputed from their docs/model.md definitions.
"""
import math
import pathlib
import sys
import warnings

import numpy as np
import pytest
from scipy.optimize import brentq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import solver  # noqa: E402
from solver import Law  # noqa: E402
from solver._det import gain_of  # noqa: E402

BETA = solver.BETA_REF
P = {"moment": 2, "angle": 1}  # docs/model.md: actuation f''(0) (moment) or f'(0) (angle)
Q = {"curvature": 2, "slope": 1, "displacement": 0}  # sensing f''(g), f'(g), f(g)

# flutter critical points of reference cases inside their domains (case 6 at u_e = 3.4,
# gamma = 0.9 is the README example; case 3 is the docs/model.md check point)
POINTS = [(6, 0.9, 3.4), (3, 0.85, 5.0), (1, 0.30, 6.9), (2, 0.11, 6.9), (5, 1.0, 4.5)]

_cache = {}


def flutter_waveform(case, gamma, u_e, points=1001):
    key = (case, gamma, u_e, points)
    if key not in _cache:
        mech = solver.CASES[case]
        cp = solver.critical(mech, gamma, u_e)
        assert cp.kind == "flutter" and cp.success, cp
        wf = solver.waveform_at(mech.law, gamma, u_e, complex(cp.omega_cr, 0.0), cp.c_cr,
                                points=points)
        _cache[key] = (mech, cp, wf)
    return _cache[key]


def independent_mode(u_e, omega, u, beta=BETA):
    """f, f', f'', f''' on u from docs/model.md section 3 alone: roots by numpy.roots and the null
    vector of the rows f(0) = 0, f''(1) = 0, f'''(1) = 0 (law-independent, so for a real
    system they fix f up to a factor); normalised as documented: max|f| = 1, f(1) real > 0."""
    z = np.roots([1.0, 0.0, u_e ** 2, 2j * np.sqrt(beta) * u_e * omega, -omega ** 2])
    s = np.exp(-np.maximum(z.real, 0))  # column scaling (roots and null space unchanged)
    M = np.array([np.ones(4), z ** 2 * np.exp(z), z ** 3 * np.exp(z)]) * s
    A = np.linalg.svd(M)[2][-1].conj() * s
    E = np.exp(np.outer(u, z))
    f, d1, d2, d3 = (E @ (A * z ** k) for k in range(4))
    norm = np.max(np.abs(f)) * f[-1] / abs(f[-1])
    return f / norm, d1 / norm, d2 / norm, d3 / norm


# --------------------------------------------------------------------------- mode shape

@pytest.mark.parametrize("case, gamma, u_e", POINTS)
def test_mode_shape_matches_independent_reconstruction(case, gamma, u_e):
    mech, cp, wf = flutter_waveform(case, gamma, u_e)
    f, d1, d2, _ = independent_mode(u_e, cp.omega_cr, wf.u)
    np.testing.assert_allclose(wf.f, f, atol=1e-8)
    np.testing.assert_allclose(wf.df, d1, atol=1e-8 * np.abs(d1).max())
    np.testing.assert_allclose(wf.d2f, d2, atol=1e-8 * np.abs(d2).max())
    # normalisation as documented
    assert abs(np.abs(wf.f).max() - 1) < 1e-12 and abs(wf.f[-1].imag) < 1e-12 and wf.f[-1].real > 0
    assert wf.residual < 1e-12
    assert wf.omega == complex(cp.omega_cr) and wf.c == cp.c_cr and wf.u_e == u_e


@pytest.mark.parametrize("case, gamma, u_e", POINTS)
def test_mode_shape_solves_ode_and_bcs(case, gamma, u_e):
    """Finite differences on the returned grid: derivatives, the ODE, the four BCs."""
    mech, cp, wf = flutter_waveform(case, gamma, u_e)
    u, f, df, d2f = wf.u, wf.f, wf.df, wf.d2f
    h = u[1] - u[0]
    w = cp.omega_cr
    # derivatives consistent with f (central differences, O(h^2 |z|^2) relative)
    fd1 = (f[2:] - f[:-2]) / (2 * h)
    np.testing.assert_allclose(fd1, df[1:-1], atol=1e-3 * np.abs(df).max())
    fd2 = (df[2:] - df[:-2]) / (2 * h)
    np.testing.assert_allclose(fd2, d2f[1:-1], atol=1e-3 * np.abs(d2f).max())
    # the ODE f'''' + u_e^2 f'' + 2i sqrt(beta) u_e w f' - w^2 f = 0, f'''' from d2f
    d4 = (d2f[2:] - 2 * d2f[1:-1] + d2f[:-2]) / h ** 2
    res = d4 + u_e ** 2 * d2f[1:-1] + 2j * np.sqrt(BETA) * u_e * w * df[1:-1] - w ** 2 * f[1:-1]
    scale = max(np.abs(d4).max(), w ** 2 * np.abs(f).max())
    assert np.abs(res).max() <= 2e-3 * scale
    # f(0) = 0: extrapolate the samples u > 0 to u = 0 (f[0] is not used)
    coef = np.polyfit(u[1:8], f[1:8], 5)
    assert abs(np.polyval(coef, 0.0)) < 1e-6
    # f''(1) = 0, and f'''(1) = 0 by a one-sided second-order difference of f''
    assert abs(d2f[-1]) < 1e-9 * np.abs(d2f).max()
    d3_end = (3 * d2f[-1] - 4 * d2f[-2] + d2f[-3]) / (2 * h)
    d3_scale = np.abs(np.diff(d2f)).max() / h
    assert abs(d3_end) < 2e-3 * d3_scale
    # 4th condition: actuation at 0 = c * sensing at gamma (gamma lies on the grid)
    i = int(round(gamma / h))
    assert abs(u[i] - gamma) < 1e-12
    act = {1: df[0], 2: d2f[0]}[P[mech.actuation]]
    sense = {0: f[i], 1: df[i], 2: d2f[i]}[Q[mech.sensing]]
    assert abs(act - cp.c_cr * sense) < 1e-8 * max(abs(act), abs(cp.c_cr * sense))


# --------------------------------------------------------------------------- phase, metrics

@pytest.mark.parametrize("case, gamma, u_e", POINTS)
def test_phase_and_metrics(case, gamma, u_e):
    mech, cp, wf = flutter_waveform(case, gamma, u_e, points=20001)
    u, f, df = wf.u, wf.f, wf.df
    Om = cp.omega_cr
    # dphi/du = Im(f'/f) (docs/model.md section 5), away from u = 0 where f = 0
    ok = np.abs(f) > 1e-3
    ok[0] = False
    np.testing.assert_allclose(wf.dphase[ok], (df[ok] / f[ok]).imag, rtol=1e-10, atol=1e-10)
    # phi(0) is the limit u -> 0+: arg f'(0) (f'(0) != 0 here)
    assert abs(df[0]) > 0
    assert abs(np.angle(np.exp(1j * (wf.phase[0] - np.angle(df[0]))))) < 1e-12
    # the phase is continuous: it is the integral of its derivative (trapezoid, fine grid)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (wf.dphase[1:] + wf.dphase[:-1]) * np.diff(u))])
    assert np.abs(wf.phase - wf.phase[0] - integral).max() < 1e-3
    assert abs(integral[-1] - (wf.phase[-1] - wf.phase[0])) < 1e-3
    # and equals arg f up to multiples of 2 pi
    d = np.angle(np.exp(1j * (wf.phase[1:] - np.angle(f[1:]))))
    assert np.abs(d).max() < 1e-9
    # definitions of docs/model.md sections 5 and 6
    assert wf.k_bar == pytest.approx(wf.phase[0] - wf.phase[-1], rel=1e-12)
    assert wf.wave_speed == pytest.approx(Om / wf.k_bar, rel=1e-12)
    a = np.abs(wf.dphase)
    assert wf.psf == pytest.approx(a.min() / a.max(), rel=1e-12)
    assert 0.0 <= wf.psf <= 1.0
    U = u_e / math.sqrt(BETA)
    thrust = 0.25 * ((Om ** 2 * abs(f[-1]) ** 2 - U ** 2 * abs(df[-1]) ** 2)
                     - (Om ** 2 * abs(f[0]) ** 2 - U ** 2 * abs(df[0]) ** 2))
    vel = lambda k: 1j * Om * f[k]
    power = 0.5 * U * ((np.conj(vel(-1)) * (vel(-1) + U * df[-1])).real
                       - (np.conj(vel(0)) * (vel(0) + U * df[0])).real)
    assert wf.thrust == pytest.approx(thrust, rel=1e-10)
    assert wf.power == pytest.approx(power, rel=1e-10)
    assert wf.eta == pytest.approx(wf.thrust * U / wf.power, rel=1e-12)
    assert wf.positive_thrust == (wf.thrust > 0)
    if wf.eta_star is not None:
        assert wf.wave_speed > U
        assert 0.5 <= wf.eta_star <= 1.0
        assert wf.eta_star == pytest.approx(1 - 0.5 * (1 - U / wf.wave_speed), rel=1e-12)
    else:
        assert wf.wave_speed is None or wf.wave_speed <= U
    # docs/model.md: "thrust is positive when the wave speed exceeds the flow" is a single-wave
    # statement; on a sum of four waves it need not hold: reported, not asserted
    if (wf.thrust > 0) != (wf.wave_speed is not None and wf.wave_speed > U):
        warnings.warn(f"case {case} gamma={gamma} u_e={u_e}: thrust {wf.thrust:.4g} but wave "
                      f"speed {wf.wave_speed:.4g} vs U = {U:.4g} (single-wave rule fails)")


def test_snapshots_are_the_travelling_wave():
    mech, cp, wf = flutter_waveform(6, 0.9, 3.4)
    snaps = wf.snapshots(8)
    assert snaps.shape == (8, wf.u.size)
    tau = 2 * np.pi * np.arange(8) / (8 * cp.omega_cr)
    np.testing.assert_allclose(snaps, (wf.f[None, :] * np.exp(1j * cp.omega_cr * tau[:, None])).real,
                               atol=1e-12)


def test_residual_detects_non_eigenpair():
    """The residual is ~0 only at an eigenpair: 10 % off omega_cr it is not small."""
    mech, cp, wf = flutter_waveform(6, 0.9, 3.4)
    off = solver.waveform_at(mech.law, 0.9, 3.4, 1.1 * cp.omega_cr, cp.c_cr)
    assert off.residual > 1e3 * max(wf.residual, 1e-16)
    assert off.residual > 1e-8


# --------------------------------------------------------------------------- law independence

def test_waveform_depends_only_on_u_e_and_omega():
    """docs/model.md observation.  Why: f(0) = 0, f''(1) = 0, f'''(1) = 0 do not involve the law
    and leave one free factor, so at a given (u_e, Omega) f is fixed up to a scalar; the law
    only selects Omega.  Case 1 at (gamma 0.30, u_e 6.9) and case 2 at (gamma 0.11, u_e 6.9)
    have close Omega_cr, hence close metrics (5 %)."""
    _, cp1, w1 = flutter_waveform(1, 0.30, 6.9)
    _, cp2, w2 = flutter_waveform(2, 0.11, 6.9)
    assert cp1.omega_cr == pytest.approx(cp2.omega_cr, rel=0.01)  # premise: close Omega
    for name in ("eta", "k_bar", "psf"):
        assert getattr(w1, name) == pytest.approx(getattr(w2, name), rel=0.05), name


def test_waveform_identical_for_two_laws_at_the_same_eigenfrequency():
    """Exact form of the observation: tune the sensor position of a second law (angle-
    curvature) so that case 1's Omega_cr is also one of its neutral frequencies (Im c(Omega)
    = 0, docs/model.md c(omega) = D_a / D_b), then both laws give the same waveform."""
    mech1, cp1, w1 = flutter_waveform(1, 0.30, 6.9)
    law2, om = Law("angle", "curvature"), cp1.omega_cr
    im = lambda g: gain_of(np.array([om]), law2, g, 6.9, BETA)[0].imag
    g2 = brentq(im, 0.10, 0.12, xtol=1e-14)
    c2 = gain_of(np.array([om]), law2, g2, 6.9, BETA)[0].real
    w2 = solver.waveform_at(law2, g2, 6.9, om, c2)
    assert w2.residual < 1e-12
    np.testing.assert_allclose(w2.f, w1.f, atol=1e-9)
    for name in ("k_bar", "psf", "thrust", "power", "eta", "wave_speed"):
        assert getattr(w2, name) == pytest.approx(getattr(w1, name), rel=1e-7), name


# --------------------------------------------------------------------------- input errors

@pytest.mark.parametrize("omega", [0.0, -1.0, 1j, -2.0 + 1j, 0.0 - 3j, float("nan"),
                                   complex(float("inf"), 0.0)])
def test_waveform_rejects_omega(omega):
    with pytest.raises(ValueError, match="omega"):
        solver.waveform_at(Law("angle", "displacement"), 0.9, 3.4, omega, -3.9)


@pytest.mark.parametrize("kwargs, name", [
    (dict(gamma=0.0), "gamma"), (dict(gamma=1.5), "gamma"), (dict(gamma=True), "gamma"),
    (dict(u_e=-0.1), "u_e"), (dict(u_e=float("inf")), "u_e"), (dict(u_e="3"), "u_e"),
    (dict(beta=1.0), "beta"), (dict(beta=0.0), "beta"),
    (dict(c=float("nan")), "^c must"), (dict(c=True), "^c must"), (dict(c=1e7), "^c must"),
])
def test_waveform_rejects_inputs(kwargs, name):
    args = dict(law=Law("angle", "displacement"), gamma=0.9, u_e=3.4, omega=24.8, c=-3.9,
                beta=BETA)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        solver.waveform_at(**args)


def test_waveform_api_none_for_divergence():
    """solver.waveform returns no waveform when the onset is not flutter (immediate
    divergence of moment/slope/-: rigid rotation, analytic)."""
    cp, wf = solver.waveform(solver.mechanism(actuation="moment", sensing="slope", sign="-"),
                             0.5, 3.0)
    assert cp.kind == "divergence" and wf is None


# --------------------------------------------------------------------- trailing-edge efficiency

def _te_from_end(u_e, omega, f1, df1, beta=BETA):
    """F_te, P_te of issue 11 (Lighthill's elongated-body theory at the free end only)."""
    U = u_e / math.sqrt(beta)
    w = 1j * omega * f1
    F = 0.25 * (omega ** 2 * abs(f1) ** 2 - U ** 2 * abs(df1) ** 2)
    P = 0.5 * U * (np.conj(w) * (w + U * df1)).real
    return F, P, U


@pytest.mark.parametrize("case, gamma, u_e", POINTS)
def test_trailing_edge_metrics_against_independent_mode_at_the_free_end(case, gamma, u_e):
    """thrust_te, power_te, eta_te from f(1), f'(1) of the independently rebuilt mode shape."""
    mech, cp, wf = flutter_waveform(case, gamma, u_e)
    f, d1, _, _ = independent_mode(u_e, cp.omega_cr, wf.u)  # normalised on the same grid
    F, P, U = _te_from_end(u_e, cp.omega_cr, f[-1], d1[-1])
    assert wf.thrust_te == pytest.approx(F, rel=1e-8, abs=1e-10 * abs(P))
    assert wf.power_te == pytest.approx(P, rel=1e-8)
    assert wf.eta_te == pytest.approx(F * U / P, rel=1e-7, abs=1e-9)
    # amplitude-free: the un-normalised end values give the same eta_te
    scale = 3.7 * np.exp(0.4j)
    F2, P2, _ = _te_from_end(u_e, cp.omega_cr, scale * f[-1], scale * d1[-1])
    assert F2 * U / P2 == pytest.approx(wf.eta_te, rel=1e-9, abs=1e-12)
    # the study's thrust is the trailing-edge thrust plus the joint term U^2 |f'(0)|^2 / 4
    assert wf.thrust - wf.thrust_te == pytest.approx(0.25 * U ** 2 * abs(d1[0]) ** 2, rel=1e-8)
    assert wf.power == wf.power_te  # f(0) = 0: no power term at the joint


@pytest.mark.parametrize("case, gamma, u_e", POINTS)
def test_trailing_edge_power_identity(case, gamma, u_e):
    """P_te - F_te U = (U/4) |i Omega f(1) + U f'(1)|^2 (the reason eta_te <= 1 where F_te > 0)."""
    mech, cp, wf = flutter_waveform(case, gamma, u_e)
    U = u_e / math.sqrt(BETA)
    rhs = 0.25 * U * abs(1j * cp.omega_cr * wf.f[-1] + U * wf.df[-1]) ** 2
    assert wf.power_te - wf.thrust_te * U == pytest.approx(rhs, rel=1e-9, abs=1e-12 * wf.power_te)


def test_eta_te_bounded_where_trailing_edge_thrust_is_positive():
    """Over a sweep of four mechanisms: eta_te <= 1 wherever thrust_te > 0, and there are
    such points (the study's eta exceeds 1 at some of them); the sweep equals the per-point
    waveform."""
    mechs = [solver.CASES[3], solver.CASES[6], solver.CASES[1], solver.CASES[4]]
    res = solver.sweep(mechs, np.linspace(0.3, 0.9, 7), np.array([1.0, 3.0, 5.0, 7.0]))
    positive, above_one = 0, 0
    for r in res.values():
        fl = r.kind == "flutter"
        assert np.all(np.isfinite(r.eta_te[fl])) and np.all(np.isnan(r.eta_te[~fl]))
        pos = fl & (r.thrust_te > 0)
        positive += int(pos.sum())
        assert np.all(r.eta_te[pos] <= 1 + 1e-6) and np.all(r.eta_te[pos] > 0)
        above_one += int((r.eta[pos] > 1).sum())
        i, j = np.argwhere(fl)[0]
        _, wf = solver.waveform(r.mechanism, float(r.gamma[i]), float(r.u_e[j]))
        assert r.eta_te[i, j] == pytest.approx(wf.eta_te, rel=2e-3, abs=1e-4)
        assert r.thrust_te[i, j] == pytest.approx(wf.thrust_te, rel=2e-3, abs=1e-4 * abs(wf.power_te))
    assert positive >= 5 and above_one >= 1, (positive, above_one)


def test_waveform_cli_json_has_trailing_edge_keys():
    import json
    import subprocess
    out = subprocess.run([sys.executable, "-m", "solver", "waveform", "--case", "3", "--gamma", "0.85",
                          "--ue", "5.0", "--json"], capture_output=True, text=True, check=True,
                         cwd=pathlib.Path(__file__).resolve().parents[1])
    d = json.loads(out.stdout)
    _, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    for k in ("thrust_te", "power_te", "eta_te"):
        assert d[k] == pytest.approx(getattr(wf, k), rel=1e-12)
    assert d["eta"] == pytest.approx(wf.eta, rel=1e-12) and d["eta"] > 1  # the study's, unchanged
