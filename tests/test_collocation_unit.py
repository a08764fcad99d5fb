"""Unit tests for solver._collocation (Chebyshev collocation eigenvalues)."""

import pathlib
import sys

import numpy as np
import pytest
from scipy.optimize import brentq

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from solver._collocation import (  # noqa: E402
    barycentric_row,
    chebyshev_nodes,
    collocation_eigenvalues,
    differentiation_matrices,
)

ACTUATIONS = ("moment", "angle")
SENSINGS = ("curvature", "slope", "displacement")
LAWS = [(a, s) for a in ACTUATIONS for s in SENSINGS]

PINNED_3SF = [15.4, 50.0, 104, 178, 272, 386, 519, 672, 844, 1037]
CANTILEVER_3SF = [3.52, 22.0, 61.7, 121, 200, 299, 417, 555, 713, 891]


def pinned_exact(k):
    """omega = lambda^2, tan(lambda) = tanh(lambda), lambda in ((j+1)pi, (j+1)pi + pi/2)."""
    g = lambda x: np.tan(x) - np.tanh(x)  # noqa: E731
    return np.array([brentq(g, (j + 1) * np.pi + 1e-9, (j + 1.5) * np.pi - 1e-9, xtol=1e-15) ** 2
                     for j in range(k)])


def cantilever_exact(k):
    """omega = lambda^2, 1 + cos(lambda) cosh(lambda) = 0, lambda in (j pi, (j+1) pi)."""
    g = lambda x: 1.0 + np.cos(x) * np.cosh(x)  # noqa: E731
    return np.array([brentq(g, j * np.pi + 1e-9, (j + 1) * np.pi - 1e-9, xtol=1e-15) ** 2
                     for j in range(k)])


def positive_real(w, tol=1e-6):
    """Sorted real parts of the eigenvalues on the nonnegative real axis, omega > 0.1."""
    w = w[(np.abs(w.imag) <= tol * np.maximum(1.0, np.abs(w))) & (w.real > 0.1)]
    return np.sort(w.real)


def beam_residual(omega, actuation, sensing, gamma, u_e, c, beta):
    """Smallest singular value of the normalised 4x4 BC matrix of the exact solution
    f = sum_k A_k exp(r_k u), r_k roots of r^4 + u_e^2 r^2 + 2i sqrt(beta) u_e omega r - omega^2."""
    r = np.roots([1.0, 0.0, u_e**2, 2j * np.sqrt(beta) * u_e * omega, -omega**2])
    ka = {"moment": 2, "angle": 1}[actuation]
    kb = {"curvature": 2, "slope": 1, "displacement": 0}[sensing]
    e1, eg = np.exp(r), np.exp(r * gamma)
    A = np.array([np.ones(4), r**2 * e1, r**3 * e1, r**ka - c * r**kb * eg])
    A = A / np.linalg.norm(A, axis=0)
    A = A / np.linalg.norm(A, axis=1, keepdims=True)
    return np.linalg.svd(A, compute_uv=False)[-1]


# --------------------------------------------------------------------------- building blocks

def test_differentiation_matrices_exact_on_polynomials():
    n = 20
    u = chebyshev_nodes(n)
    D = differentiation_matrices(n)
    f = u**7
    derivs = [u**7, 7 * u**6, 42 * u**5, 210 * u**4, 840 * u**3]
    for k in range(5):
        np.testing.assert_allclose(D[k] @ f, derivs[k], atol=1e-8 * np.abs(derivs[k]).max())


def test_barycentric_row_interpolates():
    n = 16
    u = chebyshev_nodes(n)
    for g in (0.123, 0.5, 1.0, 0.98):
        w = barycentric_row(n, g)
        np.testing.assert_allclose(w @ np.cos(3 * u), np.cos(3 * g), atol=1e-12)
    np.testing.assert_array_equal(barycentric_row(n, 1.0), np.eye(n + 1)[0])


# --------------------------------------------------------------------------- u_e = 0, c = 0

@pytest.mark.parametrize("sensing", SENSINGS)
def test_pinned_free(sensing):
    w = collocation_eigenvalues("moment", sensing, 0.37, 0.0, 0.0, 0.3, n=48)
    # rigid rotation: double eigenvalue at 0
    assert np.sum(np.abs(w) < 1e-8) == 2
    pos = positive_real(w)
    np.testing.assert_allclose(pos[:10], PINNED_3SF, rtol=5e-3)
    assert float(f"{pos[0]:.3g}") == 15.4 and float(f"{pos[9]:.4g}") == 1037
    exact = pinned_exact(11)
    np.testing.assert_allclose(pos[:11], exact, rtol=1e-8)
    # the six lowest to 1e-10: spectral accuracy at n = 48, above the rounding of the eigensolver,
    # which depends on the CPU's LAPACK kernels (the sixth: 1.9e-11 on an AMD EPYC, below 1e-11
    # on the machine where 1e-11 was first asserted)
    np.testing.assert_allclose(pos[:6], exact[:6], rtol=1e-10)


@pytest.mark.parametrize("sensing", SENSINGS)
def test_cantilever(sensing):
    w = collocation_eigenvalues("angle", sensing, 0.81, 0.0, 0.0, 0.3, n=48)
    assert np.all(np.abs(w) > 1.0)
    pos = positive_real(w)
    np.testing.assert_allclose(pos[:10], CANTILEVER_3SF, rtol=5e-3)
    exact = cantilever_exact(10)
    np.testing.assert_allclose(pos[:10], exact, rtol=1e-8)
    # as for the pinned beam, 1e-10: the sixth differs by 1.2e-11 on another AMD EPYC
    np.testing.assert_allclose(pos[:6], exact[:6], rtol=1e-10)


