"""Spectra: natural frequencies, the labelled spectrum at c = 0, flow limits, eigenvalues."""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq  # at import, not in a function (see solver._continuation)

from ._cache import cached_json
from ._continuation import Tracer
from ._records import Label, SpectrumEntry
from . import _kernel, codec
from ._det import dets
from ._laws import BETA_REF, Law, check_beta, check_count, check_gain, \
    check_gamma, check_law, check_u_e

__all__ = ["natural_frequencies", "flow_limit", "FlowLimit", "eigenvalues", "Eigenvalues",
           "c0_loci", "c0_spectrum"]

_REF_LAW = {"pinned": Law("moment", "slope"), "cantilever": Law("angle", "slope")}


def _check_bc(bc: str) -> str:
    if not isinstance(bc, str) or bc not in _REF_LAW:
        raise ValueError(f"bc must be 'pinned' or 'cantilever', got {bc!r}")
    return bc


def first_branch(bc: str) -> int:
    """Number of the lowest branch: 0 (rigid rotation, pinned) or 1 (cantilever)."""
    return 0 if bc == "pinned" else 1


@lru_cache(maxsize=8)
def _natural(bc: str, count: int) -> tuple:
    """The first `count` natural frequencies (disk-cached: a sweep's worker processes read them)."""
    return cached_json(("natural", bc, count), lambda: _natural_roots(bc, count), list, tuple)


def _natural_roots(bc: str, count: int) -> tuple:
    law = _REF_LAW[bc]

    def f(w):  # det Z / V at u_e = 0, c = 0: real on the real axis
        da, _, ls = dets(np.atleast_1d(w), law, 0.5, 0.0, BETA_REF)
        return (da * np.exp(ls)).real

    out = [0.0] if bc == "pinned" else []
    k = 1
    while len(out) < count:
        # omega = lambda^2, lambda_k ~ (k - 1/2) pi (cantilever) or (k + 1/4) pi (pinned)
        lam = (k - 0.5) * np.pi if bc == "cantilever" else (k + 0.25) * np.pi
        lo, hi = (max(lam - 1.2, 0.5)) ** 2, (lam + 1.2) ** 2
        grid = np.linspace(lo, hi, 400)
        vals = f(grid)
        idx = np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0]
        roots = [brentq(lambda w: f(w)[0], grid[i], grid[i + 1], xtol=1e-13, rtol=1e-14)
                 for i in idx]
        for r in roots:
            if all(abs(r - o) > 1e-6 * (1 + r) for o in out):
                out.append(r)
        k += 1
    return tuple(sorted(out)[:count])


def natural_frequencies(bc: str, count: int = 11) -> np.ndarray:
    """Natural frequencies omega_k at u_e = 0, c = 0: pinned-free from omega_0 = 0, or cantilever."""
    _check_bc(bc)
    count = check_count(count, "count", 1, 40)
    return np.array(_natural(bc, count))


# --- the spectrum at c = 0 as u_e grows -------------------------------------

def _c0_function(bc: str, beta: float):
    """F(omega, u_e) = D_a e^logscale at c = 0 (divided by -i omega for the pinned beam), compiled."""
    law = _REF_LAW[bc]
    deflate = bc == "pinned"  # the rigid rotation omega = 0 never moves at c = 0
    root = math.sqrt(beta)

    def func(w, u):
        w = np.asarray(w, dtype=complex).reshape(-1)
        if not deflate and not w.all():  # omega = 0: the confluent limit
            da, _, ls = dets(w, law, 0.5, u, beta)
            return da * np.exp(ls)
        return _kernel.c0_many(w, law.p, float(u) ** 2, 2j * root * u, deflate)

    return func


def _encode_follow(result):
    segments, crossings = result
    return {"segments": [codec.encode(s) for s in segments], "crossings": [codec.encode(x) for x in crossings]}


def _decode_follow(d):
    return ([codec.decode("Segment", s) for s in d["segments"]],
            [codec.decode("Crossing", x) for x in d["crossings"]])


@lru_cache(maxsize=16)
def c0_loci(bc: str, beta: float = BETA_REF, branches: int | None = None, u_e_max: float = 20.0):
    """Loci of the c = 0 eigenvalues of every considered branch as u_e goes from 0 to u_e_max.

    Returns (segments, crossings) of `Tracer.follow`; labels are branch numbers.
    For the pinned beam the rigid rotation (omega = 0 at every u_e) is left out;
    its partner from the double root at u_e = 0 is followed as branch 0.
    """
    _check_bc(bc)
    beta = check_beta(beta)
    k0 = first_branch(bc)
    count = branches if branches is not None else (11 if bc == "pinned" else 10)
    nat = natural_frequencies(bc, count)
    tr = Tracer(_c0_function(bc, beta), scale=max(10.0, nat[-1] / 20), h0=1e-3, h_max=0.1, parameter="u_e",
                compiled=(_kernel.FAMILY_U, _REF_LAW[bc].p, 0, 0.0, 0.0, 0j, 0j, 0j, math.sqrt(beta),
                          bc == "pinned"))
    starts = [(w, Label.of(k0 + i)) for i, w in enumerate(nat)]
    return cached_json(("c0_loci", bc, beta, count, u_e_max),
                       lambda: tr.follow(starts, 0.0, u_e_max, max_segments=400),
                       _encode_follow, _decode_follow)


