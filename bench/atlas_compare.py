"""Compare two atlases cell by cell (e.g. a rebuilt one against the shipped one).

python bench/atlas_compare.py NEW [OLD] [--decide N] [--json]

OLD defaults to the shipped atlas.  For every mechanism and cell: kind, mode,
band and positive_thrust equal; c_cr and omega_cr within 1e-8 relative (1e-12
absolute at 0); the float32 metrics eta, k_bar, psf, wave_speed, eta_star within
float32 storage (equal after rounding both to float32, or 1e-6 relative).  Cells
that differ are listed; with --decide N (default 20) up to N of them are decided
by `critical(method="tracking")` (which atlas agrees with the reference method).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import solver  # noqa: E402
from solver._io import load_atlas  # noqa: E402

METRICS = ("eta", "k_bar", "psf", "wave_speed", "eta_star")


def _close(a, b, rtol, atol):
    a, b = np.asarray(a, float), np.asarray(b, float)
    both_nan = np.isnan(a) & np.isnan(b)
    with np.errstate(invalid="ignore"):
        ok = np.abs(a - b) <= np.maximum(rtol * np.maximum(np.abs(a), np.abs(b)), atol)
    return both_nan | ok


def compare(new: dict, old: dict):
    rows, cells = [], 0
    for key in sorted(old):
        a, b = old[key], new[key]
        if not (np.array_equal(a.gamma, b.gamma) and np.array_equal(a.u_e, b.u_e)):
            raise SystemExit(f"{key}: the grids differ")
        cells += a.kind.size
        same = (a.kind == b.kind) & (a.mode == b.mode) & (a.band == b.band)
        same &= a.positive_thrust == b.positive_thrust
        num = _close(a.c_cr, b.c_cr, 1e-8, 1e-12) & _close(a.omega_cr, b.omega_cr, 1e-8, 1e-12)
        met = np.ones(a.kind.shape, bool)
        for m in METRICS:
            x, y = getattr(a, m), getattr(b, m)
            met &= _close(np.float32(x), np.float32(y), 1e-6, 1e-7)
        for i, j in zip(*np.nonzero(~(same & num & met))):
            rows.append({"mechanism": key, "gamma": float(a.gamma[i]), "u_e": float(a.u_e[j]),
                         "what": "kind/mode" if not same[i, j] else "c_cr/omega_cr" if not num[i, j]
                         else "metrics",
                         "old": [str(a.kind[i, j]), str(a.mode[i, j]), float(a.c_cr[i, j]), float(a.omega_cr[i, j])],
                         "new": [str(b.kind[i, j]), str(b.mode[i, j]), float(b.c_cr[i, j]), float(b.omega_cr[i, j])]})
    return cells, rows


def decide(rows, n):
    for r in rows[:n]:
        m = solver.Mechanism.parse(r["mechanism"])
        t = solver.critical(m, r["gamma"], r["u_e"], method="tracking")
        ref = [t.kind, t.mode or "", np.nan if t.c_cr is None else t.c_cr]
        agree = lambda v: v[0] == ref[0] and v[1] == ref[1] and (
            np.isnan(ref[2]) and np.isnan(v[2]) or abs(v[2] - ref[2]) <= 1e-6 * max(1.0, abs(ref[2])))
        r["tracking"] = [ref[0], ref[1], float(ref[2])]
        r["right"] = "both" if agree(r["old"]) and agree(r["new"]) else \
            "new" if agree(r["new"]) else "old" if agree(r["old"]) else "neither"


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("new")
    p.add_argument("old", nargs="?")
    p.add_argument("--decide", type=int, default=20)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    new = load_atlas(a.new)
    old = load_atlas(a.old) if a.old else solver.load_shipped_atlas()
    cells, rows = compare(new, old)
    decide(rows, a.decide)
    out = {"cells": cells, "differing": len(rows), "rows": rows}
    if a.json:
        print(json.dumps(out))
    else:
        print(f"{cells} cells compared, {len(rows)} differ")
        for r in rows:
            print(f"  {r['mechanism']} gamma={r['gamma']:g} u_e={r['u_e']:g} {r['what']}: old {r['old']} "
                  f"new {r['new']}" + (f" tracking {r['tracking']} -> {r['right']}" if "right" in r else ""))


if __name__ == "__main__":
    main()
