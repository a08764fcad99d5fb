"""Sections 3, 4's data and 10 of the report: the critical surfaces of cases 1-6 (the study's Figs. 3, 4,
6, 7, 8 and 10), read from the shipped atlas or recomputed, and what the maps show beyond the study
(efficiency against PSF, where thrust is positive).
"""
from __future__ import annotations

import dataclasses
import math
import sys

import numpy as np
from matplotlib.colors import BoundaryNorm, ListedColormap
from matplotlib.collections import LineCollection
from matplotlib.patches import Patch
from scipy.stats import spearmanr

import solver

from . import study, style
from .document import Report, fmt, opt

QUICK_STRIDE = 5                                                   # atlas subsampling in --quick
CASE_FIG = {1: 3, 2: 4, 3: 6, 4: 7, 5: 8, 6: 10}   #: the study's figure of each case's surfaces
KIND_ORDER = ("divergence", "unstable_without_feedback", "none", "failed")   #: kinds drawn beside the bands


def _take(n, stride):
    """Every stride-th index, always including both ends of the domain."""
    return np.unique(np.r_[np.arange(0, n, stride), n - 1])


def _subsample(r, stride):
    arrays = {f.name: getattr(r, f.name) for f in dataclasses.fields(r)}
    out = {}
    for k, v in arrays.items():
        if isinstance(v, np.ndarray) and v.ndim == 2:
            out[k] = v[np.ix_(_take(v.shape[0], stride), _take(v.shape[1], stride))]
        elif k in ("gamma", "u_e"):
            out[k] = v[_take(len(v), stride)]
        else:
            out[k] = v
    return dataclasses.replace(r, **out)


def surfaces(args) -> tuple[dict, str]:
    """{case: SweepResult} on each case's reference domain, and where it came from."""
    keys = {n: m.key for n, m in solver.CASES.items()}
    recompute = args.recompute or not math.isclose(args.beta, solver.BETA_REF)
    if not recompute:
        try:
            atlas = solver.load_shipped_atlas(list(keys.values()))
            res = {n: atlas[k] for n, k in keys.items()}
            if args.quick:
                res = {n: _subsample(r, QUICK_STRIDE) for n, r in res.items()}
                return res, f"shipped atlas, every {QUICK_STRIDE}th grid point in gamma and u_e (--quick)"
            return res, "shipped atlas"
        except solver.AtlasError as exc:
            print(f"reproduce: shipped atlas unusable ({exc}); recomputing", file=sys.stderr)
    res = {}
    for n, m in solver.CASES.items():
        gamma, u_e = solver.atlas_grid(m.actuation, m.sensing)
        if args.quick:
            gamma = gamma[_take(len(gamma), 2 * QUICK_STRIDE)]
            u_e = u_e[_take(len(u_e), 2 * QUICK_STRIDE)]
        print(f"reproduce: case {n} ({m.key}), {len(gamma)} x {len(u_e)} points, with the truncation check",
              file=sys.stderr)
        res[n] = solver.run_sweep([m], gamma, u_e, args.beta, workers=args.workers, progress=True,
                                  truncation=True)[m.key]
    return res, "recomputed by this run with the truncation check" + ("; coarse grid, --quick" if args.quick else "")


def _surface_rows(r):
    rows = []
    for i, g in enumerate(r.gamma):
        for j, u in enumerate(r.u_e):
            rows.append((float(g), float(u), opt(r.c_cr[i, j]), opt(r.omega_cr[i, j]), str(r.kind[i, j]),
                         int(r.band[i, j]) or None, str(r.mode[i, j]) or None))
    return rows



def _cell_edges(v):
    """The edges of the cells centred on the grid values v (the outer cells as wide as their neighbour)."""
    v = np.asarray(v, dtype=float)
    if v.size == 1:
        return np.array([v[0] - 0.5, v[0] + 0.5])
    mid = (v[1:] + v[:-1]) / 2
    return np.r_[2 * v[0] - mid[0], mid, 2 * v[-1] - mid[-1]]


