"""Limit cycles by harmonic balance and by the describing function (solver.limit_cycle), and
their check by simulation.

Provenance: N(a) against the first Fourier coefficient of sat(a sin theta) by quadrature (an
independent computation of its definition); harmonics=1 against the describing function's
closed form and the onset waveform (solver.critical, solver.waveform); the limit cycle against
solver.simulate (an independent method: the nonlinear beam in the time domain), issue 30's
tolerances (amplitude 5 %, frequency 2 %).
"""
import json
import math

import numpy as np
import pytest
from scipy.integrate import quad

import solver
from solver import describing_function
from support import cli


@pytest.mark.parametrize("a", [0.3, 1.0, 1.0001, 1.3, 2.0, 5.0, 40.0])
def test_describing_function_is_the_first_harmonic_of_the_saturation(a):
    kink = math.asin(min(1.0, 1.0 / a))  # where a sin(theta) reaches 1: smooth pieces between
    f = lambda th: np.clip(a * math.sin(th), -1, 1) * math.sin(th)
    quarter = sum(quad(f, lo, hi, epsabs=1e-15, epsrel=1e-13)[0] for lo, hi in ((0, kink), (kink, math.pi / 2)))
    assert describing_function(a) == pytest.approx(4 * quarter / math.pi / a, rel=1e-10)


def test_describing_function_limits():
    a = np.array([1e3, 1e5])
    np.testing.assert_allclose(describing_function(a), 4 / (math.pi * a), rtol=1e-6)
    assert describing_function(0.5) == 1.0


@pytest.mark.parametrize("harmonics", [1, solver._limit_cycle.HARMONICS])
def test_the_cycle_scales_with_the_limit(harmonics):
    """The balance is homogeneous in S: amplitudes scale as S, thrust and power as S^2."""
    mech = solver.CASES[3]
    one = solver.limit_cycle(mech, 0.85, 5.0, limit=1.0, c_ratio=2.0, harmonics=harmonics)
    two = solver.limit_cycle(mech, 0.85, 5.0, limit=2.0, c_ratio=2.0, harmonics=harmonics)
    assert one.exists and one.success and one.harmonics == harmonics
    assert two.omega == pytest.approx(one.omega, rel=1e-12)
    assert two.amplitude_sensed == pytest.approx(2 * one.amplitude_sensed, rel=1e-12)
    assert two.tip_amplitude == pytest.approx(2 * one.tip_amplitude, rel=1e-12)
    assert two.thrust_te == pytest.approx(4 * one.thrust_te, rel=1e-12)
    assert two.power_te == pytest.approx(4 * one.power_te, rel=1e-12)
    assert two.eta_te == pytest.approx(one.eta_te, rel=1e-12)
    assert one.eta_te == pytest.approx(one.thrust_te * 5.0 / math.sqrt(solver.BETA_REF) / one.power_te, rel=1e-12)


@pytest.mark.parametrize("case, gamma, u_e, ratio, limit", [(3, 0.85, 5.0, 2.0, 1.0), (5, 0.7, 4.0, 1.5, 0.3),
                                                             (6, 0.7, 10.0, 2.0, 1.0)])
def test_one_harmonic_is_the_describing_function(case, gamma, u_e, ratio, limit):
    """harmonics=1 against the closed form: c N(|c| X / S) = c_cr at Omega_cr, the onset waveform
    scaled by the law f^(p)(0) = c_cr f^(q)(gamma) to the command's amplitude X |c_cr|."""
    mech = solver.CASES[case]
    lc = solver.limit_cycle(mech, gamma, u_e, limit=limit, c_ratio=ratio, harmonics=1)
    cp, wf = solver.waveform(mech, gamma, u_e)
    assert lc.exists and lc.success and lc.harmonics == 1
    assert lc.omega == cp.omega_cr and lc.c == pytest.approx(ratio * cp.c_cr, rel=1e-15)
    assert lc.c * describing_function(abs(lc.c) * lc.amplitude_sensed / limit) == pytest.approx(cp.c_cr, rel=1e-12)
    lead = wf.d2f[0] if mech.law.p == 2 else wf.df[0]
    scale = lc.amplitude_sensed * abs(cp.c_cr) / abs(lead)
    assert lc.tip_amplitude == pytest.approx(scale * abs(wf.f[-1]), rel=1e-9)
    assert lc.thrust_te == pytest.approx(scale ** 2 * wf.thrust_te, rel=1e-9)
    assert lc.power_te == pytest.approx(scale ** 2 * wf.power_te, rel=1e-9)
    assert lc.eta_te == pytest.approx(wf.eta_te, rel=1e-9)


