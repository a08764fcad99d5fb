"""Benchmark: a 20-period saturated simulation and a limit cycle by harmonic balance.

python bench/simulate.py [--repeat N] [--json]
Prints the wall time (s) of solver.simulate over 20 periods 2 pi / Omega_cr (case 3 at
gamma = 0.85, u_e = 5, c = 2 c_cr, S = 1, from the limit: disturbance 1, default degree and
tolerance 1e-4, and with 1e-5 for comparison; target <= 5 s on one core) and
of solver.limit_cycle at the same point (its default harmonic balance, median of --repeat calls
after a first, warm one; target <= 50 ms; and the first-harmonic describing function,
harmonics=1, for comparison), with the settings used.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import solver  # noqa: E402

POINT = (solver.CASES[3], 0.85, 5.0)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--json", action="store_true")
    a = p.parse_args(argv)
    mech, gamma, u_e = POINT
    solver.limit_cycle(mech, gamma, u_e, 1.0, c_ratio=2.0)  # compiled kernels and c = 0 spectra loaded
    lc_times, df_times = [], []
    for _ in range(a.repeat):
        for times, harmonics in ((df_times, 1), (lc_times, None)):
            t = time.perf_counter()
            got = solver.limit_cycle(mech, gamma, u_e, 1.0, c_ratio=2.0,
                                     **({} if harmonics is None else {"harmonics": harmonics}))
            times.append(time.perf_counter() - t)
            lc, df = (got, df) if harmonics is None else (None, got)
    t_end = 20 * 2 * math.pi / df.omega  # 20 periods 2 pi / Omega_cr, as before the balance (comparable runs)
    out = {"point": f"case 3, gamma {gamma}, u_e {u_e}, c = 2 c_cr, S = 1", "simulate_periods": 20,
           "simulate_target_s": 5.0}
    for key, rtol in (("", 1e-4), ("_rtol_1e-5", 1e-5)):  # the default tolerance, and 10x tighter
        sims = []
        for _ in range(max(1, a.repeat // 2)):
            t = time.perf_counter()
            sim = solver.simulate(mech.law, gamma, u_e, lc.c, limit=1.0, t_end=t_end, disturbance=1.0, rtol=rtol)
            sims.append(time.perf_counter() - t)
        out.update({f"simulate{key}_s": float(np.median(sims)), f"simulate{key}_amplitude_sensed": sim.amplitude_sensed})
    out.update(simulate_degree=sim.degree, simulate_switches=sim.switches,
               limit_cycle_ms=1e3 * float(np.median(lc_times)), limit_cycle_harmonics=lc.harmonics,
               limit_cycle_df_ms=1e3 * float(np.median(df_times)), limit_cycle_target_ms=50.0)
    if a.json:
        print(json.dumps(out))
    else:
        for k, v in out.items():
            print(f"{k}: {v}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
