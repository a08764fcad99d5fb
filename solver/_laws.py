"""Feedback laws, reference cases, domains and input validation (docs/model.md section 2)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

__all__ = [
    "ACTUATIONS", "SENSINGS", "SIGNS", "BETA_REF", "CASES", "Law", "Mechanism",
    "mechanism", "all_mechanisms", "default_branches", "gamma_domain", "u_e_domain",
]

ACTUATIONS = ("moment", "angle")
SENSINGS = ("curvature", "slope", "displacement")
SIGNS = ("+", "-")
BETA_REF = 0.9822  #: reference mass fraction beta = m_e / (m_e + m_b)

#: derivative order of the actuated quantity at u = 0 (f'' moment, f' angle)
_ACT_ORDER = {"moment": 2, "angle": 1}
#: derivative order of the sensed quantity at u = gamma
_SENSE_ORDER = {"curvature": 2, "slope": 1, "displacement": 0}


@dataclass(frozen=True)
class Law:
    """A feedback law: actuation at the hinge driven by a sensing at u = gamma."""

    actuation: str
    sensing: str

    def __post_init__(self):
        if self.actuation not in ACTUATIONS:
            raise ValueError(f"actuation must be one of {ACTUATIONS}, got {self.actuation!r}")
        if self.sensing not in SENSINGS:
            raise ValueError(f"sensing must be one of {SENSINGS}, got {self.sensing!r}")

    @property
    def p(self) -> int:
        """Derivative order of the actuated quantity, f^(p)(0)."""
        return _ACT_ORDER[self.actuation]

    @property
    def q(self) -> int:
        """Derivative order of the sensed quantity, f^(q)(gamma)."""
        return _SENSE_ORDER[self.sensing]

    @property
    def bc(self) -> str:
        """Beam at c = 0: 'pinned' (pinned-free, moment laws) or 'cantilever' (angle laws)."""
        return "pinned" if self.actuation == "moment" else "cantilever"


@dataclass(frozen=True)
class Mechanism:
    """A law and the sign of its gain c."""

    actuation: str
    sensing: str
    sign: str

    def __post_init__(self):
        Law(self.actuation, self.sensing)  # validates
        if self.sign not in SIGNS:
            raise ValueError(f"sign must be '+' or '-', got {self.sign!r}")

    @property
    def law(self) -> Law:
        return Law(self.actuation, self.sensing)

    @property
    def s(self) -> int:
        """The sign as +1 or -1."""
        return 1 if self.sign == "+" else -1

    @property
    def key(self) -> str:
        """'actuation/sensing/sign', the mechanism's name in files and JSON."""
        return f"{self.actuation}/{self.sensing}/{self.sign}"

    @classmethod
    def parse(cls, key) -> "Mechanism":
        """The mechanism of its key 'actuation/sensing/sign' (the inverse of `key`).

        Parameters
        ----------
        key : str
            'actuation/sensing/sign', e.g. 'moment/slope/+'.

        Returns
        -------
        Mechanism

        Raises
        ------
        ValueError
            If key is not a string of three '/'-separated parts naming an actuation, a sensing
            and a sign.

        Examples
        --------
        >>> Mechanism.parse("angle/displacement/-") == CASES[6]
        True
        >>> Mechanism.parse(CASES[3].key) == CASES[3]
        True
        """
        parts = key.split("/") if isinstance(key, str) else []
        if len(parts) != 3:
            raise ValueError(f"a mechanism key must be 'actuation/sensing/sign' (e.g. 'moment/slope/+'), "
                             f"got {str(key)[:60]!r}")
        return cls(*parts)

    @property
    def case(self) -> int | None:
        """Reference case number 1-6, or None."""
        for n, m in CASES.items():
            if m == self:
                return n
        return None


CASES = {
    1: Mechanism("moment", "curvature", "-"),
    2: Mechanism("angle", "curvature", "-"),
    3: Mechanism("moment", "slope", "+"),
    4: Mechanism("angle", "slope", "-"),
    5: Mechanism("moment", "displacement", "+"),
    6: Mechanism("angle", "displacement", "-"),
}


