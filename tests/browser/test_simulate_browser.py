"""The simulate card in a real Chromium (app/simulate.py; issue 30, item 3).

A link with c_ratio and limit runs the simulation as a background run (progress bar, then the
time figure with the eigenvalue's envelope and the harmonic balance's line, and the status
line); Cancel stops a run (nothing filed again) and Run starts it again; a bad limit in the URL
gives a message and the linear law.  The numbers on the page are compared with the solver
called directly (solver.limit_cycle, solver.critical).
"""
from __future__ import annotations

from urllib.parse import urlsplit

import pytest

import solver
from app.design import BEAM_FIELDS, at_beta
from app.query import parse_query
from pages import open_page, goto, severe, text, wait_for

try:
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
except ImportError:  # the browser_installed fixture fails with a clear message
    By = Keys = None

POINT = "/?case=3&gamma=0.85&u_e=5"
#: run by this module only (the page server's memo is shared by the browser tests: a run memoised
#: by another test would show no progress)
LINK = POINT + "&c_ratio=2&limit=0.1"

#: the simulate figure's traces: name, number of points, and the y values of a short trace
TRACES_JS = """
var g = document.querySelector('#simulate-figure .js-plotly-plot');
if (!g || !g._fullData) { return null; }
return g._fullData.map(function (t) {
  var y = t.y || [];
  return {name: t.name || '', n: y.length, legend: t.showlegend !== false,
          y: y.length <= 5 ? Array.prototype.slice.call(y) : null};
});
"""


#: installed before the page's own scripts (a fresh load): notes whether the run's widget was
#: shown and the largest progress it showed, whatever the test's polling catches (the page's
#: first drawing can hold the browser's main thread, and so a poll, for longer than the run)
WATCH_JS = """
window.__sim = {busy: false, progress: 0};
new MutationObserver(function () {
  var b = document.getElementById('simulate-busy'), p = document.getElementById('simulate-progress');
  if (b && b.style.display && b.style.display !== 'none') { window.__sim.busy = true; }
  if (p) { window.__sim.progress = Math.max(window.__sim.progress, parseFloat(p.value || p.getAttribute('value')) || 0); }
}).observe(document, {subtree: true, childList: true, attributes: true, attributeFilter: ['style', 'value']});
"""


def _traces(d):
    return d.execute_script(TRACES_JS) or []


def _busy(d):
    return d.find_element(By.ID, "simulate-busy").is_displayed()


def _progress(d):
    return d.find_element(By.ID, "simulate-progress").get_attribute("value")


def _watch_run(d, done, what):
    """Poll a run until done(d): (whether the busy widget was seen, the largest progress seen)."""
    seen = {"busy": False, "progress": 0.0}

    def poll():
        if _busy(d):
            seen["busy"] = True
            try:
                seen["progress"] = max(seen["progress"], float(_progress(d) or 0))
            except ValueError:
                pass
        return done(d)
    wait_for(poll, what, interval=0.1, progress=lambda: _progress(d))
    return seen


def _drawn(d):
    return "fitted after the transient" in text(d, "simulate-status") and any(
        t["name"].startswith("v(1, τ)") and t["n"] > 100 for t in _traces(d))


def test_a_link_runs_the_simulation_and_draws_it(page_server, make_driver):
    d = make_driver()
    script = d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": WATCH_JS})["identifier"]
    try:
        d.get(page_server + LINK)  # watched from the start: the run begins as the page boots
        _watch_run(d, _drawn, "the simulation's figure")
        seen = d.execute_script("return window.__sim")
    finally:
        d.execute_cdp_cmd("Page.removeScriptToEvaluateOnNewDocument", {"identifier": script})
    assert seen["busy"] and seen["progress"] > 0, seen  # a background run with its progress bar
    names = [t["name"] for t in _traces(d) if t["legend"]]
    assert any(n.startswith("v(1, τ): tip displacement") for n in names), names
    assert any(n.startswith("h(τ): command") for n in names), names
    assert any(n.startswith("±A<sub>0</sub> e<sup>στ</sup>") for n in names), names
    assert any(n.startswith("±S: actuator limit 0.1") for n in names), names
    lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, 0.1, c_ratio=2.0)
    df = next(t for t in _traces(d) if t["name"].startswith("±limit cycle (harmonic balance)"))
    assert df["y"][0] == pytest.approx(lc.tip_amplitude, rel=1e-12) and df["y"][3] == pytest.approx(-lc.tip_amplitude)
    status = text(d, "simulate-status")
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert f"c = 2 c_cr = {2 * cp.c_cr:.6g}" in status, status
    assert "settled on a cycle" in status and f"harmonic balance: tip amplitude {lc.tip_amplitude:.4g} L" in status
    assert d.execute_script("return document.querySelector('#simulate-c-ratio input').value") == "2"
    assert d.find_element(By.ID, "simulate-limit").get_attribute("value") == "0.1"
    # the transient's last frame is shown in the 3D view, and the slider moves it
    wait_for(lambda: "shown in the 3D view" in text(d, "simulate-time-text"), "the frame in the 3D view")
    d.find_element(By.ID, "simulate-play").click()
    wait_for(lambda: text(d, "simulate-time-text").startswith("τ = ") and " 0 of" not in text(d, "simulate-time-text")
             and d.find_element(By.ID, "simulate-play").text == "Pause", "the transient playing")
    d.find_element(By.ID, "simulate-play").click()
    assert d.current_url.endswith(LINK)
    d.switch_to.frame(d.find_element(By.ID, "beam-frame"))  # the viser panel names the frame shown
    try:
        wait_for(lambda: "shown: simulated transient: moment/slope/+, γ = 0.85, uₑ = 5, c = 2 c_cr, S = 0.1; τ = "
                 in d.find_element(By.TAG_NAME, "body").text, "the transient in the 3D view")
    finally:
        d.switch_to.default_content()
    assert severe(d) == []


