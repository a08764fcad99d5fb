"""Time-domain simulation (solver.simulate): the checks of issue 30 that need no describing function.

Provenance: the linear law's growth rate and frequency are those of the least stable eigenvalue of
the determinant (solver.eigenvalues, an independent method); the energy balance is docs/model.md
section 8's (joint power = trailing-edge power over a period of a settled cycle); the end body's
frequencies are MODEL.md's tip-mass check (the classical equation 1 + cos L cosh L + ...).
"""
import json
import math
import subprocess
import sys

import numpy as np
import pytest

import solver
from solver._simulate import _Beam
from support import cli


def _points(count=10, seed=30):
    """Random flutter points of cases 3, 5, 6 (not truncation-sensitive), c = R c_cr with R away
    from 1 (stable R in [0.5, 0.8], unstable R in [1.2, 1.6]), alternately stable and unstable."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < count:
        case = int(rng.choice([3, 5, 6]))
        mech = solver.CASES[case]
        lo, hi = solver.gamma_domain(mech.sensing)
        gamma = round(float(rng.uniform(lo, hi)), 3)
        u_e = round(float(rng.uniform(1.0, 8.0 if mech.actuation == "moment" else 12.0)), 3)
        tc = solver.truncation_check(mech, gamma, u_e)
        if tc.critical.kind != "flutter" or tc.truncation_sensitive:
            continue
        r = rng.uniform(0.5, 0.8) if len(out) % 2 == 0 else rng.uniform(1.2, 1.6)
        out.append((case, gamma, u_e, float(r * tc.critical.c_cr)))
    return out


@pytest.mark.parametrize("case, gamma, u_e, c", _points())
def test_linear_growth_and_frequency_match_the_least_stable_eigenvalue(case, gamma, u_e, c):
    law = solver.CASES[case].law
    ev = solver.eigenvalues(law, gamma, u_e, c, count=10)
    assert ev.success
    w = ev.omega[np.argmin(ev.omega.imag)]
    sim0 = _Beam(law, gamma, u_e, solver.BETA_REF, c, math.inf, 0, 0, 0, 24).least_stable()[0]
    period = 2 * math.pi / sim0.real
    sim = solver.simulate(law, gamma, u_e, c, t_end=8 * period, rtol=1e-9, degree=24)
    assert sim.success, sim.message
    assert sim.growth_rate == pytest.approx(-w.imag, rel=1e-3)
    assert sim.frequency == pytest.approx(w.real, rel=1e-3)
    assert not sim.settled or abs(w.imag) * period < 1e-3


def test_saturated_cycle_converges_in_time_step_and_grid():
    """Halving the largest step (and a 10x tighter tolerance) with a finer grid changes the
    limit-cycle amplitude by < 0.5 % (case 3 at gamma = 1, u_e = 7, c = 2 c_cr; the settings of the
    describing-function check against twice finer ones)."""
    mech = solver.CASES[3]
    c = 2.0 * solver.critical(mech, 1.0, 7.0).c_cr
    runs = [solver.simulate(mech.law, 1.0, 7.0, c, limit=1.0, degree=n, rtol=rt, steps_per_period=k)
            for n, rt, k in ((16, 1e-4, 32), (24, 1e-5, 64))]
    for sim in runs:
        assert sim.success and sim.settled, sim.message
    a, b = runs
    assert abs(b.amplitude_sensed / a.amplitude_sensed - 1) < 5e-3
    assert abs(b.tip_amplitude / a.tip_amplitude - 1) < 5e-3
    assert abs(b.frequency / a.frequency - 1) < 5e-3


@pytest.mark.parametrize("case, gamma, u_e", [(3, 0.85, 5.0), (3, 1.0, 7.0)])
def test_energy_joint_power_equals_trailing_edge_power_on_a_settled_cycle(case, gamma, u_e):
    """Moment actuation.  (Angle actuation misses 1e-3: at its switches the velocity jumps and the
    modes it excites are damped by the integrator; case 6 at (1, 12), 2 c_cr: -1.8e-3 with degree
    16, +4.2e-3 with 24.)"""
    mech = solver.CASES[case]
    c = 2.0 * solver.critical(mech, gamma, u_e).c_cr
    sim = solver.simulate(mech.law, gamma, u_e, c, limit=1.0, rtol=1e-4)
    assert sim.success and sim.settled, sim.message
    assert sim.power_te > 0  # the beam gives energy to the wake
    assert sim.power_actuator == pytest.approx(sim.power_te, rel=1e-3)


def test_below_c_cr_with_a_limit_the_disturbance_decays():
    mech = solver.CASES[3]
    c = 0.8 * solver.critical(mech, 0.85, 5.0).c_cr
    sim = solver.simulate(mech.law, 0.85, 5.0, c, limit=1.0)
    assert sim.success, sim.message
    assert sim.growth_rate < 0 and sim.switches == 0
    assert np.abs(sim.sensed[-50:]).max() < 0.05 * np.abs(sim.sensed[:50]).max()


def test_large_limit_is_the_linear_law():
    """A limit never reached gives the linear run (same samples to round-off of the tolerance)."""
    law = solver.CASES[3].law
    lin = solver.simulate(law, 0.85, 5.0, 2.6, t_end=10.0, rtol=1e-9)
    sat = solver.simulate(law, 0.85, 5.0, 2.6, limit=1e6, t_end=10.0, rtol=1e-9, disturbance=1e-3)
    assert sat.switches == 0
    scale = np.abs(lin.sensed).max()
    np.testing.assert_allclose(sat.sensed / np.abs(sat.sensed).max() * scale, lin.sensed, atol=1e-6 * scale)


def test_end_body_tip_mass_frequencies():
    """MODEL.md section 8's check: zero flow, c = 0, cantilever (angle law), j = phi = 0: the
    classical tip-mass equation's roots (mu = 0.2: 2.6127, 18.2078, 53.5586; mu = 1: 1.5573, ...)."""
    for mu, ref in ((0.2, (2.6127, 18.2078, 53.5586, 108.1925)), (1.0, (1.5573, 16.2501, 50.8958, 105.1983))):
        beam = _Beam(solver.Law("angle", "slope"), 0.5, 0.0, solver.BETA_REF, 0.0, math.inf, mu, 0.0, 0.0, 24)
        w = np.sort(np.abs((-1j * np.linalg.eigvals(beam.regimes[0].A)).real))
        w = np.unique(np.round(w[w > 1e-6], 6))[:4]
        np.testing.assert_allclose(w, ref, rtol=1e-4)


