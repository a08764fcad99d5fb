"""Dashboard unit tests: selection/URL, data access, every figure builder and callback, called directly.

A tiny atlas (two mechanisms on 7x6 and 6x6 grids) is generated once per session.
Reference values come from docs/model.md (case 3 at gamma = 0.85, u_e = 5: Omega_cr = 3.94,
c_cr = 2.28) or from the solver itself (the app must show the solver's numbers unchanged).
"""
from __future__ import annotations

import dataclasses
import json
import math
import time

import numpy as np
import plotly.graph_objects as go
from plotly.utils import PlotlyJSONEncoder
import pytest
from dash import Patch, no_update
from dash.exceptions import PreventUpdate

import solver
from app import beam3d, controls, figures, flow, layout, point, surfaces
from app import data as app_data
from app.common import Context, point_token, view_of
from app.data import Data, Surface, band_edges, decode_sweep, encode_sweep, surface_grid
from app.query import DEFAULT, Point, Selection, from_controls, parse_query, to_query
from support import wait_until

CASE3, CASE6 = solver.CASES[3], solver.CASES[6]


@pytest.fixture(scope="session")
def atlas_dir(tiny_atlas):
    return tiny_atlas


@pytest.fixture(scope="session")
def data(atlas_dir, tmp_path_factory):
    return Data(atlas_dir, tmp_path_factory.mktemp("app-cache"))


class FakeBeams:
    def __init__(self):
        self.calls = []

    def show(self, session, wave, compare=None):
        self.calls.append((session, wave, compare))


@pytest.fixture
def ctx(data):
    """A fresh app context on the shared data with a fake 3D view."""
    return Context(data, FakeBeams())


@pytest.fixture(scope="session")
def point3(data):
    """Critical point and loci of case 3 at the docs/model.md check point (computed once)."""
    return data.compute_point(Point(CASE3, 0.85, 5.0, solver.BETA_REF))


def _sel(**kw):
    return {**DEFAULT.to_dict(), **kw}


def _progress_log():
    log = []
    return log, log.append


# --- query: URL <-> selection ---------------------------------------------------------------

def test_defaults_without_query():
    for q in (None, "", "?"):
        assert parse_query(q) == (DEFAULT, [])


@pytest.mark.parametrize("search, expected", [
    ("?case=6&gamma=0.5&u_e=12", Selection("angle", "displacement", "-", 0.5, 12.0)),
    ("?actuation=angle&sensing=slope&sign=%2B&gamma=1&u_e=19", Selection("angle", "slope", "+", 1.0, 19.0)),
    ("?actuation=moment&sensing=curvature&sign=+&gamma=0.3", Selection("moment", "curvature", "+", 0.3)),
    ("?case=3&beta=0.5", Selection(beta=0.5)),
    ("?case=3&mode=2&c=1.25", Selection(mode="2", c=1.25)),
    ("?case=3&mode=0-1", Selection(mode="0-1")),
    ("?case=3&gamma=0.853&u_e=5.04", Selection(gamma=0.853, u_e=5.04)),  # as written, off the slider steps
    ("?case=3&gamma=0.7538123456789012", Selection(gamma=0.7538123456789012)),  # a continuous optimum
    ("?case=3&tab=u_e&pick=pinned,2,4.5", Selection(tab="u_e", pick="pinned,2,4.5")),
])
def test_parse_query(search, expected):
    sel, msgs = parse_query(search)
    assert (sel, msgs) == (expected, [])
    assert parse_query(to_query(sel)) == (sel, [])  # the canonical URL reproduces the view


@pytest.mark.parametrize("search, match", [
    ("?case=3&gamma=0.05", r"gamma must be a number in \[0.1, 1\] for slope sensing, got '0.05'; using the "
                           "nearest bound 0.1"),
    ("?case=3&mode=99", r"mode 99 is not a branch of the pinned beam of moment/slope/\+ \(k = 0..10"),
    ("?case=6&mode=0", r"mode 0 is not a branch of the cantilever beam"),
    ("?case=3&tab=x", "tab must be one of c, u_e"),
    ("?case=3&pick=pinned,2", "pick must be bc,mode,u_e"),
    ("?case=9", "case must be an integer in 1..6"),
    ("?case=abc", "case must be an integer in 1..6"),
    ("?case=3&gamma=7", r"gamma must be a number in \[0.1, 1\] for slope sensing"),
    ("?case=5&gamma=0.1", r"gamma must be a number in \[0.3, 1\] for displacement"),
    ("?case=3&gamma=nan", "gamma must be a number"),
    ("?case=3&u_e=-1", r"u_e must be a number in \[0.1, 9\] for moment actuation"),
    ("?case=3&u_e=1e400", "u_e must be a number"),
    ("?case=3&beta=1.5", r"beta must be a number in \[1e-06, 1\)"),
    ("?case=3&beta=1e-7", r"beta must be a number in \[1e-06, 1\)"),
    ("?case=3&beta=x", "beta must be a number"),
    ("?case=3&mode=<script>", "mode must be a branch label"),
    ("?case=3&mode=2&c=inf", "c must be a number"),
    ("?case=3&c=2", "c without mode ignored"),
    ("?case=3&zzz=1", "unknown URL query key 'zzz'"),
    ("?case=3&case=4", "given twice"),
    ("?actuation=moment", "a mechanism needs actuation"),
    ("?case=3&sign=-", "not both"),
    ("?" + "a=1&" * 40, "too many fields"),
    ("?case=3&gamma=" + "1" * 3000, "longer than"),
])
def test_bad_query_gives_message_and_defaults(search, match):
    sel, msgs = parse_query(search)
    assert any(__import__("re").search(match, m) for m in msgs), msgs
    g0, g1 = solver.gamma_domain(sel.sensing)
    assert g0 <= sel.gamma <= g1 and 0 < sel.beta < 1
    if "gamma=0.05" in search:
        assert sel.gamma == 0.1  # the nearest bound, not the default 0.85


def test_to_query_names_case_or_mechanism():
    assert to_query(DEFAULT) == "?case=3&gamma=0.85&u_e=5"
    q = to_query(Selection("angle", "slope", "+", 0.5, 10.0, 0.5, "3", -0.125))
    assert q == "?actuation=angle&sensing=slope&sign=%2B&gamma=0.5&u_e=10&beta=0.5&mode=3&c=-0.125"


@pytest.mark.parametrize("args", [
    (object(), None, None, None, None, None, None),
    (None, ["moment"], {}, 3, "x", [1], {"a": 1}),
    ("7", "moment", "slope", "+", 0.5, 5.0, 0.9),
    (None, "moment", "slope", "?", True, False, None),
])
def test_from_controls_never_raises_on_garbage(args):
    sel, msgs = from_controls(*args)
    assert isinstance(sel, Selection) and msgs


def test_from_controls_clamps_point_to_new_domain():
    sel, msgs = from_controls(6, None, None, None, 0.1, 9.0, solver.BETA_REF)  # slope -> displacement
    assert (sel.gamma, sel.u_e, msgs) == (0.3, 9.0, [])
    sel, msgs = from_controls(3, None, None, None, 0.9, 19.0, solver.BETA_REF)  # angle -> moment
    assert (sel.u_e, msgs) == (9.0, [])


# --- data --------------------------------------------------------------------------------------

def test_atlas_surface_and_point(data):
    r, source = data.surface(CASE3.key, solver.BETA_REF)
    assert source == "atlas" and r.c_cr.shape == (7, 6)
    pt = data.atlas_point(Point(CASE3, 0.85, 5.0, solver.BETA_REF))
    assert pt["kind"] == "flutter" and pt["source"] == "atlas"
    assert pt["omega_cr"] == pytest.approx(3.94, rel=5e-3) and pt["c_cr"] == pytest.approx(2.28, rel=5e-3)
    assert data.atlas_point(Point(CASE3, 0.86, 5.0, solver.BETA_REF)) is None  # not a grid node
    assert data.atlas_point(Point(CASE3, 0.85, 5.0, 0.5)) is None  # another beta
    assert data.surface(solver.CASES[1].key, solver.BETA_REF) == (None, "")  # not in the atlas


def test_surface_and_point_carry_the_trailing_edge_fields(data, point3):
    """The te fields reach the page's records unchanged: against solver.waveform at the node (an
    independent evaluation of the mode shape at u = 1) and the atlas' own arrays."""
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    raw = data.atlas_surface(CASE3.key, solver.BETA_REF)
    np.testing.assert_array_equal(r.eta_te, raw.eta_te)
    np.testing.assert_array_equal(r.thrust_te, raw.thrust_te)
    assert r.truncation_sensitive is None  # the tiny atlas was swept without the check
    pt = data.atlas_point(Point(CASE3, 0.85, 5.0, solver.BETA_REF))
    _, wf = solver.waveform(CASE3, 0.85, 5.0)
    for k in ("eta_te", "thrust_te", "power_te"):
        assert pt[k] == pytest.approx(getattr(wf, k), rel=1e-5)  # float32 in the atlas
        assert point3["critical"][k] == pytest.approx(getattr(wf, k), rel=1e-9)
    # the check point: the study's eta = 6.1, but no thrust at the free end (thrust_te < 0, eta_te < 0)
    assert pt["eta"] > 1 and pt["thrust_te"] < 0 < pt["power_te"] and pt["eta_te"] < 0
    assert pt["truncation_sensitive"] is None
    assert dict(point.metrics_rows(pt))["η_te"] == f"{pt['eta_te']:.4g}"
    shipped = Surface.of(solver.load_shipped_atlas()[solver.CASES[1].key])
    assert shipped.truncation_sensitive.dtype == bool and shipped.truncation_sensitive.shape == shipped.c_cr.shape


def test_missing_atlas_is_reported(tmp_path):
    d = Data(tmp_path / "nowhere", tmp_path / "cache")
    atlas, msg = d.atlas()
    assert atlas is None and "not available" in msg and "computed" in msg
    assert d.surface(CASE3.key, solver.BETA_REF) == (None, "")


