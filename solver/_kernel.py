"""Compiled kernels of the engine: the characteristic determinant and the neutral-method loops.

One implementation of det Z / V (docs/model.md section 3, formulas in `_det`) point by
point in compiled code (numba, machine code cached on disk next to this file, so
only the first import after an install compiles), and the loops of the neutral
method built on it: the scan of H = Im(D_a conj(D_b)) over the omega grid, the
polish of its zeros, and the follow-back of a neutral point to c = 0.

Every kernel takes its parameters as one record, `Rows` (a named tuple: numba passes it as
a struct), built once per (law, u_e, beta, end body) by `rows`: the law as the exponents
(lp, lq) of a_n = z^lp and b_n = z^lq exp(gamma z), the quartic z^4 + P z^2 + cq omega z -
omega^2 by P = u_e^2 and cq = 2 i sqrt(beta) u_e, and the end body (mu, j, phi) of
docs/model.md section 8, whose end rows replace z^2 e^z and z^3 e^z where `fin` is set.
The tracer's families F(omega, p) are one more record, `Family`.  At omega = 0 (the
confluent limit, computed in `_det`) the values da0, db0 are passed in.  Division by zero
gives inf/nan as in numpy (error_model="numpy"); callers flag non-finite values.
"""
from __future__ import annotations

import math
import os
from typing import NamedTuple

import numpy as np
from numba import njit
from numba.core.compiler_lock import global_compiler_lock

_JIT = dict(cache=True, nogil=True, error_model="numpy")

# A process forked while another of its threads compiles or loads a kernel (numba's global
# compiler lock held) would inherit the lock held by a thread that does not exist in the child,
# and block for ever at its own first compile or load: a fork waits until the lock is free
# (the forking thread holds it across the fork and both sides release it).
os.register_at_fork(before=global_compiler_lock.acquire, after_in_parent=global_compiler_lock.release,
                    after_in_child=global_compiler_lock.release)

# --- tolerances, in one place ---------------------------------------------------------------
_RES_TOL = 1e-12  #: relative residual above which the roots come from Aberth-Ehrlich iterations
#: Brent's method of `polish` on H: scipy.optimize.brentq's xtol, rtol and maxiter conventions
#: (|step| <= (xtol + rtol |x|) / 2).  Written out here because the polish runs in nopython
#: code over a batch of brackets, where scipy's brentq (a Python function calling back into
#: Python for every evaluation) cannot be called.
POLISH_XTOL, POLISH_RTOL, POLISH_MAXITER = 1e-13, 4e-16, 100
#: the Newton solves of the tracer and of the c = 0 spectrum: a central difference of step
#: DIFF_STEP (1 + |x|), converged at |step| <= NEWTON_TOL (scale + |x|)
DIFF_STEP, NEWTON_TOL = 1e-7, 1e-11
#: where the rigid rotation is deflated (F / (-i omega)), omega = 0 is evaluated at this point
DEFLATED_ZERO = 1e-9j
_IK = 0.5j * math.sqrt(3.0)  #: exp(+-2 i pi / 3) = -1/2 +- _IK

# follow-back status
OK, LOST, AXIS = 0, 1, 2


class Rows(NamedTuple):
    """The parameters of every kernel for one (law, u_e, beta, end body): build it with `rows`."""

    lp: int  #: a_n = z_n^lp (row 4, actuation)
    lq: int  #: b_n = z_n^lq exp(gamma z_n) (row 4, sensing)
    u_e: float
    root: float  #: sqrt(beta)
    P: float  #: u_e^2, the quartic's z^2 coefficient
    cq: complex  #: 2 i sqrt(beta) u_e: the quartic's z coefficient is cq omega
    mu: float  #: end mass (docs/model.md section 8)
    j: float  #: end rotary inertia
    phi: float  #: end-force coefficient
    fin: bool  #: (mu, j, phi) != (0, 0, 0): rows 2 and 3 are the end rows


@njit(**_JIT)
def rows(lp, lq, u_e, root, mu, j, phi):
    """The one constructor of `Rows` (from Python and inside the kernels, where u_e varies)."""
    return Rows(lp, lq, u_e, root, u_e * u_e, complex(0.0, 2.0 * root * u_e), mu, j, phi,
                mu != 0.0 or j != 0.0 or phi != 0.0)


@njit(**_JIT)
def _at_u(a, u_e):
    """The record `a` at another flow speed u_e."""
    return rows(a.lp, a.lq, u_e, a.root, a.mu, a.j, a.phi)


def rows_for(lp: int, lq: int, u_e: float, beta: float, end=None) -> Rows:
    """The kernels' record of a law's exponents (lp, lq) at (u_e, beta) with the end body `end`
    (a solver.EndBody; None is the study's free end, (mu, j, phi) = (0, 0, 0))."""
    mu, j, phi = (0.0, 0.0, 0.0) if end is None else (end.mu, end.j, end.phi)
    return rows(int(lp), int(lq), float(u_e), math.sqrt(beta), float(mu), float(j), float(phi))


class Family(NamedTuple):
    """The tracer's F(omega, p): the gain p = c of one law at (gamma, u_e) (kind FAMILY_C) or
    the flow speed p = u_e at c = 0 (FAMILY_U); deflate: divided by -i omega (the rigid
    rotation, which never moves, taken out); da0, db0 the values at omega = 0 (FAMILY_C)."""

    kind: int
    rows: Rows
    gamma: float
    da0: complex
    db0: complex
    deflate: bool


