"""The dashboard in the browser, an older checkout against this one: bench/browser.py in pairs.

    python bench/browser_pairs.py --old CHECKOUT [--pairs N] [--reps R] [--json]

CHECKOUT is another working tree of this repository (e.g. `git worktree add ../old <commit>`).
Each pair runs bench/browser.py --json of the old checkout, then of this one (the order
alternates from pair to pair, so that a machine getting busier or quieter favours neither),
each with its own server, its own packages first on the path (PYTHONPATH) and this
interpreter.  Printed: every pair's keys, then per key the medians of old and new and the
median of the pairs' ratios new / old against the targets (TARGETS: first load and case switch
at most 0.6 of the old, every other action no slower).  A key that failed in a run is left out
of that pair.
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
KEYS = ("first_load_ms", "first_load_kb", "case_switch_ms", "slider_ms", "new_point_ms", "map_click_ms",
        "locus_click_ms", "beam_follow_ms")
TARGETS = {"first_load_ms": 0.6, "case_switch_ms": 0.6}  #: new / old at most; 1.0 for the other keys
RUN_S = 1200  #: one run of bench/browser.py may take this long at most


def run(checkout: Path, reps: int) -> dict:
    """The keys of one bench/browser.py --json run of checkout (None where an action failed; {}
    when the run failed or took longer than RUN_S: then it is stopped, its server and browser
    with it, and the pair is left out)."""
    env = {**os.environ, "PYTHONPATH": str(checkout)}
    proc = subprocess.Popen([sys.executable, str(checkout / "bench" / "browser.py"), "--json", "--reps", str(reps)],
                            cwd=checkout, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    try:
        stdout, stderr = proc.communicate(timeout=RUN_S)
    except subprocess.TimeoutExpired:
        for sig, wait in ((signal.SIGINT, 60), (signal.SIGKILL, 10)):  # SIGINT: it stops its server
            try:
                os.killpg(proc.pid, sig)
                proc.communicate(timeout=wait)
                break
            except (ProcessLookupError, subprocess.TimeoutExpired):
                continue
        print(f"  ({checkout.name}) took longer than {RUN_S} s: stopped, its pair left out", file=sys.stderr)
        return {}
    for line in stderr.splitlines():
        print(f"  ({checkout.name}) {line}", file=sys.stderr)
    if proc.returncode != 0 or not stdout.strip():
        print(f"  ({checkout.name}) bench/browser.py failed (exit {proc.returncode}): its pair left out",
              file=sys.stderr)
        return {}
    return json.loads(stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--old", required=True, type=Path, help="the older checkout (a working tree)")
    p.add_argument("--pairs", type=int, default=3, help="pairs of runs (at least 1)")
    p.add_argument("--reps", type=int, default=5, help="repetitions per action in each run (at least 5)")
    p.add_argument("--json", action="store_true", help="print one JSON object: pairs, medians, ratios")
    a = p.parse_args(argv)
    if a.pairs < 1 or a.reps < 5:
        p.error("--pairs must be at least 1 and --reps at least 5")
    old = a.old.resolve()
    if not (old / "bench" / "browser.py").is_file():
        p.error(f"--old {a.old}: no bench/browser.py there")
    pairs = []
    for i in range(a.pairs):
        order = (("old", old), ("new", ROOT)) if i % 2 == 0 else (("new", ROOT), ("old", old))
        got = {name: run(where, a.reps) for name, where in order}
        pairs.append(got)
        print(f"pair {i + 1}: " + json.dumps(got), file=sys.stderr, flush=True)
    summary = {}
    for k in KEYS:
        both = [(g["old"][k], g["new"][k]) for g in pairs if g["old"].get(k) and g["new"].get(k)]
        if not both:
            summary[k] = None
            continue
        ratio = statistics.median(n / o for o, n in both)
        summary[k] = {"old": statistics.median(o for o, _ in both), "new": statistics.median(n for _, n in both),
                      "ratio": round(ratio, 3), "target": TARGETS.get(k, 1.0), "ok": ratio <= TARGETS.get(k, 1.0),
                      "pairs": len(both)}
    if a.json:
        print(json.dumps({"pairs": pairs, "summary": summary}))
        return
    for k, s in summary.items():
        if s is None:
            print(f"{k:16s} failed in every pair")
            continue
        print(f"{k:16s} old {s['old']:8.1f}  new {s['new']:8.1f}  new/old {s['ratio']:.2f} "
              f"(target <= {s['target']:g}: {'ok' if s['ok'] else 'over'}, {s['pairs']} pairs)")


if __name__ == "__main__":
    main()
