"""Spectra: natural frequencies, the labelled spectrum at c = 0, flow limits, eigenvalues."""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq  # at import, not in a function (see solver._continuation)

from ._cache import cached_json
from ._continuation import Tracer
from ._records import Label, SpectrumEntry
from . import _kernel, codec
from ._det import dets, static_dets
from ._laws import BETA_REF, Law, check_beta, check_count, check_end, check_gain, \
    check_gamma, check_law, check_u_e, end_fields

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


def natural_frequencies(bc: str, count: int = 11, end=None) -> np.ndarray:
    """Return the natural frequencies omega_k of the beam without flow and feedback (u_e = 0, c = 0).

    Parameters
    ----------
    bc : {'pinned', 'cantilever'}
        The beam at c = 0: pinned-free (the moment laws; starts with the rigid rotation
        omega_0 = 0) or cantilever (the angle laws).
    count : int, optional
        How many, 1..40; default 11.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); at u_e = 0 only its mass mu and
        rotary inertia j act.  None (default) or EndBody() is the study's free end.

    Returns
    -------
    numpy.ndarray
        The `count` lowest frequencies, non-dimensional (time scale sqrt((m_e + m_b) L^4/EI)),
        increasing, float, shape (count,).

    Raises
    ------
    ValueError
        If `bc` is unknown or `count` is outside 1..40.

    Examples
    --------
    >>> import solver
    >>> solver.natural_frequencies("cantilever", 3).round(4)
    array([ 3.516 , 22.0345, 61.6972])
    """
    _check_bc(bc)
    count = check_count(count, "count", 1, 40)
    end = check_end(end)
    if end is None or (end.mu == 0.0 and end.j == 0.0):  # phi acts only under flow
        return np.array(_natural(bc, count))
    return np.array(_natural_end(bc, count, end.mu, end.j))


@lru_cache(maxsize=32)
def _natural_end(bc: str, count: int, mu: float, j: float) -> tuple:
    """The first `count` natural frequencies with an end body of mass mu and inertia j (disk-cached)."""
    return cached_json(("natural_end", bc, count, mu, j), lambda: _natural_end_roots(bc, count, mu, j),
                       list, tuple)


def _natural_end_roots(bc: str, count: int, mu: float, j: float) -> tuple:
    """Sign changes of det Z / V at u_e = 0 on a grid of lambda = sqrt(omega) (step 0.01 from
    0.01, fine against the spacing ~pi of the roots in lambda, which an end body only shifts),
    each polished by Brent's method; the pinned beam's rigid rotation omega_0 = 0 first."""
    from ._laws import EndBody
    law, end = _REF_LAW[bc], EndBody(mu, j, 0.0)

    def f(w):  # det Z / V at u_e = 0, c = 0 with the end rows: real on the real axis
        da, _, ls = dets(np.atleast_1d(w), law, 0.5, 0.0, BETA_REF, end)
        return (da * np.exp(ls)).real

    out = [0.0] if bc == "pinned" else []
    top = 0.0
    while len(out) < count:
        lam = np.arange(top + 0.01, top + 20.005, 0.01)
        top = lam[-1]
        grid = lam * lam
        vals = f(grid)
        idx = np.nonzero(np.sign(vals[1:]) != np.sign(vals[:-1]))[0]
        out += [brentq(lambda w: f(w)[0], grid[i], grid[i + 1], xtol=1e-13, rtol=1e-14) for i in idx]
    return tuple(out[:count])


# --- the spectrum at c = 0 as u_e grows -------------------------------------

def _c0_family(bc: str, beta: float, end=None) -> _kernel.Family:
    """The kernels' record of F(omega, u_e) = D_a e^logscale at c = 0 with the end body `end`,
    divided by -i omega for the pinned beam where its rigid rotation omega = 0 never moves at
    c = 0 (the free end, or an end body without end force: phi = 0)."""
    law = _REF_LAW[bc]
    return _kernel.Family(_kernel.FAMILY_U, _kernel.rows_for(law.p, law.q, 0.0, beta, end), 0.0, 0j, 0j,
                          bc == "pinned" and (end is None or end.phi == 0.0))


def _c0_function(bc: str, beta: float, end=None):
    """F(omega, u_e) of `_c0_family` as a function of (omega array, u_e), compiled."""
    law = _REF_LAW[bc]
    fam = _c0_family(bc, beta, end)

    def func(w, u):
        w = np.asarray(w, dtype=complex).reshape(-1)
        if not fam.deflate and not w.all():  # omega = 0: the confluent limit
            da, _, ls = dets(w, law, 0.5, u, beta, end)
            return da * np.exp(ls)
        return _kernel.family_many(w, float(u), fam)

    return func