def test_sweep_json_round_trip(data):
    r = data.atlas_surface(CASE6.key, solver.BETA_REF)
    back = decode_sweep(json.loads(json.dumps(encode_sweep(r))))
    for f in ("c_cr", "omega_cr", "eta", "psf", "thrust_te", "power_te", "eta_te"):
        np.testing.assert_array_equal(getattr(back, f), getattr(r, f))
    assert (back.kind == r.kind).all() and (back.mode == r.mode).all()
    assert back.truncation_sensitive is None  # not computed stays not computed
    checked = dataclasses.replace(r, truncation_sensitive=np.arange(r.c_cr.size).reshape(r.c_cr.shape) % 3 == 0)
    back = decode_sweep(json.loads(json.dumps(encode_sweep(checked))))
    np.testing.assert_array_equal(back.truncation_sensitive, checked.truncation_sensitive)


def test_memo_is_json_and_survives_damage(data):
    data.memo_set({"a": [1, 2]}, "test", 1)
    assert data.memo_get("test", 1) == {"a": [1, 2]}
    data.memo().set(data._memo_key("test", 2), "{not json")
    assert data.memo_get("test", 2) is None


def test_memo_values_are_kept_decoded_while_their_text_is_unchanged(data):
    first = data.memo_set({"a": [1, 2]}, "test", 3)
    got = data.memo_get("test", 3)
    assert got == first and data.memo_get("test", 3) is got  # decoded once, the same object again
    data.memo().set(data._memo_key("test", 3), json.dumps({"a": [3]}))  # e.g. another worker's
    assert data.memo_get("test", 3) == {"a": [3]}
    data.memo().set(data._memo_key("test", 3), "{damaged")  # the stored text decides, not the copy
    assert data.memo_get("test", 3) is None and data.discarded("test", 3)
    for n in range(app_data.DECODED + 2):  # bounded: the oldest copies go
        data.memo_set({"n": n}, "test-many", n)
        data.memo_get("test-many", n)
    assert len(data._decoded) == app_data.DECODED


def test_point_is_memoised(data, point3):
    assert data.point(Point(CASE3, 0.85, 5.0, solver.BETA_REF)) == json.loads(json.dumps(point3))
    crit = point3["critical"]
    assert crit["kind"] == "flutter" and crit["omega_cr"] == pytest.approx(3.94, rel=5e-3)
    assert {lc["mode"] for lc in point3["loci"]} >= {str(k) for k in range(11)}


def test_surface_grid_is_the_atlas_grid():
    """A surface computed on demand has the shipped atlas' resolution (issue 10), on the domain."""
    atlas = solver.load_shipped_atlas()
    for m in solver.all_mechanisms():
        g, u = surface_grid(m)
        assert (g[0], g[-1]) == solver.gamma_domain(m.sensing)
        assert (u[0], u[-1]) == solver.u_e_domain(m.actuation) and np.all(np.diff(u) > 0)
        assert np.array_equal(g, atlas[m.key].gamma) and np.array_equal(u, atlas[m.key].u_e)


def test_band_edges_are_the_natural_frequencies():
    assert band_edges("pinned")[:3] == pytest.approx([0.0, 15.4, 50.0], abs=0.05)
    assert band_edges("cantilever")[:3] == pytest.approx([0.0, 3.52, 22.0], abs=0.05)


# --- figure builders -------------------------------------------------------------------------

def _trace(fig, name):
    return next(t for t in fig["data"] if t.get("name") == name)


def test_frequency_map(data):
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    fig = surfaces.frequency_map(r, band_edges("pinned"), "t")
    go.Figure(fig)  # validated by plotly
    heat = _trace(fig, "flutter")
    assert heat["type"] == "heatmap" and heat["z"]["dtype"] == "f4"  # typed arrays, float32
    assert "c<sub>cr</sub>" in heat["hovertemplate"] and "Ω<sub>cr</sub>" in heat["hovertemplate"]
    assert "band Π" in heat["hovertemplate"] and "mode k = %{text}" in heat["hovertemplate"]
    i, j = 5, 3  # gamma = 0.85, u_e = 5: the docs/model.md check point, flutter in band 1, mode 0
    custom = figures.untyped(heat["customdata"])
    assert custom[i, j, 1] == pytest.approx(r.omega_cr[i, j], rel=1e-6)
    assert custom[i, j, 2] == r.band[i, j] and heat["text"][i][j] == r.mode[i, j]
    np.testing.assert_array_equal(figures.untyped(heat["x"]), r.u_e)  # the grid exactly (float64)
    kinds = _trace(fig, "kind: unstable_without_feedback")
    assert "unstable without feedback<extra>" in kinds["hovertemplate"]  # words, not codes
    np.testing.assert_array_equal(np.isfinite(figures.untyped(kinds["z"])), r.kind == "unstable_without_feedback")
    names = [t.get("name") for t in fig["data"]]
    assert "unstable without feedback" in names  # u_e = 9 is past the flow limit 8.99
    assert any(n.startswith("band boundary Π<sub>j</sub>") for n in names)
    labels = {a["text"] for a in fig["layout"]["annotations"]}
    assert "Π<sub>1</sub>" in labels and labels <= {f"Π<sub>{j}</sub>" for j in range(1, 12)}
    assert fig["layout"]["uirevision"] and fig["layout"]["xaxis"]["title"]["text"].startswith("u<sub>e</sub>")
    assert fig["layout"]["meta"] == {"marker": "map"}  # the selected point is drawn by the browser


def _assert_polylines_cover(r, edges):
    """band_segments' polylines, cut at every lattice corner they pass, are exactly `edges`
    (each once); returns their x."""
    ue_edges = np.r_[r.u_e[0], (r.u_e[1:] + r.u_e[:-1]) / 2, r.u_e[-1]]
    g_edges = np.r_[r.gamma[0], (r.gamma[1:] + r.gamma[:-1]) / 2, r.gamma[-1]]
    x, y = (figures.untyped(a).astype(float) for a in surfaces.band_segments(r))
    cut = []
    for line in np.split(np.c_[x, y], np.nonzero(np.isnan(x))[0]):
        line = line[np.isfinite(line[:, 0])]
        if not len(line):  # after the last NaN
            continue
        pts = [(int(np.argmin(np.abs(g_edges - b))), int(np.argmin(np.abs(ue_edges - a)))) for a, b in line]
        assert len(pts) >= 2
        for p, q in zip(pts, pts[1:]):
            assert p[0] == q[0] or p[1] == q[1]  # along a lattice line
            axis = 0 if p[1] == q[1] else 1
            lo, hi = sorted((p[axis], q[axis]))
            for k in range(lo, hi):
                a = (k, p[1]) if axis == 0 else (p[0], k)
                b = (k + 1, p[1]) if axis == 0 else (p[0], k + 1)
                cut.append((a, b))
    assert len(cut) == len(set(cut)) and set(cut) == edges
    return x


def test_band_boundaries_and_labels(data):
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    flutter = r.kind == "flutter"
    band = np.where(flutter, r.band, 0)
    changes = int(np.sum((band[:, 1:] > 0) & (band[:, :-1] > 0) & (band[:, 1:] != band[:, :-1]))
                  + np.sum((band[1:] > 0) & (band[:-1] > 0) & (band[1:] != band[:-1])))
    edges = surfaces.band_edges_of(r)
    assert len(edges) == changes > 0
    _assert_polylines_cover(r, edges)
    big = Surface.of(solver.load_shipped_atlas()[CASE3.key])  # the atlas's: ~2,000 cell edges
    big_edges = surfaces.band_edges_of(big)
    x = _assert_polylines_cover(big, big_edges)
    assert len(x) < len(big_edges)  # joined: fewer vertices than the pieces' 3 each
    for j, u, g in surfaces.band_labels(r):  # each label sits on its band
        i, k = list(r.gamma).index(g), list(r.u_e).index(u)
        assert flutter[i, k] and r.band[i, k] == j


def test_frequency_map_marks_divergence(data, tmp_path):
    res = solver.sweep([solver.Mechanism("moment", "slope", "-")], np.array([0.5, 1.0]), np.array([1.0, 9.0]))
    r = Surface.of(next(iter(res.values())))
    fig = surfaces.frequency_map(r, band_edges("pinned"))
    squares = {t["name"]: t["marker"]["color"] for t in fig["data"] if t.get("mode") == "markers"}
    assert squares["divergence"] != squares["unstable without feedback"]


def test_stability_surface(data):
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    fig = surfaces.stability_surface(r)
    assert fig["data"][0]["type"] == "scatter3d" and fig["data"][1]["type"] == "surface"
    assert fig["layout"]["uirevision"] == "stability" and fig["layout"]["scene"]["camera"]["eye"]["z"] > 0
    np.testing.assert_array_equal(figures.untyped(fig["data"][1]["z"]), np.abs(r.c_cr).astype(np.float32))
    big = Surface.of(next(iter(solver.load_shipped_atlas().values())))  # 91 x 90 nodes and more
    sub = surfaces.stability_surface(big)["data"][1]
    x, y, z = (figures.untyped(sub[k]) for k in ("x", "y", "z"))
    assert len(x) <= surfaces.SURFACE_NODES + 1 and len(y) <= surfaces.SURFACE_NODES + 1
    assert (x[0], x[-1], y[0], y[-1]) == (big.u_e[0], big.u_e[-1], big.gamma[0], big.gamma[-1])
    i, j = list(big.gamma).index(y[1]), list(big.u_e).index(x[1])  # nodes of the grid, exact values
    assert z[1, 1] == np.float32(abs(big.c_cr[i, j])) or not np.isfinite(z[1, 1])
    assert fig["layout"]["meta"]["zmax"] == pytest.approx(np.nanmax(np.abs(r.c_cr)))


