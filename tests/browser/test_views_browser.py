"""The view choices of issue 11 in headless Chromium (dev server, shipped atlas): eta_te next to the
study's eta on the propulsion panel, the truncation-sensitive shade on the frequency map, and an
off-step point (a design candidate's continuous gamma) kept exactly by the URL, the sliders and
the critical point; |c_cr| as a map (no WebGL scene on the way of a selection) and its 3D surface
on request.

References: the shipped atlas (solver.load_shipped_atlas) and solver.critical at the exact point.
"""
from __future__ import annotations

from urllib.parse import parse_qsl, urlsplit

import numpy as np
import pytest

import solver

from pages import REQUESTS, fig, metric, open_page, severe, text, wait_for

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
    assert "joint term" in words and "ηₜₑ ≤ 1 wherever" in words
    assert "Froude efficiency η" in groups(d, "propulsion")["title"]
    wait_for(lambda: metric(d, "η_te") == f"{r.eta_te[i, j]:.4g}", "eta_te among the point's values")
    d.find_element(By.CSS_SELECTOR, "#propulsion-eta input[value='eta_te']").click()
    wait_for(lambda: _shown(d, "propulsion", "eta_te") is True and _shown(d, "propulsion", "eta") is False,
             "eta_te on the propulsion map")
    assert "trailing-edge<br>efficiency" in groups(d, "propulsion")["title"]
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


STABILITY_JS = """
var host = document.getElementById('stability'), g = host.querySelector('.js-plotly-plot');
if (!g || !g.data || !g._fullLayout) { return null; }
var out = {title: (g.layout.title && g.layout.title.text) || '', gl3d: !!g._fullLayout._has('gl3d'),
           types: g.data.map(function (t) { return t.type || 'scatter'; }), surface3d: 'surface3d' in g.layout,
           canvases: host.querySelectorAll('.gl-container canvas').length, marker: null, at: null, pin: null};
if (g.data[0].type === 'scatter3d') {
  out.pin = [Array.from(g.data[0].x || []), Array.from(g.data[0].y || [])];
} else {
  var fl = g._fullLayout, el = host.querySelector('.sel-marker[data-i="0"]');
  var hr = host.getBoundingClientRect(), gr = g.getBoundingClientRect();
  if (el && el.style.display === 'block') {  // the cross's centre, in data coordinates
    out.marker = [fl.xaxis.p2l(parseFloat(el.style.left) - (gr.left - hr.left) - fl.xaxis._offset),
                  fl.yaxis.p2l(parseFloat(el.style.top) - (gr.top - hr.top) - fl.yaxis._offset)];
  }
  var t = g._fullData[0], i = arguments[0], j = arguments[1];  // |c_cr| of node (i, j) as drawn
  out.at = t.customdata ? [t.customdata[i][j], t.z[i][j]] : null;
  out.px = [fl._size.l + fl.xaxis.l2p(arguments[2]) - gr.width / 2,
            fl._size.t + fl.yaxis.l2p(arguments[3]) - gr.height / 2];
}
return out;
"""


def _point(d):
    """(gamma, u_e) of the page's URL, or None."""
    q = dict(parse_qsl(urlsplit(d.current_url).query))
    try:
        return float(q["gamma"]), float(q["u_e"])
    except (KeyError, ValueError):
        return None


