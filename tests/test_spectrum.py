"""Tests of the spectra: natural frequencies, flow limits, eigenvalues (docs/model.md sections 3-4).

Provenance of every reference value is given next to it.  Values printed by the
solver are never used as expected values.
"""
import numpy as np
import pytest
from scipy.optimize import brentq

import solver
from laws import BETA, LAW_IDS, LAWS
from solver import Law
from solver._det import char_function, gain_of

# docs/model.md section 4, "Natural frequencies ... These are checks, to 3 significant
# figures".  Kept as strings so that the tolerance is half a unit of the last
# quoted digit (1037 is quoted with 4 digits, 50.0 with 3).
PINNED_MODEL = ["0", "15.4", "50.0", "104", "178", "272", "386", "519", "672", "844", "1037"]
CANTILEVER_MODEL = ["3.52", "22.0", "61.7", "121", "200", "299", "417", "555", "713", "891"]


def _half_unit(quoted: str) -> float:
    """Half a unit of the last digit of a quoted number ("15.4" -> 0.05, "104" -> 0.5)."""
    return 0.5 * 10.0 ** (-len(quoted.split(".")[1]) if "." in quoted else 0)


def pinned_exact(k):
    """Independent: omega = lambda^2 with tan(lambda) = tanh(lambda) (pinned-free
    Euler-Bernoulli beam), one root lambda in (j pi, j pi + pi/2) for j = 1..k."""
    # tan - tanh times 2 cos cosh e^-x (no poles, no overflow): same roots
    gs = lambda x: np.sin(x) * (1 + np.exp(-2 * x)) - np.cos(x) * (1 - np.exp(-2 * x))
    return np.array([brentq(gs, j * np.pi + 1e-9, j * np.pi + np.pi / 2 - 1e-9,
                            xtol=1e-15, rtol=1e-15) ** 2 for j in range(1, k + 1)])


def cantilever_exact(k):
    """Independent: omega = lambda^2 with 1 + cos(lambda) cosh(lambda) = 0 (clamped-free),
    one root lambda in (j pi, (j+1) pi) for j = 0..k-1; solved as cos + 1/cosh = 0."""
    g = lambda x: np.cos(x) + 1.0 / np.cosh(x)
    return np.array([brentq(g, j * np.pi + 1e-9, (j + 1) * np.pi - 1e-9,
                            xtol=1e-15, rtol=1e-15) ** 2 for j in range(k)])


# --------------------------------------------------------------------------- natural frequencies

def test_exact_references_are_sane():
    """The independent root finders reproduce textbook values (lambda_1 = 3.9266, 1.8751)."""
    assert abs(np.sqrt(pinned_exact(1)[0]) - 3.9266) < 1e-4  # Blevins, pinned-free
    assert abs(np.sqrt(cantilever_exact(1)[0]) - 1.8751) < 1e-4  # Blevins, clamped-free


@pytest.mark.parametrize("bc, quoted, count", [("pinned", PINNED_MODEL, 11),
                                               ("cantilever", CANTILEVER_MODEL, 10)])
def test_natural_frequencies_model_md(bc, quoted, count):
    nat = solver.natural_frequencies(bc, count)
    assert nat.shape == (count,)
    for k, (w, q) in enumerate(zip(nat, quoted)):
        assert abs(w - float(q)) <= _half_unit(q), (bc, k, w, q)


@pytest.mark.parametrize("bc, count", [("pinned", 11), ("cantilever", 10)])
def test_natural_frequencies_exact(bc, count):
    nat = solver.natural_frequencies(bc, count)
    if bc == "pinned":
        assert nat[0] == 0.0  # rigid rotation f = u (analytic)
        exact = pinned_exact(count - 1)
        np.testing.assert_allclose(nat[1:], exact, rtol=1e-9)
    else:
        np.testing.assert_allclose(nat, cantilever_exact(count), rtol=1e-9)



@pytest.mark.parametrize("bc", ["pinned", "cantilever"])
def test_natural_frequencies_numpy_integer_count(bc):
    # a numpy integer count (e.g. from an array) is taken as the int it is; the disk cache
    # keys on it as JSON, which refused np.int64 (found by test_fuzz)
    nat = solver.natural_frequencies(bc, np.int64(7))
    np.testing.assert_array_equal(nat, solver.natural_frequencies(bc, 7))
    law = Law("moment" if bc == "pinned" else "angle", "slope")
    ev = solver.eigenvalues(law, 0.5, 2.0, c=0.0, count=np.int64(4), n=np.int64(48))
    assert len(ev.omega) == 4