#: the tracer's two families of F(omega, p): the gain c (one law, gamma, u_e) and u_e at c = 0
FAMILY_C, FAMILY_U = 0, 1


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
def _aberth(zs, p, q, r):
    """All 4 roots of z^4 + p z^2 + q z + r again by Aberth-Ehrlich iterations from zs (in
    place; non-finite starts replaced by points on a circle enclosing the roots), then 2
    Newton steps: the fallback where the closed form loses accuracy."""
    rad = 1.0 + max(abs(p), abs(q), abs(r))  # Cauchy bound
    for i in range(4):
        if not (np.isfinite(zs[i].real) and np.isfinite(zs[i].imag)):
            zs[i] = rad * np.exp(1j * (0.4 + 1.5707963267948966 * i))
    for _ in range(100):
        big = 0.0
        for i in range(4):
            x = zs[i]
            f = ((x * x + p) * x + q) * x + r
            if f == 0:
                continue
            ratio = _div(f, (4.0 * x * x + 2.0 * p) * x + q)
            acc = 0j
            for j in range(4):
                if j != i and zs[j] != x:
                    acc += _div(1.0 + 0j, x - zs[j])
            corr = _div(ratio, 1.0 - ratio * acc)
            if np.isfinite(corr.real) and np.isfinite(corr.imag):
                zs[i] = x - corr
                big = max(big, abs(corr) / (1.0 + abs(x)))
        if big <= 1e-16:
            break
    for i in range(4):
        zs[i] = _newton2(zs[i], p, q, r)


@njit(**_JIT)
def _bad(x, P, q, r):
    """True if the residual of the root x is above _RES_TOL of the size of its terms."""
    y = x * x
    ay = abs(y)
    return not abs(y * (y + P) + (q * x + r)) <= _RES_TOL * (ay * (ay + P) + abs(q) * abs(x) + abs(r))


@njit(**_JIT)
def _newton2(x, P, q, r):
    """Up to 2 Newton steps on z^4 + P z^2 + q z + r from x: the second only if the first
    moved x by more than 1e-8 |x| (below that, quadratic convergence leaves a second step
    nothing above round-off to correct)."""
    for _ in range(2):
        y = x * x
        df = (4.0 * y + 2.0 * P) * x + q
        if df == 0:
            break
        d = (y * (y + P) + (q * x + r)) / df
        x = x - d
        if _a2(d) <= 1e-16 * _a2(x):
            break
    return x


@njit(**_JIT)
def _a2(x):
    """|x|^2 (orders like |x|, cheaper)."""
    return x.real * x.real + x.imag * x.imag


@njit(**_JIT)
def _res2(x, P, q, r):
    """|residual|^2 of x in z^4 + P z^2 + q z + r."""
    y = x * x
    return _a2(y * (y + P) + (q * x + r))


@njit(**_JIT)
def _roots_ok(z0, z1, z2, z3, P, q, r):
    """True if no root's residual is above _RES_TOL of its terms' size (`_bad`), checked first
    against |r| (below _RES_TOL |r|, squared, no residual can fail the full test)."""
    tol = _RES_TOL * _RES_TOL * _a2(r)
    if _res2(z0, P, q, r) <= tol and _res2(z1, P, q, r) <= tol and _res2(z2, P, q, r) <= tol \
            and _res2(z3, P, q, r) <= tol:
        return True
    return not (_bad(z0, P, q, r) or _bad(z1, P, q, r) or _bad(z2, P, q, r) or _bad(z3, P, q, r))


@njit(**_JIT)
def roots1(w, P, cq):
    """The 4 roots of z^4 + P z^2 + cq w z - w^2 as a tuple.

    Ferrari's closed form (the resolvent cubic's Cardano coefficients expanded for this
    quartic), the two small roots again from Vieta with the two large ones (no
    cancellation), 2 Newton steps each; Aberth-Ehrlich iterations where a residual
    stays above _RES_TOL of its terms' size (degenerate points; none at finite omega
    in the tests' sample).
    """
    w2 = w * w
    r = -w2  # the quartic's constant term
    q = cq * w  # its z coefficient
    # resolvent cubic m^3 + P m^2 + (P^2/4 + w^2) m - q^2/8: Cardano Q and R, with
    # q^2 = cq^2 w^2:  Q = w^2/3 - P^2/36,  R = P^3/216 + (P/6 + cq^2/16) w^2
    Q = w2 / 3.0 - P * P / 36.0
    R = w2 * (P / 6.0 + cq * cq / 16.0) + P * P * P / 216.0
    disc = np.sqrt(Q * Q * Q + R * R)
    cube = R - disc  # S^3: the larger in modulus of R -+ disc
    cube_alt = R + disc
    if not _a2(cube) > _a2(cube_alt):
        cube = cube_alt
    if cube != 0:
        S = np.exp(np.log(cube) / 3.0)  # the principal cube root
        T = -Q / S
    else:
        S = cube
        T = 0j
    s_sum = S + T
    s_rot = (S - T) * _IK
    t = P / 3.0
    m = s_sum - t  # the first largest in modulus of S rot^k + T / rot^k - P/3
    m_abs2 = _a2(m)
    m_mid = -0.5 * s_sum - t  # the other two are m_mid +- s_rot
    cand = m_mid + s_rot
    cand_abs2 = _a2(cand)
    if cand_abs2 > m_abs2:
        m = cand
        m_abs2 = cand_abs2
    cand = m_mid - s_rot
    if _a2(cand) > m_abs2:
        m = cand
    s2 = m + m  # s^2 = 2 m
    s = np.sqrt(s2)
    h4 = (q + q) / s if s != 0 else 0j  # 4 h
    base = -s2 - 2.0 * P
    d1 = 0.5 * np.sqrt(base - h4)
    d2 = 0.5 * np.sqrt(base + h4)
    hs = 0.5 * s
    z0 = hs + d1
    z1 = hs - d1
    z2 = d2 - hs
    z3 = -hs - d2
    # the two largest in modulus: z3 (largest) and z2
    a0 = _a2(z0)
    a1 = _a2(z1)
    if a1 > a0:
        z0, z1, a0, a1 = z1, z0, a1, a0
    a2 = _a2(z2)
    a3 = _a2(z3)
    if a2 > a3:
        z2, z3, a2, a3 = z3, z2, a3, a2
    if a0 > a3:  # z0 the largest, then the larger of z1, z3
        z2 = z3 if a3 >= a1 else z1
        z3 = z0
    elif a0 > a2:
        z2 = z0
    # the two small roots from Vieta: x^2 + small_b x + small_c = 0
    big_prod = z2 * z3
    if big_prod != 0:
        small_c = r / big_prod
        small_b = (q + (z2 + z3) * small_c) / big_prod
    else:
        small_c = 0j
        small_b = q
    small_disc = np.sqrt(small_b * small_b - 4.0 * small_c)
    z0 = small_b + small_disc
    alt = small_b - small_disc
    if _a2(alt) > _a2(z0):
        z0 = alt
    z0 = -0.5 * z0
    z1 = small_c / z0 if z0 != 0 else 0j
    z0 = _newton2(z0, P, q, r)
    z1 = _newton2(z1, P, q, r)
    z2 = _newton2(z2, P, q, r)
    z3 = _newton2(z3, P, q, r)
    if not _roots_ok(z0, z1, z2, z3, P, q, r) and np.isfinite(w.real) and np.isfinite(w.imag):
        zs = np.empty(4, np.complex128)
        zs[0], zs[1], zs[2], zs[3] = z0, z1, z2, z3
        _aberth(zs, complex(P), q, r)
        return zs[0], zs[1], zs[2], zs[3]
    return z0, z1, z2, z3


