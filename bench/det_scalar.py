"""Benchmark and check of the scalar path of solver._det.dets (omega.size <= 8).

PYTHONPATH=. python bench/det_scalar.py [--cases N] [--seed S]

Prints the time per call of `dets` with 1 and 3 points by the vectorised path
(`_dets_vec`, the code before the scalar path) and by `dets` (scalar path), and
the largest relative difference of D_a, D_b and logscale between the two over
N random cases: omega complex in |omega| < 1500 (including tiny and exactly 0,
and real), u_e in [0, 40] (including 0), beta in (0, 1), gamma in (0, 1], the
6 laws.  The relative difference of D_a (D_b) is |new - old| / |old|, and
also |new - old| / (sum_n |a_n W_n|), the size of the terms of the sum, which
is the round-off floor when the sum cancels.
"""
from __future__ import annotations

import argparse
import sys
import timeit
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from solver import _det  # noqa: E402
from solver._laws import ACTUATIONS, SENSINGS, Law  # noqa: E402

LAWS = [Law(a, s) for a in ACTUATIONS for s in SENSINGS]


def per_call(fns, args, rounds=9):
    """Seconds per call of each of fns(*args): best of `rounds` interleaved rounds."""
    timers = [timeit.Timer(lambda fn=fn: fn(*args)) for fn in fns]
    numbers = [max(1, int(0.05 / max(t.timeit(3) / 3, 1e-9))) for t in timers]
    best = [float("inf")] * len(fns)
    for _ in range(rounds):
        for k, (t, n) in enumerate(zip(timers, numbers)):
            best[k] = min(best[k], t.timeit(n) / n)
    return best


def timing():
    law, gamma, u_e, beta = Law("moment", "slope"), 0.85, 5.0, 0.9822
    print("time per call of dets (us)     vectorised (before)   scalar (after)   speed-up")
    rows = []
    for label, w in (("1 point", np.array([3.9 + 0.01j])),
                     ("3 points", np.array([3.9 + 0.01j, 3.9 - 0.01j, 40.0 + 2j])),
                     ("1 point, omega = 0", np.array([0.0 + 0j])),
                     ("8 points", np.linspace(1, 1000, 8) + 0.5j),
                     ("9 points (vectorised both)", np.linspace(1, 1000, 9) + 0.5j)):
        told, tnew = per_call((_det._dets_vec, _det.dets), (w, law, gamma, u_e, beta))
        rows.append((label, told, tnew))
        print(f"  {label:<28s} {told * 1e6:12.1f} {tnew * 1e6:16.1f} {told / tnew:14.1f}x")
    return rows


def sample_omega(rng, i):
    k = i % 10
    if k == 0:
        return 0j
    if k == 1:  # tiny
        return complex(*rng.standard_normal(2)) * 10.0 ** rng.uniform(-14, -2)
    if k == 2:  # real
        return complex(rng.uniform(-1500, 1500), 0.0)
    if k == 3:  # imaginary
        return complex(0.0, rng.uniform(-1500, 1500))
    return 1500 * np.sqrt(rng.uniform()) * np.exp(2j * np.pi * rng.uniform())


def check(n, seed):
    rng = np.random.default_rng(seed)
    worst = {"D_a": (0.0, None), "D_b": (0.0, None), "logscale": (0.0, None)}
    worst_terms = {"D_a": (0.0, None), "D_b": (0.0, None)}
    mismatch = 0
    for i in range(n):
        law = LAWS[i % len(LAWS)]
        u_e = 0.0 if i % 7 == 0 else float(rng.uniform(0.0, 40.0))
        beta = float(rng.uniform(1e-3, 1 - 1e-3))
        gamma = 1.0 if i % 11 == 0 else float(rng.uniform(1e-3, 1.0))
        npt = 1 + i % 3
        w = np.array([sample_omega(rng, i + j) for j in range(npt)], dtype=complex)
        old = _det._dets_vec(w, law, gamma, u_e, beta)
        new = _det.dets(w, law, gamma, u_e, beta)
        for o, x in zip(old, new):
            if o.shape != x.shape or o.dtype != x.dtype:
                mismatch += 1
        # size of the terms of D_a and D_b (round-off floor under cancellation)
        z, W, _ = _det.weights(w, u_e, beta)
        a, b = _det.law_rows(z, w, law, gamma, u_e)
        terms = {"D_a": np.abs(a * W).sum(-1), "D_b": np.abs(b * W).sum(-1)}
        for name, o, x in zip(("D_a", "D_b", "logscale"), old, new):
            both_nan = np.isnan(o) & np.isnan(x)
            d = np.where(both_nan, 0.0, np.abs(x - o))
            with np.errstate(divide="ignore", invalid="ignore"):
                rel = np.where(d == 0, 0.0, d / np.abs(o))
            j = int(np.argmax(rel))
            if rel[j] > worst[name][0] or np.isnan(rel[j]):
                worst[name] = (float(rel[j]), (law, gamma, u_e, beta, complex(w[j])))
            if name in terms:
                with np.errstate(divide="ignore", invalid="ignore"):
                    relt = np.where(d == 0, 0.0, d / terms[name])
                j = int(np.argmax(relt))
                if relt[j] > worst_terms[name][0]:
                    worst_terms[name] = (float(relt[j]), (law, gamma, u_e, beta, complex(w[j])))
    print(f"\ncorrectness: {n} random cases (1-3 points each), seed {seed}; "
          f"shape/dtype mismatches: {mismatch}")
    for name, (r, where) in worst.items():
        print(f"  max |new - old| / |old|        {name:<9s} {r:.3e}   at {where}")
    for name, (r, where) in worst_terms.items():
        print(f"  max |new - old| / sum|terms|   {name:<9s} {r:.3e}   at {where}")
    return max(r for r, _ in worst.values()), mismatch


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    timing()
    worst, mismatch = check(a.cases, a.seed)
    ok = worst <= 1e-12 and mismatch == 0
    print("\nOK" if ok else "\nFAILED (relative difference above 1e-12 or shape/dtype mismatch)")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
