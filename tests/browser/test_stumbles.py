"""What a new user stumbled over (issue 14), each as seen in headless Chromium.

The app runs once for this module on the shipped atlas (dev server): colours of the loci,
efficiency a researcher doubts, the layout at 390 / 1280 / 1600 px, overlapping labels, raw
symbols, the beta box and background-run messages, URL fallbacks and the inspector's words.
"""
from __future__ import annotations

import re

import numpy as np
import pytest

import solver

from pages import fig, open_page, severe, text, wait_for

try:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
except ImportError:  # the browser_installed fixture fails with a clear message
    By = Keys = None

RECTS_JS = """
return Array.prototype.map.call(document.querySelectorAll(arguments[0]), function (e) {
  var r = e.getBoundingClientRect(), s = getComputedStyle(e);
  return {x0: r.left, y0: r.top, x1: r.right, y1: r.bottom, text: e.textContent,
          shown: r.width > 0 && r.height > 0 && s.visibility !== 'hidden' && s.display !== 'none'
                 && parseFloat(s.opacity || '1') > 0};
});"""


def rects(d, css):
    return [r for r in d.execute_script(RECTS_JS, css) if r["shown"]]


def overlap(a, b, tol=0.5) -> bool:
    return min(a["x1"], b["x1"]) - max(a["x0"], b["x0"]) > tol and \
        min(a["y1"], b["y1"]) - max(a["y0"], b["y0"]) > tol


LOCI_JS = """
var g = document.querySelector('#' + arguments[0] + ' .js-plotly-plot');
if (!g || !g._fullData) { return null; }
var out = {colours: {}, legend: [], scroll: 0};
g._fullData.forEach(function (t) {
  if (/^k = /.test(t.name || '')) {
    (out.colours[t.name] = out.colours[t.name] || []).push(t.line.color);
  }
});
g.querySelectorAll('.legend .traces .legendtext').forEach(function (e) { out.legend.push(e.textContent); });
var bar = g.querySelector('.legend .scrollbar');
out.scroll = bar ? bar.getBoundingClientRect().height : 0;
return out;
"""


def test_branch_keeps_one_colour_in_both_tabs_and_legend_in_order(page_server, make_driver):
    """Case 6 at (0.3, 3.2): every segment of branch k in k's colour, here and in the loci in u_e."""
    d = make_driver()
    d.get(page_server + "/?case=6&gamma=0.3&u_e=3.2")
    wait_for(lambda: "γ = 0.3" in fig(d, "argand")["title"] and "k = 5" in fig(d, "argand")["names"],
             "the Argand diagram of case 6 at (0.3, 3.2)")
    loci = d.execute_script(LOCI_JS, "argand")
    colours = {name: set(c) for name, c in loci["colours"].items()}
    assert all(len(c) == 1 for c in colours.values()), colours  # one colour per branch
    assert len({next(iter(c)) for c in colours.values()}) == len(colours)  # a colour per branch
    ks = [int(t.split("=")[1].split("-")[0]) for t in loci["legend"] if t.startswith("k = ")]
    assert ks == sorted(ks) and len(ks) == len(colours)  # legend in branch order, each once
    assert loci["scroll"] == 0  # it fits without scrolling
    d.find_element(By.ID, "tab-u_e").click()
    wait_for(lambda: "tab=u_e" in d.current_url, "the tab in the URL")
    flow = wait_for(lambda: (lambda f: f if f and f["legend"] else None)(d.execute_script(LOCI_JS, "flow")),
                    "the labelled loci in u_e")
    assert any(t.startswith("k = ") for t in flow["legend"])  # the u_e tab labels its branches
    for name, c in flow["colours"].items():
        assert set(c) == colours.get(name, set(c)), (name, c, colours.get(name))
    assert severe(d) == []


def _atlas_node(key, want):
    """(gamma, u_e) of the first node of the shipped atlas where want(r, i, j)."""
    r = solver.load_shipped_atlas()[key]
    for i in range(len(r.gamma)):
        for j in range(len(r.u_e)):
            if want(r, i, j):
                return round(float(r.gamma[i]), 2), round(float(r.u_e[j]), 1)
    raise AssertionError("no such node")


