"""Benchmark: what the compiled kernels cost the first call after an install, and later calls.

python bench/first_call.py [--json]

Runs `solver.critical` for case 3 at (0.85, 5) in a fresh process three times, each with an
empty solver cache: first with an empty numba cache ($NUMBA_CACHE_DIR, a new folder: as after
an install, every kernel is compiled), then twice with that cache filled (the kernels are
loaded).  Prints wall and CPU seconds of the import and of the call, per process.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, os, time
t0, c0 = time.perf_counter(), os.times()
import solver
t1, c1 = time.perf_counter(), os.times()
cp = solver.critical(solver.Mechanism("moment", "slope", "+"), 0.85, 5.0)
t2, c2 = time.perf_counter(), os.times()
cpu = lambda a, b: (b.user + b.system) - (a.user + a.system)
print(json.dumps({"import_wall_s": t1 - t0, "import_cpu_s": cpu(c0, c1), "call_wall_s": t2 - t1,
                  "call_cpu_s": cpu(c1, c2), "c_cr": cp.c_cr, "kind": cp.kind}))
"""


def run(numba_dir: str) -> dict:
    env = {**os.environ, "NUMBA_CACHE_DIR": numba_dir,
           "FLUTTER_CACHE_DIR": tempfile.mkdtemp(prefix="flutter-bench-")}  # no stored spectra
    out = subprocess.run([sys.executable, "-c", CHILD], cwd=ROOT, env=env, capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    numba_dir = tempfile.mkdtemp(prefix="numba-bench-")
    runs = {"compile": run(numba_dir), "load_1": run(numba_dir), "load_2": run(numba_dir)}
    runs["load_average"] = os.getloadavg()[0]
    if a.json:
        print(json.dumps(runs))
        return
    for name, r in runs.items():
        if isinstance(r, dict):
            print(f"{name:8s} import {r['import_wall_s']:.2f} s wall / {r['import_cpu_s']:.2f} s CPU, "
                  f"first critical {r['call_wall_s']:.2f} s wall / {r['call_cpu_s']:.2f} s CPU")
    print(f"load average {runs['load_average']:.2f}")


if __name__ == "__main__":
    main()
