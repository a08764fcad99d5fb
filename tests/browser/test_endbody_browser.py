"""The end body card in headless Chromium (issue 29 item 4; dev server, shipped atlas): a fin in
the URL computes its map on demand (the progress bar shows), the card and the critical point
card show the fin's values (the solver's with that end body), a bad value is clamped with a
message, and the toggle draws the study's beam's critical curve over the fin's map."""
from __future__ import annotations

import solver
from app import flow
from app.figures import fmt, kind_label
from pages import fig, goto, severe, text, wait_for, metric
from solver import codec

try:
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    By = None

BUSY_JS = "var b = document.getElementById('surface-busy'); return b ? b.style.display : null;"
PROGRESS_JS = "var p = document.getElementById('surface-progress'); return p ? [p.value, p.max] : null;"
#: the freq-map's traces of the study's curve (trace group 'study'): [visible, name], and the
#: legend's entries drawn
STUDY_JS = """
var g = document.querySelector('#freq-map .js-plotly-plot');
if (!g || !g.data) { return null; }
var t = g.data.filter(function (t) { return t.meta && t.meta.group === 'study'; });
var legend = Array.prototype.map.call(g.querySelectorAll('.legend .legendtext'), function (e) { return e.textContent; });
return {traces: t.map(function (t) { return [t.visible, t.name, (t.x && (t.x.length || (t.x.bdata || '').length)) || 0]; }),
        legend: legend};
"""


#: the subplot titles of the loci in u_e (each with its beam's flow limits, app.flow._limits)
FLOW_TITLES_JS = """
var g = document.querySelector('#flow .js-plotly-plot');
return g && g.layout && g.layout.annotations ? g.layout.annotations.map(function (a) { return a.text; }) : null;
"""


def _thumb(d, name):
    return float(d.find_element(By.CSS_SELECTOR, f"#end-{name} [role=slider]").get_attribute("aria-valuenow"))


def test_a_fin_in_the_url_computes_its_map_and_shows_its_critical_point(page_server, make_driver, artifacts):
    d = make_driver()
    d.get(page_server + "/?case=3&mu=0.5&phi=-1")
    # the fin's surfaces are not in the atlas: computed in the background, its progress shown
    seen = wait_for(lambda: d.execute_script(BUSY_JS) == "flex" and d.execute_script(PROGRESS_JS),
                    "the surfaces' progress bar")
    assert seen is not None
    wait_for(lambda: "end body μ = 0.5, j = 0, φ = -1" in (fig(d, "freq-map") or {}).get("title", "")
             and "heatmap" in fig(d, "freq-map")["types"] and d.execute_script(BUSY_JS) == "none",
             "the fin's frequency map", progress=lambda: d.execute_script(PROGRESS_JS))
    assert "atlas' resolution" in text(d, "surface-status") and "end body" in text(d, "surface-status")
    # the card shows the URL's values
    assert (_thumb(d, "mu"), _thumb(d, "j"), _thumb(d, "phi")) == (0.5, 0.0, -1.0)
    assert text(d, "end-text") == "end body: μ = 0.5, j = 0, φ = -1"
    # the critical point card: the solver's values with that end body (not the atlas')
    ref = solver.critical(solver.CASES[3], 0.85, 5.0, end=solver.EndBody(0.5, 0.0, -1.0))
    study = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert ref.kind != study.kind  # the fin changes what the card shows
    wait_for(lambda: metric(d, "kind") == kind_label(ref.kind), "the fin's critical point")
    assert metric(d, "c_cr") == fmt(ref.c_cr) and metric(d, "source") == "computed"
    assert metric(d, "end body μ, j, φ") == "0.5, 0, -1"
    assert d.current_url.endswith("/?case=3&gamma=0.85&u_e=5&mu=0.5&phi=-1")
    # the toggle: the study's beam's band boundaries over the fin's map, with a legend entry
    got = d.execute_script(STUDY_JS)
    assert len(got["traces"]) == 1 and got["traces"][0][0] is False and got["traces"][0][2] > 0
    box = d.find_element(By.CSS_SELECTOR, "#end-overlay input[type=checkbox]")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", box)
    box.click()
    got = wait_for(lambda: (lambda g: g if g["traces"][0][0] is True else None)(d.execute_script(STUDY_JS)),
                   "the study's curve shown")
    assert got["traces"][0][1] in got["legend"]
    card = d.find_element(By.ID, "end-text")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", card)
    d.save_screenshot(str(artifacts / "endbody-card.png"))
    # the Argand card's u_e tab: the loci in u_e at c = 0 of the beams with this end body, computed
    # on demand, their flow limits the solver's (not the study's beam's)
    ref = solver.atlas_flow_loci(solver.BETA_REF, end=solver.EndBody(0.5, 0.0, -1.0))
    want = [flow._limits(codec.encode_loci(*ref[bc], "u_e")) for bc in ("pinned", "cantilever")]
    study = [flow._limits(codec.encode_loci(*lx, "u_e")) for lx in solver.load_shipped_flow()[1].values()]
    assert sorted(want) != sorted(study)
    goto(d, "/?case=3&gamma=0.85&u_e=5&mu=0.5&phi=-1&tab=u_e", lambda d: all(
        any(w in t for t in (d.execute_script(FLOW_TITLES_JS) or [])) for w in want))
    assert severe(d) == []