def mechanism(case: int | None = None, actuation: str | None = None,
              sensing: str | None = None, sign: str | None = None) -> Mechanism:
    """A mechanism from a case number 1-6 or from (actuation, sensing, sign)."""
    if case is not None:
        if actuation is not None or sensing is not None or sign is not None:
            raise ValueError("give either case or (actuation, sensing, sign), not both")
        if isinstance(case, bool) or not isinstance(case, int) or case not in CASES:
            raise ValueError(f"case must be an integer in 1..6, got {case!r}")
        return CASES[case]
    if actuation is None or sensing is None or sign is None:
        raise ValueError("give case (1..6) or all of actuation, sensing and sign")
    return Mechanism(actuation, sensing, sign)


def all_mechanisms() -> list[Mechanism]:
    """The 12 mechanisms, moment before angle, curvature, slope, displacement, + before -."""
    return [Mechanism(a, s, g) for a in ACTUATIONS for s in SENSINGS for g in SIGNS]


def default_branches(law: Law) -> int:
    """Branches of the reference procedure: 11 (pinned, omega_0..omega_10) or 10 (cantilever)."""
    return 11 if check_law(law).bc == "pinned" else 10


def gamma_domain(sensing: str) -> tuple[float, float]:
    """Reference gamma range of a sensing (docs/model.md section 2)."""
    if not isinstance(sensing, str) or sensing not in SENSINGS:
        raise ValueError(f"sensing must be one of {SENSINGS}, got {sensing!r}")
    return {"curvature": (0.1, 0.9), "slope": (0.1, 1.0), "displacement": (0.3, 1.0)}[sensing]


def u_e_domain(actuation: str) -> tuple[float, float]:
    """Reference u_e range of an actuation (docs/model.md section 2)."""
    if not isinstance(actuation, str) or actuation not in ACTUATIONS:
        raise ValueError(f"actuation must be one of {ACTUATIONS}, got {actuation!r}")
    return {"moment": (0.1, 9.0), "angle": (0.1, 19.0)}[actuation]


# --- validation -------------------------------------------------------------

U_E_MAX = 40.0  #: largest flow speed accepted (the model is checked up to u_e ~ 20)
C_MAX_ABS = 1e6  #: largest |c| accepted as input


def _real(name: str, value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return value


def check_gamma(gamma) -> float:
    g = _real("gamma", gamma)
    if not 0.0 < g <= 1.0:
        raise ValueError(f"gamma must be in (0, 1], got {g!r}")
    return g


U_E_MIN = 1e-6  #: smallest non-zero flow speed (below it the omega = 0 limit underflows)


def check_u_e(u_e) -> float:
    u = _real("u_e", u_e)
    if not (u == 0.0 or U_E_MIN <= u <= U_E_MAX):
        raise ValueError(f"u_e must be 0 or in [{U_E_MIN:g}, {U_E_MAX:g}], got {u!r}")
    return u


BETA_MIN = 1e-6  #: smallest beta (below it the flow coupling 2 i sqrt(beta) u_e omega is round-off)


def check_beta(beta) -> float:
    b = _real("beta", beta)
    if not BETA_MIN <= b < 1.0:
        raise ValueError(f"beta must be in [{BETA_MIN:g}, 1), got {b!r}")
    return b


def check_gain(c, name: str = "c") -> float:
    v = _real(name, c)
    if abs(v) > C_MAX_ABS:
        raise ValueError(f"{name} must be in [-{C_MAX_ABS:g}, {C_MAX_ABS:g}], got {v!r}")
    return v


def check_count(value, name: str, lo: int, hi: int) -> int:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)) \
            or not lo <= value <= hi:
        raise ValueError(f"{name} must be an integer in {lo}..{hi}, got {value!r}")
    return int(value)


def check_law(law, cls=Law, name: str = "law"):
    if not isinstance(law, cls):
        raise TypeError(f"{name} must be a solver.{cls.__name__}, got {law!r}")
    return law


MAX_BRANCHES = 14  #: most branches a computation may consider


def check_branches(branches, law: Law) -> int:
    if branches is None:
        return default_branches(law)
    return check_count(branches, "branches", 1, MAX_BRANCHES)