def test_stability_map_by_default_and_3d_surface_on_request(page_server, make_driver, artifacts):
    """|c_cr| is a 2D map (log colour scale, the selected point a cross the browser moves, no
    WebGL scene); the toggle shows the 3D surface with its pin at the selection, which follows a
    new selection; back to the map, the cross is at the point."""
    from selenium.webdriver.common.action_chains import ActionChains
    d = make_driver()
    open_page(d, page_server + "/?case=3&gamma=0.85&u_e=5")
    r = solver.load_shipped_atlas()[solver.CASES[3].key]
    i, j = int(np.argmin(abs(r.gamma - 0.85))), int(np.argmin(abs(r.u_e - 5.0)))
    st = lambda *a: d.execute_script(STABILITY_JS, *(a or (i, j, 5.0, 0.85)))  # noqa: E731
    got = wait_for(lambda: (lambda s: s if s and s["marker"] and s["at"] else None)(st()),
                   "the |c_cr| map with the selected point")
    assert not got["gl3d"] and got["canvases"] == 0 and set(got["types"]) <= {"heatmap", "scatter"}
    assert not got["surface3d"] and "moment/slope/+" in got["title"] and "Critical gain" in got["title"]
    c = abs(r.c_cr[i, j])  # the atlas' value at the node, on a log colour scale
    assert got["at"][0] == pytest.approx(c, rel=1e-6) and got["at"][1] == pytest.approx(np.log10(c), abs=1e-6)
    assert got["marker"] == pytest.approx([5.0, 0.85], abs=0.02)
    drawn = d.execute_script("return Array.prototype.map.call(document.querySelectorAll("
                             "'#stability .cbtitle, #stability .legendtext'), function (e) {"
                             " return e.textContent.replace(/\u200b/g, ''); });")
    assert "|ccr|" in drawn and any("unstable without feedback" in t for t in drawn), drawn
    # a click on the |c_cr| map selects that point (the cross follows, still no WebGL)
    gd = d.find_element(By.CSS_SELECTOR, "#stability .js-plotly-plot")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
    dx, dy = st(i, j, 8.0, 0.5)["px"]
    ActionChains(d).move_to_element_with_offset(gd, int(dx), int(dy)).click().perform()
    g, u = wait_for(lambda: (lambda p: p if p and p != (0.85, 5.0) else None)(_point(d)),
                    "the point clicked on the |c_cr| map")
    assert g == pytest.approx(0.5, abs=0.02) and u == pytest.approx(8.0, abs=0.1)  # the cell clicked
    wait_for(lambda: st()["marker"] == pytest.approx([u, g], abs=0.02), "the cross at the clicked point")
    assert not st()["gl3d"]
    # the 3D surface on request: its pin at the selection
    d.find_element(By.CSS_SELECTOR, "#stability-view input[value='surface']").click()
    got = wait_for(lambda: (lambda s: s if s and s["gl3d"] and s["pin"] else None)(st()), "the 3D surface")
    assert got["types"] == ["scatter3d", "surface"] and "moment/slope/+" in got["title"]
    assert got["pin"] == [[u, u], [g, g]]
    d.save_screenshot(str(artifacts / "stability-3d.png"))
    # a new selection moves the pin (the gamma slider, one step up)
    d.find_element(By.CSS_SELECTOR, "#gamma [role=slider]").send_keys(Keys.ARROW_RIGHT)
    g2, _ = wait_for(lambda: (lambda p: p if p and p[0] > g else None)(_point(d)), "the slider's point")
    assert g2 == pytest.approx(g + 0.01, abs=1e-9)
    wait_for(lambda: st()["pin"] == [[u, u], [g2, g2]], "the pin at the new point")
    # back to the map: no WebGL scene, the cross at the point
    d.find_element(By.CSS_SELECTOR, "#stability-view input[value='map']").click()
    wait_for(lambda: (lambda s: s and not s["gl3d"] and s["marker"]
                      and s["marker"] == pytest.approx([u, g2], abs=0.02))(st()), "the map again")
    assert severe(d) == []


