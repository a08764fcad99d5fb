"""What the browser tests share: reading the page's figures and text, waiting on the page.

Waiting polls a condition on the page (an event the page shows: a figure drawn, a text
changed), never sleeps a fixed time.  The deadline is only a safety net against a hang (the
suite's HANG, far above what any step takes on a busy machine: a test must never fail because
the machine is slow), and `wait_for(..., progress=f)` extends it for as long as f() keeps
changing (a background run still making progress).
"""
from __future__ import annotations

import time

import numpy as np
try:
    from selenium.webdriver.common.by import By
except ImportError:  # the browser_installed fixture fails with a clear message
    By = None

import solver

from support import HANG

WAIT = float(HANG)  #: seconds: a safety net against a hang, never a bound tuned to a quiet machine

FIG_JS = """
var g = document.querySelector('#' + arguments[0] + ' .js-plotly-plot');
if (!g || !g.data) { return null; }
return {title: (g.layout.title && g.layout.title.text) || '',
        names: g.data.map(function (t) { return t.name || ''; }),
        types: g.data.map(function (t) { return t.type || 'scatter'; }),
        annotations: (g.layout.annotations || []).map(function (a) { return a.text; }),
        shapes: (g._fullLayout.shapes || []).map(function (s) {
          return {name: s.name || '', visible: s.visible, x: s.xanchor, y: s.yanchor}; })};
"""


def wait_for(fn, what: str, timeout: float = WAIT, interval: float = 0.25, progress=None):
    """fn()'s first truthy value; AssertionError after `timeout` s without one (or, with
    progress, after `timeout` s during which progress() did not change)."""
    end = time.monotonic() + timeout
    last, seen = None, None
    while time.monotonic() < end:
        try:
            last = fn()
            if last:
                return last
        except Exception as exc:  # noqa: BLE001 - the page is still changing
            last = exc
        if progress is not None:
            try:
                now = progress()
            except Exception:  # noqa: BLE001
                now = seen
            if now != seen:
                seen, end = now, time.monotonic() + timeout
        time.sleep(interval)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what} (last: {last!r})")


def fig(d, gid):
    return d.execute_script(FIG_JS, gid)


def text(d, eid):
    return d.find_element(By.ID, eid).text


def severe(d):
    return [e for e in d.get_log("browser") if e["level"] == "SEVERE"]


def open_page(d, url):
    d.get(url)
    wait_for(lambda: "heatmap" in (fig(d, "freq-map") or {}).get("types", []), "the map")
    wait_for(lambda: "branch k" in text(d, "inspector-text"), "the inspector")


#: records the outputs of every callback request the page sends from now on
REQUESTS = """
window.__outputs = [];
if (!window.__fetch0) { window.__fetch0 = window.fetch; }
window.fetch = function (url, opts) {
  try { window.__outputs.push(JSON.parse(opts.body).output || ''); } catch (e) { /* not a callback */ }
  return window.__fetch0.apply(this, arguments);
};
"""


HOME = "/?case=3&gamma=0.85&u_e=5"  #: the URL the page gives "/" (case 3 at (0.85, 5))


def goto(d, path, settled):
    """Navigate a loaded page to path ("/?...") the way its links do (history.pushState and Dash's
    location event: no reload of the page or its 3D frame), then wait until settled(d) (the page
    shows the new selection)."""
    d.execute_script("window.history.pushState({}, '', arguments[0]);"
                     "window.dispatchEvent(new CustomEvent('_dashprivate_pushstate'));", path)
    wait_for(lambda: settled(d), f"the page at {path}")


def at_home(d):
    """Whether the page shows HOME: its URL, case 3's surfaces, its point's Argand diagram and
    inspector."""
    f, a = fig(d, "freq-map") or {}, fig(d, "argand") or {}
    return (d.current_url.endswith(HOME) and "moment/slope/+" in f.get("title", "") and "β" not in f.get("title", "")
            and "heatmap" in f.get("types", [])
            and a.get("title", "").endswith("moment/slope/+ at γ = 0.85, u<sub>e</sub> = 5")
            and "critical c<sub>cr</sub>" in a.get("names", []) and "branch k" in text(d, "inspector-text")
            and (fig(d, "inspector") or {}).get("title", "").startswith(
                "moment/slope/+, γ = 0.85, uₑ = 5:<br>branch k"))


def atlas_value(atlas, key, gamma, u_e, field):
    r = solver.load_atlas(atlas)[key]
    i = int(np.argmin(abs(r.gamma - gamma)))
    j = int(np.argmin(abs(r.u_e - u_e)))
    return getattr(r, field)[i, j]


def metric(d, name):
    """The value of the critical point's row `name` (its data-name: c_cr, Ω_cr, kind, ...)."""
    for row in d.find_elements(By.CSS_SELECTOR, f"#metrics tr[data-name='{name}']"):
        cells = row.find_elements(By.CSS_SELECTOR, "td")
        if cells:
            return cells[0].text
    return None


