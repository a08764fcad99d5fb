"""The dashboard as a researcher feels it: time each action in headless Chromium.

    python bench/browser.py [--json] [--reps N] [--atlas PATH] [--url URL --viser-url URL]

Without --url it starts the app (`python -m app`, the development server) on free loopback
ports with the shipped atlas (or --atlas) and a fresh cache folder, waits for its warm-up, and
drives Debian's Chromium (selenium) through real input events.  A script injected into every
frame before the page's own records, with the page's clock:

- the input event (the first pointerdown/keydown after the bench arms it),
- every `plotly_afterplot` of every graph (Plotly emits it once a figure is drawn), with the id
  of its dcc.Graph,
- changes of the metrics table and of the 3D view's label (in the viser frame),
- the page's fetches in flight.

An action ends at the last redraw of the figures it changes, once the page has been quiet (no
fetch in flight, no redraw) for QUIET_MS.  Each key is the median of --reps repetitions (at
least 5); the spread (min-max) is printed too.  Keys of --json:

- first_load_ms: navigation start until every figure is drawn, the browser's cache holding the
  scripts of an earlier visit (Dash serves them fingerprinted, cached for a year); first_load_kb:
  bytes transferred by the page for it (the viser frame's own client is not counted; it and a
  load with an empty browser cache are printed separately),
- case_switch_ms: a click on another reference case until every figure shows it (loci of both
  points cached),
- slider_ms: a key press on the gamma slider until the figures that read only the atlas
  (frequency map, stability surface, propulsion maps and values) are redrawn,
- new_point_ms: a click on the map at a point never computed until the Argand diagram and the
  inspector of that point are drawn,
- map_click_ms: a click on the map at a point whose loci are cached until every figure shows it,
- locus_click_ms: a click on a locus point (cached loci) until the inspector is drawn,
- beam_follow_ms: the same click until the 3D view (viser) shows the new waveform.

An action whose signal does not come within TIMEOUT_S prints one line (stderr) naming the
action and what it waited for; its keys are null and the others are still measured.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import statistics
import sys
import tempfile
import time
from urllib.parse import parse_qsl

from _serve import App

CHROMIUM, CHROMEDRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"
QUIET_MS = 600  #: the page counts as quiet after this long without a fetch or a redraw
TIMEOUT_S = 60.0  #: one action may take this long at most
WINDOW = (1600, 2400)  #: tall enough that every view is on screen (an off-screen frame is throttled)
KEYS = ("first_load_ms", "first_load_kb", "case_switch_ms", "slider_ms", "new_point_ms",
        "map_click_ms", "locus_click_ms", "beam_follow_ms")
TARGETS = {"first_load_ms": 1500, "first_load_kb": 500, "case_switch_ms": 250, "slider_ms": 200,
           "new_point_ms": 700, "map_click_ms": 200, "locus_click_ms": 300, "beam_follow_ms": 500}
ATLAS_FIGURES = ("freq-map", "stability", "propulsion")
GRAPHS = ATLAS_FIGURES + ("argand", "inspector")
ALL_FIGURES = GRAPHS + ("metrics", "inspector-text")  #: the graphs, and the text that changes with them

#: injected into every frame before its own scripts; all times are epoch ms (timeOrigin + now)
MONITOR = r"""
(function () {
  if (window.__bench) { return; }
  var now = function () { return performance.timeOrigin + performance.now(); };
  var B = window.__bench = {t0: null, armed: false, inflight: 0, lastNet: 0, draws: [],
                            mutations: {}, viser: [], net: [], tasks: []};
  B.arm = function () { B.armed = true; B.t0 = null; };
  ['pointerdown', 'mousedown', 'keydown'].forEach(function (type) {
    window.addEventListener(type, function () {
      if (B.armed) { B.armed = false; B.t0 = now(); }
    }, true);
  });
  var top = window.top === window;  // the dashboard; the 3D view is a frame inside it
  var fetch0 = top && window.fetch;
  if (fetch0) {
    window.fetch = function (input, init) {
      B.inflight++; B.lastNet = now();
      // for --trace: what each request asks (a callback's outputs), when it starts and ends
      var url = String(typeof input === 'string' ? input : input.url).replace(location.origin, '');
      var rec = {url: url.split('?')[0], out: '', t: B.lastNet, end: null};
      try { rec.out = JSON.parse(init.body).output || ''; } catch (e) { /* not a callback */ }
      B.net.push(rec);
      var done = function () { B.inflight--; B.lastNet = rec.end = now(); };
      return fetch0.apply(this, arguments).then(function (r) {
        // the body is read by the caller: count it in flight until it has been read
        var clone = r.clone();
        clone.arrayBuffer().then(done, done);
        return r;
      }, function (e) { done(); throw e; });
    };
    if (window.PerformanceObserver) {  // main-thread tasks over 50 ms (drawing, parsing)
      try {
        new PerformanceObserver(function (list) {
          list.getEntries().forEach(function (e) {
            B.tasks.push({t: performance.timeOrigin + e.startTime, d: e.duration});
          });
        }).observe({entryTypes: ['longtask']});
      } catch (e) { /* no long-task timing in this browser */ }
    }
  }
  // Plotly's Events.init assigns gd.emit: wrap it to see every plotly_afterplot
  if (top) Object.defineProperty(HTMLElement.prototype, 'emit', {
    configurable: true, get: function () { return undefined; },
    set: function (fn) {
      var gd = this;
      Object.defineProperty(gd, 'emit', {configurable: true, writable: true, value: function (ev, data) {
        if (ev === 'plotly_afterplot') {
          var host = gd.closest('[id]');
          B.draws.push({id: host ? host.id : '', t: now()});
        }
        return fn.apply(this, arguments);
      }});
    }
  });
  function label(t) {  // the 3D view's "shown: ..." line, each time it changes
    var body = document.body ? document.body.innerText : '';
    var m = body.match(/shown: [^\n]*/);
    if (m && (!B.viser.length || B.viser[B.viser.length - 1].text !== m[0])) {
      B.viser.push({text: m[0], t: t});
    }
  }
  function watch() {
    var obs = new MutationObserver(function (records) {
      var t = now();
      records.forEach(function (r) {
        var el = r.target.nodeType === 1 ? r.target : r.target.parentElement;
        var host = el && el.closest && el.closest('#metrics, #inspector-text');
        if (host) { B.mutations[host.id] = t; }
      });
      if (!top) { label(t); }
    });
    obs.observe(document.documentElement, {subtree: true, childList: true, characterData: true});
    if (!top) { label(now()); }
  }
  if (document.documentElement) { watch(); } else { document.addEventListener('DOMContentLoaded', watch); }
})();
"""

STATE_JS = """
var B = window.__bench;
if (!B) { return null; }
var figs = {};
document.querySelectorAll('.js-plotly-plot').forEach(function (gd) {
  var host = gd.closest('[id]');
  if (!host || !gd.data) { return; }
  var t = gd.layout && gd.layout.title;
  figs[host.id] = {title: (t && (t.text || t)) || '', n: gd.data.length,
                   names: gd.data.map(function (d) { return d.name || ''; }),
                   types: gd.data.map(function (d) { return d.type || 'scatter'; })};
});
return {t0: B.t0, inflight: B.inflight, lastNet: B.lastNet, draws: B.draws, mutations: B.mutations,
        net: B.net, tasks: B.tasks, origin: performance.timeOrigin,
        figs: figs, url: location.search, now: performance.timeOrigin + performance.now(),
        inspector: (document.getElementById('inspector-text') || {}).innerText || '',
        metrics: (document.getElementById('metrics') || {}).innerText || ''};
