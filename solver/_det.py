"""The exact characteristic determinant det Z(omega) (docs/model.md section 3).

For v = f(u) exp(i omega tau), f = sum_n A_n exp(z_n u) with z_n the roots of

    z^4 + u_e^2 z^2 + 2 i sqrt(beta) u_e omega z - omega^2 = 0 .

Z has rows 1, z^2 e^z, z^3 e^z and a_n - c b_n. Expanding along row 4,

    det Z / V = D_a - c D_b,   D_a = sum_n a_n W_n,   D_b = sum_n b_n W_n,

where W_n is the cofactor of row 4 (columns scaled by exp(-max(Re z_n, 0)))
divided by the Vandermonde product V = prod_{i<j} (z_j - z_i).  The W_n depend
only on (u_e, omega, beta), so they are shared across laws, gamma and c; D_a
and D_b are symmetric in the roots and free of the false zeros at repeated
roots.  At omega = 0 (z = 0 double) the confluent limit is used: the static
basis 1, u, exp(+-i u_e u).
"""
from __future__ import annotations

import numpy as np

from . import _kernel
from ._laws import Law

__all__ = ["char_roots", "weights", "static_dets", "dets", "gain_of", "char_function"]


def char_roots(omega, u_e: float, beta: float) -> np.ndarray:
    """Roots z (shape omega.shape + (4,)) of the characteristic quartic.

    Closed form (Ferrari) polished by Newton; the rare points whose residual
    stays above round-off go to Aberth-Ehrlich iterations (`_kernel.roots1`).
    """
    omega = np.asarray(omega, dtype=complex)
    z = _kernel.roots_many(omega.reshape(-1), _kernel.rows_for(0, 0, u_e, beta))
    return z.reshape(omega.shape + (4,))


def _cofactors(top: np.ndarray) -> np.ndarray:
    """Cofactors of row 4 of a 4x4 matrix given its first three rows (..., 3, 4)."""
    cols = [(1, 2, 3), (0, 2, 3), (0, 1, 3), (0, 1, 2)]
    out = np.empty(top.shape[:-2] + (4,), dtype=complex)
    for n, (i, j, k) in enumerate(cols):
        a, b, c = top[..., :, i], top[..., :, j], top[..., :, k]
        det3 = (a[..., 0] * (b[..., 1] * c[..., 2] - b[..., 2] * c[..., 1])
                - b[..., 0] * (a[..., 1] * c[..., 2] - a[..., 2] * c[..., 1])
                + c[..., 0] * (a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]))
        out[..., n] = det3 if n % 2 == 1 else -det3  # (-1)^(4+n), n = 1..4
    return out


def weights(omega, u_e: float, beta: float, end=None):
    """Row-4 weights at each omega.

    Returns (z, W, logscale): z the roots (or None-like zeros at omega = 0,
    where the confluent functionals are used, see `static_dets`), W the weights
    with det Z / V = sum_n row4_n W_n * exp(logscale), logscale = sum_n
    max(Re z_n, 0) the removed column scaling (real, >= 0); rows 2 and 3 those of the
    end body `end` (docs/model.md section 8; None: the free end).
    """
    omega = np.asarray(omega, dtype=complex)
    rows = _kernel.rows_for(0, 0, u_e, beta, end)
    z = _kernel.roots_many(omega.reshape(-1), rows).reshape(omega.shape + (4,))
    W, logscale = _kernel.weights_many(z.reshape(-1, 4), omega.reshape(-1), rows)
    W, logscale = W.reshape(z.shape), logscale.reshape(omega.shape)
    zero = omega == 0
    if np.any(zero):
        W[zero] = _static_weights(u_e, _phi(end))
        logscale = np.where(zero, 0.0, logscale)
    return z, W, logscale


def _phi(end) -> float:
    """The end-force coefficient phi of an end body (0 for None)."""
    return 0.0 if end is None else float(end.phi)


def _static_weights(u_e: float, phi: float = 0.0) -> np.ndarray:
    """Weights of the confluent limit omega -> 0 for the functionals of `_static_rows`.

    The basis 1, u, exp(+-i u_e u) of the static problem; rows f(0), f''(1) and
    f'''(1) + phi u_e^2 f'(1) (the end rows of docs/model.md section 8 at omega = 0: the
    end body's inertia drops out, its end force phi u_e^2 f'(1) stays).
    """
    if u_e == 0.0:  # z = 0 quadruple: Taylor coefficients of z^0..z^3 (phi u_e^2 = 0)
        top = np.array([[1, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]], dtype=complex)
        norm = 1.0
    else:  # value and derivative at 0, values at +i u_e and -i u_e
        k = 1j * u_e
        if phi == 0.0:
            row3 = [0, 0, k ** 3 * np.exp(k), -(k ** 3) * np.exp(-k)]
        else:  # f'''(1) + phi u_e^2 f'(1) of 1, u, exp(k u), exp(-k u)
            load = phi * u_e ** 2
            row3 = [0, load, (k ** 3 + load * k) * np.exp(k), -(k ** 3 + load * k) * np.exp(-k)]
        top = np.array([[1, 0, 1, 1],
                        [0, 0, k ** 2 * np.exp(k), k ** 2 * np.exp(-k)],
                        row3], dtype=complex)
        norm = -2j * u_e ** 5
    return _cofactors(top) / norm


