"""The design panel in headless Chromium: a search, a click on a candidate, and the whole page
(URL, controls, critical-point metrics, inspector) and the 3D view following that candidate.

Reference: solver.design at the same speed (its own tests compare it with a brute-force grid).
"""
from __future__ import annotations

try:
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    By = None

import solver

from pages import REQUESTS, fig, metric, severe, text, wait_for  # noqa: E402
from test_app_browser import _canvas_png  # noqa: E402


def _rows(d):
    return [[c.text for c in r.find_elements(By.CSS_SELECTOR, "td")]
            for r in d.find_elements(By.CSS_SELECTOR, "#design-table tbody tr")
            if r.find_elements(By.CSS_SELECTOR, "td")]


def test_design_candidate_selects_mechanism_and_point_everywhere(home, artifacts):
    d = home  # the page at case 3, (0.85, 5)
    run = d.find_element(By.ID, "design-run")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", run)
    run.click()
    ref = solver.design(5.0)  # the reference, computed while the page's search runs
    best = ref.candidates[0]
    rows = wait_for(lambda: (lambda r: r if len(r) == len(ref.candidates) else None)(_rows(d)),
                    "the design candidates")
    assert rows[0][0] == best.mechanism.key and rows[0][1] == f"{best.gamma:.5g}"
    assert "Pareto set" in fig(d, "design-pareto")["names"]
    # a click on the second row (another mechanism than the page's case 3)
    pick = ref.candidates[1] if ref.candidates[0].mechanism == solver.CASES[3] else best
    row = [r for r in d.find_elements(By.CSS_SELECTOR, "#design-table tbody tr")
           if r.find_elements(By.CSS_SELECTOR, "td") and r.find_elements(By.CSS_SELECTOR, "td")[0].text
           == pick.mechanism.key][0]
    row.find_elements(By.CSS_SELECTOR, "td")[1].click()
    case = pick.mechanism.case
    wait_for(lambda: (f"case={case}" if case else f"sensing={pick.sensing}") in d.current_url
             and f"gamma={pick.gamma:.10g}"[:12] in d.current_url, "the candidate in the URL")
    # the critical point of the page is the candidate's (computed at its continuous gamma)
    wait_for(lambda: metric(d, "c_cr") == f"{pick.c_cr:.4g}" and metric(d, "Ω_cr") == f"{pick.omega_cr:.4g}",
             "the candidate's critical point in the metrics")
    wait_for(lambda: f"{pick.mechanism.key} at γ = {pick.gamma:g}" in fig(d, "argand")["title"],
             "the Argand diagram at the candidate")
    inspected = wait_for(lambda: (lambda s: s if f"Ω = Re ω = {pick.omega_cr:.6g}" in s else None)(
        text(d, "inspector-text")), "the inspector on the candidate's crossing")
    assert f"branch k = {pick.mode}" in inspected and f"c = {pick.c_cr:.6g}" in inspected
    # and the 3D view shows it
    shown, png = _canvas_png(d, f"{pick.mechanism.key}, γ = {pick.gamma:g}, uₑ = 5")
    assert f"{pick.mechanism.key}, γ = {pick.gamma:g}, uₑ = 5" in shown, shown
    (artifacts / "design-3d.png").write_bytes(png)
    d.save_screenshot(str(artifacts / "design.png"))
    assert severe(d) == []


def _units_rows(d) -> dict:
    """{row heading: its cells' text} of the units panel's point table."""
    rows = {}
    for r in d.find_elements(By.CSS_SELECTOR, "#units-point tr"):
        th, tds = r.find_elements(By.CSS_SELECTOR, "th"), r.find_elements(By.CSS_SELECTOR, "td")
        if th and tds:
            rows[th[0].text] = [c.text for c in tds]
    return rows


def test_units_panel_follows_the_point_while_open_and_asks_nothing_while_closed(home):
    """Open, the units panel shows the selected point (its c_cr is the metrics' c_cr) and follows
    a new point; closed, it is emptied and a new point sends it no request; opened again, it
    shows the point selected meanwhile."""
    from selenium.webdriver.common.keys import Keys
    d = home  # the page at case 3, (0.85, 5); the panel closed
    summary = d.find_element(By.ID, "units-summary")
    thumb = d.find_element(By.CSS_SELECTOR, "#gamma [role=slider]")
    assert _units_rows(d) == {}

    def shows_point(gamma):
        rows, c_cr = _units_rows(d), metric(d, "c_cr")
        return (f"gamma={gamma}&" in d.current_url and "c_cr" in rows and c_cr
                and abs(float(rows["c_cr"][0]) - float(c_cr)) <= 1e-3 * abs(float(c_cr)) and rows)

    def new_point(key):
        before = d.current_url
        d.execute_script("arguments[0].scrollIntoView({block: 'center'});", thumb)
        thumb.send_keys(key)
        wait_for(lambda: d.current_url != before and "branch k" in text(d, "inspector-text"), "the slider's point")
        return float(thumb.get_attribute("aria-valuenow"))

    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", summary)
    summary.click()
    try:
        rows = wait_for(lambda: shows_point("0.85"), "the units of the selected point")
        assert rows["uₑ"][0] == "5" and rows["uₑ"][1].endswith("m/s (flow speed Uₑ of this beam)")
        g = new_point(Keys.ARROW_LEFT)
        wait_for(lambda: shows_point(f"{g:g}"), "the units of the new point")
        d.execute_script("arguments[0].scrollIntoView({block: 'center'});", summary)
        summary.click()  # closed
        wait_for(lambda: _units_rows(d) == {}, "the closed panel emptied")
        d.execute_script(REQUESTS)
        g = new_point(Keys.ARROW_RIGHT)
        wait_for(lambda: d.execute_script("return window.__outputs.length;") >= 3, "the new point's requests")
        outputs = d.execute_script("return window.__outputs;")
        assert not any("units-" in o for o in outputs), outputs
        d.execute_script("arguments[0].scrollIntoView({block: 'center'});", summary)
        summary.click()  # open again: the point selected while it was closed
        wait_for(lambda: shows_point(f"{g:g}"), "the units of the point selected while closed")
    finally:
        if d.find_element(By.ID, "units-details").get_attribute("open") is not None:
            summary.click()
    assert severe(d) == []
