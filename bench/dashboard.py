"""Drive the running dashboard over HTTP like a user and print server-side latencies.

    python bench/dashboard.py [--url http://127.0.0.1:8050] [--json] [--atlas PATH]

Without --url it starts the app itself (`python -m app`) on free loopback ports
with a fresh cache folder, drives it, and stops it.  A small client speaks Dash's
callback protocol (the layout, /_dash-dependencies, /_dash-update-component,
background callbacks polled every 20 ms), firing each callback whose inputs
changed, as the browser would.  A session: first page load, change the case,
move the gamma and u_e sliders, click the map, open the inspector on a locus
point, each answered from the atlas and the memo; then points the memo has
never seen (loci computed in the request, or in the background).

Reported: p50_ms and p95_ms of every callback request answered without a
background job (atlas and memo), loci_ms (median time from a click at a new point until
every callback it fires has answered: the loci, in the request or from a background run, and
the inspector), first_load_ms (GET / and its scripts until every initial callback has answered).
Targets: p50 < 150 ms, loci < 1 s, first load < 3 s.
"""
from __future__ import annotations

import argparse
import contextlib
import json
import random
import re
import statistics
import time
import urllib.error
import urllib.request

from _serve import App, boot
POLL_S = 0.02
MAX_POLLS = 3000  # 60 s per background job at most
MAX_FIRES = 200  # callbacks fired per user action at most


def _split_outputs(spec: str):
    """'..a.b...c.d..' or 'a.b' -> [(id, prop)], props keep any '@hash' suffix."""
    parts = spec[2:-2].split("...") if spec.startswith("..") else [spec]
    out = []
    for p in parts:
        cid, prop = p.rsplit(".", 1)
        out.append((cid, prop))
    return out


class Client:
    """A minimal Dash renderer: component props, callbacks, firing order, background polling."""

    def __init__(self, base: str):
        self.base = base.rstrip("/")
        self.props: dict[tuple[str, str], object] = {}
        self.latency: list[tuple[str, float, bool]] = []  # (callback, ms, background)
        self.end_id = None

    def _get(self, path, headers=None):
        req = urllib.request.Request(self.base + path, headers=headers or {})
        with urllib.request.urlopen(req, timeout=60) as r:
            return r.read()

    def _post(self, path, body):
        req = urllib.request.Request(self.base + path, data=json.dumps(body).encode(),
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=60) as r:
                return r.status, r.read()
        except urllib.error.HTTPError as exc:
            return exc.code, exc.read()

    def load(self, search: str = ""):
        """GET the page, its layout and callbacks; fire the initial callbacks. Returns ms."""
        t0 = time.perf_counter()
        page = self._get("/" + search).decode()
        for src in re.findall(r'<script src="(/[^"]+)"', page):  # the scripts, as an empty browser cache
            self._get(src)
        m = re.search(r'"end_id":\s*"([^"]+)"', page)
        self.end_id = m.group(1) if m else None
        # the browser's layout request names the page (Referer): the layout shows its selection
        layout = json.loads(self._get("/_dash-layout", {"Referer": self.base + "/" + search}))
        self.deps = [d for d in json.loads(self._get("/_dash-dependencies"))
                     if not d.get("clientside_function")]
        self.props = {}
        self._walk(layout)
        self.props[("url", "search")] = search
        self.props[("url", "pathname")] = "/"
        initial = [d for d in self.deps if not d.get("prevent_initial_call")]
        self._run(initial, changed=boot(self.props, search))  # the page's clientside boot
        return 1000 * (time.perf_counter() - t0)

    def _walk(self, node):
        if isinstance(node, list):
            for n in node:
                self._walk(n)
            return
        if not isinstance(node, dict) or "props" not in node:
            return
        props = node["props"]
        if "id" in props and isinstance(props["id"], str):
            for k, v in props.items():
                self.props[(props["id"], k)] = v
        for k, v in props.items():
            if isinstance(v, (dict, list)):
                self._walk(v)

    def _body(self, dep, changed):
        outs = _split_outputs(dep["output"])
        val = lambda cid, prop: self.props.get((cid, prop))
        return {"output": dep["output"],
                "outputs": [{"id": c, "property": p} for c, p in outs] if len(outs) > 1 or
                dep["output"].startswith("..") else {"id": outs[0][0], "property": outs[0][1]},
                "inputs": [{"id": i["id"], "property": i["property"], "value": val(i["id"], i["property"])}
                           for i in dep["inputs"]],
                "state": [{"id": s["id"], "property": s["property"], "value": val(s["id"], s["property"])}
                          for s in dep["state"]],
                "changedPropIds": sorted(f"{i['id']}.{i['property']}" for i in dep["inputs"]
                                         if (i["id"], i["property"]) in changed)}

    def _fire(self, dep, changed) -> set:
        """POST one callback (polling a background one); apply its outputs; return what changed."""
        body = self._body(dep, changed)
        q = f"?endId={self.end_id}" if self.end_id else ""
        name = dep["output"][:60]
        t0 = time.perf_counter()
        status, raw = self._post("/_dash-update-component" + q, body)
        background = False
        if status == 200:
            data = json.loads(raw)
            if "cacheKey" in data and "response" not in data:
                background = True
                poll = (f"{q}&cacheKey={urllib.request.quote(data['cacheKey'])}"
                        f"&job={urllib.request.quote(str(data['job']))}")
                for _ in range(MAX_POLLS):
                    time.sleep(POLL_S)
                    status, raw = self._post("/_dash-update-component" + poll, body)
                    if status == 200:
                        data = json.loads(raw)
                        if "response" in data:
                            break
                    else:  # 204: finished without an update; anything else: an error
                        break
                else:
                    raise RuntimeError(f"background callback {name} did not finish")
        ms = 1000 * (time.perf_counter() - t0)
        self.latency.append((name, ms, background))
        if status == 204:
            return set()
        if status != 200:
            raise RuntimeError(f"callback {name} answered HTTP {status}: {raw[:300]!r}")
        data = json.loads(raw)
        done = set()
        for cid, props in (data.get("response") or {}).items():
            for prop, v in props.items():
                prop = prop.split("@")[0]
                if isinstance(v, dict) and "__dash_patch_update" in v:
                    continue  # a Patch of a figure: no callback reads figures
                self.props[(cid, prop)] = v
                done.add((cid, prop))
        return done

    def _run(self, pending, changed):
        """Fire callbacks whose inputs changed, upstream first, until nothing is left."""
        pending = list(pending)
        for dep in self.deps:
            if dep not in pending and any((i["id"], i["property"]) in changed for i in dep["inputs"]):
                pending.append(dep)
        fires = 0
        while pending:
            outs_of = lambda d: {(c, p.split("@")[0]) for c, p in _split_outputs(d["output"])}
            ready = [d for d in pending
                     if not any((i["id"], i["property"]) in outs_of(o) for o in pending if o is not d
                                for i in d["inputs"])] or pending[:1]
            dep = ready[0]
            pending.remove(dep)
            new = self._fire(dep, changed)
            fires += 1
            if fires > MAX_FIRES:
                raise RuntimeError("too many callbacks for one action")
            changed = changed | new
            for d in self.deps:
                if d is not dep and d not in pending and any((i["id"], i["property"]) in new for i in d["inputs"]):
                    pending.append(d)

    def set(self, cid, prop, value):
        """A user action: set a prop and run every callback it triggers."""
        self.props[(cid, prop)] = value
        self._run([], changed={(cid, prop)})

    def figure(self, cid):
        return self.props.get((cid, "figure")) or {}


