"""Sweeps of the critical point over a (gamma, u_e) grid (critical surfaces).

Each u_e column of a law is one call of the engine (`_engine.neutral`, the same
code as `critical`): the roots on the omega grid are computed once and shared by
every gamma and both signs.  `fallbacks` counts the points whose follow-back met
the imaginary axis and was decided by the full tracer.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _engine
from ._critical import _bands, _unstable
from ._laws import (BETA_REF, Law, Mechanism, check_beta, check_branches, check_end, check_gamma, check_law,
                    check_u_e, end_fields)
from ._truncation import branches_k2, sensitive
from ._waveform import onset_metrics

__all__ = ["SweepResult", "sweep_column", "sweep", "check_sweep"]

FIELDS = ("c_cr", "omega_cr", "band", "eta", "k_bar", "psf", "wave_speed", "eta_star",
          "positive_thrust", "thrust_te", "power_te", "eta_te")


@dataclass(frozen=True)
class SweepResult:
    """Critical surfaces of one mechanism: arrays indexed [i, j] for gamma[i], u_e[j].

    c_cr (signed), omega_cr, kind ('flutter', 'divergence',
    'unstable_without_feedback', 'none', 'failed'), band (0 where undefined),
    mode, and the onset-waveform metrics eta, k_bar, psf, wave_speed, eta_star
    (NaN where undefined) and positive_thrust.  fallbacks counts the points
    whose follow-back the full tracer decided.  thrust_te, power_te, eta_te: the
    trailing-edge metrics (see Waveform; NaN where undefined);
    truncation_sensitive: the critical point changes with two more branches
    (see solver.truncation_check).  Each of these four is None when it was not
    computed (an atlas of format version 1; a sweep without truncation=True).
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
    """Critical surfaces of each mechanism on the grid gamma x u_e: {key: SweepResult}.

    Mechanisms of one law share all work. `progress(done, total)` is called after
    each u_e column.  truncation: also sweep with two more branches (capped, see
    solver.truncation_check) and fill truncation_sensitive (about twice the
    time).  Runs in this process; see solver.atlas for parallel runs.

    end : EndBody, optional
        The body at the free end (docs/model.md section 8) of every mechanism's beam; None
        (default) is the study's free end.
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
