"""The exact characteristic determinant det Z(omega) (MODEL.md section 3).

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

from ._laws import Law

__all__ = ["char_roots", "weights", "law_rows", "dets", "gain_of", "char_function"]


def _ferrari(p, q, r):
    """Roots of the depressed quartic z^4 + p z^2 + q z + r (Ferrari, complex)."""
    a2, a1, a0 = p, p * p / 4 - r, -q * q / 8  # resolvent cubic in m
    Q = (3 * a1 - a2 * a2) / 9
    R = (9 * a2 * a1 - 27 * a0 - 2 * a2 ** 3) / 54
    D = np.sqrt(Q ** 3 + R * R)
    S = np.where(np.abs(R - D) > np.abs(R + D), R - D, R + D) ** (1 / 3)
    T = np.where(S != 0, -Q / np.where(S != 0, S, 1), 0)
    rot = np.exp(2j * np.pi / 3)
    cand = np.stack([S + T, S * rot + T / rot, S / rot + T * rot], axis=-1) - a2[..., None] / 3
    m = np.take_along_axis(cand, np.argmax(np.abs(cand), axis=-1)[..., None], axis=-1)[..., 0]
    s = np.sqrt(2 * m)
    h = np.where(s != 0, q / (2 * np.where(s != 0, s, 1)), 0)
    d1 = np.sqrt(s * s - 4 * (p / 2 + m + h))
    d2 = np.sqrt(s * s - 4 * (p / 2 + m - h))
    z = np.stack([(s + d1) / 2, (s - d1) / 2, (-s + d2) / 2, (-s - d2) / 2], axis=-1)
    # the two small roots again from Vieta with the two large ones (no cancellation)
    z = np.take_along_axis(z, np.argsort(np.abs(z), axis=-1), axis=-1)
    z3, z4 = z[..., 2], z[..., 3]
    B = z3 * z4
    Bs = np.where(B != 0, B, 1)
    Dq = np.where(B != 0, r / Bs, 0)
    C = (q + (z3 + z4) * Dq) / Bs  # small pair: x^2 + C x + Dq = 0
    disc = np.sqrt(C * C - 4 * Dq)
    x1 = -(C + np.where((np.conj(C) * disc).real >= 0, 1, -1) * disc) / 2
    x2 = np.where(x1 != 0, Dq / np.where(x1 != 0, x1, 1), 0)
    return np.stack([x1, x2, z3, z4], axis=-1)


def _polish(z, p, q, r, steps=2):
    for _ in range(steps):
        f = ((z * z + p) * z + q) * z + r
        df = (4.0 * z * z + 2.0 * p) * z + q
        ok = df != 0
        z = np.where(ok, z - f / np.where(ok, df, 1.0), z)
    return z


def char_roots(omega, u_e: float, beta: float) -> np.ndarray:
    """Roots z (shape omega.shape + (4,)) of the characteristic quartic.

    Closed form (Ferrari) polished by Newton; the rare points whose residual
    stays above round-off go to the companion-matrix eigenvalues.
    """
    omega = np.asarray(omega, dtype=complex)
    shape = omega.shape
    w = omega.reshape(-1)
    p = np.full(w.shape, u_e * u_e, dtype=complex)
    q = 2j * np.sqrt(beta) * u_e * w
    r = -w * w
    with np.errstate(all="ignore"):
        z = _polish(_ferrari(p, q, r), p[:, None], q[:, None], r[:, None])
        az = np.abs(z)
        scale = az ** 4 + u_e * u_e * az ** 2 + np.abs(q)[:, None] * az + np.abs(r)[:, None]
        res = np.abs(((z * z + p[:, None]) * z + q[:, None]) * z + r[:, None])
        bad = ~np.all(res <= 1e-12 * scale, axis=-1) & np.isfinite(w)
    if np.any(bad):
        n = int(bad.sum())
        comp = np.zeros((n, 4, 4), dtype=complex)
        comp[:, 0, 1] = -p[bad]
        comp[:, 0, 2] = -q[bad]
        comp[:, 0, 3] = -r[bad]
        comp[:, 1, 0] = comp[:, 2, 1] = comp[:, 3, 2] = 1.0
        z[bad] = _polish(np.linalg.eigvals(comp), p[bad, None], q[bad, None], r[bad, None])
    return z.reshape(shape + (4,))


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


def _vandermonde(z: np.ndarray) -> np.ndarray:
    v = np.ones(z.shape[:-1], dtype=complex)
    for i in range(4):
        for j in range(i + 1, 4):
            v = v * (z[..., j] - z[..., i])
    return v


def weights(omega, u_e: float, beta: float):
    """Row-4 weights at each omega.

    Returns (z, W, logscale): z the roots (or None-like zeros at omega = 0,
    where the confluent functionals are used, see `law_rows`), W the weights
    with det Z / V = sum_n row4_n W_n * exp(logscale), logscale = sum_n
    max(Re z_n, 0) the removed column scaling (real, >= 0).
    """
    omega = np.asarray(omega, dtype=complex)
    z = char_roots(omega, u_e, beta)
    shift = np.maximum(z.real, 0.0)
    s = np.exp(-shift)
    e = np.exp(z - shift)
    top = np.stack([s, z * z * e, z ** 3 * e], axis=-2)
    with np.errstate(divide="ignore", invalid="ignore"):
        W = _cofactors(top) * s / _vandermonde(z)[..., None]
    logscale = shift.sum(axis=-1)
    zero = omega == 0
    if np.any(zero):
        W[zero] = _static_weights(u_e)
        logscale = np.where(zero, 0.0, logscale)
    return z, W, logscale


def _static_weights(u_e: float) -> np.ndarray:
    """Weights of the confluent limit omega -> 0 for the functionals of `_static_rows`."""
    if u_e == 0.0:  # z = 0 quadruple: Taylor coefficients of z^0..z^3
        top = np.array([[1, 0, 0, 0], [0, 0, 1, 1], [0, 0, 0, 1]], dtype=complex)
        norm = 1.0
    else:  # value and derivative at 0, values at +i u_e and -i u_e
        k = 1j * u_e
        top = np.array([[1, 0, 1, 1],
                        [0, 0, k ** 2 * np.exp(k), k ** 2 * np.exp(-k)],
                        [0, 0, k ** 3 * np.exp(k), -(k ** 3) * np.exp(-k)]], dtype=complex)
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


def law_rows(z: np.ndarray, omega, law: Law, gamma: float, u_e: float):
    """Row-4 entries a_n = z_n^p and b_n = z_n^q exp(z_n gamma) (shape of z).

    The columns carry the same scaling exp(-max(Re z_n, 0)) as in `weights`,
    applied there, so the rows here are the plain entries.
    """
    a = z ** law.p
    b = z ** law.q * np.exp(z * gamma)
    zero = np.asarray(omega) == 0
    if np.any(zero):
        sa, sb = _static_rows(law, gamma, u_e)
        a = np.array(a, copy=True)
        b = np.array(b, copy=True)
        a[zero] = sa
        b[zero] = sb
    return a, b


def dets(omega, law: Law, gamma: float, u_e: float, beta: float):
    """(D_a, D_b, logscale) at each omega: det Z / V = (D_a - c D_b) exp(logscale)."""
    z, W, logscale = weights(omega, u_e, beta)
    a, b = law_rows(z, omega, law, gamma, u_e)
    return (a * W).sum(axis=-1), (b * W).sum(axis=-1), logscale


def gain_of(omega, law: Law, gamma: float, u_e: float, beta: float):
    """c(omega) = D_a / D_b: the gain that makes omega an eigenfrequency."""
    da, db, _ = dets(omega, law, gamma, u_e, beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        return da / db


def char_function(omega, law: Law, gamma: float, u_e: float, beta: float, c: float):
    """det Z / V, an entire function of omega whose zeros are the eigenfrequencies."""
    da, db, logscale = dets(omega, law, gamma, u_e, beta)
    return (da - c * db) * np.exp(logscale)