@lru_cache(maxsize=4096)
def c0_spectrum(bc: str, u_e: float, beta: float = BETA_REF, branches: int | None = None):
    """The c = 0 spectrum at u_e in the closed right half-plane: SpectrumEntry records."""
    segments, _ = c0_loci(bc, beta, branches, 20.0 if u_e <= 20.0 else float(np.ceil(u_e)))
    law = _REF_LAW[bc]
    P, cq = float(u_e) ** 2, 2j * float(np.sqrt(beta)) * u_e
    out = []
    for s in segments:
        lo, hi = s.p[0], s.p[-1]
        if not (lo <= u_e <= hi) or len(s.p) < 2 or (u_e == hi and s.end != "target"):
            continue
        if u_e == lo and lo > 0 and any(t.p[-1] == u_e for t in segments if t is not s):
            continue
        w = np.interp(u_e, s.p, s.omega.real) + 1j * np.interp(u_e, s.p, s.omega.imag)
        w, ok = _kernel.c0_newton(complex(w), bool(s.on_axis), law.p, P, cq, bc == "pinned")
        out.append(SpectrumEntry(complex(w), s.label, bool(ok)))
    if bc == "pinned":
        out.append(SpectrumEntry(0j, Label.of(0), True))
    out.sort(key=lambda t: (t.omega.real, t.omega.imag))
    return tuple(out)


@codec.record({"bc": "s", **codec.each("f", "beta", "u_e_cr", "omega_cr"), "mode": "s"})
@dataclass(frozen=True)
class FlowLimit:
    """Flow speed u_e_cr at which flow alone (c = 0) destabilises the beam, and omega_cr there."""

    bc: str
    beta: float
    u_e_cr: float
    omega_cr: float
    mode: str


def flow_limit(bc: str, beta: float = BETA_REF) -> FlowLimit:
    """First destabilising crossing of the c = 0 loci as u_e grows (docs/model.md section 4)."""
    return _flow_limit(_check_bc(bc), check_beta(beta))  # validated before the (hashing) cache


@lru_cache(maxsize=16)
def _flow_limit(bc: str, beta: float) -> FlowLimit:
    _, crossings = c0_loci(bc, beta, None, 20.0)
    bad = [x for x in crossings if x.destabilising and x.value > 1e-9]
    if not bad:
        raise RuntimeError(f"no flow limit found for the {bc} beam below u_e = 20")
    x = min(bad, key=lambda x: x.value)
    return FlowLimit(bc, beta, x.value, float(abs(x.omega.real)), x.mode)


# --- eigenvalues at any (law, gamma, u_e, c) ---------------------------------

@codec.record({"omega": "Z", "collocation": "Z", "max_rel_change": "f", "success": "b", "message": "s"})
@dataclass(frozen=True)
class Eigenvalues:
    """Eigenfrequencies omega (Re >= 0, sorted by Re) from collocation polished on det Z."""

    omega: np.ndarray
    collocation: np.ndarray  #: the unpolished collocation values, same order
    max_rel_change: float  #: largest |polished - collocation| / (1 + |omega|)
    success: bool
    message: str


def eigenvalues(law: Law, gamma: float, u_e: float, c: float, beta: float = BETA_REF,
                count: int = 10, n: int = 48) -> Eigenvalues:
    """The `count` eigenfrequencies with Re >= 0 nearest omega = 0, sorted by Re.

    Chebyshev collocation (all at once) polished by Newton on det Z; success is
    False if the two disagree by more than 1e-3 relative or polishing fails.
    """
    from ._collocation import collocation_eigenvalues
    check_law(law)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    c = check_gain(c, "gain")
    count = check_count(count, "count", 1, 30)
    n = check_count(n, "n", 8, 400)
    raw = collocation_eigenvalues(law.actuation, law.sensing, gamma, u_e, c, beta, n=n)
    raw = raw[raw.real >= -1e-6 * (1 + np.abs(raw))]
    raw = raw[np.argsort(np.abs(raw), kind="stable")][:count]  # the count nearest omega = 0

    def func(w, _p):
        da, db, ls = dets(w, law, gamma, u_e, beta)
        return (da - c * db) * np.exp(ls)

    tr = Tracer(func)
    pol, ok_all = [], True
    for w in raw:
        if abs(w) < 1e-8:
            pol.append(0j)
            continue
        wp, ok, _ = tr.newton(complex(w), 0.0)
        if ok and abs(wp.real) < 1e-9 * (1 + abs(wp)):
            wp = complex(0.0, wp.imag)
        elif ok and wp.real < 0:  # polished across the axis (a near-double root at 0): its mirror
            wp = complex(-wp.real, wp.imag)  # -conj(wp), also an eigenvalue (the system is real)
        ok_all &= ok
        pol.append(wp if ok else complex(w))
    pol = np.array(pol, dtype=complex)
    change = float(np.max(np.abs(pol - raw) / (1 + np.abs(raw)))) if len(raw) else 0.0
    success = ok_all and change < 1e-3
    msg = "" if success else (f"polishing changed an eigenvalue by {change:.2e} (relative): "
                              "collocation and determinant disagree" if ok_all
                              else "Newton polishing on det Z did not converge for every eigenvalue")
    order = np.lexsort((pol.imag, np.round(pol.real, 9)))
    return Eigenvalues(pol[order], raw[order], change, success, msg)
