"""Tests of the characteristic determinant solver._det (docs/model.md section 3).

Provenance of every reference value is given next to it.  Values printed by the
solver are never used as expected values.
"""
import itertools
import pathlib
import sys

import numpy as np
import pytest
from scipy.optimize import brentq, linear_sum_assignment

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

import solver  # noqa: E402
import solver._det as det  # noqa: E402
from solver import Law  # noqa: E402

BETA = solver.BETA_REF
LAWS = [Law(a, s) for a in solver.ACTUATIONS for s in solver.SENSINGS]
LAW_IDS = [f"{law.actuation}-{law.sensing}" for law in LAWS]
P = {"moment": 2, "angle": 1}  # docs/model.md: a_n = z^2 (moment) or z (angle)
Q = {"curvature": 2, "slope": 1, "displacement": 0}  # b_n = z^q e^{z gamma}


def pinned_exact(k):
    """omega = lambda^2, tan(lambda) = tanh(lambda), lambda in (j pi, j pi + pi/2), j = 1..k
    (written as sin(1 + e^-2x) - cos(1 - e^-2x) = 0: same roots, no poles)."""
    g = lambda x: np.sin(x) * (1 + np.exp(-2 * x)) - np.cos(x) * (1 - np.exp(-2 * x))
    return np.array([brentq(g, j * np.pi + 1e-9, j * np.pi + np.pi / 2 - 1e-9,
                            xtol=1e-15, rtol=1e-15) ** 2 for j in range(1, k + 1)])


def cantilever_exact(k):
    """omega = lambda^2, 1 + cos(lambda) cosh(lambda) = 0, lambda in (j pi, (j+1) pi)."""
    g = lambda x: np.cos(x) + 1.0 / np.cosh(x)
    return np.array([brentq(g, j * np.pi + 1e-9, (j + 1) * np.pi - 1e-9,
                            xtol=1e-15, rtol=1e-15) ** 2 for j in range(k)])


def random_omegas(rng, n, lo=-2, hi=3):
    return 10 ** rng.uniform(lo, hi, n) * np.exp(1j * rng.uniform(-np.pi, np.pi, n))


# --------------------------------------------------------------------------- roots

U_ES = [0.0, 1e-8, 0.3, 1.0, 5.0, 8.99, 18.12, 25.0, 40.0]


@pytest.mark.parametrize("u_e", U_ES)
@pytest.mark.parametrize("beta", [BETA, 0.3])
def test_char_roots_residual_and_numpy_roots(u_e, beta):
    rng = np.random.default_rng(int(1000 * u_e) + int(100 * beta))
    mag = 10 ** rng.uniform(-10, np.log10(2000), 150)
    # complex omegas, plus real, imaginary and negative real ones
    w = np.concatenate([mag * np.exp(1j * rng.uniform(-np.pi, np.pi, 150)),
                        mag[:30], 1j * mag[30:60], -mag[60:90], -1j * mag[90:120]])
    z = det.char_roots(w, u_e, beta)
    assert z.shape == w.shape + (4,)
    p, q, r = u_e ** 2, 2j * np.sqrt(beta) * u_e * w, -w * w
    az = np.abs(z)
    scale = az ** 4 + p * az ** 2 + np.abs(q)[:, None] * az + np.abs(r)[:, None]
    res = np.abs(((z * z + p) * z + q[:, None]) * z + r[:, None])
    assert np.all(res <= 1e-12 * scale)
    # independent: numpy.roots (companion eigenvalues), compared as sets
    for i in range(w.size):
        ref = np.roots([1.0, 0.0, p, q[i], r[i]])
        cost = np.abs(z[i][:, None] - ref[None, :])
        a, b = linear_sum_assignment(cost)
        assert cost[a, b].max() <= 1e-9 * np.abs(ref).max(), (w[i], z[i], ref)


@pytest.mark.parametrize("u_e", U_ES)
@pytest.mark.parametrize("beta", [BETA, 0.3, 1e-6, 0.999999])
def test_scan_roots_in_real_arithmetic(u_e, beta):
    """The scan's roots at real omega > 0 (z = i y, a quartic in y with real coefficients,
    _kernel.scan_parts) to the same residual test as char_roots, equal to char_roots'
    roots as sets to 1e-9 of the largest (both are within round-off of the exact roots, which
    near a double root are ill-conditioned), and D_a, z^q W as from char_roots' roots."""
    from solver import _kernel
    rng = np.random.default_rng(int(1000 * u_e) + int(1e4 * beta))
    w = np.concatenate([10 ** rng.uniform(-8, np.log10(3000), 400),
                        solver._engine.scan_grid(LAWS[3], 14)])  # cantilever's grid
    rows = _kernel.rows_for(2, 1, u_e, beta)
    pp, cq = rows.P, rows.cq
    z, Da, Bq = _kernel.scan_parts(w, rows)
    q, r = cq * w, -w * w
    az = np.abs(z)
    scale = az ** 4 + pp * az ** 2 + np.abs(q)[:, None] * az + np.abs(r)[:, None]
    assert np.all(np.abs(((z * z + pp) * z + q[:, None]) * z + r[:, None]) <= 1e-12 * scale)
    ref = det.char_roots(w, u_e, beta)
    cost = np.abs(z[:, :, None] - ref[:, None, :])
    worst = max(cost[i][linear_sum_assignment(cost[i])].max() / np.abs(ref[i]).max()
                for i in range(w.size))
    assert worst <= 1e-9
    W, _ = _kernel.weights_many(ref, w + 0j, rows)
    np.testing.assert_allclose(Da, (ref ** 2 * W).sum(-1), rtol=1e-7, atol=1e-12 * np.abs(Da).max())


