"""Waveform at an eigenpair and its propulsive metrics (docs/model.md sections 5 and 6)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _kernel, codec
from ._det import char_roots
from ._laws import (BETA_REF, Law, check_beta, check_count, check_end, check_gain, check_gamma, check_law,
                    check_u_e, end_fields)

__all__ = ["Waveform", "waveform_at", "onset_metrics"]


@codec.record({"omega": "z", **codec.each("f", "c", "u_e", "beta"), **codec.each("Z", "f", "df", "d2f"),
               **codec.each("F", "u", "phase", "dphase"), **codec.each("f", "k_bar", "psf"), "wave_speed": "f?",
               **codec.each("f", "thrust", "power"), "eta": "f?", "eta_star": "f?", "positive_thrust": "b",
               **codec.each("f", "thrust_te", "power_te"), "eta_te": "f?", "residual": "f",
               **codec.each("f", "actuator_power", "energy_residual"), "message": "s", **codec.each("f", "mu", "j", "phi")})
@dataclass(frozen=True)
class Waveform:
    """Mode shape f(u) of an eigenpair (omega, c) and its propulsion metrics.

    f is normalised to max ``|f|`` = 1 with f(1) real > 0; the displacement is
    v(u, tau) = Re(f(u) e^{i omega tau}) (docs/model.md sections 5 and 6). With U = u_e/sqrt(beta)
    the relative fluid speed, the study's efficiency eta = thrust U / power counts the joint's
    thrust term U^2 ``|f'(0)|^2`` / 4 without a power term and can exceed 1; the trailing-edge
    quantities use the free end only, and eta_te <= 1 wherever thrust_te > 0, since
    power_te - thrust_te U = (U/4) ``|w + U f'(1)|^2`` >= 0 with w = i Omega f(1).

    Attributes
    ----------
    omega : complex
        The eigenfrequency (real at a critical point: Omega_cr).
    c : float
        The gain.
    u_e : float
        Non-dimensional flow speed.
    beta : float
        Mass fraction m_e/(m_e + m_b).
    u : numpy.ndarray
        Positions x/L along the beam, 0 (joint) to 1 (free end), float, shape (points,).
    f, df, d2f : numpy.ndarray
        The mode shape and its first two derivatives in u, complex, shape (points,).
    phase : numpy.ndarray
        phi(u) = arg f(u), continuous, phi(0) = arg f'(0) (rad).
    dphase : numpy.ndarray
        dphi/du = Im(f'/f), exact (rad per unit length).
    k_bar : float
        Average wavenumber phi(0) - phi(1) (rad).
    psf : float
        Phase smoothness factor min ``|dphi/du|`` / max ``|dphi/du|``, in [0, 1].
    wave_speed : float or None
        Omega / k_bar (non-dimensional); None where k_bar = 0.
    thrust, power : float
        Mean thrust F and power P per unit amplitude^2 (slender-body theory).
    eta : float or None
        The study's Froude efficiency F U / P; None where P = 0.
    eta_star : float or None
        Single-wave estimate 1 - (1 - U/(Omega/k_bar))/2; None unless wave_speed > U.
    positive_thrust : bool
        thrust > 0.
    thrust_te, power_te : float
        Trailing-edge thrust (1/4)(Omega^2 ``|f(1)|^2`` - U^2 ``|f'(1)|^2``) and power
        (U/2) Re(conj(w) (w + U f'(1))), Lighthill's formulas; with an end body they are
        multiplied by (1 - phi) (m_TE = (1 - phi) m_e). thrust, power and eta stay the study's.
    eta_te : float or None
        Trailing-edge efficiency thrust_te U / power_te (an efficiency only where thrust_te > 0;
        a ratio, unchanged by phi).
    residual : float
        Smallest over largest singular value of the scaled Z (0 at an exact eigenpair).
    actuator_power : float
        The joint's mean power -(1 / (2 beta)) Re(f''(0) conj(i Omega f'(0))).
    energy_residual : float
        ``|actuator_power - power_te|`` over the larger of the two: at a neutral point the period
        average of the power into the beam vanishes, so the two are equal (docs/model.md
        section 8).
    message : str
        Empty, or says that `energy_residual` is above ``ENERGY_TOL`` (not a neutral eigenpair).
    mu, j, phi : float
        The end body (`EndBody`); zeros are the study's free end.

    See Also
    --------
    waveform : the critical point and its waveform.
    waveform_at : the waveform of any eigenpair.

    Examples
    --------
    >>> import solver
    >>> cp, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    >>> print(f"k_bar = {wf.k_bar:.4f}, PSF = {wf.psf:.3f}, eta = {wf.eta:.2f}, eta_te = {wf.eta_te:.2f}")
    k_bar = 0.8696, PSF = 0.664, eta = 6.14, eta_te = -2.77
    >>> wf.snapshots(8).shape  # Re v at 8 phases of a period, on the points u
    (8, 1001)
    """

    omega: complex
    c: float
    u_e: float
    beta: float
    u: np.ndarray
    f: np.ndarray
    df: np.ndarray
    d2f: np.ndarray
    phase: np.ndarray
    dphase: np.ndarray
    k_bar: float
    psf: float
    wave_speed: float | None
    thrust: float
    power: float
    eta: float | None
    eta_star: float | None
    positive_thrust: bool
    thrust_te: float
    power_te: float
    eta_te: float | None
    residual: float  #: smallest singular value / largest of the scaled Z (0 at an exact eigenpair)
    actuator_power: float = 0.0
    energy_residual: float = 0.0
    message: str = ""
    mu: float = 0.0
    j: float = 0.0
    phi: float = 0.0

    def displacement(self, tau) -> np.ndarray:
        """Re v(u, tau) = Re[f(u) exp(i omega tau)], shape (len(tau), len(u))."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        return (self.f[None, :] * np.exp(1j * self.omega * tau[:, None])).real

    def snapshots(self, count: int = 8) -> np.ndarray:
        """Re v at tau = 2 pi k / (count Re omega), k = 0..count-1 (pi/4 steps for 8)."""
        period = 2 * np.pi / self.omega.real
        return self.displacement(np.arange(count) * period / count)


ENERGY_TOL = 1e-6  #: largest relative energy residual of a neutral eigenpair's waveform


def _shapes(law: Law, gamma, u_e: float, beta: float, omega, c, points: int, end=None):
    """Mode shapes of n eigenpairs (omega[k], c[k]; gamma scalar or per pair), vectorised.

    Returns u and arrays (n, points): f, df, d2f normalised to max|f| = 1 with
    f(1) real > 0, the continuous phase and dphi/du = Im(f'/f), and the
    residual sigma_min / sigma_max of the scaled Z.
    """
    omega = np.asarray(omega, dtype=complex)
    c = np.broadcast_to(np.asarray(c, dtype=float), omega.shape)
    g = np.broadcast_to(np.asarray(gamma, dtype=float), omega.shape)
    z = char_roots(omega, u_e, beta)  # (n, 4)
    shift = np.maximum(z.real, 0.0)
    s, e = np.exp(-shift), np.exp(z - shift)
    row4 = (z ** law.p - c[:, None] * z ** law.q * np.exp(z * g[:, None])) * s
    if end is None:
        Z = np.stack([s, z ** 2 * e, z ** 3 * e, row4], axis=1)  # (n, rows, columns)
    else:  # the end rows of docs/model.md section 8
        w = omega[:, None]
        row2 = (z ** 2 - end.j * w ** 2 * z) * e
        row3 = (z ** 3 + end.phi * u_e ** 2 * z + end.mu * w ** 2 + 1j * end.phi * np.sqrt(beta) * u_e * w) * e
        Z = np.stack([s, row2, row3, row4], axis=1)
    _, sv, vh = np.linalg.svd(Z)
    x = vh[:, -1, :].conj()
    u = np.linspace(0.0, 1.0, points)
    f, df, d2f, d3f = _kernel.shapes(z, np.ascontiguousarray(x), shift, u)  # sum_n x_n z_n^k e^(z_n u), scaled
    norm = np.abs(f).max(axis=1)
    end = np.abs(f[:, -1])
    rot = np.where(end > 0, np.conj(f[:, -1]) / np.where(end > 0, end, 1.0), 1.0)
    scale = (rot / norm)[:, None]
    f, df, d2f, d3f = f * scale, df * scale, d2f * scale, d3f * scale
    f[:, 0] = 0.0
    # phase: phi(0) = arg f'(0) (arg f''(0) if f'(0) = 0), continuous in u
    lead_is_d1 = np.abs(df[:, 0]) > 1e-9 * np.abs(df).max(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        dphase = (df / f).imag
        dphase[:, 0] = np.where(lead_is_d1, (d2f[:, 0] / (2 * df[:, 0])).imag,
                                (d3f[:, 0] / (3 * d2f[:, 0])).imag)
    raw = np.angle(f)
    raw[:, 0] = np.angle(np.where(lead_is_d1, df[:, 0], d2f[:, 0]))
    return u, f, df, d2f, np.unwrap(raw, axis=1), dphase, sv[:, -1] / sv[:, 0]


def _metrics(omega_re, u_e: float, beta: float, f, df, phase, dphase, end=None, d2f=None) -> dict:
    """Propulsion metrics of docs/model.md sections 5-6 per row (NaN where undefined); with an
    end body the trailing-edge ones with m_TE = (1 - phi) m_e (section 8); with d2f the
    actuator's mean power and the energy residual."""
    k_bar = phase[:, 0] - phase[:, -1]
    a = np.abs(dphase)
    amax = a.max(axis=1)
    psf = np.where(amax > 0, a.min(axis=1) / np.where(amax > 0, amax, 1.0), 0.0)
    U = u_e / np.sqrt(beta)
    # [.]_0^1 of docs/model.md section 6; at u = 0 only the slope term survives (f(0) = 0)
    thrust_te = 0.25 * (omega_re ** 2 * np.abs(f[:, -1]) ** 2 - U ** 2 * np.abs(df[:, -1]) ** 2)
    thrust = thrust_te + 0.25 * U ** 2 * np.abs(df[:, 0]) ** 2
    w_dot = 1j * omega_re * f[:, -1]
    power_te = 0.5 * U * (np.conj(w_dot) * (w_dot + U * df[:, -1])).real
    power = power_te  # the joint's power term vanishes: the lateral velocity there is 0
    if end is not None:  # Lighthill's formulas with m_TE = (1 - phi) m_e
        thrust_te = (1.0 - end.phi) * thrust_te
        power_te = (1.0 - end.phi) * power_te
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(power != 0, thrust * U / power, np.nan)
        eta_te = np.where(power_te != 0, thrust_te * U / power_te, np.nan)
        wave_speed = np.where(k_bar != 0, omega_re / k_bar, np.nan)
        eta_star = np.where(wave_speed > U, 1 - 0.5 * (1 - U / wave_speed), np.nan)
    out = {"k_bar": k_bar, "psf": psf, "thrust": thrust, "power": power, "eta": eta,
           "wave_speed": wave_speed, "eta_star": eta_star, "positive_thrust": thrust > 0,
           "thrust_te": thrust_te, "power_te": power_te, "eta_te": eta_te}
    if d2f is not None:  # the joint: moment -f''(0) / beta (in these units) times the rate i Omega f'(0)
        act = -(0.5 / beta) * (d2f[:, 0] * np.conj(1j * omega_re * df[:, 0])).real
        big = np.maximum(np.maximum(np.abs(act), np.abs(power)), 1e-300)
        out["actuator_power"] = act
        out["energy_residual"] = np.abs(act - power_te) / big
    return out


OMEGA_RANGE = (1e-9, 1e5)  #: smallest Re(omega), largest |omega| of a waveform (beyond: Z under/overflows)


def _opt(v) -> float | None:
    return float(v) if np.isfinite(v) else None


def waveform_at(law: Law, gamma: float, u_e: float, omega: complex, c: float,
                beta: float = BETA_REF, points: int = 1001, end=None) -> Waveform:
    """Compute the waveform and propulsion metrics of an eigenpair (omega, c) of a law.

    The null vector of Z at (omega, c) gives the mode shape; the metrics follow by the formulas of
    docs/model.md sections 5-6 (see `Waveform`).

    Parameters
    ----------
    law : Law
        The feedback law.
    gamma : float
        Sensor position x_hat/L, in (0, 1].
    u_e : float
        Non-dimensional flow speed, 0 or in [1e-6, 40].
    omega : complex
        Eigenfrequency, Re(omega) >= 0 (a travelling wave), bounded in size (the message gives
        the bound).
    c : float
        Gain of the eigenpair, ``|c| <= 1e6``.
    beta : float, optional
        Mass fraction m_e/(m_e + m_b), in [1e-6, 1); default 0.9822.
    points : int, optional
        Points along the beam, 2..100001; default 1001.
    end : EndBody, optional
        The body at the free end (docs/model.md section 8): its rows in Z, m_TE = (1 - phi) m_e
        in the trailing-edge metrics.  None (default) is the study's free end.

    Returns
    -------
    Waveform
        The mode shape and its metrics; ``residual`` says how close (omega, c) is to an eigenpair.

    Raises
    ------
    ValueError
        If a parameter is outside its range (the message names it).
    TypeError
        If `law` is not a `Law`.

    Examples
    --------
    >>> import solver
    >>> cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> wf = solver.waveform_at(solver.CASES[3].law, 0.85, 5.0, complex(cp.omega_cr), cp.c_cr, points=201)
    >>> print(f"k_bar = {wf.k_bar:.4f}, {len(wf.u)} points, residual < 1e-8: {wf.residual < 1e-8}")
    k_bar = 0.8696, 201 points, residual < 1e-8: True
    """
    check_law(law)
    end = check_end(end)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    c = check_gain(c)
    points = check_count(points, "points", 2, 100001)
    lo, hi = OMEGA_RANGE
    if isinstance(omega, (bool, np.bool_)) or not isinstance(omega, (int, float, complex, np.number)):
        raise ValueError(f"omega must be a number, got {omega!r}")
    omega = complex(omega)
    if not np.isfinite(omega) or not omega.real >= lo or not abs(omega) <= hi:
        raise ValueError(f"omega must have Re(omega) >= {lo:g} (a travelling wave) and |omega| <= {hi:g}, "
                         f"got {omega!r}")
    u, f, df, d2f, phase, dphase, residual = _shapes(law, gamma, u_e, beta, [omega], [c], points, end)
    m = _metrics(np.array([omega.real]), u_e, beta, f, df, phase, dphase, end, d2f)
    bad = not m["energy_residual"][0] <= ENERGY_TOL
    msg = (f"the energy balance fails: actuator power {m['actuator_power'][0]:.6g} against trailing-edge "
           f"power {m['power_te'][0]:.6g} (relative residual {m['energy_residual'][0]:.2e} > {ENERGY_TOL:g}): "
           "not a neutral eigenpair" if bad else "")
    return Waveform(omega, c, u_e, beta, u, f[0], df[0], d2f[0], phase[0], dphase[0],
                    float(m["k_bar"][0]), float(m["psf"][0]), _opt(m["wave_speed"][0]),
                    float(m["thrust"][0]), float(m["power"][0]), _opt(m["eta"][0]),
                    _opt(m["eta_star"][0]), bool(m["positive_thrust"][0]),
                    float(m["thrust_te"][0]), float(m["power_te"][0]), _opt(m["eta_te"][0]),
                    float(residual[0]), float(m["actuator_power"][0]), float(m["energy_residual"][0]), msg,
                    **end_fields(end))


def onset_metrics(law: Law, gamma, u_e: float, beta: float, omega, c, points: int = 401, end=None) -> dict:
    """eta, k_bar, psf, wave_speed, eta_star, thrust_te, power_te, eta_te, positive_thrust
    for arrays of flutter points."""
    keys = ("eta", "k_bar", "psf", "wave_speed", "eta_star", "thrust_te", "power_te", "eta_te")
    n = len(omega)
    if n == 0:
        return {**{k: np.full(0, np.nan) for k in keys}, "positive_thrust": np.zeros(0, bool)}
    _, f, df, _, phase, dphase, _ = _shapes(law, gamma, u_e, beta, omega, c, points, end)
    m = _metrics(np.asarray(omega, dtype=float), u_e, beta, f, df, phase, dphase, end)
    return {k: m[k] for k in keys + ("positive_thrust",)}