def session(c: Client, rng: random.Random) -> dict:
    """One user session; returns the timings of interest."""
    first = c.load("")
    n0 = len(c.latency)
    c.set("case", "value", 6)
    c.set("case", "value", 3)
    for g in (0.5, 0.7, 0.85):
        c.set("gamma", "value", g)
    for u in (3.0, 5.0):
        c.set("u_e", "value", u)
    c.set("freq-map", "clickData", {"points": [{"x": 5.0, "y": 0.85}]})
    arg = c.figure("argand")
    for t in arg.get("data", []):
        if t.get("name") == "k = 2" and t.get("customdata"):
            cd = t["customdata"][len(t["customdata"]) // 2]
            c.set("argand", "clickData", {"points": [{"customdata": cd}]})
            break
    c.set("mode", "value", "1")
    atlas_ms = [ms for _, ms, bg in c.latency[n0:] if not bg]
    loci = []
    for _ in range(5):  # points never computed before: the click until every callback has answered
        g = round(rng.uniform(0.2, 0.95), 2)
        u = round(rng.uniform(0.5, 8.5), 1)
        t0 = time.perf_counter()
        c.set("freq-map", "clickData", {"points": [{"x": u, "y": g}]})
        loci.append(1000 * (time.perf_counter() - t0))
    return {"first_load_ms": first, "atlas_ms": atlas_ms, "loci": loci}


def _pct(xs, q):
    xs = sorted(xs)
    return xs[min(len(xs) - 1, int(round(q * (len(xs) - 1))))] if xs else float("nan")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--url", help="drive this running app instead of starting one")
    p.add_argument("--atlas", help="atlas folder for the app it starts (default: the shipped one)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--seed", type=int, default=1)
    a = p.parse_args(argv)
    with contextlib.ExitStack() as stack:
        base = a.url
        if base is None:
            base = stack.enter_context(App(atlas=a.atlas)).base
            time.sleep(5.0)  # let the warm-up fill the memo for the default view, as a started app would
        r = session(Client(base), random.Random(a.seed))
    out = {"p50_ms": round(_pct(r["atlas_ms"], 0.5), 1), "p95_ms": round(_pct(r["atlas_ms"], 0.95), 1),
           "loci_ms": round(statistics.median(r["loci"]), 1) if r["loci"] else None,
           "first_load_ms": round(r["first_load_ms"], 1),
           "requests": len(r["atlas_ms"]), "loci_max_ms": round(max(r["loci"]), 1) if r["loci"] else None}
    if a.json:
        print(json.dumps(out))
    else:
        print(f"answered from the atlas/memo: p50 {out['p50_ms']} ms, p95 {out['p95_ms']} ms "
              f"({out['requests']} requests; target p50 < 150 ms)")
        print(f"loci at a new point: median {out['loci_ms']} ms, max {out['loci_max_ms']} ms (target < 1000 ms)")
        print(f"first page load: {out['first_load_ms']} ms (target < 3000 ms)")


if __name__ == "__main__":
    main()