@njit(**_JIT)
def _cubic_max(A2, A1, A0):
    """Largest real root of m^3 + A2 m^2 + A1 m + A0 (Cardano or the trigonometric form),
    then Newton on the cubic to round-off."""
    t = A2 / 3.0
    p = A1 - A2 * t
    qh = 0.5 * ((2.0 * t * t - A1) * t + A0)  # half the depressed constant term
    D = qh * qh + (p / 3.0) ** 3
    if D > 0:
        u = np.cbrt(-qh - math.copysign(math.sqrt(D), qh))
        x = u - p / (3.0 * u) if u != 0 else 0.0
    else:
        r = math.sqrt(max(-p / 3.0, 0.0))
        x = 2.0 * r * math.cos(math.acos(min(max(-qh / (r * r * r), -1.0), 1.0)) / 3.0) if r > 0 else 0.0
    m = x - t
    for _ in range(4):
        f = ((m + A2) * m + A1) * m + A0
        df = (3.0 * m + 2.0 * A2) * m + A1
        if df == 0:
            break
        dm = f / df
        m -= dm
        if abs(dm) <= 1e-15 * abs(m):
            break
    return m


@njit(**_JIT)
def _quad(B, C):
    """The two roots of y^2 + B y + C (real B, C) without cancellation."""
    disc = B * B - 4.0 * C
    if disc >= 0:
        big = -0.5 * (B + math.copysign(math.sqrt(disc), B))
        return complex(big, 0.0), complex(C / big if big != 0 else 0.0, 0.0)
    im = 0.5 * math.sqrt(-disc)
    return complex(-0.5 * B, im), complex(-0.5 * B, -im)


@njit(**_JIT)
def _newton_quartic(x, a, b, c0):
    """Up to 2 Newton steps on y^4 + a y^2 + b y + c0 (real a, b, c0) from x, real or complex
    (compiled for each); the second only if the first moved x by more than 1e-11 |x|."""
    for _ in range(2):
        x2 = x * x
        df = (4.0 * x2 + 2.0 * a) * x + b
        if df == 0:
            break
        d = ((x2 + a) * x2 + (b * x + c0)) / df
        x = x - d
        if _a2(d) <= 1e-22 * _a2(x):
            break
    return x


@njit(**_JIT)
def _newton_y(y, a, b, c0):
    """_newton_quartic in real arithmetic for a real y."""
    if y.imag == 0:
        return complex(_newton_quartic(y.real, a, b, c0), 0.0)
    return _newton_quartic(y, a, b, c0)


@njit(**_JIT)
def roots_real(w, P, cq):
    """roots1 at real w > 0 (the scan's grid) in real arithmetic, to the same residual test.

    With cq = 2 i sqrt(beta) u_e imaginary, z = i y turns the quartic into one with real
    coefficients, y^4 - P y^2 - 2 sqrt(beta) u_e w y - w^2: Ferrari with the resolvent cubic's
    largest root m > 0 (`_cubic_max`), two real quadratics y^2 +- s y + t, s = sqrt(2 m), the
    smaller t from t1 t2 = -w^2; each root polished by Newton (a complex one by complex steps),
    then the residual test of roots1 on z.  roots1 itself where m is not positive, near a double
    root (a quadratic's discriminant within 1e-4 s^2 of 0) or where the test fails.
    """
    a = -P
    b = -cq.imag * w  # cq w z = (i cq.imag w)(i y)
    c0 = -w * w
    m = _cubic_max(a, 0.25 * a * a - c0, -0.125 * b * b)
    if not m > 0:
        return roots1(complex(w, 0.0), P, cq)
    sq = math.sqrt(2.0 * m)
    h = b / (2.0 * sq)
    base = 0.5 * a + m
    t1, t2 = base - h, base + h
    if abs(t1) < abs(t2):  # the smaller from t1 t2 = c0, without the cancellation
        t1 = c0 / t2
    elif t1 != 0:
        t2 = c0 / t1
    s2 = 2.0 * m  # sq^2
    if abs(s2 - 4.0 * t1) <= 1e-4 * s2 or abs(s2 - 4.0 * t2) <= 1e-4 * s2:
        return roots1(complex(w, 0.0), P, cq)  # a near-double root: Vieta's small roots there
    y0, y1 = _quad(sq, t1)
    y2, y3 = _quad(-sq, t2)
    y0 = _newton_y(y0, a, b, c0)
    y1 = _newton_y(y1, a, b, c0)
    y2 = _newton_y(y2, a, b, c0)
    y3 = _newton_y(y3, a, b, c0)
    z0, z1, z2, z3 = complex(-y0.imag, y0.real), complex(-y1.imag, y1.real), \
        complex(-y2.imag, y2.real), complex(-y3.imag, y3.real)
    q = cq * w
    r = complex(c0, 0.0)
    if not _roots_ok(z0, z1, z2, z3, P, q, r):
        return roots1(complex(w, 0.0), P, cq)
    return z0, z1, z2, z3