def test_a_bad_end_body_in_the_url_is_clamped_with_a_message(page_server, make_driver):
    d = make_driver()
    d.get(page_server + "/?case=3&mu=-1&phi=abc")
    msg = wait_for(lambda: text(d, "message"), "the message")
    assert "mu must be a number in [0, 2] for the end body (the page's range), got '-1'; using the nearest bound 0" in msg
    assert "phi must be a number in [-5, 1]" in msg and "got 'abc'; using 0" in msg
    wait_for(lambda: d.current_url.endswith("/?case=3&gamma=0.85&u_e=5"), "the address put right")
    assert text(d, "end-text").startswith("the study's beam")
    assert (_thumb(d, "mu"), _thumb(d, "phi")) == (0.0, 0.0)
    wait_for(lambda: "moment/slope/+" in (fig(d, "freq-map") or {}).get("title", ""), "the study's map")
    assert "end body" not in fig(d, "freq-map")["title"] and "precomputed atlas" in text(d, "surface-status")
    assert severe(d) == []


def test_a_fin_in_si_units_sets_the_end_body_while_the_units_card_is_open(page_server, make_driver):
    from app.design import BEAM_FIELDS, at_beta
    from app.endbody import SI_FIELDS
    d = make_driver()
    d.get(page_server + "/?case=3")
    wait_for(lambda: "heatmap" in (fig(d, "freq-map") or {}).get("types", []), "the map")
    assert not d.find_element(By.ID, "end-si").is_displayed()  # the units card is closed
    summary = d.find_element(By.ID, "units-summary")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", summary)
    summary.click()
    wait_for(lambda: d.find_element(By.ID, "end-si").is_displayed(), "the fin's SI fields")
    button = d.find_element(By.ID, "end-fin")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", button)
    button.click()
    values = [v for _, _, v in BEAM_FIELDS]  # the units card's defaults, at the page's beta
    beam, rho_f = at_beta(values, solver.BETA_REF)
    end = solver.fin_end_body(beam, values[1], values[2], rho_f, *(v for _, _, v in SI_FIELDS)).end
    want = f"end body: μ = {end.mu:.4g}, j = {end.j:.4g}, φ = {end.phi:.4g}"
    wait_for(lambda: text(d, "end-text") == want, "the fin's end body on the card")
    assert f"μ = {end.mu:.4g}" in text(d, "end-fin-text") and "added mass" in text(d, "end-fin-text")
    assert f"mu={end.mu!r}" in d.current_url and f"phi={end.phi!r}" in d.current_url
    wait_for(lambda: f"μ = {end.mu:.4g}" in (fig(d, "freq-map") or {}).get("title", "")
             and d.execute_script(BUSY_JS) == "none", "the fin's map",
             progress=lambda: d.execute_script(PROGRESS_JS))
    # the sliders show the fin's values as they are (off the sliders' steps: not snapped back)
    assert (_thumb(d, "mu"), _thumb(d, "j"), _thumb(d, "phi")) == (end.mu, end.j, end.phi)
    assert text(d, "end-text") == want
    assert severe(d) == []