def test_slider_drag_previews_the_atlas_metrics_and_a_value_set_by_the_page_asks_nothing(page_server, make_driver):
    """While the gamma slider is dragged (before release) the metrics show the atlas node under
    the thumb and the URL keeps the selection; on release the thumb's point is selected.  A value
    the page sets itself (a map click moves the sliders) sends no preview request: only a drag
    asks (the slider's drag_value follows its value)."""
    from selenium.webdriver.common.action_chains import ActionChains
    d = make_driver()
    open_page(d, page_server + "/?case=3&gamma=0.5&u_e=5")
    wait_for(lambda: metric(d, "c_cr") not in (None, "", "—"), "the metrics")
    atlas = solver.load_shipped_atlas()[solver.CASES[3].key]
    j = int(np.argmin(abs(atlas.u_e - 5.0)))
    thumb = d.find_element(By.CSS_SELECTOR, "#gamma [role=slider]")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", thumb)
    d.execute_script(REQUESTS)
    chain = ActionChains(d).click_and_hold(thumb)
    chain.move_by_offset(-40, 0).perform()  # held: not released
    try:
        def under_thumb():
            g = float(thumb.get_attribute("aria-valuenow"))
            i = int(np.argmin(abs(atlas.gamma - g)))
            shown = metric(d, "c_cr")
            return g != 0.5 and shown and abs(float(shown) - float(atlas.c_cr[i, j])) <= 1e-3 * abs(float(atlas.c_cr[i, j])) and g
        g = wait_for(under_thumb, "the metrics of the atlas node under the dragged thumb")
        assert "gamma=0.5&" in d.current_url  # not selected before release
        assert any(o.startswith("metrics.children") for o in d.execute_script("return window.__outputs;"))
    finally:
        ActionChains(d).release().perform()
    wait_for(lambda: f"gamma={float(thumb.get_attribute('aria-valuenow')):g}&" in d.current_url
             and f"gamma={g:g}&" in d.current_url, "the released point in the URL")
    gd = d.find_element(By.CSS_SELECTOR, "#freq-map .js-plotly-plot")  # a map click moves both sliders
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
    dx, dy = d.execute_script("""
        var g = arguments[0], fl = g._fullLayout, r = g.getBoundingClientRect();
        return [fl._size.l + fl.xaxis.l2p(3.0) - r.width / 2, fl._size.t + fl.yaxis.l2p(0.7) - r.height / 2];""", gd)
    ActionChains(d).move_to_element_with_offset(gd, round(dx), round(dy)).perform()
    d.execute_script(REQUESTS)
    ActionChains(d).click().perform()
    wait_for(lambda: "gamma=0.7&u_e=3" in d.current_url and "branch k" in text(d, "inspector-text"), "the clicked point")
    # the click's requests: the selection, then one answer for the Argand diagram and the inspector
    wait_for(lambda: d.execute_script("return window.__outputs.length;") >= 2, "the click's requests")
    outputs = d.execute_script("return window.__outputs;")
    assert not any(o.startswith("metrics.children") for o in outputs), outputs
    assert severe(d) == []


FLOW_TRACES = """
var found = null;
(function walk(x) {
  if (found !== null || !x || typeof x !== 'object') { return; }
  if (Array.isArray(x)) { x.forEach(walk); return; }
  if (x.props) {
    if (x.props.id === 'flow') { found = x.props.figure || {}; return; }
    Object.keys(x.props).forEach(function (k) { if (k !== 'figure' && k !== 'data') { walk(x.props[k]); } });
  } else {
    Object.keys(x).forEach(function (k) { walk(x[k]); });
  }
})(window.store.getState().layout);
return found === null ? null : (found.data || []).length;
"""


def test_the_loci_in_u_e_are_sent_when_their_tab_opens(page_server, make_driver):
    """The loci in u_e (~430 kB of figure) are not sent with a page whose Argand card shows the
    loci in c: the page holds their placeholder until their tab is opened, which asks for them."""
    d = make_driver()
    open_page(d, page_server + "/?case=3&gamma=0.85&u_e=5")
    wait_for(lambda: "branch k" in text(d, "inspector-text"), "the page loaded")
    assert d.execute_script(FLOW_TRACES) == 1  # the layout's placeholder: one empty trace
    d.execute_script(REQUESTS)
    tab = d.find_element(By.ID, "tab-u_e")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", tab)
    tab.click()
    wait_for(lambda: fig(d, "flow") and any(n.startswith("k = ") for n in fig(d, "flow")["names"]),
             "the loci in u_e drawn")
    assert d.execute_script(FLOW_TRACES) > 10
    assert any(o.startswith("..flow.figure") for o in d.execute_script("return window.__outputs;"))
    assert severe(d) == []


SURFACES_JS = """
var F = window.dash_clientside.flutter, C = window.dash_clientside, saved = C.callback_context;
var calls = arguments[0], out = [];
try {
  calls.forEach(function (c) {
    C.callback_context = {triggered: c.trig.map(function (p) { return {prop_id: p, value: null}; })};
    var r = F.surfaces(c.key, c.data, 'eta', [], 'map', [], null);
    out.push(r.slice(0, 3).map(function (f) {  // a figure shown: its title; left as it is: null
      return f === C.no_update ? null : ((f.layout && f.layout.title && (f.layout.title.text || f.layout.title)) || '');
    }).concat([r[4] === C.no_update ? null : r[4]]));  // and the status line
  });
} finally { C.callback_context = saved; }
return out;
"""