def _encode_follow(result):
    segments, crossings = result
    return {"segments": [codec.encode(s) for s in segments], "crossings": [codec.encode(x) for x in crossings]}


def _decode_follow(d):
    return ([codec.decode("Segment", s) for s in d["segments"]],
            [codec.decode("Crossing", x) for x in d["crossings"]])


#: u_e from which the pinned beam's two eigenvalues from omega = 0 are followed when its rigid
#: rotation moves (an end force, phi != 0); below it they come from `_rigid_pair`
RIGID_START = 1e-3


def _c0_tracer(bc: str, beta: float, count: int, end=None) -> Tracer:
    nat = natural_frequencies(bc, count, end)
    return Tracer(_c0_function(bc, beta, end), scale=max(10.0, nat[-1] / 20), h0=1e-3, h_max=0.1,
                  parameter="u_e", compiled=_c0_family(bc, beta, end))


def _rigid_pair(tr: Tracer, u: float):
    """The pinned beam's two eigenvalues near omega = 0 at a small flow speed u when its rigid
    rotation moves (phi != 0): at u_e = 0 omega = 0 is a double root, and near (0, 0) F is the
    quadratic form a omega^2 + b omega u + c u^2 (its values at omega = 0, +-u), whose roots
    omega ~ u are polished by Newton on F.  Returns [(omega, converged)] in the closed right
    half-plane (both of an imaginary pair, the one with Re > 0 of a complex pair)."""
    f0, fp, fm = tr.F(np.array([0.0, u, -u]), u)
    roots = np.roots([(fp + fm - 2 * f0) / (2 * u * u), (fp - fm) / (2 * u), f0])
    out = []
    for r in roots:
        if abs(r.real) <= 1e-6 * abs(r):
            y, ok, _ = tr.newton_axis(r.imag, u)
            out.append((1j * y, ok))
        elif r.real > 0:
            w, ok, _ = tr.newton(complex(r), u)
            out.append((w, ok))
    return out


def _moving_rigid(bc: str, end) -> bool:
    """True where the pinned beam's rigid rotation moves with the flow: an end force phi != 0."""
    return bc == "pinned" and end is not None and end.phi != 0.0


@lru_cache(maxsize=16)
def c0_loci(bc: str, beta: float = BETA_REF, branches: int | None = None, u_e_max: float = 20.0, end=None):
    """Loci of the c = 0 eigenvalues of every considered branch as u_e goes from 0 to u_e_max.

    Returns (segments, crossings) of `Tracer.follow`; labels are branch numbers.
    For the pinned beam the rigid rotation (omega = 0 at every u_e) is left out;
    its partner from the double root at u_e = 0 is followed as branch 0.  With an end force
    (end.phi != 0) the rigid rotation moves too: both eigenvalues from omega = 0 are branch 0,
    followed from u_e = RIGID_START.  The natural frequencies the loci start from are those
    of the beam with its end body.
    """
    _check_bc(bc)
    beta = check_beta(beta)
    end = check_end(end)
    k0 = first_branch(bc)
    count = branches if branches is not None else (11 if bc == "pinned" else 10)
    nat = natural_frequencies(bc, count, end)
    tr = _c0_tracer(bc, beta, count, end)
    starts = [(w, Label.of(k0 + i)) for i, w in enumerate(nat)]
    if _moving_rigid(bc, end):
        starts = starts[1:] + [(w, Label.of(0), RIGID_START) for w, _ in _rigid_pair(tr, RIGID_START)]
    key = ("c0_loci", bc, beta, count, u_e_max) + (() if end is None else (end.mu, end.j, end.phi))
    return cached_json(key, lambda: tr.follow(starts, 0.0, u_e_max, max_segments=400),
                       _encode_follow, _decode_follow)


