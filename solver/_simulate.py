"""Time-domain simulation of the beam with a saturated feedback law (docs/model.md section 9).

The linear beam of docs/model.md sections 1-2,

    v'''' + u_e^2 v'' + 2 sqrt(beta) u_e v'_t + v_tt = 0,   v(0) = 0,

with the free-end rows of an end body (mu, j, phi; all 0: the study's free end v''(1) = v'''(1) = 0)

    v''(1) = -j v'_tt(1),   v'''(1) = mu v_tt(1) - phi (u_e^2 v'(1) + sqrt(beta) u_e v_t(1)),

and the actuator driven through a saturation of level S (`limit`; S = inf is the linear law):

    moment: v''(0) = h,   angle: v'(0) = h,   h = S sat(c s / S),   s = v^(q)(gamma).

Space: a Galerkin method on v = a_0 u + sum_k a_k J^2 P_k (P_k the Legendre polynomials
orthonormal on [0, 1], J^2 the double integral from u = 0), so v(0) = 0 holds exactly, the
bending stiffness is the identity on the a_k and v'(0) = a_0. A moment enters as the natural
boundary term h w'(0) of the weak form; an angle is the constraint a_0 = h (its row, the test
function u, is left out, so the joint's moment needs no multiplier). The free-end conditions
are natural; the end body adds its mass, inertia and force terms at u = 1 (the seam: `_matrices`).
Gauss-Legendre quadrature is exact for every product, so the discrete energy balance holds:
d/dt E = (actuator power) - (1 - phi) beta U v_t (v_t + U v')(1), U = u_e / sqrt(beta).

Time: the command is piecewise linear in the state, so each regime (linear |c s| < S, or
saturated at +S or -S) is a linear system q'' = ...; it is integrated by scipy's Radau
(implicit, L-stable, its Jacobian the regime's constant matrix) and ended at the crossing of
|c s| = S (an event), where the next regime starts. For angle actuation h' jumps at a
switch, so does the velocity (the joint's impulsive moment keeps the momentum of the free
coordinates).
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
from numpy.polynomial import legendre
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from . import codec
from ._interrupt import Interrupted
from ._laws import BETA_REF, Law, _real, check_beta, check_count, check_gain, check_gamma, check_law, check_u_e

__all__ = ["Simulation", "SimulationInterrupted", "simulate", "MAX_SAMPLES", "DEFAULT_DEGREE"]

DEFAULT_DEGREE = 16  #: polynomial degree N of the Galerkin basis (N basis functions)
MAX_SAMPLES = 200_000  #: most stored time samples (t_end / sample step), a memory bound
SETTLE_TOL = 1e-3  #: settled: the last four sensed extrema within this relative spread
RESOLVED_TOL = 1e-4  #: resolved: the least stable eigenvalue moves by less (relative) with the degree raised by 8


def _basis(N: int, u, order: int) -> np.ndarray:
    """d^order/du^order of [u, J^2 P_0, ..., J^2 P_{N-2}] at the points u: (len(u), N)."""
    x = 2.0 * np.atleast_1d(np.asarray(u, dtype=float)) - 1.0
    out = np.zeros((x.size, N))
    out[:, 0] = (x + 1.0) / 2.0 if order == 0 else (1.0 if order == 1 else 0.0)
    for k in range(N - 1):
        c = np.zeros(k + 1)
        c[k] = math.sqrt(2 * k + 1)  # orthonormal on [0, 1]
        c2 = legendre.legint(c, m=2, lbnd=-1, scl=0.5)  # J^2: twice from u = 0 (x = -1)
        out[:, k + 1] = legendre.legval(x, legendre.legder(c2, order, scl=2.0) if order else c2)
    return out


def _matrices(N: int, u_e: float, beta: float, mu: float, j: float, phi: float):
    """Full Galerkin mass, damping and stiffness (N x N, test function rows) of the beam, and
    the bending stiffness alone.

    The seam of the end body: its rows are the terms at u = 1 of the weak form,
    [v''' w - v'' w'](1) with v''(1) = -j v'_tt(1), v'''(1) = mu v_tt(1) - phi (u_e^2 v'(1)
    + sqrt(beta) u_e v_t(1)); (0, 0, 0) is the study's free end.
    """
    xg, wg = legendre.leggauss(N + 4)
    ug, wg = (xg + 1.0) / 2.0, wg / 2.0
    b0, b1, b2 = (_basis(N, ug, k) for k in range(3))
    gram = lambda a, b: a.T @ (wg[:, None] * b)
    bending = gram(b2, b2)
    M = gram(b0, b0)
    C = 2.0 * math.sqrt(beta) * u_e * gram(b0, b1)
    K = bending + u_e ** 2 * gram(b0, b2)
    e1, d1 = _basis(N, [1.0], 0)[0], _basis(N, [1.0], 1)[0]
    M = M + mu * np.outer(e1, e1) + j * np.outer(d1, d1)
    C = C - phi * math.sqrt(beta) * u_e * np.outer(e1, e1)
    K = K - phi * u_e ** 2 * np.outer(e1, d1)
    return M, C, K, bending


class _Regime:
    """One regime of the command (0: linear, +1 / -1: saturated at +S / -S) as a linear system.

    State x = [q, q_t] (the free coefficients); full coefficients a = Aq q + a0; command
    h = hk . q + h0; sensed s = sq . q + s0; x' = A x + b; M the momentum's mass (M q_t).
    """

    def __init__(self, beam: "_Beam", r: int):
        M, C, K, g = beam.M, beam.C, beam.K, beam.g
        N, S, c = len(g), beam.limit, beam.c
        h0 = r * S if r else 0.0
        if beam.law.actuation == "moment":  # M a'' + C a' + K a = -h e0, h = c g . a
            hk = c * g if r == 0 else np.zeros(N)
            Aq, a0 = np.eye(N), np.zeros(N)
            Mr, Cr, Kr = M, C, K + np.outer(beam.root, hk)
            f = -h0 * beam.root
        else:  # a = [h, q]; rows of the test functions J^2 P_k only
            gr, g0 = g[1:], g[0]
            hk = c * gr / (1.0 - c * g0) if r == 0 else np.zeros(N - 1)
            Aq = np.vstack([hk, np.eye(N - 1)])
            a0 = np.r_[h0, np.zeros(N - 1)]
            Mr, Cr, Kr = (X[1:, 1:] + np.outer(X[1:, 0], hk) for X in (M, C, K))
            f = -h0 * K[1:, 0]
        m = Mr.shape[0]
        sol = np.linalg.solve(Mr, np.hstack([Kr, Cr, f[:, None]]))
        Mi_K, Mi_C, Mi_f = sol[:, :m], sol[:, m:2 * m], sol[:, 2 * m]
        self.r, self.m, self.M, self.hk, self.h0, self.Aq, self.a0 = r, m, Mr, hk, h0, Aq, a0
        self.A = np.block([[np.zeros((m, m)), np.eye(m)], [-Mi_K, -Mi_C]])
        self.b = np.r_[np.zeros(m), Mi_f]
        self.sq, self.s0 = g @ Aq, float(g @ a0)

    def coefficients(self, x: np.ndarray):
        """Full coefficients a and their rates a_t of states x (columns)."""
        m = self.m
        return self.Aq @ x[:m] + self.a0[:, None], self.Aq @ x[m:]


class _Beam:
    """The discretised beam of one simulation: matrices, sensing row, the three regimes."""

    def __init__(self, law, gamma, u_e, beta, c, limit, mu, j, phi, N):
        self.law, self.c, self.limit, self.u_e, self.beta, self.phi = law, c, limit, u_e, beta, phi
        M, C, K, bending = _matrices(N, u_e, beta, mu, j, phi)
        # a well-conditioned basis of the free coordinates (all, or all but the angle's lift u):
        # the modes of the bending stiffness, mass-orthonormal; the lift stays coordinate 0
        free = slice(0, N) if law.actuation == "moment" else slice(1, N)
        self.N, self.T = N, np.eye(N)
        self.T[free, free] = sla.eigh(bending[free, free], M[free, free])[1]
        self.M, self.C, self.K = (self.T.T @ X @ self.T for X in (M, C, K))
        self.g = self.basis([gamma], law.q)[0]
        self.root = self.basis([0.0], 1)[0]  # w'(0) of the test functions: v'(0) = root . a
        self.loop = c * self.g[0] if law.actuation == "angle" else 0.0  # c ds/dh: the algebraic loop
        self.regimes = {0: _Regime(self, 0)}
        if math.isfinite(limit):
            self.regimes.update({r: _Regime(self, r) for r in (1, -1)})
        self.tip = self.basis([1.0], 0)[0], self.basis([1.0], 1)[0]

    def basis(self, u, order: int) -> np.ndarray:
        """d^order/du^order of the basis functions at the points u: (len(u), N)."""
        return _basis(self.N, u, order) @ self.T

    def regime_of(self, x) -> int:
        """The regime whose command is consistent with state x (unique while c ds/dh < 1)."""
        if not math.isfinite(self.limit):
            return 0
        lin = self.regimes[0]
        y = self.c * (lin.sq @ x[:lin.m] + lin.s0) / self.limit
        return 0 if abs(y) <= 1.0 else (1 if y > 0 else -1)

    def least_stable(self):
        """Eigenvalue omega (factor e^{i omega t}) and eigenvector of the linear law with the
        smallest Im omega (the most growing); of a complex pair the one with Re omega >= 0."""
        lam, vec = np.linalg.eig(self.regimes[0].A)
        omega = -1j * lam
        order = np.lexsort((-omega.real, np.round(omega.imag, 10)))
        k = order[0]
        return complex(omega[k]), vec[:, k]


@codec.record({"actuation": "s", "sensing": "s", **codec.each("f", "gamma", "u_e", "beta", "c", "mu", "j", "phi"), "limit": "x",
               "degree": "i", "t_end": "f", **codec.each("F", "time", "u", "displacement", "command", "sensed"),
               **codec.each("f?", "growth_rate", "frequency", "amplitude_sensed", "tip_amplitude"),
               "settled": "b", "power_actuator": "f?", "power_te": "f?", "omega_discrete": "z",
               "resolved": "b", "switches": "i", "success": "b", "message": "s"})
@dataclass(frozen=True)
class Simulation:
    """A time-domain simulation of the beam with a saturated feedback law (docs/model.md section 9).

    The growth rate and frequency are fitted to the extrema of s after the transient
    (tau >= fit_from * t_end): ``log|s|`` linear in tau (slope sigma), extrema pi / Omega apart; for a
    single mode Re[A e^{i omega tau}] they are -Im omega and Re omega exactly.

    Attributes
    ----------
    actuation, sensing : str
        The law (moment or angle; curvature, slope or displacement).
    gamma : float
        Sensor position gamma in (0, 1].
    u_e : float
        Flow speed u_e, 0 or in [1e-6, 40].
    beta : float
        Mass fraction beta in [1e-6, 1).
    c : float
        Feedback gain c (signed).
    limit : float
        Saturation level S > 0 of the command (math.inf: the linear law).
    mu, j, phi : float
        End body at u = 1 (docs/model.md section 8); 0, 0, 0 is the study's free end.
    degree : int
        Galerkin basis size N.
    t_end : float
        Simulated time tau.
    time : numpy.ndarray
        Sample times tau, shape (nt,).
    u : numpy.ndarray
        Stored points along the beam, shape (nu,).
    displacement : numpy.ndarray
        v(u, tau) in units of L, shape (nt, nu).
    command : numpy.ndarray
        The command h, shape (nt,): v''(0) for moment, v'(0) for angle actuation.
    sensed : numpy.ndarray
        The sensed signal s = v^(q)(gamma), shape (nt,).
    growth_rate : float or None
        Fitted growth rate sigma (negative when the motion decays); None without a fit.
    frequency : float or None
        Fitted frequency Omega; None without a fit.
    amplitude_sensed : float or None
        Mean ``|s|`` of the extrema in the last period.
    tip_amplitude : float or None
        Mean ``|v(1)|`` of the extrema in the last period (units of L).
    settled : bool
        The last four extrema of ``|s|`` agree within SETTLE_TOL (1e-3, relative); else the
        amplitudes are those at t_end (still growing or decaying).
    power_actuator : float or None
        Mean power of the joint over the last period, -v''(0) v'_t(0) / beta (for angle
        actuation with its impulses at the switches), in the units of `Waveform.power_te`
        (m_e L^3 / T^3).
    power_te : float or None
        Mean trailing-edge power (1 - phi) U v_t (v_t + U v')(1) over the last period, same
        units; equal to `power_actuator` on a settled cycle.
    omega_discrete : complex
        The least stable eigenvalue of the discretised linear law (the initial mode).
    resolved : bool
        `omega_discrete` moved by < RESOLVED_TOL (1e-4, relative) with the degree raised by 8.
    switches : int
        Regime changes of the command (entering or leaving saturation).
    success : bool
        False when the run or its fit failed, or the mode is not resolved: the numbers are
        then not to be trusted.
    message : str
        Why `success` is False; empty otherwise.

    See Also
    --------
    simulate : computes it.
    limit_cycle : the harmonic balance's prediction of the settled cycle.

    Examples
    --------
    >>> import solver
    >>> sim = solver.simulate(solver.Law("moment", "slope"), 0.85, 5.0, c=1.0, t_end=10, points=5)
    >>> sim.displacement.shape == (len(sim.time), 5), sim.growth_rate < 0  # c < c_cr: it decays
    (True, True)
    """

    actuation: str
    sensing: str
    gamma: float
    u_e: float
    beta: float
    c: float
    limit: float
    mu: float
    j: float
    phi: float
    degree: int
    t_end: float
    time: np.ndarray
    u: np.ndarray
    displacement: np.ndarray
    command: np.ndarray
    sensed: np.ndarray
    growth_rate: float | None
    frequency: float | None
    amplitude_sensed: float | None
    tip_amplitude: float | None
    settled: bool
    power_actuator: float | None
    power_te: float | None
    omega_discrete: complex
    resolved: bool
    switches: int
    success: bool
    message: str


class SimulationInterrupted(Interrupted):
    """A simulation stopped by a signal (Ctrl-C or SIGTERM) at time t of t_end; nothing is saved.

    Parameters
    ----------
    signum : int
        The signal's number (2 SIGINT, 15 SIGTERM).
    t : float
        The simulated time tau reached, >= 0.
    t_end : float
        The simulated time asked for, > 0.

    See Also
    --------
    simulate : raises it.

    Examples
    --------
    >>> import signal, solver
    >>> stop = solver.SimulationInterrupted(signal.SIGINT, 12.5, 60.0)
    >>> stop.line()
    'interrupted at tau = 12.5 of 60; nothing saved (the simulation restarts from tau = 0)'
    """

    def __init__(self, signum, t: float, t_end: float):
        super().__init__(signum)
        self.t, self.t_end = t, t_end

    def line(self) -> str:
        return f"interrupted at tau = {self.t:.4g} of {self.t_end:.4g}; nothing saved (the simulation restarts from tau = 0)"


def _check_limit(limit) -> float:
    if isinstance(limit, (bool, np.bool_)) or not isinstance(limit, (int, float, np.integer, np.floating)) \
            or math.isnan(limit) or not limit > 0:
        raise ValueError(f"limit must be a number > 0 (the saturation level S; math.inf: the linear law), "
                         f"got {limit!r}")
    return float(limit)


def _check_nonneg(name, value) -> float:
    v = _real(name, value)
    if v < 0:
        raise ValueError(f"{name} must be a finite number >= 0, got {v!r}")
    return v


def _segment_points(t0, t1, per_period, period):
    k = max(2, int(math.ceil((t1 - t0) / period * per_period)) + 1)
    return np.linspace(t0, t1, k)


def _roots(f, ts, vals):
    """Roots of f on the grid ts with values vals (sign changes, refined by brentq)."""
    out = []
    for i in np.nonzero(np.signbit(vals[1:]) != np.signbit(vals[:-1]))[0]:
        out.append(brentq(f, ts[i], ts[i + 1], xtol=1e-13 * (1 + abs(ts[i])), rtol=1e-14))
    return out


def simulate(law: Law, gamma: float, u_e: float, c: float, limit: float = math.inf,
             t_end: float | None = None, beta: float = BETA_REF, mu: float = 0.0, j: float = 0.0,
             phi: float = 0.0, degree: int = DEFAULT_DEGREE, disturbance: float = 1e-3,
             rtol: float = 1e-4, steps_per_period: int = 32, samples_per_period: int = 32,
             points: int = 41, fit_from: float = 0.5, progress=None) -> Simulation:
    """Simulate the beam with the feedback law saturated at `limit`, from its least stable mode.

    Parameters
    ----------
    law : Law
        Actuation (moment: v''(0), angle: v'(0)) and sensing (curvature, slope, displacement).
    gamma : float
        Sensor position gamma in (0, 1].
    u_e : float
        Flow speed u_e, 0 or in [1e-6, 40].
    c : float
        Feedback gain (signed), ``|c| <= 1e6``.
    limit : float
        Saturation level S > 0 of the command (math.inf: the linear law). Dimensional:
        `Dimensional.torque_limit` (moment), `Dimensional.angle_limit` (angle).
    t_end : float, optional
        Simulated time tau, > 0. Default: 20 periods of the initial mode, plus the time it
        needs to grow from `disturbance` to the limit (ln(1 / disturbance) / sigma) if it grows.
    beta : float
        Mass fraction in [1e-6, 1).
    mu, j, phi : float
        End body at u = 1 (its model: the fin section of docs/model.md): mass mu >= 0, rotary
        inertia j >= 0, end-force coefficient phi <= 1; 0, 0, 0 is the study's free end.
    degree : int
        Galerkin basis size N in 8..64 (default 16).
    disturbance : float
        Initial amplitude in (0, 1e3]: the least stable mode of the linear law with its command
        amplitude ``|c s| = disturbance * S`` (with S = inf or c = 0: ``max |v| = disturbance``).
    rtol : float
        Radau's relative tolerance in [1e-12, 1e-3] (default 1e-4; absolute: rtol times the state's
        size where the command reaches the limit, or the initial size for the linear law).
    steps_per_period : int
        Largest time step: the initial mode's period over this, 4..4096.
    samples_per_period : int
        Stored samples per period of the initial mode, 4..1024.
    points : int
        Stored points of the grid u, 2..1001.
    fit_from : float
        The fit uses the extrema after fit_from * t_end, fit_from in [0, 1).
    progress : callable, optional
        progress(tau, t_end), called as the integration advances.

    Returns
    -------
    Simulation
        The time histories, the fitted growth rate, frequency and amplitudes, the powers of the
        last period, and ``success`` / ``message`` (a failed run or fit, an unresolved mode).

    Raises
    ------
    ValueError
        A parameter out of its range, t_end beyond MAX_SAMPLES stored samples, or an angle law
        with c ds/dh >= 1 (c >= 1 slope, c >= 1/gamma displacement sensing): the command would
        then not be unique.
    SimulationInterrupted
        Ctrl-C or SIGTERM.

    Examples
    --------
    >>> import solver
    >>> sim = solver.simulate(solver.Law("moment", "slope"), 0.85, 5.0, c=4.565, limit=1.0, t_end=60)
    >>> sim.success
    True
    """
    check_law(law)
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    c, limit = check_gain(c), _check_limit(limit)
    mu, j = _check_nonneg("mu", mu), _check_nonneg("j", j)
    phi = _real("phi", phi)
    if phi > 1:
        raise ValueError(f"phi must be <= 1 (phi = 1 - m_TE / m_e, m_TE >= 0), got {phi!r}")
    degree = check_count(degree, "degree", 8, 64)
    steps_per_period = check_count(steps_per_period, "steps_per_period", 4, 4096)
    samples_per_period = check_count(samples_per_period, "samples_per_period", 4, 1024)
    points = check_count(points, "points", 2, 1001)
    disturbance = _real("disturbance", disturbance)
    if not 0 < disturbance <= 1e3:
        raise ValueError(f"disturbance must be in (0, 1000], got {disturbance!r}")
    rtol = _real("rtol", rtol)
    if not 1e-12 <= rtol <= 1e-3:
        raise ValueError(f"rtol must be in [1e-12, 1e-3], got {rtol!r}")
    fit_from = _real("fit_from", fit_from)
    if not 0 <= fit_from < 1:
        raise ValueError(f"fit_from must be in [0, 1), got {fit_from!r}")
    beam = _Beam(law, gamma, u_e, beta, c, limit, mu, j, phi, degree)
    if law.actuation == "angle" and (beam.loop >= 1.0 if math.isfinite(limit) else abs(1 - beam.loop) < 1e-12):
        raise ValueError(f"c must be below {1 / beam.g[0]:.6g} for angle actuation with {law.sensing} sensing at "
                         f"gamma = {gamma:g} (c ds/dh = {beam.loop:.4g} >= 1: the command h = S sat(c s / S) "
                         f"would not be unique), got {c!r}")
    omega, vec = beam.least_stable()
    omega_fine, _ = _Beam(law, gamma, u_e, beta, c, limit, mu, j, phi, degree + 8).least_stable()
    resolved = abs(omega_fine - omega) <= RESOLVED_TOL * max(abs(omega), 1.0)
    sigma0 = -omega.imag
    period = 2 * math.pi / max(abs(omega.real), abs(sigma0), 1e-6)
    if t_end is None:
        t_end = 20 * period
        if sigma0 > 0 and math.isfinite(limit) and disturbance < 1:
            t_end += math.log(1 / disturbance) / sigma0
    t_end = _real("t_end", t_end)
    dt_out = period / samples_per_period
    if not t_end > 0 or t_end / dt_out + 1 > MAX_SAMPLES:
        raise ValueError(f"t_end must be in (0, {MAX_SAMPLES * dt_out:.6g}] at this point (at most {MAX_SAMPLES} "
                         f"stored samples, {samples_per_period} per period {period:.4g}), got {t_end!r}")
    lin = beam.regimes[0]
    # initial state: the mode Re[vec e^{i omega t}] scaled to the disturbance, s(0) > 0
    s_mode = lin.sq @ vec[:lin.m]
    grid_u = np.linspace(0.0, 1.0, points)
    shapes = beam.basis(grid_u, 0)
    if math.isfinite(limit) and c != 0 and abs(s_mode) > 0:
        scale = disturbance * limit / (abs(c) * abs(s_mode))
    else:
        scale = disturbance / np.abs(shapes @ (lin.Aq @ vec[:lin.m])).max()
    rot = np.conj(s_mode) / abs(s_mode) if abs(s_mode) > 0 else 1.0
    x = (vec * rot * scale).real
    # absolute tolerance: rtol times the state's size where the command reaches the limit (the
    # initial size for the linear law, whose solution scales)
    size = np.abs(x).max() / (disturbance if math.isfinite(limit) and c != 0 else 1.0)
    atol = rtol * max(size, 1e-300)
    max_step = period / steps_per_period

    times = np.arange(0.0, t_end + 0.5 * dt_out, dt_out)
    times = times[times <= t_end * (1 + 1e-12)]
    coeff_out = np.zeros((len(times), degree))
    ext_s, ext_tip = [], []  # (t, value) of the extrema of s and v(1)
    recent = deque()  # (t0, t1, regime, sol) of the last periods, for the powers
    impulses = []  # (t, work) of the joint's impulsive moment at the switches (angle)
    t, r, switches, k_out = 0.0, beam.regime_of(x), 0, 0
    success, message = True, ""
    first_step = None

    def handle(sol_t0, sol_t1, reg, sol):
        nonlocal k_out
        sel = (times >= sol_t0) & (times <= sol_t1)
        idx = np.nonzero(sel)[0]
        idx = idx[idx >= k_out]
        if len(idx):
            a, _ = reg.coefficients(sol(times[idx]))
            coeff_out[idx] = a.T
            k_out = idx[-1] + 1
        ts = _segment_points(sol_t0, sol_t1, 24, period)
        xs = sol(ts)
        m = reg.m
        for dest, pos, vel in ((ext_s, reg.sq, reg.sq), (ext_tip, beam.tip[0] @ reg.Aq, beam.tip[0] @ reg.Aq)):
            fv = lambda tt, vel=vel: vel @ sol(tt)[m:]
            vals = vel @ xs[m:]
            for tr in _roots(fv, ts, vals):
                off = reg.s0 if dest is ext_s else beam.tip[0] @ reg.a0
                dest.append((tr, float(pos @ sol(tr)[:m] + off)))
        recent.append((sol_t0, sol_t1, reg, sol))
        while recent and recent[0][1] < sol_t1 - 3.5 * period:
            recent.popleft()

    try:
        while t < t_end * (1 - 1e-14):
            reg = beam.regimes[r]
            events = []
            if math.isfinite(limit):
                y = lambda tt, xx, reg=reg: c * (reg.sq @ xx[:reg.m] + reg.s0) / limit
                if r == 0:
                    e1 = lambda tt, xx, y=y: y(tt, xx) - 1.0
                    e2 = lambda tt, xx, y=y: y(tt, xx) + 1.0
                    e1.terminal = e2.terminal = True
                    e1.direction, e2.direction = 1, -1
                    events = [e1, e2]
                else:
                    e = lambda tt, xx, y=y, r=r: y(tt, xx) - r
                    e.terminal, e.direction = True, -r
                    events = [e]
            t_stop = min(t_end, t + 2 * period)
            A, b = reg.A, reg.b
            step = first_step if first_step is not None and 0 < first_step <= t_stop - t else None
            res = solve_ivp(lambda tt, xx: A @ xx + b, (t, t_stop), x, method="Radau", jac=A,
                            dense_output=True, events=events or None, rtol=rtol, atol=atol,
                            max_step=max_step, first_step=step)
            if res.status < 0:
                success, message = False, f"Radau failed at tau = {t:.6g}: {res.message}"
                break
            t1 = float(res.t[-1])
            if len(res.t) >= 2:
                first_step = min(max_step, float(res.t[-1] - res.t[-2]))
            if t1 > t:
                handle(t, t1, reg, res.sol)
            x = res.y[:, -1]
            if res.status == 1:  # an event: the command enters or leaves saturation
                if r == 0:
                    r_new = 1 if len(res.t_events[0]) else -1
                else:
                    r_new = 0
                new = beam.regimes[r_new]
                m = reg.m
                if law.actuation == "angle":  # momentum M q_t kept; the joint's impulse does work
                    a_old = reg.coefficients(x[:, None])[1][:, 0]
                    v_new = np.linalg.solve(new.M, reg.M @ x[m:])
                    a_new = new.coefficients(np.r_[x[:m], v_new][:, None])[1][:, 0]
                    jump = beam.M[0] @ (a_new - a_old)  # impulse of -v''(0), the row of u
                    impulses.append((t1, float(jump * 0.5 * (a_old[0] + a_new[0]))))
                    x = np.r_[x[:m], v_new]
                r, switches = r_new, switches + 1
                if switches > 64 * (t1 / period + 1):
                    success, message = False, (f"the command switched {switches} times by tau = {t1:.6g} "
                                               f"(chattering at the limit)")
                    break
            t = t1
            if progress is not None:
                progress(t, t_end)
    except KeyboardInterrupt as exc:
        signum = exc.signum if isinstance(exc, Interrupted) else 2
        raise SimulationInterrupted(signum, t, t_end) from None

    displacement = coeff_out @ shapes.T
    g_all = beam.g
    sensed = coeff_out @ g_all
    if law.actuation == "moment":
        command = np.clip(c * sensed, -limit, limit) if math.isfinite(limit) else c * sensed
    else:
        command = coeff_out[:, 0]
    fit = _fit(ext_s, ext_tip, t_end, fit_from, period)
    powers = _powers(beam, recent, impulses, ext_s) if fit["period_ok"] else (None, None)
    if success and fit["message"]:
        success, message = False, fit["message"]
    if not resolved:
        note = (f"the least stable mode of the grid, omega = {omega:.6g}, moved to {omega_fine:.6g} with "
                f"degree {degree + 8}: not resolved (raise degree)")
        message = f"{message}; {note}" if message else note
        success = False
    return Simulation(law.actuation, law.sensing, gamma, u_e, beta, c, limit, mu, j, phi, degree, t_end,
                      times, grid_u, displacement, command, sensed, fit["growth_rate"], fit["frequency"],
                      fit["amplitude_sensed"], fit["tip_amplitude"], fit["settled"], powers[0], powers[1],
                      omega, bool(resolved), switches, success, message)


def _fit(ext_s, ext_tip, t_end, fit_from, period) -> dict:
    """Growth rate, frequency and amplitudes from the extrema (see Simulation)."""
    out = {"growth_rate": None, "frequency": None, "amplitude_sensed": None, "tip_amplitude": None,
           "settled": False, "period_ok": False, "message": ""}
    win = [(tt, v) for tt, v in ext_s if tt >= fit_from * t_end and v != 0]
    if len(win) < 4:
        out["message"] = (f"only {len(win)} extrema of the sensed signal after tau = {fit_from * t_end:.4g}: "
                          "no oscillation to fit (raise t_end)")
        return out
    tk = np.array([w[0] for w in win])
    ak = np.abs([w[1] for w in win])
    out["growth_rate"] = float(np.polyfit(tk, np.log(ak), 1)[0])
    out["frequency"] = float(math.pi / np.polyfit(np.arange(len(tk)), tk, 1)[0])
    out["amplitude_sensed"] = float(ak[-2:].mean())
    tip = [abs(v) for tt, v in ext_tip if tt >= tk[-3]]
    out["tip_amplitude"] = float(np.mean(tip[-2:])) if tip else None
    last = ak[-4:]
    out["settled"] = bool((last.max() - last.min()) <= SETTLE_TOL * last.mean())
    out["period_ok"] = True
    out["window"] = (float(tk[-3]), float(tk[-1]))
    return out


def _powers(beam: _Beam, recent, impulses, ext_s):
    """Mean joint and trailing-edge powers over the last period (between the extrema of s two
    apart), by Gauss-Legendre quadrature on the dense output of each regime segment."""
    t0, t1 = ext_s[-3][0], ext_s[-1][0]
    xg, wg = legendre.leggauss(12)
    U = beam.u_e / math.sqrt(beam.beta)
    e1, d1 = beam.tip
    act = te = 0.0
    for s0, s1, reg, sol in recent:
        lo, hi = max(s0, t0), min(s1, t1)
        if hi <= lo:
            continue
        pieces = max(1, int(math.ceil((hi - lo) / (t1 - t0) * 64)))
        edges = np.linspace(lo, hi, pieces + 1)
        for a_, b_ in zip(edges[:-1], edges[1:]):
            ts = (a_ + b_) / 2 + (b_ - a_) / 2 * xg
            w = wg * (b_ - a_) / 2
            xs = sol(ts)
            a, at = reg.coefficients(xs)
            vt1, dv1 = e1 @ at, d1 @ a
            te += w @ (vt1 * (vt1 + U * dv1))
            if beam.law.actuation == "moment":
                h = reg.hk @ xs[:reg.m] + reg.h0
                act += w @ (-h * (beam.root @ at))  # v'_t(0)
            else:
                acc = reg.A[reg.m:] @ xs + reg.b[reg.m:, None]  # q_tt
                att = reg.Aq @ acc
                moment = -(beam.M[0] @ att + beam.C[0] @ at + beam.K[0] @ a)  # v''(0), the row of u
                act += w @ (-moment * at[0])
    act += sum(wk for tk, wk in impulses if t0 < tk <= t1)
    T = t1 - t0
    return float(act / T / beam.beta), float((1 - beam.phi) * U * te / T)
