"""Benchmark: a surface at a new beta, at the atlas' resolution, as the dashboard computes it.

python bench/surface.py [--json] [--end-body]

For case 3 (91 x 90) and the largest grid (angle/slope/+, 91 x 190): the time to the whole
surface, swept app.data.BLOCK_COLUMNS u_e columns at a time in one process (what the
dashboard's background run does), and the same blocks shared by two forked processes (taken
in order, so the columns still arrive from the first), side by side in one run.  Each
measurement uses a beta of its own (no stored c = 0 spectra: a new beta), the kernels loaded.
Then the end body's cost: case 3's whole surface in one process with a fin (each run a fin of
its own, so its c = 0 loci are computed as a new beta's are: a light fin and a wide one) against
the same without a fin at a new beta, alternated (target: the fin surface <= 5 s), and the fin
surface as the dashboard's background run computes it (app.data.Data.compute_surface with
end=(mu, j, phi), the card's wide fin: mu = 0.5, phi = -1, memoised after).  --end-body runs only
the end body's part.
"""
from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("FLUTTER_CACHE_DIR", tempfile.mkdtemp(prefix="flutter-bench-"))
import solver  # noqa: E402
from app.data import BLOCK_COLUMNS, Data  # noqa: E402

_JOB = {}


def _block(j):
    mech, gamma, u_e, beta, end = _JOB["args"]
    return j, solver.sweep([mech], gamma, u_e[j:j + BLOCK_COLUMNS], beta, end=end)[mech.key]


def surface(mech, beta, processes: int, end=None) -> dict:
    """{'first_part_s', 'whole_s'} of one surface at beta in `processes` processes (end: the end body)."""
    gamma, u_e = solver.atlas_grid(mech.actuation, mech.sensing)
    _JOB["args"] = (mech, gamma, u_e, beta, end)
    starts = range(0, len(u_e), BLOCK_COLUMNS)
    t0 = time.perf_counter()
    first = None
    if processes == 1:
        parts = []
        for j in starts:
            parts.append(_block(j)[1])
            first = first or time.perf_counter() - t0
    else:
        with mp.get_context("fork").Pool(processes) as pool:
            parts = []
            for _, r in pool.imap(_block, starts):
                parts.append(r)
                first = first or time.perf_counter() - t0
    r = solver.concat_columns(parts)
    whole = time.perf_counter() - t0
    assert r.c_cr.shape == (len(gamma), len(u_e))
    return {"first_part_s": first, "whole_s": whole, "points": int(r.c_cr.size)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--json", action="store_true")
    p.add_argument("--end-body", action="store_true", help="only the end body's surfaces")
    a = p.parse_args(argv)
    solver.critical(solver.Mechanism("moment", "slope", "+"), 0.85, 5.0)  # the kernels loaded
    out, beta = {}, 0.61
    for mech in () if a.end_body else (solver.Mechanism("moment", "slope", "+"), solver.Mechanism("angle", "slope", "+")):
        for processes in (1, 2, 1, 2):  # alternated: both see the same machine
            beta = round(beta + 0.01, 4)
            out.setdefault(f"{mech.key} {processes}", []).append(surface(mech, beta, processes))
    res = {k: {"whole_s": [round(r["whole_s"], 2) for r in v], "first_part_s": [round(r["first_part_s"], 2) for r in v],
               "points": v[0]["points"]} for k, v in out.items()}
    case3 = solver.Mechanism("moment", "slope", "+")
    fins = {"no fin, new beta": [], "light fin": [], "wide fin": []}
    for k in range(2):  # alternated; every run new: a beta or a fin of its own
        beta = round(beta + 0.01, 4)
        fins["no fin, new beta"].append(surface(case3, beta, 1)["whole_s"])
        # a light fin keeps the study's mix of kinds (the same work per point); a wide one (phi < 0)
        # leaves much of the surface unstable without feedback (whole columns decided at once)
        fins["light fin"].append(surface(case3, solver.BETA_REF, 1, solver.EndBody(0.01 + 1e-3 * k, 1e-5, 0.0))["whole_s"])
        fins["wide fin"].append(surface(case3, solver.BETA_REF, 1, solver.EndBody(0.05, 1e-4, -1.0 - 0.1 * k))["whole_s"])
        # the dashboard's path: a fresh app memo, the shipped atlas' grid, a fin of its own: the
        # wide fin of the card's browser test and a light one (wall and CPU seconds)
        for name, end in (("dashboard, wide fin (0.5, 0, -1)", (0.5 + 1e-3 * k, 0.0, -1.0)),
                          ("dashboard, light fin (0.01, 1e-5, 0)", (0.01 + 1e-3 * k + 5e-4, 1e-5, 0.0))):
            data = Data(None, tempfile.mkdtemp(prefix="flutter-bench-app-"))
            t0, c0 = time.perf_counter(), time.process_time()
            data.compute_surface(case3.key, solver.BETA_REF, end=end)
            fins.setdefault(name, []).append(time.perf_counter() - t0)
            fins.setdefault(name + " CPU", []).append(time.process_time() - c0)
    res["end_body"] = {k: [round(v, 2) for v in vs] for k, vs in fins.items()}
    res["load_average"] = os.getloadavg()[0]
    print(json.dumps(res) if a.json else json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