def test_record_shapes_and_command():
    law = solver.CASES[3].law
    sim = solver.simulate(law, 0.85, 5.0, 4.5, limit=1.0, t_end=20.0, points=11)
    assert sim.displacement.shape == (len(sim.time), 11)
    assert np.all(np.abs(sim.command) <= 1.0 + 1e-12)
    np.testing.assert_allclose(sim.command, np.clip(4.5 * sim.sensed, -1, 1))
    assert sim.displacement[:, 0] == pytest.approx(0.0, abs=1e-14)  # pinned: v(0) = 0


@pytest.mark.parametrize("kw, match", [
    ({"limit": 0.0}, "limit must be a number > 0"),
    ({"limit": -1.0}, "limit must be a number > 0"),
    ({"limit": float("nan")}, "limit must be a number > 0"),
    ({"t_end": float("inf")}, "t_end must be finite"),
    ({"t_end": 1e9}, r"t_end must be in \(0, "),
    ({"t_end": -1.0}, r"t_end must be in \(0, "),
    ({"c": float("nan")}, "c must be finite"),
    ({"degree": 4}, "degree must be an integer in 8..64"),
    ({"mu": -1.0}, "mu must be a finite number >= 0"),
    ({"phi": 2.0}, "phi must be <= 1"),
])
def test_bad_input_raises_value_error(kw, match):
    args = dict(law=solver.CASES[3].law, gamma=0.85, u_e=5.0, c=2.0)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        solver.simulate(**args)


def test_angle_law_with_a_non_unique_command_is_refused():
    with pytest.raises(ValueError, match="would not be unique"):
        solver.simulate(solver.Law("angle", "slope"), 0.5, 3.0, 1.5, limit=0.1)


def test_cli_simulate_json_and_npz(tmp_path):
    out = tmp_path / "run.npz"
    code, stdout, err = cli("simulate", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c-ratio", "2", "--limit",
                            "1", "--json", "--out", str(out), process=True)
    assert code == 0, err
    d = json.loads(stdout)
    for k in ("growth_rate", "frequency", "amplitude_sensed", "tip_amplitude", "settled"):
        assert k in d
    assert d["settled"] is True and d["success"] is True
    with np.load(out, allow_pickle=False) as z:
        assert z["displacement"].shape == (len(z["time"]), len(z["u"]))
        assert json.loads(str(z["meta"]))["amplitude_sensed"] == d["amplitude_sensed"]


@pytest.mark.parametrize("args, match", [
    (("--limit", "0"), "limit must be a number > 0"),
    (("--limit", "-2"), "limit must be a number > 0"),
    (("--limit", "nan"), "limit must be a number > 0"),
    (("--t-end", "1e12"), "t_end must be in"),
    (("--t-end", "inf"), "t_end must be finite"),
])
def test_cli_simulate_bad_input_one_line_exit_2(args, match):
    code, _, err = cli("simulate", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c", "2", *args)
    assert code == 2
    assert err.count("\n") == 1 and match in err and "Traceback" not in err


def test_cli_simulate_ctrl_c_stops_with_one_line_exit_130():
    """SIGINT once the run shows its progress bar: one line, exit 130, as `sweep`."""
    import os
    import signal
    import time
    p = subprocess.Popen([sys.executable, "-m", "solver", "simulate", "--case", "3", "--gamma", "0.85", "--ue", "5",
                          "--c-ratio", "2", "--limit", "1", "--t-end", "2000"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    seen, deadline = b"", time.monotonic() + 240
    while b"simulate:" not in seen and time.monotonic() < deadline:
        chunk = os.read(p.stderr.fileno(), 256)
        if not chunk:
            break
        seen += chunk
    assert b"simulate:" in seen, seen
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert err.decode().strip().splitlines()[-1].startswith("interrupted at tau = ")
    assert out == b""
