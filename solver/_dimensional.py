"""Dimensional helper: from SI beam and flow data to (beta, u_e) and back (docs/model.md sections 1-2)."""
from __future__ import annotations

import math
from dataclasses import dataclass

from . import codec
from ._laws import EndBody, Law, _real, check_gain, check_law

__all__ = ["Dimensional", "dimensional", "Fin", "fin_end_body"]

#: dimensional gain C = c * factor, factor per law (docs/model.md section 2) and its SI unit
_GAIN = {("moment", "curvature"): (lambda EI, L: EI, "N m^2"),
         ("moment", "slope"): (lambda EI, L: EI / L, "N m"),
         ("moment", "displacement"): (lambda EI, L: EI / L ** 2, "N"),
         ("angle", "curvature"): (lambda EI, L: L, "m"),
         ("angle", "slope"): (lambda EI, L: 1.0, "1"),
         ("angle", "displacement"): (lambda EI, L: 1.0 / L, "1/m")}


def _positive(name, value):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value <= 0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _in_range(name, value, result: float) -> float:
    if not math.isfinite(result):
        raise ValueError(f"{name} = {value!r} gives a dimensional value beyond floating-point range")
    return result


@codec.record(codec.each("f", "length", "EI", "m_b", "m_e", "beta", "u_e", "time_scale"))
@dataclass(frozen=True)
class Dimensional:
    """A beam in flow in SI units and its non-dimensional groups.

    Its methods turn non-dimensional results back into SI units: ``frequency_hz(omega)`` (Hz, of
    a non-dimensional frequency), ``speed_m_s(speed)`` (m/s, of a non-dimensional speed du/dtau
    such as a wave speed) and ``gain(law, c)`` (the law's dimensional gain C and its SI unit:
    c EI in N m^2 for moment/curvature, c EI/L in N m for moment/slope, c EI/L^2 in N for
    moment/displacement, c L in m for angle/curvature, c for angle/slope, c/L in 1/m for
    angle/displacement).

    Attributes
    ----------
    length : float
        Beam length L (m).
    EI : float
        Bending stiffness E I (N m^2), I = h w^3/12.
    m_b : float
        Beam mass per unit length rho_b w h (kg/m).
    m_e : float
        Fluid added mass per unit length rho_f pi (w^2 + h^2)/4 (kg/m).
    beta : float
        Mass fraction m_e/(m_e + m_b), in (0, 1).
    u_e : float
        Non-dimensional flow speed U_e L sqrt(m_e/EI).
    time_scale : float
        T = sqrt((m_e + m_b) L^4/EI) (s); non-dimensional time tau = t/T.

    See Also
    --------
    dimensional : computes it.

    Examples
    --------
    >>> import solver
    >>> beam = solver.dimensional(length=0.2, width=0.02, thickness=1e-3, youngs_modulus=2e6,
    ...                           beam_density=1100, fluid_density=1000, flow_speed=0.1)
    >>> print(f"{beam.frequency_hz(3.9293):.4f} Hz")
    0.9835 Hz
    >>> gain, unit = beam.gain(solver.Law("moment", "slope"), 2.2825)
    >>> print(f"C = {gain:.4g} {unit}")
    C = 0.01522 N m
    """

    length: float
    EI: float
    m_b: float
    m_e: float
    beta: float
    u_e: float
    time_scale: float

    def frequency_hz(self, omega: float) -> float:
        """Dimensional frequency (Hz) of a non-dimensional omega."""
        return _in_range("omega", omega, _real("omega", omega) / (2 * math.pi * self.time_scale))

    def speed_m_s(self, speed: float) -> float:
        """Dimensional speed (m/s) of a non-dimensional speed du/dtau (e.g. a wave speed)."""
        return _in_range("speed", speed, _real("speed", speed) * self.length / self.time_scale)

    def gain(self, law: Law, c: float) -> tuple[float, str]:
        """Dimensional gain C of law for non-dimensional c, with its SI unit."""
        check_law(law)
        factor, unit = _GAIN[(law.actuation, law.sensing)]
        return _in_range("c", c, check_gain(c) * factor(self.EI, self.length)), unit

    def torque_limit(self, torque: float) -> float:
        """Saturation level S = T_max L / EI of a motor's torque limit T_max (N m, > 0): the
        moment laws' command v''(0) (docs/model.md section 9)."""
        return _in_range("torque", torque, _positive("torque", torque) * self.length / self.EI)

    def angle_limit(self, angle: float) -> float:
        """Saturation level S = theta_max of a servo's angle limit theta_max (rad, > 0): the
        angle laws' command v'(0)."""
        return _positive("angle", angle)