def test_efficiency_beyond_one_and_drag_are_explained_and_marked(page_server, make_driver):
    d = make_driver()
    open_page(d, page_server + "/")  # case 3 at (0.85, 5): eta = 6.14
    notes = wait_for(lambda: text(d, "metrics"), "the critical point's values")
    assert "η = 6.14 > 1" in notes and "joint" in notes and "README" in notes
    prop = d.execute_script("""
        var g = document.querySelector('#propulsion .js-plotly-plot');
        return g._fullData.map(function (t) { return [t.name, t.zmin, t.zmax]; });""")
    names = [p[0] for p in prop]
    assert "eta_above_1" in names and "η > 1 (joint term, see the README)" in names  # marked, not clipped
    g, u = _atlas_node(solver.CASES[3].key, lambda r, i, j: r.kind[i, j] == "flutter"
                       and not r.positive_thrust[i, j] and r.gamma[i] > 0.2)
    open_page(d, page_server + f"/?case=3&gamma={g:g}&u_e={u:g}")
    notes = wait_for(lambda: (lambda t: t if "Thrust < 0" in t else None)(text(d, "metrics")),
                     "the explanation of negative thrust")
    assert "drag" in notes and "η* is empty" in notes
    assert "thrust < 0 (drag)" in names or "negative_thrust" in names
    assert severe(d) == []


def _in_view(d, css):
    r = d.execute_script("var r = document.querySelector(arguments[0]).getBoundingClientRect();"
                         "return [r.left, r.top, r.right, r.bottom, innerWidth, innerHeight];", css)
    return r[0] >= 0 and r[1] >= 0 and r[2] <= r[4] + 1 and r[3] <= r[5] + 1


def test_layout_fits_a_phone_and_shows_map_argand_and_beam_together(page_server, make_driver, artifacts):
    d = make_driver()
    d.set_window_size(390, 844)
    open_page(d, page_server + "/")
    width = d.execute_script("return [document.documentElement.scrollWidth, innerWidth];")
    d.save_screenshot(str(artifacts / "phone-390.png"))
    assert width[0] <= width[1], width  # no sideways scrolling
    d.set_window_size(1600, 1000)
    d.execute_script("window.scrollTo(0, 0);")
    wait_for(lambda: _in_view(d, "#freq-map .main-svg") and _in_view(d, "#argand .main-svg")
             and _in_view(d, "#beam-frame"), "the map, the Argand diagram and the beam on one screen")
    d.save_screenshot(str(artifacts / "wide-1600.png"))
    # ... and the beam itself, not viser's panel over it: its colour in the canvas outside the panel
    frame = d.find_element(By.ID, "beam-frame")
    d.switch_to.frame(frame)
    try:
        panel = wait_for(lambda: d.execute_script(PANEL_JS), "viser's panel with the beam's label")
        wait_for(lambda: d.execute_script(CLOSE_NOTICE) == 0, "the software-WebGL notice closed", timeout=60)
        canvas = d.find_element(By.TAG_NAME, "canvas")
        free, drawn = wait_for(lambda: (lambda n: n if n[1] > 1500 else None)(
            _beam_pixels(_without_panel(d, canvas), canvas.size, panel)), "the beam drawn in the 3D view")
    finally:
        d.switch_to.default_content()
    d.save_screenshot(str(artifacts / "wide-1600-beam.png"))
    assert free > 0.8 * drawn, (free, drawn)  # the beam is seen, not under the panel
    assert panel["y0"] > 0.45 * panel["h"], panel  # the panel is a caption at the bottom, not over the beam