@pytest.mark.parametrize("n", [32, 40, 48, 56, 64])
def test_accuracy_vs_n(n):
    pos = positive_real(collocation_eigenvalues("moment", "slope", 0.5, 0.0, 0.0, 0.3, n=n))
    np.testing.assert_allclose(pos[:11], pinned_exact(11), rtol=1e-8)
    pos = positive_real(collocation_eigenvalues("angle", "slope", 0.5, 0.0, 0.0, 0.3, n=n))
    np.testing.assert_allclose(pos[:10], cantilever_exact(10), rtol=1e-8)


def test_differentiation_method_consistent():
    """The classical D^k row-replacement scheme agrees, to its (lower) accuracy."""
    pos = positive_real(collocation_eigenvalues("angle", "slope", 0.5, 0.0, 0.0, 0.3, n=32,
                                                method="differentiation"))
    np.testing.assert_allclose(pos[:8], cantilever_exact(8), rtol=1e-6)
    pos = positive_real(collocation_eigenvalues("moment", "slope", 0.5, 0.0, 0.0, 0.3, n=32,
                                                method="differentiation"))
    np.testing.assert_allclose(pos[:8], pinned_exact(8), rtol=1e-6)


# --------------------------------------------------------------------------- general cases

def _random_cases(seed=1234, per_law=4):
    rng = np.random.default_rng(seed)
    for a, s in LAWS:
        for _ in range(per_law):
            yield a, s, rng.uniform(0.1, 1.0), rng.uniform(0.0, 10.0), rng.uniform(-5, 5), \
                rng.uniform(0.05, 0.95)


@pytest.mark.parametrize("method", ["integral", "differentiation"])
def test_symmetry_minus_conj(method):
    for a, s, g, ue, c, b in _random_cases():
        w = collocation_eigenvalues(a, s, g, ue, c, b, n=40, method=method)
        assert w.size > 0
        mirror = -np.conj(w)
        d = np.abs(mirror[:, None] - w[None, :]).min(axis=1)
        assert np.all(d <= 1e-10 * np.maximum(1.0, np.abs(w))), (a, s, g, ue, c, b)


def test_sorted_and_bound():
    w = collocation_eigenvalues("angle", "displacement", 0.3, 3.0, -2.0, 0.4, n=40)
    order = np.lexsort((w.imag, w.real))
    np.testing.assert_array_equal(order, np.arange(w.size))
    wb = collocation_eigenvalues("angle", "displacement", 0.3, 3.0, -2.0, 0.4, n=40, bound=200.0)
    assert np.all(np.abs(wb) <= 200.0)
    np.testing.assert_allclose(np.sort_complex(wb), np.sort_complex(w[np.abs(w) <= 200.0]))
    assert np.all(np.isfinite(w))


def test_against_exponential_solution():
    """With flow and feedback, low eigenvalues annihilate the exact 4x4 BC determinant."""
    for a, s, g, ue, c, b in _random_cases(seed=7, per_law=2):
        w = collocation_eigenvalues(a, s, g, ue, c, b, n=48, bound=300.0)
        w = w[np.abs(w) > 1e-3]
        assert w.size >= 4
        for om in w:
            here = beam_residual(om, a, s, g, ue, c, b)
            off = beam_residual(om * (1 + 1e-6), a, s, g, ue, c, b)
            # here/off ~ relative error / 1e-6: certify < 1e-8 (|omega| <= 100) or < 1e-7
            tol = 1e-2 if abs(om) <= 100 else 1e-1
            assert here < tol * off, (a, s, g, ue, c, b, om, here, off)


@pytest.mark.parametrize("gamma", [1.0, 0.5, 0.5 * (1 + np.cos(np.pi * 7 / 48))])
def test_gamma_on_node(gamma):
    """gamma at a Chebyshev node (n = 48) matches a nearby off-node gamma continuously."""
    w0 = collocation_eigenvalues("moment", "curvature", gamma, 2.0, 1.5, 0.3, n=48, bound=100)
    w1 = collocation_eigenvalues("moment", "curvature", gamma - 1e-9, 2.0, 1.5, 0.3, n=48,
                                 bound=100)
    assert w0.size == w1.size
    np.testing.assert_allclose(w0, w1, atol=1e-6)


def test_flow_convergence_in_n():
    ref = collocation_eigenvalues("moment", "slope", 0.5, 5.0, 0.0, 0.3, n=96, bound=400)
    for n in (32, 48, 64):
        w = collocation_eigenvalues("moment", "slope", 0.5, 5.0, 0.0, 0.3, n=n, bound=400)
        assert w.size == ref.size
        np.testing.assert_allclose(w, ref, rtol=1e-8, atol=1e-10)


def test_no_spurious_eigenvalues():
    """Everything returned at n = 48 is reproduced at n = 64 (no spurious values),
    and nothing beyond the resolved range |omega| <= 2 n^2 is returned."""
    for a, s, g, ue, c, b in _random_cases(seed=99, per_law=3):
        w = collocation_eigenvalues(a, s, g, ue, c, b, n=48)
        assert np.all(np.abs(w) <= 2 * 48**2)
        ref = collocation_eigenvalues(a, s, g, ue, c, b, n=64)
        d = np.abs(w[:, None] - ref[None, :]).min(axis=1) / (1 + np.abs(w))
        assert np.all(d < 1e-4), (a, s, g, ue, c, b, w[d >= 1e-4])
        assert np.all(d[np.abs(w) < 500] < 1e-6), (a, s, g, ue, c, b)
        assert np.all(d[np.abs(w) < 50] < 1e-8), (a, s, g, ue, c, b)
