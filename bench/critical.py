"""Benchmark: neutral vs tracking critical points on the same 50 random points.

python bench/critical.py [--points N] [--seed S] [--json]
Prints median ms per point of each method, their ratio, and the largest
relative difference in c_cr where both find the same kind and mode; then the end body's
cost: the same points by the neutral method with a fin (FIN, its c = 0 spectra warmed once as
the study's are) against without, alternated point by point (target: within 1.2x).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import solver  # noqa: E402


def sample(n, seed):
    rng = np.random.default_rng(seed)
    mechs = solver.all_mechanisms()
    out = []
    for i in range(n):
        m = mechs[i % len(mechs)]
        g0, g1 = solver.gamma_domain(m.sensing)
        u0, u1 = solver.u_e_domain(m.actuation)
        out.append((m, float(rng.uniform(g0, g1)), float(rng.uniform(u0, u1))))
    return out


#: the end body of the cost measurement: a light fin that leaves the sample's mix of kinds (flutter,
#: divergence, unstable) as the study's beam has it, so both do the same work per point
FIN = solver.EndBody(mu=0.01, j=1e-5, phi=0.0)


def end_body_cost(pts) -> dict:
    """Median ms per point without and with FIN (neutral method), alternated point by point."""
    from solver._spectrum import c0_spectrum
    for bc in ("pinned", "cantilever"):
        solver.flow_limit(bc, end=FIN)  # warm the fin's c = 0 loci, as the study's are
    c0_spectrum.cache_clear()  # each point's c = 0 spectrum computed afresh, with and without
    times, kinds = {"free": [], "fin": []}, {"free": {}, "fin": {}}
    for m, g, u in pts:
        for key, end in (("free", None), ("fin", FIN)):
            t = time.perf_counter()
            kind = solver.critical(m, g, u, end=end).kind
            times[key].append(time.perf_counter() - t)
            kinds[key][kind] = kinds[key].get(kind, 0) + 1
    free, fin = (1e3 * float(np.median(times[k])) for k in ("free", "fin"))
    return {"free_ms": free, "fin_ms": fin, "fin_ratio": fin / free, "kinds_free": kinds["free"],
            "kinds_fin": kinds["fin"]}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--points", type=int, default=50)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    pts = sample(a.points, a.seed)
    for bc in ("pinned", "cantilever"):  # warm the c = 0 spectra (cached once per beta)
        solver.flow_limit(bc)
    times = {"neutral": [], "tracking": []}
    results = {}
    for method in ("neutral", "tracking"):
        for i, (m, g, u) in enumerate(pts):
            t = time.perf_counter()
            results[method, i] = solver.critical(m, g, u, method=method)
            times[method].append(time.perf_counter() - t)
    diffs, disagree = [], 0
    for i in range(len(pts)):
        a_, b_ = results["neutral", i], results["tracking", i]
        if a_.kind == b_.kind and a_.mode == b_.mode and a_.c_cr is not None and b_.c_cr is not None:
            if a_.c_cr != 0 or b_.c_cr != 0:
                diffs.append(abs(a_.c_cr - b_.c_cr) / max(abs(b_.c_cr), 1e-300))
        else:
            disagree += 1
    out = {"points": len(pts),
           "neutral_ms": 1e3 * float(np.median(times["neutral"])),
           "tracking_ms": 1e3 * float(np.median(times["tracking"])),
           "ratio": float(np.median(times["tracking"]) / np.median(times["neutral"])),
           "max_rel_diff": float(max(diffs)) if diffs else None,
           "disagreements": disagree, **end_body_cost(pts)}
    if a.json:
        print(json.dumps(out))
    else:
        print(f"{out['points']} points (all 12 mechanisms, reference domains, seed {a.seed})")
        print(f"  neutral : {out['neutral_ms']:9.2f} ms/point (median)")
        print(f"  tracking: {out['tracking_ms']:9.2f} ms/point (median)")
        print(f"  ratio tracking/neutral: {out['ratio']:.1f}x   (target >= 50x, neutral < 10 ms)")
        print(f"  largest relative c_cr difference (same kind and mode): {out['max_rel_diff']}")
        print(f"  points where kind or mode differ: {disagree}")
        print(f"  end body {FIN}: {out['fin_ms']:.2f} ms/point against {out['free_ms']:.2f} without, "
              f"ratio {out['fin_ratio']:.2f}x   (target <= 1.2x)")


if __name__ == "__main__":
    main()