@pytest.mark.parametrize("key", [solver.CASES[3].key, solver.CASES[1].key, "moment/slope/-"])
def test_stability_map(key):
    """|c_cr| on every node of the shipped atlas: log10 on one colour scale (flutter and
    divergence), c_cr = 0 and the kinds without one in the frequency map's kind colours; the
    frequency map's axes; the selected point drawn by the browser (meta.marker)."""
    s = Surface.of(solver.load_shipped_atlas()[key])
    fig = surfaces.stability_map(s, "t")
    fmap = surfaces.frequency_map(s, band_edges(s.bc))
    for ax in ("xaxis", "yaxis"):
        assert fig["layout"][ax]["range"] == fmap["layout"][ax]["range"]
        assert fig["layout"][ax]["title"] == fmap["layout"][ax]["title"]
    assert fig["layout"]["meta"] == {"marker": "map"} and "scene" not in fig["layout"]
    c = np.abs(s.c_cr)
    covered = np.zeros(c.shape, int)
    scale = [t for t in fig["data"] if t.get("coloraxis") == "coloraxis"]
    for t in scale:
        z, cd = figures.untyped(t["z"]), figures.untyped(t["customdata"])
        on = np.isfinite(z)
        covered += on
        kind = t["name"].split(": ")[1]
        assert np.all(s.kind[on] == kind) and kind in t["hovertemplate"]
        np.testing.assert_allclose(cd[on], c[on], rtol=1e-6)
        np.testing.assert_allclose(z[on], np.log10(c[on]), atol=1e-6)
    for t in fig["data"]:
        if t["name"].startswith("kind: "):
            k = t["name"][6:]
            on = np.isfinite(figures.untyped(t["z"]))
            covered += on
            assert np.all(s.kind[on] == k) and np.all(~(c[on] > 0))
            assert t["colorscale"][0][1] == figures.KIND_COLOURS[k]
    assert np.all(covered == 1)  # every node drawn once
    axis = fig["layout"]["coloraxis"]
    positive = c[np.isfinite(c) & (c > 0)]
    if positive.size:
        assert axis["cmin"] <= np.log10(positive.min()) and axis["cmax"] >= np.log10(positive.max())
        ticks = [float(v) for v in axis["colorbar"]["ticktext"]]
        np.testing.assert_allclose(np.log10(ticks), axis["colorbar"]["tickvals"], atol=1e-12)
    squares = {t["name"] for t in fig["data"] if t.get("mode") == "markers"}
    assert ("unstable without feedback, |c<sub>cr</sub>| = 0" in squares) == bool(np.any(c == 0))
    go.Figure(fig)  # a valid figure (plotly validates every property)


def test_propulsion_maps_and_metrics(data):
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    fig = surfaces.propulsion_maps(r)
    go.Figure(fig)
    eta = _trace(fig, "η")
    assert (eta["zmin"], eta["zmax"]) == (0, 1)
    z = figures.untyped(eta["z"])
    shown = z[np.isfinite(z)]
    assert shown.size and shown.min() >= 0 and shown.max() <= 1  # inside the scale, nothing clipped
    above = np.isfinite(r.eta) & r.positive_thrust & (r.eta > 1)
    assert above.any()  # eta = 6.1 at the check point: marked in its own colour
    marked = _trace(fig, "eta_above_1")
    np.testing.assert_array_equal(np.isfinite(figures.untyped(marked["z"])), above)
    np.testing.assert_array_equal(figures.untyped(_trace(fig, "PSF")["z"]), r.psf.astype(np.float32))
    pt = data.atlas_point(Point(CASE3, 0.85, 5.0, solver.BETA_REF))
    rows = dict(point.metrics_rows(pt))
    assert rows["kind"] == "flutter" and rows["η"] == f"{pt['eta']:.4g}" and rows["PSF"] == f"{pt['psf']:.4g}"
    assert rows["thrust"] in ("positive", "negative (drag)") and rows["source"] == "precomputed atlas"
    assert any("η = 6.14 > 1" in n and "joint" in n for n in point.metrics_notes(pt))
    assert point.metrics_rows(None) == []
    none_rows = dict(point.metrics_rows({"kind": "none", "c_cr": None, "eta": float("nan")}))
    assert none_rows["c_cr"] == "—" and none_rows["η"] == "—" and none_rows["thrust"] == "—"
    assert "η_te" in rows and rows["η_te"] == f"{pt['eta_te']:.4g}"
    drag = {"kind": "flutter", "eta": -18.0, "positive_thrust": False, "eta_star": None}
    assert any("drag" in n for n in point.metrics_notes(drag))
    assert any(n.startswith("η* is empty") for n in point.metrics_notes(drag))


def test_propulsion_offers_the_trailing_edge_efficiency(data):
    """eta_te as a choice: its own hidden trace group; <= 1 wherever thrust_te > 0 (the identity
    P_te - F_te U = (U/4)|i Omega f(1) + U f'(1)|^2), so nothing of it is marked above 1 there;
    thrust_te <= 0 marked as such; the study's eta shown by default."""
    r, _ = data.surface(CASE3.key, solver.BETA_REF)
    fig = surfaces.propulsion_maps(r)
    group = lambda g: [t for t in fig["data"] if (t.get("meta") or {}).get("group") == g]
    assert all(t["visible"] for t in group("eta")) and not any(t["visible"] for t in group("eta_te"))
    te = next(t for t in group("eta_te") if t["type"] == "heatmap" and t["name"] == "η<sub>te</sub>")
    z = figures.untyped(te["z"])
    pos = np.isfinite(r.eta_te) & (r.thrust_te > 0)
    assert pos.any() and np.all(r.eta_te[pos] <= 1 + 1e-6)
    np.testing.assert_array_equal(np.isfinite(z), pos & (r.eta_te >= 0))
    names = {t["name"] for t in group("eta_te")}
    assert "eta_te_eta_above_1" not in names  # bounded where it has thrust
    drag = np.isfinite(r.eta_te) & ~(r.thrust_te > 0)
    if drag.any():
        marked = next(t for t in group("eta_te") if t["name"] == "eta_te_negative_thrust")
        np.testing.assert_array_equal(np.isfinite(figures.untyped(marked["z"])), drag)
    titles = fig["layout"]["meta"]["titles"]
    assert fig["layout"]["annotations"][0]["text"] == titles["eta"] and "te" in titles["eta_te"]
    v1 = Surface.of(dataclasses.replace(r.result, eta_te=None, thrust_te=None))
    old = surfaces.propulsion_maps(v1)  # an atlas of format version 1: says so, draws no eta_te
    assert "version 1" in old["layout"]["meta"]["titles"]["eta_te"]
    assert not [t for t in old["data"] if (t.get("meta") or {}).get("group") == "eta_te"]
    assert "≤ 1" in surfaces.EFFICIENCY_WORDS["eta_te"] and "joint" in surfaces.EFFICIENCY_WORDS["eta"]


def test_frequency_map_shades_truncation_sensitive_regions():
    """The shade covers exactly the truncation-sensitive nodes (hidden until the toggle); its legend
    says what it means and the share of the map (case 1: 44.5 % in the table of docs/design.md)."""
    r = Surface.of(solver.load_shipped_atlas()[solver.CASES[1].key])
    fig = surfaces.frequency_map(r, band_edges("pinned"))
    shade = _trace(fig, "truncation-sensitive")
    assert shade["visible"] is False and shade["meta"] == {"group": "truncation"}
    np.testing.assert_array_equal(np.isfinite(figures.untyped(shade["z"])), r.truncation_sensitive)
    legend = next(t for t in fig["data"] if (t.get("meta") or {}).get("group") == "truncation"
                  and t.get("mode") == "markers")
    assert "two more branches" in legend["name"] and "> 1 %" in legend["name"]
    assert f"({100 * r.truncation_sensitive.mean():.1f} % of the map)" in legend["name"]
    assert "44.5 %" in legend["name"]
    unchecked = surfaces.frequency_map(Surface.of(dataclasses.replace(r.result, truncation_sensitive=None)),
                                      band_edges("pinned"))
    assert not any(t.get("name") == "truncation-sensitive" for t in unchecked["data"])
    assert any("no truncation check" in (t.get("name") or "") for t in unchecked["data"])


def test_argand(point3):
    fig = go.Figure(point.argand(point3))  # a dict of plain traces: validated by plotly here
    loci = [t for t in fig.data if t.name and t.name.startswith("k = ")]
    assert len(loci) == len(point3["loci"])
    first = loci[0]
    assert first.customdata[0][1] == point3["loci"][0]["mode"]
    assert first.customdata[-1][0] == point3["loci"][0]["c"][-1]
    starts = next(t for t in fig.data if t.name == "c = 0")
    assert len(starts.x) >= 11 and set(starts.text) >= {str(k) for k in range(11)}
    star = next(t for t in fig.data if t.name == "critical c<sub>cr</sub>")
    assert star.x[0] == pytest.approx(point3["critical"]["omega_cr"], rel=1e-6)
    assert star.customdata[0][0] == pytest.approx(point3["critical"]["c_cr"], rel=1e-9)
    assert point.argand(None)["layout"]["annotations"][0]["text"] == "no loci"
    sample = point.nearest_sample(point3, "1", 1.0)
    fig2 = go.Figure(point.argand(point3, sample))
    ring = fig2.layout.shapes[point.INSPECTED]
    assert ring.name == "inspected" and ring.visible and ring.xsizemode == "pixel"
    assert (ring.xanchor, ring.yanchor) == (sample[0].real, sample[0].imag)
    assert fig.layout.shapes[point.INSPECTED].visible is False  # nothing inspected: hidden
    assert all(t.name != "inspected" for t in fig2.data)  # not a trace: moving it redraws no locus
    colours = {}
    for t in fig.data:  # one colour per branch on every segment; the legend in branch order
        if t.name and t.name.startswith("k = "):
            assert colours.setdefault(t.name, t.line.color) == t.line.color == t.marker.color
    assert len(set(colours.values())) == len(colours)
    ranks = [t.legendrank for t in fig.data if t.name and t.name.startswith("k = ") and t.showlegend]
    assert ranks == sorted(ranks)


