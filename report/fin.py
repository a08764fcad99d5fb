"""Section 12 of the report, beyond the study: a fin at the free end (docs/model.md section 8).

Three parts, all computed during the run:

- the critical maps of cases 3 and 6 with an end force phi = 0 (the study's beam, the maps of
  section 3), 0.5 and -3, side by side (`solver.sweep` with `solver.EndBody(phi=...)` on the grid of
  section 3's maps: the atlas grid, or its subsampled grid in --quick);
- the five checks of docs/model.md section 8, each against a reference independent of the
  determinant (the tip-mass equation solved here with scipy's brentq, Euler's column, the rigid
  rotation f = u, the energy balance, Chebyshev collocation); the tip-mass frequencies printed in
  docs/model.md also go to comparison.csv;
- the best fin for eta_te at u_e = 5 of every mechanism (`solver.fin_search`), with its waveform.
"""
from __future__ import annotations

import inspect
import math
import time

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import ListedColormap, LogNorm
from matplotlib.collections import LineCollection
from matplotlib.patches import Patch
from scipy.optimize import brentq

import solver

from . import style
from .document import Report, fmt
from .surfaces import KIND_ORDER, _surface_rows, band_boundaries
from .waveforms import snap_axes

MAP_CASES = (3, 6)                      #: the cases whose maps are drawn with an end force
MAP_PHI = (0.0, 0.5, -3.0)              #: the end-force coefficients of the maps (0: the study's beam)
#: the tip-mass frequencies Omega_1..Omega_4 printed in docs/model.md section 8 (cantilever, u_e = 0)
TIP_MASS = {0.2: ("2.6127", "18.2078", "53.5586", "108.1925"), 1.0: ("1.5573", "16.2501", "50.8958", "105.1983")}
RIGID = ((0.2, 0.0), (1.0, 0.01), (0.0, 0.05))   #: (mu, j) of the rigid-rotation check
DESIGN_U_E = 5.0                        #: the cruising speed of the fin search
#: the (mu, phi) grid of the fin search: solver.fin_search's default, a part of it in --quick
FIN_GRID = {False: tuple(inspect.signature(solver.fin_search).parameters[k].default for k in ("mu", "phi")),
            True: ((0.0, 0.05), (-3.0, 0.0, 0.5))}
FIN_CHORD = 0.05                        #: the fin's chord over L (j = mu chord^2 / 3), fin_search's default
RANDOM_POINTS = {False: 20, True: 3}    #: random points of the determinant-collocation check
SEED = 29
TOL = {"tip": 1e-4, "printed": 5e-5, "euler": 1e-5, "rigid": 1e-7, "energy": 1e-8, "c_cr": 1e-4, "omega": 1e-6}
SNAPSHOTS = 8                           #: waveform snapshots over one cycle (pi/4 apart)
ETA_TE = r"$\eta_\mathrm{te}$"


# --- the independent references ----------------------------------------------------------------

def tip_mass_roots(mu: float, count: int = 4) -> np.ndarray:
    """Omega = l^2 of the first `count` roots l of the classical tip-mass equation of a cantilever,
    F(l) = 1 + cos l cosh l + mu l (cos l sinh l - sin l cosh l) = 0, by brentq on ((k - 1) pi, k pi):
    F(0) = 2 and F(k pi) = 1 + (-1)^k (cosh k pi + mu k pi sinh k pi) alternate in sign (mu >= 0), so
    each interval brackets a root (one an interval, the k-th: tests/test_report_fin.py checks it against a
    search for sign changes on a fine grid)."""
    def f(x):
        return 1 + math.cos(x) * math.cosh(x) + mu * x * (math.cos(x) * math.sinh(x) - math.sin(x) * math.cosh(x))
    return np.array([brentq(f, (k - 1) * math.pi, k * math.pi, xtol=1e-14, rtol=1e-15)
                     for k in range(1, count + 1)]) ** 2


def _collocation(law, gamma, u_e, c, beta, end, n=48):
    """Chebyshev collocation's eigenvalues (degree n; Re >= 0, the 30 nearest 0), not polished on the
    determinant."""
    return solver.eigenvalues(law, gamma, u_e, c, beta, count=30, n=n, end=end).collocation


def _stable_in_scope(ev, top, tol=1e-7) -> bool:
    """No eigenvalue of ev below abs(Omega) = top with Im(Omega) < -tol (1 + abs(Omega))."""
    low = ev[np.abs(ev) < top]
    return bool(np.all(low.imag > -tol * (1 + np.abs(low))))