#: the simulate figure's annotations (an error until the figure is drawn: wait_for retries)
ANNOTATIONS_JS = "return document.querySelector('#simulate-figure .js-plotly-plot').layout.annotations.map(a => a.text)"


def test_cancel_stops_a_run_and_run_starts_it_again(page_server, make_driver):
    d = make_driver()
    open_page(d, page_server + POINT)
    # the card's figure is drawn after the page's first figures (on a busy machine, later)
    wait_for(lambda: "press Run" in str(d.execute_script(ANNOTATIONS_JS)), "the card asking for Run")
    seen = len(page_server.log())
    box = d.find_element(By.ID, "simulate-limit")
    box.clear()
    box.send_keys("0.2", Keys.ENTER)
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", d.find_element(By.ID, "simulate-run"))
    d.find_element(By.ID, "simulate-run").click()
    wait_for(lambda: "c_ratio=1.5&limit=0.2" in d.current_url, "the run's c_ratio and limit in the URL")
    wait_for(lambda: _busy(d), "the run's progress bar")
    d.find_element(By.ID, "simulate-cancel").click()
    wait_for(lambda: "cancelled" in text(d, "simulate-status") and not _busy(d), "the cancelled run")
    assert not _drawn(d)
    assert "without a result" not in page_server.log()[seen:]  # cancelled: not filed again
    d.find_element(By.ID, "simulate-run").click()
    _watch_run(d, _drawn, "the run started again")
    assert "the command saturated at S = 0.2" in text(d, "simulate-status")
    # a point clicked elsewhere drops the simulation (it is of one point): the card asks for Run
    goto(d, "/?case=3&gamma=0.8&u_e=5", lambda d: "press Run" in str(d.execute_script(ANNOTATIONS_JS)))
    assert severe(d) == []


def test_a_bad_limit_in_the_url_gives_a_message(page_server, make_driver):
    d = make_driver()
    open_page(d, page_server + POINT + "&c_ratio=2&limit=-1")
    wait_for(lambda: "limit must be a number in [1e-06, 1e+06]" in text(d, "message"), "the message")
    msg = text(d, "message")
    assert "'-1'" in msg and "using none (the linear law)" in msg, msg
    wait_for(lambda: d.current_url.endswith(POINT + "&c_ratio=2"), "the URL put right")
    _watch_run(d, _drawn, "the linear law's simulation")
    assert "the linear law (no limit)" in text(d, "simulate-status")
    assert not any(t["name"].startswith("±limit cycle") for t in _traces(d))  # no limit: no cycle
    # the units card open, the limit is typed in SI: a torque limit in N m for moment actuation,
    # converted by the solver on the units card's beam (its defaults) at the page's beta
    summary = d.find_element(By.ID, "units-summary")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", summary)
    summary.click()
    wait_for(lambda: text(d, "simulate-limit-label").startswith("T_max: torque limit"), "the limit's SI label")
    box = d.find_element(By.ID, "simulate-limit")
    box.clear()
    box.send_keys("0.05", Keys.ENTER)
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", d.find_element(By.ID, "simulate-run"))
    d.find_element(By.ID, "simulate-run").click()
    beam, _ = at_beta([v for _, _, v in BEAM_FIELDS], solver.BETA_REF)
    want = beam.torque_limit(0.05)
    wait_for(lambda: "limit=" in d.current_url, "the limit in the URL")
    sel, msgs = parse_query("?" + urlsplit(d.current_url).query)
    assert msgs == [] and sel.limit == pytest.approx(want, rel=1e-9)  # the URL keeps the non-dimensional S
    _watch_run(d, lambda d: _drawn(d) and f"saturated at S = {sel.limit:.4g}" in text(d, "simulate-status"),
               "the run at the SI limit")
    assert severe(d) == []
