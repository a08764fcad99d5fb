"""The first load of the loci in u_e (`?tab=u_e`) against the first load of the page's default
tab, in one run: the shipped loci in u_e make the one as fast as the other.

    python bench/tab_load.py [--json] [--reps N]

Starts the app as bench/browser.py does (the development server, the shipped atlas, a fresh
cache folder) and times, in headless Chromium, bench/browser.py's first load (navigation start
until every figure is drawn, the scripts in the browser's cache) of the start page with and
without `&tab=u_e`, alternated load by load, so that a machine getting busier or quieter
favours neither.  Printed: each tab's median and spread and the median of the pairs' ratios
u_e / c (target: at most RATIO_TARGET).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import statistics

from _serve import App
from browser import GRAPHS, SEARCH, Bench

RATIO_TARGET = 1.1  #: the loci in u_e load at most this much slower than the default tab (noise)
TABS = {"c": SEARCH, "u_e": SEARCH + "&tab=u_e"}  #: the start page on each Argand tab
#: the figures each shows: the tab's own graph (the loci in c: argand; in u_e: flow) and the rest
SHOWN = {"c": GRAPHS, "u_e": tuple("flow" if g == "argand" else g for g in GRAPHS)}


def run(base: str, reps: int) -> dict:
    """{tab: [ms of each first load]} and 'ratio': the median of the pairs' u_e / c."""
    b = Bench(base)
    try:
        for tab, search in TABS.items():  # untimed: the server's first page of each, the browser's cache filled
            b.first_load(search, cold=True, graphs=SHOWN[tab])
        ms = {tab: [] for tab in TABS}
        for k in range(reps):
            for tab in (("c", "u_e") if k % 2 == 0 else ("u_e", "c")):
                ms[tab].append(b.first_load(TABS[tab], graphs=SHOWN[tab])[0])
    finally:
        b.close()
    return {**ms, "ratio": statistics.median(u / c for u, c in zip(ms["u_e"], ms["c"]))}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--reps", type=int, default=7, help="loads of each tab (at least 5)")
    a = p.parse_args(argv)
    if a.reps < 5:
        p.error("--reps must be at least 5")
    with contextlib.ExitStack() as stack:
        out = run(stack.enter_context(App()).base, a.reps)
    if a.json:
        print(json.dumps({**{f"{t}_ms": statistics.median(out[t]) for t in TABS}, "ratio": out["ratio"]}))
        return
    for tab, search in TABS.items():
        v = out[tab]
        print(f"first load {search:36s} median {statistics.median(v):7.0f} ms  (min {min(v):.0f}, max {max(v):.0f})")
    ok = "ok" if out["ratio"] <= RATIO_TARGET else "over"
    print(f"ratio u_e / c (median of pairs) {out['ratio']:.2f}   target <= {RATIO_TARGET}: {ok}")


if __name__ == "__main__":
    main()
