"""Benchmark: the design search at the reference beta (grid from the atlas) and off the atlas.

python bench/design.py [--ue U ...] [--json]
For each u_e (default 2.0, 5.0, 12.0: atlas columns) prints the wall time of
solver.design at beta = 0.9822 (grid read from the shipped atlas), the time of the
same search off the atlas (u_e + 0.05, every grid column computed) and their ratio,
measured side by side in one run.  Keys of --json: u_e, atlas_s, computed_s, ratio.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import solver  # noqa: E402


def timed(u_e):
    t = time.perf_counter()
    d = solver.design(u_e)
    return time.perf_counter() - t, d


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--ue", type=float, nargs="+", default=[2.0, 5.0, 12.0])
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    for bc in ("pinned", "cantilever"):  # warm the c = 0 spectra (cached once per beta)
        solver.flow_limit(bc)
    for u in a.ue:
        t_atlas, d = timed(u)
        t_comp, _ = timed(u + 0.05)
        out = {"u_e": u, "atlas_s": t_atlas, "computed_s": t_comp, "ratio": t_comp / t_atlas,
               "grid": sorted({c.grid for c in d.candidates})}
        if a.json:
            print(json.dumps(out))
        else:
            print(f"u_e {u:g}: design {t_atlas:.2f} s from the atlas ({', '.join(out['grid'])}), "
                  f"{t_comp:.2f} s computed at u_e {u + 0.05:g} (x{out['ratio']:.1f})")


if __name__ == "__main__":
    main()