@lru_cache(maxsize=4096)
def c0_spectrum(bc: str, u_e: float, beta: float = BETA_REF, branches: int | None = None, end=None):
    """The c = 0 spectrum at u_e in the closed right half-plane: SpectrumEntry records (with an
    end body, where a locus was lost before u_e, completed by collocation: `_missed`)."""
    end = check_end(end)
    segments, _ = c0_loci(bc, beta, branches, 20.0 if u_e <= 20.0 else float(np.ceil(u_e)), end)
    fam = _c0_family(bc, beta, end)
    rows = _kernel._at_u(fam.rows, float(u_e))
    out = []
    for s in segments:
        lo, hi = s.p[0], s.p[-1]
        if not (lo <= u_e <= hi) or len(s.p) < 2 or (u_e == hi and s.end != "target"):
            continue
        # a segment that continues its own branch's segment ending here is that eigenvalue again
        if u_e == lo and lo > 0 and any(t.p[-1] == u_e and t.label == s.label for t in segments if t is not s):
            continue
        w = np.interp(u_e, s.p, s.omega.real) + 1j * np.interp(u_e, s.p, s.omega.imag)
        w, ok = _kernel.c0_newton(complex(w), bool(s.on_axis), rows, fam.deflate)
        out.append(SpectrumEntry(complex(w), s.label, bool(ok)))
    if fam.deflate:
        out.append(SpectrumEntry(0j, Label.of(0), True))
    elif _moving_rigid(bc, end) and 0 < u_e < RIGID_START:
        count = branches if branches is not None else 11
        out += [SpectrumEntry(complex(w), Label.of(0), bool(ok))
                for w, ok in _rigid_pair(_c0_tracer(bc, beta, count, end), float(u_e))]
    if end is not None and u_e > 0 and any(s.end == "lost" and s.p[-1] < u_e for s in segments):
        out += _missed(bc, float(u_e), beta, branches, end, segments, out, rows, fam.deflate)
    out.sort(key=lambda t: (t.omega.real, t.omega.imag))
    return tuple(out)


def _missed(bc, u_e, beta, branches, end, segments, spec, rows, deflate):
    """The c = 0 eigenvalues of the loci lost before u_e (with an end body a complex eigenvalue
    can reach omega = 0 and split there, where the tracer stops): Chebyshev collocation at c = 0 (an
    independent method) below 0.9 of the top considered natural frequency, each not within
    1e-5 (scale + |omega|) of an entry, polished by Newton on det Z.  Labelled with the branch
    whose track was lost if one was, else untracked."""
    from ._collocation import collocation_eigenvalues
    count = branches if branches is not None else (11 if bc == "pinned" else 10)
    nat = natural_frequencies(bc, count, end)
    scale = max(10.0, nat[-1] / 20)
    law = _REF_LAW[bc]
    col = collocation_eigenvalues(law.actuation, law.sensing, 0.5, u_e, 0.0, beta, n=48, end=end)
    col = col[(col.real >= -1e-6 * (1 + np.abs(col))) & (np.abs(col) <= 0.9 * nat[-1])]
    lost = {s.label for s in segments if s.end == "lost" and s.p[-1] < u_e}
    label = next(iter(lost)) if len(lost) == 1 else Label(untracked=True)
    got = [s.omega for s in spec]
    out = []
    for w in col:
        if any(abs(w - g) <= 1e-5 * (scale + abs(w)) for g in got):
            continue
        axis = abs(w.real) <= 1e-9 * (scale + abs(w))
        wp, ok = _kernel.c0_newton(complex(0.0, w.imag) if axis else complex(w), axis, rows, deflate)
        if any(abs(wp - g) <= 1e-5 * (scale + abs(wp)) for g in got):
            continue
        got.append(wp)
        out.append(SpectrumEntry(complex(wp), label, bool(ok)))
    return out


