"""Limit cycles of the saturated feedback law by the describing function (docs/model.md section 9).

With the command h = S sat(c s / S) and a sensed signal s = X cos(Omega tau), the command's
first harmonic is c N(|c| X / S) X cos(Omega tau), N the describing function of the saturation

    N(a) = 1                                                  (a <= 1)
    N(a) = (2 / pi) (arcsin(1 / a) + sqrt(1 - 1 / a^2) / a)   (a > 1),

decreasing from 1 to 0. The beam oscillates without growth or decay where the effective gain
c N equals the critical gain c_cr: a limit cycle at the critical frequency Omega_cr with the
onset waveform, its sensed amplitude X = a S / |c| where N(a) = c_cr / c. It exists for
|c| > |c_cr| (same sign) at a flutter point; the waveform's metrics scale with its amplitude
squared (thrust, power) or not at all (eta_te).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from . import codec
from . import _engine, _kernel
from ._waveform import waveform_at
from ._laws import (BETA_REF, Mechanism, check_beta, check_branches, check_end, check_gain, check_gamma, check_law,
                    check_u_e, end_fields)
from ._simulate import _check_limit
from ._truncation import truncation_check

__all__ = ["LimitCycle", "limit_cycle", "describing_function", "SMALL_DEFLECTION"]

SMALL_DEFLECTION = 0.1  #: tip amplitude (in L) above which the message warns: the linear beam needs |v| << 1


def describing_function(a):
    """Describing function N(a) of the unit saturation sat(x) = max(-1, min(1, x)).

    Parameters
    ----------
    a : float or array
        Input amplitude relative to the saturation level (``|c| X / S``), >= 0.

    Returns
    -------
    float or ndarray
        N(a): 1 for a <= 1, (2/pi) (arcsin(1/a) + sqrt(1 - 1/a^2) / a) above.

    Examples
    --------
    >>> round(float(describing_function(2.0)), 6)
    0.608998
    """
    a = np.asarray(a, dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = np.where(a > 1, 1.0 / np.where(a > 1, a, 1.0), 1.0)
        n = np.where(a > 1, 2 / math.pi * (np.arcsin(inv) + inv * np.sqrt(1 - inv ** 2)), 1.0)
    return n if n.ndim else float(n)


def _inverse(target: float) -> float:
    """a > 1 with N(a) = target, 0 < target < 1 (N(a) ~ 4 / (pi a) for large a)."""
    hi = 2.0 * (4 / (math.pi * target)) + 2.0
    return brentq(lambda a: describing_function(a) - target, 1.0, hi, xtol=1e-14, rtol=1e-14)


@codec.record({"actuation": "s", "sensing": "s", "sign": "s",
               **codec.each("f", "gamma", "u_e", "beta", "c", "mu", "j", "phi"), "limit": "x", "c_cr": "f?", "omega": "f?",
               "exists": "b", **codec.each("f?", "amplitude_sensed", "tip_amplitude", "thrust_te", "power_te",
                                           "eta_te", "second_mode"),
               "truncation_sensitive": "b?", "success": "b", "message": "s"})
@dataclass(frozen=True)
class LimitCycle:
    """The describing function's limit cycle of a saturated feedback law (docs/model.md section 9).

    Attributes
    ----------
    actuation, sensing, sign : str
        The mechanism (moment or angle; curvature, slope or displacement; '+' or '-').
    gamma : float
        Sensor position gamma in (0, 1].
    u_e : float
        Flow speed u_e in [1e-6, 40].
    beta : float
        Mass fraction beta in [1e-6, 1).
    c : float
        Feedback gain c (signed, the mechanism's sign).
    limit : float
        Saturation level S > 0 of the command (v''(0) moment, v'(0) angle).
    mu, j, phi : float
        End body at u = 1 (docs/model.md section 8); 0, 0, 0 is the study's free end.
    c_cr : float or None
        Critical gain of the point (with the end body); None where the point has none.
    omega : float or None
        The cycle's frequency Omega = Omega_cr; None without a critical frequency.
    exists : bool
        A limit cycle is predicted (flutter, ``|c| > |c_cr|``, same sign); otherwise every
        amplitude below is None and `message` says why (e.g. below c_cr a disturbance decays).
    amplitude_sensed : float or None
        The sensed amplitude X (curvature, slope or displacement at gamma), ``X = a S / |c|`` with
        c N(a) = c_cr.
    tip_amplitude : float or None
        The tip's amplitude ``|v(1)|`` in units of L.
    thrust_te, power_te : float or None
        Trailing-edge thrust and power at that amplitude (`Waveform.thrust_te`, `power_te`
        times the amplitude squared; units m_e L^2 / T^2 and m_e L^3 / T^3).
    eta_te : float or None
        Their efficiency (independent of the amplitude).
    second_mode : float or None
        The nearest other neutral gain between c_cr and c (None if none): a second mode could
        take over.
    truncation_sensitive : bool or None
        c_cr changes with two more branches (`truncation_check`): a simulation resolves modes
        the describing function's branches leave out.
    success : bool
        False when the critical point failed (`message` says why).
    message : str
        Why there is no cycle, or notes: a second mode, truncation sensitivity, a tip amplitude
        above SMALL_DEFLECTION (0.1 L; the linear beam needs ``|v| << 1``).

    Examples
    --------
    >>> import solver
    >>> lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=0.5)
    >>> lc.exists, lc.amplitude_sensed
    (False, None)
    """

    actuation: str
    sensing: str
    sign: str
    gamma: float
    u_e: float
    beta: float
    c: float
    limit: float
    mu: float
    j: float
    phi: float
    c_cr: float | None
    omega: float | None
    exists: bool
    amplitude_sensed: float | None
    tip_amplitude: float | None
    thrust_te: float | None
    power_te: float | None
    eta_te: float | None
    second_mode: float | None
    truncation_sensitive: bool | None
    success: bool
    message: str

    def si(self, beam) -> dict:
        """The cycle in SI units on `beam` (a solver.Dimensional): tip amplitude (mm), thrust (N),
        power (W), frequency (Hz); None where the cycle has none."""
        L, T = beam.length, beam.time_scale
        f = lambda v, k: None if v is None else float(v * k)
        return {"tip_amplitude_mm": f(self.tip_amplitude, L * 1e3),
                "thrust_te_n": f(self.thrust_te, beam.m_e * L ** 2 / T ** 2),
                "power_te_w": f(self.power_te, beam.m_e * L ** 3 / T ** 3),
                "frequency_hz": None if self.omega is None else beam.frequency_hz(self.omega)}


def _second_mode(mech: Mechanism, gamma: float, u_e: float, beta: float, branches: int, c_cr: float,
                 c: float, end=None) -> float | None:
    """The neutral gain (signed) nearest c_cr strictly between |c_cr| and |c| of this sign:
    real omega with real c(omega) = D_a / D_b (the neutral method's scan), or omega = 0."""
    law, s = mech.law, mech.s
    g = np.array([gamma])
    rows = _kernel.rows_for(law.p, law.q, u_e, beta, end)
    grid, c_est, c_int = _engine._scan(rows, law, g, branches, 1.5 * abs(c), end)
    keep = np.isfinite(c_est[0]) & (s * c_est[0] > 0)
    iv = c_int[0][keep]
    found = []
    if len(iv):
        _, cs = _kernel.polish(grid[iv], grid[iv + 1], np.repeat(g, len(iv)), rows)
        found += [float(x) for x in cs]
    c_div = float(_engine._omega0(law, g, u_e, beta, end)[0][0])
    if math.isfinite(c_div):
        found.append(c_div)
    tol = 1e-6 * abs(c_cr)
    inside = [x for x in found if s * x > 0 and abs(c_cr) + tol < abs(x) < abs(c)]
    return min(inside, key=abs) if inside else None


def limit_cycle(mech: Mechanism, gamma: float, u_e: float, limit: float, c: float | None = None,
                c_ratio: float | None = None, beta: float = BETA_REF, branches: int | None = None,
                end=None) -> LimitCycle:
    """Compute the limit cycle of a saturated feedback law by the describing function.

    The cycle of `mech` at (gamma, u_e) with the command h = S sat(c s / S), S = `limit`: the
    sensed amplitude X where ``c N(|c| X / S) = c_cr``, at the critical frequency with the onset
    waveform (docs/model.md section 9).

    Parameters
    ----------
    mech : Mechanism
        The law and the sign of its gain.
    gamma : float
        Sensor position gamma = x_hat / L in (0, 1].
    u_e : float
        Non-dimensional flow speed u_e in [1e-6, 40].
    limit : float
        Saturation level S > 0 of the command (v''(0) moment, v'(0) angle), finite;
        dimensional: `Dimensional.torque_limit`, `Dimensional.angle_limit`.
    c : float, optional
        Feedback gain c (signed, the mechanism's sign), ``|c| <= 1e6``. Give c or c_ratio.
    c_ratio : float, optional
        c / c_cr > 0 (c_cr of the point with its end body).
    beta : float, optional
        Mass fraction beta = m_e / (m_e + m_b) in [1e-6, 1); default 0.9822.
    branches : int, optional
        Branches considered for c_cr, 1..14 (default `default_branches`: 11 moment, 10 angle).
    end : EndBody, optional
        The body at the free end (mass mu, rotary inertia j, end-force coefficient phi;
        docs/model.md section 8): its c_cr, onset waveform (m_TE = (1 - phi) m_e in the
        trailing-edge metrics) and neutral gains.  None (default) or EndBody() is the study's
        free end.

    Returns
    -------
    LimitCycle
        The predicted cycle (``exists``), or why there is none (``message``).

    Raises
    ------
    ValueError
        A parameter out of range, limit not finite, both or neither of c and c_ratio, or c of
        the other sign.
    TypeError
        If `mech` is not a `Mechanism` or `end` not an `EndBody`.

    Examples
    --------
    >>> import solver
    >>> lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0)
    >>> lc.exists, round(lc.omega, 4)
    (True, 3.9293)
    """
    check_law(mech, Mechanism, "mech")
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    limit = _check_limit(limit)
    if not math.isfinite(limit):
        raise ValueError("limit must be finite for a limit cycle (S = inf is the linear law, whose "
                         "oscillation has no amplitude of its own)")
    if (c is None) == (c_ratio is None):
        raise ValueError("give either c or c_ratio (c / c_cr), not both or neither")
    branches = check_branches(branches, mech.law)
    end = check_end(end)
    if c is not None:
        c = check_gain(c)
        if c != 0 and (c > 0) != (mech.s > 0):
            raise ValueError(f"c must have the mechanism's sign ({mech.sign}), got {c!r}")
    else:
        c_ratio = check_gain(c_ratio, "c_ratio")
        if not c_ratio > 0:
            raise ValueError(f"c_ratio must be > 0 (c = c_ratio c_cr), got {c_ratio!r}")
    tc = truncation_check(mech, gamma, u_e, beta, branches, end=end)
    cp = tc.critical
    base = dict(actuation=mech.actuation, sensing=mech.sensing, sign=mech.sign, gamma=gamma, u_e=u_e,
                beta=beta, limit=limit, c_cr=cp.c_cr, truncation_sensitive=tc.truncation_sensitive,
                **end_fields(end))
    none = dict(exists=False, amplitude_sensed=None, tip_amplitude=None, thrust_te=None, power_te=None,
                eta_te=None, second_mode=None)
    if cp.kind != "flutter" or not cp.success:
        if c is None:
            c = c_ratio * cp.c_cr if cp.c_cr else float("nan")
        why = {"divergence": "the instability is a divergence (omega = 0): the saturated beam settles on a "
                             "static deflection, not a cycle",
               "unstable_without_feedback": "the beam is unstable without feedback (c_cr = 0): a saturated "
                                            "command cannot bound it",
               "none": f"no instability for this mechanism here ({cp.message})"}.get(cp.kind, cp.message)
        return LimitCycle(**base, c=float(c), omega=None, **none, success=cp.success,
                          message=f"no limit cycle: {why}")
    if c is None:
        c = c_ratio * cp.c_cr
    if abs(c) <= abs(cp.c_cr):
        return LimitCycle(**base, c=float(c), omega=cp.omega_cr, **none, success=True,
                          message=f"no limit cycle: |c| = {abs(c):.6g} is not above |c_cr| = {abs(cp.c_cr):.6g}; "
                                  "the beam is stable at this gain and a disturbance decays")
    wf = waveform_at(mech.law, gamma, u_e, complex(cp.omega_cr, 0.0), cp.c_cr, beta, end=end)
    a = _inverse(cp.c_cr / c)
    X = a * limit / abs(c)
    # the onset mode's sensed amplitude per unit waveform: the law f^(p)(0) = c_cr f^(q)(gamma)
    lead = wf.d2f[0] if mech.law.p == 2 else wf.df[0]
    scale = X * abs(cp.c_cr) / abs(lead)
    second = _second_mode(mech, gamma, u_e, beta, branches, cp.c_cr, c, end)
    msgs = []
    if second is not None:
        msgs.append(f"another neutral gain c = {second:.6g} lies between c_cr and c: a second mode could "
                    "take over (the describing function follows one)")
    tip = scale * abs(wf.f[-1])
    if tip > SMALL_DEFLECTION:
        msgs.append(f"tip amplitude {tip:.3g} L: beyond the small deflections of the linear beam model "
                    f"(> {SMALL_DEFLECTION:g} L), the cycle's size and thrust are an extrapolation")
    if tc.truncation_sensitive:
        msgs.append("truncation-sensitive point: c_cr changes with two more branches, so the beam has modes "
                    "the describing function's branches leave out")
    return LimitCycle(**base, c=float(c), omega=cp.omega_cr, exists=True, amplitude_sensed=float(X),
                      tip_amplitude=float(tip), thrust_te=float(scale ** 2 * wf.thrust_te),
                      power_te=float(scale ** 2 * wf.power_te), eta_te=wf.eta_te, second_mode=second,
                      success=True, message="; ".join(msgs))