def _random_points(n: int, beta: float):
    """n random (mechanism, gamma, u_e, end body) with flutter, drawn as tests/test_fin.py draws its points
    (seed SEED; mu in [0, 0.1], j in [0, 1e-4], phi in [-0.5, 0.5], gamma and u_e in the reference domains,
    u_e <= 9); returns (points, draws made)."""
    rng = np.random.default_rng(SEED)
    mechs = solver.all_mechanisms()
    out, tried = [], 0
    while len(out) < n and tried < 20 * n:
        tried += 1
        m = mechs[int(rng.integers(len(mechs)))]
        g0, g1 = solver.gamma_domain(m.sensing)
        u0, u1 = solver.u_e_domain(m.actuation)
        end = solver.EndBody(float(rng.uniform(0, 0.1)), float(rng.uniform(0, 1e-4)), float(rng.uniform(-0.5, 0.5)))
        g, u = float(rng.uniform(g0, g1)), float(rng.uniform(u0, min(u1, 9.0)))
        cp = solver.critical(m, g, u, beta, end=end)
        if cp.kind == "flutter" and cp.success:
            out.append((m, g, u, end, cp))
    return out, tried


def _against_collocation(m, g, u, end, cp, beta):
    """(Omega difference / (1 + Omega_cr), collocation's crossing gain, its resolution in c, whether
    collocation crosses earlier): the collocation eigenvalue nearest Omega_cr at c_cr; its gain of Im = 0 by one secant step on Im
    over c_cr (1 +- 1e-3); the resolution 5 |w_48 - w_64| / |d Im / dc| (collocation's own error, n = 48
    against n = 64, mapped to c, as tests/test_fin.py bounds it); collocation's eigenvalues below half the
    top considered natural frequency stable at 0.999 c_cr (else it crosses earlier)."""
    law = m.law

    def nearest(c, n=48):
        ev = _collocation(law, g, u, c, beta, end, n)
        return ev[np.argmin(np.abs(ev - cp.omega_cr))]
    w = nearest(cp.c_cr)
    lo, hi = (nearest(s * cp.c_cr).imag for s in (1 - 1e-3, 1 + 1e-3))
    slope = (hi - lo) / (2e-3 * cp.c_cr)
    c_col = cp.c_cr - w.imag / slope
    resolution = 5 * abs(nearest(cp.c_cr, 64) - w) / abs(slope)
    top = solver.natural_frequencies(law.bc, cp.branches, end)[-1]
    earlier = not _stable_in_scope(_collocation(law, g, u, 0.999 * cp.c_cr, beta, end), 0.5 * top)
    return abs(w - cp.omega_cr) / (1 + cp.omega_cr), float(c_col), float(resolution), earlier


# --- the maps ------------------------------------------------------------------------------------

def fin_maps(surf: dict, beta: float) -> dict:
    """{case: {phi: SweepResult}}: phi = 0 is section 3's map (the study's beam), the others computed
    by solver.sweep with the end body EndBody(phi=phi) on the same grid."""
    out = {}
    for n in MAP_CASES:
        r0 = surf[n]
        m = solver.CASES[n]
        out[n] = {phi: r0 if phi == 0 else solver.sweep([m], r0.gamma, r0.u_e, beta,
                                                         end=solver.EndBody(phi=phi))[m.key]
                  for phi in MAP_PHI}
    return out


def _phi_title(phi) -> str:
    return f"{style.SYM['phi']} = {fmt(phi)}" + (" (the study's free end)" if phi == 0 else "")