#: closes the notice viser shows where WebGL runs in software (headless Chromium: no GPU) over the
#: top left of the view, where the beam is; a browser with a GPU has none, and a reader closes it;
#: the number of notices left
CLOSE_NOTICE = """
var b = document.querySelector('.mantine-Notification-root .mantine-Notification-closeButton, .mantine-Notification-root button');
if (b) { b.click(); }
return document.querySelectorAll('.mantine-Notification-root').length;"""
#: viser's floating panel: the fixed box holding the beam's label
PANEL_EL = """
var w = document.createTreeWalker(document.body, NodeFilter.SHOW_TEXT), n;
while ((n = w.nextNode()) && !/shown:/.test(n.textContent)) {}
var e = n && n.parentElement;
while (e && getComputedStyle(e).position !== 'fixed') { e = e.parentElement; }
"""
#: its rectangle, and the frame's height
PANEL_JS = PANEL_EL + """if (!e) { return null; }
var r = e.getBoundingClientRect();
return {x0: r.left, y0: r.top, x1: r.right, y1: r.bottom, h: innerHeight};"""


def _without_panel(d, canvas) -> bytes:
    """A PNG of the 3D canvas with viser's panel hidden for the moment (what is under it)."""
    d.execute_script(PANEL_EL + "e.style.visibility = 'hidden';")
    try:
        return canvas.screenshot_as_png
    finally:
        d.execute_script(PANEL_EL + "e.style.visibility = '';")


def _beam_pixels(png: bytes, size: dict, panel: dict) -> tuple[int, int]:
    """(pixels outside the panel, pixels in all) of the canvas in the beam's blue (app.beam3d's
    BEAM_COLOUR, darker where the light falls obliquely; more than the thin flow arrows, also
    blue, would make alone)."""
    import io

    from PIL import Image

    img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)
    sy, sx = img.shape[0] / size["height"], img.shape[1] / size["width"]
    y, x = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    under = (x >= panel["x0"] * sx) & (x < panel["x1"] * sx) & (y >= panel["y0"] * sy) & (y < panel["y1"] * sy)
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    near = (b - r > 80) & (b - g > 40)
    return int((near & ~under).sum()), int(near.sum())


def test_nothing_overlaps(page_server, make_driver, artifacts):
    d = make_driver()
    d.set_window_size(1280, 900)
    open_page(d, page_server + "/")
    d.save_screenshot(str(artifacts / "laptop-1280.png"))
    for gid in ("freq-map", "argand", "propulsion", "inspector", "stability"):
        bars = rects(d, f"#{gid} .modebar")
        titles = rects(d, f"#{gid} .gtitle, #{gid} .annotation")  # titles and subplot titles
        assert titles and not any(overlap(b, t) for b in bars for t in titles), (gid, bars, titles)
    for sid in ("gamma", "u_e"):
        tips = rects(d, f"#{sid} .dash-slider-tooltip")
        marks = rects(d, f"#{sid} .dash-slider-mark")
        assert marks and not any(overlap(t, m) for t in tips for m in marks), (sid, tips)
    psf = d.execute_script("""
        var g = document.querySelector('#propulsion .js-plotly-plot'), fl = g._fullLayout;
        var r = g.getBoundingClientRect(), xa = fl.xaxis2, ya = fl.yaxis2;
        return {x0: r.left + xa._offset - 40, x1: r.left + xa._offset + xa._length,
                y0: r.top + ya._offset, y1: r.top + ya._offset + ya._length};""")  # with its tick labels
    bars = rects(d, "#propulsion .colorbar")
    assert bars and not any(overlap(b, psf) for b in bars), (bars, psf)
    labels = rects(d, "#freq-map .annotation")
    assert len(labels) >= 3
    assert not any(overlap(a, b) for i, a in enumerate(labels) for b in labels[i + 1:]), labels
    area = d.execute_script("""
        var g = document.querySelector('#freq-map .js-plotly-plot'), fl = g._fullLayout;
        var r = g.getBoundingClientRect(), xa = fl.xaxis, ya = fl.yaxis;
        return {x0: r.left + xa._offset, x1: r.left + xa._offset + xa._length,
                y0: r.top + ya._offset, y1: r.top + ya._offset + ya._length};""")
    outside = [a for a in labels if a["x0"] < area["x0"] - 1 or a["x1"] > area["x1"] + 1
               or a["y0"] < area["y0"] - 1 or a["y1"] > area["y1"] + 1]
    assert outside == [], (outside, area)  # a label at an edge is drawn inside the map, off the ticks
    _legends_clear(d)
    # at 1600 px the inspector is a narrow column: its subplot titles apart, its title within it
    before = rects(d, "#inspector .js-plotly-plot")[0]
    width = before["x1"] - before["x0"]
    d.set_window_size(1600, 1000)
    card = wait_for(lambda: (lambda r: r[0] if r and abs(r[0]["x1"] - r[0]["x0"] - width) > 5 else None)(
        rects(d, "#inspector .js-plotly-plot")), "the inspector laid out at 1600 px")
    wait_for(lambda: d.execute_script(
        "var g = document.querySelector('#inspector .js-plotly-plot');"
        "return g._fullLayout && Math.abs(g._fullLayout.width - g.getBoundingClientRect().width) < 2;"),
        "the inspector redrawn at its new width")
    titles, anns = rects(d, "#inspector .gtitle"), rects(d, "#inspector .annotation")
    assert all(t["x1"] <= card["x1"] + 1 for t in titles), (titles, card)  # not cut off at the edge
    assert len(anns) >= 4 and not any(overlap(a, b) for i, a in enumerate(anns) for b in anns[i + 1:]), anns
    _legends_clear(d)
    assert severe(d) == []


