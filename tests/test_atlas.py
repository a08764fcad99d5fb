"""The shipped atlas: complete, verified, on the grid the issue asks for, and right; the shipped
loci in u_e at c = 0 of its beta: a fresh computation, verified.

Reference: the per-point `critical` (independent of the vectorised sweep that
wrote the atlas) at randomly drawn atlas points; for the loci in u_e, the function that
computes them for any other beta (solver.atlas_flow_loci, the dashboard's) and the flow
limit without feedback (solver.flow_limit, located independently).
"""
import json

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


def test_shipped_flow_loci_are_a_fresh_computation():
    """The shipped loci in u_e at c = 0 (precomputed/flow) equal atlas_flow_loci, the function the
    dashboard calls for another beta, computed now (with this session's empty solver cache)."""
    beta, shipped = solver.load_shipped_flow()
    assert beta == solver.BETA_REF and set(shipped) == set(solver._atlas.FLOW_BEAMS)
    fresh = solver.atlas_flow_loci(beta)
    for bc, (loci, crossings) in fresh.items():
        got_loci, got_crossings = shipped[bc]
        assert [(lo.mode, lo.end, lo.on_axis) for lo in got_loci] == [(lo.mode, lo.end, lo.on_axis) for lo in loci]
        for a, b in zip(got_loci, loci):
            np.testing.assert_allclose(a.values, b.values, rtol=1e-12, atol=0)
            np.testing.assert_allclose(a.omega, b.omega, rtol=1e-9, atol=1e-9)
        assert [(x.mode, x.sense) for x in got_crossings] == [(x.mode, x.sense) for x in crossings]
        np.testing.assert_allclose([x.value for x in got_crossings], [x.value for x in crossings], rtol=1e-9)
        np.testing.assert_allclose([x.omega for x in got_crossings], [x.omega for x in crossings], atol=1e-9)
        # the flow limit of the beam without feedback (docs/model.md: solver.flow_limit) is among them
        limit = solver.flow_limit(bc, beta)
        assert min(abs(x.value - limit.u_e_cr) for x in got_crossings if x.destabilising) < 1e-6 * limit.u_e_cr


def test_flow_loci_damaged_or_of_another_format_fail_loudly(tmp_path):
    import shutil
    folder = shutil.copytree(solver._atlas.FLOW_DIR, tmp_path / "flow")
    assert solver.load_flow(folder)[0] == solver.BETA_REF
    data = folder / "loci_u_e.json"
    data.write_text(data.read_text().replace("0.9", "0.8", 1))
    with pytest.raises(solver.AtlasError, match="fails its checksum"):
        solver.load_flow(folder)
    (folder / "manifest.json").write_text('{"format": "beam-flutter-atlas", "version": 2}')
    with pytest.raises(solver.AtlasError, match="flow loci format .* is not 'beam-flutter-flow-loci'"):
        solver.load_flow(folder)
    with pytest.raises(solver.AtlasError, match="cannot read the flow loci manifest"):
        solver.load_flow(tmp_path / "nowhere")


def test_atlas_flow_command_writes_what_is_shipped(tmp_path):
    """`python -m solver atlas --flow --out DIR` writes a flow-loci folder that loads to the
    shipped loci (the solver's cache makes it quick after the test above)."""
    from support import cli
    code, out, err = cli("atlas", "--flow", "--out", str(tmp_path / "flow"), "--json")
    assert code == 0, err
    assert json.loads(out) == {"out": str(tmp_path / "flow"), "part": "flow"}
    beta, written = solver.load_flow(tmp_path / "flow")
    _, shipped = solver.load_shipped_flow()
    assert beta == solver.BETA_REF
    for bc in shipped:
        assert [lo.mode for lo in written[bc][0]] == [lo.mode for lo in shipped[bc][0]]
        for a, b in zip(written[bc][0], shipped[bc][0]):
            np.testing.assert_allclose(a.omega, b.omega, rtol=1e-9, atol=1e-9)
    code, _, err = cli("atlas", "--flow", "--beta", "1.5", "--out", str(tmp_path / "bad"))
    assert code == 2 and "beta" in err and not (tmp_path / "bad").exists()
