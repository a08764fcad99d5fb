"""Compositions of the core functions: loci versus u_e, the waveform at a critical point."""
from __future__ import annotations

import numpy as np

from ._critical import CriticalPoint, Locus, critical
from ._laws import BETA_REF, Mechanism, check_beta, check_branches, check_end, Law
from ._spectrum import _check_bc, c0_loci
from ._waveform import Waveform, waveform_at

__all__ = ["flow_loci", "waveform"]


def flow_loci(bc: str, u_e_max: float = 20.0, beta: float = BETA_REF, branches: int | None = None,
              end=None):
    """Compute the eigenvalue loci of every considered branch as u_e grows at c = 0.

    The Argand diagram in u_e of the beam without feedback; the start at u_e = 0, where every
    eigenvalue of the undamped beam is real, is not a crossing.

    Parameters
    ----------
    bc : {'pinned', 'cantilever'}
        The beam at c = 0 (pinned-free: the moment laws; cantilever: the angle laws).
    u_e_max : float, optional
        Largest flow speed, in (0, 40]; default 20.
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default 11 pinned, 10 cantilever.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); the loci start from the natural
        frequencies of the beam with it.  None (default) is the study's free end.

    Returns
    -------
    loci : list of Locus
        The pieces of every branch's locus (parameter ``'u_e'``).
    crossings : list of Crossing
        Every crossing of Im omega = 0 for u_e > 0.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).

    See Also
    --------
    flow_limit : the first destabilising crossing.
    gain_loci : the loci over the gain c.

    Examples
    --------
    >>> import solver
    >>> loci, crossings = solver.flow_loci("pinned", u_e_max=10.0)
    >>> first = min((x for x in crossings if x.destabilising), key=lambda x: x.value)
    >>> print(f"u_e = {first.value:.4f}, mode {first.mode}")
    u_e = 8.9867, mode 0-1
    """
    _check_bc(bc)
    beta = check_beta(beta)
    end = check_end(end)
    if isinstance(u_e_max, bool) or not isinstance(u_e_max, (int, float)) or not 0 < u_e_max <= 40:
        raise ValueError(f"u_e_max must be in (0, 40], got {u_e_max!r}")
    law = Law("moment" if bc == "pinned" else "angle", "slope")
    branches = check_branches(branches, law)
    segs, crossings = c0_loci(bc, beta, branches, float(u_e_max), end)
    return _joined(segs, crossings), [x for x in crossings if x.value > START_U_E]


#: u_e below which a located "crossing" is the start of the loci: without flow the beam is
#: undamped and every eigenvalue lies on the real axis, so it leaves it there, not crosses it
START_U_E = 1e-7


def _joined(segs, crossings) -> list[Locus]:
    """Loci of the segments, each piece that the tracer ended at such a start "crossing" joined
    to the piece that continues it (same branch, starting where it ended)."""
    starts = {x.label for x in crossings if x.value <= START_U_E}
    heads, out = {}, []
    for s in segs:
        if s.end == "crossing" and s.label in starts and s.p[0] == 0.0 and s.label not in heads:
            heads[s.label] = s
            continue
        head = heads.get(s.label)
        if head is not None and s.p[0] == head.p[-1]:
            del heads[s.label]
            p, w = np.r_[head.p, s.p[1:]], np.r_[head.omega, s.omega[1:]]
        else:
            p, w = s.p, s.omega
        out.append(Locus(str(s.label), "u_e", p, w, s.on_axis, s.end, s.message))
    return out + [Locus(str(s.label), "u_e", s.p, s.omega, s.on_axis, s.end, s.message)
                  for s in heads.values()]


def waveform(mech: Mechanism, gamma: float, u_e: float, beta: float = BETA_REF,
             branches: int | None = None, method: str = "neutral",
             end=None) -> tuple[CriticalPoint, Waveform | None]:
    """Compute the critical point and, for flutter, the travelling waveform at its onset.

    Parameters
    ----------
    mech : Mechanism
        The mechanism, e.g. ``solver.CASES[6]``.
    gamma : float
        Sensor position x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed, in [1e-6, 40].
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    branches : int, optional
        Number of branches K, 1..14; default `default_branches`.
    method : {'neutral', 'tracking'}, optional
        How the critical point is found (see `critical`); default ``'neutral'``.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8); None (default) is the study's beam.

    Returns
    -------
    critical_point : CriticalPoint
        As `critical` returns it.
    waveform : Waveform or None
        The mode shape at (Omega_cr, c_cr) with its metrics; None unless the kind is flutter.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).
    TypeError
        If `mech` is not a `Mechanism`.

    Examples
    --------
    >>> import solver
    >>> cp, wf = solver.waveform(solver.CASES[6], 0.9, 3.4)
    >>> print(f"{cp.kind}, Omega_cr = {cp.omega_cr:.4f}, wave speed {wf.wave_speed:.4f}")
    flutter, Omega_cr = 24.7721, wave speed 7.1516
    """
    cp = critical(mech, gamma, u_e, beta, branches, method, end)
    if cp.kind != "flutter":
        return cp, None
    return cp, waveform_at(mech.law, cp.gamma, cp.u_e, complex(cp.omega_cr, 0.0), cp.c_cr, cp.beta,
                           end=end)
