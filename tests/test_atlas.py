"""The shipped atlas: complete, verified, on the grid the issue asks for, and right.

Reference: the per-point `critical` (independent of the vectorised sweep that
wrote the atlas) at randomly drawn atlas points.
"""
import numpy as np
import pytest

import solver
from solver._atlas import ATLAS_DIR


@pytest.fixture(scope="module")
def atlas():
    return solver.load_shipped_atlas()


def test_all_mechanisms_on_reference_grid(atlas):
    assert set(atlas) == {m.key for m in solver.all_mechanisms()}
    for key, r in atlas.items():
        m = r.mechanism
        g0, g1 = solver.gamma_domain(m.sensing)
        u0, u1 = solver.u_e_domain(m.actuation)
        assert r.beta == solver.BETA_REF
        assert r.gamma[0] == pytest.approx(g0) and r.gamma[-1] == pytest.approx(g1)
        assert r.u_e[0] == pytest.approx(u0) and r.u_e[-1] == pytest.approx(u1)
        np.testing.assert_allclose(np.diff(r.gamma), 0.01, atol=1e-9)
        np.testing.assert_allclose(np.diff(r.u_e), 0.1, atol=1e-9)
        assert r.c_cr.shape == (len(r.gamma), len(r.u_e))
        assert not (r.kind == "failed").any(), key
        flutter = r.kind == "flutter"
        assert np.isfinite(r.c_cr[flutter]).all() and (r.omega_cr[flutter] > 0).all()
        assert (np.sign(r.c_cr[flutter]) == m.s).all()


def test_small_enough_for_git():
    total = sum(p.stat().st_size for p in ATLAS_DIR.iterdir())
    assert total < 8 * 2 ** 20


@pytest.mark.parametrize("seed", range(3))
def test_atlas_points_match_per_point_critical(atlas, seed):
    rng = np.random.default_rng(seed)
    keys = sorted(atlas)
    for key in rng.choice(keys, size=4, replace=False):
        r = atlas[key]
        i, j = rng.integers(len(r.gamma)), rng.integers(len(r.u_e))
        p = solver.critical(r.mechanism, float(r.gamma[i]), float(r.u_e[j]))
        assert r.kind[i, j] == p.kind, (key, r.gamma[i], r.u_e[j])
        if p.c_cr is not None:
            assert r.c_cr[i, j] == pytest.approx(p.c_cr, rel=1e-8, abs=1e-12)
            assert r.omega_cr[i, j] == pytest.approx(p.omega_cr, rel=1e-8, abs=1e-10)
            assert r.mode[i, j] == p.mode
