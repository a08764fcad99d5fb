"""Every view of the page is legible at 390, 1280, 1600 and 1920 px (issue 28), read from the DOM.

One Chromium, one page load: the views are switched by URL (pages.goto: no reload) and by their
toggles, the widths by resizing the window.  In every figure shown, no Plotly text (titles, axis
titles, annotations, legend entries, colour-bar titles, labels on the data) overlaps another
text or a tick label, none is cut by its figure's edge or (a label on the data) its plot area's,
and every axis, 2D or 3D, has a title with its symbol (app.style's; every quantity of the page is
non-dimensional, docs/model.md section 1, so no axis has a unit).  No card is wider than the
page's column (its content cut or scrolled sideways).  A failure names the view, the width, the
figure and the text.
"""
from __future__ import annotations

import re
import time

import pytest

import solver
from app import flow
from legible import problems, texts
from pages import fig, goto, open_page, severe, text, wait_for
from solver import codec

try:
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    By = None

WIDTHS = (390, 1280, 1600, 1920)
GRAPHS = ("freq-map", "argand", "flow", "inspector", "stability", "propulsion", "design-pareto", "simulate-figure")
#: the simulate card's run (app/simulate.py): case 3 at 2.5 c_cr with the command saturated at S = 0.1
#: (not test_simulate_browser's link: the page server's memo is shared, and a memoised run shows
#: no progress there)
SIMULATE = "/?case=3&gamma=0.85&u_e=5&c_ratio=2.5&limit=0.1"
#: a point where case 3 flutters with a fin at its free end (issue 29), and the simulate card's
#: run there (a link no other browser test opens, as SIMULATE)
FIN = "/?case=3&gamma=0.55&u_e=3&mu=0.5&phi=-1"
FIN_SIMULATE = FIN + "&c_ratio=2&limit=0.1"
#: the simulate card's status when that run has ended: fitted, or failed and saying why (there, the
#: solver's grid does not resolve the fin's least stable mode: the card shows why, which must be legible)
FIN_SIMULATE_DONE = re.compile("fitted after the transient|the simulation failed|could not be run")
#: the page's quantities by their symbols (as the study writes them; HTML or Unicode subscripts)
SYMBOLS = ("u<sub>e</sub>", "uₑ", "γ", "β", "c<sub>cr</sub>", "c_cr", "Ω<sub>cr</sub>", "Ω_cr", "ω", "Ω", "η",
           "η<sub>te</sub>", "ηₜₑ", "η*", "k̄", "PSF", "Π", "u", "τ", "f", "φ", "dφ/du", "v", "c")
#: an axis title names its quantity by one of these symbols, as a token (not inside a word)
SYMBOL_RE = re.compile("|".join(rf"(?<![A-Za-z]){re.escape(s)}(?![A-Za-z])"
                                for s in sorted(SYMBOLS, key=len, reverse=True)))

#: figures drawn and not changing: every shown graph drawn (no pending one, no "loading…" or
#: "computing" placeholder), and the same sizes as a moment ago (Plotly's resize is debounced)
SETTLED_JS = """
var out = [];
for (var i = 0; i < arguments[0].length; i++) {
  var host = document.getElementById(arguments[0][i]);
  if (!host || host.offsetParent === null) { continue; }
  var g = host.querySelector('.js-plotly-plot');
  if (!g || !g._fullLayout || g.classList.contains('dash-graph--pending')) { return null; }
  var ann = (g.layout && g.layout.annotations) || [];
  if (ann.length === 1 && /loading|computing|waiting/.test(ann[0].text || '')) { return null; }
  var r = g.getBoundingClientRect();
  out.push(arguments[0][i] + ':' + Math.round(r.width) + 'x' + Math.round(r.height) + ':'
           + g._fullLayout.width + ':' + g.querySelectorAll('text').length);
}
return out.join('|');
"""

