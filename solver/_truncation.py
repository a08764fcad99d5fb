"""How much of a critical point is truncation: the same point with two more branches.

docs/model.md section 4 keeps the K lowest branches (11 pinned, 10 cantilever); an
instability that comes from the highest of them often walks up to whatever
branch is highest.  A critical point is *truncation-sensitive* when, with
K + 2 branches, its kind or its mode class (single 'k' or coupled 'k1-k2')
differs, or |c_cr(K + 2) - c_cr(K)| > 1 % of |c_cr(K)|, or either
computation failed (the answer is then not confirmed).  Branches are limited
to 1..MAX_BRANCHES: K = MAX_BRANCHES - 1 is checked against MAX_BRANCHES (one
more branch, reported as branches_k2), and K = MAX_BRANCHES cannot be checked
(None).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import codec
from ._critical import CriticalPoint, critical
from ._laws import MAX_BRANCHES, BETA_REF, Mechanism, check_branches, check_law

__all__ = ["EXTRA_BRANCHES", "REL_TOL", "TruncationCheck", "truncation_check", "branches_k2",
           "sensitive"]

EXTRA_BRANCHES = 2  #: branches added for the check
REL_TOL = 0.01  #: largest relative change of c_cr of a point that is not truncation-sensitive


def branches_k2(branches: int) -> int | None:
    """Branches of the check: branches + 2, capped at MAX_BRANCHES; None if no more are allowed."""
    k2 = min(int(branches) + EXTRA_BRANCHES, MAX_BRANCHES)
    return k2 if k2 > branches else None


def _coupled(mode) -> np.ndarray:
    return np.char.find(np.asarray(mode, dtype=str), "-") >= 0


def sensitive(kind, mode, c_cr, kind_k2, mode_k2, c_cr_k2) -> np.ndarray:
    """Truncation-sensitive flags of arrays of critical points (K) and their checks (K + 2).

    kind/mode are strings ('failed' or an unsuccessful point counts as not confirmed),
    c_cr floats with NaN where undefined.
    """
    kind, kind_k2 = np.asarray(kind, dtype=str), np.asarray(kind_k2, dtype=str)
    c, c2 = np.asarray(c_cr, dtype=float), np.asarray(c_cr_k2, dtype=float)
    both = np.isfinite(c) & np.isfinite(c2)
    moved = np.zeros(c.shape, dtype=bool)
    moved[both] = np.abs(c2[both] - c[both]) > REL_TOL * np.abs(c[both])
    moved |= np.isfinite(c) != np.isfinite(c2)
    return (kind != kind_k2) | (kind == "failed") | (_coupled(mode) != _coupled(mode_k2)) | moved


@codec.record({"critical": "CriticalPoint", "critical_k2": "CriticalPoint?", "branches_k2": "i?",
               "truncation_sensitive": "b?"})
@dataclass(frozen=True)
class TruncationCheck:
    """A critical point and the same point computed with two more branches.

    A point is truncation-sensitive when, with K + 2 branches, its kind or its mode class (single
    ``'k'`` or coupled ``'k1-k2'``) differs, or ``|c_cr_k2 - c_cr| > 1 %`` of ``|c_cr|``, or
    either computation failed (the answer is then not confirmed).

    Attributes
    ----------
    critical : CriticalPoint
        The point with K branches.
    critical_k2 : CriticalPoint or None
        The point with `branches_k2` branches; None if no check was possible.
    branches_k2 : int or None
        K + 2, capped at 14 (K = 13 is checked with 14); None for K = 14.
    truncation_sensitive : bool or None
        As above; None when no check was possible.
    c_cr_k2 : float or None
        c_cr of the check (None if undefined).

    See Also
    --------
    truncation_check : computes it.

    Examples
    --------
    >>> import solver
    >>> t = solver.truncation_check(solver.CASES[3], 0.85, 5.0)
    >>> t.branches_k2, t.truncation_sensitive
    (13, False)
    """

    critical: CriticalPoint
    critical_k2: CriticalPoint | None
    branches_k2: int | None
    truncation_sensitive: bool | None

    @property
    def c_cr_k2(self) -> float | None:
        return None if self.critical_k2 is None else self.critical_k2.c_cr


def _arrays(cp: CriticalPoint):
    kind = cp.kind if cp.success else "failed"
    return [kind], [cp.mode or ""], [np.nan if cp.c_cr is None else cp.c_cr]


def truncation_check(mech: Mechanism, gamma: float, u_e: float, beta: float = BETA_REF,
                     branches: int | None = None, method: str = "neutral", end=None) -> TruncationCheck:
    """Compute a critical point and its check with two more branches.

    The model keeps the K lowest branches (docs/model.md section 4); an instability from the
    highest of them often walks up to whatever branch is highest. This computes
    ``critical(mech, gamma, u_e, beta, branches, method)`` and again with K + 2 branches (capped
    at 14).

    Parameters
    ----------
    mech : Mechanism
        The mechanism.
    gamma : float
        Sensor position x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed, in [1e-6, 40].
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches`.
    method : {'neutral', 'tracking'}, optional
        How the critical points are found (see `critical`).
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); None (default) is the study's beam.

    Returns
    -------
    TruncationCheck
        Both points and whether the first is truncation-sensitive.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).
    TypeError
        If `mech` is not a `Mechanism`.

    Examples
    --------
    Case 1 at gamma = 0.1, u_e = 0.5 comes from the highest branch and moves with it:

    >>> import solver
    >>> t = solver.truncation_check(solver.CASES[1], 0.1, 0.5)
    >>> print(f"{t.critical.c_cr:.3f} (mode {t.critical.mode}) -> {t.c_cr_k2:.3f} (mode {t.critical_k2.mode})")
    -1.954 (mode 10) -> -1.151 (mode 12)
    >>> t.truncation_sensitive
    True
    """
    check_law(mech, Mechanism, "mech")
    cp = critical(mech, gamma, u_e, beta, branches, method, end)
    k2 = branches_k2(check_branches(branches, mech.law))
    if k2 is None:
        return TruncationCheck(cp, None, None, None)
    cp2 = critical(mech, gamma, u_e, beta, k2, method, end)
    flag = bool(sensitive(*_arrays(cp), *_arrays(cp2))[0])
    return TruncationCheck(cp, cp2, k2, flag)
