"""The dashboard's end body (app.endbody, issue #29 item 4): the URL's mu, j, phi, the page's
solver calls with `end`, the fin's surfaces on demand, its metrics, its card and its 3D plate.

Reference values come from the solver called directly (solver.critical / solver.sweep with
end=solver.EndBody(...)), from the (0, 0, 0) identity (the study's beam, bit for bit) and from
docs/model.md section 8 (the fin's span from phi, the energy balance)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

import solver
from app import beam3d, controls, endbody, flow, point, surfaces
from app.common import Context, surface_token, view_of
from app.data import Data, critical, gain_loci
from app.design import BEAM_FIELDS, at_beta
from app.query import DEFAULT, END_RANGES, Point, Selection, from_store, parse_query, to_query
from solver import codec

CASE3 = solver.CASES[3]
FIN = dict(mu=0.5, j=0.0, phi=-1.0)  #: a wide fin: case 3 flutters at (0.55, 3) with it
LIGHT = dict(mu=0.02, j=1e-5, phi=0.3)  #: solver.EndBody's docstring fin (flutter at (0.85, 5))


@pytest.fixture(scope="module")
def data(tiny_atlas, tmp_path_factory):
    return Data(tiny_atlas, tmp_path_factory.mktemp("endbody-cache"))


@pytest.fixture
def ctx(data):
    return Context(data, None)


def _sel(**kw):
    return {**DEFAULT.to_dict(), **kw}


# --- the URL ------------------------------------------------------------------------------------

#: bad values of an end body's parameter: negative, out of range, not finite, not a number
BAD = ("-1", "-0.001", "1e9", "3", "-7", "-1e300", "nan", "inf", "-inf", "1e400", "abc", "", "0x1", "1" * 50)


def _bound(name, value):
    """'lo' or 'hi' for a number outside name's range, None for no number, '' inside the range."""
    lo, hi = END_RANGES[name]
    try:
        v = float(value) if len(value) <= 40 else math.nan
    except ValueError:
        return None
    return None if not math.isfinite(v) else "lo" if v < lo else "hi" if v > hi else ""


@pytest.mark.parametrize("name, value, bound", [(n, v, _bound(n, v)) for n in ("mu", "j", "phi") for v in BAD
                                                if _bound(n, v) != ""])
def test_bad_end_body_in_the_url_gives_a_message_and_a_clamped_value(name, value, bound):
    lo, hi = END_RANGES[name]
    number = bound is not None
    sel, msgs = parse_query(f"?case=3&{name}={value}")
    expect = {"lo": lo, "hi": hi, None: 0.0}[bound]
    assert getattr(sel, name) == expect
    assert len(msgs) == 1 and msgs[0].startswith(f"{name} must be a number in [{lo:g}, {hi:g}]"), msgs
    assert ("nearest bound" in msgs[0]) == number
    others = {n: getattr(sel, n) for n in ("mu", "j", "phi") if n != name}
    assert others == {n: 0.0 for n in others}
    assert parse_query(to_query(sel)) == (sel, [])  # the address the page moves to is clean


@pytest.mark.parametrize("end", [FIN, LIGHT, dict(mu=0.0, j=0.05, phi=1.0), dict(mu=2.0, j=0.0, phi=-5.0),
                                 dict(mu=0.1234567890123, j=1.5e-7, phi=-0.333333333333333)])
def test_end_body_round_trip(end):
    sel, msgs = parse_query("?case=3&gamma=0.55&u_e=3&" + "&".join(f"{k}={v!r}" for k, v in end.items()))
    assert msgs == [] and sel.end == tuple(end.values())
    q = to_query(sel)
    assert all((f"{k}=" in q) == (v != 0.0) for k, v in end.items())  # written only when not 0
    assert parse_query(q) == (sel, [])
    assert from_store(sel.to_dict()) == sel
    assert from_store(json.loads(json.dumps(sel.to_dict()))) == sel


def test_the_study_beam_writes_no_end_body_and_old_payloads_read_as_it():
    assert to_query(DEFAULT) == "?case=3&gamma=0.85&u_e=5"
    assert parse_query("?case=3&mu=0&j=0&phi=-0")[0] == DEFAULT  # -0 is the study's 0
    old = {k: v for k, v in DEFAULT.to_dict().items() if k not in ("mu", "j", "phi")}  # a page of before
    assert from_store(old) == DEFAULT