@njit(**_JIT)
def _column(x, w, rw):
    """Column of root x of the column-scaled Z at omega w: (max(Re x, 0), s = exp(-max(Re x, 0)),
    row-2 entry, row-3 entry), rows 2 and 3 the free end's z^2 e^z s and z^3 e^z s, or with an
    end body (rw.fin) its rows (z^2 - j w^2 z) e^z s and (z^3 + phi P z + mu w^2 +
    phi cq w / 2) e^z s (docs/model.md section 8; cq w / 2 = i sqrt(beta) u_e omega)."""
    h = x.real
    if h > 0.0:
        s = math.exp(-h)
        e = np.exp(x - h)
    else:
        h = 0.0
        s = 1.0
        e = np.exp(x)
    if rw.fin:
        w2 = w * w
        r2 = (x * x - rw.j * w2 * x) * e
        return h, s, r2, ((x * x + rw.phi * rw.P) * x + (rw.mu * w2 + 0.5 * rw.phi * rw.cq * w)) * e
    r2 = x * x * e
    return h, s, r2, x * r2


@njit(**_JIT)
def weights1(zs, w, rw):
    """Row-4 weights W_n (row-4 cofactors of the column-scaled Z at omega w over the Vandermonde
    product) and logscale = sum_n max(Re z_n, 0): det Z / V = sum_n row4_n W_n e^logscale."""
    z0, z1, z2, z3 = zs[0], zs[1], zs[2], zs[3]
    h0, s0, b0, c0 = _column(z0, w, rw)
    h1, s1, b1, c1 = _column(z1, w, rw)
    h2, s2, b2, c2 = _column(z2, w, rw)
    h3, s3, b3, c3 = _column(z3, w, rw)
    ls = 0.0 + h0 + h1 + h2 + h3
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
def det_from_roots(zs, w, rw, gamma):
    """(D_a, D_b, logscale) from the 4 roots at omega w, a_n = z^lp and b_n = z^lq exp(gamma z)."""
    W0, W1, W2, W3, ls = weights1(zs, w, rw)
    z0, z1, z2, z3 = zs[0], zs[1], zs[2], zs[3]
    lp, lq = rw.lp, rw.lq
    da = _ipow(z0, lp) * W0 + _ipow(z1, lp) * W1 + _ipow(z2, lp) * W2 + _ipow(z3, lp) * W3
    db = (_ipow(z0, lq) * np.exp(gamma * z0) * W0 + _ipow(z1, lq) * np.exp(gamma * z1) * W1
          + _ipow(z2, lq) * np.exp(gamma * z2) * W2 + _ipow(z3, lq) * np.exp(gamma * z3) * W3)
    return da, db, ls


@njit(**_JIT)
def _det_at(w, rw, gamma):
    """(D_a, D_b, logscale) at omega w != 0."""
    return det_from_roots(roots1(w, rw.P, rw.cq), w, rw, gamma)


@njit(**_JIT)
def weights_many(z, w, rw):
    """W (n, 4) and logscale (n,) at each row of roots z, at omega w (n,)."""
    n = z.shape[0]
    W = np.empty((n, 4), np.complex128)
    ls = np.empty(n)
    for k in range(n):
        W[k, 0], W[k, 1], W[k, 2], W[k, 3], ls[k] = weights1(z[k], w[k], rw)
    return W, ls


@njit(**_JIT)
def scan_parts(w, rw):
    """The gamma-independent parts of the scan at real omega w (n,) > 0: roots z (n, 4),
    D_a = sum_n z_n^lp W_n (n,) and z_n^lq W_n (n, 4), in one pass."""
    n = w.size
    z = np.empty((n, 4), np.complex128)
    Da = np.empty(n, np.complex128)
    Bq = np.empty((n, 4), np.complex128)
    lp, lq = rw.lp, rw.lq
    for k in range(n):
        z[k, 0], z[k, 1], z[k, 2], z[k, 3] = roots_real(w[k], rw.P, rw.cq)
        W0, W1, W2, W3, _ = weights1(z[k], complex(w[k], 0.0), rw)
        Da[k] = (_ipow(z[k, 0], lp) * W0 + _ipow(z[k, 1], lp) * W1 + _ipow(z[k, 2], lp) * W2
                 + _ipow(z[k, 3], lp) * W3)
        Bq[k, 0] = _ipow(z[k, 0], lq) * W0
        Bq[k, 1] = _ipow(z[k, 1], lq) * W1
        Bq[k, 2] = _ipow(z[k, 2], lq) * W2
        Bq[k, 3] = _ipow(z[k, 3], lq) * W3
    return z, Da, Bq


@njit(**_JIT)
def det1(w, rw, gamma, da0, db0):
    """(D_a, D_b, logscale) at one omega (da0, db0 at omega = 0)."""
    if w == 0:
        return da0, db0, 0.0
    return _det_at(w, rw, gamma)


@njit(**_JIT)
def roots_many(w, rw):
    out = np.empty((w.size, 4), np.complex128)
    for k in range(w.size):
        out[k, 0], out[k, 1], out[k, 2], out[k, 3] = roots1(w[k], rw.P, rw.cq)
    return out


@njit(**_JIT)
def dets_from_roots(z, w, gamma, rw):
    """D_a, D_b, logscale at each row of roots z (n, 4) at omega w (n,); gamma per row or one for all."""
    n = z.shape[0]
    da = np.empty(n, np.complex128)
    db = np.empty(n, np.complex128)
    ls = np.empty(n)
    for k in range(n):
        da[k], db[k], ls[k] = det_from_roots(z[k], w[k], rw, gamma[k if gamma.size > 1 else 0])
    return da, db, ls


@njit(**_JIT)
def gain1(w, rw, gamma, da0, db0):
    da, db, _ = det1(w, rw, gamma, da0, db0)
    return _div(da, db)


@njit(**_JIT)
def _h1(x, rw, gamma):
    """H = Im(D_a conj(D_b)) at real omega = x (never 0 here)."""
    da, db, _ = _det_at(complex(x, 0.0), rw, gamma)
    return (da * db.conjugate()).imag


# --- scan ---------------------------------------------------------------------

