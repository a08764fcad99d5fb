"""Critical feedback gain c_cr and frequency omega_cr of a mechanism (MODEL.md section 4)."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq

from ._continuation import Tracer
from ._det import dets, gain_of
from ._laws import (BETA_REF, Law, Mechanism, check_beta, check_branches, check_gain, check_gamma,
                    check_law, check_u_e)
from ._spectrum import c0_spectrum, first_branch, mode_label, natural_frequencies

__all__ = ["CriticalPoint", "critical", "gain_bound", "gain_loci", "Locus", "METHODS"]

METHODS = ("neutral", "tracking")

#: order of magnitude of |c_cr| per law over the reference domains (MODEL.md section 4)
_ORDER = {("moment", "curvature"): 1.0, ("moment", "slope"): 10.0, ("moment", "displacement"): 100.0,
          ("angle", "curvature"): 0.1, ("angle", "slope"): 1.0, ("angle", "displacement"): 10.0}


def gain_bound(law: Law) -> float:
    """Largest |c| searched: 100 times the law's order of magnitude of |c_cr|."""
    check_law(law)
    return 100.0 * _ORDER[(law.actuation, law.sensing)]


@dataclass(frozen=True)
class CriticalPoint:
    """Onset of instability for a mechanism at (gamma, u_e).

    c_cr: critical gain (carries the sign); omega_cr: Re(omega) of the crossing
    eigenvalue (0 for divergence); kind: 'flutter', 'divergence',
    'unstable_without_feedback' or 'none'; band: j with omega_cr in
    (Omega_{j-1}, Omega_j] (None unless flutter); mode: 'k' or 'k1-k2';
    branches: number of branches considered.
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

    def to_dict(self) -> dict:
        return asdict(self)


def _band(bc: str, omega: float) -> int:
    nat = natural_frequencies(bc, 30)
    edges = nat if bc == "pinned" else np.concatenate([[0.0], nat])
    j = int(np.searchsorted(edges, omega, side="left"))
    return max(j, 1)


def _family(law: Law, gamma: float, u_e: float, beta: float):
    """F(omega, c) = det Z / V (deflated by the rigid rotation when it never moves)."""
    deflate = law.actuation == "moment" and law.sensing == "curvature"

    def func(w, c):
        w = np.asarray(w, dtype=complex)
        if deflate:
            w = np.where(w == 0, 1e-9j, w)
        da, db, ls = dets(w, law, gamma, u_e, beta)
        val = (da - c * db) * np.exp(ls)
        return val / (-1j * w) if deflate else val

    return func


def _tracer(law, gamma, u_e, beta, cmax):
    nat = natural_frequencies(law.bc, 11)
    return Tracer(_family(law, gamma, u_e, beta), scale=max(10.0, nat[-1] / 20),
                  h0=1e-4 * cmax, h_max=cmax / 40,
                  gain=lambda w: gain_of(w, law, gamma, u_e, beta))


def _in_scope(bc: str, branches: int):
    k0 = first_branch(bc)
    allowed = set(range(k0, k0 + branches))
    return lambda lab: bool(lab) and all(isinstance(k, int) and k in allowed for k in lab)


def _start_spectrum(law, u_e, beta, branches):
    spec = c0_spectrum(law.bc, u_e, beta, branches)
    if law.actuation == "moment" and law.sensing == "curvature":
        spec = [s for s in spec if s[0] != 0]  # the rigid rotation never moves
    return spec


def critical(mech: Mechanism, gamma: float, u_e: float, beta: float = BETA_REF,
             branches: int | None = None, method: str = "neutral") -> CriticalPoint:
    """Critical point of `mech` at (gamma, u_e) by `method` ('neutral' or 'tracking')."""
    check_law(mech, Mechanism, "mech")
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    if u_e == 0.0:
        raise ValueError("u_e must be > 0 for a critical point: without flow the beam at c = 0 "
                         "is undamped, so there is no stable state to start from")
    law = mech.law
    branches = check_branches(branches, law)
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    base = dict(actuation=mech.actuation, sensing=mech.sensing, sign=mech.sign, gamma=gamma,
                u_e=u_e, beta=beta, branches=branches, method=method)
    spec = _start_spectrum(law, u_e, beta, branches)
    unstable = [s for s in spec if s[0].imag < -1e-9 * (1 + abs(s[0]))]
    if unstable:
        w, lab, _ = min(unstable, key=lambda s: s[0].imag)
        return CriticalPoint(**base, c_cr=0.0, omega_cr=float(abs(w.real)), kind="unstable_without_feedback",
                             band=None, mode=mode_label(lab))
    if not spec or not all(s[2] for s in spec):
        return CriticalPoint(**base, c_cr=None, omega_cr=None, kind="none", band=None, mode=None,
                             success=False, message="could not converge the spectrum at c = 0")
    solve = _neutral if method == "neutral" else _tracking
    return solve(mech, gamma, u_e, beta, branches, spec, base)


def _result(base, mech, c, w, lab, ok=True, msg=""):
    kind = "divergence" if w == 0 else "flutter"
    omega = 0.0 if w == 0 else float(abs(w.real))
    band = _band(mech.law.bc, omega) if kind == "flutter" else None
    return CriticalPoint(**base, c_cr=float(mech.s * abs(c)) if c != 0 else 0.0, omega_cr=omega, kind=kind,
                         band=band, mode=mode_label(lab), success=ok, message=msg)


def _none(base, mech, success=True, msg=""):
    bound = gain_bound(mech.law)
    return CriticalPoint(**base, c_cr=None, omega_cr=None, kind="none", band=None, mode=None,
                         success=success,
                         message=msg or f"no instability within the branches for |c| <= {bound:g}")


# --- tracking: the reference procedure ----------------------------------------

def _tracking(mech, gamma, u_e, beta, branches, spec, base):
    law = mech.law
    cmax = gain_bound(law)
    tr = _tracer(law, gamma, u_e, beta, cmax)
    in_scope = _in_scope(law.bc, branches)
    segs, crossings = tr.follow([(w, lab) for w, lab, _ in spec], 0.0, mech.s * cmax,
                                in_scope=in_scope, max_segments=300)
    bad = [c for c in crossings if c[3] < 0 and in_scope(c[2])]
    lost = [s for s in segs if s.end == "lost" and in_scope(s.label)]
    if bad:
        pc, wc, lab, _ = min(bad, key=lambda c: abs(c[0]))
        lost = [s for s in lost if abs(s.p[-1]) < abs(pc)]
        msg = "; ".join(s.message for s in lost)
        return _result(base, mech, pc, wc, lab, ok=not lost, msg=msg)
    if lost:
        return _none(base, mech, False, "; ".join(s.message for s in lost))
    return _none(base, mech)


# --- neutral: real omega with real c(omega) = D_a / D_b -----------------------

def _scan_grid(law, branches):
    nat = natural_frequencies(law.bc, first_branch(law.bc) + branches + 1)
    wmax = 1.25 * nat[-1] + 20.0
    s = np.linspace(0.0, np.sqrt(wmax), 2000)[1:]
    return s * s


def _neutral_points(law, gamma, u_e, beta, branches, sign, cmax):
    """Candidates (c, omega, sense) with sign(c) = sign and |c| <= cmax, sorted by |c|."""
    w = _scan_grid(law, branches)
    da, db, _ = dets(w, law, gamma, u_e, beta)
    h = (da * np.conj(db)).imag
    with np.errstate(divide="ignore", invalid="ignore"):
        cw = da / db
    idx = np.nonzero(np.sign(h[1:]) != np.sign(h[:-1]))[0]
    cand = []
    for i in idx:
        t = h[i] / (h[i] - h[i + 1])
        c_est = (1 - t) * cw[i].real + t * cw[i + 1].real
        if np.isfinite(c_est) and sign * c_est > 0 and abs(c_est) <= 1.5 * cmax:
            cand.append((abs(c_est), i))
    cand.sort()
    H = lambda x: (lambda d: (d[0] * np.conj(d[1])).imag[0])(dets(np.array([x]), law, gamma, u_e, beta))
    for _, i in cand:
        x = brentq(H, w[i], w[i + 1], xtol=1e-13, rtol=1e-14)
        c = gain_of(np.array([x]), law, gamma, u_e, beta)[0].real
        if sign * c > 0 and abs(c) <= cmax:
            # sense: Im d omega / d c = Im(1 / c'(omega)); destabilising if sign * that < 0
            hx = 1e-6 * (1 + x)
            g = gain_of(np.array([x - hx, x + hx]), law, gamma, u_e, beta)
            dg = (g[1] - g[0]) / (2 * hx)
            sense = -1 if sign * (1 / dg).imag < 0 else 1
            yield abs(c), complex(x, 0.0), sense


def _divergence_point(law, gamma, u_e, beta, sign):
    """The neutral point at omega = 0: (|c|, sense) or None."""
    da0, db0, _ = dets(np.array([0.0]), law, gamma, u_e, beta)
    hs = np.array([1e-3, 2e-3])
    c = gain_of(hs, law, gamma, u_e, beta)
    rigid_fixed = law.actuation == "moment" and law.sensing == "curvature"  # D_a(0) = D_b(0) = 0
    if rigid_fixed:
        c0 = (4 * c[0].real - c[1].real) / 3  # lim D_a/D_b as omega -> 0
    elif abs(db0[0]) > 1e-12 * (1 + abs(da0[0])):
        c0 = (da0[0] / db0[0]).real
    else:
        return None  # D_b(0) = 0, D_a(0) != 0: omega = 0 is an eigenvalue for no finite c
    kappa = (4 * c[0].imag / hs[0] - c[1].imag / hs[1]) / 3
    if not np.isfinite(c0):
        return None
    if abs(c0) < 1e-12:
        c0 = 0.0
    if c0 != 0.0 and np.sign(c0) != sign:
        return None
    sense = -1 if sign * kappa > 0 else 1
    return abs(c0), sense


def _neutral(mech, gamma, u_e, beta, branches, spec, base):
    law = mech.law
    cmax = gain_bound(law)
    in_scope = _in_scope(law.bc, branches)
    tr = _tracer(law, gamma, u_e, beta, cmax)
    cands = []
    div = _divergence_point(law, gamma, u_e, beta, mech.s)
    if div is not None and div[0] <= cmax:
        cands.append((div[0], 0j, div[1]))
    gen = _neutral_points(law, gamma, u_e, beta, branches, mech.s, cmax)
    pending = next(gen, None)
    while cands or pending is not None:
        if pending is not None and (not cands or pending[0] < min(c[0] for c in cands)):
            cand, pending = pending, next(gen, None)
        else:
            cand = min(cands, key=lambda c: c[0])
            cands.remove(cand)
        c, w, sense = cand
        if c == 0.0 and w == 0:
            # the rigid rotation leaves omega = 0 as soon as c != 0
            if sense < 0:
                return _result(base, mech, 0.0, 0j, frozenset({0}))
            continue
        lab, ok, msg = _origin(tr, w, mech.s * c, spec, cmax / 100)
        if not ok:
            return _none(base, mech, False, msg)
        if not in_scope(lab):
            continue
        if sense < 0:
            return _result(base, mech, c, w, lab)
        return _none(base, mech, False, f"an eigenvalue of branch {mode_label(lab)} crosses back to "
                                        f"stability at c = {mech.s * c:.6g} before any instability")
    return _none(base, mech)


def _origin(tr, w, c, spec, c_scale):
    """Label of the c = 0 eigenvalue(s) the locus through (w, c) comes from.

    A locus that stops within 1e-6 c_scale of c = 0 (at a cluster of c = 0
    eigenvalues, where meetings cannot be resolved further) takes the labels of
    the c = 0 eigenvalues within 1e-3 (scale + |omega|) of where it stopped.
    """
    segs, _ = tr.follow([(w, {"x"})], c, 0.0, max_segments=40)
    labels, msgs = set(), []
    for s in segs:
        end = s.omega[-1]
        if s.end == "target" and s.p[-1] == 0.0:
            best = min(spec, key=lambda t: abs(t[0] - end))
            if abs(best[0] - end) > 1e-5 * (tr.scale + abs(end)):
                labels.add("?")
            else:
                labels |= set(best[1])
        elif s.end in ("lost", "saddle", "fold") and abs(s.p[-1]) <= 1e-6 * c_scale:
            near = [t[1] for t in spec if abs(t[0] - end) <= 1e-3 * (tr.scale + abs(end))]
            labels |= set().union(*near) if near else {"?"}
        elif s.end == "lost":
            msgs.append(s.message)
    if msgs:
        return frozenset(labels), False, "; ".join(msgs)
    if not labels:
        return frozenset(), False, "the locus through the crossing did not reach c = 0"
    return frozenset(labels), True, ""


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
              beta: float = BETA_REF, branches: int | None = None):
    """Loci of every considered branch as c goes from 0 to c_end (default 1.2 |c_cr|, signed)."""
    check_law(mech, Mechanism, "mech")
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    law = mech.law
    branches = check_branches(branches, law)
    if c_end is not None:
        c_end = check_gain(c_end, "c_end")
    if c_end is None:
        cp = critical(mech, gamma, u_e, beta, branches)
        c_end = 1.2 * cp.c_cr if cp.c_cr else mech.s * gain_bound(law) / 10
    spec = _start_spectrum(law, u_e, beta, branches)
    tr = _tracer(law, gamma, u_e, beta, max(abs(c_end), 1e-6))
    segs, crossings = tr.follow([(w, lab) for w, lab, _ in spec], 0.0, float(c_end), max_segments=300)
    loci = [Locus(mode_label(s.label), "c", s.p, s.omega, s.on_axis, s.end, s.message) for s in segs]
    return loci, [(float(p), complex(w), mode_label(lab), int(sense)) for p, w, lab, sense in crossings]
