"""Critical feedback gain c_cr and frequency omega_cr of a mechanism (docs/model.md section 4)."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import _engine
from ._engine import in_scope, start_spectrum, tracer
from ._laws import (BETA_REF, Law, Mechanism, check_beta, check_branches, check_end, check_gain, check_gamma,
                    check_law, check_u_e, end_fields)
from ._records import Crossing
from ._spectrum import natural_frequencies

__all__ = ["CriticalPoint", "critical", "gain_bound", "gain_loci", "Locus", "METHODS"]

METHODS = ("neutral", "tracking")


def gain_bound(law: Law) -> float:
    """Largest |c| searched: 100 times the law's order of magnitude of |c_cr|."""
    check_law(law)
    return _engine.gain_bound(law)


@dataclass(frozen=True)
class CriticalPoint:
    """Onset of instability for a mechanism at (gamma, u_e).

    c_cr: critical gain (carries the sign); omega_cr: Re(omega) of the crossing
    eigenvalue (0 for divergence); kind: 'flutter', 'divergence',
    'unstable_without_feedback' or 'none'; band: j with omega_cr in
    (Omega_{j-1}, Omega_j] (None unless flutter); mode: 'k' or 'k1-k2';
    branches: number of branches considered; mu, j, phi: the end body (zeros: the study's
    free end).  With an end body the branches, their numbers and the band edges Omega_j are
    those of the beam with that end body (its natural frequencies, `natural_frequencies(bc,
    count, end)`), not the study's.
    """

    actuation: str
    sensing: str
    sign: str
    gamma: float
    u_e: float
    beta: float
    c_cr: float | None
    omega_cr: float | None
    kind: str
    band: int | None
    mode: str | None
    branches: int
    method: str
    success: bool = True
    message: str = ""
    mu: float = 0.0
    j: float = 0.0
    phi: float = 0.0

    def to_dict(self) -> dict:
        return asdict(self)


def _band(bc: str, omega: float, end=None) -> int:
    return int(_bands(bc, np.array([omega]), end)[0])


def _bands(bc: str, omega: np.ndarray, end=None) -> np.ndarray:
    """Band of each flutter frequency: j with omega_{j-1} < omega <= omega_j (at least 1), the
    omega_j natural frequencies of the beam with its end body `end`."""
    nat = natural_frequencies(bc, 30, end)
    edges = nat if bc == "pinned" else np.concatenate([[0.0], nat])
    return np.maximum(np.searchsorted(edges, omega, side="left"), 1)


def critical(mech: Mechanism, gamma: float, u_e: float, beta: float = BETA_REF,
             branches: int | None = None, method: str = "neutral", end=None) -> CriticalPoint:
    """Critical point of `mech` at (gamma, u_e) by `method` ('neutral' or 'tracking').

    end : EndBody, optional
        The body at the free end (mass mu, rotary inertia j, end-force coefficient phi;
        docs/model.md section 8).  None (default) or EndBody() is the study's free end.
    """
    check_law(mech, Mechanism, "mech")
    end = check_end(end)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    if u_e == 0.0:
        raise ValueError("u_e must be > 0 for a critical point: without flow the beam at c = 0 "
                         "is undamped, so there is no stable state to start from")
    law = mech.law
    branches = check_branches(branches, law)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    base = dict(actuation=mech.actuation, sensing=mech.sensing, sign=mech.sign, gamma=gamma,
                u_e=u_e, beta=beta, branches=branches, method=method, **end_fields(end))
    spec = start_spectrum(law, u_e, beta, branches, end)
    unstable = _unstable(spec)
    if unstable:
        return CriticalPoint(**base, c_cr=0.0, omega_cr=float(abs(unstable.omega.real)),
                             kind="unstable_without_feedback", band=None, mode=str(unstable.label))
    if not spec or not all(s.converged for s in spec):
        return CriticalPoint(**base, c_cr=None, omega_cr=None, kind="none", band=None, mode=None,
                             success=False, message="could not converge the spectrum at c = 0")
    if method == "tracking":
        return _tracking(mech, gamma, u_e, beta, branches, spec, base, end)
    d = {k: v[0] for k, v in _engine.neutral(law, [gamma], u_e, beta, branches, (mech.sign,),
                                             spec, end)[mech.sign].items()}
    if not d["success"]:
        return _none(base, mech, False, d["message"])
    if d["kind"] == "none":
        return _none(base, mech)
    omega = float(d["omega_cr"])
    return CriticalPoint(**base, c_cr=float(d["c_cr"]), omega_cr=omega, kind=str(d["kind"]),
                         band=_band(law.bc, omega, end) if d["kind"] == "flutter" else None,
                         mode=str(d["mode"]))