@njit(**_JIT)
def _uniform(gamma):
    """True if gamma is equally spaced to round-off (rw sweep's chunk of rows)."""
    n = gamma.size
    if n < 3:
        return False
    d = (gamma[n - 1] - gamma[0]) / (n - 1)
    tol = 4e-16 * max(abs(gamma[0]), abs(gamma[n - 1]))
    for i in range(1, n):
        if abs(gamma[i] - (gamma[0] + i * d)) > tol:
            return False
    return True


@njit(**_JIT)
def scan(zg, Wa, Bq, grid, gamma, bound, out_c, out_i):
    """Sign changes of H on the grid for every gamma: the interpolated gain c_est there.

    zg (n, 4): roots at the grid; Wa (n,): D_a there (independent of gamma); Bq (n, 4): the
    gamma-independent part z_n^q W_n of D_b = sum_n z_n^q exp(gamma z_n) W_n (W_n the row-4
    cofactors over V), computed once for every gamma.  Writes for gamma[i] the candidates with
    |c_est| <= bound into out_c[i, :] (signed c_est) and out_i[i, :] (interval index),
    -1 terminated; returns the counts (the rest is dropped when more than fit).
    Equally spaced gamma (d apart): exp(gamma_i z) = exp(gamma_0 z) exp(d z)^i by products,
    taken afresh from exp every 8 rows (a relative error of a few ulp in D_b; the
    scan only finds candidates, which the polish evaluates exactly).
    """
    ng = gamma.size
    n = grid.size
    cap = out_c.shape[1]
    counts = np.zeros(ng, np.int64)
    hp = np.zeros(ng)
    dbp = np.zeros(ng, np.complex128)
    uni = _uniform(gamma)
    d = (gamma[ng - 1] - gamma[0]) / (ng - 1) if ng > 1 else 0.0
    e = np.empty(4, np.complex128)
    step = np.empty(4, np.complex128)
    for k in range(n):
        if uni:
            for j in range(4):
                step[j] = np.exp(d * zg[k, j])
        da = Wa[k]
        for i in range(ng):
            if not uni or i % 8 == 0:
                for j in range(4):
                    e[j] = np.exp(gamma[i] * zg[k, j])
            db = e[0] * Bq[k, 0] + e[1] * Bq[k, 1] + e[2] * Bq[k, 2] + e[3] * Bq[k, 3]
            if uni:
                for j in range(4):
                    e[j] *= step[j]
            h = (da * db.conjugate()).imag
            if k > 0 and np.sign(h) != np.sign(hp[i]):
                t = hp[i] / (hp[i] - h)
                ce = (1 - t) * _div(Wa[k - 1], dbp[i]).real + t * _div(da, db).real
                if np.isfinite(ce) and abs(ce) <= bound:
                    cnt = counts[i]
                    if cnt < cap:
                        out_c[i, cnt] = ce
                        out_i[i, cnt] = k - 1
                    counts[i] = cnt + 1
            hp[i] = h
            dbp[i] = db
    for i in range(ng):
        if counts[i] < cap:
            out_i[i, counts[i]] = -1
    return counts


# --- polish -------------------------------------------------------------------

@njit(**_JIT)
def polish(lo, hi, gamma, rw):
    """Zero of H in [lo[k], hi[k]] at gamma[k] (Brent's method with scipy.optimize.brentq's
    conventions, POLISH_XTOL, POLISH_RTOL, POLISH_MAXITER) and the gain there: (omega, c) arrays."""
    n = lo.size
    xs = np.empty(n)
    cs = np.empty(n)
    for k in range(n):
        g = gamma[k]
        a, b = lo[k], hi[k]
        fa, fb = _h1(a, rw, g), _h1(b, rw, g)
        if fa == 0:
            b, fb = a, fa
        c, fc = a, fa
        d = e = b - a
        for _ in range(POLISH_MAXITER):
            if fb == 0:
                break
            if (fb > 0) == (fc > 0):
                c, fc = a, fa
                d = e = b - a
            if abs(fc) < abs(fb):
                a, b, c = b, c, b
                fa, fb, fc = fb, fc, fb
            tol = 0.5 * (POLISH_RTOL * abs(b) + POLISH_XTOL)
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
            fb = _h1(b, rw, g)
        xs[k] = b
        da, db, _ = _det_at(complex(b, 0.0), rw, g)
        cs[k] = _div(da, db).real
    return xs, cs


@njit(**_JIT)
def sense(x, s, gamma, rw):
    """Crossing direction at the real neutral points x[k]: -1 destabilising as sign(c) = s
    grows (Im d omega / d c = Im(1 / c'(omega)) of sign -s), +1 stabilising."""
    out = np.empty(x.size, np.int64)
    for k in range(x.size):
        hx = 1e-6 * (1 + x[k])
        gm = gain1(complex(x[k] - hx, 0.0), rw, gamma[k], 0j, 0j)
        gp = gain1(complex(x[k] + hx, 0.0), rw, gamma[k], 0j, 0j)
        dg = (gp - gm) / (2 * hx)
        out[k] = -1 if s * _div(1.0 + 0j, dg).imag < 0 else 1
    return out


# --- follow-back ----------------------------------------------------------------
# An eigenvalue at (omega, c) is followed back to c = 0 along c(omega) = c.  Off the
# imaginary axis: complex continuation (`_follow_c`).  On it c(i y) = g(y) is real
# and the eigenvalue walks along y (`_walk`).  The two meet where a complex
# eigenvalue reaches the axis (it merges with its mirror: going back in c, it came
# from two imaginary eigenvalues, rw coupled mode, and both are followed) and where an
# imaginary eigenvalue reaches a turning point of g (going back in c, it came from a
# complex one, followed from there).  Every piece ends at c = 0 on an eigenvalue of
# the c = 0 spectrum, whose index is recorded, or the whole follow-back is flagged
# for the full tracer.

@njit(**_JIT)
def _gd(w, rw, gamma, da0, db0):
    """Gain at w and its derivative (central difference)."""
    h = 1e-7 * (1 + abs(w))
    g = gain1(w, rw, gamma, da0, db0)
    gp = gain1(w + h, rw, gamma, da0, db0)
    gm = gain1(w - h, rw, gamma, da0, db0)
    return g, (gp - gm) / (2 * h)


