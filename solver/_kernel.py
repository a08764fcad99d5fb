"""Compiled kernels of the engine: the characteristic determinant and the neutral-method loops.

One implementation of det Z / V (MODEL.md section 3, formulas in `_det`) point by
point in compiled code (numba, machine code cached on disk next to this file, so
only the first import after an install compiles), and the loops of the neutral
method built on it: the scan of H = Im(D_a conj(D_b)) over the omega grid, the
polish of its zeros, and the follow-back of a neutral point to c = 0.

Conventions of every kernel: a law enters as the exponents (lp, lq) of
a_n = z^lp and b_n = z^lq exp(gamma z); the quartic z^4 + P z^2 + cq omega z -
omega^2 by P = u_e^2 and cq = 2 i sqrt(beta) u_e; at omega = 0 (the confluent
limit, computed in `_det`) the values da0, db0 are passed in.  Division by zero
gives inf/nan as in numpy (error_model="numpy"); callers flag non-finite values.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

_JIT = dict(cache=True, nogil=True, error_model="numpy")
_RES_TOL = 1e-12  #: relative residual above which the roots come from the companion matrix
_ROT = complex(-0.5, 0.5 * math.sqrt(3.0))  #: exp(2 i pi / 3)

# follow-back status
OK, LOST, AXIS = 0, 1, 2


@njit(**_JIT)
def _div(a, b):
    """a / b for complex b, nan where b = 0 (numba's complex division raises there)."""
    if b == 0:
        return complex(np.nan, np.nan)
    return a / b


@njit(**_JIT)
def _ipow(z, n):
    """z ** n for n = 0..3 by multiplication."""
    if n == 0:
        return 1.0 + 0j
    if n == 1:
        return z
    if n == 2:
        return z * z
    return z * z * z


@njit(**_JIT)
def _newton2(z, P, q, r):
    for _ in range(2):
        df = (4.0 * z * z + 2.0 * P) * z + q
        if df != 0:
            z = z - (((z * z + P) * z + q) * z + r) / df
    return z


@njit(**_JIT)
def roots1(w, P, cq):
    """The 4 roots of z^4 + P z^2 + cq w z - w^2 (Ferrari, small pair from Vieta, 2 Newton
    steps; the companion-matrix eigenvalues where a residual stays above round-off)."""
    p = complex(P)
    q = cq * w
    r = -w * w
    a2, a1, a0 = p, p * p / 4 - r, -q * q / 8  # resolvent cubic in m
    Q = (3 * a1 - a2 * a2) / 9
    R = (9 * a2 * a1 - 27 * a0 - 2 * a2 * a2 * a2) / 54
    D = np.sqrt(Q * Q * Q + R * R)
    S = R - D if abs(R - D) > abs(R + D) else R + D
    S = S ** (1.0 / 3.0)
    T = -Q / S if S != 0 else 0j
    m = S + T - a2 / 3
    m2 = S * _ROT + T / _ROT - a2 / 3
    if abs(m2) > abs(m):
        m = m2
    m2 = S / _ROT + T * _ROT - a2 / 3
    if abs(m2) > abs(m):
        m = m2
    s = np.sqrt(2 * m)
    h = q / (2 * s) if s != 0 else 0j
    d1 = np.sqrt(s * s - 4 * (p / 2 + m + h))
    d2 = np.sqrt(s * s - 4 * (p / 2 + m - h))
    zs = np.empty(4, np.complex128)
    zs[0], zs[1], zs[2], zs[3] = (s + d1) / 2, (s - d1) / 2, (-s + d2) / 2, (-s - d2) / 2
    for i in range(1, 4):  # stable sort by modulus
        x = zs[i]
        j = i - 1
        while j >= 0 and abs(zs[j]) > abs(x):
            zs[j + 1] = zs[j]
            j -= 1
        zs[j + 1] = x
    z3, z4 = zs[2], zs[3]
    # the two small roots again from Vieta with the two large ones (no cancellation)
    B = z3 * z4
    if B != 0:
        Dq = r / B
        C = (q + (z3 + z4) * Dq) / B
    else:
        Dq = 0j
        C = q
    disc = np.sqrt(C * C - 4 * Dq)
    x1 = -(C + disc) / 2 if (C.conjugate() * disc).real >= 0 else -(C - disc) / 2
    x2 = Dq / x1 if x1 != 0 else 0j
    zs[0], zs[1], zs[2], zs[3] = x1, x2, z3, z4
    bad = False
    for i in range(4):
        zs[i] = _newton2(zs[i], P, q, r)
        az = abs(zs[i])
        res = abs(((zs[i] * zs[i] + P) * zs[i] + q) * zs[i] + r)
        if not res <= _RES_TOL * (az ** 4 + P * az * az + abs(q) * az + abs(r)):
            bad = True
    if bad and np.isfinite(w.real) and np.isfinite(w.imag):
        comp = np.zeros((4, 4), np.complex128)
        comp[0, 1], comp[0, 2], comp[0, 3] = -p, -q, -r
        comp[1, 0] = comp[2, 1] = comp[3, 2] = 1.0
        ev = np.linalg.eigvals(comp)
        for i in range(4):
            zs[i] = _newton2(ev[i], P, q, r)
    return zs


@njit(**_JIT)
def weights1(zs):
    """Row-4 weights W_n (row-4 cofactors of the column-scaled Z over the Vandermonde
    product) and logscale = sum_n max(Re z_n, 0): det Z / V = sum_n row4_n W_n e^logscale."""
    z0, z1, z2, z3 = zs[0], zs[1], zs[2], zs[3]
    ls = 0.0
    h = z0.real
    if h > 0.0:
        ls += h
        s0, b0 = math.exp(-h), z0 * z0 * np.exp(z0 - h)
    else:
        s0, b0 = 1.0, z0 * z0 * np.exp(z0)
    h = z1.real
    if h > 0.0:
        ls += h
        s1, b1 = math.exp(-h), z1 * z1 * np.exp(z1 - h)
    else:
        s1, b1 = 1.0, z1 * z1 * np.exp(z1)
    h = z2.real
    if h > 0.0:
        ls += h
        s2, b2 = math.exp(-h), z2 * z2 * np.exp(z2 - h)
    else:
        s2, b2 = 1.0, z2 * z2 * np.exp(z2)
    h = z3.real
    if h > 0.0:
        ls += h
        s3, b3 = math.exp(-h), z3 * z3 * np.exp(z3 - h)
    else:
        s3, b3 = 1.0, z3 * z3 * np.exp(z3)
    c0, c1, c2, c3 = z0 * b0, z1 * b1, z2 * b2, z3 * b3
    M01 = b0 * c1 - c0 * b1  # 2x2 minors of rows 2, 3
    M02 = b0 * c2 - c0 * b2
    M03 = b0 * c3 - c0 * b3
    M12 = b1 * c2 - c1 * b2
    M13 = b1 * c3 - c1 * b3
    M23 = b2 * c3 - c2 * b3
    V = (z1 - z0) * (z2 - z0) * (z3 - z0) * (z2 - z1) * (z3 - z1) * (z3 - z2)
    return (_div((s2 * M13 - s1 * M23 - s3 * M12) * s0, V), _div((s0 * M23 - s2 * M03 + s3 * M02) * s1, V),
            _div((s1 * M03 - s0 * M13 - s3 * M01) * s2, V), _div((s0 * M12 - s1 * M02 + s2 * M01) * s3, V), ls)


@njit(**_JIT)
def det_from_roots(zs, lp, lq, gamma):
    """(D_a, D_b, logscale) from the 4 roots, a_n = z^lp and b_n = z^lq exp(gamma z)."""
    W0, W1, W2, W3, ls = weights1(zs)
    z0, z1, z2, z3 = zs[0], zs[1], zs[2], zs[3]
    da = _ipow(z0, lp) * W0 + _ipow(z1, lp) * W1 + _ipow(z2, lp) * W2 + _ipow(z3, lp) * W3
    db = (_ipow(z0, lq) * np.exp(gamma * z0) * W0 + _ipow(z1, lq) * np.exp(gamma * z1) * W1
          + _ipow(z2, lq) * np.exp(gamma * z2) * W2 + _ipow(z3, lq) * np.exp(gamma * z3) * W3)
    return da, db, ls


@njit(**_JIT)
def weights_many(z):
    """W (n, 4) and logscale (n,) at each row of roots z."""
    n = z.shape[0]
    W = np.empty((n, 4), np.complex128)
    ls = np.empty(n)
    for k in range(n):
        W[k, 0], W[k, 1], W[k, 2], W[k, 3], ls[k] = weights1(z[k])
    return W, ls


@njit(**_JIT)
def det1(w, lp, lq, gamma, P, cq, da0, db0):
    """(D_a, D_b, logscale) at one omega (da0, db0 at omega = 0)."""
    if w == 0:
        return da0, db0, 0.0
    return det_from_roots(roots1(w, P, cq), lp, lq, gamma)


@njit(**_JIT)
def roots_many(w, P, cq):
    out = np.empty((w.size, 4), np.complex128)
    for k in range(w.size):
        out[k] = roots1(w[k], P, cq)
    return out


@njit(**_JIT)
def dets_from_roots(z, gamma, lp, lq):
    """D_a, D_b, logscale at each row of roots z (n, 4); gamma per row or one for all."""
    n = z.shape[0]
    da = np.empty(n, np.complex128)
    db = np.empty(n, np.complex128)
    ls = np.empty(n)
    for k in range(n):
        da[k], db[k], ls[k] = det_from_roots(z[k], lp, lq, gamma[k if gamma.size > 1 else 0])
    return da, db, ls


@njit(**_JIT)
def gain1(w, lp, lq, gamma, P, cq, da0, db0):
    da, db, _ = det1(w, lp, lq, gamma, P, cq, da0, db0)
    return _div(da, db)


@njit(**_JIT)
def _h1(x, lp, lq, gamma, P, cq):
    """H = Im(D_a conj(D_b)) at real omega = x (never 0 here)."""
    da, db, _ = det_from_roots(roots1(complex(x, 0.0), P, cq), lp, lq, gamma)
    return (da * db.conjugate()).imag


# --- scan ---------------------------------------------------------------------

@njit(**_JIT)
def scan(zg, Wa, Wb_rows, grid, gamma, lq, bound, out_c, out_i):
    """Sign changes of H on the grid for every gamma: the interpolated gain c_est there.

    zg (n, 4): roots at the grid; Wa (n,): D_a there (independent of gamma); Wb_rows (n, 4):
    the weights W_n (row-4 cofactors over V).  Writes for gamma[i] the candidates with
    |c_est| <= bound into out_c[i, :] (signed c_est) and out_i[i, :] (interval index),
    -1 terminated; returns the counts (the rest is dropped when more than fit).
    """
    ng = gamma.size
    n = grid.size
    cap = out_c.shape[1]
    counts = np.zeros(ng, np.int64)
    for i in range(ng):
        g = gamma[i]
        hp = 0.0
        cp = 0j
        cnt = 0
        for k in range(n):
            db = 0j
            for j in range(4):
                x = zg[k, j]
                db += _ipow(x, lq) * np.exp(g * x) * Wb_rows[k, j]
            da = Wa[k]
            h = (da * db.conjugate()).imag
            c = _div(da, db)
            if k > 0 and np.sign(h) != np.sign(hp):
                t = hp / (hp - h)
                ce = (1 - t) * cp.real + t * c.real
                if np.isfinite(ce) and abs(ce) <= bound:
                    if cnt < cap:
                        out_c[i, cnt] = ce
                        out_i[i, cnt] = k - 1
                    cnt += 1
            hp = h
            cp = c
        counts[i] = cnt
        if cnt < cap:
            out_i[i, cnt] = -1
    return counts


# --- polish -------------------------------------------------------------------

@njit(**_JIT)
def polish(lo, hi, gamma, lp, lq, P, cq):
    """Zero of H in [lo[k], hi[k]] at gamma[k] (Brent's method, xtol 1e-13, rtol 4e-16) and
    the gain there: (omega, c) arrays."""
    n = lo.size
    xs = np.empty(n)
    cs = np.empty(n)
    for k in range(n):
        g = gamma[k]
        a, b = lo[k], hi[k]
        fa, fb = _h1(a, lp, lq, g, P, cq), _h1(b, lp, lq, g, P, cq)
        if fa == 0:
            b, fb = a, fa
        c, fc = a, fa
        d = e = b - a
        for _ in range(100):
            if fb == 0:
                break
            if (fb > 0) == (fc > 0):
                c, fc = a, fa
                d = e = b - a
            if abs(fc) < abs(fb):
                a, b, c = b, c, b
                fa, fb, fc = fb, fc, fb
            tol = 2e-16 * abs(b) + 0.5e-13
            m = 0.5 * (c - b)
            if abs(m) <= tol:
                break
            if abs(e) >= tol and abs(fa) > abs(fb):
                s = fb / fa
                if a == c:
                    pp = 2 * m * s
                    qq = 1 - s
                else:
                    qa, ra = fa / fc, fb / fc
                    pp = s * (2 * m * qa * (qa - ra) - (b - a) * (ra - 1))
                    qq = (qa - 1) * (ra - 1) * (s - 1)
                if pp > 0:
                    qq = -qq
                else:
                    pp = -pp
                if 2 * pp < min(3 * m * qq - abs(tol * qq), abs(e * qq)):
                    e, d = d, pp / qq
                else:
                    d = e = m
            else:
                d = e = m
            a, fa = b, fb
            b += d if abs(d) > tol else (tol if m > 0 else -tol)
            fb = _h1(b, lp, lq, g, P, cq)
        xs[k] = b
        da, db, _ = det_from_roots(roots1(complex(b, 0.0), P, cq), lp, lq, g)
        cs[k] = _div(da, db).real
    return xs, cs


@njit(**_JIT)
def sense(x, s, gamma, lp, lq, P, cq):
    """Crossing direction at the real neutral points x[k]: -1 destabilising as sign(c) = s
    grows (Im d omega / d c = Im(1 / c'(omega)) of sign -s), +1 stabilising."""
    out = np.empty(x.size, np.int64)
    for k in range(x.size):
        hx = 1e-6 * (1 + x[k])
        gm = gain1(complex(x[k] - hx, 0.0), lp, lq, gamma[k], P, cq, 0j, 0j)
        gp = gain1(complex(x[k] + hx, 0.0), lp, lq, gamma[k], P, cq, 0j, 0j)
        dg = (gp - gm) / (2 * hx)
        out[k] = -1 if s * _div(1.0 + 0j, dg).imag < 0 else 1
    return out


# --- follow-back ----------------------------------------------------------------

@njit(**_JIT)
def _gd(w, lp, lq, gamma, P, cq, da0, db0):
    """Gain at w and its derivative (central difference)."""
    h = 1e-7 * (1 + abs(w))
    g = gain1(w, lp, lq, gamma, P, cq, da0, db0)
    gp = gain1(w + h, lp, lq, gamma, P, cq, da0, db0)
    gm = gain1(w - h, lp, lq, gamma, P, cq, da0, db0)
    return g, (gp - gm) / (2 * h)


@njit(**_JIT)
def follow_back1(w0, c0, gamma, lp, lq, P, cq, da0, db0, scale):
    """Continue the eigenvalue (w0, c0) along c(omega) = c to c = 0 with adaptive steps.

    Returns (omega at c = 0, status): OK; AXIS where a complex eigenvalue comes within
    1e-4 of the imaginary axis or an imaginary one leaves it (an axis meeting: the full
    tracer decides); LOST where the steps could not be made clean.
    """
    w = w0
    on_axis = abs(w.real) <= 1e-12 * (scale + abs(w))
    g, dg = _gd(w, lp, lq, gamma, P, cq, da0, db0)
    if not (np.isfinite(dg.real) and np.isfinite(dg.imag)) or dg == 0:
        return w, LOST
    t = 1.0
    dt = 0.125
    for _ in range(2000):
        if t <= 0.0:
            return w, OK
        tn = t - dt if t - dt > 1e-12 else 0.0
        c_new = tn * c0
        pred = w + _div(c_new - t * c0 + 0j, dg)
        x = pred
        conv = False
        its = 0
        tol = 1e-10 if tn == 0.0 else 1e-7  # loose on the way, tight at c = 0
        for its in range(1, 9):
            gx, dgx = _gd(x, lp, lq, gamma, P, cq, da0, db0)
            step = _div(gx - c_new, dgx)
            if not (np.isfinite(step.real) and np.isfinite(step.imag)):
                break
            x = x - step
            if abs(step) <= tol * (scale + abs(x)):
                conv = True
                break
        size = scale + abs(x)
        clean = conv and abs(x - pred) <= 0.3 * abs(x - w) + 1e-8 * size
        if clean and ((not on_axis and x.real <= 1e-4 * size)
                      or (on_axis and abs(x.real) > 1e-6 * size)):
            return w, AXIS
        if not clean:
            dt *= 0.25
            if dt < 1e-7:
                return w, LOST
            continue
        w = x
        t = tn
        g, dg = _gd(w, lp, lq, gamma, P, cq, da0, db0)
        if its <= 3:
            dt = min(2 * dt, 0.25, t)
        elif its > 5:
            dt *= 0.5
        if dt <= 0:
            dt = t
    return w, LOST


@njit(**_JIT)
def follow_back(w0, c0, gamma, lp, lq, P, cq, da0, db0, scale):
    """`follow_back1` for every point k (arrays); returns (omega_end, status)."""
    n = w0.size
    we = np.empty(n, np.complex128)
    st = np.empty(n, np.int64)
    for k in range(n):
        we[k], st[k] = follow_back1(w0[k], c0[k], gamma[k], lp, lq, P, cq, da0[k], db0[k], scale)
    return we, st