@pytest.mark.parametrize("case, gamma, u_e, ratio", [(3, 0.85, 5.0, 2.0), (6, 0.7, 10.0, 2.0), (6, 0.8, 7.0, 2.0),
                                                     (5, 0.7, 4.0, 2.0)])
def test_the_balance_converges_in_the_harmonics(case, gamma, u_e, ratio):
    """The default K against K + 4: sensed and tip amplitude and frequency within 0.1 %;
    the describing function (K = 1) is far from both here (the harmonics matter)."""
    mech, K = solver.CASES[case], solver._limit_cycle.HARMONICS
    lc, more, one = (solver.limit_cycle(mech, gamma, u_e, limit=1.0, c_ratio=ratio, harmonics=h)
                     for h in (K, K + 4, 1))
    assert lc.success and more.success and (lc.harmonics, more.harmonics) == (K, K + 4)
    assert more.amplitude_sensed == pytest.approx(lc.amplitude_sensed, rel=1e-3)
    assert more.tip_amplitude == pytest.approx(lc.tip_amplitude, rel=1e-3)
    assert more.omega == pytest.approx(lc.omega, rel=1e-3)
    assert abs(one.amplitude_sensed / lc.amplitude_sensed - 1) > 0.02


def test_the_peak_of_a_sum_of_harmonics():
    """_peak (the largest sample of a period, refined by Newton) against brute force on 400001 points
    (whose own error is ~2e-8 here), on random coefficients falling off as 1 / k^0.5..2."""
    from solver._limit_cycle import _peak
    rng, k = np.random.default_rng(0), np.arange(1, 26, 2)
    th = np.linspace(0, 2 * math.pi, 400001)
    for _ in range(20):
        coef = (rng.normal(size=len(k)) + 1j * rng.normal(size=len(k))) / k ** rng.uniform(0.5, 2)
        brute = np.abs((coef[:, None] * np.exp(1j * np.outer(k, th))).real.sum(0)).max()
        assert _peak(coef, k) == pytest.approx(brute, rel=1e-7)
    assert _peak(np.array([3 - 4j]), k[:1]) == 5.0


@pytest.mark.parametrize("harmonics", [0, -1, 2, 4, 65, 2.5, True, "3", None])
def test_bad_harmonics_is_refused(harmonics):
    with pytest.raises(ValueError, match=r"harmonics must be an odd integer in 1\.\.63"):
        solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0, harmonics=harmonics)


@pytest.mark.parametrize("value, match", [("4", "harmonics must be an odd integer in 1..63"),
                                          ("0", "harmonics must be an odd integer in 1..63"),
                                          ("2.5", "argument --harmonics: invalid int value")])
def test_cli_bad_harmonics_one_line_exit_2(value, match):
    code, _, err = cli("limit-cycle", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c-ratio", "2", "--limit", "1",
                       "--harmonics", value)  # 2.5: argparse's own check of the type (the parser's one-line error)
    assert code == 2, err
    assert err.count("\n") == 1 and match in err


def test_a_balance_that_does_not_converge_is_reported(monkeypatch):
    """A failed root solve gives success False, no numbers and a one-line message that says so (scipy's
    messages can span lines); the CLI says it in one line and exits 1 (a numerical failure, not bad input).
    Measured without the patch: of 259 random cycles (60 points of each of 3 seeds, c/c_cr 1.01-6) that
    flag no second mode and are not truncation-sensitive, none fails; the failures seen were all at
    points that flag one of the two."""
    from scipy.optimize import OptimizeResult
    mod = solver._limit_cycle

    def failing(fun, x0, **kw):
        return OptimizeResult(x=x0, success=False, message="The iteration is not making good progress, as\n "
                                                           "measured by the improvement.")

    monkeypatch.setattr(mod, "root", failing)
    lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0)
    assert not lc.success and not lc.exists and lc.amplitude_sensed is None and lc.omega is None
    assert "did not converge" in lc.message and "harmonics=1" in lc.message and "\n" not in lc.message
    assert solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0, harmonics=1).success
    code, _, err = cli("limit-cycle", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c-ratio", "2",
                         "--limit", "1")
    assert code == 1 and err.count("\n") == 1 and "did not converge" in err