@njit(**_JIT)
def _follow_c(w0, c0, h0, gamma, rw, da0, db0, scale):
    """Complex continuation of (w0, c0) along c(omega) = c to c = 0, first step h0 in |c|.

    Each step: tangent prediction, then chord iterations (Newton with the derivative at the
    last point); steps in c adapt (doubling after <= 4 iterations, up to |c0| / 4);
    a step is clean if the iterations converge, land within 0.3 of the step of the tangent
    prediction (as the tracer's test) and moves omega by at most 0.25 (scale + |omega|).
    Returns (omega, c, status): OK at c = 0; AXIS at the last point before the eigenvalue
    comes within 1e-4 of the imaginary axis (moving towards it); LOST where the steps
    cannot be made clean.
    """
    w = w0
    c = c0
    g, dg = _gd(w, rw, gamma, da0, db0)
    if not (np.isfinite(dg.real) and np.isfinite(dg.imag)) or dg == 0:
        return w, c0, LOST
    sgn = 1.0 if c0 > 0 else -1.0
    h = min(h0, abs(c0))
    hmax = 0.25 * abs(c0)
    tiny = 1e-7 * abs(c0)
    for _ in range(2000):
        if c == 0.0:
            return w, 0.0, OK
        c_new = c - sgn * h if abs(c) - h > 1e-12 * abs(c0) else 0.0
        pred = w + _div(c_new - c + 0j, dg)
        x = pred
        conv = False
        its = 0
        tol = 1e-10 if c_new == 0.0 else 1e-7  # loose on the way, tight at c = 0
        for its in range(1, 13):  # chord iterations: the derivative at the last point
            gx = gain1(x, rw, gamma, da0, db0)
            step = _div(gx - c_new, dg)
            if not (np.isfinite(step.real) and np.isfinite(step.imag)):
                break
            x = x - step
            if abs(step) <= tol * (scale + abs(x)):
                conv = True
                break
        size = scale + abs(x)
        move = abs(x - w)
        clean = conv and abs(x - pred) <= 0.3 * move + 1e-8 * size and move <= 0.25 * (scale + abs(w))
        if clean and x.real <= 1e-4 * size and x.real < w.real:
            return w, c, AXIS
        if not clean:
            h *= 0.25
            if h < tiny:
                return w, c, LOST
            continue
        w = x
        c = c_new
        g, dg = _gd(w, rw, gamma, da0, db0)
        if its <= 4:
            h = min(2 * h, hmax)
        elif its > 8:
            h *= 0.5
    return w, c, LOST


@njit(**_JIT)
def _g(y, rw, gamma):
    """g(y) = c(i y), real for real y (y != 0)."""
    return gain1(complex(0.0, y), rw, gamma, 0j, 0j).real


@njit(**_JIT)
def _turning(y, rw, gamma, scale):
    """Turning point of g near y (g'(y) = 0, Newton with differences): (y, g, g'', ok)."""
    for _ in range(30):
        h = 1e-5 * (1 + abs(y))
        gm, g0, gp = _g(y - h, rw, gamma), _g(y, rw, gamma), _g(y + h, rw, gamma)
        d1 = (gp - gm) / (2 * h)
        d2 = (gp - 2 * g0 + gm) / (h * h)
        if not (np.isfinite(d1) and np.isfinite(d2)) or d2 == 0:
            return y, g0, d2, False
        dy = -d1 / d2
        lim = 0.05 * (1 + abs(y))
        if abs(dy) > lim:
            dy = lim if dy > 0 else -lim
        y += dy
        if abs(dy) < 1e-9 * (scale + abs(y)):
            h = 1e-4 * (1 + abs(y))
            gm, g0, gp = _g(y - h, rw, gamma), _g(y, rw, gamma), _g(y + h, rw, gamma)
            return y, g0, (gp - 2 * g0 + gm) / (h * h), True
    return y, 0.0, 0.0, False


@njit(**_JIT)
def _walk(y0, c0, sy, rw, gamma, da0, db0, scale):
    """Walk an imaginary eigenvalue i y from (y0, c0) along g(y) = c towards c = 0, y moving
    in direction sy; steps adapt so that g changes by at most a fifth of |c0|.

    Returns (y, status): OK with g(y) = 0; AXIS at a turning point of g (located) short of
    c = 0; LOST where g is not finite or y would pass through omega = 0.
    """
    span = abs(c0) + 1e-300
    tiny = 1e-9 * (1 + abs(y0))
    dy = 1e-3 * (1 + abs(y0))
    y, g = y0, c0
    for _ in range(4000):
        yn = y + sy * dy
        through = y != 0 and (yn > 0) != (y > 0)
        if through:  # to omega = 0, where g = D_a(0) / D_b(0)
            yn = 0.0
            gn = _div(da0, db0).real
            if not gn * g <= 0:
                return y, LOST  # through omega = 0 (a divergence on the way): the tracer decides
        else:
            gn = _g(yn, rw, gamma)
        big = not np.isfinite(gn) or abs(gn - g) > 0.2 * span
        back = (gn - g) * c0 > 0
        if big or back:
            if dy > tiny:
                dy /= 4
                continue
            if back and np.isfinite(gn):
                yt, _, _, ok = _turning(y, rw, gamma, scale)
                return yt, AXIS if ok else LOST
            return y, LOST
        if gn * g <= 0:  # c = 0 between y and yn: bisection on g
            lo, hi, ga = y, yn, g
            for _ in range(200):
                m = 0.5 * (lo + hi)
                gm = _g(m, rw, gamma)
                if gm * ga > 0:
                    lo, ga = m, gm
                else:
                    hi = m
                if abs(hi - lo) <= 1e-14 * (1 + abs(m)):
                    break
            return 0.5 * (lo + hi), OK
        y, g = yn, gn
        dy = min(dy * 1.6, 0.01 * (1 + abs(yn)))
    return y, LOST


