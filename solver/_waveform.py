"""Waveform at an eigenpair and its propulsive metrics (MODEL.md sections 5 and 6)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._det import char_roots
from ._laws import BETA_REF, Law, check_beta, check_gain, check_gamma, check_u_e

__all__ = ["Waveform", "waveform_at"]


@dataclass(frozen=True)
class Waveform:
    """Mode shape f(u) at (omega, c), normalised to max|f| = 1 with f(1) real > 0.

    phase: phi(u) = arg f(u), continuous, phi(0) = arg f'(0); dphase: dphi/du =
    Im(f'/f).  k_bar = phi(0) - phi(1); wave_speed = Omega / k_bar; psf =
    min|dphi/du| / max|dphi/du|; thrust, power per unit amplitude^2 (max|f| = 1),
    eta = thrust U / power with U = u_e / sqrt(beta); eta_star the single-wave
    estimate (None unless wave_speed > U).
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
    residual: float  #: smallest singular value / largest of the scaled Z (0 at an exact eigenpair)

    def displacement(self, tau) -> np.ndarray:
        """Re v(u, tau) = Re[f(u) exp(i omega tau)], shape (len(tau), len(u))."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        return (self.f[None, :] * np.exp(1j * self.omega * tau[:, None])).real

    def snapshots(self, count: int = 8) -> np.ndarray:
        """Re v at tau = 2 pi k / (count Re omega), k = 0..count-1 (pi/4 steps for 8)."""
        period = 2 * np.pi / self.omega.real
        return self.displacement(np.arange(count) * period / count)


def waveform_at(law: Law, gamma: float, u_e: float, omega: complex, c: float,
                beta: float = BETA_REF, points: int = 1001) -> Waveform:
    """Waveform and propulsion metrics of the eigenpair (omega, c) of `law` at (gamma, u_e)."""
    gamma, u_e, beta = check_gamma(gamma), check_u_e(u_e), check_beta(beta)
    c = check_gain(c)
    omega = complex(omega)
    if not np.isfinite(omega) or omega.real <= 0:
        raise ValueError(f"omega must have Re(omega) > 0 (a travelling wave), got {omega!r}")
    z = char_roots(np.array([omega]), u_e, beta)[0]
    shift = np.maximum(z.real, 0.0)
    s, e = np.exp(-shift), np.exp(z - shift)
    Z = np.array([s, z ** 2 * e, z ** 3 * e,
                  (z ** law.p - c * z ** law.q * np.exp(z * gamma)) * s])
    _, sv, vh = np.linalg.svd(Z)
    x = vh[-1].conj()
    u = np.linspace(0.0, 1.0, points)
    basis = np.exp(np.outer(u, z) - shift)  # exp(z_n u) scaled like the columns
    f, df, d2f = basis @ x, basis @ (x * z), basis @ (x * z ** 2)
    norm = np.max(np.abs(f))
    rot = np.conj(f[-1]) / abs(f[-1]) if abs(f[-1]) > 0 else 1.0
    f, df, d2f = (g * rot / norm for g in (f, df, d2f))
    f[0] = 0.0
    # phase: phi(0) = arg f'(0) (arg f''(0) if f'(0) = 0), continuous in u
    lead = df[0] if abs(df[0]) > 1e-9 * np.max(np.abs(df)) else d2f[0]
    with np.errstate(divide="ignore", invalid="ignore"):
        dphase = (df / f).imag
    d3 = (basis[0] @ (x * z ** 3)) * rot / norm
    dphase[0] = (d2f[0] / (2 * df[0])).imag if lead is df[0] else (d3 / (3 * d2f[0])).imag
    raw = np.angle(f)
    raw[0] = np.angle(lead)
    phase = np.unwrap(raw)
    k_bar = float(phase[0] - phase[-1])
    a = np.abs(dphase)
    psf = float(a.min() / a.max()) if a.max() > 0 else 0.0
    U = u_e / np.sqrt(beta)
    Om = omega.real
    thrust = 0.25 * (Om ** 2 * abs(f[-1]) ** 2 - U ** 2 * abs(df[-1]) ** 2 + U ** 2 * abs(df[0]) ** 2)
    w_dot = 1j * Om * f[-1]
    power = 0.5 * U * (np.conj(w_dot) * (w_dot + U * df[-1])).real
    eta = float(thrust * U / power) if power != 0 else None
    wave_speed = float(Om / k_bar) if k_bar != 0 else None
    eta_star = (float(1 - 0.5 * (1 - U / wave_speed))
                if wave_speed is not None and wave_speed > U else None)
    return Waveform(omega, c, u_e, beta, u, f, df, d2f, phase, dphase, k_bar, psf, wave_speed,
                    float(thrust), float(power), eta, eta_star, bool(thrust > 0),
                    float(sv[-1] / sv[0]))