def _label_boxes(anns, xr, yr, w, h):
    """The labels' boxes in px (x0, x1, y0, y1; y up from the plot's bottom) in a plot area w x h."""
    out = []
    for a in anns:
        px = (a["x"] - xr[0]) / (xr[1] - xr[0]) * w + a["xshift"]
        width = point._label_width(a["text"])
        x0 = {"left": px, "right": px - width, "center": px - width / 2}[a["xanchor"]]
        cy = (a["y"] - yr[0]) / (yr[1] - yr[0]) * h
        out.append((x0, x0 + width, cy - point.LABEL_H / 2, cy + point.LABEL_H / 2))
    return out


def test_argand_labels_apart_inside_at_every_width(point3):
    """The Argand diagram's labels (point.place_labels) meet no other label and stay inside the plot
    area at its smallest size and wider, for the loci of a point and for points crowded together
    (as at a fin's point, where the c = 0 eigenvalues gather near the crossing)."""
    fig = point.argand(point3)
    xr, yr = fig["layout"]["xaxis"]["range"], fig["layout"]["yaxis"]["range"]
    crowd = [(0.5 + 0.01 * k, 0.5 + 0.004 * (k % 3), str(k), "black") for k in range(9)]
    crowd.insert(4, (0.52, 0.5, "c<sub>cr</sub> = 0.03478", "red"))
    cases = [(fig["layout"]["annotations"], xr, yr), (point.place_labels(crowd, [0, 1], [0, 1]), [0, 1], [0, 1])]
    assert {a["text"] for a in cases[0][0]} >= {"c<sub>cr</sub> = " + f"{point.critical_crossing(point3)['c']:.4g}"}
    assert len(cases[1][0]) == len(crowd)  # every crowded label has a place
    # the diagram's markers as drawn (their size and outline, px): no label covers one
    drawn = [(x, y, t["marker"]["size"] + t["marker"].get("line", {}).get("width", 0))
             for t in fig["data"] if t.get("mode") == "markers" for x, y in zip(t["x"], t["y"])]
    assert len(drawn) > len(point3["loci"]) // 2  # the c = 0 circles at least, and the star
    for (anns, xr, yr), marks in zip(cases, (drawn, [])):
        for w in (point.LABEL_AREA[0], 200.0, 400.0, 1000.0):
            for h in (point.LABEL_AREA[1], 307.0):
                boxes = _label_boxes(anns, xr, yr, w, h)
                for b in boxes:
                    assert b[0] >= 0 and b[1] <= w and b[2] >= 0 and b[3] <= h, (w, h, b)
                for i, a in enumerate(boxes):
                    for b in boxes[i + 1:]:
                        apart = min(a[1], b[1]) <= max(a[0], b[0]) or min(a[3], b[3]) <= max(a[2], b[2])
                        assert apart, (w, h, a, b)
                for x, y, size in marks:
                    mx, my = (x - xr[0]) / (xr[1] - xr[0]) * w, (y - yr[0]) / (yr[1] - yr[0]) * h
                    if not (0 <= mx <= w and 0 <= my <= h):
                        continue  # off the view
                    m = (mx - size / 2, mx + size / 2, my - size / 2, my + size / 2)
                    for b in boxes:
                        apart = min(m[1], b[1]) <= max(m[0], b[0]) or min(m[3], b[3]) <= max(m[2], b[2])
                        assert apart, (w, h, m, b)


def test_nearest_sample_and_crossing(point3):
    x = point.critical_crossing(point3)
    assert x is not None and x["c"] == pytest.approx(point3["critical"]["c_cr"], rel=1e-6)
    w, c, mode = point.nearest_sample(point3, None, None)
    assert (w.real, c, mode) == (x["omega"][0], x["c"], x["mode"])
    lc = next(lc for lc in point3["loci"] if lc["mode"] == "2")
    k = len(lc["c"]) // 2
    w, c, mode = point.nearest_sample(point3, "2", lc["c"][k])
    assert (w, c, mode) == (complex(*lc["omega"][k]), lc["c"][k], "2")
    assert point.nearest_sample(point3, "42", 1.0) is None
    assert point.critical_crossing(None) is None
    assert point.critical_crossing({**point3, "critical": {"c_cr": None}}) is None


def test_flow_argand(data):
    fl = data.compute_flow(solver.BETA_REF)
    fig = go.Figure(flow.flow_argand(fl))
    stars = [t for t in fig.data if t.name == "flow limit"]
    assert len(stars) == 2 and [t.showlegend for t in stars] == [True, False]  # the two beams', one legend entry
    titles = [a.text for a in fig.layout.annotations]  # the limits' u_e under each panel's title
    assert titles[0].endswith(stars[0].text[0].split("=")[1]) and titles[1].endswith(stars[1].text[0].split("=")[1])
    assert float(stars[0].text[0].split("=")[1]) == pytest.approx(8.99, abs=0.01)
    assert float(stars[1].text[0].split("=")[1]) == pytest.approx(18.12, abs=0.01)
    assert flow.flow_argand(None)["layout"]["annotations"][0]["text"] == "no loci"


def test_inspector_figure():
    cp, wf = solver.waveform(CASE3, 0.85, 5.0)
    fig = go.Figure(point.inspector(wf, "label"))  # validated by plotly here
    assert len(fig.data) == 3 + 8 and fig.layout.title.text == "label"
    assert [t.xaxis for t in fig.data[2:4]] == ["x3", "x4"] and fig.layout.xaxis4.range == (0, 1)
    every = (len(wf.u) - 1) // point.PLOT_POINTS
    np.testing.assert_allclose(fig.data[0].y, np.abs(wf.f)[::every])
    np.testing.assert_allclose(fig.data[2].y, wf.dphase[::every])
    np.testing.assert_allclose(fig.data[3 + 2].y, wf.snapshots(8)[2][::every])
    assert fig.data[0].x[-1] == 1.0


def test_placeholder_keeps_marker_traces():
    fig = go.Figure(figures.placeholder("computing", markers=2, height=300))  # a valid figure (plotly checks it)
    assert len(fig.data) == 2 and fig.layout.annotations[0].text == "computing" and fig.layout.height == 300
    assert not fig.layout.xaxis.visible and not fig.layout.yaxis.visible


# --- callbacks (called directly) ---------------------------------------------------------------

def _change(change, current=None, message=None):
    """The controls' callback's outputs (selection, view, surface-key, point-key, message)."""
    return controls.select_view(change, current, message)


def test_selection_sends_only_what_changed(ctx):
    """A locus click changes the selection and its view only: not the keys of the surface and
    the point (no surface and no Argand diagram is sent again), nor an empty message."""
    cur = _sel()
    click = {"points": [{"customdata": [1.5, "2"]}]}
    sel, view, skey, pkey, msg = point.argand_click_view(click, cur)
    assert (sel["mode"], sel["c"]) == ("2", 1.5) and view["query"] == "?case=3&gamma=0.85&u_e=5&mode=2&c=1.5"
    assert view["mode"] == "2" and skey is no_update and pkey is no_update and msg is no_update
    assert all(v is no_update for v in point.argand_click_view(click, sel))  # the same click: nothing moves
    # a message shown is cleared by the next good input, and only then
    bad = point.argand_click_view(None, cur)
    assert bad[4] and bad[0] is no_update
    assert _change({"case": 6}, cur, bad[4])[4] == []
    assert _change({"case": 6}, cur)[4] is no_update
    # a new mechanism: its sliders' ranges in the view; the surface and the point keys change
    out = _change({"case": 5}, cur)
    assert (out[1]["gamma"]["min"], out[1]["gamma"]["max"]) == (0.3, 1.0)  # displacement: [0.3, 1]
    assert out[2] == {"key": solver.CASES[5].key, "beta": solver.BETA_REF} and out[3]["key"] == solver.CASES[5].key
    # a value the selection shows already changes nothing (the page sends none: assets/controls.js)
    assert all(v is no_update for v in _change({"gamma": 0.85}, cur))
    with pytest.raises(PreventUpdate):
        _change("junk", cur)


def test_selection_initial_and_url(ctx):
    out = _change({"url": ""})
    assert out[1]["query"] == "?case=3&gamma=0.85&u_e=5" and out[0] == DEFAULT.to_dict()
    assert out[4] is no_update and out[2] == {"key": CASE3.key, "beta": solver.BETA_REF}
    out = _change({"url": "?case=6&gamma=0.72&u_e=13"}, _sel())
    view = out[1]
    assert view["case"] == 6 and (view["gamma"]["value"], view["u_e"]["value"]) == (0.72, 13.0)
    assert (view["gamma"]["min"], view["gamma"]["max"]) == (0.3, 1.0) and view["query"] == "?case=6&gamma=0.72&u_e=13"
    assert view["mode_options"] == point.mode_options(solver.CASES[6], None) and "0.72" in view["point_text"]
    assert view["gamma"]["marks"] == controls.slider_marks(0.3, 1.0)


@pytest.mark.parametrize("search", ["?case=99", "?gamma=abc&u_e=[1]", "?%00=%ff", "?beta=-1&mode=x"])
def test_selection_bad_url_shows_message_and_defaults(ctx, search):
    out = _change({"url": search})
    assert out[4] and out[0]["actuation"] in solver.ACTUATIONS
    assert parse_query(out[1]["query"])[0] == Selection(**out[0])


def test_selection_of_controls_and_clicks(ctx):
    cur = _sel()
    out = _change({"case": 5}, _sel(gamma=0.2))
    assert out[0]["sensing"] == "displacement" and out[0]["gamma"] == 0.3  # clamped to [0.3, 1]
    out = _change({"sign": "-"}, cur)
    assert out[1]["case"] == "custom" and out[1]["query"] == "?actuation=moment&sensing=slope&sign=-&gamma=0.85&u_e=5"
    out = surfaces.map_click_view({"points": [{"x": 7.0, "y": 0.4}]}, cur)
    assert (out[0]["gamma"], out[0]["u_e"]) == (0.4, 7.0) and out[3]["gamma"] == 0.4
    out = _change({"mode": "3"}, {**cur, "mode": "2", "c": 1.5})
    assert (out[0]["mode"], out[0]["c"]) == ("3", None)
    out = _change({"beta": 0.5}, cur)
    assert out[0]["beta"] == 0.5 and out[2] == {"key": CASE3.key, "beta": 0.5}
    out = _change({"tab": "u_e"}, cur)
    assert out[0]["tab"] == "u_e" and out[2] is no_update and out[3] is no_update
    # "custom" with the mechanism unchanged: the case control is put back (the view is sent)
    out = _change({"case": "custom"}, cur)
    assert out[0] is no_update and out[1]["case"] == 3


