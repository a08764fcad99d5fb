"""Critical feedback gain c_cr and frequency omega_cr of a mechanism (docs/model.md section 4)."""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from . import _engine, codec
from ._engine import in_scope, start_spectrum, tracer
from ._laws import (BETA_REF, Law, Mechanism, check_beta, check_branches, check_end, check_gain, check_gamma,
                    check_law, check_u_e, end_fields)
from ._records import Crossing
from ._spectrum import natural_frequencies

__all__ = ["CriticalPoint", "critical", "gain_bound", "gain_loci", "Locus", "METHODS"]

METHODS = ("neutral", "tracking")


def gain_bound(law: Law) -> float:
    """Return the largest ``|c|`` the critical-point search considers for a law.

    It is 100 times the law's order of magnitude of ``|c_cr|`` (moment: curvature 100, slope
    1000, displacement 10000; angle: 10, 100, 1000). Beyond it a critical point has
    ``kind == 'none'``.

    Parameters
    ----------
    law : Law
        The feedback law.

    Returns
    -------
    float
        The bound on the non-dimensional gain ``|c|``.

    Raises
    ------
    TypeError
        If `law` is not a `Law`.

    Examples
    --------
    >>> import solver
    >>> solver.gain_bound(solver.Law("moment", "slope"))
    1000.0
    """
    check_law(law)
    return _engine.gain_bound(law)


