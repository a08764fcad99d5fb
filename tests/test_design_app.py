"""The dashboard's design and physical-units panels (app.design), without a browser.

Reference values: solver.design and solver.dimensional (tested against a brute-force grid and
a hand calculation in tests/test_design.py and tests/test_dimensional.py); here the panels must
show exactly those values and refuse bad payloads with a message, never a traceback.
"""
import math

import pytest
from dash.exceptions import PreventUpdate

import solver
from app import design
from app.common import Context, selection_of
from app.data import Data

MECHS = [solver.CASES[3], solver.CASES[6], solver.CASES[1]]
BEAM = [v for _, _, v in design.BEAM_FIELDS]


@pytest.fixture(scope="module")
def ctx(tiny_atlas, tmp_path_factory):
    return Context(Data(tiny_atlas, tmp_path_factory.mktemp("design-cache")))


@pytest.fixture(scope="module")
def result():
    return design._encode(solver.design(5.0, mechanisms=MECHS))


def test_request_validates_and_converts_a_physical_speed():
    req, status = design.design_request_view("u_e", 5.0, None, "eta_te", BEAM)
    assert req["u_e"] == 5.0 and req["beta"] == solver.BETA_REF and "5" in status
    req, _ = design.design_request_view("physical", None, 0.3, "psf", BEAM)
    beam = solver.dimensional(**{n: v for (n, _, _), v in zip(design.BEAM_FIELDS, BEAM[:-1] + [0.3])})
    assert req["u_e"] == beam.u_e and req["beta"] == beam.beta and req["objective"] == "psf"
    for args, says in [(("u_e", "x", None, "eta_te", BEAM), "uₑ must be a number"),
                       (("u_e", -1.0, None, "eta_te", BEAM), "uₑ must be > 0"),
                       (("u_e", 5.0, None, "speed", BEAM), "objective"),
                       (("physical", None, 0.0, "eta", BEAM), "flow speed"),
                       (("physical", None, 0.3, "eta", [-1.0] + BEAM[1:]), "length")]:
        req, status = design.design_request_view(*args)
        assert req is design.no_update and says in status


def test_job_is_the_solver_design_and_memoised(ctx):
    steps = []
    req = {"u_e": 5.0, "beta": solver.BETA_REF, "objective": "eta_te", "t": 1.0}
    got, status = design.design_job_view(ctx, steps.append, req)
    ref = solver.design(5.0)
    assert [c["gamma"] for c in got["candidates"]] == [c.gamma for c in ref.candidates]
    assert f"{len(ref.candidates)} candidates" in status and steps[-1] == ("1", "1")
    assert ctx.data.memo_get("design", 5.0, solver.BETA_REF, "eta_te") == got
    got2, _ = design.design_job_view(ctx, steps.append, {**req, "t": 2.0})
    assert got2 == got
    got3, status = design.design_job_view(ctx, steps.append, {**req, "u_e": 99.0})
    assert got3 is design.no_update and "u_e" in status
    for bad in (None, {}, {"objective": "eta", "u_e": "5", "beta": 0.5}):
        with pytest.raises(PreventUpdate):
            design.design_job_view(ctx, steps.append, bad)


def test_table_and_pareto_figure(result):
    rows, fig = design.table_view(result)
    assert [r["mechanism"] for r in rows] == [c["mechanism"] for c in result["candidates"]]
    assert rows[0]["gamma"] == f"{result['candidates'][0]['gamma']:.5g}"
    front = next(t for t in fig.data if t.name == "Pareto set")
    assert list(front.customdata) == result["pareto"]
    # each candidate its own trace (named in the legend), its index the click's customdata
    cands = [t for t in fig.data if t.name != "Pareto set"]
    assert [(t.name, list(t.customdata)) for t in cands] == [(c["mechanism"], [i]) for i, c in
                                                             enumerate(result["candidates"])]
    assert design.table_view(None) == ([], None) and design.table_view({"candidates": "x"}) == ([], None)
    # the result: the hint until there is one (no empty table or plot in the layout), then both
    assert design.result_box([], None).children == design.RESULT_HINT
    table, graph = design.result_box(rows, fig)
    assert (table.id, table.data, graph.id, graph.figure) == ("design-table", rows, "design-pareto", fig)


def test_pick_selects_the_candidate_exactly(result):
    c = result["candidates"][1]
    pick = design.pick_view("design-table", {"row": 1, "column": 0}, None, result)
    assert (pick["actuation"], pick["sensing"], pick["sign"], pick["gamma"]) == \
        (c["actuation"], c["sensing"], c["sign"], c["gamma"])
    assert design.pick_view("design-pareto", None, {"points": [{"customdata": 1}]}, result)["gamma"] == c["gamma"]
    sel, msgs = design.picked_selection(pick)
    assert msgs == [] and sel.gamma == c["gamma"] and sel.u_e == 5.0 and sel.key == c["mechanism"]
    # the continuous optimum survives the selection store's validation (not snapped to 0.01)
    assert selection_of(sel.to_dict()).gamma == c["gamma"]
    for bad in [("design-table", {"row": 99}, None), ("design-table", {"row": True}, None),
                ("design-pareto", None, {"points": []}), ("design-table", "x", None)]:
        with pytest.raises(PreventUpdate):
            design.pick_view(*bad, result)
    assert design.picked_selection({**pick, "gamma": 1.5})[0] is None
    assert design.picked_selection({**pick, "sign": "x"})[0] is None
    assert design.picked_selection("x") == (None, [])


def test_selection_store_never_leaves_the_domain():
    d = {"actuation": "moment", "sensing": "slope", "sign": "+", "gamma": 1.004, "u_e": 5.0,
         "beta": solver.BETA_REF, "mode": None, "c": None}
    assert selection_of(d).gamma == 1.0  # clamped, not kept


def test_units_panel_shows_the_selection_in_si_units():
    sel = {"actuation": "moment", "sensing": "slope", "sign": "+", "gamma": 0.85, "u_e": 5.0,
           "beta": solver.BETA_REF, "mode": None, "c": None}
    groups, point = design.units_view(BEAM, sel)
    text = " ".join(str(r) for r in groups + point)
    # the card's beam takes the page's beta: its fluid density from beta = m_e / (m_e + m_b)
    kw = {n: v for (n, _, _), v in zip(design.BEAM_FIELDS, BEAM)}
    m_b = kw["beam_density"] * kw["width"] * kw["thickness"]
    rho_f = m_b * solver.BETA_REF / (1 - solver.BETA_REF) / (math.pi * (kw["width"] ** 2 + kw["thickness"] ** 2) / 4)
    beam = solver.dimensional(**{**kw, "fluid_density": rho_f})
    assert beam.beta == pytest.approx(solver.BETA_REF, rel=1e-12)
    cp, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    assert f"{rho_f:.5g} kg/m³" in text and f"{beam.time_scale:.5g} s" in text
    assert f"{cp.c_cr * beam.EI / beam.length:.4g} N m" in text
    assert f"{cp.omega_cr / (2 * math.pi * beam.time_scale):.4g} Hz" in text
    assert f"{wf.wave_speed * beam.length / beam.time_scale:.4g} m/s" in text
    assert "the page's β = 0.9822 sets the fluid density" in text  # the field's gives another beta
    groups, point = design.units_view([None] + BEAM[1:], sel)
    assert "must be a number" in str(groups) and point == []