def test_tip_over_sensed_amplitude_is_the_onset_waveforms():
    """|f(1)| / |f'(gamma)| of the onset waveform, read off its grid at gamma (case 3: slope),
    for the describing function (harmonics=1); gamma = 1 with displacement sensing (case 6):
    s = v(1), so the peaks are equal for any number of harmonics."""
    mech = solver.CASES[6]
    for h in (1, solver._limit_cycle.HARMONICS):
        lc = solver.limit_cycle(mech, 1.0, 12.0, limit=0.5, c_ratio=1.5, harmonics=h)
        assert lc.tip_amplitude / lc.amplitude_sensed == pytest.approx(1.0, rel=1e-9)  # gamma = 1: s = v(1)
    lc3 = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=1.5, harmonics=1)
    _, wf3 = solver.waveform(solver.CASES[3], 0.85, 5.0)
    k = int(round(0.85 * (len(wf3.u) - 1)))
    assert wf3.u[k] == pytest.approx(0.85)
    assert lc3.tip_amplitude / lc3.amplitude_sensed == pytest.approx(abs(wf3.f[-1]) / abs(wf3.df[k]), rel=1e-6)


def test_the_study_end_body_is_the_free_end_and_a_fin_brings_its_own_c_cr():
    """end=EndBody() is end=None field for field; with a fin the cycle balances the fin's c_cr
    (solver.critical with that end body), at its critical frequency, with its mu, j, phi."""
    mech, fin = solver.CASES[3], solver.EndBody(0.02, 1e-5, 0.3)
    free = solver.limit_cycle(mech, 0.85, 5.0, limit=1.0, c_ratio=2.0)
    assert solver.limit_cycle(mech, 0.85, 5.0, limit=1.0, c_ratio=2.0, end=solver.EndBody()) == free
    lc = solver.limit_cycle(mech, 0.85, 5.0, limit=1.0, c_ratio=2.0, end=fin, harmonics=1)
    cp = solver.critical(mech, 0.85, 5.0, end=fin)
    assert cp.kind == "flutter" and abs(cp.c_cr / free.c_cr - 1) > 0.5  # the fin moves c_cr a lot
    assert lc.exists and (lc.mu, lc.j, lc.phi) == (0.02, 1e-5, 0.3)
    assert lc.c_cr == cp.c_cr and lc.omega == cp.omega_cr and lc.c == pytest.approx(2 * cp.c_cr, rel=1e-15)
    assert lc.c * describing_function(abs(lc.c) * lc.amplitude_sensed / lc.limit) == pytest.approx(cp.c_cr,
                                                                                                    rel=1e-12)
    _, wf = solver.waveform(mech, 0.85, 5.0, end=fin)  # m_TE = (1 - phi) m_e: the fin's efficiency
    assert lc.eta_te == pytest.approx(wf.eta_te, rel=1e-9)
    with pytest.raises(TypeError, match="end must be"):
        solver.limit_cycle(mech, 0.85, 5.0, limit=1.0, c_ratio=2.0, end=(0.02, 1e-5, 0.3))


def test_below_c_cr_no_limit_cycle():
    lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=0.8)
    assert not lc.exists and lc.amplitude_sensed is None
    assert lc.message.startswith("no limit cycle") and "decays" in lc.message


def test_second_mode_flag_and_the_simulation_that_takes_it():
    """Case 3 at (0.5, 3): another neutral gain lies between c_cr and 1.5 c_cr; the simulated beam
    oscillates on the other mode, not at the describing function's frequency."""
    mech = solver.CASES[3]
    lc = solver.limit_cycle(mech, 0.5, 3.0, limit=1.0, c_ratio=1.5)
    assert lc.second_mode is not None and abs(lc.c_cr) < abs(lc.second_mode) < abs(lc.c)
    assert "second mode" in lc.message
    sim = solver.simulate(mech.law, 0.5, 3.0, lc.c, limit=1.0, rtol=1e-4)
    assert abs(sim.frequency / lc.omega - 1) > 0.5