def _static_rows(law: Law, gamma: float, u_e: float):
    """Row-4 functionals of a(z) = z^p and b(z) = z^q exp(gamma z) at omega = 0."""
    p, q = law.p, law.q
    if u_e == 0.0:
        from math import factorial
        a = np.array([1.0 if j == p else 0.0 for j in range(4)], dtype=complex)
        b = np.array([gamma ** (j - q) / factorial(j - q) if j >= q else 0.0
                      for j in range(4)], dtype=complex)
        return a, b
    k = 1j * u_e
    a = np.array([1.0 if p == 0 else 0.0, 1.0 if p == 1 else 0.0, k ** p, (-k) ** p])
    b0 = 1.0 if q == 0 else 0.0
    b1 = {0: gamma, 1: 1.0, 2: 0.0}[q]
    b = np.array([b0, b1, k ** q * np.exp(k * gamma), (-k) ** q * np.exp(-k * gamma)])
    return a.astype(complex), b.astype(complex)


def static_dets(law: Law, gamma, u_e: float, end=None):
    """(D_a, D_b) at omega = 0 (the confluent limit of `weights` and the rows a_n, b_n), per gamma,
    with the end body `end` (None: the free end)."""
    g = np.atleast_1d(np.asarray(gamma, dtype=float))
    W = _static_weights(u_e, _phi(end))
    if u_e == 0.0:
        out = np.array([[(r * W).sum() for r in _static_rows(law, float(x), u_e)] for x in np.unique(g)])
        idx = np.searchsorted(np.unique(g), g)
        return out[idx, 0], out[idx, 1]
    # the rows of _static_rows at every gamma at once: a does not depend on gamma
    a, _ = _static_rows(law, 0.0, u_e)
    q, k = law.q, 1j * u_e
    b = np.empty(g.shape + (4,), dtype=complex)
    b[:, 0] = 1.0 if q == 0 else 0.0
    b[:, 1] = g if q == 0 else (1.0 if q == 1 else 0.0)
    b[:, 2] = k ** q * np.exp(k * g)
    b[:, 3] = (-k) ** q * np.exp(-k * g)
    da = (a * W).sum()
    return np.full(g.shape, da), b[:, 0] * W[0] + b[:, 1] * W[1] + b[:, 2] * W[2] + b[:, 3] * W[3]


def dets(omega, law: Law, gamma, u_e: float, beta: float, end=None):
    """(D_a, D_b, logscale) at each omega: det Z / V = (D_a - c D_b) exp(logscale).

    gamma is one sensor position or one per omega (same shape); end the end body (None: the
    free end).  Point by point in compiled code (`_kernel.det_from_roots`), any size.
    """
    omega = np.asarray(omega, dtype=complex)
    w = omega.reshape(-1)
    g = np.asarray(gamma, dtype=float).reshape(-1)
    rows = _kernel.rows_for(law.p, law.q, u_e, beta, end)
    z = _kernel.roots_many(w, rows)
    da, db, ls = _kernel.dets_from_roots(z, w, g, rows)
    zero = w == 0
    if zero.any():
        da[zero], db[zero] = static_dets(law, g if g.size == 1 else g[zero], u_e, end)
        ls[zero] = 0.0
    shape = omega.shape
    return da.reshape(shape), db.reshape(shape), ls.reshape(shape)


def gain_of(omega, law: Law, gamma: float, u_e: float, beta: float, end=None):
    """c(omega) = D_a / D_b: the gain that makes omega an eigenfrequency."""
    da, db, _ = dets(omega, law, gamma, u_e, beta, end)
    with np.errstate(divide="ignore", invalid="ignore"):
        return da / db


def char_function(omega, law: Law, gamma: float, u_e: float, beta: float, c: float, end=None):
    """det Z / V, an entire function of omega whose zeros are the eigenfrequencies."""
    da, db, logscale = dets(omega, law, gamma, u_e, beta, end)
    return (da - c * db) * np.exp(logscale)