def test_controls_and_map_clicks_keep_the_end_body():
    cur = Selection(gamma=0.55, u_e=3.0, **FIN)
    sel, msgs, _ = controls.controls_selection({"gamma": 0.7, "t": 1}, cur)
    assert msgs == [] and sel.end == cur.end and sel.gamma == 0.7
    sel, _, _ = controls.controls_selection({"case": 6, "t": 1}, cur)
    assert sel.case == 6 and sel.end == cur.end
    out = surfaces.map_click_view({"points": [{"x": 5.0, "y": 0.85}]}, cur.to_dict())
    assert out[0]["mu"] == 0.5 and out[0]["phi"] == -1.0 and out[0]["gamma"] == 0.85
    assert out[2] is no_update  # the same surface: not asked again
    out = controls.select_view({"case": 6, "t": 1}, cur.to_dict())
    assert out[2]["mu"] == 0.5 and out[2]["name"].endswith("|0.5,0.0,-1.0")  # the fin's surface of case 6


# --- the solver calls -----------------------------------------------------------------------------

def _json(obj) -> str:
    return json.dumps(codec.encode(obj), sort_keys=True)


def test_the_study_point_is_bit_identical_to_the_solver_without_end():
    p = Point(CASE3, 0.85, 5.0)
    assert p.end is None and Selection().point == p
    cp, wf = critical(p)
    cp0, wf0 = solver.waveform(CASE3, 0.85, 5.0, solver.BETA_REF)
    assert _json(cp) == _json(cp0) and _json(wf) == _json(wf0)
    (loci, cross), (loci0, cross0) = gain_loci(p), solver.gain_loci(CASE3, 0.85, 5.0, beta=solver.BETA_REF)
    assert json.dumps(codec.encode_loci(loci, cross, "c")) == json.dumps(codec.encode_loci(loci0, cross0, "c"))


@pytest.mark.parametrize("end, gamma, u_e", [(FIN, 0.55, 3.0), (LIGHT, 0.85, 5.0)])
def test_a_fin_point_in_the_page_is_the_solver_with_that_end_body(data, end, gamma, u_e):
    p = Selection(gamma=gamma, u_e=u_e, **end).point
    assert p.end == solver.EndBody(**end)
    crit = data.compute_point(p)["critical"]
    ref = solver.critical(CASE3, gamma, u_e, end=solver.EndBody(**end))
    assert ref.kind == "flutter" and crit["kind"] == ref.kind
    assert crit["c_cr"] == ref.c_cr and crit["omega_cr"] == ref.omega_cr and crit["mode"] == ref.mode
    assert (crit["mu"], crit["j"], crit["phi"]) == tuple(end.values())
    study = solver.critical(CASE3, gamma, u_e)
    assert abs(crit["c_cr"] - study.c_cr) > 1e-3 * abs(study.c_cr)  # the fin changes the answer
    # the fin's metrics: the energy balance of docs/model.md section 8 (actuator = power_te)
    assert crit["energy_residual"] < 1e-8 and crit["wave_message"] == ""
    assert math.isclose(crit["actuator_power"], crit["power_te"], rel_tol=1e-8)
    assert data.atlas_point(p) is None  # the atlas has no end body: never its values
    rows = dict(point.metrics_rows(crit))
    assert rows["end body μ, j, φ"] == ", ".join(f"{v:.4g}" for v in end.values())
    assert rows["actuator power (mean, at the joint)"] != "—" and "balanced" in rows["energy balance residual"]
    assert "end body μ, j, φ" not in dict(point.metrics_rows(data.compute_point(Point(CASE3, gamma, u_e))["critical"]))


# --- surfaces on demand -----------------------------------------------------------------------------

def test_a_fin_surface_is_computed_on_demand_and_equals_the_sweep(ctx, data):
    sel = _sel(gamma=0.55, u_e=3.0, **FIN)
    token = surface_token(Selection(**sel))
    out = surfaces.surfaces_view(ctx, token, sel)
    request = out[4]
    assert request["mu"] == 0.5 and request["phi"] == -1.0 and "end body" in surfaces._text(out[3])
    log = []
    fm, st, pr, status = surfaces.surfaces_job_view(ctx, log.append, request, sel)
    g, u = data.surface_grid(CASE3)
    ref = solver.sweep([CASE3], g, u, solver.BETA_REF, end=solver.EndBody(**FIN))[CASE3.key]
    s, source = data.surface(CASE3.key, solver.BETA_REF, (0.5, 0.0, -1.0))
    assert source == "computed"
    for f in ("c_cr", "omega_cr", "kind", "band", "mode", "thrust_te", "eta_te"):
        assert np.array_equal(getattr(s, f), np.asarray(getattr(ref, f)), equal_nan=f not in ("kind", "mode")), f
    study, src = data.surface(CASE3.key, solver.BETA_REF)
    assert src == "atlas" and not np.array_equal(s.kind, study.kind)  # not the atlas' surface
    assert "μ = 0.5" in fm["layout"]["title"]["text"]
    over = [t for t in fm["data"] if (t.get("meta") or {}).get("group") == endbody.STUDY_GROUP]
    assert len(over) == 1 and over[0]["visible"] is False and over[0]["showlegend"] is True
    bx, by = surfaces.band_segments(study)
    assert np.array_equal(np.asarray(over[0]["x"]["bdata"] if isinstance(over[0]["x"], dict) else over[0]["x"]),
                          np.asarray(bx["bdata"] if isinstance(bx, dict) else bx))
    # the study's own map has no overlay, and the page's next ask is answered from the memo
    again = surfaces.surfaces_view(ctx, token, sel)
    assert again[4] is no_update and again[0]["layout"]["title"] == fm["layout"]["title"]
    assert not any((t.get("meta") or {}).get("group") == "study"
                   for t in surfaces.surfaces_view(ctx, surface_token(DEFAULT), _sel())[0]["data"])
    with pytest.raises(PreventUpdate):  # a stale key (the study's) for the fin's selection
        surfaces.surfaces_view(ctx, surface_token(DEFAULT), sel)