def test_char_roots_analytic_u_e_zero():
    """Analytic: at u_e = 0 the quartic is z^4 = omega^2, roots sqrt(omega) * (1, i, -1, -i)."""
    w = np.array([1.0, 15.4, 3.0 - 2.0j, 1e-8j])
    z = det.char_roots(w, 0.0, BETA)
    for wi, zi in zip(w, z):
        s = np.sqrt(wi)
        ref = s * np.array([1, 1j, -1, -1j])
        cost = np.abs(zi[:, None] - ref[None, :])
        a, b = linear_sum_assignment(cost)
        assert cost[a, b].max() <= 1e-12 * abs(s)


def test_char_roots_share_shape():
    w = np.array([[1.0, 2.0j], [3.0, 4.0 + 1j]])
    z = det.char_roots(w, 2.0, BETA)
    assert z.shape == (2, 2, 4)
    np.testing.assert_array_equal(z[1, 1], det.char_roots(np.array([4.0 + 1j]), 2.0, BETA)[0])


# --------------------------------------------------------------------------- determinant

@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_dets_against_direct_determinant(law):
    """Independent: det Z built directly from numpy.roots and divided by the Vandermonde
    product equals (D_a - c D_b) exp(logscale) (docs/model.md section 3, |omega| moderate so the
    unscaled matrix does not overflow)."""
    rng = np.random.default_rng(7 + LAWS.index(law))
    p, qq = P[law.actuation], Q[law.sensing]
    for _ in range(20):
        w = complex(random_omegas(rng, 1, -1, 2.3)[0])
        u_e, gamma, c = rng.uniform(0, 15), rng.uniform(0.1, 1.0), rng.uniform(-5, 5)
        z = np.roots([1.0, 0.0, u_e ** 2, 2j * np.sqrt(BETA) * u_e * w, -w * w])
        e = np.exp(z)
        Z = np.array([np.ones(4), z ** 2 * e, z ** 3 * e, z ** p - c * z ** qq * np.exp(z * gamma)])
        V = np.prod([z[j] - z[i] for i in range(4) for j in range(i + 1, 4)])
        ref = np.linalg.det(Z) / V
        got = det.char_function(np.array([w]), law, gamma, u_e, BETA, c)[0]
        # tolerance: round-off of the direct determinant, relative to its largest term
        size = np.prod(np.abs(Z).max(axis=0)) * 24 / abs(V)
        assert abs(got - ref) <= 1e-10 * size, (w, u_e, gamma, c, got, ref)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_dets_permutation_invariant(law, monkeypatch):
    """docs/model.md: D_a and D_b (det / Vandermonde) are symmetric in the roots: the same for
    all 24 orderings of char_roots."""
    rng = np.random.default_rng(11 + LAWS.index(law))
    w = random_omegas(rng, 25)
    gamma, u_e = rng.uniform(0.1, 1.0), rng.uniform(0.0, 20.0)
    da0, db0, ls0 = det.dets(w, law, gamma, u_e, BETA)
    original = det.char_roots
    for perm in itertools.permutations(range(4)):
        monkeypatch.setattr(det, "char_roots",
                            lambda om, ue, b, perm=list(perm): original(om, ue, b)[..., perm])
        da, db, ls = det.dets(w, law, gamma, u_e, BETA)
        np.testing.assert_allclose(da, da0, rtol=1e-10)
        np.testing.assert_allclose(db, db0, rtol=1e-10)
        np.testing.assert_allclose(ls, ls0, rtol=1e-13, atol=1e-13)
    monkeypatch.undo()
    # the monkeypatch really reorders (the test could fail)
    assert not np.array_equal(original(w, u_e, BETA)[..., [1, 0, 2, 3]], original(w, u_e, BETA))


def test_logscale_is_column_scaling():
    """logscale = sum_n max(Re z_n, 0) (the documented column scaling), real and >= 0."""
    rng = np.random.default_rng(5)
    w = random_omegas(rng, 30)
    z, W, ls = det.weights(w, 6.0, BETA)
    np.testing.assert_allclose(ls, np.maximum(z.real, 0).sum(axis=-1), rtol=1e-14)
    assert np.all(ls >= 0)


# --------------------------------------------------------------------------- omega = 0 limit

