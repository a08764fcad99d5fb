"""Small immutable records the solver's results are made of (named fields, no positional tuples)."""
from __future__ import annotations

from dataclasses import dataclass

__all__ = ["SpectrumEntry", "Crossing"]


@dataclass(frozen=True)
class SpectrumEntry:
    """One eigenvalue of the c = 0 spectrum: omega (Re >= 0), the branches it descends from
    (label: a frozenset of branch numbers; two for a coupled mode), converged: its Newton polish
    converged."""

    omega: complex
    label: frozenset
    converged: bool

    @property
    def unstable(self) -> bool:
        """Im omega < 0 (beyond round-off): the state without feedback grows."""
        return self.omega.imag < -1e-9 * (1 + abs(self.omega))


@dataclass(frozen=True)
class Crossing:
    """An eigenvalue crossing the real omega axis on a locus: at parameter `value` (c or u_e), at
    omega, of branch `mode` ('k' or 'k1-k2'); sense -1 destabilising (Im omega from > 0 to < 0),
    +1 stabilising."""

    value: float
    omega: complex
    mode: str
    sense: int

    @property
    def destabilising(self) -> bool:
        return self.sense < 0