def maps_figure(n: int, maps: dict):
    """Omega_cr (top row) and |c_cr| (bottom row) of case n for each phi, side by side: one logarithmic
    colour scale a row, the kinds without flutter in the dashboard's kind colours, white lines between
    frequency bands (those of the beam with its end body)."""
    rs = list(maps.values())
    fl = [r.kind == "flutter" for r in rs]
    gain = [((r.kind == "flutter") | (r.kind == "divergence")) & (r.c_cr != 0) for r in rs]
    om = np.concatenate([r.omega_cr[f] for r, f in zip(rs, fl)])
    ga = np.concatenate([np.abs(r.c_cr[k]) for r, k in zip(rs, gain)])
    norms = (LogNorm(float(om.min()), float(om.max())) if om.size else LogNorm(1, 10),
             LogNorm(float(ga.min()), float(ga.max())) if ga.size else LogNorm(0.1, 1))
    kinds = [k for k in KIND_ORDER if any(np.any(r.kind == k) for r in rs)]
    kind_map = ListedColormap([style.KIND_COLOURS[k] for k in kinds] or ["white"])
    fig = style.figure(13.0, 7.8)
    axes = fig.subplots(2, len(rs), sharex=True, sharey=True)
    meshes = [None, None]
    for col, (phi, r) in enumerate(maps.items()):
        code = np.full(r.kind.shape, np.nan)
        for k, kind in enumerate(kinds):
            code[r.kind == kind] = k
        for row, (mask, values, cmap, name) in enumerate(
                ((fl[col], r.omega_cr, style.FREQUENCY_CMAP, "Omega_cr"),
                 (gain[col], np.abs(r.c_cr), style.GAIN_CMAP, "abs_c_cr"))):
            ax = axes[row, col]
            ax.grid(False)
            other = np.where(mask, np.nan, code)
            ax.pcolormesh(r.u_e, r.gamma, np.ma.masked_invalid(other), shading="nearest", cmap=kind_map,
                          vmin=-0.5, vmax=kind_map.N - 0.5, rasterized=True)
            meshes[row] = ax.pcolormesh(r.u_e, r.gamma, np.ma.masked_where(~mask, values), shading="nearest",
                                        cmap=cmap, norm=norms[row], rasterized=True)
            if row == 0:
                ax.add_collection(LineCollection(band_boundaries(r), colors=style.BAND_LINE, linewidths=0.8))
            ax.set_title(f"{style.SYM[name]}, {_phi_title(phi)}", loc="left", fontsize=10)
            ax.set_xlabel(style.label("u_e"))
            ax.set_ylabel(style.label("gamma"))
            ax.tick_params(labelbottom=True, labelleft=True)
    for row, name in enumerate(("Omega_cr", "abs_c_cr")):
        cb = fig.colorbar(meshes[row], ax=axes[row, :], fraction=0.03, pad=0.01)
        cb.set_label(style.SYM[name] + style.ND + ", log scale")
    m = solver.CASES[n]
    fig.suptitle(f"Case {n} ({m.key}) with an end force {style.SYM['phi']} (end mass and inertia 0): "
                 f"critical frequency {style.SYM['Omega_cr']} (flutter) and gain {style.SYM['abs_c_cr']} "
                 "(flutter and divergence)", x=0.01, ha="left", fontsize=style.RC["axes.titlesize"])
    fig.legend(handles=[Patch(facecolor=style.KIND_COLOURS[k], edgecolor="#888888", label=style.KIND_LABELS[k])
                        for k in kinds], loc="outside lower left", ncols=max(len(kinds), 1), frameon=False)
    return fig