@njit(**_JIT)
def _leave_axis(y, cm, d2, rw, gamma, scale):
    """The complex eigenvalue (Re > 0) just past the turning point (y, cm) of g towards
    c = 0: omega - i y = sqrt(2 (cm - c) / g''); returns (omega, c, ok)."""
    delta = 1e-6 * (1 + abs(cm))
    sgn = 1.0 if cm > 0 else -1.0
    for _ in range(8):
        c = cm - sgn * delta
        d_sq = 2 * (cm - c) / d2
        if d_sq <= 0:
            return 0j, c, False
        d = math.sqrt(d_sq)
        x = complex(d, y)
        conv = False
        for _ in range(12):
            g, dg = _gd(x, rw, gamma, 0j, 0j)
            step = _div(g - c, dg)
            if not (np.isfinite(step.real) and np.isfinite(step.imag)):
                break
            x = x - step
            if abs(step) <= 1e-11 * (scale + abs(x)):
                conv = True
                break
        if conv and x.real > 0.5 * d:
            return x, c, True
        delta *= 4
    return 0j, 0.0, False


@njit(**_JIT)
def origin1(w0, c0, gamma, rw, da0, db0, scale, spec_w):
    """The c = 0 eigenvalues the locus through (w0, c0) comes from.

    Returns (mask, status): bit m of mask set for spec_w[m] reached (bit 62: an end
    that is none of them, e.g. a branch above the considered ones); status OK, or
    LOST / AXIS where the full tracer must decide.
    """
    kinds = np.zeros(16, np.int64)  # 0: complex follow from (w, c); 1: walk from (y, c) in direction sy
    ws = np.zeros(16, np.complex128)
    cs = np.zeros(16)
    sys_ = np.zeros(16)
    hs = np.zeros(16)  # first step in c of a complex follow
    n = 1
    if w0 == 0:  # on the axis at omega = 0: walk towards c = 0
        d = 1e-6 * scale
        slope = (_g(d, rw, gamma) - _g(-d, rw, gamma)) / (2 * d)
        if not np.isfinite(slope) or slope == 0:
            return 0, LOST
        kinds[0], ws[0], cs[0], sys_[0] = 1, 0j, c0, 1.0 if -c0 * slope > 0 else -1.0
    else:
        kinds[0], ws[0], cs[0], hs[0] = 0, w0, c0, 0.125 * abs(c0)
    mask = 0
    for _ in range(24):
        if n == 0:
            return mask, OK
        n -= 1
        kind, w, c, sy = kinds[n], ws[n], cs[n], sys_[n]
        if kind == 0:
            w, c, st = _follow_c(w, c, hs[n], gamma, rw, da0, db0, scale)
            if st == LOST:
                return mask, LOST
            if st == AXIS:  # merging with its mirror: two imaginary eigenvalues before
                y, cm, d2, ok = _turning(w.imag, rw, gamma, scale)
                if not ok or abs(y - w.imag) > 0.1 * (scale + abs(w)) or not abs(cm) <= abs(c) \
                        or cm * c <= 0 or n + 2 > 16:
                    return mask, AXIS
                for sgn in (1.0, -1.0):
                    kinds[n], ws[n], cs[n], sys_[n] = 1, complex(0.0, y), cm, sgn
                    n += 1
                continue
            end = w
        else:
            y, st = _walk(w.imag, c, sy, rw, gamma, da0, db0, scale)
            if st == LOST:
                return mask, LOST
            if st == AXIS:  # a turning point: one complex eigenvalue before
                yt, cm, d2, ok = _turning(y, rw, gamma, scale)
                if not ok or cm * c <= 0 or abs(cm) > abs(c):
                    return mask, AXIS
                x, cx, ok = _leave_axis(yt, cm, d2, rw, gamma, scale)
                if not ok:
                    return mask, AXIS
                kinds[n], ws[n], cs[n], hs[n] = 0, x, cx, 2 * abs(cx - cm)
                n += 1
                continue
            end = complex(0.0, y)
        best, dist = -1, np.inf
        for m in range(spec_w.size):
            dm = abs(spec_w[m] - end)
            if dm < dist:
                best, dist = m, dm
        if best >= 0 and dist <= 1e-6 * (scale + abs(end)):
            mask |= 1 << best
        else:
            mask |= 1 << 62
    return mask, AXIS


@njit(**_JIT)
def origins(w0, c0, gamma, rw, da0, db0, scale, spec_w):
    """`origin1` for every point k (arrays); returns (mask, status)."""
    n = w0.size
    mask = np.empty(n, np.int64)
    st = np.empty(n, np.int64)
    for k in range(n):
        mask[k], st[k] = origin1(w0[k], c0[k], gamma[k], rw, da0[k], db0[k], scale, spec_w)
    return mask, st


def warm() -> None:
    """Compile (first run after an install) or load from the disk cache every kernel, once per
    process: a parent calls it before starting worker processes so that they only load."""
    w = np.array([1.0 + 0.5j, 2.0])
    one, g = np.array([1.0]), np.array([0.5])
    zero = np.zeros(1, np.complex128)[0]
    for rw in (rows(2, 1, 2.0, 0.5, 0.0, 0.0, 0.0), rows(2, 1, 2.0, 0.5, 0.1, 0.01, 0.5)):
        z = roots_many(w, rw)
        weights_many(z, w, rw)
        scan_parts(w.real.copy(), rw)
        dets_from_roots(z, w, g, rw)
        polish(one, 2 * one, g, rw)
        sense(one, 1, g, rw)
        origins(w[:1], one, g, rw, np.zeros(1, np.complex128), np.zeros(1, np.complex128), 10.0, w)
        c0_newton(w[0], False, rw, True)
        gain_many(w, rw, 0.5, zero, zero)
        for kind in (FAMILY_C, FAMILY_U):
            fam = Family(kind, rw, 0.5, zero, zero, True)
            family_many(w, 1.0, fam)
            tracer_newton(w[0], 1.0, 2, 10.0, fam)
            tracer_newton_axis(1.0, 1.0, 2, 10.0, fam)
    scan(z, np.ones(2, np.complex128), np.ones((2, 4), np.complex128), w.real.copy(), g, 1.0,
         np.zeros((1, 4)), np.zeros((1, 4), np.int64))
    shapes(z, z, z.real.copy(), w.real.copy())


