"""The dashboard in headless Chromium: load, controls, map click, Argand click, inspector, 3D view.

The app runs in a subprocess on a tiny generated atlas (case 3 on 7x6, case 6 on 6x6 nodes).
3D WebGL clicks are unreliable in software rendering, so a point is selected by a real
click on the 2D map and a locus point by emitting Plotly's click event.  Screenshots go
to artifacts/browser/.
"""
from __future__ import annotations

import contextlib
import io
import threading
import time

import numpy as np
try:
    from selenium.webdriver.common.action_chains import ActionChains
    from selenium.webdriver.common.by import By
    from selenium.webdriver.common.keys import Keys
except ImportError:  # the browser_installed fixture fails with a clear message
    ActionChains = By = Keys = None

import solver

from pages import atlas_value, fig, metric, open_page, severe, text, wait_for  # noqa: E402


def test_bad_url_shows_message_not_error(server, make_driver):
    d = make_driver()
    d.get(server + "/?case=12&gamma=abc&beta=7")
    msg = wait_for(lambda: text(d, "message"), "the message")
    assert "case must be an integer in 1..6" in msg and "beta must be a number" in msg
    wait_for(lambda: d.current_url.endswith("/?case=3&gamma=0.85&u_e=5"), "the default URL")
    assert severe(d) == []


def test_page_loads_without_console_errors_and_viser_is_not_blank(server, shared_page, artifacts):
    d = shared_page.d  # loaded here ("/"); the tests that start on HOME then navigate it back there
    open_page(d, server + "/")
    shared_page.loaded = True
    assert d.current_url.endswith("/?case=3&gamma=0.85&u_e=5")
    f = fig(d, "freq-map")
    assert "moment/slope/+" in f["title"] and "Π<sub>1</sub>" in f["annotations"]
    assert "critical c<sub>cr</sub>" in wait_for(lambda: fig(d, "argand")["names"], "the Argand diagram")
    assert metric(d, "source") == "precomputed atlas" and metric(d, "kind") == "flutter"
    shown, png = _canvas_png(d, "moment/slope/+, γ = 0.85, uₑ = 5")
    (artifacts / "viser.png").write_bytes(png)
    assert "moment/slope/+, γ = 0.85, uₑ = 5" in shown
    assert _variance(png) > 20.0  # the 3D canvas is not blank
    d.save_screenshot(str(artifacts / "page.png"))
    assert severe(d) == []


def test_mechanism_and_sliders_update_surfaces_and_metrics(home, tiny_atlas, artifacts):
    d = home
    d.find_element(By.CSS_SELECTOR, '#case label[data-option-index="5"]').click()  # case 6
    wait_for(lambda: "angle/displacement/-" in fig(d, "freq-map")["title"], "case 6 surfaces")
    wait_for(lambda: "case=6" in d.current_url, "case 6 in the URL")
    assert "angle/displacement/-" in fig(d, "stability")["title"]
    for sid, value in (("gamma", "0.72"), ("u_e", "13")):
        box = d.find_element(By.CSS_SELECTOR, f"#{sid} input[type=number]")
        box.send_keys(Keys.CONTROL, "a")
        box.send_keys(value, Keys.TAB)  # the slider commits a typed value on blur
        wait_for(lambda: f"{sid}={value}" in d.current_url, f"{sid} in the URL")
    key = solver.CASES[6].key
    c_cr = atlas_value(tiny_atlas, key, 0.72, 13.0, "c_cr")
    wait_for(lambda: metric(d, "source") == "precomputed atlas" and metric(d, "c_cr") == f"{c_cr:.4g}",
             "the atlas metrics at (0.72, 13)")
    d.find_element(By.ID, "sign").click()
    wait_for(lambda: d.find_element(By.XPATH, "//*[@role='option'][contains(., 'positive')]"),
             "the sign options").click()
    wait_for(lambda: "sign=%2B" in d.current_url, "the + sign in the URL")
    # not in the tiny atlas: computed in the background at the atlas' resolution
    wait_for(lambda: "angle/displacement/+" in fig(d, "freq-map")["title"], "the computed surfaces")
    wait_for(lambda: "atlas' resolution" in text(d, "surface-status"), "the computed surfaces' status")
    d.save_screenshot(str(artifacts / "mechanism.png"))
    assert severe(d) == []


def test_map_click_argand_click_inspector(home, artifacts):
    d = home  # the page at case 3, (0.85, 5)
    gd = d.find_element(By.CSS_SELECTOR, "#freq-map .js-plotly-plot")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
    x, y, w, h = d.execute_script("""
        var g = arguments[0], fl = g._fullLayout, r = g.getBoundingClientRect();
        return [fl._size.l + fl.xaxis.l2p(3.0), fl._size.t + fl.yaxis.l2p(0.55), r.width, r.height];""", gd)
    ActionChains(d).move_to_element_with_offset(gd, int(x - w / 2), int(y - h / 2)).click().perform()
    wait_for(lambda: "gamma=0.55&u_e=3" in d.current_url, "the clicked point in the URL")
    wait_for(lambda: "γ = 0.55, u<sub>e</sub> = 3" in fig(d, "argand")["title"]
             and "critical c<sub>cr</sub>" in fig(d, "argand")["names"], "the Argand diagram at the new point")
    c, re_w, im_w = d.execute_script("""
        var g = document.querySelector('#argand .js-plotly-plot');
        var i = g.data.findIndex(function (t) { return t.name === 'k = 2'; });
        var t = g.data[i], k = Math.floor(t.x.length / 2);
        g.emit('plotly_click', {points: [{curveNumber: i, pointNumber: k, x: t.x[k], y: t.y[k]}]});
        return [t.customdata[k][0], t.x[k], t.y[k]];""")
    wait_for(lambda: "mode=2" in d.current_url, "the inspected branch in the URL")
    inspected = wait_for(lambda: (lambda s: s if f"c = {c:.6g}" in s else None)(text(d, "inspector-text")),
                         "the inspector at the clicked eigenvalue")
    assert "branch k = 2" in inspected and f"Ω = Re ω = {re_w:.6g}" in inspected
    assert f"Im ω = {im_w:.4g}" in inspected
    ring = wait_for(lambda: next((r for r in fig(d, "argand")["shapes"] if r["name"] == "inspected"
                                  and r["visible"] and (r["x"], r["y"]) == (re_w, im_w)), None),
                    "the inspected ring at the clicked eigenvalue")
    assert ring and "inspected" not in fig(d, "argand")["names"]  # a shape: the loci are not redrawn
    d.save_screenshot(str(artifacts / "inspector.png"))
    assert severe(d) == []