def dimensional(length: float, width: float, thickness: float, youngs_modulus: float,
                beam_density: float, fluid_density: float, flow_speed: float) -> Dimensional:
    """Compute the non-dimensional groups of a rectangular beam in axial flow.

    Follows the study's section 2 (docs/model.md sections 1-2): I = h w^3/12, m_b = rho_b w h,
    m_e the fluid in the circumscribing cylinder rho_f pi (w^2 + h^2)/4, beta = m_e/(m_e + m_b),
    u_e = U_e L sqrt(m_e/EI) and the time scale T = sqrt((m_e + m_b) L^4/EI).

    Parameters
    ----------
    length : float
        Beam length L (m), > 0.
    width : float
        Width w (m), > 0: the dimension in the plane of bending.
    thickness : float
        Thickness h (m), > 0.
    youngs_modulus : float
        Young's modulus E (Pa), > 0.
    beam_density : float
        Beam density rho_b (kg/m^3), > 0.
    fluid_density : float
        Fluid density rho_f (kg/m^3), > 0.
    flow_speed : float
        Flow speed U_e (m/s), >= 0.

    Returns
    -------
    Dimensional
        EI, m_b, m_e, beta, u_e and T, with conversions back to SI units.

    Raises
    ------
    ValueError
        If a value is not a finite positive number (flow_speed: >= 0), naming it, or the values
        together leave floating-point range.

    Examples
    --------
    >>> import solver
    >>> beam = solver.dimensional(length=0.2, width=0.02, thickness=1e-3, youngs_modulus=2e6,
    ...                           beam_density=1100, fluid_density=1000, flow_speed=0.1)
    >>> print(f"beta = {beam.beta:.4f}, u_e = {beam.u_e:.4f}, T = {beam.time_scale:.4f} s")
    beta = 0.9347, u_e = 0.3074, T = 0.6359 s
    """
    L = _positive("length", length)
    w = _positive("width", width)
    h = _positive("thickness", thickness)
    E = _positive("youngs_modulus", youngs_modulus)
    rb = _positive("beam_density", beam_density)
    rf = _positive("fluid_density", fluid_density)
    if isinstance(flow_speed, bool) or not isinstance(flow_speed, (int, float)) \
            or not math.isfinite(flow_speed) or flow_speed < 0:
        raise ValueError(f"flow_speed must be a finite number >= 0, got {flow_speed!r}")
    try:
        EI = E * h * w ** 3 / 12
        m_b = rb * w * h
        m_e = rf * math.pi * (w ** 2 + h ** 2) / 4
        groups = (EI, m_b, m_e, m_e / (m_e + m_b), flow_speed * L * math.sqrt(m_e / EI),
                  math.sqrt((m_e + m_b) * L ** 4 / EI))
    except (OverflowError, ZeroDivisionError):
        groups = (math.nan,) * 6
    if not (all(math.isfinite(v) and v > 0 for v in groups[:3] + groups[5:]) and 0 < groups[3] < 1
            and math.isfinite(groups[4])):
        text = ", ".join(f"{k} = {v:.3g}" for k, v in zip(("EI", "m_b", "m_e", "beta", "u_e", "T"), groups))
        raise ValueError("length, width, thickness, youngs_modulus, beam_density, fluid_density and "
                         f"flow_speed are beyond floating-point range together: they give {text} "
                         "(needed: finite, > 0, beta < 1)")
    return Dimensional(L, *groups)


@codec.record({**codec.each("f", "span", "chord", "mass", "added_mass", "inertia", "added_inertia"),
               "end": "EndBody"})
