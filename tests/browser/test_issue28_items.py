"""The page as a referee reads it (issue 28, items 1-10), each as seen in headless Chromium.

One Chromium for the module on the shipped atlas (dev server), moved between views by URL.
Texts are read with tests/browser/legible.py (the boxes of the SVG text nodes as drawn).
"""
from __future__ import annotations

import math
import re
from types import SimpleNamespace

import numpy as np
import pytest

import solver
from legible import problems, texts
from pages import fig, goto, metric, open_page, severe, text, wait_for
from test_legibility import SYMBOL_RE, settle

try:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    ActionChains = By = None


@pytest.fixture(scope="module")
def page(page_server, browsers):
    d = browsers.take()
    d.set_window_size(1600, 1400)
    open_page(d, page_server + "/")
    yield SimpleNamespace(d=d, base=page_server)
    browsers.give(d)


def _width(d, w):
    d.set_window_size(w, 1400)
    wait_for(lambda: d.execute_script("return innerWidth;") == w, f"the window at {w} px")


def _click(d, css):
    el = d.find_element(By.CSS_SELECTOR, css)
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", el)
    el.click()


def _legend(d, gid):
    return d.execute_script("return Array.prototype.map.call(document.querySelectorAll('#' + arguments[0]"
                            " + ' .legend .legendtext'), function (e) { return e.textContent; });", gid)


def _flow_shown(d):
    return any(n.startswith("k = ") for n in (fig(d, "flow") or {}).get("names", []))


def test_1_loci_in_u_e_titles_apart_and_the_flow_limits_named(page):
    """Item 1: the subplot titles apart and within the card, no label cut, the stars in the legend."""
    d = page.d
    goto(d, "/?case=1&tab=u_e", _flow_shown)
    for w in (390, 1600):
        _width(d, w)
        settle(d, f"the loci in u_e at {w} px")
        assert problems(texts(d, "flow"), SYMBOL_RE) == [], w
    assert "flow limit" in _legend(d, "flow")
    anns = fig(d, "flow")["annotations"]
    assert any("pinned-free beam" in a and "u<sub>e</sub> = " in a for a in anns), anns  # the limits' u_e
    _width(d, 1600)


def test_2_after_a_pick_on_the_loci_in_u_e_the_dropdown_names_it_and_psf_zero_is_0(page):
    """Item 2: after a pick on the loci in u_e the branch / mode dropdown says what the inspector
    shows (that pick, not 'critical crossing'), and choosing a branch there returns to the loci
    in c; PSF = min|dphi/du| / max|dphi/du| of a standing wave is a rounding zero (1.6e-17
    seen), written 0 (app.point.PSF_ZERO)."""
    d = page.d
    goto(d, "/?case=1&tab=u_e&pick=pinned,2,2.00149", lambda d: "(loci in uₑ)" in text(d, "inspector-text"))
    words = text(d, "inspector-text")
    assert "branch k = 2 of the pinned-free beam (loci in uₑ)" in words, words
    shown = wait_for(lambda: (lambda t: t if "loci in uₑ" in t else None)(text(d, "mode")), "the dropdown's pick",
                     timeout=30)  # the view the selection's answer carries: no computation to wait for
    assert "critical crossing" not in shown and "branch k = 2 of the pinned-free beam" in shown, shown
    psf = re.search(r"PSF = ([^,]+),", words).group(1)
    assert psf == "0" or float(psf) >= 1e-12, words
    _click(d, "#mode")  # a branch chosen there: the loci in c's eigenvalue, the pick gone
    option = wait_for(lambda: d.find_element(By.XPATH, "//*[@role='option'][normalize-space(.)='branch k = 1']"),
                      "the branch options")
    d.execute_script("arguments[0].scrollIntoView({block: 'nearest'}); arguments[0].click();", option)
    wait_for(lambda: "mode=1" in d.current_url and "pick=" not in d.current_url, "branch 1 in the URL")
    wait_for(lambda: "loci in uₑ" not in text(d, "inspector-text") and text(d, "mode") == "branch k = 1",
             "the inspector on branch 1 of the loci in c")


