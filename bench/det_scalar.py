"""Benchmark and check of the scalar path of solver._det.dets (0 < omega.size <= 8).

PYTHONPATH=. python bench/det_scalar.py [--cases N] [--seed S]

Timing: time per call of `dets` by the vectorised path (`_det._dets_vec`, the
code `dets` ran before the scalar path, still used for omega.size > 8) and by
`dets` (scalar path), best of interleaved rounds, for 1 and 3 points (the
Newton calls), omega = 0, 8 points and 9 points (vectorised in both).

Correctness: N random cases of 1-3 points (omega complex with |omega| < 1500,
one in ten exactly 0, one in ten tiny (1e-14..1e-2), also real and imaginary
ones; u_e in [0, 40] with one in seven exactly 0; beta in (0, 1); gamma in
(0, 1] with some exactly 1; the 6 laws), comparing D_a, D_b and logscale:

* rel = |new - old| / |old| for D_a and D_b.  D = sum_n a_n W_n is a sum of
  4 terms; where it cancels, kappa = sum_n |a_n W_n| / |D| is large and the
  vectorised value itself carries a round-off error ~ kappa * 1e-16 (at tiny
  omega the small pair of roots nearly coincides and kappa ~ 1/|omega|; with
  curvature sensing at gamma = 1, D_b = 0 exactly).  So rel is required
  <= 1e-12 where kappa <= 1e3, and reported for larger kappa;
* |new - old| / sum_n |a_n W_n| (the difference against the round-off floor of
  the row-4 expansion), required <= 1e-13 everywhere;
* logscale = sum max(Re z, 0): the absolute difference (it is a logarithm);
* omega == 0 (confluent static formulas): bit-identical results required;
* shapes and dtypes identical;
then the eigvals fallback (both paths forced through it by `_det._RES_TOL`)
and nan / inf / 0-d / empty / 2-d inputs.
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


# --- timing -------------------------------------------------------------------

def per_call(fns, args, rounds=31):
    """Seconds per call of each of fns(*args): best of `rounds` interleaved rounds
    (the minimum filters the load of other processes)."""
    timers = [timeit.Timer(lambda fn=fn: fn(*args)) for fn in fns]
    numbers = [max(1, int(0.015 / max(t.timeit(3) / 3, 1e-9))) for t in timers]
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


# --- correctness ----------------------------------------------------------------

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


def sample_case(rng, i):
    law = LAWS[i % len(LAWS)]
    u_e = 0.0 if i % 7 == 0 else float(rng.uniform(0.0, 40.0))
    beta = float(rng.uniform(1e-3, 1 - 1e-3))
    gamma = 1.0 if i % 11 == 0 else float(rng.uniform(1e-3, 1.0))
    w = np.array([sample_omega(rng, i + j) for j in range(1 + i % 3)], dtype=complex)
    return w, law, gamma, u_e, beta


def same_layout(old, new):
    return all(type(o) is type(x) and np.shape(o) == np.shape(x) and o.dtype == x.dtype
               for o, x in zip(old, new))


def check(n, seed):
    rng = np.random.default_rng(seed)
    KAPPA = 1e3
    worst = {}  # name -> (value, case)
    n_pts = n_zero = n_zero_bad = n_layout = n_kappa = 0
    rel_hi = []  # (rel, kappa) for kappa > KAPPA

    def keep(name, value, case):
        if value > worst.get(name, (-1.0, None))[0]:
            worst[name] = (float(value), case)

    for i in range(n):
        w, law, gamma, u_e, beta = case = sample_case(rng, i)
        old = _det._dets_vec(w, law, gamma, u_e, beta)
        new = _det.dets(w, law, gamma, u_e, beta)
        n_layout += not same_layout(old, new)
        z, W, _ = _det.weights(w, u_e, beta)
        a, b = _det.law_rows(z, w, law, gamma, u_e)
        zero = w == 0
        n_zero += int(zero.sum())
        n_zero_bad += int(sum((~((o == x) | (np.isnan(o) & np.isnan(x))))[zero].sum()
                              for o, x in zip(old, new)))
        for j in range(w.size):
            n_pts += 1
            pcase = (law.actuation, law.sensing, gamma, u_e, beta, complex(w[j]))
            for name, o, x, t in (("D_a", old[0][j], new[0][j], np.abs(a[j] * W[j]).sum()),
                                  ("D_b", old[1][j], new[1][j], np.abs(b[j] * W[j]).sum())):
                d = abs(x - o)
                keep(f"{name} |new-old|/sum|terms|", d / t if d else 0.0, pcase)
                kappa = t / abs(o) if o != 0 else np.inf
                rel = 0.0 if d == 0 else (d / abs(o) if o != 0 else np.inf)
                if kappa <= KAPPA:
                    keep(f"{name} |new-old|/|old|, kappa<=1e3", rel, pcase)
                else:
                    n_kappa += 1
                    rel_hi.append((rel, kappa))
                    keep(f"{name} |new-old|/|old|, kappa>1e3", rel, pcase)
                if u_e == 0.0 and kappa <= KAPPA:
                    keep(f"{name} |new-old|/|old|, u_e=0, kappa<=1e3", rel, pcase)
            keep("logscale |new-old|", abs(new[2][j] - old[2][j]), pcase)

    print(f"\ncorrectness: {n} random cases, {n_pts} points (seed {seed}); "
          f"shape/type/dtype mismatches: {n_layout}")
    print(f"  omega == 0: {n_zero} points, values not bit-identical: {n_zero_bad}")
    for name in sorted(worst):
        v, where = worst[name]
        print(f"  max {name:<38s} {v:.3e}   at {where}")
    rel_hi = np.array(rel_hi) if rel_hi else np.zeros((0, 2))
    if len(rel_hi):
        print(f"  {n_kappa} values with kappa > 1e3 (cancelling sums, incl. "
              f"{int(np.isinf(rel_hi[:, 1]).sum())} with old exactly 0): "
              f"{int((rel_hi[:, 0] > 1e-12).sum())} with rel > 1e-12")
    ok = (n_layout == 0 and n_zero_bad == 0
          and all(v <= 1e-12 for k, (v, _) in worst.items() if "kappa<=1e3" in k)
          and all(v <= 1e-13 for k, (v, _) in worst.items() if "sum|terms|" in k)
          and worst["logscale |new-old|"][0] <= 1e-10)
    return ok


def check_fallback(seed, n=300):
    """Both paths through the companion-matrix eigenvalues (residual tolerance < 0)."""
    rng = np.random.default_rng(seed + 1)
    saved = _det._RES_TOL
    worst = 0.0
    try:
        _det._RES_TOL = -1.0
        for i in range(n):
            w, law, gamma, u_e, beta = sample_case(rng, i)
            old = _det._dets_vec(w, law, gamma, u_e, beta)
            new = _det.dets(w, law, gamma, u_e, beta)
            z, W, _ = _det.weights(w, u_e, beta)
            a, b = _det.law_rows(z, w, law, gamma, u_e)
            for o, x, rows in ((old[0], new[0], a), (old[1], new[1], b)):
                t = np.abs(rows * W).sum(axis=-1)
                d = np.abs(x - o)
                worst = max(worst, float(np.max(np.where(d == 0, 0.0, d / np.where(t > 0, t, 1)))))
    finally:
        _det._RES_TOL = saved
    print(f"\neigvals fallback forced in both paths, {n} cases: "
          f"max |new-old|/sum|terms| = {worst:.3e}")
    return worst <= 1e-13


def check_special():
    law, args = Law("angle", "slope"), (0.7, 3.0, 0.5)
    cases = {
        "nan": np.array([1.0 + 1j, np.nan]),
        "inf": np.array([np.inf + 0j]),
        "0-d": np.array(2.0 + 1j),
        "empty": np.array([], dtype=complex),
        "2-d": np.array([[1 + 1j, 0], [5j, 30.0]]),
        "real list": [3.0, 4.0],
    }
    ok = True
    with np.errstate(all="ignore"):
        for name, w in cases.items():
            old = _det._dets_vec(np.asarray(w, dtype=complex), law, *args)
            new = _det.dets(w, law, *args)
            good = same_layout(old, new) and all(
                np.allclose(o, x, rtol=1e-12, atol=0, equal_nan=True) for o, x in zip(old, new))
            ok &= good
            print(f"  {name:<10s} {'same' if good else 'DIFFERENT'}")
    return ok


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--cases", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    rows = timing()
    ok = check(a.cases, a.seed)
    ok &= check_fallback(a.seed)
    print("\nspecial inputs (vectorised vs dets):")
    ok &= check_special()
    small = [r for r in rows if r[0] in ("1 point", "3 points")]
    print("\nspeed-up at 1 and 3 points: "
          + ", ".join(f"{told / tnew:.1f}x" for _, told, tnew in small))
    print("OK" if ok else "FAILED")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