@codec.record({"actuation": "s", "sensing": "s", "sign": "s", **codec.each("f", "gamma", "u_e", "beta"),
               "c_cr": "f?", "omega_cr": "f?", "kind": "s", "band": "i?", "mode": "s?", "branches": "i",
               "method": "s", "success": "b", "message": "s", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class CriticalPoint:
    """Onset of instability of a mechanism at (gamma, u_e): critical gain, frequency, kind, mode.

    Returned by `critical`; fields as in ``python -m solver critical --json``. Values that do not
    exist are None (e.g. `band` unless flutter).

    Attributes
    ----------
    actuation, sensing, sign : str
        The mechanism (see `Mechanism`).
    gamma : float
        Sensor position x/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed U_e L sqrt(m_e/EI), in (0, 40].
    beta : float
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1).
    c_cr : float or None
        Critical gain, signed as the mechanism; 0 where the beam is unstable without feedback or
        diverges at once; None for ``kind == 'none'``.
    omega_cr : float or None
        Critical frequency Omega_cr = Re(omega) of the crossing eigenvalue (0 for divergence).
    kind : str
        ``'flutter'``, ``'divergence'``, ``'unstable_without_feedback'`` or ``'none'`` (no crossing by
        a considered branch within `gain_bound`).
    band : int or None
        Frequency band j, omega_cr in (Omega_{j-1}, Omega_j] of the c = 0 natural frequencies;
        None unless flutter.
    mode : str or None
        The branch label ``'k'``, or ``'k1-k2'`` for two branches coupled on the imaginary axis.
    branches : int
        Number of branches K considered.
    method : str
        ``'neutral'`` or ``'tracking'``.
    success : bool
        False where the computation did not converge; `message` says why.
    message : str
        Empty on success.

    mu, j, phi : float
        The end body (`EndBody`): mass, rotary inertia about u = 1 and end-force coefficient;
        zeros are the study's free end.

    Notes
    -----
    With an end body the branches, their numbers and the band edges Omega_j are those of the
    beam with that end body (its natural frequencies, ``natural_frequencies(bc, count, end)``),
    not the study's.
    See Also
    --------
    critical : computes it.
    truncation_check : the same point with two more branches.

    Examples
    --------
    >>> import solver
    >>> cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> cp.kind, cp.band, cp.mode, cp.success
    ('flutter', 1, '0', True)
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
    """Compute the critical point of a mechanism at (gamma, u_e).

    The smallest ``|c|`` of the mechanism's sign at which an eigenvalue of one of the K
    considered branches crosses into Im omega < 0 (docs/model.md section 4), with its frequency,
    kind, band and mode.

    Parameters
    ----------
    mech : Mechanism
        The mechanism (law and sign of c), e.g. ``solver.CASES[3]``.
    gamma : float
        Sensor position gamma = x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed u_e = U_e L sqrt(m_e/EI), in [1e-6, 40]. Without flow
        (u_e = 0) the beam is undamped and there is no stable state to start from.
    beta : float, optional
        Mass fraction beta = m_e/(m_e + m_b), in [1e-6, 1); default the study's 0.9822.
    branches : int, optional
        Number of branches K considered, 1..14; default `default_branches` (11 moment, 10 angle).
    method : {'neutral', 'tracking'}, optional
        ``'neutral'`` (default, the engine of every sweep): real omega with real
        c(omega) = D_a/D_b, each candidate followed back to c = 0. ``'tracking'`` (the study's
        procedure): follow the eigenvalues from c = 0 as ``|c|`` grows.
    end : EndBody, optional
        The body at the free end (mass mu, rotary inertia j, end-force coefficient phi;
        docs/model.md section 8).  None (default) or EndBody() is the study's free end.

    Returns
    -------
    CriticalPoint
        The critical point; ``success`` is False (with a ``message``) where it did not converge.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it and the range), u_e is 0, or
        `method` is unknown.
    TypeError
        If `mech` is not a `Mechanism`.

    See Also
    --------
    waveform : the critical point and its onset waveform.
    truncation_check : the same point with K + 2 branches.
    sweep : critical points on a grid.

    Notes
    -----
    The case-3 check point of docs/model.md (gamma = 0.85, u_e = 5) gives c_cr = 2.2825 and
    Omega_cr = 3.9293 (the model statement quotes 2.28 and 3.94).

    Examples
    --------
    >>> import solver
    >>> cp = solver.critical(solver.CASES[3], gamma=0.85, u_e=5.0)
    >>> print(f"{cp.kind} at c_cr = {cp.c_cr:.4f}, Omega_cr = {cp.omega_cr:.4f}, mode {cp.mode}")
    flutter at c_cr = 2.2825, Omega_cr = 3.9293, mode 0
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

@codec.record({"mode": "s", "parameter": "s", "values": "F", "omega": "Z", "on_axis": "b", "end": "s",
               "message": "s"})
@dataclass(frozen=True)
class Locus:
    """One smooth piece of an Argand diagram: parameter values and the eigenvalues along them.

    Attributes
    ----------
    mode : str
        Label of the branch the piece belongs to (``'3'``, ``'0-1'``, ``'3-?'``).
    parameter : str
        ``'c'`` (the gain grows at fixed gamma, u_e) or ``'u_e'`` (the flow grows at c = 0).
    values : numpy.ndarray
        The parameter's values along the piece, float, shape (n,).
    omega : numpy.ndarray
        The eigenfrequency at each value, complex, shape (n,), Re >= 0; Im < 0 grows.
    on_axis : bool
        True where the piece lies on the imaginary axis (a non-oscillating eigenvalue).
    end : str
        How the piece ended: e.g. at the end of the range, at a meeting on the imaginary axis, or
        ``'lost'`` (the track could not continue; see `message`).
    message : str
        Why a track was lost; empty otherwise.

    See Also
    --------
    gain_loci, flow_loci : compute them.

    Examples
    --------
    >>> import solver
    >>> loci, crossings = solver.gain_loci(solver.CASES[3], 0.85, 5.0)
    >>> lo = loci[0]
    >>> lo.parameter, lo.values.shape == lo.omega.shape
    ('c', True)
    """

    mode: str
    parameter: str  #: 'c' or 'u_e'
    values: np.ndarray
    omega: np.ndarray
    on_axis: bool
    end: str
    message: str = ""


def gain_loci(mech: Mechanism, gamma: float, u_e: float, c_end: float | None = None,
              beta: float = BETA_REF, branches: int | None = None, end=None):
    """Compute the eigenvalue loci of every considered branch as the gain c goes from 0 to `c_end`.

    The Argand diagram in c at fixed (gamma, u_e): secant-predicted, Newton-corrected
    continuation of each branch of the c = 0 spectrum (docs/model.md, Methods).

    Parameters
    ----------
    mech : Mechanism
        The mechanism; its sign is the sign of c along the loci.
    gamma : float
        Sensor position x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed, in [1e-6, 40].
    c_end : float, optional
        Final gain, signed, ``|c_end| <= 1e6``. Default 1.2 c_cr, or a tenth of the
        `gain_bound` (with the mechanism's sign) where there is no critical point.
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches`.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); None (default) is the study's beam.
        The loci start from the c = 0 spectrum of the beam with that end body.

    Returns
    -------
    loci : list of Locus
        The pieces of every branch's locus (parameter ``'c'``).
    crossings : list of Crossing
        Every crossing of the real axis Im omega = 0 along the loci.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).
    TypeError
        If `mech` is not a `Mechanism`.

    See Also
    --------
    flow_loci : the loci over u_e at c = 0.
    critical : the first destabilising crossing.

    Examples
    --------
    >>> import solver
    >>> loci, crossings = solver.gain_loci(solver.CASES[2], 0.2, 8.87)
    >>> first = min(crossings, key=lambda x: abs(x.value))
    >>> print(f"c = {first.value:.3f}, mode {first.mode}, destabilising: {first.destabilising}")
    c = -0.210, mode 3, destabilising: True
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