def test_selection_keeps_an_off_step_point_exactly(ctx):
    """A design candidate's continuous gamma survives the URL, the other controls and the mode
    picker (only moving its own slider or clicking the map puts it back on the steps)."""
    g = 0.7538123456789012
    cur = _sel(gamma=g)
    out = _change({"u_e": 6.0}, cur)
    assert (out[0]["gamma"], out[0]["u_e"], out[1]["gamma"]["value"]) == (g, 6.0, g)
    assert f"gamma={g!r}" in out[1]["query"] and parse_query(out[1]["query"])[0].gamma == g  # the link: exact
    out = _change({"mode": "2"}, cur)
    assert out[0]["gamma"] == g and out[0]["mode"] == "2"
    out = _change({"sign": "-"}, cur)  # same domain: kept
    assert out[0]["gamma"] == g and out[0]["sign"] == "-"
    out = _change({"case": 5}, cur)  # displacement sensing: [0.3, 1], still inside
    assert out[0]["gamma"] == g
    out = _change({"gamma": 0.76}, cur)  # the user moved gamma's slider: on its steps
    assert out[0]["gamma"] == 0.76
    out = _change({"gamma": 0.7612}, cur)
    assert out[0]["gamma"] == 0.76
    out = _change({"url": f"?case=3&gamma={g!r}&u_e=5"})
    assert out[0]["gamma"] == g and out[1]["gamma"]["value"] == g
    words = controls.point_text(Selection(gamma=g))
    assert "γ = 0.7538123457" in words and "between the sliders' steps" in words and "exact" in words
    assert controls.point_text(Selection()) == "selected: γ = 0.85, uₑ = 5"


@pytest.mark.parametrize("click", [None, {}, {"points": []}, {"points": [{"x": "a", "y": 1}]},
                                   {"points": [{"x": True, "y": 0.5}]}, "junk", {"points": [{"x": 1e9, "y": 0.5}]}])
def test_bad_map_click(ctx, click):
    out = surfaces.map_click_view(click, _sel())
    assert out[4] and out[0] is no_update


@pytest.mark.parametrize("click", [None, {"points": [{"customdata": None}]},
                                   {"points": [{"customdata": ["x", "2"]}]},
                                   {"points": [{"customdata": [1.0, "drop table"]}]},
                                   {"points": [{"customdata": [float("nan"), "2"]}]}])
def test_bad_argand_click(ctx, click):
    out = point.argand_click_view(click, _sel())
    assert out[4] and out[0] is no_update


def test_one_answer_for_the_argand_diagram_and_the_inspector(ctx, point3):
    """A new point sends its diagram with the inspector; a locus click at the same point moves
    the inspected ring only (a Patch: the loci are not sent again); the comparison redraws the
    inspector alone."""
    cur = _sel()
    out = point.point_inspector_view(ctx, cur, None, None)
    assert out[0]["data"] and out[4] == point_token(Selection(**cur)) and out[5]["data"]
    assert "branch k" in str(out[6])
    lc = next(lc for lc in point3["loci"] if lc["mode"] == "2")
    moved = point.point_inspector_view(ctx, _sel(mode="2", c=lc["c"][3]), out[4], None)
    assert isinstance(moved[0], Patch) and all(v is no_update for v in moved[1:5])
    assert moved[7] == {**out[4], "mode": "2", "c": lc["c"][3]} and moved[5]["data"] != out[5]["data"]
    pinned = point.point_inspector_view(ctx, cur, out[4], None, {**cur, "mode": "2", "c": lc["c"][3]},
                                        fired=("compare",))
    assert all(v is no_update for v in pinned[:5]) and pinned[5]["data"]
    with pytest.raises(PreventUpdate):
        point.point_inspector_view(ctx, "junk", None, None)


def test_surfaces_from_atlas(ctx):
    out = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF}, _sel())
    fm, st, pr, status, request = out
    assert fm["data"][0]["type"] == "heatmap" and st["data"][0]["type"] == "heatmap" and request is no_update
    assert "atlas" in str(status)
    s3 = st["surface3d"]  # the 3D surface travels with the |c_cr| map, its pin at the selection
    assert s3["data"][1]["type"] == "surface" and CASE3.key in s3["layout"]["title"]["text"]
    assert s3["data"][0]["x"] == [5.0, 5.0] and s3["data"][0]["y"] == [0.85, 0.85]
    fm2, st2, pr2, *_ = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF},
                                               _sel(gamma=0.4, u_e=7.0))
    assert st2["surface3d"]["data"][0]["y"] == [0.4, 0.4] and s3["data"][0]["y"] == [0.85, 0.85]
    assert fm2 is fm and st2["data"] is st["data"] and st2["surface3d"]["data"][1] is s3["data"][1]  # built once
    r, _ = ctx.data.surface(CASE3.key, solver.BETA_REF)
    fresh = surfaces.frequency_map(r, band_edges("pinned"), f"Critical frequency Ω<sub>cr</sub>(γ, "
                                   f"u<sub>e</sub>):<br>{CASE3.key}")
    assert json.dumps(fresh, cls=PlotlyJSONEncoder) == json.dumps(fm2, cls=PlotlyJSONEncoder)


def test_surfaces_the_page_holds_are_not_sent_again(ctx):
    key = {"key": CASE3.key, "beta": solver.BETA_REF}
    with pytest.raises(PreventUpdate):
        surfaces.surfaces_view(ctx, key, _sel(), [surfaces.cache_name(CASE3.key, solver.BETA_REF)])
    assert surfaces.surfaces_view(ctx, key, _sel(), [surfaces.cache_name(CASE6.key, solver.BETA_REF)])[4] \
        is no_update  # another surface cached: this one is sent


def test_surfaces_request_and_job_for_other_beta(ctx, data):
    sel = _sel(beta=0.5)
    out = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": 0.5}, sel)
    assert out[0]["layout"]["annotations"][0]["text"].startswith("computing") and out[4]["beta"] == 0.5
    log, progress = _progress_log()
    fm, st, pr, status = surfaces.surfaces_job_view(ctx, progress, out[4], sel)
    g, u = ctx.data.surface_grid(CASE3)
    assert fm["data"][0]["z"]["shape"] == f"{len(g)}, {len(u)}"  # the atlas' resolution
    again = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": 0.5}, sel)  # memoised now
    assert again[4] is no_update and "atlas' resolution" in str(again[3])


def test_surfaces_without_atlas_computes(tmp_path, ctx):
    ctx = Context(Data(tmp_path / "missing", tmp_path / "c"), ctx.beams)
    out = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF}, _sel())
    assert out[4] is not None and "not available" in str(out[3])


@pytest.mark.parametrize("fn, args", [
    (surfaces.surfaces_view, (None, None)), (surfaces.surfaces_view, ({"key": "x/y/z", "beta": 2}, _sel())),
    (surfaces.surfaces_view, ({"key": CASE3.key, "beta": 0.9822}, "junk")),
    (surfaces.surfaces_job_view, (print, "junk", _sel())), (point.argand_marker_view, (None, None)),
    (point.point_view, ({"gamma": "x"},)), (point.point_job_view, (print, {"key": 1}, _sel())),
    (point.inspector_view, (None, None, None, None)), (point.metrics_preview_view, (0.85, 5.0, _sel())),
    (flow.flow_view, ({"beta": "a"},)), (flow.flow_job_view, (print, {"beta": 7})),
])
def test_callbacks_reject_bad_payloads_quietly(ctx, fn, args):
    with pytest.raises(PreventUpdate):
        fn(ctx, *args)
    with pytest.raises(PreventUpdate):
        point.pin_view(1, "junk", _sel())


def test_argand_marker_patch(ctx, point3):
    token = {"key": CASE3.key, "gamma": 0.85, "u_e": 5.0, "beta": solver.BETA_REF}
    lc = next(lc for lc in point3["loci"] if lc["mode"] == "2")
    p = point.argand_marker_view(ctx, _sel(mode="2", c=lc["c"][3]), token)
    assert isinstance(p, Patch)
    ops = p.to_plotly_json()["operations"]  # one assignment: the ring, at the sample's eigenvalue
    w = complex(*lc["omega"][3])
    assert [(o["operation"], o["location"]) for o in ops] == [("Assign", ["layout", "shapes", point.INSPECTED])]
    assert (ops[0]["params"]["value"]["xanchor"], ops[0]["params"]["value"]["yanchor"]) == (w.real, w.imag)
    with pytest.raises(PreventUpdate):  # the Argand diagram shown is another point's
        point.argand_marker_view(ctx, _sel(gamma=0.4), token)
    with pytest.raises(PreventUpdate):  # no diagram yet (the first load): it comes with its marker
        point.argand_marker_view(ctx, _sel(mode="2", c=lc["c"][3]), None)


def test_metrics_preview_while_dragging(ctx):
    rows = point.metrics_preview_view(ctx, 0.7, None, _sel())
    pt = ctx.data.atlas_point(Point(CASE3, 0.7, 5.0, solver.BETA_REF))
    assert f"{pt['c_cr']:.4g}" in str(rows)