def test_4_the_3d_surface_has_titled_axes_and_the_maps_log_colour_scale(page):
    """Item 4: u_e, gamma, |c_cr| on the 3D axes; its colours are log10 |c_cr| on the map's scale."""
    d = page.d
    goto(d, "/?case=3", lambda d: "moment/slope/+" in (fig(d, "argand") or {}).get("title", ""))
    _click(d, "#stability-view input[value='map']")
    cmap = wait_for(lambda: d.execute_script(
        "var g = document.querySelector('#stability .js-plotly-plot');"
        "return g.layout.coloraxis ? g._fullLayout.coloraxis : null;"), "the |c_cr| map")
    _click(d, "#stability-view input[value='surface']")
    got = wait_for(lambda: d.execute_script("""
        var g = document.querySelector('#stability .js-plotly-plot');
        if (!g._fullLayout.scene) { return null; }
        var s = g._fullLayout.scene, t = g._fullData[1], rows = function (a) {
          return a ? Array.prototype.map.call(a, function (r) { return Array.from(r); }) : null; };
        return {titles: [s.xaxis.title.text, s.yaxis.title.text, s.zaxis.title.text],
                z: rows(t.z), sc: rows(t.surfacecolor), scale: t.colorscale, cmin: t.cmin, cmax: t.cmax,
                ticks: t.colorbar ? t.colorbar.ticktext : null};"""), "the 3D surface")
    assert all(SYMBOL_RE.search(t or "") for t in got["titles"]), got["titles"]
    assert "uₑ" in got["titles"][0] and "γ" in got["titles"][1] and "|c_cr|" in got["titles"][2]
    assert got["sc"] is not None, "the surface is coloured by its height z, not by log10 |c_cr|"
    z, sc = np.array(got["z"], float), np.array(got["sc"], float)
    on = np.isfinite(z) & (z > 0)
    assert on.sum() > 100 and np.allclose(sc[on], np.log10(z[on]), atol=1e-5)  # float32 on the wire
    assert got["scale"] == cmap["colorscale"] and (got["cmin"], got["cmax"]) == (cmap["cmin"], cmap["cmax"])
    assert got["ticks"] == cmap["colorbar"]["ticktext"]
    _click(d, "#stability-view input[value='map']")


@pytest.mark.parametrize("case", [1, 2, 4, 5])
def test_5_the_c_cr_label_and_the_loci_stay_in_the_argand_view(page, case):
    """Item 5: the c_cr label inside the plot (cases 1, 2, 4); a locus entering the view is drawn
    whole (case 5's branch 2 ran out at the right edge)."""
    d = page.d
    key = solver.CASES[case].key
    goto(d, f"/?case={case}", lambda d: key in (fig(d, "argand") or {}).get("title", ""))
    settle(d, f"case {case}")
    out = d.execute_script("""
        var g = document.querySelector('#argand .js-plotly-plot'), r = g._fullLayout.xaxis.range, out = [];
        g._fullData.forEach(function (t) {
          if (!/^k = /.test(t.name)) { return; }
          var x = Array.from(t.x), inside = x.some(function (v) { return v >= r[0] && v <= r[1]; });
          if (inside && Math.max.apply(null, x) > r[1]) { out.push(t.name); }
        });
        return out;""")
    assert out == [], out  # no locus that enters the view leaves it at the right
    got = texts(d, "argand")
    assert [t for t in got["texts"] if t["text"].startswith("ccr")], got["texts"]
    assert problems(got, SYMBOL_RE) == []


def test_6_the_truncation_shade_is_seen_and_its_legend_whole(page):
    """Item 6: the shade in a colour no map uses (not a faint white), its legend entry whole, the
    u_e axis title clear of the tick labels (legible.problems)."""
    d = page.d
    goto(d, "/?case=3", lambda d: "moment/slope/+" in (fig(d, "freq-map") or {}).get("title", ""))
    _click(d, "#truncation-shade input[type=checkbox]")
    shade = wait_for(lambda: d.execute_script("""
        var g = document.querySelector('#freq-map .js-plotly-plot');
        var t = g._fullData.find(function (t) { return t.name === 'truncation-sensitive' && t.visible === true; });
        return t ? t.colorscale[0][1] : null;"""), "the truncation shade")
    r, g, b, a = (float(v) for v in re.findall(r"[\d.]+", shade))
    assert a >= 0.5 and min(r, g, b) < 128, shade  # opaque enough, not white
    settle(d, "the shade")
    assert problems(texts(d, "freq-map"), SYMBOL_RE) == []
    assert any("truncation-sensitive" in t for t in _legend(d, "freq-map"))
    _click(d, "#truncation-shade input[type=checkbox]")


def test_7_the_propulsion_titles_fit_a_phone(page):
    d = page.d
    goto(d, "/?case=3", lambda d: "moment/slope/+" in (fig(d, "freq-map") or {}).get("title", ""))
    _width(d, 390)
    settle(d, "a phone")
    try:
        assert problems(texts(d, "propulsion"), SYMBOL_RE) == []
    finally:
        _width(d, 1600)


RAW = re.compile(r"eta_te|Omega_cr|omega_cr|\bc_cr\b|\bu_e\b|Ω_cr")


