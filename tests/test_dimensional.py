"""`python -m solver dimensional`: SI inputs to the study's groups and back (issue 11, part 4).

Reference: a hand calculation of the study's section 2 (docs/model.md sections 1-2) for a silicone
strip in water, written out below; the critical point itself comes from `solver.critical`
(checked elsewhere) and only its conversion to SI units is under test here.
"""
import json
from pathlib import Path

import pytest

import solver
from support import cli

ROOT = Path(__file__).resolve().parents[1]
BEAM = ["--length", "0.2", "--width", "0.02", "--thickness", "0.001", "--youngs-modulus", "2e6",
        "--beam-density", "1100", "--fluid-density", "1000", "--flow-speed", "0.1"]

# Hand calculation, L = 0.2 m, w = 0.02 m, h = 1 mm, E = 2 MPa, rho_b = 1100, rho_f = 1000 kg/m^3,
# U_e = 0.1 m/s:
#   I   = h w^3 / 12 = 1e-3 * 8e-6 / 12             = 6.6667e-10 m^4
#   EI  = 2e6 * 6.6667e-10                           = 1.33333e-3 N m^2
#   m_b = rho_b w h = 1100 * 0.02 * 1e-3             = 0.022 kg/m
#   m_e = rho_f pi (w^2 + h^2) / 4 = 1000 pi 4.01e-4 / 4 = 0.314945 kg/m
#   beta = m_e / (m_e + m_b) = 0.314945 / 0.336945   = 0.934707
#   u_e = U_e L sqrt(m_e / EI) = 0.02 sqrt(236.209)  = 0.02 * 15.3691 = 0.307382
#   T   = sqrt((m_e + m_b) L^4 / EI) = sqrt(0.336945 * 1.6e-3 / 1.33333e-3) = sqrt(0.404334) = 0.635873 s
HAND = {"EI": 1.33333e-3, "m_b": 0.022, "m_e": 0.314945, "beta": 0.934707, "u_e": 0.307382,
        "time_scale": 0.635873}


def run(*args, process=False):
    """`python -m solver dimensional BEAM ARGS` in this process (or, process=True, a real one)."""
    return cli("dimensional", *BEAM, *args, process=process, cwd=ROOT)


def test_groups_against_hand_calculation():
    rc, out, err = run("--json", process=True)  # the one real process: the command as a user runs it
    assert rc == 0, err
    d = json.loads(out)
    assert set(d) == set(HAND)
    for k, v in HAND.items():
        assert d[k] == pytest.approx(v, rel=2e-5), k


def test_critical_point_in_si_units():
    """Case 3 (moment/slope/+, C = c EI / L in N m per rad of slope) at gamma = 0.85."""
    rc, out, err = run("--case", "3", "--gamma", "0.85", "--json")
    assert rc == 0, err
    d = json.loads(out)
    assert set(d) == set(HAND) | {"c_cr", "omega_cr", "kind", "gain", "gain_unit", "frequency_hz",
                                  "wave_speed_m_s", "mode", "success", "message", "mu", "j", "phi"}
    assert (d["mu"], d["j"], d["phi"]) == (0.0, 0.0, 0.0) and d["success"] is True
    cp, wf = solver.waveform(solver.CASES[3], 0.85, d["u_e"], d["beta"])
    assert d["kind"] == "flutter" and d["c_cr"] == cp.c_cr and d["omega_cr"] == cp.omega_cr
    # C_ms = c_ms EI / L = c * 1.33333e-3 / 0.2 = c * 6.66667e-3 N m
    assert d["gain"] == pytest.approx(cp.c_cr * 6.66667e-3, rel=2e-5) and d["gain_unit"] == "N m"
    # f = Omega / (2 pi T) = Omega / (2 pi 0.635873) = Omega * 0.250294 Hz
    assert d["frequency_hz"] == pytest.approx(cp.omega_cr * 0.250294, rel=2e-5)
    # wave speed: (Omega / k_bar) L / T = (Omega / k_bar) * 0.2 / 0.635873 = (Omega / k_bar) * 0.314528 m/s
    assert d["wave_speed_m_s"] == pytest.approx(wf.wave_speed * 0.314528, rel=2e-5)


@pytest.mark.parametrize("mech, factor, unit", [
    (["--actuation", "moment", "--sensing", "curvature", "--sign", "-"], 1.33333e-3, "N m^2"),  # c EI
    (["--actuation", "moment", "--sensing", "displacement", "--sign", "+"], 3.33333e-2, "N"),  # c EI/L^2
    (["--actuation", "angle", "--sensing", "curvature", "--sign", "-"], 0.2, "m"),  # c L
    (["--actuation", "angle", "--sensing", "slope", "--sign", "-"], 1.0, "1"),  # c
    (["--actuation", "angle", "--sensing", "displacement", "--sign", "-"], 5.0, "1/m"),  # c / L
])
def test_gain_units_of_every_law(mech, factor, unit):
    rc, out, err = run(*mech, "--gamma", "0.9", "--json")
    assert rc == 0, err
    d = json.loads(out)
    if d["c_cr"] is None:
        assert d["gain"] is None and d["frequency_hz"] is None
    else:
        assert d["gain"] == pytest.approx(d["c_cr"] * factor, rel=2e-5)
    assert d["gain_unit"] == unit
    if d["kind"] != "flutter":
        assert d["wave_speed_m_s"] is None


@pytest.mark.parametrize("args, name", [
    (["--case", "3"], "--gamma"),
    (["--gamma", "0.5"], "mechanism"),
    (["--case", "3", "--gamma", "1.5"], "gamma"),
])
def test_bad_input_exit_2_one_line(args, name):
    rc, out, err = run(*args)
    assert rc == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and name in lines[0] and "Traceback" not in err


def test_bad_beam_input_names_the_parameter():
    rc, out, err = cli("dimensional", *BEAM[:2], "--width", "-1", *BEAM[4:])
    assert rc == 2 and "width" in err and len(err.strip().splitlines()) == 1