def _restabilised(n, phi, r, beta) -> str:
    """A sentence where the map has flutter points at speeds above the flow limit (there flow restabilises
    the beam at c = 0), with Chebyshev collocation's verdict at c = 0 at the middle of those speeds."""
    end = solver.EndBody(phi=phi)
    bc = r.mechanism.law.bc
    lim = solver.flow_limit(bc, beta, end=end)
    cols = r.u_e[np.any(r.kind == "flutter", axis=0) & (r.u_e > lim.u_e_cr)]
    if phi == 0 or not cols.size:
        return ""
    u_mid = float(cols[len(cols) // 2])
    nat = solver.natural_frequencies(bc, r.branches + 1, end)
    ev = _collocation(solver.Law("moment" if bc == "pinned" else "angle", "slope"), 0.5, u_mid, 0.0, beta, end)
    stable = _stable_in_scope(ev, 0.5 * (nat[-2] + nat[-1]), 1e-9)
    return (f"Case {n}, phi = {fmt(phi)}: the flow limit is u_e = {fmt(lim.u_e_cr)} ({lim.kind}), yet the map has "
            f"flutter points at u_e = {fmt(cols.min())}" + (f"-{fmt(cols.max())}" if cols.max() > cols.min() else "")
            + ": there the flow restabilises the beam at "
            f"c = 0 (Chebyshev collocation at u_e = {fmt(u_mid)}, c = 0: "
            + ("no unstable eigenvalue of the considered branches)." if stable else
               "**an unstable eigenvalue of the considered branches: these points contradict it**).") + " ")


def _map_summary(n, phi, r, beta):
    fl = r.kind == "flutter"
    end = solver.EndBody(phi=phi)
    lim = solver.flow_limit(r.mechanism.law.bc, beta, end=end)
    count = lambda k: int(np.sum(r.kind == k))
    cols = r.u_e[np.any(fl, axis=0)]
    return (n, fmt(phi), r.kind.size, int(fl.sum()), f"{fmt(cols.min())}-{fmt(cols.max())}" if cols.size else None,
            count("divergence"), count("unstable_without_feedback"),
            count("none") + count("failed"), float(np.median(r.omega_cr[fl])) if fl.any() else None,
            float(np.median(np.abs(r.c_cr[fl]))) if fl.any() else None, lim.u_e_cr, lim.kind, lim.mode)


# --- the checks ------------------------------------------------------------------------------------

def _row(check, quantity, ours, ref, source, measure, tol, extra_ok=True):
    diff = abs(ours - ref) / abs(ref) if measure == "relative" else abs(ours - ref)
    return (check, quantity, float(ours), float(ref), source, float(diff), measure, tol,
            bool(diff <= tol and extra_ok))


def checks(rep: Report, beta: float, quick: bool, waveforms) -> tuple:
    """(the rows of the check table, random points used, draws made); the tip-mass frequencies both
    against the classical equation and against the values docs/model.md prints (comparison.csv holds
    the study's numbers only), the random points into fin_collocation_points.csv."""
    rows = []
    for mu, printed in TIP_MASS.items():
        ours = solver.natural_frequencies("cantilever", len(printed), solver.EndBody(mu=mu))
        ref = tip_mass_roots(mu, len(printed))
        for k, (o, r, p) in enumerate(zip(ours, ref, printed), start=1):
            rows.append(_row(f"1. tip mass mu = {fmt(mu)} (cantilever, u_e = 0, c = 0, j = phi = 0)", f"Omega_{k}",
                             o, r, "the classical tip-mass equation, scipy brentq", "relative", TOL["tip"]))
            rows.append(_row(f"1. tip mass mu = {fmt(mu)} (cantilever, u_e = 0, c = 0, j = phi = 0)", f"Omega_{k}",
                             o, float(p), "the value printed in docs/model.md section 8 (4 decimals)", "absolute",
                             TOL["printed"]))
    lim = solver.flow_limit("cantilever", beta, end=solver.EndBody(phi=1.0))
    rows.append(_row("2. phi = 1, c = 0, angle laws: Euler's cantilever column",
                     f"u_e_cr of flow_limit ({lim.kind}, Omega = {fmt(lim.omega_cr)})", lim.u_e_cr, math.pi / 2,
                     "pi/2", "relative", TOL["euler"], lim.kind == "divergence" and lim.omega_cr == 0))
    law = solver.Law("moment", "slope")
    for mu, j in RIGID:
        a = np.sort(np.abs(_collocation(law, 0.5, 0.0, 0.0, beta, solver.EndBody(mu, j))))
        rows.append(_row(f"3. rigid rotation, mu = {fmt(mu)}, j = {fmt(j)} (moment laws, u_e = 0, c = 0)",
                         f"the larger of collocation's two smallest abs(Omega) (the double root; the next: "
                         f"{fmt(a[2])})", float(a[1]), 0.0, "f = u solves the end rows at Omega = 0", "absolute",
                         TOL["rigid"]))
    pts, tried = _random_points(RANDOM_POINTS[quick], beta)
    found = [(m, g, u, end, cp, *_against_collocation(m, g, u, end, cp, beta)) for m, g, u, end, cp in pts]
    neutral = [solver.waveform_at(m.law, g, u, complex(cp.omega_cr, 0.0), cp.c_cr, beta, end=end)
               for m, g, u, end, cp in pts] + [wf for wf in waveforms if wf is not None]
    worst = max(neutral, key=lambda wf: wf.energy_residual)
    rows.append(_row("4. energy balance at neutral points", f"largest relative residual over {len(neutral)} "
                     f"neutral points (the {len(pts)} below and the best fins)", worst.energy_residual, 0.0,
                     "actuator power = trailing-edge power with m_TE", "absolute", TOL["energy"]))
    d_om = max(f[5] for f in found)
    earlier = sum(f[8] for f in found)
    rel = [(abs(f[6] / f[4].c_cr - 1), f[7] / abs(f[4].c_cr)) for f in found]
    sharp = [d for d, res in rel if res <= TOL["c_cr"]]
    loose = [d / res for d, res in rel if res > TOL["c_cr"]]
    rows.append(_row("5. determinant against collocation", f"largest abs(Omega_col - Omega_cr) / (1 + Omega_cr) "
                     f"over {len(found)} random flutter points", d_om, 0.0, "Chebyshev collocation (n = 48)",
                     "absolute", TOL["omega"]))
    if sharp:
        rows.append(_row("5. determinant against collocation", f"largest relative difference of c_cr over the "
                         f"{len(sharp)} of them where collocation resolves c_cr to {TOL['c_cr']:g} "
                         f"({earlier} points with an earlier collocation crossing)", 1 + max(sharp), 1.0,
                         "collocation's Im(Omega) = 0 (secant in c)", "relative", TOL["c_cr"], earlier == 0))
    if loose:
        rows.append(_row("5. determinant against collocation", f"c_cr at the {len(loose)} others (weakly damped "
                         "branches, where collocation's own error, n = 48 against 64, maps to more than "
                         f"{TOL['c_cr']:g} in c): largest difference over that resolution", max(loose), 0.0,
                         "collocation's Im(Omega) = 0 (secant in c)", "absolute", 1.0))
    rep.csv("fin_collocation_points.csv",
            ["mechanism", "gamma", "u_e", "mu", "j", "phi", "c_cr", "omega_cr", "mode", "c_cr_collocation",
             "c_cr_resolution", "omega_rel_diff", "earlier_collocation_crossing", "energy_residual"],
            [(m.key, g, u, end.mu, end.j, end.phi, cp.c_cr, cp.omega_cr, cp.mode, c_col, res, dw, early,
              wf.energy_residual) for (m, g, u, end, cp, dw, c_col, res, early), wf in zip(found, neutral)])
    return rows, len(pts), tried


# --- the best fins -------------------------------------------------------------------------------

def best_fins(beta: float, quick: bool):
    """(the fin search's Design, {mechanism key: its best candidate}, {key: the study's end's candidate})."""
    mus, phis = FIN_GRID[quick]
    d = solver.fin_search(DESIGN_U_E, beta, "eta_te", mu=mus, phi=phis, chord=FIN_CHORD, top=1000)
    best, free = {}, {}
    for c in d.candidates:   # best first
        best.setdefault(c.mechanism.key, c)
        if c.mu == 0 and c.phi == 0:
            free.setdefault(c.mechanism.key, c)
    return d, best, free


def beyond_the_grid(best: dict, beta: float, quick: bool) -> tuple[float, dict]:
    """(phi, {mechanism key: its best candidate at phi}) one step wider than the grid (phi twice
    the grid's widest, the same mu), for the mechanisms whose best fin is the grid's widest:
    whether eta_te still grows there (the grid's optimum then lies on its edge, not inside it)."""
    edge = min(FIN_GRID[quick][1])
    at_edge = {k: c for k, c in best.items() if c.phi == edge < 0}
    if not at_edge:
        return 2 * edge, {}
    d = solver.fin_search(DESIGN_U_E, beta, "eta_te", mu=tuple(sorted({c.mu for c in at_edge.values()})),
                          phi=(2 * edge,), chord=FIN_CHORD, top=1000)
    wider = {}
    for c in d.candidates:   # best first
        if c.mechanism.key in at_edge and c.mu == at_edge[c.mechanism.key].mu:
            wider.setdefault(c.mechanism.key, c)
    return 2 * edge, wider


def _end_of(c):
    return solver.EndBody(c.mu, c.j, c.phi)


def _mech_name(m) -> str:
    return f"case {m.case} ({m.key})" if m.case else m.key


FLOW_CHECK = np.r_[np.linspace(0.01, 0.9, 10), 0.95]   #: u_e / u_e_cr where collocation must be stable


def _flow_limit_row(bc, end, beta):
    """The flow limit of the bc beam with an end body, and whether Chebyshev collocation at c = 0 agrees: no
    unstable eigenvalue of the considered branches at u_e / u_e_cr in FLOW_CHECK, one at 1.05 u_e_cr (at
    u_e = 0.01 for u_e_cr = 0); unstable: Im(Omega) < -1e-9 (1 + abs(Omega)), as a fin's mass destabilises
    high branches with growth rates of order 1e-4."""
    lim = solver.flow_limit(bc, beta, end=end)
    law = solver.Law("moment" if bc == "pinned" else "angle", "slope")
    nat = solver.natural_frequencies(bc, 12 if bc == "pinned" else 11, end)
    top = 0.5 * (nat[-2] + nat[-1])       # between the last considered branch and the next
    stable = lambda u: _stable_in_scope(_collocation(law, 0.5, float(u), 0.0, beta, end), top, 1e-9)
    agrees = not stable(max(1.05 * lim.u_e_cr, 0.01))
    if lim.u_e_cr > 0:
        agrees &= all(stable(x * lim.u_e_cr) for x in FLOW_CHECK)
    return lim, agrees


def waveforms_figure(best: dict, wfs: dict):
    """The onset waveform of each mechanism's best fin: SNAPSHOTS instants over one cycle and the envelope."""
    keys = [k for k in best if wfs.get(k) is not None]
    ncols = 3
    nrows = -(-len(keys) // ncols)
    fig = style.figure(12.0, 3.3 * nrows + 0.7)
    axes = np.atleast_1d(fig.subplots(nrows, ncols, squeeze=False)).ravel()
    shades = [colormaps[style.FREQUENCY_CMAP](0.85 * k / (SNAPSHOTS - 1)) for k in range(SNAPSHOTS)]
    for ax, k in zip(axes, keys):
        c, wf = best[k], wfs[k]
        snaps = wf.snapshots(SNAPSHOTS)
        env = np.abs(wf.f)
        curves = [(wf.u, snaps[i], r"$\Omega\tau$ = " + ("0", r"$\pi$/4", rf"{i}$\pi$/4")[min(i, 2)], shades[i], "-")
                  for i in range(SNAPSHOTS)]
        curves += [(wf.u, env, r"envelope $\pm|f|$", "black", "--"), (wf.u, -env, None, "black", "--")]
        snap_axes(ax, curves, f"{_mech_name(c.mechanism)}\n{style.SYM['gamma']} = {fmt(c.gamma, 3)}, "
                  rf"fin $\mu$ = {fmt(c.mu)}, $j$ = {fmt(c.j)}, {style.SYM['phi']} = {fmt(c.phi)}" + "\n"
                  f"{style.SYM['Omega_cr']} = {fmt(c.omega_cr, 3)}, {ETA_TE} = {fmt(c.eta_te, 3)}", width=1.3)
        ax.title.set_fontsize(9)
        ax.set_ylabel(r"$\mathrm{Re}\,v$" + style.ND)
    for ax in axes[len(keys):]:
        ax.set_visible(False)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncols=5, frameon=False)
    fig.suptitle(f"Onset waveform of the best fin of each mechanism at {style.SYM['u_e']} = {fmt(DESIGN_U_E)} "
                 f"(largest {ETA_TE} with " + r"$F_\mathrm{te} > 0$), max |f| = 1", x=0.01, ha="left",
                 fontsize=style.RC["axes.titlesize"])
    return fig


def headline(best: dict, free: dict, wider: tuple[float, dict] = (0.0, {})) -> str:
    """The best fins in words: which mechanisms gain by a fin and by how much (computed from the
    search), and where the best is the grid's widest fin, eta_te one step wider (beyond_the_grid)."""
    moved = [(k, c, free.get(k)) for k, c in best.items() if (c.mu, c.j, c.phi) != (0.0, 0.0, 0.0)]
    kept = [k for k, c in best.items() if (c.mu, c.j, c.phi) == (0.0, 0.0, 0.0)]
    name = lambda k: _mech_name(best[k].mechanism)
    parts = []
    if moved:
        parts.append(f"**The best fin differs from the study's end for {len(moved)} of the {len(best)} mechanisms "
                     "with a design point:** " + "; ".join(
                         f"{name(k)}: mu = {fmt(c.mu)}, phi = {fmt(c.phi)}, eta_te = {fmt(c.eta_te, 3)}"
                         + (f" against {fmt(f.eta_te, 3)} with the study's end" if f is not None
                            else " (no design point with the study's end)") + _edge(c, wider) for k, c, f in moved)
                     + ".")
    if kept:
        parts.append(f"The study's end stays the best of the grid for {', '.join(name(k) for k in kept)}.")
    return " ".join(parts)


def _edge(c, wider: tuple[float, dict]) -> str:
    """' (the grid's widest fin; at phi = -6: eta_te = ..., higher: ...)' for a best fin c on the
    grid's edge (wider: beyond_the_grid's), '' for one inside it."""
    phi, found = wider
    w = found.get(c.mechanism.key)
    if w is None:
        return ""
    trend = "higher: a wider fin does better still" if w.eta_te > c.eta_te else "lower"
    return f" (the grid's widest fin; at phi = {fmt(phi)}: eta_te = {fmt(w.eta_te, 3)}, {trend})"


# --- the section ---------------------------------------------------------------------------------

def section_fin(rep: Report, surf: dict, beta: float, quick: bool) -> dict:
    """Section 12: the maps with an end force, the checks, the best fins.  Returns its time
    ({'wall': s, 'cpu': s}), also written at the section's end."""
    t0, c0 = time.perf_counter(), time.process_time()
    rep.heading("12. Beyond the study: a fin at the free end")
    rep.text("The study names as future work a free end that is hydrodynamically active (a fin). "
             "docs/model.md section 8 models it as a short rigid end body with mass mu, rotary inertia j about "
             "u = 1 and an end force of coefficient phi = 1 - m_TE/m_e (0: the study's free end; 1: a streamlined "
             "end without a wake; negative: a fin wider than the beam). Nothing here is compared with the study, "
             "which has no such end; the checks below compare the solver with references computed independently "
             "of its determinant.\n")
    # the maps
    maps = fin_maps(surf, beta)
    rep.text(f"### Critical maps of cases {' and '.join(map(str, MAP_CASES))} with an end force\n\n"
             f"phi = {', '.join(fmt(p) for p in MAP_PHI)} with mu = j = 0, on the grid of section 3's maps "
             "(phi = 0 is section 3's map itself, the others computed by `solver.sweep` with "
             "`solver.EndBody(phi=...)`). At u_e = 0 an end force does nothing, so the frequency bands are the "
             "study's; the flow limit is that of the beam with its end body (`solver.flow_limit`).\n")
    summary = [_map_summary(n, phi, r, beta) for n, by_phi in maps.items() for phi, r in by_phi.items()]
    rep.table("fin_maps_summary.csv",
              ["case", "phi", "points", "flutter", "u_e of the flutter points", "divergence",
               "unstable without feedback", "other",
               "median Omega_cr (flutter)", "median abs c_cr (flutter)", "flow limit u_e_cr (c = 0)",
               "its kind", "its mode"], summary,
              csv_header=["case", "phi", "points", "flutter", "flutter_u_e_range", "divergence",
                          "unstable_without_feedback", "other",
                          "median_omega_cr", "median_abs_c_cr", "flow_limit_u_e_cr", "flow_limit_kind",
                          "flow_limit_mode"])
    notes = "".join(_restabilised(n, phi, r, beta) for n, by_phi in maps.items() for phi, r in by_phi.items())
    if notes:
        rep.text(notes + "\n")
    for n, by_phi in maps.items():
        names = []
        for phi, r in by_phi.items():
            if phi != 0:
                tag = fmt(phi).replace("-", "m").replace(".", "p")
                names.append(rep.csv(f"fin_surface_case{n}_phi{tag}.csv",
                                     ["gamma", "u_e", "c_cr", "omega_cr", "kind", "band", "mode"], _surface_rows(r)))
        rep.figure(lambda n=n, by_phi=by_phi: maps_figure(n, by_phi), f"fin_maps_case{n}",
                   f"Case {n}: Omega_cr (top) and abs(c_cr) (bottom) with an end force phi = "
                   f"{', '.join(fmt(p) for p in MAP_PHI)} side by side (mu = j = 0; white lines: band boundaries)")
        rep.text(f"Data of case {n}: [surface_case{n}.csv](surface_case{n}.csv) (phi = 0), "
                 + ", ".join(f"[{x}]({x})" for x in names) + "\n")
    # the checks
    d, best, free = best_fins(beta, quick)
    wfs = {k: solver.waveform_at(c.mechanism.law, c.gamma, DESIGN_U_E, complex(c.omega_cr, 0.0), c.c_cr, beta,
                                 end=_end_of(c)) for k, c in best.items()}
    rep.text("### The checks of docs/model.md section 8\n\nEach against a reference that does not use the "
             "determinant; 'within' is the difference against the tolerance of the tests (tests/test_fin.py).\n")
    rows, n_points, tried = checks(rep, beta, quick, list(wfs.values()))
    rep.table("fin_checks.csv", ["check", "quantity", "solver", "reference", "reference from", "difference",
                                 "measure", "tolerance", "within"],
              [(r[0], r[1], fmt(r[2], 8), fmt(r[3], 8), *r[4:]) for r in rows],
              csv_header=["check", "quantity", "solver", "reference", "reference_from", "difference", "measure",
                          "tolerance", "within"], csv_rows=rows)
    rep.text(f"Check 5's {n_points} points were drawn at random (seed {SEED}, {tried} draws to find them; their "
             "critical points, collocation's crossing gain and the energy residual of each are in "
             "[fin_collocation_points.csv](fin_collocation_points.csv)). The tip-mass frequencies printed in "
             "docs/model.md are compared in comparison.csv:\n")
    rep.compare_table()
    # the best fins
    mus, phis = FIN_GRID[quick]
    rep.text(f"### The best fin for eta_te at u_e = {fmt(DESIGN_U_E)}, per mechanism\n\n"
             f"`solver.fin_search` over mu = {', '.join(map(fmt, mus))} and phi = {', '.join(map(fmt, phis))} "
             f"(j = mu (c_f/L)^2 / 3 with the chord c_f = {fmt(FIN_CHORD)} L)"
             + (", a part of its default grid in quick mode" if quick else ", its default grid") +
             ": for each fin, the best sensor position of each mechanism with positive trailing-edge thrust "
             "(`solver.design`), then the best fin of each mechanism. eta_te = F_te U / P_te is the trailing-edge "
             "efficiency with m_TE = (1 - phi) m_e; 'study's end' is the same search's candidate for "
             "(mu, phi) = (0, 0).\n")
    table = []
    for m in solver.all_mechanisms():
        c, c0_, wf = best.get(m.key), free.get(m.key), wfs.get(m.key)
        if c is None:
            table.append((_mech_name(m), *(("no fin of the grid",) + ("—",) * 10)))
            continue
        table.append((_mech_name(m), c.mu, c.j, c.phi, c.gamma, c.c_cr, c.omega_cr, c.mode, c.eta_te, wf.thrust_te,
                      c0_.eta_te if c0_ is not None else "none", wf.energy_residual))
    rep.table("fin_best.csv", ["mechanism", "mu", "j", "phi", "gamma", "c_cr", "Omega_cr", "mode", "eta_te",
                               "F_te (max abs f = 1)", "eta_te, study's end", "energy residual"], table,
              csv_header=["mechanism", "mu", "j", "phi", "gamma", "c_cr", "omega_cr", "mode", "eta_te", "thrust_te",
                          "eta_te_free_end", "energy_residual"])
    rep.text(headline(best, free, beyond_the_grid(best, beta, quick)) + " Every candidate of the search (each fin's best point of each mechanism): "
             "[fin_search_candidates.csv](fin_search_candidates.csv).\n")
    rep.csv("fin_search_candidates.csv", ["mechanism", "mu", "j", "phi", "gamma", "c_cr", "omega_cr", "mode",
                                          "eta_te", "refined", "grid"],
            [(c.mechanism.key, c.mu, c.j, c.phi, c.gamma, c.c_cr, c.omega_cr, c.mode, c.eta_te, c.refined, c.grid)
             for c in d.candidates])
    grid = []
    for mu in mus:
        for phi in phis:
            end = solver.EndBody(mu, mu * FIN_CHORD ** 2 / 3, phi)
            n_ok = sum(1 for c in d.candidates if (c.mu, c.phi) == (mu, phi))
            lims = [_flow_limit_row(bc, end, beta) for bc in ("pinned", "cantilever")]
            grid.append((mu, end.j, phi, n_ok, *[v for lim, ok in lims for v in (lim.u_e_cr, lim.kind, lim.mode, ok)]))
    rep.text("Why a fin gives or does not give a design point at this speed: the fins of the grid, how many "
             "mechanisms have a flutter point with F_te > 0 with each, and the flow limits (c = 0) of the "
             "pinned and cantilevered beam with the fin. A flow limit below u_e = "
             f"{fmt(DESIGN_U_E)} leaves the beam unstable without feedback there. 'collocation agrees': Chebyshev "
             "collocation at c = 0 has no unstable eigenvalue of the considered branches at "
             f"{len(FLOW_CHECK)} speeds from {fmt(FLOW_CHECK[0])} to {fmt(FLOW_CHECK[-1])} u_e_cr and one at 1.05 "
             "u_e_cr (at u_e = 0.01 where u_e_cr = 0).\n")
    rep.table("fin_grid.csv", ["mu", "j", "phi", "mechanisms with a design point", "pinned u_e_cr", "kind", "mode",
                               "collocation agrees", "cantilevered u_e_cr", "kind", "mode", "collocation agrees"],
              grid, csv_header=["mu", "j", "phi", "mechanisms", "pinned_u_e_cr", "pinned_kind", "pinned_mode",
                                "pinned_collocation_agrees", "cantilever_u_e_cr", "cantilever_kind",
                                "cantilever_mode", "cantilever_collocation_agrees"])
    massive = [g for g in grid if g[0] > 0]
    if massive and not any(g[3] for g in massive):
        lows = [(g[0], g[2], bc, u, mode) for g in massive
                for bc, u, mode, ok in (("pinned", *g[4:8:2], g[7]), ("cantilevered", *g[8:12:2], g[11]))
                if u < DESIGN_U_E and ok]
        rep.text(f"**No fin with mass (mu > 0) of the grid gives a design point at u_e = {fmt(DESIGN_U_E)}.** "
                 "Flow alone destabilises the beam below that speed (flow limits verified by collocation): "
                 + "; ".join(f"mu = {fmt(m)}, phi = {fmt(p)}, {bc}: u_e_cr = {fmt(u)} (mode {mode})"
                             for m, p, bc, u, mode in lows) + ".\n")
    wrong = [f"mu = {fmt(g[0])}, phi = {fmt(g[2])} ({bc})" for g in grid
             for bc, ok in (("pinned", g[7]), ("cantilevered", g[11])) if not ok]
    if wrong:
        rep.text(f"**Where 'collocation agrees' is no ({'; '.join(wrong)}), the flow limit is not to be trusted**: "
                 "collocation finds an unstable eigenvalue of the considered branches below it (or none above "
                 "it). The design search does not use the flow limit (its points come from `solver.sweep`).\n")
    notes, fin = [], ""
    for part in d.message.split("; ") if d.message else []:
        if part.startswith("mu = "):
            fin, part = part.split(": ", 1)
        if not part.startswith("no flutter point"):    # those are the grid table's count
            notes.append(f"{fin}: {part}")
    if notes:
        rep.text("The search's other notes: " + "; ".join(notes) + ".\n")
    if wfs:
        snaps = np.vstack([wf.snapshots(SNAPSHOTS) for wf in wfs.values()])
        name = rep.csv("fin_best_waveforms.csv", ["u", *[f"{k}_v_{i}pi/4" for k in wfs for i in range(SNAPSHOTS)]],
                       [(float(x), *map(float, snaps[:, p])) for p, x in enumerate(next(iter(wfs.values())).u)])
        rep.figure(lambda: waveforms_figure(best, wfs), "fin_best_waveforms",
                   f"The onset waveform of each mechanism's best fin at u_e = {fmt(DESIGN_U_E)}: {SNAPSHOTS} "
                   "instants over one cycle (pi/4 apart) and the envelope abs(f)", data=name)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    rep.text(f"This section took {wall:.1f} s ({cpu:.1f} s of CPU in this process).\n")
    return {"wall": wall, "cpu": cpu}