def test_a_new_key_merged_with_another_surfaces_answer_still_shows_its_surface(home):
    """Dash merges the inputs that change while a call is pending: a streamed part of another
    mechanism's surfaces (an older key's) can come in the same call as the key of a surface the
    page has a copy of (back at the start page).  The page shows its copy; a stale answer alone
    draws nothing, and an older key's run that ends (its callback wrote its status line) gets
    the shown surface's status line back.  (Before, the call returned at the stale answer and the page kept the other
    mechanism's maps: a design pick outside the atlas, then back home, once hung a test.)"""
    d = home
    key = {"key": solver.CASES[3].key, "beta": solver.BETA_REF}
    # names no real surface has: the page's copy of them (a final answer is kept) is never shown
    stale = {"name": "test/stale/-|0.5", "final": False, "status": "",
             "figures": [{"data": [], "layout": {"title": {"text": "a stale part"}}}, None, None]}
    ended = {**stale, "final": True, "status": "surfaces computed at the atlas' resolution (β = 0.5)"}
    shown, merged, alone, late = d.execute_script(SURFACES_JS, [
        {"trig": ["surface-key.data"], "key": key, "data": None},
        {"trig": ["surface-key.data", "surface-data.data"], "key": key, "data": stale},
        {"trig": ["surface-data.data"], "key": key, "data": stale},
        {"trig": ["surface-data.data"], "key": key, "data": {**ended, "name": "test/ended/-|0.25"}}])
    title = fig(d, "freq-map")["title"]
    assert solver.CASES[3].key in title and shown[0] == title  # the page's copy of case 3's maps
    assert "atlas" in shown[3] and "β" not in shown[3]  # with its own status line
    assert merged == shown, merged  # the key wins over the stale part in the same call
    assert alone == [None, None, None, None]  # a stale part alone: nothing redrawn
    # an older key's background run ends (it wrote its status line): the shown surface's again
    assert late == [None, None, None, shown[3]], late
    assert severe(d) == []


def test_the_first_load_asks_for_its_figures_without_the_selection_round_trip(page_server, make_driver):
    """The layout is built for the page's query (its Referer): the features ask for the figures
    of the point at once; the selection callback is called only for a query put right (then
    once: the address is rewritten and the message says why)."""
    d = make_driver()
    script = d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": REQUESTS})["identifier"]
    try:
        url = "/?case=6&gamma=0.5&u_e=4"
        open_page(d, page_server + url)
        wait_for(lambda: "angle/displacement/-" in fig(d, "freq-map")["title"]
                 and "angle/displacement/- at γ = 0.5, u<sub>e</sub> = 4" in fig(d, "argand")["title"],
                 "case 6's maps and Argand diagram at (0.5, 4)")
        outputs = d.execute_script("return window.__outputs;")
        assert not [o for o in outputs if "selection.data" in o], outputs  # no selection round trip
        assert [o for o in outputs if "argand.figure" in o] and [o for o in outputs if "surface-data.data" in o]
        assert d.current_url.endswith(url) and metric(d, "c_cr")
        assert d.find_element(By.CSS_SELECTOR, "#gamma [role=slider]").get_attribute("aria-valuenow") == "0.5"
        # a query put right (gamma below case 6's domain [0.3, 1]): the nearest bound, said
        open_page(d, page_server + "/?case=6&gamma=0.05&u_e=4")
        wait_for(lambda: d.current_url.endswith("/?case=6&gamma=0.3&u_e=4"), "the address put right")
        assert "0.3" in text(d, "message") and "gamma" in text(d, "message")
        wait_for(lambda: "angle/displacement/- at γ = 0.3, u<sub>e</sub> = 4" in fig(d, "argand")["title"],
                 "the Argand diagram at the bound")
        outputs = d.execute_script("return window.__outputs;")
        assert len([o for o in outputs if "selection.data" in o]) == 1, outputs
        assert severe(d) == []
    finally:
        d.execute_cdp_cmd("Page.removeScriptToEvaluateOnNewDocument", {"identifier": script})