def _legends_clear(d):
    """The maps' legends clear of their axis titles and colour bars (at the window's width)."""
    for gid in ("freq-map", "stability", "propulsion"):
        legend = rects(d, f"#{gid} .legend")
        others = rects(d, f"#{gid} .xtitle, #{gid} .x2title, #{gid} .colorbar")
        assert legend and others and not any(overlap(g, o) for g in legend for o in others), \
            (gid, [(r["text"][:20], r["x0"], r["y0"], r["x1"], r["y1"]) for r in legend + others])


RAW = re.compile(r"u_e|c_cr|Ω_cr|omega_cr|Pi_j|Π_j|_te\b|_without_|\bunstable_")


def test_url_fallbacks_say_so_and_tab_and_pick_are_in_the_url(page_server, make_driver):
    d = make_driver()
    d.get(page_server + "/?case=3&gamma=0.05&u_e=5")
    msg = wait_for(lambda: text(d, "message"), "the message")
    assert "nearest bound 0.1" in msg
    wait_for(lambda: "gamma=0.1&" in d.current_url, "gamma at its bound in the URL")
    d.get(page_server + "/?case=3&mode=99")
    msg = wait_for(lambda: text(d, "message"), "the message")
    assert "mode 99 is not a branch" in msg
    d.get(page_server + "/?case=3&gamma=0.85&u_e=5&tab=u_e")
    wait_for(lambda: d.find_element(By.CSS_SELECTOR, "#flow .js-plotly-plot").is_displayed(),
             "the loci in u_e shown from the URL")
    wait_for(lambda: fig(d, "flow") and any(n.startswith("k = ") for n in fig(d, "flow")["names"]),
             "the loci in u_e")
    u_e = d.execute_script("""
        var g = document.querySelector('#flow .js-plotly-plot');
        var i = g.data.findIndex(function (t) { return t.name === 'k = 2' && t.customdata[0][2] === 'pinned'; });
        var t = g.data[i], k = Math.floor(t.x.length / 2);
        g.emit('plotly_click', {points: [{curveNumber: i, pointNumber: k, x: t.x[k], y: t.y[k],
                                          customdata: t.customdata[k]}]});
        return t.customdata[k][0];""")
    wait_for(lambda: "pick=pinned" in d.current_url, "the pick in the URL")
    picked = d.current_url
    wait_for(lambda: "(loci in uₑ)" in text(d, "inspector-text"), "the picked eigenvalue inspected")
    d.get("about:blank")
    d.get(picked)  # the link reproduces the view: tab and pick
    shown = wait_for(lambda: (lambda t: t if "(loci in uₑ)" in t else None)(text(d, "inspector-text")),
                     "the picked eigenvalue from the URL")
    assert f"uₑ = {u_e:.6g}" in shown
    assert d.find_element(By.CSS_SELECTOR, "#flow .js-plotly-plot").is_displayed()
    assert severe(d) == []


