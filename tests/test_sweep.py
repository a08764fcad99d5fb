"""Sweeps: agreement with the per-point method, finer scans, cache, Dask, file formats.

Reference values: the per-point `critical(method="neutral")` (itself checked
against `tracking` and collocation in test_critical.py), a 4x finer omega scan,
and analytic limits (divergence of angle/displacement/+ at c = 1/gamma, where
the rigid rotation f = u solves the static problem).
"""
import csv
import dataclasses
import hashlib
import io
import json

import numpy as np
import pytest

import solver
from solver import _engine, _io
from solver._io import AtlasError, from_npz_bytes, load_atlas, save_atlas, to_npz_bytes, write_sweep
from solver._laws import Mechanism
from solver._runner import run_sweep

MECHS = [solver.CASES[1], solver.CASES[3], Mechanism("moment", "slope", "-"),
         Mechanism("angle", "displacement", "+"), solver.CASES[6], solver.CASES[2]]


def _grid(m):
    g0, g1 = solver.gamma_domain(m.sensing)
    u0, u1 = solver.u_e_domain(m.actuation)
    # includes u_e above the flow limit (9.0 > 8.99 pinned, 19.0 > 18.12 cantilever)
    return np.round(np.linspace(g0, g1, 4), 10), np.round(np.array([u0 + 0.4, 0.5 * (u0 + u1), u1]), 10)


@pytest.fixture(scope="module")
def swept():
    out = {}
    for m in MECHS:
        g, u = _grid(m)
        out[m.key] = solver.sweep([m], g, u)[m.key]
    return out


@pytest.mark.parametrize("m", MECHS, ids=lambda m: m.key)
def test_sweep_matches_per_point(swept, m):
    r = swept[m.key]
    for i, g in enumerate(r.gamma):
        for j, u in enumerate(r.u_e):
            p = solver.critical(m, float(g), float(u))
            assert r.kind[i, j] == p.kind, (g, u)
            if p.c_cr is None:
                assert np.isnan(r.c_cr[i, j])
                continue
            assert r.c_cr[i, j] == pytest.approx(p.c_cr, rel=1e-8, abs=1e-12), (g, u)
            assert r.omega_cr[i, j] == pytest.approx(p.omega_cr, rel=1e-8, abs=1e-10), (g, u)
            assert r.mode[i, j] == p.mode
            if p.kind == "flutter":
                assert r.band[i, j] == p.band
                cp, wf = solver.waveform(m, float(g), float(u))
                assert r.eta[i, j] == pytest.approx(wf.eta, rel=2e-3)
                assert r.k_bar[i, j] == pytest.approx(wf.k_bar, rel=2e-3)
                assert r.positive_thrust[i, j] == wf.positive_thrust


def test_kinds_present(swept):
    # u_e = 9.0 is above the pinned flow limit 8.99 (docs/model.md): no stable state without feedback
    assert (swept[solver.CASES[1].key].kind[:, -1] == "unstable_without_feedback").all()
    assert (swept[solver.CASES[1].key].c_cr[:, -1] == 0).all()
    # moment/slope/-: the rigid rotation diverges as soon as c < 0
    r = swept["moment/slope/-"]
    assert (r.kind[:, :-1] == "divergence").all() and (r.c_cr[:, :-1] == 0).all()


def test_static_divergence_at_one_over_gamma(swept):
    r = swept["angle/displacement/+"]
    div = r.kind == "divergence"
    assert div.any()
    gam = np.broadcast_to(r.gamma[:, None], r.kind.shape)
    np.testing.assert_allclose(r.c_cr[div], 1 / gam[div], rtol=1e-9)


@pytest.mark.parametrize("m", [solver.CASES[1], solver.CASES[4], solver.CASES[5]], ids=lambda m: m.key)
def test_no_missed_crossing_with_4x_finer_scan(monkeypatch, m):
    g, u = _grid(m)
    coarse = solver.sweep([m], g, u[:2])[m.key]
    base = _engine.scan_grid

    def finer(law, branches, end=None):
        w = base(law, branches, end)
        s = np.sqrt(np.concatenate([[0.0], w]))
        return np.linspace(s[1], s[-1], 4 * len(w)) ** 2

    monkeypatch.setattr(_engine, "scan_grid", finer)
    fine = solver.sweep([m], g, u[:2])[m.key]
    assert np.array_equal(coarse.kind, fine.kind)
    np.testing.assert_allclose(coarse.c_cr, fine.c_cr, rtol=1e-9, equal_nan=True)