def test_a_fins_loci_in_u_e_are_computed_on_demand_and_equal_the_solvers(ctx, data):
    """The Argand card's u_e tab with an end body: asked for it (the surface key's mu, j, phi), the
    page files a run; the run gives solver.atlas_flow_loci(beta, end=EndBody(...)) exactly, the
    inspector's eigenpair on them is the fin's (an eigenpair of the beam with its end body, to the
    determinant's tolerance), and the study's beam keeps its shipped loci."""
    sel = Selection(**_sel(gamma=0.55, u_e=3.0, **FIN))
    token = surface_token(sel)
    fig, request, shown = flow.flow_view(ctx, token)
    assert shown is None and request["mu"] == 0.5 and request["phi"] == -1.0 and request["j"] == 0.0
    fig = flow.flow_job_view(ctx, lambda p: None, request)
    ref = solver.atlas_flow_loci(solver.BETA_REF, end=solver.EndBody(**FIN))
    assert data.flow(solver.BETA_REF, (0.5, 0.0, -1.0)) == {bc: codec.encode_loci(*lx, "u_e") for bc, lx in ref.items()}
    study = data.flow(solver.BETA_REF)
    assert study != data.flow(solver.BETA_REF, (0.5, 0.0, -1.0))  # the fin moves the loci
    again = flow.flow_view(ctx, token)
    assert again[1] is no_update and again[2] == [solver.BETA_REF, 0.5, 0.0, -1.0]
    with pytest.raises(PreventUpdate):  # the page has this figure already
        flow.flow_view(ctx, token, again[2])
    assert flow.flow_view(ctx, surface_token(DEFAULT))[2] == solver.BETA_REF  # the study's: shipped
    bc, lx = "pinned", ref["pinned"]
    locus = next(lc for lc in lx[0] if lc.mode == "1")
    k = len(locus.values) // 2
    (w, _, _, wf), why = flow.eigenpair(ctx, sel, bc, "1", float(locus.values[k]))
    assert not why and w == complex(locus.omega[k]) and wf.residual < 1e-8  # an eigenpair with the fin
    study_wf = solver.waveform_at(solver.Law("moment", "slope"), 0.55, float(locus.values[k]), w, 0.0)
    assert study_wf.residual > 1e3 * wf.residual  # not one of the study's beam
    with pytest.raises(PreventUpdate):  # an end body the solver refuses
        flow.flow_view(ctx, {**token, "mu": -1.0})


# --- the card -------------------------------------------------------------------------------------------

def test_card_changes_resets_and_takes_a_fin_in_si_units():
    cur = _sel(gamma=0.55, u_e=3.0)
    out = endbody.end_change_view("end-change", {"mu": 0.5, "phi": -1.0, "t": 1}, cur)
    assert (out[0]["mu"], out[0]["j"], out[0]["phi"]) == (0.5, 0.0, -1.0) and out[-1] is no_update
    assert out[1]["end"]["phi"] == -1.0 and "φ = -1" in out[1]["end"]["text"]
    assert "mu=0.5" in out[1]["query"] and "phi=-1" in out[1]["query"]
    back = endbody.end_change_view("end-reset", None, out[0])
    assert (back[0]["mu"], back[0]["j"], back[0]["phi"]) == (0.0, 0.0, 0.0)
    clamped = endbody.end_change_view("end-change", {"mu": 7.0, "t": 2}, cur)
    assert clamped[0]["mu"] == 2.0 and "mu must be a number in [0, 2]" in str(clamped[4])
    beam_values = [d for _, _, d in BEAM_FIELDS]
    fin = [0.03, 0.01, 0.005]
    got = endbody.end_change_view("end-fin", None, cur, fin, beam_values)
    beam, rho_f = at_beta(beam_values, solver.BETA_REF)
    ref = solver.fin_end_body(beam, beam_values[1], beam_values[2], rho_f, 0.03, 0.01, 0.005).end
    assert (got[0]["mu"], got[0]["j"], got[0]["phi"]) == (ref.mu, ref.j, ref.phi)
    assert f"μ = {ref.mu:.4g}" in got[-1]
    bad = endbody.end_change_view("end-fin", None, cur, [-0.03, 0.01, 0.005], beam_values)
    assert bad[0] is no_update and "fin_span" in bad[-1] and "unchanged" in str(bad[4])
    with pytest.raises(PreventUpdate):
        endbody.end_change_view("end-change", None, "junk")