"""


class ActionFailed(Exception):
    """An action's signal did not come (its message names what was waited for)."""


def _point_of(search: str):
    """(gamma, u_e) of a URL query, or None."""
    q = dict(parse_qsl(search.lstrip("?")))
    try:
        return float(q["gamma"]), float(q["u_e"])
    except (KeyError, ValueError):
        return None


def _plain(title: str) -> str:
    """A title without its HTML subscripts and with u_e as ue."""
    return title.replace("<sub>", "").replace("</sub>", "").replace("u_e", "ue")


def waterfall(what: str, t0: float, s: dict) -> str:
    """What happened after t0 (the input event, or the navigation's start) until the page was quiet: every request (a
    callback named by its outputs) with its start and end, every figure drawn, every main-thread
    task over 50 ms; ms after t0."""
    rows = [(x["t"], f"  {x['t'] - t0:7.0f} .. {(x['end'] or s['now']) - t0:7.0f}  "
                     f"{x['url'].rsplit('/', 1)[-1]} {x['out'][:110]}") for x in s["net"] if x["t"] >= t0]
    rows += [(x["t"], f"  {x['t'] - t0:7.0f}             drawn: {x['id']}") for x in s["draws"] if x["t"] >= t0]
    rows += [(x["t"], f"  {x['t'] - t0:7.0f} .. {x['t'] + x['d'] - t0:7.0f}  main-thread task")
             for x in s["tasks"] if x["t"] + x["d"] >= t0]
    return "\n".join([f"trace of {what} (ms after the input or the navigation):"]
                     + [r for _, r in sorted(rows)])


