"""Limit cycles of the saturated feedback law by harmonic balance (docs/model.md section 9).

The beam is linear and only its command h = S sat(c s / S) saturates. A periodic sensed signal
s(tau) = sum_k Re(S_k e^{i k Omega tau}) over the odd harmonics k = 1, 3, ..., K (sat is odd, so
a cycle symmetric under half a period has no even ones) gives a command with harmonics H_k, and
the beam answers each with its exact linear response: S_k = H_k / c(k Omega), c(w) = D_a / D_b
the gain that makes the real frequency w an eigenvalue (the neutral method's). The balance
solves these K/2 + 1/2 complex equations for the S_k (the fundamental's phase fixed, S_1 real)
and Omega, with H_k the harmonics of sat(c s / S) sampled on a period (FFT), by scipy's hybr
from the describing function's cycle.

K = 1 is the first-harmonic describing function: with s = X cos(Omega tau) the command's first
harmonic is c N(|c| X / S) X cos(Omega tau),

    N(a) = 1                                                  (a <= 1)
    N(a) = (2 / pi) (arcsin(1 / a) + sqrt(1 - 1 / a^2) / a)   (a > 1),

decreasing from 1 to 0, and the cycle is neutral where c N = c_cr: at the critical frequency
Omega_cr with the onset waveform, X = a S / |c| where N(a) = c_cr / c. It exists for
|c| > |c_cr| (same sign) at a flutter point. The higher harmonics of the nearly square command
pass through the beam more than that assumes: against the simulation at c = 2 c_cr its sensed
amplitude is 5-14 % too small and its frequency up to 10 % off, where the default K = 25 is
within 0.4 % and 1.3 % (tests/test_limit_cycle.py). The cycle scales with S: amplitudes as S,
thrust and power as S^2.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, root

from . import codec
from . import _engine, _kernel
from ._waveform import _metrics
from ._laws import (BETA_REF, Mechanism, check_beta, check_branches, check_end, check_gain, check_gamma, check_law,
                    check_u_e, end_fields)
from ._simulate import _check_limit
from ._truncation import truncation_check

__all__ = ["LimitCycle", "limit_cycle", "describing_function", "SMALL_DEFLECTION"]

SMALL_DEFLECTION = 0.1  #: tip amplitude (in L) above which the message warns: the linear beam needs |v| << 1
HARMONICS = 25  #: default highest harmonic of the harmonic balance (odd; 1: the describing function)
HARMONICS_MAX = 63  #: highest harmonic allowed
SAMPLES = 2048  #: points of one period on which the saturated command is sampled (its harmonics by FFT)
BALANCE_TOL = 1e-10  #: largest residual of a converged balance, relative to the fundamental |c X / S|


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


def check_harmonics(harmonics) -> int:
    """The highest harmonic of the balance: an odd integer in 1..HARMONICS_MAX, else ValueError."""
    if isinstance(harmonics, (bool, np.bool_)) or not isinstance(harmonics, (int, np.integer)) \
            or not 1 <= harmonics <= HARMONICS_MAX or harmonics % 2 == 0:
        raise ValueError(f"harmonics must be an odd integer in 1..{HARMONICS_MAX} (1: the first-harmonic "
                         f"describing function), got {harmonics!r}")
    return int(harmonics)


def _inverse(target: float) -> float:
    """a > 1 with N(a) = target, 0 < target < 1 (N(a) ~ 4 / (pi a) for large a)."""
    hi = 2.0 * (4 / (math.pi * target)) + 2.0
    return brentq(lambda a: describing_function(a) - target, 1.0, hi, xtol=1e-14, rtol=1e-14)


@codec.record({"actuation": "s", "sensing": "s", "sign": "s",
               **codec.each("f", "gamma", "u_e", "beta", "c", "mu", "j", "phi"), "limit": "x", "harmonics": "i",
               "c_cr": "f?", "omega": "f?",
               "exists": "b", **codec.each("f?", "amplitude_sensed", "tip_amplitude", "thrust_te", "power_te",
                                           "eta_te", "second_mode"),
               "truncation_sensitive": "b?", "success": "b", "message": "s"})
@dataclass(frozen=True)
class LimitCycle:
    """The limit cycle of a saturated feedback law (docs/model.md section 9).

    The numbers come from the harmonic balance over the odd harmonics 1..`harmonics` with the
    beam's exact linear response (`harmonics` = 1: the first-harmonic describing function).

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
    harmonics : int
        Highest (odd) harmonic of the balance, 1..63; 1 is the describing function.
    mu, j, phi : float
        End body at u = 1 (docs/model.md section 8); 0, 0, 0 is the study's free end.
    c_cr : float or None
        Critical gain of the point (with the end body); None where the point has none.
    omega : float or None
        The cycle's (fundamental) frequency Omega (Omega_cr for the describing function; below
        c_cr the point's Omega_cr); None without a cycle or critical frequency.
    exists : bool
        A limit cycle is predicted (flutter, ``|c| > |c_cr|``, same sign) and computed; otherwise
        every amplitude below is None and `message` says why (e.g. below c_cr a disturbance
        decays, or the balance did not converge: then `success` is False).
    amplitude_sensed : float or None
        The sensed signal's peak max ``|s(tau)|`` over a period (curvature, slope or
        displacement at gamma): the quantity `Simulation.amplitude_sensed` measures (its
        extrema). For the describing function ``X = a S / |c|`` with c N(a) = c_cr.
    tip_amplitude : float or None
        The tip's peak max ``|v(1, tau)|`` over a period (all harmonics summed), in units of L.
    thrust_te, power_te : float or None
        Trailing-edge thrust and power, means over a period: the sum over the harmonics of each
        harmonic's (`Waveform.thrust_te`, `power_te` of its shape and amplitude; products of
        different harmonics average to zero); units m_e L^2 / T^2 and m_e L^3 / T^3.
    eta_te : float or None
        thrust_te U / power_te, U = u_e / sqrt(beta) (`Waveform.eta_te`); independent of S.
    second_mode : float or None
        The nearest other neutral gain between c_cr and c (None if none): a second mode could
        take over.
    truncation_sensitive : bool or None
        c_cr changes with two more branches (`truncation_check`): a simulation resolves modes
        the describing function's branches leave out.
    success : bool
        False when the critical point failed or the harmonic balance did not converge
        (`message` says why).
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
    harmonics: int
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
                end=None, harmonics: int = HARMONICS) -> LimitCycle:
    """Compute the limit cycle of a saturated feedback law by harmonic balance.

    The cycle of `mech` at (gamma, u_e) with the command h = S sat(c s / S), S = `limit`: the
    odd harmonics 1..`harmonics` of the sensed signal and the frequency Omega where the beam's
    linear response to the saturated command's harmonics gives the signal back (docs/model.md
    section 9). With ``harmonics=1`` it is the first-harmonic describing function: the sensed
    amplitude X where ``c N(|c| X / S) = c_cr``, at the critical frequency with the onset
    waveform.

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
    harmonics : int, optional
        Highest harmonic K of the balance, odd, 1..63 (default 25: the sensed amplitude moves by
        < 0.1 % from K to K + 4 at the points of tests/test_limit_cycle.py). 1 is the
        first-harmonic describing function.

    Returns
    -------
    LimitCycle
        The predicted cycle (``exists``), or why there is none (``message``; ``success``
        False where the balance did not converge).

    Raises
    ------
    ValueError
        A parameter out of range, limit not finite, both or neither of c and c_ratio, c of
        the other sign, or harmonics not an odd integer in 1..63.
    TypeError
        If `mech` is not a `Mechanism` or `end` not an `EndBody`.

    Examples
    --------
    >>> import solver
    >>> lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0)
    >>> lc.exists, lc.harmonics, round(lc.omega, 4)  # harmonic balance, harmonics 1..25
    (True, 25, 3.5342)
    >>> round(solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0, harmonics=1).omega, 4)
    3.9293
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
    harmonics = check_harmonics(harmonics)
    method = "describing function" if harmonics == 1 else "harmonic balance"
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
                beta=beta, limit=limit, harmonics=harmonics, c_cr=cp.c_cr, truncation_sensitive=tc.truncation_sensitive,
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
    second = _second_mode(mech, gamma, u_e, beta, branches, cp.c_cr, c, end)
    msgs = []
    if second is not None:
        msgs.append(f"another neutral gain c = {second:.6g} lies between c_cr and c: a second mode could "
                    f"take over (the {method} follows one)")
    if tc.truncation_sensitive:
        msgs.append(f"truncation-sensitive point: c_cr changes with two more branches, so the beam has modes "
                    f"the {method}'s branches leave out")
    cyc = _balance(mech.law, gamma, u_e, beta, c, cp.c_cr, cp.omega_cr, limit, harmonics, end)
    if not cyc["success"]:  # the notes say why it may fail (measured: only at such points)
        return LimitCycle(**base, c=float(c), omega=None, **{**none, "second_mode": second}, success=False,
                          message="; ".join([cyc["message"]] + msgs))
    if cyc["tip_amplitude"] > SMALL_DEFLECTION:
        msgs.append(f"tip amplitude {cyc['tip_amplitude']:.3g} L: beyond the small deflections of the linear "
                    f"beam model (> {SMALL_DEFLECTION:g} L), the cycle's size and thrust are an extrapolation")
    return LimitCycle(**base, c=float(c), exists=True, second_mode=second, success=True, message="; ".join(msgs),
                      **{k: cyc[k] for k in ("omega", "amplitude_sensed", "tip_amplitude", "thrust_te", "power_te",
                                             "eta_te")})


def _response(rw: _kernel.Rows, gamma: float, w: np.ndarray):
    """The beam's steady response to the command h = e^{i w tau} at real frequencies w > 0: the
    sensed signal s = D_b / D_a = 1 / c(w) (c(w) the gain that makes w an eigenvalue, the
    neutral method's), the tip's v(1) and v'(1), each per unit command, arrays like w.

    The response is the mode f(u) = sum_n W_n e^{z_n u} that meets the three homogeneous
    conditions (W_n the row-4 cofactors of Z, `_kernel.weights_many`): f^(p)(0) = D_a and
    f^(q)(gamma) = D_b, so a unit command is f / D_a.
    """
    w = np.asarray(w, dtype=complex)
    z = _kernel.roots_many(w, rw)
    da, db, _ = _kernel.dets_from_roots(z, w, np.array([float(gamma)]), rw)
    ez, _ = _kernel.weights_many(z, w, rw)
    ez = ez * np.exp(z)  # W_n e^{z_n}: bounded, W_n carries the column scale exp(-max(Re z_n, 0))
    return db / da, ez.sum(axis=1) / da, (z * ez).sum(axis=1) / da


def _signal(coef: np.ndarray, k: np.ndarray) -> np.ndarray:
    """sum_k Re(coef_k e^{i k theta}) on the SAMPLES points theta = 2 pi n / SAMPLES of a period."""
    spec = np.zeros(SAMPLES // 2 + 1, dtype=complex)
    spec[k] = coef * (SAMPLES / 2)
    return np.fft.irfft(spec, SAMPLES)


def _harmonics_of_sat(y: np.ndarray, k: np.ndarray) -> np.ndarray:
    """The harmonics k of sat(y) (y on the SAMPLES points), as coefficients of e^{i k theta}."""
    return np.fft.rfft(np.clip(y, -1.0, 1.0))[k] * (2.0 / SAMPLES)


def _peak(coef: np.ndarray, k: np.ndarray) -> float:
    """max over a period of |sum_k Re(coef_k e^{i k theta})|: the largest sample, refined by
    Newton's method on the derivative (|coef| itself for one harmonic)."""
    if len(k) == 1:
        return float(abs(coef[0]))
    y = _signal(coef, k)
    n = int(np.argmax(np.abs(y)))
    t = t0 = 2 * math.pi * n / SAMPLES
    for _ in range(6):
        e = coef * np.exp(1j * k * t)
        d1, d2 = (1j * k * e).real.sum(), -(k * k * e).real.sum()
        if d2 == 0 or abs(t - t0) > 2 * math.pi / SAMPLES:
            break
        t -= d1 / d2
    best = abs(float((coef * np.exp(1j * k * t)).real.sum()))
    return float(max(best, abs(y[n])) if abs(t - t0) <= 2 * math.pi / SAMPLES else abs(y[n]))


def _balance(law, gamma: float, u_e: float, beta: float, c: float, c_cr: float, omega_cr: float, limit: float,
             harmonics: int, end) -> dict:
    """The cycle's frequency, amplitudes and metrics by harmonic balance over the odd harmonics
    1..`harmonics` (1: the describing function's closed form), or success False and a message.

    In y = c s / S, with the sensed signal's harmonics Y_k (factor e^{i k Omega tau}, Y_1 real)
    and the saturated command's P_k (the harmonics of sat(y), by FFT), the beam asks
    Y_k = c P_k / c(k Omega) for every k; unknowns Y_1, Y_3, ..., Omega (scipy's hybr, from the
    describing function's a and Omega_cr).
    """
    rw = _kernel.rows_for(law.p, law.q, u_e, beta, end)
    k = np.arange(1, harmonics + 1, 2)
    a = _inverse(c_cr / c)
    if harmonics == 1:  # the describing function: Y_1 = a, P_1 = N(a) a = a c_cr / c at Omega_cr
        omega, Y, P = omega_cr, np.array([a + 0j]), np.array([a * c_cr / c + 0j])
    else:
        def unpack(x):
            return np.r_[x[0], x[1:-1:2] + 1j * x[2:-1:2]], x[-1] * omega_cr

        def residual(x):
            Y, om = unpack(x)
            r = Y - c * _response(rw, gamma, k * om)[0] * _harmonics_of_sat(_signal(Y, k), k)
            return np.r_[r.real[0], r.imag[0], np.column_stack([r.real[1:], r.imag[1:]]).ravel()]

        sol = root(residual, np.r_[a, np.zeros(2 * len(k) - 2), 1.0], method="hybr", options={"xtol": 1e-12})
        Y, omega = unpack(sol.x)
        size = float(np.abs(residual(sol.x)).max()) / a if np.all(np.isfinite(sol.x)) else math.inf
        if not (sol.success and size <= BALANCE_TOL and math.isfinite(omega) and omega > 0):
            why = " ".join(str(sol.message).split())  # one line
            return {"success": False,
                    "message": f"the harmonic balance with harmonics 1..{harmonics} did not converge from the "
                               f"describing function's cycle ({why}; residual {size:.2e} > {BALANCE_TOL:g} of "
                               "|c X / S|): no cycle computed (harmonics=1 gives the describing function's)"}
        P = _harmonics_of_sat(_signal(Y, k), k)
    h = limit * P  # the command's harmonics (v''(0) moment, v'(0) angle)
    _, tip, slope = _response(rw, gamma, k * omega)
    f, df, zero = (np.column_stack([np.zeros(len(k)), h * x]) for x in (tip, slope, np.zeros(len(k))))
    m = _metrics(k * omega, u_e, beta, f, df, zero.real, zero.real, end)
    thrust, power = float(m["thrust_te"].sum()), float(m["power_te"].sum())
    return {"success": True, "omega": float(omega), "amplitude_sensed": _peak(Y, k) * limit / abs(c),
            "tip_amplitude": _peak(h * tip, k), "thrust_te": thrust, "power_te": power,
            "eta_te": thrust * u_e / math.sqrt(beta) / power if power != 0 else None}
