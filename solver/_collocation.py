"""Chebyshev collocation eigenvalues of the feedback-controlled beam in axial flow.

Non-dimensional model on u in [0, 1]; f: mode shape, omega: complex eigenvalue,
u_e >= 0: flow speed, beta in (0, 1): mass ratio, c: feedback gain,
gamma in (0, 1]: sensor position:

    f'''' + u_e^2 f'' + 2 i sqrt(beta) u_e omega f' - omega^2 f = 0,
    f(0) = 0,  f''(1) = 0,  f'''(1) = 0,  A(0) = c B(gamma),

or, with an end body (mu, j, phi) at u = 1 (docs/model.md section 8), the end rows

    f''(1) - j omega^2 f'(1) = 0,
    f'''(1) + mu omega^2 f(1) + phi (u_e^2 f'(1) + i omega sqrt(beta) u_e f(1)) = 0,

actuation A: "moment" -> f'', "angle" -> f';
sensing   B: "curvature" -> f'', "slope" -> f', "displacement" -> f.

Two discretisations on the n+1 Chebyshev-Gauss-Lobatto points of [0, 1]:

* "integral" (default): the unknown is v = f'''' (degree-n Chebyshev series)
  plus a cubic, f = J^4 v + a0 + a1 u + a2 u^2 + a3 u^3 (J = integration from
  u = 0). The ODE is collocated at the nodes and the four boundary rows are
  exact point evaluations. All operators are O(1): the low eigenvalues come out
  to ~1e-14..1e-12 relative without flow and ~1e-12..1e-9 with strong flow.
* "differentiation": classical row-replacement collocation with D1..D4 and
  barycentric rows at gamma. D4 has norm ~ n^8, which limits the accuracy of
  the lowest eigenvalues to ~1e-8..1e-5 (worse for larger n).

Both are cast with omega = i sigma, which makes the quadratic pencil
K + sigma C + sigma^2 M real, so the spectrum is exactly symmetric under
omega -> -conj(omega).  The end rows are quadratic in sigma too: f''(1) + j sigma^2 f'(1)
and f'''(1) + phi u_e^2 f'(1) - phi sqrt(beta) u_e sigma f(1) - mu sigma^2 f(1), so they
enter K, C and M (and stay linear in the companion form [f, sigma f]).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

_ACTUATION_ORDER = {"moment": 2, "angle": 1}
_SENSING_ORDER = {"curvature": 2, "slope": 1, "displacement": 0}


def chebyshev_nodes(n: int) -> np.ndarray:
    """n+1 Gauss-Lobatto points on [0, 1], ordered u[0] = 1 ... u[n] = 0."""
    return (np.cos(np.pi * np.arange(n + 1) / n) + 1.0) / 2.0


def differentiation_matrices(n: int) -> list[np.ndarray]:
    """[I, D1, D2, D3, D4]: d^k/du^k on chebyshev_nodes(n) (the [-1, 1] matrix times 2^k)."""
    j = np.arange(n + 1)
    x = np.cos(np.pi * j / n)
    cw = np.where((j == 0) | (j == n), 2.0, 1.0) * (-1.0) ** j
    d = np.outer(cw, 1.0 / cw) / (x[:, None] - x[None, :] + np.eye(n + 1))
    d -= np.diag(d.sum(axis=1))  # negative-sum trick for the diagonal
    d *= 2.0
    mats = [np.eye(n + 1)]
    for _ in range(4):
        mats.append(d @ mats[-1])
    return mats


def barycentric_row(n: int, point: float) -> np.ndarray:
    """Weights w with w @ f(nodes) = p(point), p the interpolant on chebyshev_nodes(n)."""
    diff = point - chebyshev_nodes(n)
    w = np.zeros(n + 1)
    hit = np.flatnonzero(np.abs(diff) <= 1e-14)
    if hit.size:
        w[hit[0]] = 1.0
        return w
    lam = (-1.0) ** np.arange(n + 1)
    lam[[0, n]] *= 0.5
    t = lam / diff
    return t / t.sum()


def _chebyshev_integration(m: int) -> np.ndarray:
    """(m+2) x (m+1) map of Chebyshev coefficients (x in [-1, 1]) to those of int_{-1}^x."""
    q = np.zeros((m + 2, m + 1))
    q[1, 0] = 1.0
    if m >= 1:
        q[2, 1] = 0.25
    k = np.arange(2, m + 1)
    q[k + 1, k] = 1.0 / (2.0 * (k + 1))
    q[k - 1, k] = -1.0 / (2.0 * (k - 1))
    q[0] -= ((-1.0) ** np.arange(m + 2)) @ q  # vanish at x = -1 (u = 0)
    return q


def _chebyshev_values(deg: int, u: np.ndarray) -> np.ndarray:
    """T_j(2u - 1) for j = 0..deg at points u (rows)."""
    x = np.clip(2.0 * np.atleast_1d(u) - 1.0, -1.0, 1.0)
    return np.cos(np.outer(np.arccos(x), np.arange(deg + 1)))


def _end_rows(end, u_e, beta, value, slope, shear, curvature):
    """The two end rows in K, C, M from the rows giving f, f', f''' and f'' at u = 1."""
    mu, j, phi = end
    K = np.vstack([curvature, shear + phi * u_e ** 2 * slope])
    C = np.vstack([np.zeros_like(value), -phi * np.sqrt(beta) * u_e * value])
    M = np.vstack([j * slope, -mu * value])
    return K, C, M


def _integral_pencil(ka, kb, gamma, u_e, c, beta, n, end=None):
    """K, C, M (sigma form) for unknowns [Chebyshev coeffs of v = f'''', a0..a3]."""
    N = n + 1
    J = [np.eye(N)]  # J[k]: coefficients of (d/du)^-k v, degree n + k
    for k in range(1, 5):
        J.append(0.5 * _chebyshev_integration(n + k - 1) @ J[-1])

    def evaluate(d, pts):
        """Rows giving f^(d)(pts) = (J^(4-d) v)(pts) + cubic^(d)(pts)."""
        pts = np.atleast_1d(np.asarray(pts, dtype=float))
        cubic = np.zeros((pts.size, 4))
        for p in range(d, 4):
            cubic[:, p] = np.prod(np.arange(p - d + 1, p + 1)) * pts ** (p - d)
        return np.hstack([_chebyshev_values(n + 4 - d, pts) @ J[4 - d], cubic])

    u = chebyshev_nodes(n)
    F0, F1, F2 = (evaluate(d, u) for d in range(3))
    V = np.hstack([_chebyshev_values(n, u), np.zeros((N, 4))])
    bc = np.vstack([
        evaluate(0, 0.0),  # f(0) = 0
        evaluate(2, 1.0),  # f''(1) = 0
        evaluate(3, 1.0),  # f'''(1) = 0
        evaluate(ka, 0.0) - c * evaluate(kb, gamma),  # A(0) = c B(gamma)
    ])
    zero = np.zeros_like(bc)
    bc_c, bc_m = zero.copy(), zero.copy()
    if end is not None:  # rows 2 and 3: the end rows
        bc[1:3], bc_c[1:3], bc_m[1:3] = _end_rows(end, u_e, beta, *(evaluate(d, 1.0) for d in (0, 1, 3, 2)))
    norm = np.abs(bc).max(axis=1, keepdims=True)
    bc /= norm
    K = np.vstack([V + u_e**2 * F2, bc])
    C = np.vstack([-2.0 * np.sqrt(beta) * u_e * F1, bc_c / norm])
    M = np.vstack([F0, bc_m / norm])
    return K, C, M