# --------------------------------------------------------------------------- flow limits

@pytest.mark.parametrize("bc, expected", [("pinned", 8.99), ("cantilever", 18.12)])
def test_flow_limit_model_md(bc, expected):
    # docs/model.md section 4: flow alone destabilises at u_e = 8.99 / 18.12 (beta = 0.9822)
    fl = solver.flow_limit(bc)
    assert fl.bc == bc and fl.beta == BETA
    assert abs(fl.u_e_cr - expected) <= 0.005
    assert fl.omega_cr > 0


@pytest.mark.parametrize("bc", ["pinned", "cantilever"])
def test_flow_limit_against_collocation(bc):
    """Independent method (collocation + determinant polish, no continuation): at c = 0
    the beam is stable 0.05 below the flow limit and unstable 0.05 above."""
    fl = solver.flow_limit(bc)
    law = Law("moment", "slope") if bc == "pinned" else Law("angle", "slope")
    # count = 6 covers Re(omega) beyond the crossing frequency (used only to choose count)
    below = solver.eigenvalues(law, 0.5, fl.u_e_cr - 0.05, 0.0, count=6)
    above = solver.eigenvalues(law, 0.5, fl.u_e_cr + 0.05, 0.0, count=6)
    assert below.success and above.success
    assert np.all(below.omega.imag >= -1e-9), below.omega
    assert np.any(above.omega.imag < -1e-6), above.omega
    # the unstable eigenvalue above the limit is close to the reported crossing frequency
    w = above.omega[np.argmin(above.omega.imag)]
    assert abs(w.real - fl.omega_cr) < 0.05 * fl.omega_cr


@pytest.mark.parametrize("bc, law, stable_again, unstable_again", [
    ("cantilever", Law("angle", "slope"), 19.05, 21.70), ("pinned", Law("moment", "slope"), 10.21, 12.03)])
def test_beam_restabilises_above_the_flow_limit(bc, law, stable_again, unstable_again):
    """Above the flow limit the c = 0 beam is stable again for a while (docs/model.md section 4):
    the loci in u_e cross back (sense +1), and collocation (an independent method, no
    continuation) finds every eigenvalue decaying inside that window and one growing on either
    side.  Cantilever: least-damped eigenvalue Im omega -0.22 at u_e 18.5, +1.06 at 20."""
    _, crossings = solver.flow_loci(bc, 25.0)
    back = min((x for x in crossings if x.sense > 0), key=lambda x: x.value)
    again = min((x for x in crossings if x.sense < 0 and x.value > back.value), key=lambda x: x.value)
    assert back.value == pytest.approx(stable_again, abs=0.005)
    assert again.value == pytest.approx(unstable_again, abs=0.005)
    for u_e, stable in ((back.value - 0.05, False), ((back.value + again.value) / 2, True),
                        (again.value + 0.05, False)):
        ev = solver.eigenvalues(law, 0.5, u_e, 0.0, count=8)
        assert ev.success and (np.all(ev.omega.imag > -1e-9) if stable else np.any(ev.omega.imag < -1e-6)), \
            (u_e, ev.omega)
    if bc == "cantilever":
        least = lambda u: min(solver.eigenvalues(law, 0.5, u, 0.0, count=8).omega.imag)
        assert least(18.5) == pytest.approx(-0.2217, abs=2e-3) and least(20.0) == pytest.approx(1.0559, abs=2e-3)
        # what the code does there: unstable without feedback only where the beam is; an
        # ordinary critical point in the stable window
        assert solver.critical(solver.CASES[4], 0.8, 18.5).kind == "unstable_without_feedback"
        cp = solver.critical(solver.CASES[4], 0.8, 20.0)
        assert cp.kind == "flutter" and cp.c_cr == pytest.approx(-0.2469, abs=1e-3) and cp.mode == "2"
    else:
        cp = solver.critical(solver.CASES[3], 0.5, 11.0)
        assert cp.kind == "flutter" and cp.mode == "0-1"


# --------------------------------------------------------------------------- eigenvalues()

