"""The view choices of issue 11 in headless Chromium (dev server, shipped atlas): eta_te next to the
study's eta on the propulsion panel, the truncation-sensitive shade on the frequency map, and an
off-step point (a design candidate's continuous gamma) kept exactly by the URL, the sliders and
the critical point.

References: the shipped atlas (solver.load_shipped_atlas) and solver.critical at the exact point.
"""
from __future__ import annotations

import numpy as np

import solver

from pages import metric, open_page, severe, text, wait_for

try:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
except ImportError:  # the browser_installed fixture fails with a clear message
    By = Keys = None

GROUPS_JS = """
var g = document.querySelector('#' + arguments[0] + ' .js-plotly-plot');
if (!g || !g.data || !g._fullLayout) { return null; }
var out = {title: ((g.layout.annotations || [])[0] || {}).text || '', groups: {}};
g.data.forEach(function (t) {  // the figure as given (plotly drops meta of a hidden trace)
  var grp = t.meta && t.meta.group;
  if (grp) { (out.groups[grp] = out.groups[grp] || []).push([t.name, t.visible !== false]); }
});
return out;
"""


def groups(d, gid):
    return d.execute_script(GROUPS_JS, gid)


def _shown(d, gid, group):
    """Whether every trace of the group is drawn (None while the figure is not there)."""
    got = groups(d, gid)
    if not got or group not in got["groups"]:
        return None
    return all(v for _, v in got["groups"][group])


def test_propulsion_eta_te_choice_and_truncation_shade(page_server, make_driver, artifacts):
    d = make_driver()
    open_page(d, page_server + "/?case=1&gamma=0.5&u_e=5")
    r = solver.load_shipped_atlas()[solver.CASES[1].key]
    i, j = int(np.argmin(abs(r.gamma - 0.5))), int(np.argmin(abs(r.u_e - 5.0)))
    # the study's eta by default, eta_te hidden; both explained on the page
    wait_for(lambda: _shown(d, "propulsion", "eta") is True and _shown(d, "propulsion", "eta_te") is False,
             "the study's eta shown first")
    words = text(d, "propulsion-eta-words")
    assert "joint term" in words and "η_te ≤ 1 wherever" in words
    assert "Froude efficiency η" in groups(d, "propulsion")["title"]
    wait_for(lambda: metric(d, "η_te") == f"{r.eta_te[i, j]:.4g}", "eta_te among the point's values")
    d.find_element(By.CSS_SELECTOR, "#propulsion-eta input[value='eta_te']").click()
    wait_for(lambda: _shown(d, "propulsion", "eta_te") is True and _shown(d, "propulsion", "eta") is False,
             "eta_te on the propulsion map")
    assert "trailing-edge efficiency" in groups(d, "propulsion")["title"]
    # the shade of the truncation-sensitive regions: off, then on with its legend
    assert _shown(d, "freq-map", "truncation") is False
    d.find_element(By.CSS_SELECTOR, "#truncation-shade input[type=checkbox]").click()
    wait_for(lambda: _shown(d, "freq-map", "truncation") is True, "the truncation shade")
    legend = [n for n, _ in groups(d, "freq-map")["groups"]["truncation"] if "two more branches" in n]
    assert legend and f"{100 * r.truncation_sensitive.mean():.1f} % of the map" in legend[0]
    drawn = d.execute_script("return Array.prototype.map.call(document.querySelectorAll("
                             "'#freq-map .legend .legendtext'), function (e) { return e.textContent; });")
    assert any("truncation-sensitive" in t and "> 1 %" in t for t in drawn), drawn
    d.save_screenshot(str(artifacts / "views.png"))
    # a surface shown again from the page's copy keeps the choices
    d.find_element(By.CSS_SELECTOR, '#case label[data-option-index="2"]').click()  # case 3
    wait_for(lambda: "case=3" in d.current_url and _shown(d, "freq-map", "truncation") is True
             and _shown(d, "propulsion", "eta_te") is True, "the choices kept on another surface")
    assert severe(d) == []


def test_off_step_gamma_is_kept_by_url_slider_and_point(page_server, make_driver):
    g = 0.7538123  # between the slider's steps (0.75 and 0.76 give other values)
    want = solver.critical(solver.CASES[3], g, 5.0)
    snapped = solver.critical(solver.CASES[3], 0.75, 5.0)
    assert f"{want.c_cr:.4g}" != f"{snapped.c_cr:.4g}"
    d = make_driver()
    d.get(page_server + f"/?case=3&gamma={g}&u_e=5")
    box = lambda sid: d.find_element(By.CSS_SELECTOR, f"#{sid} input[type=number]")
    wait_for(lambda: metric(d, "c_cr") == f"{want.c_cr:.4g}" and metric(d, "Ω_cr") == f"{want.omega_cr:.4g}",
             "the critical point at the exact gamma")
    assert f"gamma={g}" in d.current_url and float(box("gamma").get_attribute("value")) == g
    words = text(d, "point-text")
    assert f"γ = {g:.10g}" in words and "between the sliders' steps" in words
    # another slider moves: gamma stays exact in the URL, the slider and the point
    box("u_e").send_keys(Keys.CONTROL, "a")
    box("u_e").send_keys("6", Keys.TAB)  # the slider commits a typed value on blur
    at6 = solver.critical(solver.CASES[3], g, 6.0)
    wait_for(lambda: "u_e=6" in d.current_url and metric(d, "c_cr") == f"{at6.c_cr:.4g}",
             "the critical point at (exact gamma, 6)")
    assert f"gamma={g}" in d.current_url and float(box("gamma").get_attribute("value")) == g
    assert f"γ = {g:.10g}, uₑ = 6" in text(d, "point-text")
    assert severe(d) == []