#: issue 30's check: (case, gamma, u_e, c / c_cr); not truncation-sensitive, no second mode
#: flagged.  Simulated (degree 16, rtol 1e-4, S = 1, simulate's default t_end) against the harmonic
#: balance (default K = 25) and against the first-harmonic describing function (K = 1): sensed
#: amplitude, frequency, trailing-edge power, as simulated / predicted - 1:
#:                         harmonic balance (K = 25)       describing function (K = 1)
#:   case 3 (1.0, 7)  1.5:  -0.00 %  +0.04 %  -0.01 %       +3.82 %  -2.46 %   +8.8 %
#:                    2.0:  -0.01 %  +0.01 %  +0.01 %       +6.55 %  -4.24 %  +12.9 %
#:   case 5 (0.7, 4)  1.5:  +0.01 %  +0.00 %  +0.02 %       +4.21 %  +1.24 %   +8.8 %
#:                    2.0:  -0.01 %  +0.00 %  +0.01 %       +6.65 %  +2.38 %  +21.2 %
#:   case 5 (1.0, 2)  1.5:  -0.01 %  +0.00 %  +0.00 %       +2.87 %  -0.56 %   -0.7 %
#:                    2.0:  +0.01 %  +0.00 %  +0.01 %       +4.76 %  -0.97 %   +0.8 %
#:   case 6 (1.0, 12) 1.5:  -0.01 %  +1.30 %  +0.54 %       +3.67 %  +0.94 %    +98 %
#:                    2.0:  -0.00 %  +0.24 %  +1.18 %       +4.68 %  -0.31 %   +182 %
#:   case 6 (0.7, 10) 1.5:  +0.31 %  +0.04 %  +1.02 %       +3.01 %  +0.77 %  +11.7 %
#:                    2.0:  -0.16 %  +0.03 %  +0.66 %       +7.81 %  +1.80 %  +26.5 %
#:   case 6 (0.8, 7)  1.5:  +0.07 %  +0.00 %  +0.13 %       +3.04 %  +0.44 %   +3.4 %
#:                    2.0:  -0.33 %  +0.00 %  -0.29 %       +6.43 %  +0.93 %  +12.9 %
#: Case 6 at (1.0, 12): the simulated frequency's fit (extrema after t_end / 2) still holds some of
#: the transient; runs three times longer (fit over the last 20 %) give -0.0001 % and -0.0003 %
#: against the balance.  The power with angle actuation converges slowly in K (+0.6 % at K = 63
#: for case 6 at (1.0, 12), 2.0).
DF_POINTS = [(3, 1.0, 7.0, 1.5), (3, 1.0, 7.0, 2.0), (5, 0.7, 4.0, 1.5), (5, 0.7, 4.0, 2.0), (5, 1.0, 2.0, 1.5),
             (5, 1.0, 2.0, 2.0), (6, 1.0, 12.0, 1.5), (6, 1.0, 12.0, 2.0), (6, 0.7, 10.0, 1.5), (6, 0.7, 10.0, 2.0),
             (6, 0.8, 7.0, 1.5), (6, 0.8, 7.0, 2.0)]


@pytest.mark.slow
@pytest.mark.parametrize("case, gamma, u_e, ratio", DF_POINTS)
def test_simulation_settles_on_the_harmonic_balances_cycle(case, gamma, u_e, ratio):
    """Issue 30's tolerances on amplitude and frequency; the trailing-edge power (the sum of the
    harmonics' powers) within 2 % of the simulation's (the describing function misses it by up
    to +182 %)."""
    mech = solver.CASES[case]
    lc = solver.limit_cycle(mech, gamma, u_e, limit=1.0, c_ratio=ratio)
    assert lc.exists and lc.success and lc.second_mode is None and lc.truncation_sensitive is False
    sim = solver.simulate(mech.law, gamma, u_e, lc.c, limit=1.0, rtol=1e-4)
    assert sim.success and sim.settled, sim.message
    assert sim.amplitude_sensed == pytest.approx(lc.amplitude_sensed, rel=0.05)
    assert sim.frequency == pytest.approx(lc.omega, rel=0.02)
    assert sim.power_te == pytest.approx(lc.power_te, rel=0.02)


@pytest.mark.slow
def test_the_balance_with_an_end_body_meets_the_simulation():
    """A tip mass (mu = 0.05) on case 5 at (1, 2), c = 2 c_cr: the end body enters the beam's
    response; the simulation with the same end body agrees to 1e-3 (measured: ~2e-5)."""
    mech, fin = solver.CASES[5], solver.EndBody(0.05, 0.0, 0.0)
    lc = solver.limit_cycle(mech, 1.0, 2.0, limit=1.0, c_ratio=2.0, end=fin)
    assert lc.exists and lc.success and lc.second_mode is None and lc.truncation_sensitive is False
    sim = solver.simulate(mech.law, 1.0, 2.0, lc.c, limit=1.0, mu=0.05, rtol=1e-4)
    assert sim.success and sim.settled, sim.message
    assert sim.amplitude_sensed == pytest.approx(lc.amplitude_sensed, rel=1e-3)
    assert sim.frequency == pytest.approx(lc.omega, rel=1e-3)
    assert sim.power_te == pytest.approx(lc.power_te, rel=1e-3)
    assert sim.tip_amplitude == pytest.approx(lc.tip_amplitude, rel=1e-3)