@dataclass(frozen=True)
class Fin:
    """A flat-plate fin at the free end in SI units and its end body (docs/model.md section 8).

    Strip theory: the 2-D added mass rho_f pi s_f^2 / 4 of a plate of span s_f per unit chord.

    Attributes
    ----------
    span : float
        Span s_f (m, across the flow, in the plane of the lateral motion's normal), > 0.
    chord : float
        Chord c_f (m, along the beam, shorter than L), > 0.
    mass : float
        Mass m_f (kg), >= 0.
    added_mass : float
        rho_f pi s_f^2 c_f / 4 (kg).
    inertia : float
        m_f c_f^2 / 3 (kg m^2, a uniform plate behind the end, about the beam's end).
    added_inertia : float
        rho_f pi s_f^2 c_f^3 / 12 (kg m^2, about the beam's end).
    end : EndBody
        EndBody(mu, j, phi) with mu = (m_f + added_mass) / ((m_e + m_b) L), j = (inertia +
        added_inertia) / ((m_e + m_b) L^3), phi = 1 - s_f^2 / (w^2 + h^2).

    See Also
    --------
    fin_end_body : makes one.

    Examples
    --------
    >>> import solver
    >>> beam = solver.dimensional(0.2, 0.02, 1e-3, 2e6, 1100, 1000, 1.627)
    >>> fin = solver.fin_end_body(beam, 0.02, 1e-3, 1000, fin_span=0.03, fin_chord=0.01, fin_mass=0.005)
    >>> round(fin.added_mass * 1e3, 4), round(fin.end.phi, 4)  # g; a fin wider than the beam
    (7.0686, -1.2444)
    """

    span: float
    chord: float
    mass: float
    added_mass: float
    inertia: float
    added_inertia: float
    end: EndBody


def fin_end_body(beam: Dimensional, width: float, thickness: float, fluid_density: float,
                 fin_span: float, fin_chord: float, fin_mass: float) -> Fin:
    """Compute the end body of a flat-plate fin in SI units on a beam in SI units.

    The fin's added mass and inertia by strip theory, its end-force coefficient from its span
    against the beam's cross-section (docs/model.md section 8; see `Fin`).

    Parameters
    ----------
    beam : Dimensional
        The beam and flow (`dimensional`): its L, m_e + m_b scale mu and j.
    width : float
        The beam's width w (m), > 0.
    thickness : float
        The beam's thickness h (m), > 0.
    fluid_density : float
        Fluid density rho_f (kg/m^3), > 0.
    fin_span : float
        The fin's span s_f (m), > 0.
    fin_chord : float
        The fin's chord c_f (m), > 0 and shorter than the beam's length.
    fin_mass : float
        The fin's mass m_f (kg), >= 0.

    Returns
    -------
    Fin
        The fin, its added mass and inertia, and its `EndBody` (``Fin.end``).

    Raises
    ------
    ValueError
        A fin's or beam's parameter not a finite number in its range (the message names it), or
        an end body out of EndBody's range (e.g. phi < -1000).

    Examples
    --------
    >>> import solver
    >>> beam = solver.dimensional(0.2, 0.02, 1e-3, 2e6, 1100, 1000, 1.627)
    >>> end = solver.fin_end_body(beam, 0.02, 1e-3, 1000, 0.03, 0.01, 0.005).end
    >>> round(end.mu, 4), round(end.j, 7), round(end.phi, 4)
    (0.1791, 0.0001492, -1.2444)
    """
    s = _positive("fin_span", fin_span)
    c = _positive("fin_chord", fin_chord)
    if isinstance(fin_mass, bool) or not isinstance(fin_mass, (int, float)) or not math.isfinite(fin_mass) \
            or fin_mass < 0:
        raise ValueError(f"fin_mass must be a finite number >= 0, got {fin_mass!r}")
    w, h, rf = _positive("width", width), _positive("thickness", thickness), _positive("fluid_density", fluid_density)
    if not c < beam.length:
        raise ValueError(f"fin_chord must be smaller than the beam's length {beam.length:g} m, got {c!r}")
    m_a = rf * math.pi * s * s / 4 * c
    j_a = rf * math.pi * s * s / 4 * c ** 3 / 3
    inertia = float(fin_mass) * c * c / 3
    m = beam.m_e + beam.m_b
    end = EndBody((float(fin_mass) + m_a) / (m * beam.length), (inertia + j_a) / (m * beam.length ** 3),
                  1.0 - s * s / (w * w + h * h))
    return Fin(s, c, float(fin_mass), m_a, inertia, j_a, end)