@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
@pytest.mark.parametrize("u_e", [0.0, 0.5, 3.0, 8.0, 15.0])
@pytest.mark.parametrize("gamma", [0.3, 0.9, 1.0])
def test_confluent_limit_continuous(law, u_e, gamma):
    """The omega = 0 confluent values are the limit of the omega != 0 ones: D exp(logscale)
    and the gain c = D_a / D_b at omega = 0 vs 1e-6 (real, imaginary, negative)."""
    w = np.array([0.0, 1e-6, 1e-6j, -1e-6, -1e-6j])
    da, db, ls = det.dets(w, law, gamma, u_e, BETA)
    fa, fb = da * np.exp(ls), db * np.exp(ls)
    # scale of the functions near 0: their size at |omega| = 1
    da1, db1, ls1 = det.dets(np.array([1.0, 1j]), law, gamma, u_e, BETA)
    sa, sb = np.abs(da1 * np.exp(ls1)).max(), np.abs(db1 * np.exp(ls1)).max()
    if law.sensing == "curvature" and gamma == 1.0:
        # analytic: b_n = z_n^2 e^{z_n} is row 2, so D_b = 0 identically
        assert np.all(np.abs(fb) <= 1e-12 * sa) and sb <= 1e-12 * sa
        return
    for f, s in ((fa, sa), (fb, sb)):
        if f[0] != 0:
            assert np.all(np.abs(f - f[0]) <= 1e-4 * abs(f[0])), f
        else:  # a zero at omega = 0: the values at |omega| = 1e-6 are O(1e-6) of the scale
            assert np.all(np.abs(f) <= 1e-5 * s), (f, s)
    if fb[0] != 0:
        g = fa / fb
        order = solver.gain_bound(law) / 100
        assert np.all(np.abs(g - g[0]) <= 1e-4 * max(abs(g[0]), order)), g
        # analytic static gains (the static solution is f = u, docs/model.md's basis 1, u,
        # cos(u_e u), sin(u_e u) with a free end forces the trigonometric part to 0):
        # moment: f''(0) = 0 -> c = 0; angle-slope: 1 = c * 1; angle-displacement 1 = c gamma
        expected = {("moment", "slope"): 0.0, ("moment", "displacement"): 0.0,
                    ("angle", "slope"): 1.0, ("angle", "displacement"): 1.0 / gamma}
        assert abs(g[0] - expected[(law.actuation, law.sensing)]) <= 1e-12 * (1 + abs(g[0]))
    else:
        # analytic: f = u has f''(gamma) = 0, so curvature sensing has D_b(0) = 0
        assert law.sensing == "curvature"


def test_rigid_rotation_zero_at_omega_zero():
    """Analytic: f = u is a mode at omega = 0 for every u_e (moment laws, c = 0): D_a(0) = 0;
    moment-curvature keeps it for every c: D_b(0) = 0 too."""
    for u_e in (0.0, 2.0, 9.5):
        for s in solver.SENSINGS:
            da, db, _ = det.dets(np.array([0.0]), Law("moment", s), 0.6, u_e, BETA)
            assert da[0] == 0
            if s == "curvature":
                assert db[0] == 0
            else:
                assert db[0] != 0


# --------------------------------------------------------------------------- natural frequencies

@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_natural_frequencies_are_zeros_of_D_a(law):
    """At u_e = 0, c = 0: D_a vanishes at the exact pinned-free (tan = tanh) or cantilever
    (1 + cos cosh = 0) frequencies, and not 0.1 % away from them."""
    exact = pinned_exact(10) if law.actuation == "moment" else cantilever_exact(10)
    da, _, ls = det.dets(exact, law, 0.5, 0.0, BETA)
    da2, _, ls2 = det.dets(exact * (1 + 1e-3), law, 0.5, 0.0, BETA)
    ratio = np.abs(da * np.exp(ls - ls2)) / np.abs(da2)
    assert np.all(ratio < 1e-8), ratio
    # and D_a changes sign across each root along the real axis (simple zeros)
    lo, _, _ = det.dets(exact * (1 - 1e-3), law, 0.5, 0.0, BETA)
    assert np.all(np.sign(lo.real) != np.sign(da2.real))


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_gain_of_is_the_gain_that_makes_omega_a_root(law):
    """docs/model.md: det Z is affine in c, so char_function(w, c(w)) = 0 with c = gain_of(w)."""
    rng = np.random.default_rng(31 + LAWS.index(law))
    w = random_omegas(rng, 20, -1, 2.5)
    gamma, u_e = 0.73, 4.2
    c = det.gain_of(w, law, gamma, u_e, BETA)
    da, db, ls = det.dets(w, law, gamma, u_e, BETA)
    np.testing.assert_allclose(da - c * db, 0, atol=1e-12 * np.abs(da).max())
    # affine in c: F(c) = F(0) - c D_b e^ls
    f0 = det.char_function(w, law, gamma, u_e, BETA, 0.0)
    f2 = det.char_function(w, law, gamma, u_e, BETA, 2.0)
    np.testing.assert_allclose(f2, f0 - 2.0 * db * np.exp(ls), rtol=1e-12)