#: cards whose content is wider than the card (cut, or scrolled sideways), with the widest child
CARDS_JS = """
return Array.prototype.filter.call(document.querySelectorAll('.card, .controls'), function (c) {
  return c.offsetParent !== null && c.scrollWidth > c.clientWidth + 1;
}).map(function (c) { return (c.querySelector('h2') || {}).textContent || c.className; });
"""


def settle(d, what):
    """Wait until the shown figures are drawn and keep their size for two reads 0.4 s apart."""
    last = [None]

    def same():
        now = d.execute_script(SETTLED_JS, list(GRAPHS))
        ok = now is not None and now == last[0]
        last[0] = now
        if not ok:
            time.sleep(0.4)
        return ok
    wait_for(same, f"the figures of {what} drawn")


def read(d, view, width, found, graphs=GRAPHS):
    """Every shown figure's (of graphs) problems into found (as 'view @ width px, figure: problem')."""
    for gid in graphs:
        got = texts(d, gid)
        for p in problems(got, SYMBOL_RE):
            found.append(f"{view} @ {width} px, {gid}: {p}")
    for card in d.execute_script(CARDS_JS):
        found.append(f"{view} @ {width} px: card {card!r} wider than the page's column")


def _click(d, css):
    el = d.find_element(By.CSS_SELECTOR, css)
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", el)
    el.click()


def _pick(d):
    """A pick on the loci in u_e (the middle of branch 2 of the pinned-free beam), as the URL has it."""
    u_e = d.execute_script("""
        var g = document.querySelector('#flow .js-plotly-plot');
        var t = g.data.find(function (t) { return t.name === 'k = 2' && t.customdata[0][2] === 'pinned'; });
        return t.customdata[Math.floor(t.customdata.length / 2)][0];""")
    return f"pinned,2,{u_e:.6g}"


#: the subplot titles of the loci in u_e, each ending with its beam's flow limits (app.flow._limits)
FLOW_LIMITS_JS = """
var g = document.querySelector('#flow .js-plotly-plot');
if (!g || !g.data || !g.data.some(function (t) { return /^k = /.test(t.name || ''); })) { return null; }
return (g.layout.annotations || []).map(function (a) { return (a.text || '').split('<br>').pop(); });
"""