def test_the_view_carries_the_end_body():
    v = view_of(Selection(**FIN))
    assert v["end"] == {"mu": 0.5, "j": 0.0, "phi": -1.0, "text": "end body: μ = 0.5, j = 0, φ = -1"}
    assert view_of(DEFAULT)["end"]["text"].startswith("the study's beam")


# --- the 3D plate ----------------------------------------------------------------------------------------

def test_fin_plate_span_follows_phi():
    u = np.linspace(0, 1, 11)
    y = 0.1 * u ** 2
    assert beam3d.fin_plate(u, y, 0.12, (0.0, 0.0, 0.0)) is None  # the study's beam: no plate
    assert beam3d.fin_plate(u, y, 0.12, (0.3, 0.0, 1.0)) is None  # streamlined: no span
    for phi, ratio in ((0.0, 1.0), (-3.0, 2.0), (0.75, 0.5)):  # s_f / w = sqrt(1 - phi)
        verts, faces = beam3d.fin_plate(u, y, 0.12, (0.1, 0.0, phi))
        assert math.isclose(verts[0, 2] - verts[1, 2], 0.12 * ratio, rel_tol=1e-6) and faces.shape == (2, 3)
        assert np.allclose(verts[0, :2], [1.0, 0.1])  # at the tip, along its tangent (slope 0.19)
        assert math.isclose((verts[2, 1] - verts[0, 1]) / (verts[2, 0] - verts[0, 0]), 0.19, rel_tol=1e-5)
    w = beam3d.Wave(u, y + 0j, 1 + 0j, 0.1, "x", (0.5, 0.0, -1.0))
    assert beam3d.wave_from_json(json.loads(json.dumps(beam3d.wave_to_json(w)))).end == (0.5, 0.0, -1.0)


def test_the_3d_view_draws_the_fin_of_the_wave_shown():
    """BeamScenes' drawing: a wave with an end body shows the plate at the tip of the drawn ribbon,
    with its span from phi; the study's beam's wave hides it."""
    from types import SimpleNamespace as NS
    scenes = beam3d.BeamScenes("127.0.0.1", 0)
    try:
        gui = NS(play=NS(label=""), speed=NS(value=0.5), phase=NS(value=0), amplitude=NS(value=0.15),
                 aspect=NS(value=0.12), overlay=NS(value=True), info=NS(content=""))
        fin = NS(vertices=None, visible=False)
        view = beam3d._View(None, "b" * 32, gui, NS(vertices=None), NS(vertices=None, visible=False), fin)
        view.playing = False
        with scenes._lock:
            scenes._views[2] = view
        u = np.linspace(0, 1, len(beam3d.BeamScenes.U))
        scenes.show("b" * 32, beam3d.Wave(u, u ** 2 + 0j, 3 + 0j, 1.0, "fin", (0.5, 0.0, -3.0)))
        assert fin.visible is True
        tip = view.beam.vertices[len(u) - 1]  # the ribbon's top edge at u = 1
        assert np.allclose(fin.vertices[0, :2], tip[:2])
        assert math.isclose(fin.vertices[0, 2] - fin.vertices[1, 2], 2 * 0.12, rel_tol=1e-6)  # sqrt(1 + 3) w
        scenes.show("b" * 32, beam3d.Wave(u, u ** 2 + 0j, 3 + 0j, 1.0, "study"))
        assert fin.visible is False
        # a frame of a simulated transient (the simulate card's Shape) with the fin: its plate too
        shape = beam3d.Shape(u, u ** 2, 1.0, "transient", (0.5, 0.0, -3.0))
        assert beam3d.wave_from_json(json.loads(json.dumps(beam3d.wave_to_json(shape)))).end == shape.end
        scenes.show("b" * 32, shape)
        assert fin.visible is True and math.isclose(fin.vertices[0, 2] - fin.vertices[1, 2], 2 * 0.12, rel_tol=1e-6)
        scenes.show("b" * 32, beam3d.Shape(u, u ** 2, 1.0, "transient"))
        assert fin.visible is False
    finally:
        scenes.stop()
