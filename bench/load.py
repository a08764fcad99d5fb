"""Load test: N simulated users drive the dashboard over loopback, as Dash's browser renderer would.

    python bench/load.py [--users N [N ...]] [--requests R] [--duration S] [--json]

It starts the server itself (`python -m app --production ... /healthz` when `--help` lists
--production, else the development server, polled on `/`) on free loopback ports with a fresh
temporary cache folder and the shipped atlas, waits until it is ready, runs the load, and always
stops it (the whole process group, also on Ctrl-C or an error) and deletes the cache folder.

Several user counts (`--users 1 10 50` or `--users 1,10,50`) run one after another, each against
a freshly started server; with --json every run prints one JSON object on its own line (JSON
Lines, one line per N, in the order given), without --json one table per run.

Each user is a thread with its own HTTP keep-alive session (and up to --parallel requests in
flight, like a browser's connections to one host).  A user:

1. loads the page `/?case=..&gamma=..&u_e=..` (a random case and atlas grid node): GET the page,
   two of its JS bundles, `/_dash-layout` (with the page as Referer, as a browser sends it) and
   `/_dash-dependencies`; reads the signed `end_id` from the page's `_dash-config` and the
   session id from the layout's `session` store;
2. fires the initial callbacks as the renderer does, from `/_dash-dependencies`, with what the
   page's clientside boot sets (the layout's selection; the URL-sync callback only where the
   address is not canonical): every callback whose inputs changed (surfaces, marker, point/Argand,
   loci in u_e, flow pick, inspector, ...), each as soon as no callback still pending or in flight
   produces one of its inputs; bodies carry `output`, `outputs`, `inputs`, `state`,
   `changedPropIds`; every POST carries `?endId=<end_id>` as the renderer does;
3. "plays the 3D view": GET the viser page once (the iframe), then opens the websocket
   `ws://HOST:Q/session/<session>` (subprotocol `viser-v<version>`), sends the camera message a
   viewer sends on connecting (viser builds the scene after it), reads messages for
   --ws-seconds and times the first message, the scene (the beam mesh) and the session's
   eigenpair in the panel, and counts the animation frames;
4. then, with a think time (--think MIN MAX seconds) before each, user actions until its budget
   (--requests HTTP requests, websocket connections included) or the time cap (--duration) is
   used up: change the case, move the gamma / u_e slider to an atlas grid node, click the
   frequency map (sometimes off the grid: the server snaps), pick a branch in the mode
   dropdown, click a point on a locus of the Argand diagram (opens the inspector), click a locus
   in u_e, pin the inspected eigenpair as comparison, play the 3D view again.  Points come
   mostly from a small pool of popular grid nodes per case (users share the memo), otherwise
   (--fresh) from anywhere on the grid, which needs the loci computed in the background.

Bounds: a user stops after --requests requests (default 100) or when --duration (default 60 s)
is over, finishing its action; --grace (default 20 s) later whatever is still running is
abandoned (not counted as errors) and the server is stopped: at most about 1.5-2 minutes a run,
server start included.

Background callbacks (a `background` key in the dependencies): the first POST returns signed
`cacheKey` and `job` handles, bound to the page load's `end_id`; the client re-POSTs the body (input
and state values nulled, as the renderer does) with `?endId=..&cacheKey=..&job=..` every
`interval` ms until the output arrives (`response`) or the job ends without one (an error here:
the client's state is always consistent).  Time-to-result is reported separately.

Every response is checked: 200 with JSON holding `response` (or the 204 of PreventUpdate), the
selection the action asked for, surfaces from the atlas with data in the figures, loci and
inspector figures with data, no error message from the server (on_error's `sideUpdate`), and the
3D view's scene and the session's inspected eigenpair ("shown: ..." in its panel) within the
window.  `errors` counts 5xx, other HTTP errors, connection errors, timeouts (--timeout),
malformed or wrong responses, background jobs that end without output or time out
(--job-timeout), and 3D views that fail, send no scene or do not show the eigenpair.  A kept-alive
connection that the server resets before answering is retried once at once on a new connection,
as a browser does (`conn_retries`, not an error).

JSON keys (times in ms): users, requests (all HTTP requests, polls and websocket connections),
callbacks, p50_ms, p95_ms, max_ms (the callbacks answered at once, from the atlas or the memo:
every non-background callback POST; one that timed out counts with the time waited, and in
`errors`), errors
and its parts status_5xx, status_4xx, timeouts, conn_errors, bad_responses, ws_failures;
error_samples (the first distinct ones), conn_retries, duration_s, throughput_rps (requests/s),
actions, action_p50_ms / action_p95_ms (a user action until all its callbacks, background ones
included, have answered), page_loads, page_load_p50_ms / page_load_p95_ms (GETs plus the initial
callbacks), kinds (count, p50_ms, p95_ms, max_ms per request kind: get_*, each callback by name,
`<name>:start` and `poll` of background callbacks, ws_open), background (time-to-result of
background callbacks: count, p50_ms, p95_ms, max_ms, no_output, timeouts, abandoned (still
running when the run stopped), polls, by_callback), ws (connections, errors, window_s,
first/scene/shown p50 and p95 ms from opening the websocket, frames_per_s_median of the
animation), unfinished_users (still busy when the run was cut), client_cpu_s (this client's
CPU time), server (mode production or dev, workers, ready_s), target (p95_ok: p95 < 1000 ms on
the atlas-answered callbacks, no_5xx, no_errors; met = p95_ok and no_5xx, the issue's target).  Exit status 0 (also when the target is
missed), 2 when the server cannot be started, 130 when interrupted.
"""
from __future__ import annotations

import argparse
import importlib.metadata
import json
import math
import random
import re
import resource
import signal
import statistics
import subprocess
import sys
import threading
import time
from concurrent.futures import FIRST_COMPLETED, ThreadPoolExecutor, wait

import requests

from _serve import ROOT, App, boot
TARGET_P95_MS = 1000.0
MAX_FIRES = 100  # callbacks fired per user action at most (a runaway chain is an error)
GAMMA_STEP, U_E_STEP = 0.01, 0.1  # slider steps = the atlas grid
SAFE_GAMMA, SAFE_U_E = (0.3, 0.9), (0.1, 9.0)  # inside every mechanism's domain (first page load)
CASES = (1, 2, 3, 4, 5, 6)

