"""Vectorised helpers shared by the per-point neutral method and the sweeps."""
from __future__ import annotations

import numpy as np

from ._det import dets, weights
from ._laws import Law

__all__ = ["rows", "pointwise", "gain", "follow_back"]


def rows(z, law: Law, gamma):
    """a_n = z^p (shape of z) and b_n = z^q exp(z gamma) with gamma broadcast over z[..., n]."""
    g = np.asarray(gamma, dtype=float)[..., None]
    with np.errstate(all="ignore"):  # non-finite entries are caught by the callers
        return z ** law.p, z ** law.q * np.exp(z * g)


def pointwise(omega, gamma, law, u_e, beta):
    """D_a, D_b at omega[k] with sensor gamma[k] (same shapes)."""
    omega = np.asarray(omega, dtype=complex)
    z, W, _ = weights(omega, u_e, beta)
    a, b = rows(z, law, gamma)
    return (a * W).sum(-1), (b * W).sum(-1)


def gain(omega, gamma, law, u_e, beta):
    """c(omega) = D_a / D_b at omega[k] with sensor gamma[k]."""
    g = np.asarray(gamma, dtype=float)
    if g.size and np.all(g == g.flat[0]):  # one sensor: the fast small-array path of dets
        da, db, _ = dets(np.asarray(omega, dtype=complex), law, float(g.flat[0]), u_e, beta)
    else:
        da, db = pointwise(omega, gamma, law, u_e, beta)
    with np.errstate(divide="ignore", invalid="ignore"):
        return da / db


def follow_back(w0, c0, gamma, law, u_e, beta, scale, steps=24):
    """Lock-step continuation of every (w0, c0) to c = 0; returns (w_end, ok)."""
    w = np.asarray(w0, dtype=complex).copy()
    ok = np.ones(w.shape, dtype=bool)
    on_axis = np.abs(w.real) <= 1e-12 * (scale + np.abs(w))

    def G_and_dG(w):
        w = np.where(np.isfinite(w), w, 0)  # lost points are flagged by the caller
        h = 1e-7 * (1 + np.abs(w))
        g = gain(np.concatenate([w, w + h, w - h]), np.concatenate([gamma] * 3), law, u_e, beta)
        n = len(w)
        return g[:n], (g[n:2 * n] - g[2 * n:]) / (2 * h)

    g, dg = G_and_dG(w)
    ts = np.linspace(1.0, 0.0, steps + 1)
    for k in range(1, steps + 1):
        c_prev, c_new = ts[k - 1] * c0, ts[k] * c0
        with np.errstate(all="ignore"):
            pred = w + (c_new - c_prev) / dg
        x = pred.copy()
        conv = np.zeros(w.shape, dtype=bool)
        for _ in range(6):
            g, dg = G_and_dG(x)
            with np.errstate(all="ignore"):
                step = (g - c_new) / dg
            step = np.where(np.isfinite(step), step, np.inf)
            x = x - np.where(conv, 0, step)
            tol = 1e-10 if k == steps else 1e-7  # loose on the way, tight at c = 0
            conv |= np.abs(step) <= tol * (scale + np.abs(x))
            if conv.all():
                break
        move = np.abs(x - w)
        jump = np.abs(x - pred)
        bad = ~conv | ~np.isfinite(x) | (jump > 0.3 * move + 1e-8 * (scale + np.abs(x)))
        # stay clear of the imaginary axis (meetings there need the full tracer)
        bad |= ~on_axis & (x.real <= 1e-4 * (scale + np.abs(x)))
        bad |= on_axis & (np.abs(x.real) > 1e-6 * (scale + np.abs(x)))
        ok &= ~bad
        w = np.where(ok, x, w)
        g, dg = G_and_dG(w)
    return w, ok