def _differentiation_pencil(ka, kb, gamma, u_e, c, beta, n, end=None):
    """K, C, M (sigma form) for nodal values with four rows replaced by the BCs."""
    D = differentiation_matrices(n)
    K = D[4] + u_e**2 * D[2]
    C = -2.0 * np.sqrt(beta) * u_e * D[1]
    M = np.eye(n + 1)
    s = 1.0 / np.abs(K).max(axis=1, keepdims=True)  # row scaling: essential here
    K, C, M = K * s, C * s, M * s
    bc = {
        0: D[2][0],  # f''(1) = 0      (u = 1 is node 0)
        1: D[3][0],  # f'''(1) = 0
        n - 1: D[ka][n] - c * (barycentric_row(n, gamma) @ D[kb]),  # A(0) = c B(gamma)
        n: D[0][n],  # f(0) = 0        (u = 0 is node n)
    }
    for row, vec in bc.items():
        K[row] = vec / np.abs(vec).max()
        C[row] = 0.0
        M[row] = 0.0
    if end is not None:  # rows 0 and 1: the end rows
        ends = _end_rows(end, u_e, beta, *(D[d][0] for d in (0, 1, 3, 2)))
        norm = np.abs(ends[0]).max(axis=1, keepdims=True)
        K[:2], C[:2], M[:2] = (e / norm for e in ends)
    return K, C, M


def collocation_eigenvalues(
    actuation: str,
    sensing: str,
    gamma: float,
    u_e: float,
    c: float,
    beta: float,
    n: int = 48,
    bound: float | None = None,
    method: str = "integral",
    end=None,
) -> np.ndarray:
    """Finite eigenvalues omega, sorted by (Re, Im); symbols as in the module docstring.

    n: Chebyshev degree (n+1 nodes); bound: keep only |omega| <= bound;
    method: "integral" (accurate, default) or "differentiation"; end: the end body
    (a solver.EndBody or None, the free end).  The same boundary rows as the determinant,
    discretised independently of it: the verifier of `solver.eigenvalues` and of the tests.
    Only the resolved part of the discrete spectrum, |omega| <= 2 n^2, is returned:
    beyond it the values are unconverged or spurious (e.g. large purely imaginary
    pairs coming from the singular M).
    """
    ka, kb = _ACTUATION_ORDER[actuation], _SENSING_ORDER[sensing]
    assert n >= 8 and 0.0 < gamma <= 1.0 and 0.0 < beta < 1.0 and u_e >= 0.0
    build = {"integral": _integral_pencil, "differentiation": _differentiation_pencil}[method]
    rows = None if end is None or end.free else (end.mu, end.j, end.phi)
    K, C, M = build(ka, kb, float(gamma), float(u_e), float(c), float(beta), n, rows)
    m = K.shape[0]
    Z, I = np.zeros((m, m)), np.eye(m)
    # x = [f, sigma f]:  [[0, I], [K, C]] x = sigma [[I, 0], [0, -M]] x
    alpha, beta_h = sla.eig(
        np.block([[Z, I], [K, C]]), np.block([[I, Z], [Z, -M]]),
        right=False, homogeneous_eigvals=True, check_finite=False,
    )
    cap = 2.0 * n**2 if bound is None else min(float(bound), 2.0 * n**2)
    keep = np.abs(beta_h) * cap >= np.abs(alpha)
    keep &= np.abs(beta_h) > 0.0
    omega = 1j * (alpha[keep] / beta_h[keep])
    omega = omega[np.abs(omega) <= cap]
    return omega[np.lexsort((omega.imag, omega.real))]