def test_npz_bytes_roundtrip(swept):
    r = swept[solver.CASES[6].key]
    back = from_npz_bytes(to_npz_bytes(r))
    assert np.array_equal(back.c_cr, r.c_cr, equal_nan=True)
    assert np.array_equal(back.kind, r.kind) and np.array_equal(back.mode, r.mode)
    np.testing.assert_allclose(back.eta, r.eta, rtol=1e-6, equal_nan=True)  # float32 storage


def test_write_formats(tmp_path, swept):
    one = {k: swept[k] for k in [solver.CASES[6].key]}
    write_sweep(one, tmp_path / "a.json", "json")
    d = json.loads((tmp_path / "a.json").read_text())
    r = one[solver.CASES[6].key]
    assert d["gamma"] == r.gamma.tolist() and d["u_e"] == r.u_e.tolist()
    assert len(d["c_cr"]) == len(r.gamma) and len(d["c_cr"][0]) == len(r.u_e)
    for key in ("c_cr", "omega_cr", "kind", "eta"):
        assert key in d
    two = {k: swept[k] for k in [solver.CASES[6].key, solver.CASES[1].key]}
    write_sweep(two, tmp_path / "b.json", "json")
    d = json.loads((tmp_path / "b.json").read_text())
    assert set(two) <= set(d) and "c_cr" in d[solver.CASES[1].key]
    assert d[solver.CASES[1].key]["c_cr"][0][-1] == 0.0  # unstable_without_feedback column
    write_sweep(two, tmp_path / "c.csv", "csv")
    lines = (tmp_path / "c.csv").read_text().splitlines()
    assert lines[0].startswith("actuation,sensing,sign,gamma,u_e,c_cr")
    assert len(lines) == 1 + sum(r.c_cr.size for r in two.values())
    write_sweep(two, tmp_path / "d.npz", "npz")
    with np.load(tmp_path / "d.npz", allow_pickle=False) as z:
        assert "angle_displacement_minus__c_cr" in z.files


#: the per-point fields of SweepResult (everything but the grid and its metadata)
POINT_FIELDS = tuple(f.name for f in dataclasses.fields(solver.SweepResult)
                     if f.name not in ("mechanism", "gamma", "u_e", "beta", "branches", "fallbacks", "mu", "j", "phi"))


def _expected(r, name, i, j):
    """The value a file must hold, in the conventions of `critical` (None where undefined)."""
    if getattr(r, name) is None:  # not computed
        return None
    v, flutter = getattr(r, name)[i, j], r.kind[i, j] == "flutter"
    if name in ("band", "positive_thrust"):
        return (int(v) if name == "band" else bool(v)) if flutter else None
    if name in ("kind", "mode"):
        return str(v) or None
    if name == "truncation_sensitive":
        return bool(v)
    return float(v) if np.isfinite(v) else None


def _subgrid(r, *masks):
    """r on the rows and columns of the first point of each mask."""
    points = [np.argwhere(m)[0] for m in masks]
    rows, cols = sorted({p[0] for p in points}), sorted({p[1] for p in points})
    return dataclasses.replace(r, gamma=r.gamma[rows], u_e=r.u_e[cols],
                               **{f: getattr(r, f)[np.ix_(rows, cols)] for f in POINT_FIELDS
                                  if getattr(r, f) is not None})


