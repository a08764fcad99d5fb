"""Design search: at a cruising speed u_e, which mechanism and sensor position gives the best wave.

For each mechanism the critical point is taken on the atlas's gamma grid over the
mechanism's reference domain (step 0.01) at this u_e: from the shipped atlas when
(beta, u_e) is one of its columns, else computed by `solver.sweep`.  Flutter points
with positive thrust (trailing-edge thrust F_te for the objective eta_te, the study's
F otherwise; a ratio of two negative numbers is not an efficiency) are kept, and the
best node of each mechanism is refined to a continuous optimum by a bounded scalar
minimisation (scipy) over its neighbouring grid cells on the same mode: there the
critical frequency is followed as the root of the neutral condition Im(D_a conj(D_b))
= 0 (docs/model.md section 3), and the optimum is checked by the full per-point
`solver.critical` (same kind, mode and omega_cr, else the node is kept and the result
says so).  The refined point replaces the node only if it is better.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import minimize_scalar  # at import, not in a function (see solver._continuation)

from . import codec
from ._critical import critical
from ._engine import neutral_near
from ._laws import (BETA_REF, Mechanism, all_mechanisms, check_beta, check_count, check_end, check_law, check_u_e,
                    end_fields)
from ._sweep import sweep
from ._waveform import onset_metrics

__all__ = ["OBJECTIVES", "Candidate", "Design", "design", "fin_search"]

#: quantities a design search can maximise (thrust_te: per unit amplitude, max|f| = 1)
OBJECTIVES = ("eta_te", "eta", "eta_star", "psf", "thrust_te")
GAMMA_TOL = 1e-4  #: absolute tolerance of the refined sensor position
POINTS = 1001  #: samples of the mode shape for the metrics (as `waveform`)


@codec.record({"actuation": "s", "sensing": "s", "sign": "s", **codec.each("f", "gamma", "c_cr", "omega_cr"),
               "band": "i", "mode": "s", "eta": "f?", "eta_te": "f?", "eta_star": "f?",
               **codec.each("f", "psf", "k_bar"), "wave_speed": "f?", "objective_value": "f", "grid": "s",
               "refined": "b", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class Candidate:
    """The best point of one mechanism at the design speed.

    Attributes
    ----------
    actuation, sensing, sign : str
        The mechanism (also as the property ``mechanism``).
    gamma : float
        Sensor position x_hat/L of the optimum, in the mechanism's reference domain.
    c_cr : float
        Critical gain there, signed.
    omega_cr : float
        Critical frequency Omega_cr there.
    band : int
        Frequency band j.
    mode : str
        Branch label ``'k'`` or ``'k1-k2'``.
    eta, eta_te, eta_star : float or None
        The study's efficiency, the trailing-edge efficiency and the single-wave estimate at
        onset (None where undefined).
    psf : float
        Phase smoothness factor, in [0, 1].
    k_bar : float
        Average wavenumber (rad).
    wave_speed : float or None
        Omega/k_bar.
    objective_value : float
        The maximised quantity.
    grid : str
        Where the gamma grid came from: ``'atlas'`` or ``'computed'``.
    refined : bool
        True if the continuous optimum beat the best grid node.
    mu, j, phi : float
        The end body of the beam (docs/model.md section 8; `fin_search`'s fin); 0, 0, 0 is the
        study's free end.

    See Also
    --------
    design : computes them.

    Examples
    --------
    >>> import solver
    >>> best = solver.design(5.0, mechanisms=[solver.CASES[3]]).candidates[0]
    >>> best.mechanism == solver.CASES[3], best.grid
    (True, 'atlas')
    """

    actuation: str
    sensing: str
    sign: str
    gamma: float
    c_cr: float
    omega_cr: float
    band: int
    mode: str
    eta: float | None
    eta_te: float | None
    eta_star: float | None
    psf: float
    k_bar: float
    wave_speed: float | None
    objective_value: float
    grid: str
    refined: bool
    mu: float = 0.0  #: the end body (zeros: the study's free end)
    j: float = 0.0
    phi: float = 0.0

    @property
    def mechanism(self) -> Mechanism:
        return Mechanism(self.actuation, self.sensing, self.sign)

    def to_dict(self) -> dict:
        return asdict(self)


@codec.record({**codec.each("f", "u_e", "beta"), "objective": "s", "candidates": "(Candidate)",
               "pareto": "(Candidate)", "message": "s", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class Design:
    """The result of a design search: candidates best first, and the Pareto set.

    Attributes
    ----------
    u_e : float
        The design flow speed.
    beta : float
        Mass fraction m_e/(m_e + m_b).
    objective : str
        The maximised quantity, one of `OBJECTIVES`.
    candidates : tuple of Candidate
        Best first, one per mechanism with a feasible point (at most `top`).
    pareto : tuple of Candidate
        The candidates not dominated in (objective_value up, omega_cr down: a low frequency is
        easier to actuate), by increasing omega_cr.
    message : str
        What was left out: mechanisms without a feasible point, grid points whose computation
        failed, rejected refinements.
    mu, j, phi : float
        The end body the search used (docs/model.md section 8); zeros for `fin_search`, whose
        candidates carry their own.

    See Also
    --------
    design : computes it.

    Examples
    --------
    >>> import solver
    >>> d = solver.design(5.0, mechanisms=[solver.CASES[3], solver.CASES[5]])
    >>> d.objective, len(d.candidates), set(d.pareto) <= set(d.candidates)
    ('eta_te', 2, True)
    """

    u_e: float
    beta: float
    objective: str
    candidates: tuple
    pareto: tuple
    message: str = ""
    mu: float = 0.0  #: the end body (zeros: the study's free end)
    j: float = 0.0
    phi: float = 0.0


def _metrics(mech, gamma, u_e, beta, omega, c, end=None):
    return onset_metrics(mech.law, np.asarray(gamma, float), u_e, beta, np.asarray(omega, float),
                         np.asarray(c, float), POINTS, end)


def _objective(m: dict, objective: str) -> np.ndarray:
    """The objective per point, NaN where it is not a feasible design."""
    thrust_ok = m["thrust_te"] > 0 if objective in ("eta_te", "thrust_te") else m["positive_thrust"]
    val = np.asarray(m[objective], dtype=float)
    return np.where(thrust_ok & np.isfinite(val), val, np.nan)


def _column(r, j, source):
    return {"gamma": r.gamma, "kind": r.kind[:, j], "c_cr": r.c_cr[:, j], "omega_cr": r.omega_cr[:, j],
            "mode": r.mode[:, j], "band": r.band[:, j], "source": source}


def _atlas_columns(mechs, u_e, beta):
    """{key: column} from the shipped atlas for the mechanisms of which u_e is a column."""
    if beta != BETA_REF:
        return {}
    from ._atlas import load_shipped_atlas
    from ._io import AtlasError
    try:
        atlas = load_shipped_atlas([m.key for m in mechs])
    except (AtlasError, OSError):
        return {}
    out = {}
    for m in mechs:
        r = atlas.get(m.key)
        j = np.nonzero(np.abs(r.u_e - u_e) <= 1e-9)[0] if r is not None and r.beta == beta else []
        if len(j):
            out[m.key] = _column(r, int(j[0]), "atlas")
    return out


def _grid(mechs, u_e, beta, end=None):
    """{key: column of critical points on the atlas gamma grid at u_e} (atlas or computed; always
    computed with an end body, the atlas being the study's beam's)."""
    from ._atlas import atlas_grid
    got = _atlas_columns(mechs, u_e, beta) if end is None else {}
    laws = {}
    for m in mechs:
        if m.key not in got:
            laws.setdefault(m.law, []).append(m)
    for law, ms in laws.items():
        gamma, _ = atlas_grid(law.actuation, law.sensing)
        res = sweep(ms, gamma, [u_e], beta, end=end)
        got.update({m.key: _column(res[m.key], 0, "computed") for m in ms})
    return got


def _candidate(mech, gamma, c_cr, omega_cr, band, mode, m, value, source, refined, end=None):
    opt = lambda k: None if not np.isfinite(m[k][0]) else float(m[k][0])
    return Candidate(mech.actuation, mech.sensing, mech.sign, float(gamma), float(c_cr), float(omega_cr),
                     int(band), str(mode), opt("eta"), opt("eta_te"), opt("eta_star"), float(m["psf"][0]),
                     float(m["k_bar"][0]), opt("wave_speed"), float(value), source, refined, **end_fields(end))


def _refine(mech, col, i, u_e, beta, objective, end=None):
    """Continuous optimum of the objective on the two grid cells beside node i:
    (True, (value, gamma, c_cr, omega_cr, band, mode, metrics)), (False, None) if there is
    no cell, or (False, cp) with the full per-point result cp if the check rejected it.

    Inside a cell, the critical point of each flutter node bounding it is followed as
    the root of the neutral condition Im(D_a conj(D_b)) = 0 (started from the node,
    extrapolated along its mode), and the root of smaller |c| is the critical point (so
    a mode switch inside a cell is found).  The optimum is then checked by the full
    per-point `solver.critical`: kind, mode and omega_cr must agree."""
    g, w, mode, kind = col["gamma"], col["omega_cr"], col["mode"], col["kind"]
    n = len(g)
    lo, hi = max(i - 1, 0), min(i + 1, n - 1)
    if lo == hi:
        return False, None
    law = mech.law
    flutter = lambda k: 0 <= k < n and kind[k] == "flutter"

    def slope(k):  # d omega_cr / d gamma along node k's mode, from a neighbour on the same mode
        for j in (k + 1, k - 1):
            if flutter(j) and mode[j] == mode[k]:
                return (w[j] - w[k]) / (g[j] - g[k])
        return 0.0

    def at(x):
        k = min(max(int(np.searchsorted(g, x, side="right")) - 1, 0), n - 2)
        roots = []
        for node in (k, k + 1):
            if not flutter(node):
                continue
            start = float(w[node] + slope(node) * (x - g[node]))
            got = neutral_near(law, x, u_e, beta, start, end=end)  # within 0.1 (1 + start) of start
            if got is None or got[0] <= 0:
                continue
            om, c = got
            if np.isfinite(c) and np.sign(c) == mech.s:
                roots.append((abs(c), om, c, mode[node]))
        if not roots:
            return np.nan, None
        _, om, c, md = min(roots)
        m = _metrics(mech, [x], u_e, beta, [om], [c], end)
        return float(_objective(m, objective)[0]), (om, md, m)

    res = minimize_scalar(lambda x: -v if np.isfinite(v := at(x)[0]) else 1e6, bounds=(g[lo], g[hi]),
                          method="bounded", options={"xatol": GAMMA_TOL})
    v, state = at(res.x)
    if not np.isfinite(v):
        return False, None
    om, md, m = state
    cp = critical(mech, float(res.x), u_e, beta, end=end)  # the full check of the followed point
    if cp.kind != "flutter" or not cp.success or cp.mode != md or abs(cp.omega_cr - om) > 1e-6 * (1 + om):
        return False, cp
    return True, (v, cp.gamma, cp.c_cr, cp.omega_cr, cp.band, cp.mode, m)


ROUNDS = 4  #: refinements tried; a rejected one adds its checked point to the grid as a node


def _best_of_mechanism(mech, col, u_e, beta, objective, end=None):
    """(candidate or None, True if no refinement passed the full check).

    When the full check rejects a refined optimum (a mode appeared inside a cell that
    neither of its nodes has), the checked critical point becomes a node of the grid
    and the refinement is repeated around the new best node."""
    col = {k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in col.items()}
    fl = col["kind"] == "flutter"
    if not fl.any():
        return None, False
    vals = np.full(len(col["gamma"]), np.nan)
    met = {k: np.full(len(col["gamma"]), np.nan) for k in ("eta", "eta_te", "eta_star", "psf", "k_bar",
                                                           "wave_speed")}
    m = _metrics(mech, col["gamma"][fl], u_e, beta, col["omega_cr"][fl], col["c_cr"][fl], end)
    for k in met:
        met[k][fl] = m[k]
    vals[fl] = _objective(m, objective)
    if not np.any(np.isfinite(vals)):
        return None, False
    added = set()
    for _ in range(ROUNDS):
        i = int(np.nanargmax(vals))
        node = _candidate(mech, col["gamma"][i], col["c_cr"][i], col["omega_cr"][i], col["band"][i],
                          col["mode"][i], {k: met[k][i:i + 1] for k in met}, vals[i], col["source"],
                          float(col["gamma"][i]) in added, end)
        ok, ref = _refine(mech, col, i, u_e, beta, objective, end)
        if ok:
            better = ref[0] > vals[i]
            return (_candidate(mech, *ref[1:], ref[0], col["source"], True, end) if better else node), False
        if ref is None:
            return node, False
        cp = ref
        if cp.kind != "flutter" or not cp.success or np.any(np.abs(col["gamma"] - cp.gamma) < 1e-12):
            return node, True
        j = int(np.searchsorted(col["gamma"], cp.gamma))
        mm = _metrics(mech, [cp.gamma], u_e, beta, [cp.omega_cr], [cp.c_cr], end)
        for k, v in (("gamma", cp.gamma), ("kind", cp.kind), ("c_cr", cp.c_cr), ("omega_cr", cp.omega_cr),
                     ("mode", cp.mode), ("band", cp.band)):
            col[k] = np.insert(col[k], j, v)
        for k in met:
            met[k] = np.insert(met[k], j, mm[k][0])
        vals = np.insert(vals, j, _objective(mm, objective)[0])
        added.add(float(cp.gamma))
    i = int(np.nanargmax(vals))
    return _candidate(mech, col["gamma"][i], col["c_cr"][i], col["omega_cr"][i], col["band"][i],
                      col["mode"][i], {k: met[k][i:i + 1] for k in met}, vals[i], col["source"],
                      float(col["gamma"][i]) in added, end), True


def _pareto(cands):
    front = [a for a in cands
             if not any(b.objective_value >= a.objective_value and b.omega_cr <= a.omega_cr
                        and (b.objective_value > a.objective_value or b.omega_cr < a.omega_cr)
                        for b in cands)]
    return tuple(sorted(front, key=lambda c: c.omega_cr))


def design(u_e: float, beta: float = BETA_REF, objective: str = "eta_te", mechanisms=None,
           top: int = 10, end=None) -> Design:
    """Find the best mechanism, sensor position, gain and frequency at a flow speed.

    For each mechanism the critical point is taken on the atlas' gamma grid over the mechanism's
    reference domain (step 0.01) at this u_e: read from the shipped atlas when beta is the
    reference and u_e one of its columns, else computed by `sweep`. Flutter points with positive
    thrust are kept (the trailing-edge thrust for ``eta_te``, the study's otherwise); the best node
    of each mechanism is refined to a continuous optimum (scipy's bounded ``minimize_scalar`` over
    the two grid cells beside it) and checked by the full `critical`.

    Parameters
    ----------
    u_e : float
        Design flow speed (non-dimensional), in [1e-6, 40].
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822 (the atlas').
    objective : {'eta_te', 'eta', 'eta_star', 'psf'}, optional
        What to maximise; default the bounded trailing-edge efficiency ``'eta_te'``.
    mechanisms : list of Mechanism, optional
        The mechanisms to search; default all 12.
    top : int, optional
        Candidates kept, 1..12; default 10.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8): the grid is computed with it
        (never from the atlas) and eta_te, thrust_te use m_TE = (1 - phi) m_e.  None
        (default) is the study's free end.

    Returns
    -------
    Design
        The candidates, best first, and their Pareto set.

    Raises
    ------
    ValueError
        If u_e is 0 or a parameter is outside its range, the objective is unknown, or no
        mechanism is given.
    TypeError
        If `mechanisms` is not a list of `Mechanism`.

    Notes
    -----
    A mode island narrower than a grid cell that neither of its nodes shows can be missed
    (docs/design.md, Design search).

    Examples
    --------
    >>> import solver
    >>> d = solver.design(5.0, mechanisms=[solver.CASES[3], solver.CASES[5]])
    >>> for c in d.candidates:
    ...     print(f"{c.actuation}/{c.sensing}/{c.sign} at gamma = {c.gamma:.3f}: eta_te = {c.eta_te:.3f}")
    moment/displacement/+ at gamma = 0.965: eta_te = 0.663
    moment/slope/+ at gamma = 0.486: eta_te = 0.661
    """
    u_e, beta = check_u_e(u_e), check_beta(beta)
    end = check_end(end)
    if u_e == 0.0:
        raise ValueError("u_e must be > 0 for a design search (no stable state without flow)")
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    top = check_count(top, "top", 1, 12)
    if mechanisms is None:
        mechanisms = all_mechanisms()
    if isinstance(mechanisms, (str, bytes, Mechanism)) or not hasattr(mechanisms, "__iter__"):
        raise TypeError(f"mechanisms must be a list of solver.Mechanism, got {mechanisms!r}")
    mechs = list(dict.fromkeys(check_law(m, Mechanism, "each of mechanisms") for m in mechanisms))
    if not mechs:
        raise ValueError("mechanisms must name at least one mechanism")
    grids = _grid(mechs, u_e, beta, end)
    cands, none, failed, rejected = [], [], 0, []
    for m in mechs:
        failed += int(np.sum(grids[m.key]["kind"] == "failed"))
        c, bad = _best_of_mechanism(m, grids[m.key], u_e, beta, objective, end)
        (cands.append(c) if c is not None else none.append(m.key))
        if bad:
            rejected.append(m.key)
    cands.sort(key=lambda c: -c.objective_value)
    cands = tuple(cands[:top])
    thrust = "trailing-edge thrust" if objective in ("eta_te", "thrust_te") else "thrust"
    msg = []
    if none:
        msg.append(f"no flutter point with positive {thrust} and a defined {objective} for: {', '.join(none)}")
    if rejected:
        msg.append(f"the refined optimum failed the per-point check (the best grid node is kept) for: "
                   f"{', '.join(rejected)}")
    if failed:
        msg.append(f"{failed} grid points could not be computed (kind 'failed') and were left out")
    return Design(u_e, beta, objective, cands, _pareto(cands), "; ".join(msg), **end_fields(end))


#: the (mu, phi) grid of `fin_search` by default: no body, light and heavy; streamlined to wide
FIN_MU = (0.0, 0.05, 0.2)
FIN_PHI = (-3.0, -1.0, 0.0, 0.5)


def fin_search(u_e: float, beta: float = BETA_REF, objective: str = "eta_te", mechanisms=None,
               mu=FIN_MU, phi=FIN_PHI, chord: float = 0.05, top: int = 10) -> Design:
    """Which fin: the best (mechanism, gamma, fin) over a grid of end bodies at flow speed u_e.

    For every (mu, phi) of the grid, the end body EndBody(mu, mu chord^2 / 3, phi) (j of a
    uniform plate of chord `chord` L behind the end, docs/model.md section 8) and `design` with
    it; the candidates of all fins, best first, each carrying its mu, j, phi.

    Parameters
    ----------
    u_e : float
        Flow speed u_e, in [1e-6, 40].
    beta : float, optional
        Mass fraction beta = m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    objective : str, optional
        One of OBJECTIVES; eta_te (default) or thrust_te (per unit amplitude) ask "which fin".
    mechanisms : sequence of Mechanism, optional
        The mechanisms searched; default all 12.
    mu, phi : sequence of float, optional
        The grid of end masses (each in [0, 1e3]) and end-force coefficients (each in [-1e3, 1]).
    chord : float, optional
        The fin's chord c_f / L, in (0, 1): j = mu chord^2 / 3; default 0.05.
    top : int, optional
        Candidates kept, 1..1000; default 10.

    Returns
    -------
    Design
        candidates and pareto over all fins (Design.mu, j, phi are zeros: the candidates carry
        their own); message: what each fin's search left out.

    Raises
    ------
    ValueError
        A parameter out of its range, an empty grid, or a grid value outside EndBody's range
        (the message names it).

    See Also
    --------
    design : the search for one end body.

    Examples
    --------
    >>> import solver
    >>> d = solver.fin_search(5.0, mechanisms=[solver.CASES[3]], mu=[0.0, 0.02], phi=[0.0], top=2)
    >>> len(d.candidates), all(c.phi == 0.0 for c in d.candidates)
    (2, True)
    """
    from ._laws import EndBody, _real
    c = _real("chord", chord)
    if not 0.0 < c < 1.0:
        raise ValueError(f"chord must be in (0, 1) (a fraction of the beam's length), got {c!r}")
    top = check_count(top, "top", 1, 1000)
    mus = [_real("mu", m) for m in mu]
    phis = [_real("phi", p) for p in phi]
    if not mus or not phis:
        raise ValueError("mu and phi must each name at least one value")
    ends = [EndBody(m, m * c * c / 3, p) for m in mus for p in phis]  # validates every fin first
    cands, msgs = [], []
    for end in ends:
        d = design(u_e, beta, objective, mechanisms, 12, end)
        cands += d.candidates
        if d.message:
            msgs.append(f"mu = {end.mu:g}, phi = {end.phi:g}: {d.message}")
    cands.sort(key=lambda c: -c.objective_value)
    cands = tuple(cands[:top])
    return Design(check_u_e(u_e), check_beta(beta), objective, cands, _pareto(cands), "; ".join(msgs))