def _draws(seed=20240611, count=12):
    rng = np.random.default_rng(seed)
    for i in range(count):
        law = LAWS[i % len(LAWS)]
        gamma = rng.uniform(0.1, 1.0)
        u_e = rng.uniform(0.1, 15.0)
        # order of magnitude of the law's gains (gain_bound / 100), both signs
        c = rng.uniform(-3.0, 3.0) * solver.gain_bound(law) / 100
        yield law, float(gamma), float(u_e), float(c)


DRAWS = list(_draws())


@pytest.mark.parametrize("law, gamma, u_e, c", DRAWS,
                         ids=[f"{d[0].actuation[:2]}{d[0].sensing[:2]}-{i}" for i, d in enumerate(DRAWS)])
def test_eigenvalues_collocation_agrees_with_determinant(law, gamma, u_e, c):
    ev = solver.eigenvalues(law, gamma, u_e, c)
    assert ev.success, ev.message
    assert ev.max_rel_change < 1e-6
    assert ev.omega.shape == (10,)
    assert np.all(ev.omega.real >= 0)
    # each returned omega is a root of det Z / V: |F(w)| tiny next to |F| at w (1 + 1e-3)
    for w in ev.omega:
        if abs(w) < 1e-8:  # rigid rotation of moment-curvature (analytic: omega = 0 always)
            assert law.actuation == "moment" and law.sensing == "curvature"
            continue
        here = abs(char_function(np.array([w]), law, gamma, u_e, BETA, c)[0])
        off = abs(char_function(np.array([w * (1 + 1e-3)]), law, gamma, u_e, BETA, c)[0])
        assert here <= 1e-6 * off, (w, here, off)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_eigenvalues_at_rest_are_natural_frequencies(law):
    """At u_e = 0, c = 0 the spectrum is the pinned-free / cantilever one (exact roots)."""
    ev = solver.eigenvalues(law, 0.6, 0.0, 0.0, count=8)
    assert ev.success
    w = np.sort(ev.omega.real)
    np.testing.assert_allclose(ev.omega.imag, 0.0, atol=1e-8)
    if law.actuation == "moment":
        # analytic: the rigid rotation is a double root at omega = 0 (omega and -omega)
        assert np.sum(np.abs(ev.omega) < 1e-8) >= 1
        w = w[w > 1e-8]
        np.testing.assert_allclose(w, pinned_exact(len(w)), rtol=1e-9)
    else:
        np.testing.assert_allclose(w, cantilever_exact(8), rtol=1e-9)


# --------------------------------------------------------------------------- symmetry

@pytest.mark.parametrize("seed, law", list(enumerate(LAWS)), ids=LAW_IDS)
def test_gain_of_mirror_symmetry(seed, law):
    """docs/model.md: the system is real, so c(-conj w) = conj(c(w)) (D_a, D_b mirror alike)."""
    rng = np.random.default_rng(100 + seed)
    for _ in range(4):
        gamma, u_e = rng.uniform(0.1, 1.0), rng.uniform(0.0, 20.0)
        mag = 10 ** rng.uniform(-2, 3, 40)
        w = mag * np.exp(1j * rng.uniform(-np.pi, np.pi, 40))
        left = gain_of(-np.conj(w), law, gamma, u_e, BETA)
        right = np.conj(gain_of(w, law, gamma, u_e, BETA))
        np.testing.assert_allclose(left, right, rtol=1e-10)


@pytest.mark.parametrize("law", LAWS, ids=LAW_IDS)
def test_eigenvalue_set_mirror_symmetric(law):
    """Eigenvalues on the imaginary axis are returned with Re exactly 0 or positive, and the
    characteristic function vanishes at the mirror image -conj(w) of every eigenvalue."""
    gamma, u_e, c = 0.7, 4.0, 0.5 * solver.gain_bound(law) / 100
    ev = solver.eigenvalues(law, gamma, u_e, c, count=6)
    for w in ev.omega:
        if abs(w) < 1e-8:
            continue
        m = -np.conj(w)
        here = abs(char_function(np.array([m]), law, gamma, u_e, BETA, c)[0])
        off = abs(char_function(np.array([m * (1 + 1e-3)]), law, gamma, u_e, BETA, c)[0])
        assert here <= 1e-6 * off