@pytest.fixture(scope="module")
def shared(page_server, browsers):
    """One Chromium for the last tests of this module, in the order of the file: the page as first
    opened ("/": case 3 at (0.85, 5)) is read by the symbols test, clicked by the inspector test
    (a click that the beta test does not depend on), given another beta by the beta test; the
    streaming test then navigates it to a third beta. One page load instead of three, and no
    idle page left drawing its 3D views while the others run. .home: the page is still as opened."""
    with browsers.held(home=False) as holder:
        yield holder


@pytest.fixture
def home(shared, page_server):
    """The shared Chromium on the page as first opened (loaded now unless it still is)."""
    if not shared.home:
        open_page(shared.d, page_server + "/")
        shared.home = True
    return shared.d  # its console log: what came since the last test read it (severe)


def test_symbols_are_typeset_and_cases_named_by_their_law(home):
    d = home
    wait_for(lambda: "critical c<sub>cr</sub>" in fig(d, "argand")["names"], "the Argand diagram")
    shown = d.execute_script("return Array.prototype.map.call(document.querySelectorAll("
                             "'.js-plotly-plot text'), function (e) { return e.textContent; });")
    raw = sorted({t for t in shown if RAW.search(t)})
    assert not raw, raw
    for words in ("metrics", "inspector-text", "propulsion-eta", "propulsion-eta-words", "design-objective"):
        assert not RAW.search(text(d, words)), (words, text(d, words))
    cases = text(d, "case")
    assert "Case 1: moment from curvature, c < 0" in cases and "Case 6: angle from displacement, c < 0" in cases
    intro = [e.text for e in d.find_elements(By.CSS_SELECTOR, "header .intro")]
    assert len(intro) == 2 and "click" in intro[0] and "click" in intro[1]
    assert severe(d) == []


def test_inspector_words_for_damping_and_map_hover_names_mode_and_band(home):
    d = home  # after test_symbols...: the page as opened; its click is the change
    hover = d.execute_script("""
        var g = document.querySelector('#freq-map .js-plotly-plot');
        return g.data.filter(function (t) { return t.type === 'heatmap'; })[0].hovertemplate;""")
    assert "mode k" in hover and "band Π" in hover and "Ω<sub>cr</sub>" in hover and "c<sub>cr</sub>" in hover
    im = d.execute_script("""
        var g = document.querySelector('#argand .js-plotly-plot'), best = null;
        g.data.forEach(function (t, i) {
          if (!/^k = /.test(t.name || '')) { return; }
          for (var k = 0; k < t.x.length; k++) {
            if (t.x[k] > 0.5 && (!best || t.y[k] > best[3])) { best = [i, k, t.x[k], t.y[k]]; }
          }
        });
        var t = g.data[best[0]], k = best[1];
        g.emit('plotly_click', {points: [{curveNumber: best[0], pointNumber: k, x: t.x[k], y: t.y[k],
                                          customdata: t.customdata[k]}]});
        return best[3];""")
    assert im > 5  # a strongly damped eigenvalue (Im omega > 0: decaying)
    words = wait_for(lambda: (lambda t: t if "decays by a factor of" in t else None)(text(d, "inspector-text")),
                     "the damping in words")
    factor = float(re.search(r"decays by a factor of ([0-9.e+]+) per cycle", words).group(1))
    w = complex(*[float(x) for x in re.search(r"Ω = Re ω = ([-0-9.e+]+), Im ω = ([-0-9.e+]+)", words).groups()])
    assert factor == pytest.approx(np.exp(2 * np.pi * w.imag / w.real), rel=2e-3)  # exp(2 pi Im/Re)
    span = d.execute_script("""
        var g = document.querySelector('#inspector .js-plotly-plot'), r = g._fullLayout.yaxis3.range;
        var y = g.data[2].y, lo = Math.min.apply(null, y), hi = Math.max.apply(null, y);
        return [r[1] - r[0], hi - lo];""")
    assert span[0] <= 1.25 * span[1] + 1e-9  # the axis shows the bulk of dphi/du (autorange pads it)
    if span[1] > 1e3:
        assert "clipped" in " ".join(fig(d, "inspector")["annotations"])
    assert severe(d) == []