class Bench:
    """One headless Chromium on the app; each method times one user action (ms)."""

    def __init__(self, base: str, trace=None):
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
        self.base, self.trace = base, trace
        self.profile = tempfile.mkdtemp(prefix="bench-chromium-")
        opts = webdriver.ChromeOptions()
        opts.binary_location = CHROMIUM
        for flag in ("--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
                     "--disable-background-networking", "--disable-component-update",
                     f"--window-size={WINDOW[0]},{WINDOW[1]}", f"--user-data-dir={self.profile}"):
            opts.add_argument(flag)
        self.d = webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)
        self.d.set_page_load_timeout(TIMEOUT_S)
        self.d.set_script_timeout(TIMEOUT_S)
        self.d.execute_cdp_cmd("Network.enable", {})
        self.d.execute_cdp_cmd("Page.addScriptToEvaluateOnNewDocument", {"source": MONITOR})

    def close(self):
        import shutil
        try:
            self.d.quit()
        finally:
            shutil.rmtree(self.profile, ignore_errors=True)

    # --- reading the page ---------------------------------------------------------------
    def state(self) -> dict:
        return self.d.execute_script(STATE_JS) or {}

    def wait(self, done, what: str, since: float | None = None, figures=ALL_FIGURES,
             quiet_ms: float = QUIET_MS) -> tuple[float, dict]:
        """Wait until done(state) holds and the page has been quiet for quiet_ms; returns (the
        time of the last redraw of `figures` (or of the metrics / inspector text) after `since`,
        the state)."""
        end = time.monotonic() + TIMEOUT_S
        while time.monotonic() < end:
            s = self.state()
            if s and done(s):
                since_t = since if since is not None else s.get("t0") or 0
                draws = [x["t"] for x in s["draws"] if x["t"] >= since_t and x["id"] in figures]
                last = max(draws + [v for k, v in s["mutations"].items() if v >= since_t and k in figures]
                           + [since_t])
                quiet_since = max(last, s["lastNet"], max([x["t"] for x in s["draws"]] + [0]))
                if s["inflight"] == 0 and s["now"] - quiet_since >= quiet_ms:
                    if self.trace is not None and figures:
                        self.trace(waterfall(what, since_t or s["origin"], s))
                    return last, s
            time.sleep(0.05)
        raise ActionFailed(f"timed out after {TIMEOUT_S:g} s waiting for {what}")

    def quiet(self):
        self.wait(lambda s: True, "a quiet page", since=0, figures=())

    def arm(self):
        self.quiet()
        self.d.execute_script("window.__bench.arm();")

    def t0(self) -> float:
        t = self.d.execute_script("return window.__bench.t0;")
        if t is None:
            raise ActionFailed("the input event was not seen")
        return t

    # --- the actions -------------------------------------------------------------------------
    def first_load(self, search: str, cold: bool = False, graphs=GRAPHS) -> tuple[float, float]:
        """(ms from navigation start until every figure is drawn, kB the page transferred); the
        browser's cache holds the scripts of an earlier visit unless cold (emptied first).
        graphs: the figures the page shows (the Argand tab's graph: argand, or flow on tab=u_e)."""
        if cold:
            self.d.execute_cdp_cmd("Network.clearBrowserCache", {})
        self.d.get("about:blank")
        self.d.get(self.base + "/" + search)
        _, s = self.wait(lambda s: all(f in s["figs"] and (s["figs"][f]["title"] or s["figs"][f]["n"] > 2)
                                       for f in graphs)
                         and "branch k" in s["inspector"] and s["metrics"], "the first load", since=0)
        nav = self.d.execute_script(
            "var n = performance.getEntriesByType('navigation')[0];"
            "var r = performance.getEntriesByType('resource');"
            "return [performance.timeOrigin, n.transferSize + r.reduce(function (a, e) "
            "{ return a + e.transferSize; }, 0)];")
        last = max(x["t"] for x in s["draws"])
        return last - nav[0], nav[1] / 1000.0

    def viser_kb(self) -> float:
        """kB the 3D view's frame transferred (its own client), for the record."""
        frame = self.d.find_element("id", "beam-frame")
        self.d.switch_to.frame(frame)
        try:
            return self.d.execute_script(
                "return performance.getEntriesByType('resource').reduce(function (a, e) "
                "{ return a + e.transferSize; }, performance.getEntriesByType('navigation')[0]"
                ".transferSize) / 1000;")
        finally:
            self.d.switch_to.default_content()

    def click_case(self, case: int) -> float:
        key_part = {3: "moment/slope/+", 6: "angle/displacement/-"}[case]
        label = self.d.find_element("css selector", f'#case label[data-option-index="{case - 1}"]')
        self.arm()
        label.click()
        t0 = self.t0()
        last, _ = self.wait(lambda s: f"case={case}" in s["url"] and all(
            key_part in s["figs"].get(f, {}).get("title", "") for f in ATLAS_FIGURES[:2])
            and "branch k" in s["inspector"], f"case {case}")
        return last - t0

    def slider_key(self, key) -> float:
        thumb = self.d.find_element("css selector", "#gamma [role=slider]")
        before = self.state()["url"]
        self.arm()
        thumb.send_keys(key)
        t0 = self.t0()
        last, _ = self.wait(lambda s: s["url"] != before, "the slider's point",
                            figures=ATLAS_FIGURES + ("metrics",))
        return last - t0

    def map_pixel(self, gamma: float, u_e: float):
        gd = self.d.find_element("css selector", "#freq-map .js-plotly-plot")
        self.d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
        x, y, w, h = self.d.execute_script("""
            var g = arguments[0], fl = g._fullLayout, r = g.getBoundingClientRect();
            return [fl._size.l + fl.xaxis.l2p(arguments[1]), fl._size.t + fl.yaxis.l2p(arguments[2]),
                    r.width, r.height];""", gd, u_e, gamma)
        return gd, round(x - w / 2), round(y - h / 2)

    def click_map(self, gamma: float, u_e: float) -> tuple[float, tuple[float, float]]:
        """Click the map at the pixel of (gamma, u_e): (ms until the Argand diagram and the
        inspector show the point selected, that point).  A map cell may be narrower than a
        pixel: the point is the cell clicked, read from the URL (the same pixel, the same cell)."""
        from selenium.webdriver.common.action_chains import ActionChains
        gd, dx, dy = self.map_pixel(gamma, u_e)
        before = _point_of(self.state()["url"])
        ActionChains(self.d).move_to_element_with_offset(gd, dx, dy).perform()
        self.arm()
        ActionChains(self.d).click().perform()
        t0 = self.t0()

        def shown(s):
            pt = _point_of(s["url"])
            if pt is None or pt == before:
                return False
            title = _plain(s["figs"].get("argand", {}).get("title", ""))
            return f"γ = {pt[0]:g}, ue = {pt[1]:g}" in title and "branch k" in s["inspector"]
        last, s = self.wait(shown, f"the URL, the Argand diagram's title and the inspector to show a "
                                   f"point near γ = {gamma:g}, uₑ = {u_e:g}")
        return last - t0, _point_of(s["url"])

    def click_locus(self, k: int) -> tuple[float, float]:
        """Click a locus sample with no sample of another trace within 10 px (the click is
        unambiguous), the k-th of a spread of them: (ms to the inspector, ms to the 3D view)."""
        from selenium.webdriver.common.action_chains import ActionChains
        gd = self.d.find_element("css selector", "#argand .js-plotly-plot")
        self.d.execute_script("arguments[0].scrollIntoView({block: 'center'});", gd)
        got = self.d.execute_script("""
            var g = arguments[0], fl = g._fullLayout, r = g.getBoundingClientRect(), xa = fl.xaxis, ya = fl.yaxis;
            var loci = [], seen = [];
            g.data.forEach(function (t, i) {
              if (t.customdata && t.x && t.x.length >= 8 && !/crossing|c_cr/.test(t.name || '')) { loci.push(i); }
              if (t.x) { for (var j = 0; j < t.x.length; j++) { seen.push([i, xa.l2p(t.x[j]), ya.l2p(t.y[j])]); } }
            });
            var picks = [];  // samples on screen with no sample of another trace within 10 px
            loci.forEach(function (i) {
              var t = g.data[i];
              for (var k = 0; k < t.x.length; k++) {
                var x = xa.l2p(t.x[k]), y = ya.l2p(t.y[k]);
                if (!(x > 5 && x < xa._length - 5 && y > 5 && y < ya._length - 5)) { continue; }
                if (seen.every(function (p) { return p[0] === i || Math.hypot(p[1] - x, p[2] - y) >= 10; })) {
                  picks.push([fl._size.l + x - r.width / 2, fl._size.t + y - r.height / 2, t.customdata[k][0]]);
                }
              }
            });
            return picks.length ? picks[Math.floor(picks.length * (0.2 + 0.6 * (arguments[1] % 7) / 7))] : null;""", gd, k)
        if got is None:
            raise ActionFailed("no locus point on screen to click")
        dx, dy, c = got
        viser_before = self._viser_label()
        inspector_before = self.state()["inspector"]
        ActionChains(self.d).move_to_element_with_offset(gd, int(dx), int(dy)).perform()
        self.arm()
        ActionChains(self.d).click().perform()
        t0 = self.t0()
        last, s = self.wait(lambda s: "mode=" in s["url"] and s["inspector"] != inspector_before,
                            "the inspector at the clicked eigenvalue",
                            figures=("argand", "inspector", "inspector-text"))
        label = self._wait_viser(lambda v: v and v[-1]["text"] != viser_before)
        return last - t0, label - t0

    def _viser_entries(self):
        frame = self.d.find_element("id", "beam-frame")
        self.d.switch_to.frame(frame)
        try:  # a frame of another site runs in its own process: the monitor is put in it here
            return self.d.execute_script(MONITOR + "; return window.__bench.viser;") or []
        finally:
            self.d.switch_to.default_content()

    def _viser_label(self):
        v = self._viser_entries()
        return v[-1]["text"] if v else None

    def _wait_viser(self, done) -> float:
        end = time.monotonic() + TIMEOUT_S
        while time.monotonic() < end:
            v = self._viser_entries()
            if done(v):
                return v[-1]["t"]
            time.sleep(0.05)
        raise ActionFailed("the 3D view did not show the new waveform")