# (first output id, first input id) -> short name of the callback, for the report
NAMES = {("selection", "control-change"): "sync", ("selection", "freq-map"): "map_click",
         ("selection", "argand"): "locus_click", ("selection", "flow"): "flow_click",
         ("selection", "design-table"): "design_pick", ("surface-data", "surface-ask"): "surfaces",
         ("surface-data", "surface-request"): "surfaces_job", ("argand", "selection"): "point",
         ("argand", "point-request"): "point_job", ("metrics", "slider-drag"): "metrics_preview",
         ("compare", "pin"): "pin", ("flow", "flow-ask"): "flow", ("flow", "flow-request"): "flow_job"}
SELECTION = ("sync", "map_click", "locus_click", "flow_click", "design_pick")  #: callbacks that set the selection
#: the controls whose changes the page sends as control-change (app/assets/controls.js), by name
CONTROLS = {"case": "case", "actuation": "actuation", "sensing": "sensing", "sign": "sign", "gamma": "gamma",
            "u_e": "u_e", "beta": "beta", "mode": "mode", "argand-tabs": "tab"}


try:
    VISER_VERSION = importlib.metadata.version("viser")
except importlib.metadata.PackageNotFoundError:
    VISER_VERSION = ""
try:  # viser's wire format: zstd-compressed msgpack (both are viser dependencies)
    import msgspec
    import zstandard
    _CAN_DECODE = True
except ImportError:
    _CAN_DECODE = False

CAMERA = {"type": "ViewerCameraMessage", "wxyz": [1.0, 0.0, 0.0, 0.0], "position": [0.5, -1.3, 0.55],
          "fov": 0.9, "near": 0.01, "far": 100.0, "image_height": 600, "image_width": 800,
          "look_at": [0.45, 0.0, 0.0], "up_direction": [0.0, 0.0, 1.0]}


def _encode_camera() -> bytes:
    """The camera message a viser viewer sends on connecting (msgpack)."""
    if _CAN_DECODE:
        return msgspec.msgpack.encode(CAMERA)
    import msgpack
    return msgpack.packb(CAMERA)


def _viser_messages(raw) -> list:
    """The messages of one viser websocket frame ([] if it cannot be decoded here)."""
    if not _CAN_DECODE or not isinstance(raw, bytes) or len(raw) < 16:
        return []
    try:
        n_inner, n_comp = int.from_bytes(raw[:8], "little"), int.from_bytes(raw[8:16], "little")
        inner = zstandard.ZstdDecompressor().decompress(raw[16:16 + n_comp], max_output_size=n_inner)
        msgs = msgspec.msgpack.decode(inner).get("messages")
        return [m for m in msgs if isinstance(m, dict)] if isinstance(msgs, list) else []
    except Exception:  # noqa: BLE001
        return []


class Abort(Exception):
    """The run is being stopped: unfinished work is abandoned, not an error."""


# --- statistics -------------------------------------------------------------------------------

def _pct(xs, q):
    """Nearest-rank percentile (None for no data)."""
    if not xs:
        return None
    xs = sorted(xs)
    return xs[max(0, min(len(xs) - 1, math.ceil(q * len(xs)) - 1))]


def _r(v, nd=1):
    return None if v is None else round(v, nd)


class Stats:
    """Thread-safe record of every request, error and background job of one run."""

    def __init__(self):
        self.lock = threading.Lock()
        self.kinds: dict[str, list[float]] = {}
        self.fast: list[float] = []
        self.requests = 0
        self.errors = {"status_5xx": 0, "status_4xx": 0, "timeouts": 0, "conn_errors": 0,
                       "bad_responses": 0, "ws_failures": 0}
        self.samples: list[str] = []
        self.bg: dict[str, list[float]] = {}
        self.bg_no_output = self.bg_timeouts = self.bg_abandoned = self.polls = 0
        self.conn_retries = 0
        self.t0 = time.monotonic()
        self.actions: list[float] = []
        self.page_loads: list[float] = []
        self.ws: list[dict] = []  # one per websocket connection: times (ms) and counts
        self.ws_errors = 0

    def attempt(self):
        with self.lock:
            self.requests += 1

    def bump(self, counter: str):
        with self.lock:
            setattr(self, counter, getattr(self, counter) + 1)

    def request(self, kind: str, ms: float, fast: bool = False):
        with self.lock:
            self.kinds.setdefault(kind, []).append(ms)
            if fast:
                self.fast.append(ms)

    def error(self, category: str, what: str):
        with self.lock:
            self.errors[category] = self.errors.get(category, 0) + 1
            if len(self.samples) < 12 and what not in self.samples:
                self.samples.append(what[:400])

    def total_errors(self) -> int:
        return sum(self.errors.values())


# --- the server ------------------------------------------------------------------------------

def _stale_connection(exc) -> bool:
    """Did a reused keep-alive connection fail before any answer (reset, closed)?"""
    text = repr(exc)
    return isinstance(exc, requests.ConnectionError) and "Connection aborted" in text and any(
        k in text for k in ("RemoteDisconnected", "ConnectionResetError", "BrokenPipeError"))


def _has_production() -> bool:
    p = subprocess.run([sys.executable, "-m", "app", "--help"], cwd=ROOT, capture_output=True,
                       text=True, timeout=120)
    return "--production" in p.stdout


def app_server(workers=None, startup_timeout=180.0) -> App:
    """The production server (`workers` processes) when `python -m app --help` lists
    --production, else the development server (bench/_serve.py)."""
    return App(production=_has_production(), workers=workers, startup_timeout=startup_timeout)


# --- response checks ---------------------------------------------------------------------------

def _has_values(v) -> bool:
    """A trace array with entries: a non-empty list or a plotly typed array {'bdata': ...}."""
    if isinstance(v, list):
        return any(x is not None and x != [] for x in v)
    if isinstance(v, dict):
        return bool(v.get("bdata")) or bool(v.get("_inputArray"))
    return False


def _figure_has_data(fig) -> bool:
    if not isinstance(fig, dict) or not isinstance(fig.get("data"), list):
        return False
    return any(isinstance(t, dict) and any(_has_values(t.get(k)) for k in ("x", "y", "z"))
               for t in fig["data"])


def _text(children) -> str:
    """The text of Dash component children (strings, components, lists)."""
    if children is None:
        return ""
    if isinstance(children, (str, int, float)):
        return str(children)
    if isinstance(children, list):
        return " ".join(_text(c) for c in children)
    if isinstance(children, dict):
        return _text((children.get("props") or {}).get("children"))
    return ""


def _split_outputs(spec: str):
    parts = spec[2:-2].split("...") if spec.startswith("..") else [spec]
    return [tuple(p.rsplit(".", 1)) for p in parts]


class BadResponse(Exception):
    pass


# --- one simulated user ------------------------------------------------------------------------