def test_every_view_is_legible_at_every_width(page_server, make_driver, artifacts):
    # the study's beam's flow limits: the fin's loci in u_e are shown when the page's differ
    study = sorted(flow._limits(codec.encode_loci(*lx, "u_e")) for lx in solver.load_shipped_flow()[1].values())
    d = make_driver()
    found: list[str] = []
    open_page(d, page_server + "/?case=1")
    pick = None
    for n, width in enumerate(WIDTHS):
        d.set_window_size(width, 1400)
        for case in range(1, 7):
            key = solver.CASES[case].key
            goto(d, f"/?case={case}", lambda d, k=key: k in (fig(d, "argand") or {}).get("title", "")
                 and k in (fig(d, "freq-map") or {}).get("title", "") and "branch k" in text(d, "inspector-text"))
            settle(d, f"case {case}")
            read(d, f"case {case}", width, found)
        # the loci in u_e, then an eigenvalue picked on them in the inspector
        goto(d, "/?case=1&tab=u_e", lambda d: (fig(d, "flow") or {}).get("names")
             and any(x.startswith("k = ") for x in fig(d, "flow")["names"]))
        settle(d, "the loci in u_e")
        read(d, "loci in uₑ", width, found)
        pick = pick or _pick(d)
        goto(d, f"/?case=1&tab=u_e&pick={pick}", lambda d: "(loci in uₑ)" in text(d, "inspector-text"))
        settle(d, "the inspector on a pick")
        read(d, "inspector on a pick in uₑ", width, found)
        # case 3 with its options: the 3D surface, the truncation shade, eta_te
        goto(d, "/?case=3&mode=2", lambda d: "branch k = 2" in text(d, "inspector-text"))
        settle(d, "case 3, branch 2")
        read(d, "case 3, branch k = 2 inspected", width, found)
        _click(d, "#stability-view input[value='surface']")
        wait_for(lambda: "surface" in (fig(d, "stability") or {}).get("types", []), "the 3D surface")
        settle(d, "the 3D surface")
        read(d, "3D surface", width, found)
        _click(d, "#stability-view input[value='map']")
        _click(d, "#truncation-shade input[type=checkbox]")
        _click(d, "#propulsion-eta input[value='eta_te']")
        wait_for(lambda: "heatmap" in (fig(d, "stability") or {}).get("types", []), "the |c_cr| map again")
        settle(d, "the truncation shade and eta_te")
        read(d, "truncation shade, ηₜₑ", width, found)
        _click(d, "#truncation-shade input[type=checkbox]")
        _click(d, "#propulsion-eta input[value='eta']")
        if n == 0:  # the design search and the units card: run and opened once, shown at every width
            _click(d, "#design-run")
            wait_for(lambda: d.find_elements(By.CSS_SELECTOR, "#design-pareto .js-plotly-plot"),
                     "the design search's result")
            _click(d, "#units-summary")
            wait_for(lambda: d.find_elements(By.CSS_SELECTOR, "#units-point tr"), "the units card's values")
        settle(d, "the design and units cards")
        read(d, "design and units cards", width, found)
        # the end body card (issue 29): a fin's map (computed on demand once, then the page's copy)
        # with the study's beam's critical curve over it, and the fin in SI units (the units card is
        # open), at a point where case 3 flutters with that fin (its crossing inspected)
        goto(d, FIN, lambda d: "end body" in (fig(d, "freq-map") or {}).get("title", "")
             and "heatmap" in fig(d, "freq-map")["types"] and "end body" in text(d, "end-text")
             and "branch k" in text(d, "inspector-text"))
        if n == 0:
            _click(d, "#end-overlay input[type=checkbox]")
        wait_for(lambda: d.execute_script("""var g = document.querySelector('#freq-map .js-plotly-plot');
            return g.data.some(function (t) { return t.meta && t.meta.group === 'study' && t.visible === true; });"""),
                 "the study's curve over the fin's map")
        settle(d, "the end body card")
        read(d, "end body μ = 0.5, φ = −1, the study's curve", width, found)
        # the fin's loci in u_e (computed on demand once, then the page's copy)
        goto(d, FIN + "&tab=u_e", lambda d: sorted(d.execute_script(FLOW_LIMITS_JS) or study) != study)
        settle(d, "the end body's loci in u_e")
        read(d, "end body μ = 0.5, φ = −1, loci in uₑ", width, found)
        # the simulate card at the fin's point (run once, memoised)
        goto(d, FIN_SIMULATE, lambda d: FIN_SIMULATE_DONE.search(text(d, "simulate-status")))
        settle(d, "the simulate card with the end body")
        read(d, "simulate card, end body μ = 0.5, φ = −1", width, found)
        # the simulate card's figure (run once, memoised: shown at once at the other widths)
        goto(d, SIMULATE, lambda d: "fitted after the transient" in text(d, "simulate-status"))
        settle(d, "the simulate card")
        read(d, "simulate card", width, found)
        d.save_screenshot(str(artifacts / f"legibility-{width}.png"))
    assert found == [], "\n".join(found)
    assert severe(d) == []


@pytest.mark.parametrize("title, ok", [("x", False), ("objective", False), ("", False),
                                       ("u<sub>e</sub> (flow speed)", True), ("Re ω", True),
                                       ("|c_cr| (critical gain)", True), ("γ", True)])
def test_axis_titles_need_a_symbol(title, ok):
    """The check itself: a raw letter or a word is not a symbol (Plotly's default 3D titles x, y, z)."""
    got = {"texts": [], "fig": {}, "areas": {}, "axes": [{"name": "xaxis", "title": title}]}
    assert (problems(got, SYMBOL_RE) == []) is ok