def band_boundaries(r):
    """The cell edges between neighbouring flutter cells of two different bands, as line segments in
    (u_e, gamma): the lines demarcating the frequency bands."""
    band = np.where(r.kind == "flutter", r.band, 0)
    ue, ge = _cell_edges(r.u_e), _cell_edges(r.gamma)
    segs = []
    i, j = np.nonzero((band[:, :-1] > 0) & (band[:, 1:] > 0) & (band[:, :-1] != band[:, 1:]))
    segs += [((ue[b + 1], ge[a]), (ue[b + 1], ge[a + 1])) for a, b in zip(i, j)]
    i, j = np.nonzero((band[:-1, :] > 0) & (band[1:, :] > 0) & (band[:-1, :] != band[1:, :]))
    segs += [((ue[b], ge[a + 1]), (ue[b + 1], ge[a + 1])) for a, b in zip(i, j)]
    return segs


def frequency_map(r, natural, n):
    """Omega_cr(gamma, u_e) as discrete frequency bands Pi_j, labelled on the colour bar, with the lines
    demarcating the bands, as in the study; the other kinds in the dashboard's kind colours."""
    fl = r.kind == "flutter"
    nb = len(natural) - (1 if natural[0] == 0 else 0)        # bands Pi_1..Pi_10 (Pi_11: above Omega_10)
    top = int(max(nb, np.max(np.where(fl, r.band, 0)) if fl.any() else 1))
    edges = [0.0, *[float(w) for w in natural if w > 0]]
    kinds = [k for k in KIND_ORDER if np.any(r.kind == k)]
    code = np.where(fl, np.clip(r.band, 1, top), 0).astype(float)
    for k, kind in enumerate(kinds, start=1):
        code[r.kind == kind] = top + k
    bands = ListedColormap([style.band_colour(j) for j in range(1, top + 1)])
    every = ListedColormap([*bands.colors, *(style.KIND_COLOURS[k] for k in kinds)])
    fig = style.figure(7.6, 5.4)
    ax = fig.add_subplot()
    ax.grid(False)
    ax.pcolormesh(r.u_e, r.gamma, np.ma.masked_where(code == 0, code), shading="nearest", cmap=every,
                  norm=BoundaryNorm(np.arange(0.5, top + len(kinds) + 1), every.N), rasterized=True)
    ax.add_collection(LineCollection(band_boundaries(r), colors=style.BAND_LINE, linewidths=1.0))
    sm = fig.colorbar(mappable_of(bands, top), ax=ax, ticks=range(1, top + 1), fraction=0.06, pad=0.02)
    sm.ax.set_yticklabels([f"{style.band_symbol(j)} ({fmt(edges[j - 1], 4)}-{fmt(edges[j], 4)}]" if j < len(edges)
                           else f"{style.band_symbol(j)} (> {fmt(edges[-1], 4)})" for j in range(1, top + 1)])
    sm.ax.tick_params(length=0)
    sm.set_label(f"frequency band of {style.SYM['Omega_cr']}")
    ax.set_title(f"Case {n}: critical frequency band of {style.SYM['Omega_cr']}", loc="left")
    ax.set_xlabel(style.label("u_e"))
    ax.set_ylabel(style.label("gamma"))
    if kinds:
        fig.legend(handles=[Patch(facecolor=style.KIND_COLOURS[k], edgecolor="#888888", label=style.KIND_LABELS[k])
                            for k in kinds], loc="outside lower left", ncols=len(kinds), frameon=False)
    return fig


def mappable_of(cmap, top):
    """A colour-bar source for bands 1..top of cmap (one colour a band)."""
    from matplotlib.cm import ScalarMappable
    return ScalarMappable(norm=BoundaryNorm(np.arange(0.5, top + 1), cmap.N), cmap=cmap)


def log_ticks(lo, hi):
    """Ticks (log10 values) of a logarithmic axis from lo to hi: 1, 2, 5 a decade when it spans few decades."""
    mult = (1, 2, 5) if hi - lo <= 2.5 else (1,)
    zt = [math.log10(m * 10.0 ** e) for e in range(math.floor(lo), math.ceil(hi) + 1) for m in mult]
    return [t for t in zt if lo - 0.05 <= t <= hi + 0.05] or [lo, hi]