def test_every_format_reads_back_every_field(tmp_path, swept):
    """csv, json and npz, read back without our code, hold every field of every point."""
    assert set(POINT_FIELDS) == set(_io.SWEEP_FIELDS)
    key = "angle/curvature/+"  # from the shipped atlas: points of kind none and flutter with drag
    r = solver.load_shipped_atlas([key])[key]
    m = solver.CASES[4]  # with truncation_sensitive
    swept = {**swept, key: _subgrid(r, r.kind == "none", (r.kind == "flutter") & ~r.positive_thrust),
             m.key: solver.sweep([m], [0.4, 0.8], [2.0, 6.0], truncation=True)[m.key]}
    assert {getattr(r, f) is None for r in swept.values() for f in _io.OPTIONAL} == {True, False}
    kinds = {str(k) for r in swept.values() for k in r.kind.ravel()}
    assert {"flutter", "divergence", "unstable_without_feedback", "none"} <= kinds
    flutter = np.concatenate([r.positive_thrust[r.kind == "flutter"] for r in swept.values()])
    assert flutter.any() and not flutter.all()  # both signs of the thrust are written

    write_sweep(swept, tmp_path / "s.csv", "csv")
    text = (tmp_path / "s.csv").read_text()
    assert "np." not in text and "nan" not in text.lower()
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == sum(r.kind.size for r in swept.values())
    boolean = {"true": True, "false": False}.__getitem__
    parse = {"kind": str, "mode": str, "band": int, "positive_thrust": boolean, "truncation_sensitive": boolean}
    seen = set()
    for row in rows:
        r = swept[f"{row['actuation']}/{row['sensing']}/{row['sign']}"]
        i, j = r.gamma.tolist().index(float(row["gamma"])), r.u_e.tolist().index(float(row["u_e"]))
        seen.add((r.mechanism.key, i, j))
        for name in POINT_FIELDS:
            got = None if row[name] == "" else parse.get(name, float)(row[name])
            assert got == _expected(r, name, i, j), (r.mechanism.key, i, j, name, row[name])
    assert len(seen) == len(rows)

    for key, r in swept.items():
        write_sweep({key: r}, tmp_path / "s.json", "json")
        d = json.loads((tmp_path / "s.json").read_text())
        assert d["mechanism"] == key and d["beta"] == r.beta
        assert d["gamma"] == r.gamma.tolist() and d["u_e"] == r.u_e.tolist()
        for name in POINT_FIELDS:
            assert d[name] == (None if getattr(r, name) is None else  # a field not computed: one null
                               [[_expected(r, name, i, j) for j in range(len(r.u_e))]
                                for i in range(len(r.gamma))]), (key, name)
    for group in (["moment/slope/-", solver.CASES[3].key], list(swept)):  # one grid / several
        write_sweep({k: swept[k] for k in group}, tmp_path / "m.json", "json")
        d = json.loads((tmp_path / "m.json").read_text())
        assert ("gamma" in d) == (len({swept[k].gamma.tobytes() + swept[k].u_e.tobytes() for k in group}) == 1)
        for k in group:
            r = swept[k]
            assert d[k]["gamma"] == r.gamma.tolist() and d[k]["u_e"] == r.u_e.tolist()
            for name in POINT_FIELDS:
                assert d[k][name] == (None if getattr(r, name) is None else
                                      [[_expected(r, name, i, j) for j in range(len(r.u_e))]
                                       for i in range(len(r.gamma))]), (k, name)

    write_sweep(swept, tmp_path / "s.npz", "npz")
    with np.load(tmp_path / "s.npz", allow_pickle=False) as z:
        kind_names = z["kinds"].tolist()
        assert kind_names == ["none", "flutter", "divergence", "unstable_without_feedback", "failed"]
        for key, r in swept.items():
            a = {n.split("__", 1)[1]: z[n] for n in z.files if n.startswith(_io._stem(key) + "__")}
            assert set(a) == {"gamma", "u_e", *(f for f in POINT_FIELDS if getattr(r, f) is not None)}
            assert np.array_equal(a["gamma"], r.gamma) and np.array_equal(a["u_e"], r.u_e)
            assert np.array(kind_names)[a["kind"]].tolist() == r.kind.tolist()
            assert np.array_equal(a["band"], np.where(r.kind == "flutter", r.band, 0))  # 0: undefined
            assert a["mode"].tolist() == r.mode.tolist()
            assert np.array_equal(a["positive_thrust"], r.positive_thrust & (r.kind == "flutter"))
            for name in ("c_cr", "omega_cr"):  # float64
                assert np.array_equal(a[name], getattr(r, name), equal_nan=True), name
            if "truncation_sensitive" in a:
                assert np.array_equal(a["truncation_sensitive"], r.truncation_sensitive)
            for name in ("eta", "k_bar", "psf", "wave_speed", "eta_star", "thrust_te", "power_te", "eta_te"):
                if name in a:  # float32
                    assert a[name].dtype == np.float32
                    assert np.array_equal(a[name], getattr(r, name).astype(np.float32), equal_nan=True), name