def _canvas_png(d, label=""):
    """(the 3D view's text, a PNG of its canvas) once the text shows label and the beam is drawn."""
    frame = wait_for(lambda: d.find_element(By.ID, "beam-frame") if
                     d.find_element(By.ID, "beam-frame").get_attribute("src") else None, "the 3D frame src")
    d.execute_script("arguments[0].scrollIntoView({block: 'center'});", frame)
    d.switch_to.frame(frame)
    try:
        canvas = wait_for(lambda: d.find_element(By.TAG_NAME, "canvas"), "the viser canvas")
        shown = wait_for(lambda: (lambda t: t if "shown:" in t and label in t else None)(
            d.find_element(By.TAG_NAME, "body").text), f"the beam's label {label!r} in viser")
        # the beam drawn: the canvas is no longer blank (it shows more than the background)
        png = wait_for(lambda: (lambda p: p if _variance(p) > 20.0 else None)(canvas.screenshot_as_png),
                       "the beam drawn in the 3D canvas")
    finally:
        d.switch_to.default_content()
    return shown, png


def _variance(png: bytes) -> float:
    from PIL import Image
    return float(np.asarray(Image.open(io.BytesIO(png)).convert("L"), dtype=float).var())


def test_two_sessions_see_their_own_beam(server, home, make_driver, artifacts):
    d1, d2 = home, make_driver()  # d1: the page at case 3, (0.85, 5)
    open_page(d2, server + "/?case=6&gamma=0.72&u_e=13")
    s1, png1 = _canvas_png(d1, "moment/slope/+, γ = 0.85, uₑ = 5")
    s2, png2 = _canvas_png(d2, "angle/displacement/-, γ = 0.72, uₑ = 13")
    (artifacts / "viser-session1.png").write_bytes(png1)
    (artifacts / "viser-session2.png").write_bytes(png2)
    assert "moment/slope/+, γ = 0.85, uₑ = 5" in s1 and "angle/displacement" not in s1
    assert "angle/displacement/-, γ = 0.72, uₑ = 13" in s2 and "moment/slope" not in s2
    assert png1 != png2
    assert severe(d1) == [] and severe(d2) == []


def _descendants(pid: int) -> dict:
    import psutil
    return {p.pid: p for p in psutil.Process(pid).children(recursive=True)}


def test_killed_background_run_is_reported_and_recomputed(server, shared_page, make_driver, artifacts):
    """Kill every background job while the surfaces at another beta are being computed: the page
    says what happened, starts them again and shows the surfaces (fault test)."""
    import psutil
    shared_page.d.get("about:blank")  # no idle page left drawing its 3D views meanwhile
    shared_page.loaded = False
    d = make_driver()
    serving = _descendants(server.pid)  # gunicorn's master and workers (production), or none
    killed, stop = set(), threading.Event()

    retried = "the computation of the surfaces stopped without a result, starting it again"
    before = server.log().count(retried)

    def kill_jobs():  # a job is forked when it starts; which one is which is unknown
        # until the server says it starts the surfaces again (its own event, not the page's: on a
        # busy machine the page says so late, and the killer got all three attempts)
        while not stop.is_set() and server.log().count(retried) == before:
            for pid, p in _descendants(server.pid).items():
                if pid not in serving and pid not in killed:
                    killed.add(pid)
                    with contextlib.suppress(psutil.Error):
                        p.kill()
            time.sleep(0.005)  # a surface of the tiny atlas takes a job well under 0.1 s

    # killing starts before the page is opened: the page's first callbacks fork the jobs while
    # the browser is still loading (the 3D view's frame), and the surfaces at beta = 0.5 may be
    # done before d.get returns (seen: only the u_e-loci job was caught, 3 times, no surfaces retry)
    killer = threading.Thread(target=kill_jobs, daemon=True)
    killer.start()
    try:
        d.get(server + "/?case=3&gamma=0.85&u_e=5&beta=0.5")
        # the page says so while it computes again, and after: a tiny atlas' surface is computed
        # again sooner than a loaded machine polls the page (seen: the first words never read)
        wait_for(lambda: any(w in text(d, "surface-status") for w in ("stopped before it finished",
                                                                     "an earlier run stopped")),
                 "the page to say the run stopped", interval=0.05)
    finally:
        stop.set()
        killer.join()
    assert killed
    # the recomputation takes as long as the machine allows: wait while its progress bar moves
    wait_for(lambda: "computed on attempt" in text(d, "surface-status"), "the recomputed surfaces",
             interval=0.5, progress=lambda: d.find_element(By.ID, "surface-progress")
             .get_attribute("value"))
    f = fig(d, "freq-map")
    assert "heatmap" in f["types"] and "β = 0.5" in f["title"]
    d.save_screenshot(str(artifacts / f"killed-job-{server.pid}.png"))
    assert severe(d) == []
