"""Dimensional helper: from SI beam and flow data to (beta, u_e) and back (docs/model.md sections 1-2)."""
from __future__ import annotations

import math
from dataclasses import dataclass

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


@dataclass(frozen=True)
class Dimensional:
    """A beam in flow in SI units and its non-dimensional groups.

    EI bending stiffness (N m^2), m_b beam and m_e added mass per length (kg/m),
    beta = m_e / (m_e + m_b), u_e = U_e L sqrt(m_e / EI), time_scale T with
    tau = t / T (s).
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


def dimensional(length: float, width: float, thickness: float, youngs_modulus: float,
                beam_density: float, fluid_density: float, flow_speed: float) -> Dimensional:
    """Non-dimensional groups of a rectangular beam (width w, thickness h) in axial flow U_e.

    I = h w^3 / 12, m_b = rho_b w h, m_e = rho_f pi (w^2 + h^2) / 4 (docs/model.md section 1).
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


@dataclass(frozen=True)
class Fin:
    """A flat-plate fin at the free end in SI units and its end body (docs/model.md, "A fin at the
    free end"): span s_f (m, across the flow, in the plane of the lateral motion's normal), chord
    c_f (m, along the beam, small against L), mass m_f (kg).

    added_mass = rho_f pi s_f^2 c_f / 4 (kg) and added_inertia = rho_f pi s_f^2 c_f^3 / 12
    (kg m^2, about the beam's end): strip theory, the 2-D added mass rho_f pi s_f^2 / 4 of a
    plate of span s_f per unit chord; inertia = m_f c_f^2 / 3 (a uniform plate behind the end);
    end: EndBody(mu, j, phi) with mu = (m_f + added_mass) / ((m_e + m_b) L), j = (inertia +
    added_inertia) / ((m_e + m_b) L^3), phi = 1 - s_f^2 / (w^2 + h^2).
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
    """The end body of a flat-plate fin (span, chord in m, mass in kg) on the beam `beam` (of
    width w and thickness h in m, in fluid of density rho_f in kg/m^3); see Fin.

    Raises ValueError naming the fin's parameter (span, chord > 0, mass >= 0, finite) or, for a
    fin whose end body is out of range (e.g. phi < -1000), EndBody's parameter and range.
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