def test_point_inspector_pin(ctx, data, point3):
    sel = _sel()
    fig, rows, status, request, token = point.point_view(ctx, sel)
    assert request is no_update and token == {"key": CASE3.key, "gamma": 0.85, "u_e": 5.0,
                                              "beta": solver.BETA_REF}
    assert any(t["name"] == "critical c<sub>cr</sub>" for t in fig["data"])
    fig, text, current = point.inspector_view(ctx, sel, token, "a" * 32, None)
    crit = point3["critical"]
    assert current["mode"] is None and f"c = {crit['c_cr']:.6g}" in str(text)
    assert f"Ω = Re ω = {crit['omega_cr']:.6g}" in str(text)
    session, wave, compare = ctx.beams.calls[-1]
    assert session == "a" * 32 and compare is None and wave.omega.real == pytest.approx(crit["omega_cr"])
    pinned = point.pin_view(1, current, sel)
    lc = next(lc for lc in point3["loci"] if lc["mode"] == "3")
    sel2 = _sel(mode="3", c=lc["c"][5])
    fig, text, current2 = point.inspector_view(ctx, sel2, token, "a" * 32, pinned)
    assert current2["mode"] == "3" and f"c = {lc['c'][5]:.6g}" in str(text)
    assert ctx.beams.calls[-1][2] is not None and ctx.beams.calls[-1][2].c == pytest.approx(crit["c_cr"])
    n = len(ctx.beams.calls)
    point.inspector_view(ctx, sel2, token, "not-a-session", None)
    assert len(ctx.beams.calls) == n  # a forged session id reaches no 3D view


def test_inspector_messages(ctx, data, point3):
    token = {"key": CASE3.key, "gamma": 0.85, "u_e": 5.0, "beta": solver.BETA_REF}
    on_axis = next(lc for lc in point3["loci"] if lc["on_axis"])
    _, text, cur = point.inspector_view(ctx, _sel(mode=on_axis["mode"], c=on_axis["c"][-1]),
                                            token, None, None)
    assert "imaginary axis" in text and cur is None
    assert "9-10" not in {lc["mode"] for lc in point3["loci"]}
    _, text, _ = point.inspector_view(ctx, _sel(mode="9-10"), token, None, None)
    assert "not among the loci" in text
    with pytest.raises(PreventUpdate):  # k = 55 is no branch of the pinned beam: not a selection
        point.inspector_view(ctx, _sel(mode="55"), token, None, None)
    _, text, _ = point.inspector_view(ctx, _sel(gamma=0.4), token, None, None, compute=False)
    assert "waiting" in text  # not computed here: the background run's result is awaited


def test_new_point_answered_at_once(ctx, data):
    """A point never computed: the Argand diagram's and the inspector's callbacks compute its
    loci at once (one computation), with the numbers of the solver."""
    sel = _sel(gamma=0.62, u_e=4.4)
    assert data.point(Point(CASE3, 0.62, 4.4, solver.BETA_REF)) is None
    fig, rows, status, request, token = point.point_view(ctx, sel)
    assert request is no_update and token["gamma"] == 0.62 and status == ""
    cp = solver.critical(solver.CASES[3], 0.62, 4.4)
    star = next(t for t in fig["data"] if t["name"] == "critical c<sub>cr</sub>")
    assert star["customdata"][0][0] == pytest.approx(cp.c_cr, rel=1e-6)  # the loci cross where critical() says
    _, text, current = point.inspector_view(ctx, sel, None, None, None)
    assert current["gamma"] == 0.62 and f"c = {cp.c_cr:.6g}" in str(text)


def test_damping_words_for_factors_past_the_floats():
    """exp(2 pi Im/Re) past 1e308 (a strongly damped eigenvalue of the loci in u_e) is given
    in decades, not divided by an underflowed 0: 2 pi 1000 / ln 10 = 2728.7 decades."""
    assert point.damping_text(complex(1.0, 1e3)) == "damped: the waveform decays by a factor of about 10^2729 per cycle"
    assert point.damping_text(complex(1.0, -1e3)) == "growing: the amplitude grows by a factor of about 10^2729 per cycle"
    assert point.damping_text(complex(2.0, 2.0 * math.log(3.0) / (2 * math.pi))) == \
        f"damped: the waveform decays by a factor of {figures.fmt(3.0, 3)} per cycle"
    assert point.damping_text(complex(-1.0, 1.0)).startswith("no period")


def test_callbacks_asking_at_once_share_one_computation(ctx, data, monkeypatch):
    import threading
    calls, real = [], data.compute_point
    monkeypatch.setattr(data, "compute_point", lambda *a, **k: calls.append(a) or real(*a, **k))
    sel = from_controls(3, None, None, None, 0.58, 6.1, solver.BETA_REF)[0]
    got = []
    threads = [threading.Thread(target=lambda: got.append(point.loci(ctx, sel))) for _ in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(calls) == 1 and len(got) == 3 and got[0] == got[1] == got[2] == data.point(*calls[0])


def test_point_request_and_job(ctx, data):
    sel = _sel(gamma=0.7, u_e=3.0)
    fig, rows, status, request, token = point.point_view(ctx, sel, compute=False)  # a background run
    assert request["gamma"] == 0.7 and token is None
    assert "atlas" in str(rows) or "computing" in str(rows)
    log, progress = _progress_log()
    fig, rows, status, token = point.point_job_view(ctx, progress, request, sel)
    assert token["gamma"] == 0.7 and log[-1] == ("2", "2") and any(t["name"] == "c = 0" for t in fig["data"])
    with pytest.raises(PreventUpdate):  # a request for another point than the selection
        point.point_job_view(ctx, progress, {**request, "gamma": 0.4}, sel)


def test_flow_view_and_job(ctx, data):
    fig, request, shown = flow.flow_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF})
    assert request is no_update or request["beta"] == solver.BETA_REF
    if request is not no_update:
        fig = flow.flow_job_view(ctx, lambda p: None, request)
    assert len(go.Figure(fig).data) > 10
    with pytest.raises(PreventUpdate):  # the page has the loci of this beta: nothing sent again
        flow.flow_view(ctx, {"key": CASE6.key, "beta": solver.BETA_REF}, solver.BETA_REF)
    with pytest.raises(PreventUpdate):  # their tab is not shown: nothing sent until it is opened
        flow.flow_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF}, None, "c")
    assert flow.flow_view(ctx, {"key": CASE3.key, "beta": solver.BETA_REF}, None, "u_e")[2] == solver.BETA_REF


def test_shipped_flow_loci_are_served_without_a_job(tmp_path, monkeypatch):
    """?tab=u_e at the atlas' beta: the loci in u_e come from precomputed/flow at once (issue 28,
    item 1): no background run is requested and nothing is computed or memoised; another beta
    is still computed in the background."""
    def no_computation(*args, **kwargs):
        raise AssertionError("the shipped loci in u_e were computed again")

    monkeypatch.setattr(solver, "atlas_flow_loci", no_computation)
    fresh = Data(None, tmp_path / "cache")
    fig, request, shown = flow.flow_view(Context(fresh, FakeBeams()), {"key": CASE3.key, "beta": solver.BETA_REF})
    assert request is no_update and shown == solver.BETA_REF
    beta, shipped = solver.load_shipped_flow()
    want = go.Figure(flow.flow_argand({bc: solver.codec.encode_loci(*lx, "u_e") for bc, lx in shipped.items()}))
    assert go.Figure(fig).to_plotly_json() == want.to_plotly_json()
    assert sum(len(lx[0]) for lx in shipped.values()) == len([t for t in want.data if t.mode == "lines"]) > 10
    assert fresh.memo_get("flow", beta) is None
    fig, request, shown = flow.flow_view(Context(fresh, FakeBeams()), {"key": CASE3.key, "beta": 0.5})
    assert request["beta"] == 0.5 and shown is None  # not shipped: a background run


def test_layout_and_options():
    page = layout.serve_layout(8080)
    ids = set()

    def walk(c):
        if hasattr(c, "id") and c.id:
            ids.add(c.id)
        kids = getattr(c, "children", None)
        for k in kids if isinstance(kids, list) else [kids] if kids is not None else []:
            walk(k)
        for tab in getattr(c, "tabs", []) or []:
            walk(tab)
    walk(page)
    assert {"url", "case", "gamma", "u_e", "beta", "mode", "freq-map", "stability", "argand", "flow",
            "inspector", "metrics", "propulsion", "beam-frame", "session"} <= ids
    assert layout.serve_layout(1).children[1].data != layout.serve_layout(1).children[1].data
    opts = [o["value"] for o in point.mode_options(CASE6, "1-2")]
    assert opts[0] == "crossing" and opts[1] == "1" and opts[-1] == "1-2"


def test_the_branch_dropdown_shows_a_pick_on_the_loci_in_u_e():
    """Issue 28 item 2: with an eigenvalue picked on the loci in u_e (what the inspector shows),
    the dropdown shows that pick, not 'critical crossing'; without one, the selection's branch."""
    sel, msgs = parse_query("?case=1&tab=u_e&pick=pinned,2,2.00149")
    assert msgs == [] and sel.pick is not None
    view = view_of(sel)
    assert view["mode"] == point.PICK_CHOICE
    shown = [o["label"] for o in view["mode_options"] if o["value"] == view["mode"]]
    assert shown == ["branch k = 2 of the pinned-free beam (loci in uₑ, uₑ = 2.001)"]
    assert view["mode_options"][:-1] == point.mode_options(sel.mechanism, None)
    plain = view_of(dataclasses.replace(sel, pick=None, mode="1"))
    assert plain["mode"] == "1" and all(o["value"] != point.PICK_CHOICE for o in plain["mode_options"])


def _by_id(page) -> dict:
    found = {}

    def walk(c):
        if getattr(c, "id", None):
            found[c.id] = c
        kids = getattr(c, "children", None)
        for k in kids if isinstance(kids, list) else [kids] if kids is not None else []:
            walk(k)
    walk(page)
    return found