def _unstable(spec):
    """The most unstable c = 0 eigenvalue (smallest Im omega < 0), or None."""
    return min((s for s in spec if s.unstable), key=lambda s: s.omega.imag, default=None)


def _result(base, mech, x: Crossing, ok=True, msg="", end=None):
    kind = "divergence" if x.omega == 0 else "flutter"
    omega = 0.0 if x.omega == 0 else float(abs(x.omega.real))
    band = _band(mech.law.bc, omega, end) if kind == "flutter" else None
    return CriticalPoint(**base, c_cr=float(mech.s * abs(x.value)) if x.value != 0 else 0.0, omega_cr=omega,
                         kind=kind, band=band, mode=x.mode, success=ok, message=msg)


def _none(base, mech, success=True, msg=""):
    bound = gain_bound(mech.law)
    return CriticalPoint(**base, c_cr=None, omega_cr=None, kind="none", band=None, mode=None,
                         success=success,
                         message=msg or f"no instability within the branches for |c| <= {bound:g}")


# --- tracking: the reference procedure ----------------------------------------

def _tracking(mech, gamma, u_e, beta, branches, spec, base, end=None):
    law = mech.law
    cmax = gain_bound(law)
    tr = tracer(law, gamma, u_e, beta, cmax, end)
    scope = in_scope(law.bc, branches)
    segs, crossings = tr.follow([(s.omega, s.label) for s in spec], 0.0, mech.s * cmax,
                                in_scope=scope, max_segments=300)
    bad = [x for x in crossings if x.destabilising and scope(x.label)]
    lost = [s for s in segs if s.end == "lost" and scope(s.label)]
    if bad:
        first = min(bad, key=lambda x: abs(x.value))
        lost = [s for s in lost if abs(s.p[-1]) < abs(first.value)]
        msg = "; ".join(s.message for s in lost)
        return _result(base, mech, first, ok=not lost, msg=msg, end=end)
    if lost:
        return _none(base, mech, False, "; ".join(s.message for s in lost))
    return _none(base, mech)


# --- loci ---------------------------------------------------------------------

@dataclass(frozen=True)
class Locus:
    """One smooth piece of an Argand diagram: parameter values and eigenvalues."""

    mode: str
    parameter: str  #: 'c' or 'u_e'
    values: np.ndarray
    omega: np.ndarray
    on_axis: bool
    end: str
    message: str = ""


def gain_loci(mech: Mechanism, gamma: float, u_e: float, c_end: float | None = None,
              beta: float = BETA_REF, branches: int | None = None, end=None):
    """Loci of every considered branch as c goes from 0 to c_end (default 1.2 |c_cr|, signed).

    end : EndBody, optional
        The body at the free end (docs/model.md section 8); None (default) is the study's beam.
        The loci start from the c = 0 spectrum of the beam with that end body.
    """
    check_law(mech, Mechanism, "mech")
    end = check_end(end)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    law = mech.law
    branches = check_branches(branches, law)
    if c_end is not None:
        c_end = check_gain(c_end, "c_end")
    if c_end is None:
        cp = critical(mech, gamma, u_e, beta, branches, end=end)
        c_end = 1.2 * cp.c_cr if cp.c_cr else mech.s * gain_bound(law) / 10
    spec = start_spectrum(law, u_e, beta, branches, end)
    tr = tracer(law, gamma, u_e, beta, max(abs(c_end), 1e-6), end)
    segs, crossings = tr.follow([(s.omega, s.label) for s in spec], 0.0, float(c_end), max_segments=300)
    return [Locus(str(s.label), "c", s.p, s.omega, s.on_axis, s.end, s.message) for s in segs], crossings