def test_beta_box_and_background_runs_say_what_happened(home, shared, page_server):
    d = home
    seen = len(page_server.log())
    box = d.find_element(By.CSS_SELECTOR, "input#beta")
    assert box.get_attribute("value") == "0.9822"
    assert d.execute_script("return arguments[0].scrollWidth <= arguments[0].clientWidth;", box)  # all shown
    shared.home = False  # from here on the page is at another beta
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys("0.5", Keys.ENTER)
    wait_for(lambda: "beta=0.5" in d.current_url, "beta in the URL")
    wait_for(lambda: "β = 0.5" in fig(d, "freq-map")["title"] and "β = 0.5" in fig(d, "argand")["title"]
             and "branch k" in text(d, "inspector-text"), "the results at beta = 0.5",
             progress=lambda: d.find_element(By.ID, "surface-progress").get_attribute("value"))
    idle = wait_for(lambda: all(not e.is_displayed() for e in d.find_elements(By.CSS_SELECTOR, ".job")),
                    "every background run to have stopped")
    assert idle
    status = text(d, "surface-status") + text(d, "point-status")
    assert "stopped before it finished" not in status and "attempt" not in status, status  # no false retry
    assert "without a result" not in status, status  # nor a run filed until it gave up ("stopped 3 times")
    log = page_server.log()[seen:]
    assert "without a result" not in log, log[-2000:]  # the server filed no run again
    assert "cancelled" not in status
    assert severe(d) == []


SHAPE_JS = """
var g = document.querySelector('#freq-map .js-plotly-plot');
if (!g || !g.data || !g.data[0] || g.data[0].type !== 'heatmap') { return null; }
var z = g.data[0].z;
if (z && z.shape) { return String(z.shape).replace(/\\s/g, ''); }
if (z && z.length) { return z.length + ',' + z[0].length; }
return null;
"""


def test_a_new_beta_streams_the_surfaces_at_full_resolution(page_server, shared):
    """A beta the atlas does not hold, typed into the beta box of a page at rest: the map fills
    in u_e columns as the background run goes (parts drawn before the end, each the first columns
    of the grid) and ends on the atlas' grid, 91 x 90 for case 3.  Run after another beta's run in
    the same server (the order in which no part was drawn while every part redrew the WebGL 3D
    surface too), in the module's shared browser, on that run's page.  Not a new page load: a
    case-3 surface takes about 3 s, and a page's own first drawing (seconds in software WebGL)
    took the whole run, so that no part could be drawn."""
    d = shared.d
    if not d.current_url.startswith(page_server):  # run alone: the page as first opened (case 3)
        open_page(d, page_server + "/")
    shared.home = False
    wait_for(lambda: all(not e.is_displayed() for e in d.find_elements(By.CSS_SELECTOR, ".job"))
             and "branch k" in text(d, "inspector-text"), "the page at rest")
    seen = len(page_server.log())
    box = d.find_element(By.CSS_SELECTOR, "input#beta")
    box.send_keys(Keys.CONTROL, "a")
    box.send_keys("0.6", Keys.ENTER)
    shapes = []

    def final():
        shape = d.execute_script(SHAPE_JS)
        if shape and (not shapes or shapes[-1] != shape):
            shapes.append(shape)
        return shape == "91,90" and "atlas' resolution" in text(d, "surface-status") \
            and "β = 0.6" in fig(d, "freq-map")["title"]

    wait_for(final, "the surfaces at the atlas' resolution", interval=0.1,
             progress=lambda: d.find_element(By.ID, "surface-progress").get_attribute("value"))
    parts = [s for s in shapes if s != "91,90"]
    assert parts, shapes  # drawn part by part
    assert all(int(s.split(",")[0]) == 91 and int(s.split(",")[1]) < 90 for s in parts), shapes
    cols = [int(s.split(",")[1]) for s in parts]
    assert cols == sorted(cols) and shapes[-1] == "91,90", shapes
    assert "β = 0.6" in fig(d, "freq-map")["title"]
    log = page_server.log()[seen:]
    assert "without a result" not in log, log[-2000:]  # computed once, never filed again
    assert severe(d) == []