BEAM = ("--length", "0.2", "--width", "0.02", "--thickness", "1e-3", "--youngs-modulus", "2e6",
        "--beam-density", "1100", "--fluid-density", "1000", "--flow-speed", "0.1")


def test_cli_limit_cycle_json_keys_and_verify():
    code, out, err = cli("limit-cycle", "--case", "5", "--gamma", "1.0", "--ue", "2", "--c-ratio", "1.5",
                         "--limit", "1", "--verify", "--json", process=True)
    assert code == 0, err
    d = json.loads(out)
    for k in ("c_cr", "omega", "amplitude_sensed", "tip_amplitude", "thrust_te", "power_te", "eta_te",
              "second_mode", "simulated_amplitude_sensed", "simulated_frequency"):
        assert k in d
    assert d["simulated_frequency"] == pytest.approx(d["omega"], rel=0.02)


def test_cli_limit_cycle_in_si_units():
    """A 0.05 N m motor on the README's beam: S = T_max L / EI, the cycle in mm, N and W."""
    code, out, err = cli("limit-cycle", "--case", "3", "--gamma", "0.85", "--c-ratio", "2",
                           "--torque-limit", "0.05", *BEAM, "--json")
    assert code == 0, err
    d = json.loads(out)
    beam = solver.dimensional(0.2, 0.02, 1e-3, 2e6, 1100, 1000, 0.1)
    assert d["limit"] == pytest.approx(0.05 * 0.2 / beam.EI, rel=1e-12)
    assert d["u_e"] == pytest.approx(beam.u_e) and d["beta"] == pytest.approx(beam.beta)
    assert d["tip_amplitude_mm"] == pytest.approx(d["tip_amplitude"] * 200.0, rel=1e-12)
    scale = beam.m_e * 0.2 ** 2 / beam.time_scale ** 2
    assert d["thrust_te_n"] == pytest.approx(d["thrust_te"] * scale, rel=1e-12)


def test_cli_dimensional_converts_limits():
    code, out, err = cli("dimensional", *BEAM, "--torque-limit", "0.05", "--json")
    assert code == 0, err
    beam = solver.dimensional(0.2, 0.02, 1e-3, 2e6, 1100, 1000, 0.1)
    assert json.loads(out)["limit"] == pytest.approx(0.05 * 0.2 / beam.EI, rel=1e-12)
    code, out, _ = cli("dimensional", *BEAM, "--angle-limit", "0.3", "--json")
    assert json.loads(out)["limit"] == 0.3
    code, _, err = cli("dimensional", *BEAM, "--angle-limit", "-1")
    assert code == 2 and "angle must be a finite number > 0" in err


@pytest.mark.parametrize("args, match", [
    (("--c-ratio", "0.8", "--limit", "1"), "no limit cycle"),
    (("--c-ratio", "2", "--limit", "0"), "limit must be a number > 0"),
    (("--c-ratio", "2"), "give --limit"),
    (("--c-ratio", "2", "--limit", "inf"), "limit must be finite"),
    (("--c", "-3", "--limit", "1"), "mechanism's sign"),
])
def test_cli_limit_cycle_bad_input_one_line_exit_2(args, match):
    code, _, err = cli("limit-cycle", "--case", "3", "--gamma", "0.85", "--ue", "5", *args)
    assert code == 2, err
    assert err.count("\n") == 1 and match in err


def test_a_cycle_beyond_small_deflections_is_flagged():
    """S large against the beam (S = 7.5, a 0.05 N m motor on the README's beam): the tip
    amplitude exceeds SMALL_DEFLECTION L and the message says the size is an extrapolation."""
    lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=7.5, c_ratio=2.0)
    assert lc.tip_amplitude > solver._limit_cycle.SMALL_DEFLECTION
    assert "beyond the small deflections" in lc.message
    small = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=0.05, c_ratio=2.0)
    assert small.tip_amplitude < 0.1 and "small deflections" not in small.message