class Dep:
    """One callback of /_dash-dependencies."""

    def __init__(self, i: int, d: dict):
        self.i, self.spec = i, d
        self.output = d["output"]
        self.outs = _split_outputs(self.output)
        self.out_props = {(c, p.split("@")[0]) for c, p in self.outs}
        self.inputs = [(x["id"], x["property"]) for x in d["inputs"]]
        self.state = [(x["id"], x["property"]) for x in d.get("state") or []]
        self.background = d.get("background")
        self.interval = (self.background or {}).get("interval") or 500
        self.initial = not d.get("prevent_initial_call")
        first_in = self.inputs[0][0] if self.inputs else ""
        self.name = NAMES.get((self.outs[0][0], first_in), f"{self.outs[0][0]}.{self.outs[0][1]}")
        self.clientside = bool(d.get("clientside_function"))


class User:
    """A browser tab: component props, the renderer's callback firing, background polling."""

    def __init__(self, uid, base, viser_port, stats: Stats, opts, rng: random.Random,
                 deadline: float, abort: threading.Event):
        self.uid, self.base, self.viser_port = uid, base, viser_port
        self.stats, self.o, self.rng = stats, opts, rng
        self.deadline, self.abort = deadline, abort
        self.http = requests.Session()
        adapter = requests.adapters.HTTPAdapter(pool_connections=2, pool_maxsize=opts.parallel)
        self.http.mount("http://", adapter)
        self.pool = ThreadPoolExecutor(max_workers=opts.parallel, thread_name_prefix=f"user{uid}")
        self.count = 0  # HTTP requests + websocket connections of this user
        self.props: dict[tuple[str, str], object] = {}
        self.expect: dict = {}
        self.viser_page_loaded = False
        self.pins = 0
        self.wave_hint = ""  # what the 3D view must show: the label of the last inspected eigenpair
        self.surfaces_held: set = set()  # the names of the surfaces the page holds (assets/flutter.js)

    # --- HTTP ---------------------------------------------------------------
    def _http(self, method, path, kind, fast=False, body=None, base=None, headers=None):
        """(status, bytes) of one request, recorded; connection errors and timeouts raise."""
        if self.abort.is_set():
            raise Abort()
        url = (base or self.base) + path
        self.count += 1
        self.stats.attempt()
        t0 = time.perf_counter()
        for attempt in (0, 1):
            try:
                if method == "GET":
                    r = self.http.get(url, timeout=(10, self.o.timeout), headers=headers)
                else:
                    r = self.http.post(url, data=json.dumps(body), timeout=(10, self.o.timeout),
                                       headers={"Content-Type": "application/json"})
                raw = r.content
                break
            except requests.Timeout as exc:
                if self.abort.is_set():
                    raise Abort() from None
                if fast:  # it took at least this long: it counts in p50/p95 (and in errors)
                    self.stats.request(kind, 1000 * (time.perf_counter() - t0), fast=True)
                self.stats.error("timeouts", f"{kind}: timeout after {self.o.timeout:g} s "
                                             f"({exc.__class__.__name__}) at t = {self._t():.1f} s, "
                                             f"{method} {path[:100]}")
                raise BadResponse("timeout") from None
            except requests.RequestException as exc:
                if self.abort.is_set():
                    raise Abort() from None
                if attempt == 0 and _stale_connection(exc):
                    # a kept-alive connection the server closed as we reused it: a browser
                    # retries at once on a new connection, and so do we (counted, not an error)
                    self.stats.bump("conn_retries")
                    continue
                self.stats.error("conn_errors", f"{kind}: {exc.__class__.__name__}: {str(exc)[:200]}")
                raise BadResponse("connection") from None
        ms = 1000 * (time.perf_counter() - t0)
        self.stats.request(kind, ms, fast=fast and r.status_code in (200, 204))
        if r.status_code >= 500:
            self.stats.error("status_5xx", f"{kind}: HTTP {r.status_code} {method} {path[:120]}: "
                                            f"{raw[:200]!r}")
            raise BadResponse("5xx")
        if r.status_code >= 400:
            self.stats.error("status_4xx", f"{kind}: HTTP {r.status_code} {method} {path[:120]}: "
                                            f"{raw[:200]!r}")
            raise BadResponse("4xx")
        return r.status_code, raw

    def _t(self) -> float:
        return time.monotonic() - self.stats.t0

    def _bad(self, what: str):
        self.stats.error("bad_responses", what)
        raise BadResponse(what)

    def _json(self, raw, kind):
        try:
            return json.loads(raw)
        except ValueError:
            self._bad(f"{kind}: not JSON: {raw[:120]!r}")

    # --- page load ------------------------------------------------------------
    def load(self, search: str):
        t0 = time.perf_counter()
        _, page = self._http("GET", "/" + search, "get_page")
        text = page.decode("utf-8", "replace")
        m = re.search(r'<script id="_dash-config" type="application/json">(.*?)</script>', text, re.S)
        if not m:
            self._bad("get_page: no _dash-config in the page")
        try:
            config = json.loads(m.group(1))
        except ValueError:
            self._bad("get_page: _dash-config is not JSON")
        self.end_id = config.get("end_id")
        scripts = re.findall(r'<script src="(/[^"]+)"', text)
        for src in [s for s in scripts if "dash_renderer" in s or "dash_core_components." in s][:2]:
            self._http("GET", src, "get_js")
        # the browser's layout request names the page (Referer): the layout shows its selection
        layout = self._json(self._http("GET", "/_dash-layout", "get_layout",
                                       headers={"Referer": self.base + "/" + search})[1], "get_layout")
        deps = self._json(self._http("GET", "/_dash-dependencies", "get_dependencies")[1],
                          "get_dependencies")
        if not isinstance(deps, list) or not deps:
            self._bad("get_dependencies: not a list of callbacks")
        self.deps = [Dep(i, d) for i, d in enumerate(deps)]
        self.props = {}
        self.surfaces_held = set()
        self._walk(layout)
        self.session = self.props.get(("session", "data"))
        if not isinstance(self.session, str):
            self._bad("get_layout: no session store")
        # what dcc.Location reports on mount: the props the layout left unset (a layout built for
        # the page's address sets its pathname and search, and the URL-sync callback then waits)
        loc = {("url", "pathname"): "/", ("url", "search"): search, ("url", "hash"): "",
               ("url", "href"): self.base + "/" + search}
        mounted = {k for k in loc if self.props.get(k) is None}
        self.props.update(loc)
        self.expect = {"search": search}
        # the initial callbacks, with what the page's clientside boot sets as the layout arrives:
        # the layout's selection into the features' stores, and url-check where the address is
        # not the layout's canonical query (the URL-sync callback then reads it)
        initial = [d for d in self.deps if d.initial and not d.clientside]
        booted = boot(self.props, search)
        self._run(initial, changed=mounted | booted | self._page(booted))
        self.stats.page_loads.append(1000 * (time.perf_counter() - t0))

    def _walk(self, node):
        if isinstance(node, list):
            for n in node:
                self._walk(n)
        elif isinstance(node, dict) and isinstance(node.get("props"), dict):
            props = node["props"]
            if isinstance(props.get("id"), str):
                for k, v in props.items():
                    self.props[(props["id"], k)] = v
            for v in props.values():
                if isinstance(v, (dict, list)):
                    self._walk(v)

    # --- callbacks ------------------------------------------------------------
    def _page(self, new: set) -> set:
        """What the page's clientside callbacks (app/assets/*.js) set after the props `new`
        changed; returns the props they changed that callbacks listen to.  The view goes into
        the controls (values the page puts there are no change); a control's change (or the
        address the layout was not built for) becomes control-change; a surface the page does
        not hold is asked for (surface-ask), the loci in u_e while their tab is shown (flow-ask)."""
        val, more = self.props.get, set()
        view = val(("view", "data"))
        if ("view", "data") in new and isinstance(view, dict):
            for (cid, prop), v in {("case", "value"): view.get("case"), ("actuation", "value"): view.get("actuation"),
                                   ("sensing", "value"): view.get("sensing"), ("sign", "value"): view.get("sign"),
                                   ("gamma", "value"): (view.get("gamma") or {}).get("value"),
                                   ("u_e", "value"): (view.get("u_e") or {}).get("value"),
                                   ("beta", "value"): view.get("beta"), ("mode", "value"): view.get("mode"),
                                   ("mode", "options"): view.get("mode_options"),
                                   ("argand-tabs", "value"): view.get("tab"), ("url", "search"): view.get("query")
                                   }.items():
                self.props[(cid, prop)] = v
        change = {CONTROLS[c]: val((c, p)) for c, p in new if p == "value" and c in CONTROLS}
        if ("url-check", "data") in new and isinstance(val(("url-check", "data")), dict):
            change = {"url": val(("url-check", "data")).get("search")}
        if change:
            self.props[("control-change", "data")] = {**change, "t": time.time()}
            more.add(("control-change", "data"))
        data = val(("surface-data", "data"))
        if ("surface-data", "data") in new and isinstance(data, dict) and data.get("final"):
            self.surfaces_held.add(data.get("name"))
        key = val(("surface-key", "data"))
        if ("surface-key", "data") in new and isinstance(key, dict) and \
                f"{key.get('key')}|{key.get('beta')!r}" not in self.surfaces_held:
            self.props[("surface-ask", "data")] = {"key": key.get("key"), "beta": key.get("beta")}
            more.add(("surface-ask", "data"))
        if {("surface-key", "data"), ("argand-tabs", "value")} & new and isinstance(key, dict) and \
                val(("argand-tabs", "value")) == "u_e" and key.get("beta") != val(("flow-shown", "data")):
            self.props[("flow-ask", "data")] = {"beta": key.get("beta")}
            more.add(("flow-ask", "data"))
        return more

    def _body(self, dep: Dep, changed: set) -> dict:
        val = self.props.get
        multi = dep.output.startswith("..")
        outs = [{"id": c, "property": p} for c, p in dep.outs]
        ch = [f"{c}.{p}" for c, p in dep.inputs if (c, p) in changed]
        body = {"output": dep.output, "outputs": outs if multi else outs[0],
                "inputs": [{"id": c, "property": p, "value": val((c, p))} for c, p in dep.inputs],
                "changedPropIds": ch, "parsedChangedPropsIds": ch}
        if dep.state:
            body["state"] = [{"id": c, "property": p, "value": val((c, p))} for c, p in dep.state]
        return body

    def _endq(self) -> str:
        return f"?endId={self.end_id}" if self.end_id else ""

    def _fire(self, dep: Dep, body: dict):
        """POST one callback (polling a background one to its end); the parsed answer or None (204)."""
        path = "/_dash-update-component" + self._endq()
        if not dep.background:
            status, raw = self._http("POST", path, dep.name, fast=True, body=body)
            return None if status == 204 else self._json(raw, dep.name)
        t0 = time.perf_counter()
        status, raw = self._http("POST", path, dep.name + ":start", body=body)
        if status == 204:
            self.stats.bump("bg_no_output")
            self._bad(f"{dep.name}: the background callback answered 204 at its start")
        data = self._json(raw, dep.name)
        if "response" not in data:
            if not data.get("cacheKey") or not data.get("job"):
                self._bad(f"{dep.name}: no cacheKey/job handles: {raw[:200]!r}")
            poll_body = json.loads(json.dumps(body))
            for x in poll_body["inputs"] + poll_body.get("state", []):
                x["value"] = None
            sep = "&" if self.end_id else "?"
            poll = f"{path}{sep}cacheKey={data['cacheKey']}&job={data['job']}"
            job_pid = str(data["job"]).split("~")[0]
            limit = time.perf_counter() + self.o.job_timeout
            while True:
                if self.abort.wait(dep.interval / 1000.0):
                    self.stats.bump("bg_abandoned")
                    raise Abort()
                if time.perf_counter() > limit:
                    self.stats.bump("bg_timeouts")
                    self._bad(f"{dep.name}: no result within {self.o.job_timeout:g} s (job "
                              f"{job_pid}, started at t = "
                              f"{self._t() - self.o.job_timeout:.1f} s)")
                self.stats.bump("polls")
                status, raw = self._http("POST", poll, "poll", body=poll_body)
                if status == 204:
                    self.stats.bump("bg_no_output")
                    self._bad(f"{dep.name}: the background job ended without output (204)")
                data = self._json(raw, dep.name)
                if "response" in data:
                    break
                if "error" in data:
                    self._bad(f"{dep.name}: {str(data['error'])[:200]}")
                msg = self._server_message(data)
                if msg:
                    self._bad(f"{dep.name} (poll of job {job_pid}): the server reported an error: "
                              f"{msg[:250]}")
        ms = 1000 * (time.perf_counter() - t0)
        with self.stats.lock:
            self.stats.bg.setdefault(dep.name, []).append(ms)
        return data

    @staticmethod
    def _server_message(data) -> str:
        """The text of an error the server put in the page's message area (on_error), or ''."""
        side = data.get("sideUpdate") if isinstance(data, dict) else None
        if not isinstance(side, dict):
            return ""
        msg = side.get("message") or side.get("message.children")
        return _text(msg.get("children") if isinstance(msg, dict) else msg)

    def _apply(self, dep: Dep, data) -> set:
        """Check an answer, store its outputs; return the props it changed."""
        if data is None:
            return set()
        if not isinstance(data, dict) or not isinstance(data.get("response"), dict):
            self._bad(f"{dep.name}: no 'response' in {json.dumps(data)[:200]}")
        msg = self._server_message(data)
        if msg:
            self._bad(f"{dep.name}: the server reported an error: {msg[:250]}")
        resp = data["response"]
        new = set()
        flat = {}
        for cid, props in resp.items():
            if not isinstance(props, dict):
                self._bad(f"{dep.name}: malformed output {cid}")
            for prop, v in props.items():
                key = (cid, prop.split("@")[0])
                if key not in dep.out_props:
                    self._bad(f"{dep.name}: undeclared output {cid}.{prop}")
                flat[key] = v
        self._check(dep, flat)
        for key, v in flat.items():
            if not (isinstance(v, dict) and "__dash_patch_update" in v):
                self.props[key] = v  # a Patch (marker) is not applied: no callback reads figures
            new.add(key)
        return new

    def _check(self, dep: Dep, out: dict):
        """Content checks: the selection asked for, atlas surfaces with data, figures with data."""
        n = dep.name
        if n in SELECTION:
            # it sends only what changes: an output left out is the page's as it was
            shown = lambda key: out.get(key, self.props.get(key))  # noqa: E731
            sel = shown(("selection", "data"))
            if not isinstance(sel, dict) or not {"gamma", "u_e", "actuation"} <= set(sel):
                self._bad(f"sync: no selection in the answer or the page ({self.expect})")
            msg = _text(out.get(("message", "children")))
            if msg:
                self._bad(f"sync: unexpected message {msg[:200]!r} for {self.expect}")
            for k in ("gamma", "u_e"):
                if k in self.expect and abs(float(sel[k]) - self.expect[k]) > 1e-9:
                    self._bad(f"sync: selection {k} = {sel[k]}, expected {self.expect[k]} ({self.expect})")
            case = (shown(("view", "data")) or {}).get("case")
            if "case" in self.expect and case != self.expect["case"]:
                self._bad(f"sync: case {case}, expected {self.expect['case']}")
            if "mode" in self.expect and sel.get("mode") != self.expect["mode"]:
                self._bad(f"sync: mode {sel.get('mode')!r}, expected {self.expect['mode']!r}")
        elif n == "surfaces":
            status = _text(out.get(("surface-status", "children")))
            figs = (out.get(("surface-data", "data")) or {}).get("figures") or [None]
            if "atlas" not in status or not all(_figure_has_data(f) for f in figs):
                self._bad(f"surfaces: not answered from the atlas with data (status {status[:150]!r}, "
                          f"{self.expect})")
        elif n in ("point", "point_job"):
            fig = out.get(("argand", "figure"))
            pending = n == "point" and isinstance(out.get(("point-request", "data")), dict)
            moved = n == "point" and (fig is None or "__dash_patch_update" in fig)  # the same point's ring
            if not pending and not moved and not _figure_has_data(fig):
                self._bad(f"{n}: Argand figure without data ({self.expect})")
            if n == "point_job" and not isinstance(out.get(("point-token", "data")), dict):
                self._bad(f"point_job: no point token ({self.expect})")
        elif n in ("flow", "flow_job"):
            pending = n == "flow" and isinstance(out.get(("flow-request", "data")), dict)
            if not pending and not _figure_has_data(out.get(("flow", "figure"))):
                self._bad(f"{n}: figure of the loci in u_e without data")
        if n == "point" and ("inspector", "figure") in out:  # one answer with the Argand diagram
            fig = out.get(("inspector", "figure"))
            if not isinstance(fig, dict) or not isinstance(fig.get("data"), list):
                self._bad("inspector: no figure")
            cur = out.get(("current-wave", "data"))
            if isinstance(cur, dict) and not _figure_has_data(fig):
                self._bad(f"inspector: an eigenpair without waveform data ({self.expect})")
            if isinstance(cur, dict) and {"key", "gamma", "u_e"} <= set(cur):
                self.wave_hint = f"{cur['key']}, γ = {cur['gamma']:g}, uₑ = {cur['u_e']:g}:"
            elif cur is None and _figure_has_data(fig):  # a point of the loci in u_e
                self.wave_hint = "c = 0, uₑ ="
        elif n == "pin":
            if not isinstance(out.get(("compare", "data")), dict):
                self._bad("pin: no comparison stored")

    def _run(self, initial, changed: set):
        """Fire callbacks as the renderer does: every callback whose inputs changed, each once no
        pending or in-flight callback still produces one of its inputs, concurrently."""
        pending: dict[int, set] = {d.i: set() for d in initial}
        for d in self.deps:
            hit = {x for x in d.inputs if x in changed}
            if hit and not d.clientside:
                pending.setdefault(d.i, set()).update(hit)
        in_flight = {}
        fires = 0
        while pending or in_flight:
            busy = list(pending) + list(in_flight.values())
            ready = [i for i in pending
                     if not any(x in self.deps[j].out_props for j in busy if j != i
                                for x in self.deps[i].inputs)]
            if not ready and not in_flight:
                ready = [next(iter(pending))]
            for i in ready:
                trig = pending.pop(i)
                fires += 1
                if fires > MAX_FIRES:
                    self._bad(f"more than {MAX_FIRES} callbacks for one action ({self.expect})")
                fut = self.pool.submit(self._fire, self.deps[i], self._body(self.deps[i], trig))
                in_flight[fut] = i
            done, _ = wait(list(in_flight), return_when=FIRST_COMPLETED)
            for fut in done:
                i = in_flight.pop(fut)
                try:
                    new = self._apply(self.deps[i], fut.result())
                except BaseException:
                    for f in in_flight:  # let the others finish (or abort) before raising
                        try:
                            f.result()
                        except BaseException:  # noqa: BLE001
                            pass
                    raise
                new |= self._page(new)
                for d in self.deps:
                    if d.i == i or d.clientside:
                        continue
                    hit = {x for x in d.inputs if x in new}
                    if hit:
                        pending.setdefault(d.i, set()).update(hit)

    def set(self, cid, prop, value, expect: dict):
        """A user action: set a prop, run every callback it triggers; returns ms until settled."""
        self.props[(cid, prop)] = value
        self.expect = expect
        t0 = time.perf_counter()
        self._run([], changed={(cid, prop)} | self._page({(cid, prop)}))
        ms = 1000 * (time.perf_counter() - t0)
        with self.stats.lock:
            self.stats.actions.append(ms)
        return ms

    # --- the 3D view --------------------------------------------------------------
    def view3d(self):
        """Open the session's 3D view as the embedded viewer does: the websocket, then a camera
        message (viser builds the scene once it has one); read --ws-seconds of messages."""
        from websockets.sync.client import connect
        vbase = f"http://127.0.0.1:{self.viser_port}"
        wsurl = f"ws://127.0.0.1:{self.viser_port}/session/{self.session}"
        if not self.viser_page_loaded:  # the iframe's page, once per tab (then cached)
            self._http("GET", "/?websocket=" + requests.utils.quote(wsurl, safe=""), "get_viser_page",
                       base=vbase)
            self.viser_page_loaded = True
        if self.abort.is_set():
            raise Abort()
        self.count += 1
        self.stats.attempt()
        got = {"n": 0, "frames": 0, "first": None, "scene": None, "shown": None, "label": ""}
        t0 = time.perf_counter()
        t_open = None
        try:
            with connect(wsurl, subprotocols=[f"viser-v{VISER_VERSION}"] if VISER_VERSION else None,
                         open_timeout=self.o.timeout, max_size=2 ** 27, compression=None) as ws:
                t_open = time.perf_counter()
                ws.send(_encode_camera())
                end = t_open + self.o.ws_seconds
                while (rem := end - time.perf_counter()) > 0:
                    try:
                        raw = ws.recv(timeout=rem)
                    except TimeoutError:
                        break
                    ms = 1000 * (time.perf_counter() - t0)
                    got["n"] += 1
                    if got["first"] is None:
                        got["first"] = ms
                    for m in _viser_messages(raw):
                        kind = m.get("type")
                        if kind == "MeshMessage" and got["scene"] is None:
                            got["scene"] = ms
                        elif kind == "SceneNodeUpdateMessage":
                            got["frames"] += 1
                        text = (m.get("props") or m.get("updates") or {}).get("_markdown") \
                            if kind in ("GuiMarkdownMessage", "GuiUpdateMessage") else None
                        if isinstance(text, str) and text.startswith("**shown:**"):
                            got["label"] = text
                            if got["shown"] is None:
                                got["shown"] = ms
        except Exception as exc:  # noqa: BLE001 - any failure of the 3D view is an error
            if self.abort.is_set():
                raise Abort() from None
            self.stats.bump("ws_errors")
            self.stats.error("ws_failures", f"ws: {exc.__class__.__name__}: {str(exc)[:200]}")
            return
        self.stats.request("ws_open", 1000 * (t_open - t0))
        with self.stats.lock:
            self.stats.ws.append(got)
        problem = ""
        if got["first"] is None:
            problem = f"no message within {self.o.ws_seconds:g} s"
        elif _CAN_DECODE and got["scene"] is None:
            problem = f"no scene (mesh) within {self.o.ws_seconds:g} s"
        elif _CAN_DECODE and self.wave_hint and self.wave_hint not in got["label"]:
            problem = (f"the session's eigenpair ({self.wave_hint!r}) is not shown; shown: "
                       f"{got['label'][:120]!r}")
        if problem:
            self.stats.bump("ws_errors")
            self.stats.error("ws_failures", f"ws /session/{self.session}: {problem}")

    # --- user actions ---------------------------------------------------------------
    def _domain(self, name, safe):
        lo, hi = self.props.get((name, "min")), self.props.get((name, "max"))
        if not isinstance(lo, (int, float)) or not isinstance(hi, (int, float)):
            return safe
        return float(lo), float(hi)

    def _node(self, lo, hi, step, popular):
        """A grid node in [lo, hi]: one of a few popular ones, or (--fresh) any."""
        n = int(round((hi - lo) / step))
        if self.rng.random() < self.o.fresh:
            k = self.rng.randint(0, n)
        else:  # popular nodes: the same few for everybody
            k = popular[self.rng.randrange(len(popular))] % (n + 1)
        return round(lo + k * step, 10)

    def _point(self):
        g = self._node(*self._domain("gamma", SAFE_GAMMA), GAMMA_STEP, (55, 75, 40, 20))
        u = self._node(*self._domain("u_e", SAFE_U_E), U_E_STEP, (49, 29, 69, 14))
        return g, u

    def initial_search(self) -> str:
        case = self.rng.choice(CASES)
        g = self._node(*SAFE_GAMMA, GAMMA_STEP, (55, 45, 25))
        u = self._node(*SAFE_U_E, U_E_STEP, (49, 29, 69))
        self._first = {"case": case, "gamma": g, "u_e": u}
        return f"?case={case}&gamma={g:g}&u_e={u:g}"

    def act(self, kind: str) -> bool:
        """One user action; False if it cannot be done now (nothing to click)."""
        rng = self.rng
        if kind == "case":
            cur = self.props.get(("case", "value"))
            k = rng.choice([c for c in CASES if c != cur])
            self.set("case", "value", k, {"case": k})
        elif kind in ("gamma", "u_e"):
            g, u = self._point()
            v = g if kind == "gamma" else u
            self.set(kind, "value", v, {kind: v})
        elif kind == "click_map":
            g, u = self._point()
            x, y = u, g
            if rng.random() < 0.3:  # off the grid: the server snaps to the node
                (u0, u1), (g0, g1) = self._domain("u_e", SAFE_U_E), self._domain("gamma", SAFE_GAMMA)
                x = min(max(x + rng.uniform(-0.4, 0.4) * U_E_STEP, u0), u1)
                y = min(max(y + rng.uniform(-0.4, 0.4) * GAMMA_STEP, g0), g1)
            graph = rng.choice(("freq-map", "freq-map", "stability", "propulsion"))
            self.set(graph, "clickData", {"points": [{"x": x, "y": y, "curveNumber": 1,
                                                       "pointNumber": 0}]}, {"gamma": g, "u_e": u})
        elif kind == "mode":
            opts = [o.get("value") for o in self.props.get(("mode", "options")) or []
                    if isinstance(o, dict)]
            cur = self.props.get(("mode", "value"))
            opts = [o for o in opts if o != cur]
            if not opts:
                return False
            m = rng.choice(opts[:6])
            self.set("mode", "value", m, {"mode": None if m == "crossing" else m})
        elif kind == "locus":
            rows = [(t, cd) for t in (self.props.get(("argand", "figure")) or {}).get("data", [])
                    if isinstance(t, dict) and isinstance(t.get("customdata"), list)
                    for cd in t["customdata"]
                    if isinstance(cd, list) and len(cd) >= 2 and isinstance(cd[0], (int, float))
                    and isinstance(cd[1], str)]
            if not rows:
                return False
            _, cd = rng.choice(rows)
            self.set("argand", "clickData", {"points": [{"customdata": cd, "curveNumber": 0,
                                                         "pointNumber": 0}]}, {"mode": cd[1]})
        elif kind == "flow_click":
            rows = [cd for t in (self.props.get(("flow", "figure")) or {}).get("data", [])
                    if isinstance(t, dict) and isinstance(t.get("customdata"), list)
                    for cd in t["customdata"]
                    if isinstance(cd, list) and len(cd) >= 3 and isinstance(cd[0], (int, float))
                    and cd[0] > 0]
            if not rows:
                return False
            self.props[("argand-tabs", "value")] = "u_e"  # the tab: client-side only
            self.set("flow", "clickData", {"points": [{"customdata": rng.choice(rows)}]}, {})
        elif kind == "pin":
            if not isinstance(self.props.get(("current-wave", "data")), dict):
                return False
            self.pins += 1
            self.set("pin", "n_clicks", self.pins, {})
        elif kind == "view3d":
            self.view3d()
        return True

    ACTIONS = (("case", 2), ("gamma", 3), ("u_e", 3), ("click_map", 3), ("mode", 1), ("locus", 2),
               ("flow_click", 1), ("pin", 1), ("view3d", 1))

    def session_run(self, start_at: float):
        try:
            if self.abort.wait(max(0.0, start_at - time.monotonic())):
                return
            self.load(self.initial_search())
            self.view3d()
            script = [k for k, _ in self.ACTIONS if k != "view3d"]
            self.rng.shuffle(script)  # every kind once first, then by weight
            script.insert(len(script) // 2, "view3d")
            kinds, weights = zip(*self.ACTIONS)
            while self.count < self.o.requests and time.monotonic() < self.deadline:
                if self.abort.wait(self.rng.uniform(*self.o.think)):
                    return
                kind = script.pop(0) if script else self.rng.choices(kinds, weights)[0]
                t_act = time.perf_counter()
                try:
                    if not self.act(kind):
                        kind = self.rng.choice(("gamma", "u_e", "click_map"))
                        self.act(kind)
                    ok = "ok"
                except BadResponse as exc:
                    ok = f"failed: {exc}"  # recorded; the user carries on
                if self.o.verbose:
                    print(f"user {self.uid}: {kind} {1000 * (time.perf_counter() - t_act):.0f} ms {ok}",
                          file=sys.stderr, flush=True)
        except BadResponse:
            pass  # recorded (page load failed: the user gives up)
        except Abort:
            pass
        finally:
            self.pool.shutdown(wait=False, cancel_futures=True)
            self.http.close()


# --- one run ----------------------------------------------------------------------------------

def run_load(n_users: int, opts) -> dict:
    server = app_server(opts.workers, opts.startup_timeout)
    stats = Stats()
    cpu0 = resource.getrusage(resource.RUSAGE_SELF)
    with server:
        abort = threading.Event()
        t0 = stats.t0 = time.monotonic()
        deadline = t0 + opts.duration
        ramp = opts.ramp if opts.ramp is not None else min(5.0, 0.1 * n_users)
        users = [User(k, server.base, server.viser_port, stats, opts,
                      random.Random(opts.seed * 100003 + k), deadline, abort)
                 for k in range(n_users)]
        threads = [threading.Thread(target=u.session_run, args=(t0 + ramp * k / max(1, n_users),),
                                    name=f"user{k}", daemon=True) for k, u in enumerate(users)]
        for t in threads:
            t.start()
        hard = deadline + opts.grace
        for t in threads:
            while t.is_alive() and time.monotonic() < hard:
                t.join(timeout=0.5)
        unfinished = sum(t.is_alive() for t in threads)
        abort.set()
        for t in threads:
            t.join(timeout=5)
        elapsed = time.monotonic() - t0
        log_tail = server.log_tail(60) if stats.total_errors() else ""
        mode = "production" if server.production else "dev"
        ready_s = server.ready_s
        cpu1 = resource.getrusage(resource.RUSAGE_SELF)
    stats.client_cpu_s = (cpu1.ru_utime + cpu1.ru_stime) - (cpu0.ru_utime + cpu0.ru_stime)
    return report(n_users, stats, elapsed, unfinished, mode, opts, ready_s, log_tail)


def _kstats(xs):
    return {"count": len(xs), "p50_ms": _r(_pct(xs, 0.5)), "p95_ms": _r(_pct(xs, 0.95)),
            "max_ms": _r(max(xs) if xs else None)}


def report(n_users, s: Stats, elapsed, unfinished, mode, opts, ready_s, log_tail) -> dict:
    bg_all = [x for xs in s.bg.values() for x in xs]
    p95 = _pct(s.fast, 0.95)
    out = {
        "users": n_users, "requests": s.requests,
        "callbacks": len(s.fast), "p50_ms": _r(_pct(s.fast, 0.5)), "p95_ms": _r(p95),
        "max_ms": _r(max(s.fast) if s.fast else None),
        "errors": s.total_errors(), **s.errors, "error_samples": s.samples,
        "conn_retries": s.conn_retries,
        "duration_s": round(elapsed, 1),
        "throughput_rps": round(s.requests / elapsed, 1) if elapsed > 0 else None,
        "actions": len(s.actions), "action_p50_ms": _r(_pct(s.actions, 0.5)),
        "action_p95_ms": _r(_pct(s.actions, 0.95)),
        "page_loads": len(s.page_loads), "page_load_p50_ms": _r(_pct(s.page_loads, 0.5)),
        "page_load_p95_ms": _r(_pct(s.page_loads, 0.95)),
        "kinds": {k: _kstats(v) for k, v in sorted(s.kinds.items())},
        "background": {**_kstats(bg_all), "no_output": s.bg_no_output, "timeouts": s.bg_timeouts,
                       "abandoned": s.bg_abandoned, "polls": s.polls,
                       "by_callback": {k: _kstats(v) for k, v in sorted(s.bg.items())}},
        "ws": {"connections": len(s.ws), "errors": s.ws_errors, "window_s": opts.ws_seconds,
               **{f"{k}_{q}_ms": _r(_pct([w[k] for w in s.ws if w[k] is not None], v))
                  for k in ("first", "scene", "shown") for q, v in (("p50", 0.5), ("p95", 0.95))},
               "frames_per_s_median": _r(statistics.median(w["frames"] for w in s.ws)
                                         / opts.ws_seconds) if s.ws else None},
        "unfinished_users": unfinished,
        "client_cpu_s": round(s.client_cpu_s, 1),
        "server": {"mode": mode, "workers": opts.workers, "ready_s": round(ready_s, 1)},
        "target": {"p95_ms_below": TARGET_P95_MS, "p95_ok": p95 is not None and p95 < TARGET_P95_MS,
                   "no_5xx": s.errors["status_5xx"] == 0, "no_errors": s.total_errors() == 0,
                   "met": p95 is not None and p95 < TARGET_P95_MS and s.errors["status_5xx"] == 0},
    }
    if log_tail:
        out["_server_log_tail"] = log_tail
    return out


def print_table(r: dict):
    print(f"\n{r['users']} users, {r['duration_s']} s, {r['requests']} requests "
          f"({r['throughput_rps']}/s), {r['actions']} actions, server: {r['server']['mode']}")
    print(f"atlas-answered callbacks: {r['callbacks']}, p50 {r['p50_ms']} ms, p95 {r['p95_ms']} ms, "
          f"max {r['max_ms']} ms  (target p95 < {TARGET_P95_MS:g} ms, no 5xx: "
          f"{'met' if r['target']['met'] else 'NOT met'})")
    print(f"errors {r['errors']} (5xx {r['status_5xx']}, 4xx {r['status_4xx']}, timeouts "
          f"{r['timeouts']}, connection {r['conn_errors']}, bad {r['bad_responses']}, 3D view "
          f"{r['ws_failures']}); {r['conn_retries']} resets of kept-alive connections retried")
    for e in r["error_samples"]:
        print(f"  ! {e}")
    print(f"{'kind':<26}{'count':>7}{'p50 ms':>10}{'p95 ms':>10}{'max ms':>10}")
    rows = list(r["kinds"].items()) + [(f"bg:{k}", v) for k, v in r["background"]["by_callback"].items()]
    for k, v in rows:
        print(f"{k:<26}{v['count']:>7}{v['p50_ms'] or '-':>10}{v['p95_ms'] or '-':>10}"
              f"{v['max_ms'] or '-':>10}")
    b, w = r["background"], r["ws"]
    print(f"background jobs: {b['count']} (time to result p50 {b['p50_ms']} ms, p95 {b['p95_ms']} ms; "
          f"{b['polls']} polls, no output {b['no_output']}, timeouts {b['timeouts']}, abandoned "
          f"{b['abandoned']})")
    print(f"user actions: p50 {r['action_p50_ms']} ms, p95 {r['action_p95_ms']} ms until settled; "
          f"page load p50 {r['page_load_p50_ms']} ms, p95 {r['page_load_p95_ms']} ms")
    print(f"3D view: {w['connections']} websockets ({w['errors']} failed); first message p50 "
          f"{w['first_p50_ms']} ms, scene p50 {w['scene_p50_ms']} / p95 {w['scene_p95_ms']} ms, "
          f"eigenpair shown p50 {w['shown_p50_ms']} / p95 {w['shown_p95_ms']} ms, "
          f"{w['frames_per_s_median']} frames/s (median)")


def _users(values) -> list[int]:
    out = []
    for v in values:
        for part in str(v).split(","):
            if part.strip():
                n = int(part)
                if not 1 <= n <= 1000:
                    raise argparse.ArgumentTypeError("users must be in 1..1000")
                out.append(n)
    return out


def parse_args(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--users", nargs="+", default=["50"],
                   help="simulated users; several (1 10 50 or 1,10,50): one run each (default 50)")
    p.add_argument("--requests", type=int, default=100,
                   help="HTTP requests per user before it stops (finishing its action; default 100)")
    p.add_argument("--duration", type=float, default=60.0,
                   help="no new user action after this many seconds (default 60)")
    p.add_argument("--grace", type=float, default=20.0,
                   help="seconds after --duration before unfinished work is abandoned (default 20)")
    p.add_argument("--think", type=float, nargs=2, default=(2.0, 6.0), metavar=("MIN", "MAX"),
                   help="think time between actions, uniform in [MIN, MAX] s (default 2 6: a person "
                        "looking at the updated plots; 0.2 1 is a stress test)")
    p.add_argument("--ramp", type=float, default=None,
                   help="users start evenly over this many seconds (default 0.1 s per user, at most 5)")
    p.add_argument("--fresh", type=float, default=0.15,
                   help="chance that a point is anywhere on the grid rather than a popular node "
                        "(loci computed in the background; default 0.15)")
    p.add_argument("--parallel", type=int, default=6,
                   help="requests in flight per user at most, like a browser (default 6)")
    p.add_argument("--timeout", type=float, default=30.0, help="per-request timeout, s (default 30)")
    p.add_argument("--job-timeout", type=float, default=60.0,
                   help="a background callback without result after this many s is an error")
    p.add_argument("--ws-seconds", type=float, default=1.0,
                   help="seconds the 3D view's websocket is read (default 1)")
    p.add_argument("--workers", type=int, default=None,
                   help="gunicorn workers of the production server (default: its own default)")
    p.add_argument("--startup-timeout", type=float, default=180.0)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--json", action="store_true", help="one JSON object per run (one line each)")
    p.add_argument("--verbose", action="store_true", help="log every user action on stderr")
    a = p.parse_args(argv)
    try:
        a.users = _users(a.users)
    except (ValueError, argparse.ArgumentTypeError) as exc:
        p.error(f"--users: {exc}")
    if a.requests < 1 or a.duration <= 0 or a.parallel < 1 or not 0 <= a.fresh <= 1 \
            or a.think[0] < 0 or a.think[1] < a.think[0]:
        p.error("need --requests >= 1, --duration > 0, --parallel >= 1, 0 <= --fresh <= 1, "
                "0 <= think MIN <= MAX")
    a.think = tuple(a.think)
    return a


def _sigterm(signum, frame):
    raise KeyboardInterrupt()


def main(argv=None) -> int:
    a = parse_args(argv)
    signal.signal(signal.SIGINT, signal.default_int_handler)  # also when started in the background
    signal.signal(signal.SIGTERM, _sigterm)
    signal.signal(signal.SIGHUP, _sigterm)
    for n in a.users:
        try:
            r = run_load(n, a)
        except RuntimeError as exc:
            print(f"bench/load.py: {exc}", file=sys.stderr)
            return 2
        tail = r.pop("_server_log_tail", "")
        if tail:
            print(f"--- server log (last lines), {n} users ---\n{tail}", file=sys.stderr)
        if a.json:
            print(json.dumps(r), flush=True)
        else:
            print_table(r)
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except KeyboardInterrupt:
        print("bench/load.py: interrupted; the server was stopped", file=sys.stderr)
        sys.exit(130)
