"""Small immutable records the solver's results are made of (named fields, no positional tuples)."""
from __future__ import annotations

from dataclasses import dataclass

from . import codec

__all__ = ["Label", "SpectrumEntry", "Crossing"]


@codec.record({"branches": "I", "untracked": "b"})
@dataclass(frozen=True)
class Label:
    """The branches an eigenvalue descends from: its mode label.

    ``str(label)`` is the mode as printed everywhere: ``'k'`` (one branch), ``'k1-k2'`` (a
    coupled mode: two imaginary eigenvalues merged), ``'3-?'`` (a partner not followed), ``''``
    (no branch). `Label.parse` reads that text back.

    Parameters
    ----------
    branches : frozenset of int, optional
        The numbers k >= 0 of the c = 0 branches.
    untracked : bool, optional
        True if a partner, or the c = 0 eigenvalue reached, is not among those followed.

    Attributes
    ----------
    branches : frozenset of int
        As given.
    untracked : bool
        As given.

    Raises
    ------
    TypeError
        If a branch number is not a non-negative int.

    Examples
    --------
    >>> import solver
    >>> str(solver.Label.of(1, 0)), solver.Label.parse("3-?").untracked
    ('0-1', True)
    """

    branches: frozenset = frozenset()
    untracked: bool = False

    def __post_init__(self):
        ks = frozenset(self.branches)
        if not all(isinstance(k, int) and not isinstance(k, bool) and k >= 0 for k in ks):
            raise TypeError(f"branches must be non-negative ints, got {sorted(ks, key=str)!r}")
        object.__setattr__(self, "branches", ks)
        object.__setattr__(self, "untracked", bool(self.untracked))

    @classmethod
    def of(cls, *branches: int) -> "Label":
        """The label of the given branch numbers."""
        return cls(frozenset(branches))

    @classmethod
    def parse(cls, text: str) -> "Label":
        """The label printed as `text` ('3', '0-1', '3-?', ''); ValueError for anything else."""
        if not isinstance(text, str):
            raise TypeError(f"a branch label must be a str such as '3' or '0-1', got {text!r}")
        parts = text.split("-") if text else []
        rest = [p for p in parts if p != "?"]
        if len(rest) + (len(parts) > len(rest)) != len(parts) or \
                not all(p.isascii() and p.isdigit() for p in rest):
            raise ValueError(f"a branch label must be like '3', '0-1' or '3-?', got {text!r}")
        return cls(frozenset(int(p) for p in rest), len(parts) > len(rest))

    @staticmethod
    def union(*labels: "Label") -> "Label":
        """The label of a mode descending from all of `labels`."""
        return Label(frozenset().union(*(lab.branches for lab in labels)), any(lab.untracked for lab in labels))

    def __or__(self, other: "Label") -> "Label":
        return Label(self.branches | other.branches, self.untracked or other.untracked)

    def within(self, allowed) -> bool:
        """True if the label names considered branches only (at least one, none untracked)."""
        return bool(self.branches) and not self.untracked and self.branches <= allowed

    def __str__(self) -> str:
        return "-".join([str(k) for k in sorted(self.branches)] + ["?"] * self.untracked)


@codec.record({"omega": "z", "label": "L", "converged": "b"})
@dataclass(frozen=True)
class SpectrumEntry:
    """One eigenvalue of the c = 0 spectrum and the branches it descends from.

    Attributes
    ----------
    omega : complex
        The eigenfrequency, Re >= 0; Im omega < 0 grows (`unstable`).
    label : Label
        Its branches (two for a coupled mode).
    converged : bool
        Whether its Newton polish converged.

    Examples
    --------
    >>> import solver
    >>> e = solver.SpectrumEntry(3.5 + 0.1j, solver.Label.of(1), True)
    >>> str(e.label), e.unstable
    ('1', False)
    """

    omega: complex
    label: Label
    converged: bool

    @property
    def unstable(self) -> bool:
        """Im omega < 0 (beyond round-off): the state without feedback grows."""
        return self.omega.imag < -1e-9 * (1 + abs(self.omega))


@codec.record({"value": "f", "omega": "z", "label": "L", "sense": "i", "parameter": "s"})
@dataclass(frozen=True)
class Crossing:
    """An eigenvalue crossing the real omega axis on a locus.

    Parameters
    ----------
    value : float
        The parameter's value at the crossing (the gain c, or the flow speed u_e).
    omega : complex
        The eigenfrequency there (Im omega = 0).
    label : Label or str
        The branches it belongs to; a str such as ``'3'`` or ``'0-1'`` is parsed.
    sense : {-1, 1}
        -1 destabilising (Im omega from > 0 to < 0 as ``|c|`` or u_e grows), +1 stabilising.
    parameter : {'c', 'u_e'}, optional
        Which parameter `value` is; default ``'c'``.

    Attributes
    ----------
    value, omega, label, sense, parameter
        As given (`label` as a `Label`).
    mode : str
        The label as printed, ``'k'`` or ``'k1-k2'``.
    destabilising : bool
        ``sense < 0``.

    Raises
    ------
    ValueError
        If `sense` is not -1 or +1, or `label` is malformed text.

    Examples
    --------
    >>> import solver
    >>> x = solver.Crossing(2.28, 3.93 + 0j, "0", -1)
    >>> x.mode, x.destabilising
    ('0', True)
    """

    value: float
    omega: complex
    label: Label
    sense: int
    parameter: str = "c"

    def __post_init__(self):
        if isinstance(self.label, str):
            object.__setattr__(self, "label", Label.parse(self.label))
        if self.sense not in (-1, 1):
            raise ValueError(f"sense must be -1 or +1, got {self.sense!r}")

    @property
    def mode(self) -> str:
        """The label as printed: 'k' or 'k1-k2'."""
        return str(self.label)

    @property
    def destabilising(self) -> bool:
        return self.sense < 0
