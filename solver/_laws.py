"""Feedback laws, reference cases, domains and input validation (docs/model.md section 2)."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import codec

__all__ = [
    "ACTUATIONS", "SENSINGS", "SIGNS", "BETA_REF", "CASES", "Law", "Mechanism",
    "mechanism", "all_mechanisms", "default_branches", "gamma_domain", "u_e_domain", "EndBody",
]

ACTUATIONS = ("moment", "angle")
SENSINGS = ("curvature", "slope", "displacement")
SIGNS = ("+", "-")
BETA_REF = 0.9822  #: reference mass fraction beta = m_e / (m_e + m_b)

#: derivative order of the actuated quantity at u = 0 (f'' moment, f' angle)
_ACT_ORDER = {"moment": 2, "angle": 1}
#: derivative order of the sensed quantity at u = gamma
_SENSE_ORDER = {"curvature": 2, "slope": 1, "displacement": 0}


@codec.record({"actuation": "s", "sensing": "s"})
@dataclass(frozen=True)
class Law:
    """A feedback law: actuation at the joint driven by a sensing at u = gamma.

    The law sets the fourth boundary condition at the joint, v^(p)(0) = c v^(q)(gamma)
    (docs/model.md section 2): p = 2 for a moment, 1 for an angle; q = 2, 1, 0 for curvature,
    slope, displacement.

    Parameters
    ----------
    actuation : {'moment', 'angle'}
        What the joint sets: a hinge moment (the beam is pinned-free at c = 0) or a hinge angle
        (a cantilever at c = 0).
    sensing : {'curvature', 'slope', 'displacement'}
        What is fed back from the sensor at u = gamma.

    Attributes
    ----------
    actuation : str
        As given.
    sensing : str
        As given.
    p : int
        Derivative order of the actuated quantity, f^(p)(0).
    q : int
        Derivative order of the sensed quantity, f^(q)(gamma).
    bc : str
        The beam at c = 0: ``'pinned'`` (moment laws) or ``'cantilever'`` (angle laws).

    Raises
    ------
    ValueError
        If `actuation` or `sensing` is not one of the names above.

    See Also
    --------
    Mechanism : a law with the sign of its gain.

    Examples
    --------
    >>> import solver
    >>> law = solver.Law("moment", "slope")
    >>> law.p, law.q, law.bc
    (2, 1, 'pinned')
    """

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


@codec.record({"actuation": "s", "sensing": "s", "sign": "s"})
@dataclass(frozen=True)
class Mechanism:
    """A feedback law and the sign of its gain c: one of the 12 mechanisms.

    Parameters
    ----------
    actuation : {'moment', 'angle'}
        What the joint sets (see `Law`).
    sensing : {'curvature', 'slope', 'displacement'}
        What is fed back from u = gamma.
    sign : {'+', '-'}
        Sign of the feedback gain c.

    Attributes
    ----------
    actuation : str
        As given.
    sensing : str
        As given.
    sign : str
        As given.
    law : Law
        The law without the sign.
    s : int
        The sign as +1 or -1.
    key : str
        ``'actuation/sensing/sign'``, the mechanism's name in files, JSON and URLs.
    case : int or None
        Reference case number 1-6 of the study, or None.

    Raises
    ------
    ValueError
        If a name is not one of those above.

    See Also
    --------
    mechanism : the same from a case number.
    CASES : the six reference cases.

    Examples
    --------
    >>> import solver
    >>> m = solver.Mechanism("moment", "slope", "+")
    >>> m.key, m.case, m.s
    ('moment/slope/+', 3, 1)
    """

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
    """Return a mechanism from a case number 1-6 or from (actuation, sensing, sign).

    Parameters
    ----------
    case : int, optional
        Reference case of the study, 1..6 (docs/model.md section 2). Give it alone.
    actuation : {'moment', 'angle'}, optional
        What the joint sets; with `sensing` and `sign` instead of `case`.
    sensing : {'curvature', 'slope', 'displacement'}, optional
        What is fed back from u = gamma.
    sign : {'+', '-'}, optional
        Sign of the gain c.

    Returns
    -------
    Mechanism
        The mechanism.

    Raises
    ------
    ValueError
        If both a case and names are given, neither, a case outside 1..6, or an unknown name.

    Examples
    --------
    >>> import solver
    >>> solver.mechanism(case=3)
    Mechanism(actuation='moment', sensing='slope', sign='+')
    >>> solver.mechanism(actuation="angle", sensing="slope", sign="-").case
    4
    """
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
    """Return the 12 mechanisms: moment before angle, curvature, slope, displacement, + before -.

    Returns
    -------
    list of Mechanism
        Two actuations x three sensings x two signs, in that order.

    Examples
    --------
    >>> import solver
    >>> [m.key for m in solver.all_mechanisms()][:3]
    ['moment/curvature/+', 'moment/curvature/-', 'moment/slope/+']
    """
    return [Mechanism(a, s, g) for a in ACTUATIONS for s in SENSINGS for g in SIGNS]


def default_branches(law: Law) -> int:
    """Return the number of branches K of the reference procedure for a law.

    Parameters
    ----------
    law : Law
        The feedback law.

    Returns
    -------
    int
        11 for the pinned-free beam of the moment laws (omega_0..omega_10), 10 for the cantilever
        of the angle laws.

    Raises
    ------
    TypeError
        If `law` is not a `Law`.

    Examples
    --------
    >>> import solver
    >>> solver.default_branches(solver.Law("moment", "curvature")), solver.default_branches(solver.Law("angle", "slope"))
    (11, 10)
    """
    return 11 if check_law(law).bc == "pinned" else 10


def gamma_domain(sensing: str) -> tuple[float, float]:
    """Return the reference range of the sensor position gamma for a sensing.

    The study's maps cover these ranges (docs/model.md section 2); the solver accepts any gamma
    in (0, 1].

    Parameters
    ----------
    sensing : {'curvature', 'slope', 'displacement'}
        What is fed back.

    Returns
    -------
    tuple of float
        (gamma_min, gamma_max), dimensionless positions x/L.

    Raises
    ------
    ValueError
        If `sensing` is not one of the names above.

    Examples
    --------
    >>> import solver
    >>> solver.gamma_domain("displacement")
    (0.3, 1.0)
    """
    if not isinstance(sensing, str) or sensing not in SENSINGS:
        raise ValueError(f"sensing must be one of {SENSINGS}, got {sensing!r}")
    return {"curvature": (0.1, 0.9), "slope": (0.1, 1.0), "displacement": (0.3, 1.0)}[sensing]


def u_e_domain(actuation: str) -> tuple[float, float]:
    """Return the reference range of the flow speed u_e for an actuation.

    The study's maps cover these ranges (docs/model.md section 2); the solver accepts
    0 < u_e <= 40.

    Parameters
    ----------
    actuation : {'moment', 'angle'}
        What the joint sets.

    Returns
    -------
    tuple of float
        (u_e_min, u_e_max), non-dimensional flow speeds U_e L sqrt(m_e/EI).

    Raises
    ------
    ValueError
        If `actuation` is not one of the names above.

    Examples
    --------
    >>> import solver
    >>> solver.u_e_domain("angle")
    (0.1, 19.0)
    """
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


# --- the end body (docs/model.md, "A fin at the free end") ---------------------------

MU_MAX = 1e3  #: largest end mass mu accepted
J_MAX = 1e3  #: largest end rotary inertia j accepted
PHI_MIN = -1e3  #: smallest end-force coefficient phi accepted (a fin 30 times wider than the beam)


@codec.record(codec.each("f", "mu", "j", "phi"))
@dataclass(frozen=True)
class EndBody:
    """A short rigid body at the free end u = 1 (a fin), in the units of docs/model.md section 8.

    Every function that describes a beam takes one as ``end=`` (None or EndBody() is the study's
    free end, bit for bit); `fin_end_body` makes one from a fin in SI units.

    Attributes
    ----------
    mu : float
        Its mass mu = M / ((m_e + m_b) L), fluid added mass included, in [0, 1e3].
    j : float
        Its rotary inertia about u = 1, j = J / ((m_e + m_b) L^3), added inertia included, in
        [0, 1e3].
    phi : float
        The end-force coefficient phi = 1 - m_TE / m_e, in [-1e3, 1] (0: the study's free end,
        1: a streamlined end without a wake, < 0: a fin wider than the beam).

    Raises
    ------
    ValueError
        A value out of its range or not a finite number (the message names it).

    See Also
    --------
    fin_end_body : the end body of a fin in SI units.

    Examples
    --------
    >>> import solver
    >>> fin = solver.EndBody(mu=0.02, j=1e-5, phi=0.3)
    >>> fin.free, solver.EndBody().free
    (False, True)
    >>> round(solver.critical(solver.CASES[3], 0.85, 5.0, end=fin).c_cr, 4)
    0.3111
    """

    mu: float = 0.0
    j: float = 0.0
    phi: float = 0.0

    def __post_init__(self):
        for name, lo, hi in (("mu", 0.0, MU_MAX), ("j", 0.0, J_MAX), ("phi", PHI_MIN, 1.0)):
            v = _real(name, getattr(self, name))
            if not lo <= v <= hi:
                raise ValueError(f"{name} must be in [{lo:g}, {hi:g}], got {v!r}")
            object.__setattr__(self, name, v + 0.0)  # a float; -0.0 as 0.0

    @property
    def free(self) -> bool:
        """True for (mu, j, phi) = (0, 0, 0): the study's free end."""
        return self.mu == 0.0 and self.j == 0.0 and self.phi == 0.0

    def to_dict(self) -> dict:
        return {"mu": self.mu, "j": self.j, "phi": self.phi}


def check_end(end):
    """The end body to compute with: None for the study's free end (None or EndBody()), else the
    EndBody; TypeError for anything else."""
    if end is None:
        return None
    if not isinstance(end, EndBody):
        raise TypeError(f"end must be a solver.EndBody or None, got {end!r}")
    return None if end.free else end


def end_fields(end) -> dict:
    """{'mu', 'j', 'phi'} of an end body (zeros for None): the keys every result carries."""
    return (end or EndBody()).to_dict()