@codec.record({"bc": "s", **codec.each("f", "beta", "u_e_cr", "omega_cr"), "mode": "s", "kind": "s", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class FlowLimit:
    """Flow speed u_e_cr at which flow alone (c = 0) destabilises the beam, and the frequency there.

    Attributes
    ----------
    bc : str
        ``'pinned'`` or ``'cantilever'``.
    beta : float
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1).
    u_e_cr : float
        Critical non-dimensional flow speed.
    omega_cr : float
        Re(omega) of the crossing eigenvalue.
    mode : str
        Label of its branch (``'0-1'`` for the pinned beam: branches 0 and 1 coupled).

    kind : str
        ``'flutter'`` (omega_cr > 0) or ``'divergence'`` (omega_cr = 0, an eigenvalue through
        omega = 0). u_e_cr = 0 where the beam is unstable at any flow (the pinned beam with an
        end force phi > 0: its rigid rotation diverges).
    mu, j, phi : float
        The end body (`EndBody`): mass, rotary inertia about u = 1 and end-force coefficient;
        zeros are the study's free end.
    See Also
    --------
    flow_limit : computes it.

    Examples
    --------
    >>> import solver
    >>> solver.flow_limit("pinned").mode
    '0-1'
    """

    bc: str
    beta: float
    u_e_cr: float
    omega_cr: float
    mode: str
    kind: str = "flutter"
    mu: float = 0.0
    j: float = 0.0
    phi: float = 0.0


def flow_limit(bc: str, beta: float = BETA_REF, end=None) -> FlowLimit:
    """Compute the flow speed at which the beam without feedback loses stability.

    The first destabilising crossing of the c = 0 loci as u_e grows from 0 to 20
    (docs/model.md section 4).

    Parameters
    ----------
    bc : {'pinned', 'cantilever'}
        The beam at c = 0 (pinned-free: the moment laws; cantilever: the angle laws).
    beta : float, optional
        Mass fraction beta = m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); None (default) is the study's beam.
        With an end body the first zero of the static determinant D_a(omega = 0; u_e) is a
        divergence (an eigenvalue through omega = 0) and counts where it comes first.

    Returns
    -------
    FlowLimit
        u_e_cr, omega_cr and the mode of the crossing.

    Raises
    ------
    ValueError
        If `bc` is unknown or `beta` is outside its range.
    RuntimeError
        If no destabilising crossing is found below u_e = 20.

    Examples
    --------
    >>> import solver
    >>> fl = solver.flow_limit("pinned")
    >>> print(f"u_e_cr = {fl.u_e_cr:.4f}, mode {fl.mode}")
    u_e_cr = 8.9867, mode 0-1
    >>> print(f"{solver.flow_limit('cantilever').u_e_cr:.4f}")
    18.1183
    """
    return _flow_limit(_check_bc(bc), check_beta(beta), check_end(end))  # validated before the cache


def _static_zero(bc: str, beta: float, end, top: float):
    """The first u_e in (0, top] where an eigenvalue at c = 0 passes through omega = 0 towards
    instability, or None: a sign change of the static determinant D_a(0; u_e) (real up to a
    constant phase; steps of 0.01, Brent's method) where the real root y of F(i y, u_e) moves
    to y < 0 (dy/du_e = -F_u / F_y < 0, central differences)."""
    law = _REF_LAW[bc]
    grid = np.arange(0.01, top + 0.01, 0.01)
    vals = np.array([static_dets(law, 0.5, u, end)[0][0] for u in grid])
    turn = np.exp(-1j * np.angle(vals[np.argmax(np.abs(vals))]))
    f = lambda u: float((static_dets(law, 0.5, u, end)[0][0] * turn).real)
    real = (vals * turn).real
    func = _c0_function(bc, beta, end)
    axis = lambda y, u: float(func(np.array([1j * y]), u)[0].real)
    for i in np.nonzero(np.sign(real[1:]) != np.sign(real[:-1]))[0]:
        u0 = brentq(f, grid[i], grid[i + 1], xtol=1e-14, rtol=1e-14)
        # just past u0 the real roots y of F(i y) near 0, from the quadratic through y = 0, +-h:
        # linear in (u - u0) where one eigenvalue passes, ~ sqrt(u - u0) where two meet at 0
        u1 = u0 + 1e-4 * (1 + u0)
        h = 1e-2 * (1 + u0)
        fm, f0, fp = axis(-h, u1), axis(0.0, u1), axis(h, u1)
        ys = np.roots([(fp + fm - 2 * f0) / (2 * h * h), (fp - fm) / (2 * h), f0])
        if any(abs(y.imag) <= 1e-9 * (1 + abs(y)) and -10 * h < y.real < 0 for y in ys):
            return u0
    return None


@lru_cache(maxsize=16)
def _flow_limit(bc: str, beta: float, end=None) -> FlowLimit:
    _, crossings = c0_loci(bc, beta, None, 20.0, end)
    fields = end_fields(end)
    bad = [x for x in crossings if x.destabilising and x.value > 1e-9]
    if end is not None:
        if _moving_rigid(bc, end) and any(s.unstable for s in c0_spectrum(bc, RIGID_START, beta, None, end)):
            return FlowLimit(bc, beta, 0.0, 0.0, "0", "divergence", **fields)
        first = min((x.value for x in bad), default=20.0)
        u_div = _static_zero(bc, beta, end, first)
        if u_div is not None and u_div < first:  # the branch of the eigenvalue nearest 0 just before
            before = c0_spectrum(bc, float(u_div * (1 - 1e-3)), beta, None, end)
            mode = str(min(before, key=lambda s: abs(s.omega)).label) if before else ""
            return FlowLimit(bc, beta, float(u_div), 0.0, mode, "divergence", **fields)
    if not bad:
        raise RuntimeError(f"no flow limit found for the {bc} beam below u_e = 20")
    x = min(bad, key=lambda x: x.value)
    omega = float(abs(x.omega.real))
    return FlowLimit(bc, beta, x.value, omega, x.mode, "flutter" if omega > 0 else "divergence", **fields)


# --- eigenvalues at any (law, gamma, u_e, c) ---------------------------------

@codec.record({"omega": "Z", "collocation": "Z", "max_rel_change": "f", "success": "b", "message": "s", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class Eigenvalues:
    """Eigenfrequencies omega (Re >= 0, sorted by Re) from collocation, polished on det Z.

    Attributes
    ----------
    omega : numpy.ndarray
        The polished eigenfrequencies, complex, Re >= 0, sorted by Re; Im omega < 0 grows.
    collocation : numpy.ndarray
        The unpolished collocation values, same order.
    max_rel_change : float
        Largest ``|polished - collocation| / (1 + |omega|)``.
    success : bool
        False if collocation and polish disagree by more than 1e-3 relative, or a polish failed.
    message : str
        Why `success` is False; empty otherwise.
    mu, j, phi : float
        The end body of the beam (docs/model.md section 8); 0, 0, 0 is the study's free end.

    See Also
    --------
    eigenvalues : computes them.

    Examples
    --------
    >>> import solver
    >>> ev = solver.eigenvalues(solver.Law("moment", "slope"), 0.85, 5.0, c=2.0, count=3)
    >>> ev.omega.shape, ev.success
    ((3,), True)
    """

    omega: np.ndarray
    collocation: np.ndarray  #: the unpolished collocation values, same order
    max_rel_change: float  #: largest |polished - collocation| / (1 + |omega|)
    success: bool
    message: str
    mu: float = 0.0  #: the end body (zeros: the study's free end)
    j: float = 0.0
    phi: float = 0.0


def eigenvalues(law: Law, gamma: float, u_e: float, c: float, beta: float = BETA_REF,
                count: int = 10, n: int = 48, end=None) -> Eigenvalues:
    """Compute the eigenfrequencies with Re >= 0 nearest omega = 0 at a given gain.

    Chebyshev collocation of the quadratic eigenproblem (all at once), each eigenvalue then
    polished by Newton on the exact determinant det Z (docs/model.md section 3).

    Parameters
    ----------
    law : Law
        The feedback law.
    gamma : float
        Sensor position x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed, 0 or in [1e-6, 40].
    c : float
        Non-dimensional feedback gain, ``|c| <= 1e6`` (``--gain`` on the command line).
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    count : int, optional
        How many eigenfrequencies, 1..30; default 10.
    n : int, optional
        Collocation points, 8..400; default 48 (about 1e-10 relative up to omega ~ 1000).
    end : EndBody, optional
        The body at the free end (docs/model.md section 8), in both methods; None (default)
        is the study's free end.

    Returns
    -------
    Eigenvalues
        The `count` eigenfrequencies nearest 0, sorted by Re; ``success`` False where collocation
        and polish disagree by more than 1e-3 relative.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).
    TypeError
        If `law` is not a `Law`.

    Examples
    --------
    >>> import solver
    >>> ev = solver.eigenvalues(solver.Law("moment", "slope"), 0.85, 5.0, c=2.0, count=3)
    >>> print(f"{ev.omega[0].real:.4f} {ev.omega[0].imag:+.4f}i, success {ev.success}")
    3.6452 +0.1283i, success True
    """
    from ._collocation import collocation_eigenvalues
    check_law(law)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    c = check_gain(c, "gain")
    count = check_count(count, "count", 1, 30)
    n = check_count(n, "n", 8, 400)
    end = check_end(end)
    raw = collocation_eigenvalues(law.actuation, law.sensing, gamma, u_e, c, beta, n=n, end=end)
    raw = raw[raw.real >= -1e-6 * (1 + np.abs(raw))]
    raw = raw[np.argsort(np.abs(raw), kind="stable")][:count]  # the count nearest omega = 0

    def func(w, _p):
        da, db, ls = dets(w, law, gamma, u_e, beta, end)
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
    return Eigenvalues(pol[order], raw[order], change, success, msg, **end_fields(end))
