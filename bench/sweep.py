"""Benchmark of the sweep engine (critical surfaces).

python bench/sweep.py [--skip-atlas] [--workers N] [--json]

Prints, side by side from one run: points per second of the sweep for one
mechanism (case 1) on an 81 x 90 grid; wall time and peak memory of the full
12-mechanism atlas at the shipped resolution (written to a temporary folder,
no cache); and per-point `tracking` on a sample of the same grid, as a ratio.
"""
from __future__ import annotations

import argparse
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("FLUTTER_CACHE_DIR", tempfile.mkdtemp(prefix="flutter-bench-"))
import solver  # noqa: E402
from solver._runner import run_sweep  # noqa: E402


def peak_mb():
    own = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return max(own, kids) / 1024.0  # Linux: kB


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--workers", type=int, default=os.cpu_count())
    p.add_argument("--skip-atlas", action="store_true")
    p.add_argument("--sample", type=int, default=20)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    m = solver.CASES[1]
    gamma, u_e = solver.atlas_grid(m.actuation, m.sensing)  # 81 x 90
    solver.flow_limit("pinned"), solver.flow_limit("cantilever")  # c = 0 spectra (cached once)
    t = time.perf_counter()
    run_sweep([m], gamma, u_e, workers=a.workers, use_cache=False)
    sweep_s = time.perf_counter() - t
    n = len(gamma) * len(u_e)
    rng = np.random.default_rng(0)
    sample = [(float(rng.choice(gamma)), float(rng.choice(u_e))) for _ in range(a.sample)]
    t = time.perf_counter()
    for g, u in sample:
        solver.critical(m, g, u, method="tracking")
    track_per_point = (time.perf_counter() - t) / len(sample)
    atlas_s = None
    if not a.skip_atlas:
        with tempfile.TemporaryDirectory() as tmp:
            from solver._atlas import build_atlas
            import solver._cache as cache
            cache._cache = False  # time the computation, not the cache
            t = time.perf_counter()
            build_atlas(Path(tmp) / "atlas", workers=a.workers, progress=False)
            atlas_s = time.perf_counter() - t
    out = {"points_per_s": n / sweep_s, "atlas_s": atlas_s, "peak_mb": peak_mb(),
           "ratio_vs_tracking": track_per_point / (sweep_s / n)}
    if a.json:
        print(json.dumps(out))
    else:
        print(f"sweep, case 1, {len(gamma)} x {len(u_e)} grid, {a.workers} workers: "
              f"{sweep_s:.1f} s = {out['points_per_s']:.0f} points/s")
        print(f"tracking, {len(sample)} points of that grid: {1e3 * track_per_point:.1f} ms/point; "
              f"ratio tracking / sweep per point: {out['ratio_vs_tracking']:.0f}x (target >= 200x)")
        print(f"atlas, 12 mechanisms at the shipped resolution: "
              + (f"{atlas_s:.0f} s (target < 120 s)" if atlas_s else "skipped"))
        print(f"peak memory (largest process): {out['peak_mb']:.0f} MB (target < 2048 MB)")


if __name__ == "__main__":
    main()