def test_8_design_search_labels_apart_symbols_and_which_speed_is_used(page):
    """Item 8: the Pareto plot's candidates named in its legend (no labels on one another), symbols
    rather than raw names in its titles, table headers and status line, each speed field beside
    its choice and the one not used dimmed."""
    d = page.d
    _click(d, "#design-run")
    wait_for(lambda: d.find_elements(By.CSS_SELECTOR, "#design-pareto .js-plotly-plot"), "the design result")
    settle(d, "the design result")
    got = texts(d, "design-pareto")
    assert problems(got, SYMBOL_RE) == []
    names = _legend(d, "design-pareto")
    assert "moment/slope/+" in names and "Pareto set" in names
    titles = [t["text"] for t in got["texts"] if t["role"] in ("title", "axis title")]
    heads = [e.text for e in d.find_elements(By.CSS_SELECTOR, "#design-table th")]
    for words in titles + heads + [text(d, "design-status")]:
        assert not RAW.search(words), words
    opacity = lambda css: float(d.execute_script(  # noqa: E731
        "return getComputedStyle(document.querySelector(arguments[0])).opacity;", css))
    assert opacity(".design-field-ue") == 1 and opacity(".design-field-speed") < 1
    label = d.find_element(By.CSS_SELECTOR, "label[for='design-ue']").rect
    field = d.find_element(By.CSS_SELECTOR, "#design-ue").rect
    # beside its label: on its line, within 30 px (Dash's "-" stepper between them put it 37 px away)
    assert abs(label["y"] - field["y"]) < 30 and 0 <= field["x"] - (label["x"] + label["width"]) < 30


def test_9_the_units_card_describes_the_beam_the_page_shows(page):
    """Item 9: the card's beam takes the page's beta (its fluid density set from it,
    app.design.at_beta): its beta is the page's, its point values are the page's metrics, and its
    default U_e gives the page's default u_e = 5 (to the shown digits)."""
    d = page.d
    goto(d, "/?case=3&gamma=0.85&u_e=5", lambda d: "moment/slope/+" in (fig(d, "argand") or {}).get("title", ""))
    if d.find_element(By.ID, "units-details").get_attribute("open") is None:
        _click(d, "#units-summary")
    rows = wait_for(lambda: {r.find_element(By.TAG_NAME, "th").text: r.find_element(By.TAG_NAME, "td").text
                             for r in d.find_elements(By.CSS_SELECTOR, "#units-groups tr")
                             if r.find_elements(By.TAG_NAME, "th") and r.find_elements(By.TAG_NAME, "td")},
                    "the units card's groups")
    assert float(rows["β"]) == pytest.approx(solver.BETA_REF, abs=1e-4), rows
    assert float(rows["uₑ (at the Uₑ above)"]) == pytest.approx(5.0, abs=0.01), rows
    point = wait_for(lambda: {r.find_elements(By.TAG_NAME, "th")[0].text: r.find_elements(By.TAG_NAME, "td")[0].text
                              for r in d.find_elements(By.CSS_SELECTOR, "#units-point tr")
                              if r.find_elements(By.TAG_NAME, "td")}, "the units card's point")
    assert float(point["c_cr"]) == pytest.approx(float(metric(d, "c_cr")), rel=1e-3)