def test_atlas_roundtrip_and_checksum(tmp_path, swept):
    folder = save_atlas({k: swept[k] for k in list(swept)[:2]}, tmp_path / "atlas", solver.__version__)
    loaded = load_atlas(folder)
    assert set(loaded) == set(list(swept)[:2])
    f = next(folder.glob("*.npz"))
    data = bytearray(f.read_bytes())
    data[len(data) // 2] ^= 0xFF
    f.write_bytes(bytes(data))
    with pytest.raises(AtlasError, match="checksum"):
        load_atlas(folder)
    f.unlink()
    with pytest.raises(AtlasError, match="missing"):
        load_atlas(folder)


def test_atlas_version_2_fields_and_version_1_still_read(tmp_path):
    """A version-2 atlas keeps thrust_te, power_te, eta_te, truncation_sensitive; a version-1
    atlas (the same files without them) loads with these fields None, never as numbers."""
    m = solver.CASES[3]
    r = solver.sweep([m], [0.5, 0.85], [3.0, 5.0], truncation=True)[m.key]
    folder = save_atlas({m.key: r}, tmp_path / "v2", solver.__version__)
    manifest = json.loads((folder / "manifest.json").read_text())
    assert manifest["version"] == 2
    back = load_atlas(folder)[m.key]
    np.testing.assert_allclose(back.eta_te, r.eta_te, rtol=1e-6, equal_nan=True)  # float32
    np.testing.assert_allclose(back.thrust_te, r.thrust_te, rtol=1e-6, equal_nan=True)
    assert np.array_equal(back.truncation_sensitive, r.truncation_sensitive)
    # the same atlas written as version 1: drop the new arrays, fix checksum and version
    entry = manifest["mechanisms"][m.key]
    f = folder / entry["path"]
    with np.load(f, allow_pickle=False) as z:
        old = {k: z[k] for k in z.files if k not in ("thrust_te", "power_te", "eta_te",
                                                       "truncation_sensitive")}
    np.savez_compressed(f, **old)
    entry["sha256"] = hashlib.sha256(f.read_bytes()).hexdigest()
    manifest["version"] = 1
    (folder / "manifest.json").write_text(json.dumps(manifest))
    v1 = load_atlas(folder)[m.key]
    assert v1.eta_te is None and v1.thrust_te is None and v1.power_te is None
    assert v1.truncation_sensitive is None
    assert np.array_equal(v1.c_cr, r.c_cr, equal_nan=True)
    write_sweep({m.key: v1}, tmp_path / "v1.json", "json")  # absent fields are null, not numbers
    d = json.loads((tmp_path / "v1.json").read_text())
    assert d["eta_te"] is None and d["truncation_sensitive"] is None and d["eta"] is not None
    manifest["version"] = 3
    (folder / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(AtlasError, match="version 1 or 2"):
        load_atlas(folder)


def test_cache_resume_and_corruption(tmp_path, monkeypatch):
    monkeypatch.setenv("FLUTTER_CACHE_DIR", str(tmp_path / "cache"))
    from solver import _cache, _runner
    monkeypatch.setattr(_cache, "_cache", None)
    m = solver.CASES[4]
    g = np.round(np.linspace(0.2, 0.9, _runner.CHUNK_ROWS + 2), 10)
    u = np.array([3.0, 7.0])
    calls = []
    real = _runner._task
    monkeypatch.setattr(_runner, "_task", lambda *a: calls.append(a) or real(*a))
    first = run_sweep([m], g, u, workers=1)[m.key]
    n_chunks = len(calls)
    assert n_chunks == 2  # CHUNK_ROWS + 2 rows
    again = run_sweep([m], g, u, workers=1)[m.key]
    assert len(calls) == n_chunks  # everything from the cache
    assert np.array_equal(first.c_cr, again.c_cr, equal_nan=True)
    # damage one stored chunk: it is recomputed, not trusted
    cache = _cache._open()
    key = next(k for k in cache.iterkeys() if "sweep-chunk" in k)
    cache.set(key, b"not an npz file")
    third = run_sweep([m], g, u, workers=1)[m.key]
    assert len(calls) == n_chunks + 1
    assert np.array_equal(first.c_cr, third.c_cr, equal_nan=True)


def test_dask_local_cluster_identical():
    distributed = pytest.importorskip("distributed")
    m = [solver.CASES[6], solver.CASES[3]]
    g = np.round(np.linspace(0.3, 1.0, 7), 10)
    u = np.array([2.0, 6.0])
    local = run_sweep(m, g, u, workers=1, use_cache=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, host="127.0.0.1",
                                  dashboard_address=None, processes=True) as cluster:
        remote = run_sweep(m, g, u, scheduler=cluster.scheduler_address, use_cache=False)
    for k in local:
        for f in ("c_cr", "omega_cr", "eta", "psf"):
            assert np.array_equal(getattr(local[k], f), getattr(remote[k], f), equal_nan=True)
        assert np.array_equal(local[k].kind, remote[k].kind)


def test_sweep_input_errors():
    with pytest.raises(ValueError, match="gamma"):
        solver.sweep([solver.CASES[1]], [0.0, 0.5], [1.0])
    with pytest.raises(ValueError, match="u_e"):
        solver.sweep([solver.CASES[1]], [0.5], [0.0])
    with pytest.raises(ValueError, match="workers"):
        run_sweep([solver.CASES[1]], [0.5], [1.0], workers=0)