def stability_surface(r, n):
    """abs(c_cr)(gamma, u_e) as a 3-D surface in perspective, logarithmic height (mplot3d)."""
    ok = ((r.kind == "flutter") | (r.kind == "divergence")) & (r.c_cr != 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        lz = np.where(ok, np.log10(np.abs(np.where(ok, r.c_cr, 1.0))), np.nan)
    lo_, hi_ = (float(np.nanmin(lz)), float(np.nanmax(lz))) if ok.any() else (-1.0, 1.0)
    zt = log_ticks(lo_, hi_)
    ticktext = [f"{10.0 ** t:.2g}" for t in zt]
    fig = style.figure(7.6, 5.4)
    ax = fig.add_subplot(projection="3d")
    U, G = np.meshgrid(r.u_e, r.gamma)
    surf = ax.plot_surface(U, G, np.ma.masked_invalid(lz), cmap=style.GAIN_CMAP, vmin=lo_, vmax=hi_, rstride=1,
                           cstride=1, linewidth=0, antialiased=False, shade=False, rasterized=True)
    ax.view_init(elev=26, azim=131)
    ax.set_box_aspect((1.3, 1.0, 0.7), zoom=1.05)
    ax.set_zticks(zt, ticktext)
    ax.set_xlabel(style.label("u_e", unit=""))
    ax.set_ylabel(style.label("gamma", unit=""))
    ax.set_zlabel(style.SYM["abs_c_cr"] + " (log scale)")
    ax.set_title(f"Case {n}: critical stability surface {style.SYM['abs_c_cr']} (non-dimensional)", loc="left")
    cb = fig.colorbar(surf, ax=ax, shrink=0.6, pad=0.08, ticks=zt)
    cb.ax.set_yticklabels(ticktext)
    cb.set_label(style.SYM["abs_c_cr"] + style.ND)
    return fig


def section_surfaces(rep: Report, surf: dict, source: str, natural: dict, beta: float):
    rep.heading("3. Critical surfaces of cases 1-6")
    rep.text(f"Source of the maps: **{source}**. Band boundaries are the natural "
             "frequencies of the law's c = 0 beam (section 1).\n")
    summary = []
    for n, r in surf.items():
        m = solver.CASES[n]
        fl = r.kind == "flutter"
        dv = r.kind == "divergence"
        om = np.where(fl, r.omega_cr, np.nan)
        ac = np.where(fl | dv, np.abs(r.c_cr), np.nan)
        summary.append((n, m.key, f"{fmt(r.gamma[0])}-{fmt(r.gamma[-1])}", f"{fmt(r.u_e[0])}-{fmt(r.u_e[-1])}",
                        r.kind.size, int(fl.sum()), int(dv.sum()), int((r.kind == "unstable_without_feedback").sum()),
                        int(r.kind.size - fl.sum() - dv.sum() - (r.kind == "unstable_without_feedback").sum()),
                        float(np.nanmax(om)) if fl.any() else None, float(np.nanmax(ac)) if (fl | dv).any() else None,
                        r.branches))
    rep.table("surfaces_summary.csv",
              ["case", "mechanism", "gamma", "u_e", "points", "flutter", "divergence", "unstable without feedback",
               "other", "max Omega_cr", "max abs c_cr", "branches"], summary,
              csv_header=["case", "mechanism", "gamma_range", "u_e_range", "points", "flutter", "divergence",
                          "unstable_without_feedback", "other", "max_omega_cr", "max_abs_c_cr", "branches"])
    for n, r in surf.items():
        m = solver.CASES[n]
        name = rep.csv(f"surface_case{n}.csv", ["gamma", "u_e", "c_cr", "omega_cr", "kind", "band", "mode"],
                       _surface_rows(r))
        nat = natural[m.law.bc]
        rep.figure(lambda r=r, nat=nat, n=n: frequency_map(r, nat, n), f"frequency_surface_case{n}",
                   f"Fig. {CASE_FIG[n]}(a), case {n} ({m.key}): critical frequency map, coloured by frequency band "
                   "\u03a0_j (flutter points; white lines: band boundaries; the other kinds in the colours of the "
                   "legend)", data=name)
        rep.figure(lambda r=r, n=n: stability_surface(r, n), f"stability_surface_case{n}",
                   f"Fig. {CASE_FIG[n]}(b), case {n}: critical stability surface abs(c_cr) in perspective "
                   "(logarithmic height; flutter and divergence points)", data=name)
    compare_signs(rep, beta)
    for n, printed in study.FLOW_DROP.items():
        r = surf[n]
        gone = np.all(r.kind == "unstable_without_feedback", axis=0)
        step = float(np.min(np.diff(r.u_e)))
        rep.compare(f"Sec. 5.{n}, case {n}", "u_e from which c_cr = 0 over all gamma (read from the map)", printed,
                    float(r.u_e[np.argmax(gone)]) if gone.any() else "not reached",
                    f"read from the map's grid (u_e step {fmt(step)}), which places the flow limit "
                    f"({fmt(solver.flow_limit(solver.CASES[n].law.bc, beta).u_e_cr)}, section 2) only to within "
                    "one step; the study's value is itself approximate.")
    rep.compare_table()


# points where the study prints a value of cases 4-6: (gamma, u_e, where)
SIGN_CHECK = {4: (0.92, 6.9, "Table 5"), 5: (*study.FIG9_POINT, "Fig. 9(b)"), 6: (0.30, 3.2, "Table 4, Point 1")}


def compare_signs(rep: Report, beta: float):
    """Table 1's signs, and the contradicting sentences of Sec. 5.4-5.6 checked at a printed point."""
    for n, printed in study.TABLE1_SIGN.items():
        rep.compare("Table 1", f"sign of c, case {n}", printed, solver.CASES[n].sign)
    for n, (where, printed) in study.TEXT_SIGN.items():
        m = solver.CASES[n]
        gamma, u_e, point = SIGN_CHECK[n]
        cp = solver.critical(m, gamma, u_e, beta)
        alt = solver.critical(solver.mechanism(actuation=m.actuation, sensing=m.sensing, sign=printed), gamma, u_e,
                              beta)
        rep.compare(f"{where}, text", f"sign of c, case {n}", printed, m.sign,
                    f"the text contradicts Table 1 and its own section title; at the point of {point} (gamma = "
                    f"{fmt(gamma)}, u_e = {fmt(u_e)}) Table 1's sign gives c_cr = {fmt(cp.c_cr)}, Omega_cr = "
                    f"{fmt(cp.omega_cr)} ({cp.kind}), as printed there, while the text's sign gives "
                    f"{alt.kind} with c_cr = {fmt(alt.c_cr)}, Omega_cr = {fmt(alt.omega_cr)}: the study computed "
                    "with Table 1's sign.")



def _pearson(x, y):
    return float(np.corrcoef(x, y)[0, 1]) if x.size > 2 and x.std() > 0 and y.std() > 0 else None


def section_beyond(rep: Report, surf: dict):
    rep.text("## 10. Beyond the study: efficiency against PSF, and where thrust is positive\n")
    rows, scatter = [], {}
    for n, r in surf.items():
        ok = (r.kind == "flutter") & np.isfinite(r.eta) & np.isfinite(r.psf)
        eta, psf = r.eta[ok].astype(float), r.psf[ok].astype(float)
        corr = _pearson(psf, eta)
        pos = r.positive_thrust & (r.kind == "flutter")
        phys = (eta > 0) & (eta <= 1)
        corr_phys = _pearson(psf[phys], eta[phys])
        rho = float(spearmanr(psf, eta)[0]) if eta.size > 2 else None
        rows.append((n, solver.CASES[n].key, int(ok.sum()), corr, rho, int(phys.sum()), corr_phys, int(pos.sum()),
                     float(pos.sum() / max(int((r.kind == "flutter").sum()), 1))))
        gi, ui = np.nonzero(ok)
        rep.csv(f"eta_psf_case{n}.csv", ["gamma", "u_e", "psf", "eta", "positive_thrust"],
                [(float(r.gamma[i]), float(r.u_e[j]), float(r.psf[i, j]), float(r.eta[i, j]),
                  bool(r.positive_thrust[i, j])) for i, j in zip(gi, ui)])
        scatter[n] = (psf, eta, corr, corr_phys)
    rep.text("Pearson r over all flutter points is dominated by outliers where the power P is near 0 "
             "(|eta| large); Spearman's rank correlation and Pearson r over the points with 0 < eta <= 1 "
             "are given beside it.\n")
    rep.table("eta_psf_correlation.csv", ["case", "mechanism", "flutter points with eta", "Pearson r(PSF, eta)",
                                          "Spearman rho", "points with 0 < eta <= 1", "Pearson r there",
                                          "points with positive thrust", "fraction of flutter points"], rows,
              csv_header=["case", "mechanism", "points", "pearson_r", "spearman_rho", "physical_points",
                          "pearson_r_physical", "positive_thrust_points", "positive_fraction"])
    rep.figure(lambda: eta_psf_figure(scatter), "eta_vs_psf", "eta against PSF with the correlation coefficient, "
               "per case")
    rep.text("Data per case (flutter points: gamma, u_e, PSF, eta, positive thrust): "
             + ", ".join(f"[eta_psf_case{n}.csv](eta_psf_case{n}.csv)" for n in surf) + "\n")
    rep.figure(lambda: thrust_figure(surf), "positive_thrust", "Map of positive thrust per case")
    return {r[0]: r for r in rows}


ETA_SHOWN = (-0.5, 1.5)   #: the range of eta drawn on the eta-PSF scatter plots


def _panels(title):
    """A 2 x 3 figure of one panel per case, with shared axes."""
    fig = style.figure(11.0, 6.6)
    axes = fig.subplots(2, 3, sharex=True, sharey=True).ravel()
    fig.suptitle(title, x=0.01, ha="left", fontsize=style.RC["axes.titlesize"])
    return fig, axes


def eta_psf_figure(scatter):
    """eta against PSF per case (flutter points), with Pearson r over all points and over 0 < eta <= 1."""
    fig, axes = _panels(f"{style.SYM['eta']} against PSF over each case's domain (flutter points; "
                        f"{style.SYM['eta']} shown in [{ETA_SHOWN[0]:g}, {ETA_SHOWN[1]:g}])")
    for k, (ax, (n, (psf, eta, corr, corr_phys))) in enumerate(zip(axes, scatter.items())):
        ax.scatter(psf, eta, s=4, color=style.BRANCH_COLOURS[k], linewidths=0, rasterized=True)
        ax.set_ylim(*ETA_SHOWN)
        ax.set_title(f"case {n}: r = {fmt(corr, 2)}; 0 < {style.SYM['eta']} \u2264 1: r = {fmt(corr_phys, 2)}",
                     fontsize=10)
    for ax in axes[3:]:
        ax.set_xlabel(style.label("PSF"))
    for ax in axes[::3]:
        ax.set_ylabel(style.label("eta"))
    return fig


def thrust_figure(surf):
    """Where the thrust is positive among the flutter points of each case's map."""
    fig, axes = _panels("Positive thrust among flutter points")
    cmap = ListedColormap([style.THRUST_COLOURS["not positive"], style.THRUST_COLOURS["positive"]])
    for ax, (n, r) in zip(axes, surf.items()):
        ax.grid(False)
        z = np.where(r.kind == "flutter", r.positive_thrust.astype(float), np.nan)
        ax.pcolormesh(r.u_e, r.gamma, np.ma.masked_invalid(z), shading="nearest", cmap=cmap, vmin=0, vmax=1,
                      rasterized=True)
        ax.set_title(f"case {n}", fontsize=10)
    for ax in axes[3:]:
        ax.set_xlabel(style.label("u_e"))
    for ax in axes[::3]:
        ax.set_ylabel(style.label("gamma"))
    fig.legend(handles=[Patch(facecolor=style.THRUST_COLOURS["positive"], label="flutter, thrust F > 0"),
                        Patch(facecolor=style.THRUST_COLOURS["not positive"], label="flutter, F \u2264 0"),
                        Patch(facecolor="white", edgecolor="#888888", label="no flutter")],
               loc="outside lower center", ncols=3, frameon=False)
    return fig