def test_10_small_things(page):
    """Item 10: the slider tooltip gone after a drag and a map click; the propulsion caption names
    no case it may not be showing; which thrust the metrics' row is; the eta scale without a grey
    midpoint (the drag colour); the inspector's legend in fractions of pi; round slider marks."""
    d = page.d
    goto(d, "/?case=3&gamma=0.85&u_e=5", lambda d: "moment/slope/+" in (fig(d, "argand") or {}).get("title", ""))
    thumb = d.find_element(By.CSS_SELECTOR, "#u_e [role=slider]")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", thumb)
    ActionChains(d).click_and_hold(thumb).move_by_offset(-20, 0).release().perform()
    wait_for(lambda: "u_e=5&" not in d.current_url + "&", "the dragged point")
    gd = d.find_element(By.CSS_SELECTOR, "#freq-map .js-plotly-plot")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
    ActionChains(d).move_to_element(gd).click().perform()
    wait_for(lambda: d.execute_script(
        "return Array.prototype.every.call(document.querySelectorAll('.dash-slider-tooltip'),"
        " function (e) { return getComputedStyle(e).display === 'none'; });"), "the slider tooltips hidden",
        timeout=60)  # a style, at once after the click: not a computation to wait for
    assert "case 3" not in text(d, "propulsion-eta-words")
    th = [e.text for e in d.find_elements(By.CSS_SELECTOR, "#metrics th")]
    assert "thrust F (of η)" in th and any(t.startswith("thrust F") and "te" in t for t in th), th
    scale = d.execute_script("var t = document.querySelector('#propulsion .js-plotly-plot')._fullData.find("
                             "function (t) { return t.name === 'η'; }); return t.colorscale;")
    for _, colour in scale:  # every colour of the eta scale as drawn: a colour, not a grey like the drag's
        r, g, b = (int(colour[i:i + 2], 16) for i in (1, 3, 5)) if colour.startswith("#") else \
            (int(float(v)) for v in re.findall(r"[\d.]+", colour)[:3])
        assert max(r, g, b) - min(r, g, b) > 30, scale
    names = [n for n in fig(d, "inspector")["names"] if "π" in n or n == "0"]
    assert names == ["0", "π/4", "π/2", "3π/4", "π", "5π/4", "3π/2", "7π/4"], names
    for sid, lo, hi in (("gamma", *solver.gamma_domain("slope")), ("u_e", *solver.u_e_domain("moment"))):
        marks = [float(e.text) for e in d.find_elements(By.CSS_SELECTOR, f"#{sid} .dash-slider-mark")]
        inner = [v for v in marks if lo < v < hi]
        assert marks and all(math.isclose(v * 4, round(v * 4), abs_tol=1e-9) or
                             math.isclose(v * 20, round(v * 20), abs_tol=1e-9) for v in inner), marks
    assert severe(d) == []


#: the boxes of the selection's cross on the frequency map and of its labels on the data (the
#: bands' Π_j: annotations at a data point), with their data positions
CROSS_JS = """
var host = document.getElementById('freq-map'), gd = host.querySelector('.js-plotly-plot');
var m = host.querySelector('.sel-marker[data-i="0"]');
if (!gd || !gd._fullLayout || !m || getComputedStyle(m).display !== 'block') { return null; }
function box(r) { return {x0: r.left, y0: r.top, x1: r.right, y1: r.bottom}; }
var out = {cross: box(m.getBoundingClientRect()), labels: []};
gd.querySelectorAll('.annotation').forEach(function (e) {
  var a = gd._fullLayout.annotations[parseInt(e.getAttribute('data-index'), 10)];
  if (a && a.xref === 'x' && a.yref === 'y') {
    var b = box(e.getBoundingClientRect());
    b.text = e.textContent.replace(/\\u200b/g, ''); b.x = a.x; b.y = a.y;
    out.labels.push(b);
  }
});
return out;"""


def _covered(got):
    """The band labels under the cross (its box and the 1 px its rotated arms reach beyond it)."""
    c = got["cross"]
    return [t["text"] for t in got["labels"] if min(t["x1"], c["x1"] + 1) > max(t["x0"], c["x0"] - 1)
            and min(t["y1"], c["y1"] + 1) > max(t["y0"], c["y0"] - 1)]


def test_10_the_selection_cross_covers_no_band_label(page):
    """Item 10: the cross at the selection hid a Π_j label in case 2 (Π_6, under the cross at
    (0.85, 5)); a label the cross would cover is moved clear of it, and stays legible; the same
    with the selection put on a label's own point (case 3's Π_1)."""
    d = page.d
    key = solver.CASES[2].key
    goto(d, "/?case=2&gamma=0.85&u_e=5", lambda d: key in (fig(d, "freq-map") or {}).get("title", ""))
    settle(d, "case 2's map")
    got = wait_for(lambda: d.execute_script(CROSS_JS), "the cross on case 2's map")
    assert len(got["labels"]) > 3 and _covered(got) == [], got
    assert problems(texts(d, "freq-map"), SYMBOL_RE) == []
    key = solver.CASES[3].key
    goto(d, "/?case=3", lambda d: key in (fig(d, "freq-map") or {}).get("title", ""))
    settle(d, "case 3's map")
    first = wait_for(lambda: d.execute_script(CROSS_JS), "the cross on case 3's map")["labels"][0]
    centre = (first["x0"] + first["x1"]) / 2
    goto(d, f"/?case=3&gamma={first['y']:.6g}&u_e={first['x']:.6g}",  # the cross onto the label's point
         lambda d: (lambda g: g and abs((g["cross"]["x0"] + g["cross"]["x1"]) / 2 - centre) < 15)(
             d.execute_script(CROSS_JS)))
    settle(d, "the selection on a label")
    got = wait_for(lambda: (lambda g: g if g and _covered(g) == [] else None)(d.execute_script(CROSS_JS)),
                   f"{first['text']} moved clear of the cross", timeout=60)  # a relayout, at once: not a computation
    assert problems(texts(d, "freq-map"), SYMBOL_RE) == []