SEARCH = "?case=3&gamma=0.85&u_e=5"  #: the page every run starts from (its loci computed at the load)


def run(base: str, reps: int, log=print, fail=print, trace=None) -> tuple[dict, dict]:
    """(medians, samples) of every key; a key whose action failed is None (fail() gets one line
    saying which action and what it waited for) and the page is loaded again for the next.
    trace: called with the waterfall of every action (see waterfall), or None."""
    from selenium.common.exceptions import WebDriverException
    b = Bench(base, trace)
    samples: dict[str, list[float]] = {k: [] for k in KEYS}
    failed: set[str] = set()

    def first_load():
        cold = b.first_load(SEARCH, cold=True)  # also the server's first page (figures built)
        for _ in range(reps):
            ms, kb = b.first_load(SEARCH)
            samples["first_load_ms"].append(ms)
            samples["first_load_kb"].append(kb)
        log(f"  first load: {[round(x) for x in samples['first_load_ms']]} ms, "
            f"{samples['first_load_kb'][-1]:.0f} kB (scripts in the browser's cache; the 3D view's "
            f"own client: {b.viser_kb():.0f} kB more); with an empty browser cache, once: "
            f"{cold[0]:.0f} ms, {cold[1]:.0f} kB")
        b._wait_viser(lambda v: bool(v))

    def case_switch():
        b.click_case(6)  # untimed: the loci at case 6's point into the memo
        b.click_case(3)
        for i in range(reps):
            samples["case_switch_ms"].append(b.click_case(6 if i % 2 == 0 else 3))
        if len(samples["case_switch_ms"]) % 2:
            b.click_case(3)
        log(f"  case switch: {[round(x) for x in samples['case_switch_ms']]} ms")

    def slider():
        for i in range(reps):
            samples["slider_ms"].append(b.slider_key("\ue014" if i % 2 == 0 else "\ue012"))  # right, left
        log(f"  slider: {[round(x) for x in samples['slider_ms']]} ms")

    targets = [(round(0.35 + 0.05 * i, 2), round(1.5 + 0.7 * i, 1)) for i in range(reps)]  # never computed
    hit = []

    def new_point():
        for g, u in targets:
            ms, pt = b.click_map(g, u)
            samples["new_point_ms"].append(ms)
            hit.append(pt)
        log(f"  new point: {[round(x) for x in samples['new_point_ms']]} ms at {hit}")

    def map_click():
        if len(hit) < len(targets):
            raise ActionFailed("the new points were not all computed (see new_point_ms)")
        for i in range(reps):
            ms, pt = b.click_map(*targets[(i + 1) % len(targets)])  # the same pixel: a cell computed
            if pt != hit[(i + 1) % len(targets)]:
                raise ActionFailed(f"the click selected {pt}, not the point computed there before")
            samples["map_click_ms"].append(ms)
        log(f"  map click (cached loci): {[round(x) for x in samples['map_click_ms']]} ms")

    def locus_click():
        b.first_load(SEARCH)  # untimed: the start page, its loci computed
        b._wait_viser(lambda v: bool(v))  # and its waveform in the 3D view
        for i in range(reps):
            a, v = b.click_locus(i)
            samples["locus_click_ms"].append(a)
            samples["beam_follow_ms"].append(v)
        log(f"  locus click: {[round(x) for x in samples['locus_click_ms']]} ms; "
            f"3D view: {[round(x) for x in samples['beam_follow_ms']]} ms")

    steps = ((("first_load_ms", "first_load_kb"), "the first load", first_load),
             (("case_switch_ms",), "the case switch", case_switch),
             (("slider_ms",), "the slider key", slider),
             (("new_point_ms",), "the map click at a new point", new_point),
             (("map_click_ms",), "the map click at a computed point", map_click),
             (("locus_click_ms", "beam_follow_ms"), "the locus click", locus_click))
    try:
        for keys, what, step in steps:
            try:
                step()
            except (ActionFailed, WebDriverException) as exc:
                failed.update(keys)
                why = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
                fail(f"{' and '.join(keys)}: {what} failed: {why}")
                try:
                    b.first_load(SEARCH)  # a known page for the next action
                except (ActionFailed, WebDriverException):
                    pass
    finally:
        b.close()
    med = {k: None if k in failed or not v else round(statistics.median(v), 1) for k, v in samples.items()}
    return med, samples


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print one JSON object with the keys above")
    p.add_argument("--reps", type=int, default=5, help="repetitions per action (at least 5)")
    p.add_argument("--atlas", help="atlas folder for the app it starts (default: the shipped one)")
    p.add_argument("--url", help="drive this running app instead of starting one")
    p.add_argument("--trace", action="store_true",
                   help="print every action's requests, redraws and long main-thread tasks (stderr)")
    a = p.parse_args(argv)
    if a.reps < 5:
        p.error("--reps must be at least 5")
    log = (lambda *_: None) if a.json else print
    with contextlib.ExitStack() as stack:
        base = a.url or stack.enter_context(App(atlas=a.atlas)).base
        err = lambda line: print(line, file=sys.stderr, flush=True)  # noqa: E731
        med, samples = run(base, a.reps, log, err, err if a.trace else None)
    if a.json:
        print(json.dumps({k: med[k] for k in KEYS}))
        return
    for k in KEYS:
        v = samples[k]
        if med[k] is None:
            print(f"{k:16s} failed (see above)")
            continue
        ok = "ok" if med[k] <= TARGETS[k] else "over"
        print(f"{k:16s} median {med[k]:8.1f}  (min {min(v):.0f}, max {max(v):.0f})  "
              f"target <= {TARGETS[k]}: {ok}")


if __name__ == "__main__":
    main()
