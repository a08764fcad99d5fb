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

import cmath
import math
from functools import lru_cache

import numpy as np

from ._laws import Law

__all__ = ["char_roots", "weights", "law_rows", "dets", "gain_of", "char_function"]


_RES_TOL = 1e-12  #: relative residual above which the roots come from the companion matrix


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
    with np.errstate(all="ignore"):
        q = 2j * np.sqrt(beta) * u_e * w
        r = -w * w
        z = _polish(_ferrari(p, q, r), p[:, None], q[:, None], r[:, None])
        az = np.abs(z)
        scale = az ** 4 + u_e * u_e * az ** 2 + np.abs(q)[:, None] * az + np.abs(r)[:, None]
        res = np.abs(((z * z + p[:, None]) * z + q[:, None]) * z + r[:, None])
        bad = ~np.all(res <= _RES_TOL * scale, axis=-1) & np.isfinite(w)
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


# --- scalar path for small calls ---------------------------------------------
# Newton iterations call `dets` with 1-3 points, where the ~100 numpy operations
# on tiny arrays of the vectorised path cost far more than the arithmetic.
# `_dets_small` evaluates the same formulas one point at a time in python
# complex arithmetic: Ferrari (the resolvent cubic's Cardano coefficients
# expanded for this quartic), the small pair again from Vieta, 2 Newton steps,
# the residual test and eigvals fallback of `char_roots`; the column scaling,
# row-4 cofactors and Vandermonde product of `weights`; the rows of
# `law_rows`; the confluent limit at omega = 0.  The results agree with
# `_dets_vec` to round-off.  An exact 0/0 or an overflow (degenerate points
# only) raises, and the call then takes the vectorised path, whose guarded
# formulas give the reference result; so do nan and inf omega.

_SMALL = 8  #: largest omega.size that takes the scalar path
_THIRD = 1 / 3
_IK = 0.5j * math.sqrt(3.0)  # exp(+-2 i pi / 3) = -1/2 +- _IK


@lru_cache(maxsize=64)
def _static1(law: Law, gamma: float, u_e: float):
    """(D_a, D_b) at omega = 0: the confluent limit of `weights`, `law_rows`, summed as there."""
    W = _static_weights(u_e)[None, :]
    sa, sb = _static_rows(law, gamma, u_e)
    return (complex((sa[None, :] * W).sum(axis=-1)[0]),
            complex((sb[None, :] * W).sum(axis=-1)[0]))


def _residual_bad(zs, P, q, r):
    """The test of `char_roots`: is a residual above _RES_TOL of its terms' size?"""
    aq = abs(q)
    ar = abs(r)
    for x in zs:
        y = x * x
        ay = abs(y)
        if not abs(y * (y + P) + (q * x + r)) <= _RES_TOL * (ay * (ay + P) + aq * abs(x) + ar):
            return True
    return False


def _eig_roots(P, q, r):
    """The fallback of `char_roots`: companion-matrix eigenvalues and 2 Newton steps."""
    comp = np.zeros((4, 4), dtype=complex)
    comp[0, 1], comp[0, 2], comp[0, 3] = -P, -q, -r
    comp[1, 0] = comp[2, 1] = comp[3, 2] = 1.0
    zs = []
    for x in np.linalg.eigvals(comp).tolist():
        for _ in range(2):
            y = x * x
            df = (4.0 * y + 2.0 * P) * x + q
            if df != 0:
                x = x - (y * (y + P) + (q * x + r)) / df
        zs.append(x)
    return zs


_CONSTS: dict = {}  #: (actuation, sensing, gamma, u_e, beta) -> constants of `_dets_small`


def _constants(law: Law, gamma, u_e, beta):
    """Per-call constants of `_dets_small`, or None for what it does not handle."""
    lp, lq = law.p, law.q
    try:
        gamma, u_e, beta = float(gamma), float(u_e), float(beta)
    except (TypeError, ValueError):  # arrays: vectorised path
        return None
    if lp not in (1, 2) or lq not in (0, 1, 2) or not 0.0 <= beta \
            or not (math.isfinite(gamma) and math.isfinite(u_e) and math.isfinite(beta)):
        return None
    P = u_e * u_e  # p of the quartic z^4 + p z^2 + q z + r; q = cq omega, r = -omega^2
    # Cardano Q = (3 a1 - a2^2) / 9, R = (9 a2 a1 - 27 a0 - 2 a2^3) / 54 of the resolvent
    # cubic m^3 + a2 m^2 + a1 m + a0 (`_ferrari`: a2 = p, a1 = p^2/4 - r, a0 = -q^2/8),
    # with q^2 = -4 beta p omega^2:  Q = omega^2/3 - p^2/36,  R = p^3/216 + Rk omega^2
    return (lp, lq, gamma, u_e, P, 2.0 * P, 2j * math.sqrt(beta) * u_e,
            -P * P / 36, P * P * P / 216, P * (1 / 6 - beta / 4), P / 3)


