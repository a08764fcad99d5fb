"""Sweeps of the critical point over a (gamma, u_e) grid (critical surfaces).

Each u_e column of a law is one call of the engine (`_engine.neutral`, the same
code as `critical`): the roots on the omega grid are computed once and shared by
every gamma and both signs.  `fallbacks` counts the points whose follow-back met
the imaginary axis and was decided by the full tracer.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _engine, codec
from ._critical import _bands, _unstable
from ._laws import (BETA_REF, Law, Mechanism, check_beta, check_branches, check_end, check_gamma, check_law,
                    check_u_e, end_fields)
from ._truncation import branches_k2, sensitive
from ._waveform import onset_metrics

__all__ = ["SweepResult", "sweep_column", "sweep", "check_sweep"]

FIELDS = ("c_cr", "omega_cr", "band", "eta", "k_bar", "psf", "wave_speed", "eta_star",
          "positive_thrust", "thrust_te", "power_te", "eta_te")


@codec.record({"mechanism": "m", "gamma": "F", "u_e": "F", "beta": "f", "branches": "i",
               "c_cr": "F", "omega_cr": "F", "kind": "S", "band": "I", "mode": "S",
               **codec.each("F", "eta", "k_bar", "psf", "wave_speed", "eta_star"), "positive_thrust": "B",
               "fallbacks": "i", "thrust_te": "F?", "power_te": "F?", "eta_te": "F?",
               "truncation_sensitive": "B?", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class SweepResult:
    """Critical surfaces of one mechanism on a grid: arrays indexed [i, j] for gamma[i], u_e[j].

    Each point is what `critical` gives there (``method='neutral'``), with the onset-waveform
    metrics of `waveform`. Values that do not exist are NaN (floats), 0 (`band`) or empty (`mode`).

    Attributes
    ----------
    mechanism : Mechanism
        The mechanism.
    gamma : numpy.ndarray
        Sensor positions, float, shape (n,), in (0, 1].
    u_e : numpy.ndarray
        Flow speeds, float, shape (m,), in (0, 40].
    beta : float
        Mass fraction m_e/(m_e + m_b).
    branches : int
        Number of branches K considered.
    c_cr, omega_cr : numpy.ndarray
        Critical gain (signed) and frequency, float64, shape (n, m).
    kind : numpy.ndarray
        ``'flutter'``, ``'divergence'``, ``'unstable_without_feedback'``, ``'none'`` or
        ``'failed'`` (did not converge), str, shape (n, m).
    band : numpy.ndarray
        Frequency band j (0 where undefined), int, shape (n, m).
    mode : numpy.ndarray
        Branch label ``'k'`` or ``'k1-k2'`` ('' where undefined), str, shape (n, m).
    eta, k_bar, psf, wave_speed, eta_star : numpy.ndarray
        Onset-waveform metrics as in `Waveform`, float, shape (n, m).
    positive_thrust : numpy.ndarray
        Thrust > 0, bool, shape (n, m).
    fallbacks : int
        Points whose follow-back the full tracer decided.
    thrust_te, power_te, eta_te : numpy.ndarray or None
        Trailing-edge metrics as in `Waveform`; None when not computed (an atlas of format 1).
    truncation_sensitive : numpy.ndarray or None
        The critical point changes with two more branches (see `truncation_check`), bool; None
        when not computed (a sweep without ``truncation=True``, an atlas of format 1).
    mu, j, phi : float
        The end body of the beam (docs/model.md section 8); 0, 0, 0 is the study's free end.

    See Also
    --------
    sweep, run_sweep : compute them.
    load_shipped_atlas : the shipped ones.
    write_sweep : write them as npz, csv or json.

    Examples
    --------
    >>> import solver
    >>> r = solver.sweep([solver.CASES[3]], gamma=[0.5, 0.85], u_e=[5.0])["moment/slope/+"]
    >>> r.c_cr.shape, str(r.kind[1, 0]), round(float(r.c_cr[1, 0]), 4)
    ((2, 1), 'flutter', 2.2825)
    """

    mechanism: Mechanism
    gamma: np.ndarray
    u_e: np.ndarray
    beta: float
    branches: int
    c_cr: np.ndarray
    omega_cr: np.ndarray
    kind: np.ndarray
    band: np.ndarray
    mode: np.ndarray
    eta: np.ndarray
    k_bar: np.ndarray
    psf: np.ndarray
    wave_speed: np.ndarray
    eta_star: np.ndarray
    positive_thrust: np.ndarray
    fallbacks: int
    thrust_te: np.ndarray | None = None
    power_te: np.ndarray | None = None
    eta_te: np.ndarray | None = None
    truncation_sensitive: np.ndarray | None = None
    mu: float = 0.0  #: the end body (zeros: the study's free end); bands and branches are its beam's
    j: float = 0.0
    phi: float = 0.0


# --- one u_e column for one law, all gamma, both signs ---------------------------

def sweep_column(law: Law, gamma: np.ndarray, u_e: float, beta: float = BETA_REF,
                 branches: int | None = None, signs=("+", "-"), end=None):
    """Critical points of `law` at every gamma for one u_e: {sign: dict of arrays}."""
    branches = check_branches(branches, law)
    end = check_end(end)
    if not u_e > 0:
        raise ValueError(f"u_e must be > 0 in a sweep (no stable state without flow), got {u_e!r}")
    gamma = np.asarray(gamma, dtype=float)
    ng = len(gamma)
    spec = _engine.start_spectrum(law, u_e, beta, branches, end)
    res = {}

    def empty():
        d = {k: np.full(ng, np.nan) for k in FIELDS}
        d["band"] = np.zeros(ng, dtype=int)
        d["positive_thrust"] = np.zeros(ng, dtype=bool)
        d["kind"] = np.full(ng, "none", dtype="<U26")
        d["mode"] = np.full(ng, "", dtype="<U16")
        d["fallback"] = np.zeros(ng, dtype=bool)
        return d

    unstable = _unstable(spec)
    if unstable or not all(s.converged for s in spec):
        for sg in signs:
            d = empty()
            if unstable:
                d["c_cr"][:] = 0.0
                d["omega_cr"][:] = abs(unstable.omega.real)
                d["kind"][:] = "unstable_without_feedback"
                d["mode"][:] = str(unstable.label)
            else:
                d["kind"][:] = "failed"
            res[sg] = d
        return res
    for sg, e in _engine.neutral(law, gamma, u_e, beta, branches, signs, spec, end).items():
        d = empty()
        for k in ("c_cr", "omega_cr", "kind", "mode"):
            d[k] = e[k]
        d["kind"][~e["success"]] = "failed"
        d["fallback"] = e["traced"]
        fl = d["kind"] == "flutter"
        d["band"][fl] = _bands(law.bc, d["omega_cr"][fl], end)
        met = onset_metrics(law, gamma[fl], u_e, beta, d["omega_cr"][fl], d["c_cr"][fl], end=end)
        for key, val in met.items():
            d[key][fl] = val
        res[sg] = d
    return res


def check_sweep(mechanisms, gamma, u_e, beta, branches):
    """Validated (mechanisms, gamma, u_e, beta) of a sweep; ValueError/TypeError naming the input."""
    values = lambda v: np.atleast_1d(np.asarray(v, dtype=object))  # ragged input too
    gamma = np.array([check_gamma(g) for g in values(gamma)], dtype=float)
    u_e = np.array([check_u_e(u) for u in values(u_e)], dtype=float)
    if np.any(u_e == 0):
        raise ValueError("u_e must be > 0 in a sweep (no stable state without flow)")
    if not len(gamma) or not len(u_e):
        raise ValueError(f"gamma and u_e must each have at least one value, got {len(gamma)} and {len(u_e)}")
    beta = check_beta(beta)
    try:
        mechanisms = [check_law(m, Mechanism, "each of mechanisms") for m in mechanisms]
    except TypeError as exc:
        raise TypeError(f"mechanisms must be a list of solver.Mechanism: {exc}") from None
    for m in mechanisms:
        check_branches(branches, m.law)
    return mechanisms, gamma, u_e, beta


def sweep(mechanisms, gamma, u_e, beta: float = BETA_REF, branches: int | None = None,
          progress=None, truncation: bool = False, end=None) -> dict:
    """Compute the critical surfaces of each mechanism on the grid gamma x u_e, in this process.

    Each u_e column of a law is one call of the engine behind `critical` (all gamma at once,
    both signs), so a sweep gives the per-point answer by construction; mechanisms of one law share
    all work.

    Parameters
    ----------
    mechanisms : list of Mechanism
        The mechanisms to sweep.
    gamma : array_like of float
        Sensor positions, each in (0, 1].
    u_e : array_like of float
        Flow speeds, each in [1e-6, 40].
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches` of each law.
    progress : callable, optional
        ``progress(done, total)``, called after each u_e column.
    truncation : bool, optional
        Also sweep with two more branches and fill ``truncation_sensitive`` (about twice the
        time); default False.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8) of every mechanism's beam; None
        (default) is the study's free end.

    Returns
    -------
    dict of str to SweepResult
        One result per mechanism, keyed ``'actuation/sensing/sign'``.

    Raises
    ------
    ValueError
        If a value is outside its range (the message names it), a u_e is 0, or a grid is empty.
    TypeError
        If `mechanisms` is not a list of `Mechanism`, or `truncation` is not a bool.

    See Also
    --------
    run_sweep : the same in parallel or on a cluster, cached chunk by chunk.

    Examples
    --------
    >>> import solver
    >>> out = solver.sweep([solver.CASES[3]], gamma=[0.5, 0.85], u_e=[5.0])
    >>> r = out["moment/slope/+"]
    >>> print(r.kind[:, 0], r.c_cr[:, 0].round(4))
    ['flutter' 'flutter'] [9.9923 2.2825]
    """
    mechanisms, gamma, u_e, beta = check_sweep(mechanisms, gamma, u_e, beta, branches)
    end = check_end(end)
    if not isinstance(truncation, (bool, np.bool_)):
        raise TypeError(f"truncation must be True or False, got {truncation!r}")
    laws = {}
    for m in mechanisms:
        laws.setdefault(m.law, []).append(m.sign)
    k2 = {law: branches_k2(check_branches(branches, law)) if truncation else None for law in laws}
    total = sum(len(u_e) * (1 + (k2[law] is not None)) for law in laws)
    done = 0
    cols = {m.key: [] for m in mechanisms}
    for law, signs in laws.items():
        for u in u_e:
            col = sweep_column(law, gamma, float(u), beta, branches, tuple(signs), end)
            done += 1
            if k2[law] is not None:
                check = sweep_column(law, gamma, float(u), beta, k2[law], tuple(signs), end)
                for sg in signs:
                    a, b = col[sg], check[sg]
                    a["truncation_sensitive"] = sensitive(a["kind"], a["mode"], a["c_cr"],
                                                          b["kind"], b["mode"], b["c_cr"])
                done += 1
            for sg in signs:
                cols[Mechanism(law.actuation, law.sensing, sg).key].append(col[sg])
            if progress:
                progress(done, total)
    out = {}
    for m in mechanisms:
        c = cols[m.key]
        stack = lambda k: np.stack([x[k] for x in c], axis=1) if k in c[0] else None
        out[m.key] = SweepResult(m, gamma, u_e, beta, check_branches(branches, m.law),
                                 stack("c_cr"), stack("omega_cr"), stack("kind"), stack("band"),
                                 stack("mode"), stack("eta"), stack("k_bar"), stack("psf"),
                                 stack("wave_speed"), stack("eta_star"), stack("positive_thrust"),
                                 int(sum(x["fallback"].sum() for x in c)), stack("thrust_te"),
                                 stack("power_te"), stack("eta_te"), stack("truncation_sensitive"),
                                 **end_fields(end))
    return out