def test_layout_shows_the_page_address():
    """The layout built for a page's address holds its selection (the controls, and the boot
    store the page puts in the features' stores at once): the features ask for its figures at
    load without the selection callback's round trip."""
    search = "?case=6&gamma=0.72&u_e=13&mode=2&tab=u_e"
    sel, _ = parse_query(search)
    c = _by_id(layout.serve_layout(1, ("/", search)))
    assert c["boot"].data == {"query": search, "selection": sel.to_dict(), "point-key": point_token(sel),
                              "surface-key": {"key": CASE6.key, "beta": solver.BETA_REF}, "view": view_of(sel)}
    assert to_query(sel) == search and (c["url"].pathname, c["url"].search) == ("/", search)
    assert (c["case"].value, c["gamma"].value, c["gamma"].min, c["gamma"].max, c["u_e"].value) == \
        (6, 0.72, 0.3, 1.0, 13.0)
    assert (c["mode"].value, c["argand-tabs"].value) == ("2", "u_e") and "0.72" in str(c["point-text"].children)
    assert c["mode"].options == point.mode_options(CASE6, "2")
    assert getattr(c["selection"], "data", None) is None  # filled by the page's boot (a clientside callback)
    # the selection callback, if called, finds everything shown: nothing is sent again
    assert all(v is no_update for v in _change({"url": search}, c["boot"].data["selection"]))
    # a query put right: the layout says why (the nearest bound); its boot query is the canonical one
    c = _by_id(layout.serve_layout(1, ("/", "?gamma=0.05")))
    assert c["boot"].data["selection"]["gamma"] == 0.1 and "0.1" in str(c["message"].children)
    assert c["boot"].data["query"] == "?case=3&gamma=0.1&u_e=5"
    # no address known (no request, no Referer): the defaults' controls, no boot (the page's
    # boot has the selection callback read the address)
    c = _by_id(layout.serve_layout(1))
    assert c["boot"].data is None and getattr(c["url"], "search", None) is None and c["case"].value == 3


def test_page_address_is_the_referer_of_the_same_site():
    from flask import Flask
    app = Flask(__name__)
    for ref, want in (("http://localhost/?case=6&gamma=0.5", ("/", "?case=6&gamma=0.5")),
                      ("http://localhost/", ("/", "")), ("http://localhost", ("/", "")),
                      ("http://elsewhere.example/?case=6", None), (None, None), ("http://[bad", None)):
        headers = {"Referer": ref} if ref else {}
        with app.test_request_context("/_dash-layout", headers=headers):
            assert layout.page_address() == want, ref
    assert layout.page_address() is None  # outside a request


def test_http_bad_requests_never_500(data):
    from app.server import create_app
    app = create_app(data, None, warm=False)
    client = app.server.test_client()
    assert client.get("/?case=99&gamma=%ff").status_code == 200  # the page says what was wrong
    r = client.post("/_dash-update-component", json={"junk": 1})
    assert r.status_code == 400 and "could not be handled" in r.get_json()["error"]
    assert client.post("/_dash-update-component", data="not json",
                       content_type="application/json").status_code == 400
    deps = client.get("/_dash-dependencies").get_json()
    sync = next(d for d in deps if d["inputs"] == [{"id": "control-change", "property": "data"}])
    body = {"output": sync["output"],
            "outputs": [dict(zip(("id", "property"), o.split("@")[0].rsplit(".", 1)))
                        for o in sync["output"][2:-2].split("...")],
            "inputs": [{**i, "value": {"forged": [1]}} for i in sync["inputs"]],
            "state": [{**x, "value": "junk"} for x in sync["state"]],
            "changedPropIds": ["gamma.value"]}
    r = client.post("/_dash-update-component", json=body)
    assert r.status_code == 200
    assert "message" in r.get_json()["response"]


def test_create_app_and_cli(data):
    from app.__main__ import parse_args
    from app.server import create_app
    app = create_app(data, None, warm=False)
    assert app.title == "Beam flutter"
    a = parse_args([])
    assert (a.host, a.port, a.viser_port, a.debug) == ("127.0.0.1", 8050, 8080, False)
    with pytest.raises(SystemExit):
        parse_args(["--port", "http"])


# --- the 3D scene ----------------------------------------------------------------------------------

def test_ribbon_and_deflection():
    u = np.linspace(0, 1, 5)
    v, f = beam3d.ribbon(u, np.zeros(5), 0.2)
    assert v.shape == (10, 3) and f.shape == (8, 3) and f.max() == 9 and v[:, 2].max() == pytest.approx(0.1)
    wave = beam3d.Wave(u, np.exp(1j * u), 1.0 + 0j, 1.0, "w")
    np.testing.assert_allclose(beam3d.deflection(wave, 0.0, 2.0, u), 2 * np.cos(u))
    np.testing.assert_allclose(beam3d.deflection(wave, math.pi / 2, 1.0, u), -np.sin(u), atol=1e-12)
    assert not beam3d.deflection(None, 0.3, 1.0, u).any()


def test_beam_scenes_keep_sessions_apart():
    scenes = beam3d.BeamScenes("127.0.0.1", 0)
    try:
        u = np.linspace(0, 1, 3)
        scenes.show("a" * 32, beam3d.Wave(u, u + 0j, 1 + 0j, 1.0, "first"))
        scenes.show("b" * 32, beam3d.Wave(u, u + 0j, 2 + 0j, 2.0, "second"))
        scenes.show("../etc", beam3d.Wave(u, u + 0j, 2 + 0j, 2.0, "bad"))
        assert scenes.shown() == {"a" * 32: ("first", None), "b" * 32: ("second", None)}
        assert scenes.port > 0
    finally:
        scenes.stop()


def test_beam_scenes_hold_a_new_wave_still_then_animate():
    """A wave just shown is drawn at once and stands still for HOLD_S (the dashboard draws its
    figures meanwhile), then moves again."""
    from types import SimpleNamespace as NS
    scenes = beam3d.BeamScenes("127.0.0.1", 0)
    try:
        gui = NS(play=NS(label=""), speed=NS(value=0.5), phase=NS(value=0), amplitude=NS(value=0.15),
                 aspect=NS(value=0.12), overlay=NS(value=True), info=NS(content=""))
        view = beam3d._View(None, "a" * 32, gui, NS(vertices=None), NS(vertices=None, visible=False))
        with scenes._lock:
            scenes._views[1] = view
        u = np.linspace(0, 1, len(beam3d.BeamScenes.U))
        t0 = time.monotonic()
        scenes.show("a" * 32, beam3d.Wave(u, np.sin(u) + 0j, 3 + 0j, 1.0, "held"))
        t1 = time.monotonic()
        assert "held" in gui.info.content and view.beam.vertices is not None  # drawn at once
        assert t0 + beam3d.HOLD_S <= view.hold_until <= t1 + beam3d.HOLD_S
        # watched until it moves (every 10 ms): the phase is read before the clock, so a moved
        # phase with the clock still before hold_until means it moved during the hold; a busy
        # machine only delays what is seen, it cannot make this fail
        moved = lambda: (lambda phase, now: (phase, now) if phase != 0.0 else None)(
            view.phase, time.monotonic())
        _, now = wait_until(moved, "the wave moving again", poll=0.01)
        assert now >= view.hold_until  # it stood still for HOLD_S
    finally:
        scenes.stop()


def test_frames_include_growth_over_one_period():
    u = np.linspace(0, 1, 41)
    f = np.sin(2 * u) + 0.3j * u  # max |f| != 1: the amplitude is set at tau = 0
    n = 16
    for im in (0.0, -0.4, 0.7):
        wave = beam3d.Wave(u, f, complex(3.0, im), 1.0, "w")
        fr = beam3d.frames(wave, n, 0.2, u)
        assert fr.shape == (n + 1, len(u))
        g = beam3d.growth_per_cycle(wave.omega)
        assert g == pytest.approx(math.exp(-2 * math.pi * im / 3.0))
        np.testing.assert_allclose(fr[0], 0.2 * f.real / np.abs(f).max())  # tau = 0
        np.testing.assert_allclose(fr[n], g * fr[0], atol=1e-12)  # one period later
        # the true Re[f e^{i omega tau}] at every frame, tau = 2 pi k / (n Re omega)
        tau = 2 * np.pi * np.arange(n + 1) / (n * 3.0)
        exact = (f[None, :] * np.exp(1j * wave.omega * tau[:, None])).real * 0.2 / np.abs(f).max()
        np.testing.assert_allclose(fr, exact, atol=1e-12)
    periodic = beam3d.frames(beam3d.Wave(u, f, 3.0 + 0j, 1.0, "w"), n, 0.2, u)
    np.testing.assert_allclose(periodic[n], periodic[0], atol=1e-12)
    grow = beam3d.frames(beam3d.Wave(u, f, 3.0 - 0.4j, 1.0, "w"), n, 0.2, u)
    assert np.abs(grow[n]).max() > np.abs(grow[0]).max() * 2  # exp(0.8 pi / 3) = 2.31
    real = beam3d.Wave(u, np.sin(2 * u) + 0j, 3.0 - 0.4j, 1.0, "w")
    assert np.abs(beam3d.deflection(real, 0.0, 0.25, u)).max() == pytest.approx(0.25)
    assert math.isnan(beam3d.growth_per_cycle(2.0j)) and beam3d.growth_per_cycle(4.0) == 1.0
    assert "**1** (neutral" in beam3d._growth_text(beam3d.Wave(u, f, 3.0 + 0j, 1.0, "w"))
    assert "growing" in beam3d._growth_text(grow_w := beam3d.Wave(u, f, 3.0 - 0.4j, 1.0, "w"))
    assert f"{beam3d.growth_per_cycle(grow_w.omega):.4g}" in beam3d._growth_text(grow_w)
    assert "no period" in beam3d._growth_text(beam3d.Wave(u, f, 2.0j, 1.0, "w"))
    assert not beam3d.deflection(beam3d.Wave(u, 0 * f, 3.0 + 0j, 1.0, "w"), 0.5, 1.0, u).any()


# --- the inspector from the loci in u_e at c = 0 ------------------------------------------------

@pytest.fixture(scope="session")
def flow_loci(data):
    return data.flow(solver.BETA_REF) or data.compute_flow(solver.BETA_REF)


def _flow_click(fig, bc, pick):
    """A click payload on the first trace of `bc` whose point satisfies pick(re, im)."""
    for t in fig.data:
        cd = t.customdata
        if cd is None or t.hovertemplate is None or not t.hovertemplate.startswith(bc):
            continue
        for x, y, row in zip(t.x, t.y, cd):
            if pick(x, y):
                return {"points": [{"x": x, "y": y, "customdata": list(row)}]}
    raise AssertionError("no such point")