def _dets_small(omega: np.ndarray, law: Law, gamma, u_e, beta,
                sqrt=cmath.sqrt, exp=cmath.exp, rexp=math.exp, isfinite=cmath.isfinite,
                abs=abs, third=_THIRD, ik=_IK):  # (locals: faster lookups)
    """`dets` point by point in python arithmetic, or None: take the vectorised path."""
    key = (law.actuation, law.sensing, gamma, u_e, beta)
    try:
        const = _CONSTS.get(key)
    except TypeError:  # unhashable (array) parameters
        return None
    if const is None:
        const = _constants(law, gamma, u_e, beta)
        if const is None:
            return None
        if len(_CONSTS) >= 256:
            _CONSTS.clear()
        _CONSTS[key] = const
    lp, lq, gamma, u_e, P, P2, cq, Q0, R0, Rk, t = const
    out_a = []
    out_b = []
    out_l = []
    try:
        for w in omega.reshape(-1).tolist():
            if w == 0:
                a, b = _static1(law, gamma, u_e)
                out_a.append(a)
                out_b.append(b)
                out_l.append(0.0)
                continue
            if not isfinite(w):
                return None
            w2 = w * w
            r = -w2
            q = cq * w
            # --- roots (`char_roots`): Ferrari
            Q = w2 * third + Q0
            R = w2 * Rk + R0
            D = sqrt(Q * Q * Q + R * R)
            S = R - D
            T = R + D
            if not abs(S) > abs(T):
                S = T
            S = S ** third
            T = -Q / S
            A = S + T
            B = (S - T) * ik
            m = A - t  # of the 3 roots S rot^k + T / rot^k - p/3 the first largest in modulus
            am = abs(m)
            A = -0.5 * A - t
            m2 = A + B
            a2 = abs(m2)
            if a2 > am:
                m = m2
                am = a2
            m2 = A - B
            if abs(m2) > am:
                m = m2
            m = m + m  # s^2 = 2 m
            s = sqrt(m)
            B = (q + q) / s  # 4 h
            A = -m - P2  # s^2 - 4 (p/2 + m)
            d1 = 0.5 * sqrt(A - B)
            d2 = 0.5 * sqrt(A + B)
            s = 0.5 * s
            z0 = s + d1
            z1 = s - d1
            z2 = d2 - s
            z3 = -s - d2
            # the two largest in modulus, z3 (largest) and z2, as `_ferrari`'s sort
            a0 = abs(z0)
            a1 = abs(z1)
            if a1 > a0:
                z0, z1, a0, a1 = z1, z0, a1, a0
            a2 = abs(z2)
            am = abs(z3)
            if a2 > am:
                z2, z3, a2, am = z3, z2, am, a2
            if a0 > am:  # z0 the largest, then the larger of z1, z3
                z2 = z3 if am >= a1 else z1
                z3 = z0
            elif a0 > a2:
                z2 = z0
            # the two small roots again from Vieta with the two large ones
            B = z2 * z3
            Dq = r / B
            C = (q + (z2 + z3) * Dq) / B  # small pair: x^2 + C x + Dq = 0
            d1 = sqrt(C * C - 4.0 * Dq)
            z0 = C + d1
            d2 = C - d1
            if abs(d2) > abs(z0):  # i.e. Re(conj(C) disc) < 0
                z0 = d2
            z0 = -0.5 * z0
            z1 = Dq / z0
            # 2 Newton steps on each root
            y = z0 * z0
            z0 = z0 - (y * (y + P) + (q * z0 + r)) / ((4.0 * y + P2) * z0 + q)
            y = z0 * z0
            z0 = z0 - (y * (y + P) + (q * z0 + r)) / ((4.0 * y + P2) * z0 + q)
            y = z1 * z1
            z1 = z1 - (y * (y + P) + (q * z1 + r)) / ((4.0 * y + P2) * z1 + q)
            y = z1 * z1
            z1 = z1 - (y * (y + P) + (q * z1 + r)) / ((4.0 * y + P2) * z1 + q)
            y = z2 * z2
            z2 = z2 - (y * (y + P) + (q * z2 + r)) / ((4.0 * y + P2) * z2 + q)
            y = z2 * z2
            z2 = z2 - (y * (y + P) + (q * z2 + r)) / ((4.0 * y + P2) * z2 + q)
            y = z3 * z3
            z3 = z3 - (y * (y + P) + (q * z3 + r)) / ((4.0 * y + P2) * z3 + q)
            y = z3 * z3
            z3 = z3 - (y * (y + P) + (q * z3 + r)) / ((4.0 * y + P2) * z3 + q)
            y0 = z0 * z0
            y1 = z1 * z1
            y2 = z2 * z2
            y3 = z3 * z3
            # the residual test: _RES_TOL |r| is below its bound, only above it the full test
            tol = _RES_TOL * abs(r)
            if not (abs(y0 * (y0 + P) + (q * z0 + r)) <= tol
                    and abs(y1 * (y1 + P) + (q * z1 + r)) <= tol
                    and abs(y2 * (y2 + P) + (q * z2 + r)) <= tol
                    and abs(y3 * (y3 + P) + (q * z3 + r)) <= tol) \
                    and _residual_bad((z0, z1, z2, z3), P, q, r):
                z0, z1, z2, z3 = _eig_roots(P, q, r)
                y0 = z0 * z0
                y1 = z1 * z1
                y2 = z2 * z2
                y3 = z3 * z3
            # --- weights (`weights`): columns scaled by s = exp(-max(Re z, 0)),
            # rows s, z^2 e^z s, z^3 e^z s; row 4 (`law_rows`): z^p, z^q e^(gamma z)
            ls = 0.0
            h = z0.real
            if h > 0.0:
                ls += h
                s0 = rexp(-h)
                b0 = y0 * exp(z0 - h)
            else:
                s0 = 1.0
                b0 = y0 * exp(z0)
            h = z1.real
            if h > 0.0:
                ls += h
                s1 = rexp(-h)
                b1 = y1 * exp(z1 - h)
            else:
                s1 = 1.0
                b1 = y1 * exp(z1)
            h = z2.real
            if h > 0.0:
                ls += h
                s2 = rexp(-h)
                b2 = y2 * exp(z2 - h)
            else:
                s2 = 1.0
                b2 = y2 * exp(z2)
            h = z3.real
            if h > 0.0:
                ls += h
                s3 = rexp(-h)
                b3 = y3 * exp(z3 - h)
            else:
                s3 = 1.0
                b3 = y3 * exp(z3)
            c0 = z0 * b0
            c1 = z1 * b1
            c2 = z2 * b2
            c3 = z3 * b3
            M01 = b0 * c1 - c0 * b1  # 2x2 minors of rows 2, 3
            M02 = b0 * c2 - c0 * b2
            M03 = b0 * c3 - c0 * b3
            M12 = b1 * c2 - c1 * b2
            M13 = b1 * c3 - c1 * b3
            M23 = b2 * c3 - c2 * b3
            k0 = (s2 * M13 - s1 * M23 - s3 * M12) * s0  # row-4 cofactors times column scale
            k1 = (s0 * M23 - s2 * M03 + s3 * M02) * s1
            k2 = (s1 * M03 - s0 * M13 - s3 * M01) * s2
            k3 = (s0 * M12 - s1 * M02 + s2 * M01) * s3
            V = (z1 - z0) * (z2 - z0) * (z3 - z0) * (z2 - z1) * (z3 - z1) * (z3 - z2)
            if lp == 2:
                out_a.append((y0 * k0 + y1 * k1 + y2 * k2 + y3 * k3) / V)
            else:
                out_a.append((z0 * k0 + z1 * k1 + z2 * k2 + z3 * k3) / V)
            b0 = exp(gamma * z0)
            b1 = exp(gamma * z1)
            b2 = exp(gamma * z2)
            b3 = exp(gamma * z3)
            if lq == 1:
                b0 *= z0
                b1 *= z1
                b2 *= z2
                b3 *= z3
            elif lq == 2:
                b0 *= y0
                b1 *= y1
                b2 *= y2
                b3 *= y3
            b = (b0 * k0 + b1 * k1 + b2 * k2 + b3 * k3) / V
            if not (isfinite(b) and isfinite(out_a[-1])):  # inf / nan: as numpy gives them
                return None
            out_b.append(b)
            out_l.append(ls)
    except (ArithmeticError, ValueError):  # exact 0/0 or overflow: vectorised path
        return None
    n = len(out_l)
    da = np.fromiter(out_a, complex, n)
    db = np.fromiter(out_b, complex, n)
    ls = np.fromiter(out_l, float, n)
    if omega.ndim != 1:
        shape = omega.shape
        return da.reshape(shape), db.reshape(shape), ls.reshape(shape)
    return da, db, ls


def dets(omega, law: Law, gamma: float, u_e: float, beta: float):
    """(D_a, D_b, logscale) at each omega: det Z / V = (D_a - c D_b) exp(logscale).

    Up to `_SMALL` points (the Newton iterations) point by point in python
    arithmetic (`_dets_small`), more (scans) vectorised (`_dets_vec`); the two
    agree to round-off.
    """
    omega = np.asarray(omega, dtype=complex)
    if 0 < omega.size <= _SMALL and omega.ndim:  # (0-d: numpy scalars, as before)
        out = _dets_small(omega, law, gamma, u_e, beta)
        if out is not None:
            return out
    return _dets_vec(omega, law, gamma, u_e, beta)


def _dets_vec(omega, law: Law, gamma: float, u_e: float, beta: float):
    """`dets` by the vectorised path (any size; the reference for `_dets_small`)."""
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