# --- the c = 0 spectrum ---------------------------------------------------------

@njit(**_JIT)
def _c0f(w, rw, deflate):
    """F(omega) = D_a e^logscale at c = 0 (divided by -i omega where the rigid rotation is deflated)."""
    if deflate and w == 0:
        w = DEFLATED_ZERO
    if w == 0:
        return complex(np.nan, np.nan)
    da, _, ls = _det_at(w, rw, 0.0)
    val = da * math.exp(ls)
    return _div(val, -1j * w) if deflate else val


@njit(**_JIT)
def c0_newton(w, on_axis, rw, deflate):
    """Newton on F(., u_e) at c = 0 from w (on the imaginary axis: on the real f(y) = F(i y)),
    central-difference derivative, |step| <= NEWTON_TOL (1 + |omega|), at most 12 iterations (as
    `Tracer.newton`); returns (omega, converged)."""
    x = w.imag if on_axis else w
    for _ in range(12):
        h = DIFF_STEP * (1.0 + abs(x))
        if on_axis:
            f0 = _c0f(complex(0.0, x.real), rw, deflate).real + 0j
            d = (_c0f(complex(0.0, x.real + h), rw, deflate).real
                 - _c0f(complex(0.0, x.real - h), rw, deflate).real) / (2 * h) + 0j
        else:
            f0 = _c0f(x, rw, deflate)
            d = (_c0f(x + h, rw, deflate) - _c0f(x - h, rw, deflate)) / (2 * h)
        if not (np.isfinite(f0.real) and np.isfinite(f0.imag)) or d == 0 \
                or not (np.isfinite(d.real) and np.isfinite(d.imag)):
            break
        step = f0 / d
        x = x - (step.real if on_axis else step)
        if abs(step) <= NEWTON_TOL * (1.0 + abs(x)):
            return (complex(0.0, x.real) if on_axis else complex(x)), True
    return (complex(0.0, x.real) if on_axis else complex(x)), False


# --- mode shapes ----------------------------------------------------------------

@njit(**_JIT)
def shapes(z, x, shift, u):
    """f^(k)(u) = sum_n x_n z_n^k exp(z_n u - shift_n), k = 0..3, for every row (eigenpair) of
    z, x, shift (n, 4) at the points u: arrays (4, n, len(u))."""
    n, m = z.shape[0], u.size
    out = np.empty((4, n, m), np.complex128)
    for i in range(n):
        for j in range(m):
            f0 = f1 = f2 = f3 = 0j
            for k in range(4):
                zk = z[i, k]
                b = np.exp(u[j] * zk - shift[i, k]) * x[i, k]
                f0 += b
                b = b * zk
                f1 += b
                b = b * zk
                f2 += b
                f3 += b * zk
            out[0, i, j], out[1, i, j], out[2, i, j], out[3, i, j] = f0, f1, f2, f3
    return out


# --- the tracer's functions (solver._continuation.Tracer: loci, fallback, tracking) ---------

@njit(**_JIT)
def _fam(w, p, fam):
    """F(omega, p) of the family `fam`: (D_a - p D_b) e^logscale (FAMILY_C, p = c; da0, db0 at
    omega = 0) or D_a e^logscale at c = 0 and u_e = p (FAMILY_U), divided by -i omega where
    the rigid rotation is deflated (omega = 0 taken as DEFLATED_ZERO there)."""
    if fam.kind == FAMILY_U:
        return _c0f(w, _at_u(fam.rows, p), fam.deflate)
    x = w
    if fam.deflate and x == 0:
        x = DEFLATED_ZERO
    if x == 0:
        da, db, ls = fam.da0, fam.db0, 0.0
    else:
        da, db, ls = _det_at(x, fam.rows, fam.gamma)
    val = (da - p * db) * math.exp(ls)
    return _div(val, -1j * x) if fam.deflate else val


@njit(**_JIT)
def family_many(w, p, fam):
    """F(omega, p) of `_fam` at each omega."""
    out = np.empty(w.size, np.complex128)
    for k in range(w.size):
        out[k] = _fam(w[k], p, fam)
    return out


@njit(**_JIT)
def gain_many(w, rw, gamma, da0, db0):
    """c(omega) = D_a / D_b at each omega (nan where D_b = 0)."""
    out = np.empty(w.size, np.complex128)
    for k in range(w.size):
        out[k] = gain1(w[k], rw, gamma, da0, db0)
    return out


@njit(**_JIT)
def tracer_newton(x, p, maxit, scale, fam):
    """`Tracer.newton`: complex Newton on F(., p) from x, central-difference derivative,
    |step| <= NEWTON_TOL (scale + |x|); returns (x, converged, iterations)."""
    for it in range(1, maxit + 1):
        h = DIFF_STEP * (1.0 + abs(x))
        f0 = _fam(x, p, fam)
        fp = _fam(x + h, p, fam)
        fm = _fam(x - h, p, fam)
        d = (fp - fm) / (2 * h)
        if not (np.isfinite(f0.real) and np.isfinite(f0.imag)) or d == 0 \
                or not (np.isfinite(d.real) and np.isfinite(d.imag)):
            return x, False, it
        step = f0 / d
        x = x - step
        if abs(step) <= NEWTON_TOL * (scale + abs(x)):
            return x, True, it
    return x, False, maxit


@njit(**_JIT)
def tracer_newton_axis(y, p, maxit, scale, fam):
    """`Tracer.newton_axis`: real Newton on f(y) = F(i y, p) from y, as `tracer_newton`."""
    for it in range(1, maxit + 1):
        h = DIFF_STEP * (1.0 + abs(y))
        f0 = _fam(complex(0.0, y), p, fam).real
        fp = _fam(complex(0.0, y + h), p, fam).real
        fm = _fam(complex(0.0, y - h), p, fam).real
        d = (fp - fm) / (2 * h)
        if not np.isfinite(f0) or d == 0 or not np.isfinite(d):
            return y, False, it
        step = f0 / d
        y = y - step
        if abs(step) <= NEWTON_TOL * (scale + abs(y)):
            return y, True, it
    return y, False, maxit
