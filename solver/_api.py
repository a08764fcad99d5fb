"""Compositions of the core functions: loci versus u_e, the waveform at a critical point."""
from __future__ import annotations

from ._critical import CriticalPoint, Locus, critical
from ._laws import BETA_REF, Mechanism, check_beta, check_branches, Law
from ._records import Crossing
from ._spectrum import _check_bc, c0_loci, mode_label
from ._waveform import Waveform, waveform_at

__all__ = ["flow_loci", "waveform"]


def flow_loci(bc: str, u_e_max: float = 20.0, beta: float = BETA_REF, branches: int | None = None):
    """Loci of every considered branch as u_e goes from 0 to u_e_max at c = 0.

    Returns (loci, crossings): Locus and Crossing records (value = u_e).
    """
    _check_bc(bc)
    beta = check_beta(beta)
    if isinstance(u_e_max, bool) or not isinstance(u_e_max, (int, float)) or not 0 < u_e_max <= 40:
        raise ValueError(f"u_e_max must be in (0, 40], got {u_e_max!r}")
    law = Law("moment" if bc == "pinned" else "angle", "slope")
    branches = check_branches(branches, law)
    segs, crossings = c0_loci(bc, beta, branches, float(u_e_max))
    loci = [Locus(mode_label(s.label), "u_e", s.p, s.omega, s.on_axis, s.end, s.message) for s in segs]
    return loci, [Crossing(float(p), complex(w), mode_label(lab), int(sense)) for p, w, lab, sense in crossings]


def waveform(mech: Mechanism, gamma: float, u_e: float, beta: float = BETA_REF,
             branches: int | None = None, method: str = "neutral") -> tuple[CriticalPoint, Waveform | None]:
    """The critical point and, for flutter, the onset waveform with its metrics."""
    cp = critical(mech, gamma, u_e, beta, branches, method)
    if cp.kind != "flutter":
        return cp, None
    return cp, waveform_at(mech.law, cp.gamma, cp.u_e, complex(cp.omega_cr, 0.0), cp.c_cr, cp.beta)