@pytest.mark.parametrize("click", [None, "junk", {}, {"points": []}, {"points": [{"customdata": None}]},
                                   {"points": [{"customdata": [1.0, "2"]}]},
                                   {"points": [{"customdata": ["x", "2", "pinned"]}]},
                                   {"points": [{"customdata": [True, "2", "pinned"]}]},
                                   {"points": [{"customdata": [float("inf"), "2", "pinned"]}]},
                                   {"points": [{"customdata": [1.0, "drop table", "pinned"]}]},
                                   {"points": [{"customdata": [1.0, "2", "free"]}]},
                                   {"points": [{"customdata": [1.0, "2", ["pinned"]]}]},
                                   {"points": [{"customdata": 5.0}]}])
def test_flow_bad_clicks_change_nothing(ctx, click):
    assert flow.click_flow(click) is None
    with pytest.raises(PreventUpdate):
        flow.flow_pick_view("flow", click, _sel())


def test_flow_click_opens_the_inspector(ctx, data, flow_loci):
    fig = go.Figure(flow.flow_argand(flow_loci))
    sel = _sel(gamma=0.4, u_e=7.0)  # the point's loci are not needed: c = 0
    assert flow.flow_pick_view("selection", None, sel) is None  # a new selection clears it
    with pytest.raises(PreventUpdate):
        flow.flow_pick_view("flow", fig and _flow_click(fig, "pinned", lambda x, y: x > 5), "junk")
    for bc, act in (("pinned", "moment"), ("cantilever", "angle")):
        click = _flow_click(fig, bc, lambda x, y: x > 5 and abs(y) > 1e-3)
        ue, mode, _ = click["points"][0]["customdata"]
        pick = flow.flow_pick_view("flow", click, sel)
        assert pick == {"bc": bc, "mode": mode, "u_e": ue, "beta": solver.BETA_REF}
        w, ue2, m = flow.flow_sample(flow_loci, bc, mode, ue)
        assert (w.real, w.imag, ue2, m) == (click["points"][0]["x"], click["points"][0]["y"], ue, mode)
        out, text, current = point.inspector_view(ctx, sel, None, "a" * 32, None, pick)
        assert current is None  # session-only: not pinnable, not in the URL
        assert f"Ω = Re ω = {w.real:.6g}, Im ω = {w.imag:.4g}, c = 0, uₑ = {ue:.6g}" in str(text)
        assert f"branch k = {mode}" in str(text)
        wf = solver.waveform_at(solver.Law(act, "slope"), 0.4, ue, w, 0.0, solver.BETA_REF)
        every = (len(wf.u) - 1) // point.PLOT_POINTS
        np.testing.assert_allclose(out["data"][0]["y"], np.abs(wf.f)[::every])  # |f(u)|
        np.testing.assert_allclose(out["data"][1]["y"], wf.phase[::every])
        np.testing.assert_allclose(out["data"][2]["y"], wf.dphase[::every])
        np.testing.assert_allclose(out["data"][3 + 2]["y"], wf.snapshots(8)[2][::every])
        session, wave, compare = ctx.beams.calls[-1]
        assert session == "a" * 32 and wave.omega == w and wave.c == 0.0 and "c = 0" in wave.label


def test_flow_click_on_axis_crossing_and_forged_picks(ctx, data, flow_loci, point3):
    fig = go.Figure(flow.flow_argand(flow_loci))
    sel = _sel()
    click = _flow_click(fig, "pinned", lambda x, y: x <= 0)
    pick = flow.flow_pick_view("flow", click, sel)
    n = len(ctx.beams.calls)
    out, text, current = point.inspector_view(ctx, sel, None, "a" * 32, None, pick)
    assert "imaginary axis" in text and "Re ω > 0" in text and current is None
    assert out["layout"]["annotations"][0]["text"].replace("<br>", " ") == text and len(ctx.beams.calls) == n
    star = next(t for t in fig.data if t.marker.symbol == "star")  # a flow limit: Im omega = 0
    ue, mode, bc = star.customdata[0]
    w, ue2, _ = flow.flow_sample(flow_loci, bc, mode, ue)
    assert (w.real, w.imag) == (star.x[0], star.y[0]) and ue2 == ue
    _, text, _ = point.inspector_view(ctx, sel, None, "a" * 32, None,
                                          flow.flow_pick_view("flow", {"points": [
                                              {"customdata": list(star.customdata[0])}]}, sel))
    assert "c = 0" in str(text) and beam3d.growth_per_cycle(ctx.beams.calls[-1][1].omega) == pytest.approx(1.0)
    token = {"key": CASE3.key, "gamma": 0.85, "u_e": 5.0, "beta": solver.BETA_REF}
    _, text, _ = point.inspector_view(ctx, sel, token, None, None,
                                          {"bc": "pinned", "mode": "55", "u_e": 3.0, "beta": solver.BETA_REF})
    assert "has no point" in text
    _, text, _ = point.inspector_view(ctx, sel, token, None, None,
                                          {"bc": "pinned", "mode": mode, "u_e": 1e4, "beta": solver.BETA_REF})
    crit = point3["critical"]  # an invalid pick is ignored: the selection's eigenvalue is shown
    assert f"c = {crit['c_cr']:.6g}" in str(text)
    for forged in ("junk", {"bc": "x", "mode": "1", "u_e": 1.0, "beta": solver.BETA_REF},
                   {**pick, "beta": 0.5}, {**pick, "u_e": "1"}):
        _, text, cur = point.inspector_view(ctx, sel, token, None, None, forged)
        assert f"c = {crit['c_cr']:.6g}" in str(text) and cur["mode"] is None
    _, text, _ = point.inspector_view(ctx, _sel(beta=0.37), None, None, None, {**pick, "beta": 0.37})
    assert "waiting for the loci in uₑ" in text


def test_a_new_beta_streams_its_columns_and_ends_equal_to_sweep(tmp_path, monkeypatch):
    """A beta change computes the surfaces at full resolution in the background: the columns done
    so far reach the page while it runs (set_progress, never cached as final), each part the
    first columns of the end result, which is solver.sweep on the shipped atlas' grid."""
    import app.data
    monkeypatch.setattr(app.data, "STREAM_S", 0.0)  # every block of columns is shown
    ctx = Context(Data(None, tmp_path / "cache"), FakeBeams())  # the shipped atlas: full resolution
    beta = 0.75
    sel = _sel(beta=beta)
    request = surfaces.surfaces_view(ctx, {"key": CASE3.key, "beta": beta}, sel)[4]
    log, progress = _progress_log()
    fm, st, pr, status = surfaces.surfaces_job_view(ctx, progress, request, sel)
    g, u = surface_grid(CASE3)
    assert (len(g), len(u)) == (91, 90) and ctx.data.surface_grid(CASE3)[1].tolist() == u.tolist()
    ref = solver.sweep([CASE3], g, u, beta)[CASE3.key]
    s, source = ctx.data.surface(CASE3.key, beta)
    assert source == "computed"
    for f in ("c_cr", "omega_cr", "kind", "band", "mode", "eta", "psf", "positive_thrust"):
        assert np.array_equal(getattr(s, f), np.asarray(getattr(ref, f)), equal_nan=f not in ("kind", "mode")), f
    assert len(log) == -(-len(u) // app.data.BLOCK_COLUMNS) - 1  # every block but the last
    widths = []
    for done, total, part in log:
        assert total == str(len(u)) and part["name"] == surfaces.cache_name(CASE3.key, beta)
        assert part["final"] is False  # the page shows it and does not keep it
        assert part["figures"][1] is None and part["figures"][2] is None  # the map only: 3D at the end
        z = part["figures"][0]["data"][0]["z"]
        rows, cols = map(int, z["shape"].split(", "))
        assert rows == len(g) and cols == int(done) < len(u)
        widths.append(cols)
    assert widths == sorted(widths) and widths[0] == app.data.BLOCK_COLUMNS
    assert fm["data"][0]["z"]["shape"] == f"{len(g)}, {len(u)}"


def test_callbacks_are_small_and_their_javascript_in_assets(data):
    """Each feature's callbacks own a few outputs (none more than 8: the selection's outputs,
    the Argand diagram with the inspector), and no JavaScript is inline: every clientside
    callback is a function of app/assets/*.js (ClientsideFunction namespaces)."""
    import re
    from importlib import resources

    from app.server import create_app
    app = create_app(data, None, warm=False)
    counts = {k: len(k[2:-2].split("...")) if k.startswith("..") else 1 for k in app.callback_map}
    assert len(counts) > 20 and max(counts.values()) <= 8, {k[:80]: n for k, n in counts.items() if n > 8}
    assert not app._inline_scripts  # the string bodies of clientside_callback
    assets = "".join(p.read_text() for p in (resources.files("app") / "assets").iterdir() if p.name.endswith(".js"))
    for spec in (v.get("clientside_function") for v in app.callback_map.values()):
        if spec is not None:
            assert re.search(rf"window\.dash_clientside\.{spec['namespace']} = ", assets), spec
            assert f"{spec['function_name']}: function" in assets, spec
    deps = app.server.test_client().get("/_dash-dependencies").get_json()
    assert sum(1 for d in deps if d.get("clientside_function")) >= 10


def test_point_and_mechanism_key(data):
    """The selection's point is what the solver is asked about, by name; a mechanism's key
    parses back to the mechanism (solver.Mechanism.parse beside .key)."""
    sel = Selection(actuation="angle", sensing="displacement", sign="-", gamma=0.72, u_e=13.0)
    assert sel.point == Point(solver.CASES[6], 0.72, 13.0, solver.BETA_REF)
    assert sel.point.memo == ("angle/displacement/-", 0.72, 13.0, solver.BETA_REF, 0.0, 0.0, 0.0)
    for m in solver.all_mechanisms():
        assert solver.Mechanism.parse(m.key) == m
    for bad in ("moment/slope", "moment/slope/+/x", "", None, 3, "Moment/slope/+", "moment/slope/*"):
        with pytest.raises(ValueError, match="mechanism key|actuation|sign"):
            solver.Mechanism.parse(bad)
