"""Reproduce the study: every table as CSV and Markdown, every figure as PNG (and SVG), one REPORT.md.

`main(argv)` is the entry point of `python -m solver reproduce --out DIR [--quick] [--recompute]
[--beta B] [--workers N]`; it returns an exit code (0 done, 2 bad input). Every number written
to REPORT.md is computed during the run. Static export uses Plotly's kaleido, which drives a
Chromium found on the system; if it cannot start, the data files and REPORT.md are still
written and the command says so on stderr (and in REPORT.md).
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import math
import re
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr

import solver

CASE6_POINTS = ((3.2, 0.30), (3.2, 0.90), (12.4, 0.30))          # (u_e, gamma)
UE69_POINTS = ((1, 0.30), (2, 0.11), (4, 0.92))                   # (case, gamma) at u_e = 6.9
UE69 = 6.9
PHASE_POINT = (6, 3.4, 0.90)                                       # case, u_e, gamma
FEEDBACK_ARGANDS = ((2, 0.2, 8.87), (2, 0.2, 8.93), (2, 0.69, 10.6), (2, 0.70, 10.6),
                    (3, 0.85, 5.0), (5, 0.85, 5.0))                 # case, gamma, u_e
FLOW_UE_MAX = {"pinned": 15.0, "cantilever": 20.0}
FLOW_BRANCHES_SHOWN = {"pinned": 3, "cantilever": 4}               # loci of branches <= this
QUICK_STRIDE = 5                                                   # atlas subsampling in --quick
ANIMATION_FRAMES = 16
EXPORT_FAILED = "static export (PNG/SVG) unavailable"


# --- formatting ---------------------------------------------------------------

def fmt(x, sig: int = 4) -> str:
    """A number for REPORT.md: `sig` significant digits; '—' for a value that does not exist."""
    if x is None:
        return "—"
    if isinstance(x, (bool, np.bool_)):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, str):
        return x
    x = float(x)
    if not math.isfinite(x):
        return "—"
    if x == 0:
        return "0"
    return f"{x:.{sig}g}"


def _cell(x):
    """A CSV cell: full precision, empty for a value that does not exist."""
    if x is None:
        return ""
    if isinstance(x, (bool, np.bool_)):
        return "1" if x else "0"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        return repr(float(x)) if math.isfinite(x) else ""
    return str(x)


def md_table(header, rows) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(fmt(v) for v in r) + " |")
    return "\n".join(lines)


def mode_name(cp) -> str:
    """The instability named: single mode k, coupled mode k1-k2, divergence, ..."""
    if cp.kind == "flutter":
        return f"coupled mode {cp.mode}" if "-" in str(cp.mode) else f"single mode {cp.mode}"
    if cp.kind == "divergence":
        return f"divergence (mode {cp.mode})" if cp.mode else "divergence"
    return cp.kind.replace("_", " ")


def _opt(x):
    return None if x is None or not math.isfinite(float(x)) else float(x)


# --- the report being built --------------------------------------------------

class Report:
    def __init__(self, out: Path):
        self.out = out
        self.md: list[str] = []
        self.figures: list[tuple] = []   # (fig, stem, svg)
        self.files: list[str] = []       # every file name written or to be written

    def text(self, s: str):
        self.md.append(s)

    def csv(self, name: str, header, rows) -> str:
        with open(self.out / name, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for r in rows:
                w.writerow([_cell(v) for v in r])
        self.files.append(name)
        return name

    def table(self, name: str, header, rows, csv_header=None, csv_rows=None):
        """A table in REPORT.md and the same (full precision) in CSV."""
        rows = list(rows)
        self.csv(name, csv_header or header, rows if csv_rows is None else csv_rows)
        self.text(md_table(header, rows) + f"\n\nData: [{name}]({name})\n")

    def figure(self, fig, stem: str, caption: str, svg: bool = False, data: str | None = None,
               width: int = 800, height: int = 560):
        fig.update_layout(width=width, height=height, template="plotly_white")
        self.figures.append((fig, stem, svg))
        links = f"[PNG]({stem}.png)" + (f", [SVG]({stem}.svg)" if svg else "")
        if data:
            links += f", data [{data}]({data})"
        self.text(f"![{caption}]({stem}.png)\n\n*{caption}* ({links})\n")

    def write(self, name="REPORT.md"):
        (self.out / name).write_text("\n".join(self.md) + "\n")


# --- static export -----------------------------------------------------------

def export_images(figs, paths) -> str | None:
    """Write every figure with kaleido in one browser session; the reason if it cannot."""
    try:
        import kaleido  # noqa: F401  (kaleido >= 1 finds the system Chromium itself)
        import plotly.io as pio
        pio.write_images(list(figs), [str(p) for p in paths])
    except Exception as exc:  # kaleido missing, Chromium missing or not starting, ...
        msg = " ".join(str(exc).split())[:400]
        return f"{type(exc).__name__}: {msg}"
    missing = [Path(p).name for p in paths if not Path(p).is_file() or Path(p).stat().st_size == 0]
    return f"files not written: {', '.join(missing[:5])}" if missing else None


# --- sections ----------------------------------------------------------------

def _go():
    import plotly.graph_objects as go
    return go


def section_natural(rep: Report):
    go = _go()
    pinned = solver.natural_frequencies("pinned", 11)
    cant = solver.natural_frequencies("cantilever", 10)
    rep.text("## 1. Natural frequencies (u_e = 0, c = 0)\n")
    rows = [(n, float(pinned[n]), float(cant[n - 1]) if n >= 1 else None) for n in range(11)]
    rep.table("natural_frequencies.csv", ["n", "pinned-free omega_n", "cantilever omega_n"], rows,
              csv_header=["n", "omega_pinned", "omega_cantilever"])
    fig = go.Figure([
        go.Scatter(x=list(range(11)), y=pinned, mode="markers+lines", name="pinned-free (omega_0..omega_10)"),
        go.Scatter(x=list(range(1, 11)), y=cant, mode="markers+lines", name="cantilever (omega_1..omega_10)")])
    fig.update_layout(title="Natural frequencies", xaxis_title="n", yaxis_title="omega_n")
    rep.figure(fig, "natural_frequencies", "Natural frequencies of the pinned-free and cantilevered beam",
               svg=True, data="natural_frequencies.csv")
    return {"pinned": pinned, "cantilever": cant}


def _branch_max(mode: str) -> int:
    try:
        return max(int(p) for p in str(mode).split("-"))
    except ValueError:
        return 10 ** 6


def _argand_figure(loci, title, param, marks=()):
    go = _go()
    fig = go.Figure()
    colors = {}
    palette = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
               "#7f7f7f", "#bcbd22", "#17becf"]
    for lo in loci:
        w = np.asarray(lo.omega, dtype=complex)
        if w.size == 0:
            continue
        col = colors.setdefault(lo.mode, palette[len(colors) % len(palette)])
        first = sum(1 for t in fig.data if t.legendgroup == lo.mode) == 0
        fig.add_trace(go.Scatter(x=w.real, y=w.imag, mode="lines", line=dict(color=col),
                                 legendgroup=lo.mode, name=f"branch {lo.mode}", showlegend=first,
                                 hovertext=[f"{param} = {v:.4g}" for v in lo.values]))
        if len(lo.values) and abs(float(lo.values[0])) < 1e-12:   # where the branch starts (u_e or c = 0)
            fig.add_trace(go.Scatter(x=[w.real[0]], y=[w.imag[0]], mode="markers", legendgroup=lo.mode,
                                     marker=dict(color=col, size=6, symbol="circle-open"), showlegend=False))
    for x, y, text in marks:
        fig.add_trace(go.Scatter(x=[x], y=[y], mode="markers", marker=dict(color="black", size=11, symbol="x"),
                                 name="critical point", showlegend=False))
        fig.add_annotation(x=x, y=y, text=text, showarrow=True, arrowhead=2, ax=40, ay=-50,
                           bgcolor="rgba(255,255,255,0.85)")
    fig.add_hline(y=0, line=dict(color="gray", width=1))
    fig.update_layout(title=title, xaxis_title="Re omega", yaxis_title="Im omega  (Im < 0 grows)")
    return fig


def _loci_rows(loci):
    rows = []
    for k, lo in enumerate(loci):
        for v, w in zip(lo.values, np.asarray(lo.omega, dtype=complex)):
            rows.append((k, lo.mode, float(v), float(w.real), float(w.imag)))
    return rows


def section_flow(rep: Report, beta: float):
    rep.text("## 2. Flow limits at c = 0 and Argand diagrams in u_e\n")
    limits = {bc: solver.flow_limit(bc, beta) for bc in ("pinned", "cantilever")}
    rows = [(bc, beta, fl.u_e_cr, fl.omega_cr, fl.mode) for bc, fl in limits.items()]
    rep.table("flow_limits.csv", ["beam", "beta", "u_e_cr", "omega_cr", "mode"], rows)
    for bc in ("pinned", "cantilever"):
        loci, _ = solver.flow_loci(bc, FLOW_UE_MAX[bc], beta)
        shown = [lo for lo in loci if _branch_max(lo.mode) <= FLOW_BRANCHES_SHOWN[bc]]
        name = f"argand_flow_{bc}.csv"
        rep.csv(name, ["segment", "mode", "u_e", "omega_re", "omega_im"], _loci_rows(loci))
        fl = limits[bc]
        fig = _argand_figure(shown, f"{bc} beam, c = 0, u_e from 0 to {fmt(FLOW_UE_MAX[bc])}", "u_e",
                             marks=[(fl.omega_cr, 0.0, f"u_e = {fmt(fl.u_e_cr)}<br>omega = {fmt(fl.omega_cr)}"
                                     f"<br>mode {fl.mode}")])
        rep.figure(fig, f"argand_flow_{bc}",
                   f"Argand diagram of the {bc} beam, branches up to {FLOW_BRANCHES_SHOWN[bc]}, "
                   f"u_e from 0 to {fmt(FLOW_UE_MAX[bc])}", svg=True, data=name)
    return limits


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
        res[n] = solver.run_sweep([m], gamma, u_e, args.beta, workers=args.workers)[m.key]
    return res, "recomputed by this run" + (" (coarse grid, --quick)" if args.quick else "")


def _surface_rows(r):
    rows = []
    for i, g in enumerate(r.gamma):
        for j, u in enumerate(r.u_e):
            rows.append((float(g), float(u), _opt(r.c_cr[i, j]), _opt(r.omega_cr[i, j]), str(r.kind[i, j]),
                         int(r.band[i, j]) or None, str(r.mode[i, j]) or None))
    return rows


def section_surfaces(rep: Report, surf: dict, source: str, natural: dict):
    go = _go()
    rep.text(f"## 3. Critical surfaces of cases 1-6\n\nSource: {source}. Band boundaries are the natural "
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
        fl = r.kind == "flutter"
        om = np.where(fl, r.omega_cr, np.nan)
        nat = natural[m.law.bc]
        fig = go.Figure(go.Heatmap(x=r.u_e, y=r.gamma, z=om, colorscale="Viridis",
                                   colorbar=dict(title="Omega_cr")))
        if fl.any():
            lo, hi = np.nanmin(om), np.nanmax(om)
            for k, w in enumerate(nat):
                if lo < w < hi:
                    fig.add_trace(go.Contour(x=r.u_e, y=r.gamma, z=om, showscale=False, hoverinfo="skip",
                                             contours=dict(start=w, end=w, size=1, coloring="lines",
                                                           showlabels=True),
                                             colorscale=[[0, "white"], [1, "white"]],
                                             line=dict(width=1.5), name=f"Omega_{k}"))
        fig.update_layout(title=f"Case {n} ({m.key}): critical frequency Omega_cr (flutter only), "
                                f"band boundaries Omega_j", xaxis_title="u_e", yaxis_title="gamma")
        rep.figure(fig, f"frequency_surface_case{n}", f"Case {n}: critical frequency surface with band boundaries",
                   data=name)
        ac = np.where(fl | (r.kind == "divergence"), np.abs(r.c_cr), np.nan)
        z = np.log10(np.where(ac > 0, ac, np.nan))
        fig = go.Figure(go.Heatmap(x=r.u_e, y=r.gamma, z=z, colorscale="Plasma",
                                   colorbar=dict(title="log10 |c_cr|")))
        fig.update_layout(title=f"Case {n} ({m.key}): critical stability surface log10 |c_cr|",
                          xaxis_title="u_e", yaxis_title="gamma")
        rep.figure(fig, f"stability_surface_case{n}", f"Case {n}: critical stability surface |c_cr|", data=name)


def section_orders(rep: Report, surf: dict):
    go = _go()
    rep.text("## 4. Order of magnitude of |c_cr| per law (median over the domain)\n\n"
             "Median of |c_cr| over the points of the reference case of each law where it flutters or "
             "diverges with c_cr != 0; order = 10^round(log10(median)).\n")
    acts, sens = solver.ACTUATIONS, solver.SENSINGS
    med = {}
    rows_csv = []
    for n, r in surf.items():
        m = solver.CASES[n]
        ac = np.abs(r.c_cr[((r.kind == "flutter") | (r.kind == "divergence")) & (r.c_cr != 0)])
        ac = ac[np.isfinite(ac)]
        md = float(np.median(ac)) if ac.size else None
        order = 10.0 ** round(math.log10(md)) if md else None
        med[(m.actuation, m.sensing)] = (md, order)
        rows_csv.append((m.actuation, m.sensing, n, int(ac.size), md, order))
    def order(x):
        return "—" if x is None else f"{x:g}"
    rows = [(a, *(f"{order(med[(a, s)][1])} (median {fmt(med[(a, s)][0], 3)})" for s in sens)) for a in acts]
    rep.table("orders_of_magnitude.csv", ["actuation \\ sensing", *sens], rows,
              csv_header=["actuation", "sensing", "case", "points", "median_abs_c_cr", "order"], csv_rows=rows_csv)
    z = [[math.log10(med[(a, s)][0]) if med[(a, s)][0] else None for s in sens] for a in acts]
    text = [[fmt(med[(a, s)][0], 3) for s in sens] for a in acts]
    fig = go.Figure(go.Heatmap(x=list(sens), y=list(acts), z=z, text=text, texttemplate="%{text}",
                               colorscale="Blues", colorbar=dict(title="log10 median |c_cr|")))
    fig.update_layout(title="Median |c_cr| per law", xaxis_title="sensing", yaxis_title="actuation")
    rep.figure(fig, "orders_of_magnitude", "Median |c_cr| per law", data="orders_of_magnitude.csv",
               height=420)
    return med


def section_feedback_argands(rep: Report, beta: float):
    rep.text("## 5. Argand diagrams with feedback (c from 0 past c_cr)\n")
    rows, figs = [], []
    for n, gamma, u_e in FEEDBACK_ARGANDS:
        m = solver.CASES[n]
        cp = solver.critical(m, gamma, u_e, beta)
        loci, _ = solver.gain_loci(m, gamma, u_e, beta=beta)
        rows.append((n, gamma, u_e, cp.c_cr, cp.omega_cr, cp.kind, cp.band, mode_name(cp), cp.branches))
        stem = f"argand_gain_case{n}_gamma{gamma:g}_ue{u_e:g}".replace(".", "p")
        name = rep.csv(stem + ".csv", ["segment", "mode", "c", "omega_re", "omega_im"], _loci_rows(loci))
        marks = []
        if cp.c_cr is not None and cp.omega_cr is not None:
            marks = [(cp.omega_cr, 0.0, f"c_cr = {fmt(cp.c_cr)}<br>Omega_cr = {fmt(cp.omega_cr)}<br>{mode_name(cp)}")]
        fig = _argand_figure(loci, f"Case {n} ({m.key}), gamma = {fmt(gamma)}, u_e = {fmt(u_e)}: "
                                   f"{mode_name(cp)}", "c", marks)
        figs.append((fig, stem, n, gamma, u_e, name))
    rep.table("argand_gain_critical.csv", ["case", "gamma", "u_e", "c_cr", "Omega_cr", "kind", "band",
                                           "instability", "branches"], rows,
              csv_header=["case", "gamma", "u_e", "c_cr", "omega_cr", "kind", "band", "instability", "branches"])
    for fig, stem, n, gamma, u_e, name in figs:
        rep.figure(fig, stem, f"Case {n}, gamma = {fmt(gamma)}, u_e = {fmt(u_e)}", svg=True, data=name)


def _waveforms(beta):
    pts = [(6, u, g) for u, g in CASE6_POINTS] + [(n, UE69, g) for n, g in UE69_POINTS]
    return [(n, u, g, *solver.waveform(solver.CASES[n], g, u, beta)) for n, u, g in pts]


def section_propulsion(rep: Report, wfs):
    go = _go()
    rep.text("## 6. Propulsion at the operating points\n\nA '—' marks a value that does not exist "
             "(eta_star without positive thrust, or no flutter at the point).\n")
    rows = []
    for n, u, g, cp, wf in wfs:
        if wf is None:
            rows.append((n, u, g, cp.c_cr, cp.omega_cr, None, None, None, None, None, cp.kind))
        else:
            rows.append((n, u, g, cp.c_cr, cp.omega_cr, wf.eta, wf.k_bar, wf.psf, wf.wave_speed, wf.eta_star,
                         mode_name(cp)))
    rep.table("propulsion.csv", ["case", "u_e", "gamma", "c_cr", "Omega_cr", "eta", "k_bar", "PSF", "wave speed",
                                 "eta_star", "instability"], rows,
              csv_header=["case", "u_e", "gamma", "c_cr", "omega_cr", "eta", "k_bar", "psf", "wave_speed",
                          "eta_star", "instability"])
    labels = [f"case {r[0]}<br>u_e={fmt(r[1])}, gamma={fmt(r[2])}" for r in rows]
    fig = go.Figure([go.Bar(x=labels, y=[r[5] for r in rows], name="eta"),
                     go.Bar(x=labels, y=[r[7] for r in rows], name="PSF"),
                     go.Bar(x=labels, y=[r[9] for r in rows], name="eta_star")])
    fig.update_layout(barmode="group", title="Propulsion metrics at the operating points")
    rep.figure(fig, "propulsion", "Efficiency eta, PSF and eta_star at the operating points", svg=True,
               data="propulsion.csv", width=1000)


def section_phase(rep: Report, beta):
    from plotly.subplots import make_subplots
    go = _go()
    n, u_e, gamma = PHASE_POINT
    cp, wf = solver.waveform(solver.CASES[n], gamma, u_e, beta)
    rep.text(f"## 7. Phase of the onset waveform, case {n} at u_e = {fmt(u_e)}, gamma = {fmt(gamma)}\n")
    if wf is None:
        rep.text(f"No flutter at this point ({cp.kind}); no phase plot.\n")
        rep.csv("phase_fit.csv", ["quantity", "value"], [("kind", cp.kind)])
        return
    slope, icpt = np.polyfit(wf.u, wf.phase, 1)
    fit = slope * wf.u + icpt
    ss = float(np.sum((wf.phase - wf.phase.mean()) ** 2))
    r2 = 1 - float(np.sum((wf.phase - fit) ** 2)) / ss if ss > 0 else 1.0
    rep.table("phase_fit.csv", ["quantity", "value"],
              [("c_cr", cp.c_cr), ("Omega_cr", cp.omega_cr), ("fit slope dphi/du", float(slope)),
               ("fit intercept phi(0)", float(icpt)), ("fit R^2", r2), ("k_bar", wf.k_bar), ("PSF", wf.psf),
               ("min dphi/du", float(np.min(wf.dphase))), ("max dphi/du", float(np.max(wf.dphase)))])
    rep.csv("phase.csv", ["u", "phi", "phi_fit", "dphi_du"],
            [(float(a), float(b), float(c), float(d)) for a, b, c, d in zip(wf.u, wf.phase, fit, wf.dphase)])
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, subplot_titles=("phi(u) and straight-line fit", "dphi/du"))
    fig.add_trace(go.Scatter(x=wf.u, y=wf.phase, name="phi(u)"), 1, 1)
    fig.add_trace(go.Scatter(x=wf.u, y=fit, name=f"fit: {fmt(slope)} u + {fmt(icpt)}", line=dict(dash="dash")), 1, 1)
    fig.add_trace(go.Scatter(x=wf.u, y=wf.dphase, name="dphi/du = Im(f'/f)"), 2, 1)
    fig.update_xaxes(title_text="u", row=2, col=1)
    fig.update_layout(title=f"Case {n}, u_e = {fmt(u_e)}, gamma = {fmt(gamma)}: Omega_cr = {fmt(cp.omega_cr)}, "
                            f"c_cr = {fmt(cp.c_cr)}")
    rep.figure(fig, "phase", "Phase phi(u), its straight-line fit and dphi/du", svg=True, data="phase.csv",
               height=700)


def _snap_figure(curves, title):
    go = _go()
    fig = go.Figure()
    for x, y, name, color, dash in curves:
        fig.add_trace(go.Scatter(x=x, y=y, name=name, line=dict(color=color, dash=dash)))
    fig.update_layout(title=title, xaxis_title="u", yaxis_title="Re v(u, tau)", yaxis_range=[-1.05, 1.05])
    return fig


def section_waveforms(rep: Report, wfs):
    rep.text("## 8. Waveforms over one cycle at pi/4 intervals\n")
    colors = ["#1f77b4", "#ff7f0e", "#2ca02c"]
    steps = [f"{k}pi/4" for k in range(8)]
    case6 = [w for w in wfs if w[0] == 6]
    ue69 = [w for w in wfs if w[0] != 6]
    for n, u, g, cp, wf in case6:
        stem = f"waveform_case6_ue{u:g}_gamma{g:g}".replace(".", "p")
        if wf is None:
            rep.text(f"Case 6 at u_e = {fmt(u)}, gamma = {fmt(g)}: no flutter ({cp.kind}).\n")
            rep.csv(stem + ".csv", ["u"], [])
            continue
        snaps = wf.snapshots(8)
        rep.csv(stem + ".csv", ["u", *[f"v_{s}" for s in steps]],
                [(float(x), *map(float, snaps[:, i])) for i, x in enumerate(wf.u)])
        shade = [f"rgba(31,119,180,{0.25 + 0.75 * k / 7:.2f})" for k in range(8)]
        fig = _snap_figure([(wf.u, snaps[k], f"Omega tau = {steps[k]}", shade[k], "solid") for k in range(8)],
                           f"Case 6, u_e = {fmt(u)}, gamma = {fmt(g)}: Omega_cr = {fmt(cp.omega_cr)}")
        rep.figure(fig, stem, f"Case 6 waveform at u_e = {fmt(u)}, gamma = {fmt(g)}", svg=True, data=stem + ".csv")
    curves, rows = [], None
    header = ["u"]
    cols = []
    for (n, u, g, cp, wf), col in zip(ue69, colors):
        if wf is None:
            continue
        snaps = wf.snapshots(8)
        header += [f"case{n}_v_{s}" for s in steps]
        cols.append(snaps)
        for k in range(8):
            curves.append((wf.u, snaps[k], f"case {n}, gamma = {fmt(g)}" if k == 0 else None, col,
                           "solid" if k % 2 == 0 else "dot"))
        rows = wf.u
    if rows is not None:
        allc = np.vstack(cols)
        rep.csv("waveforms_ue6p9.csv", header, [(float(x), *map(float, allc[:, i])) for i, x in enumerate(rows)])
        fig = _snap_figure(curves, f"u_e = {fmt(UE69)}: cases " + ", ".join(str(w[0]) for w in ue69) + " overlaid")
        for t in fig.data:
            t.showlegend = t.name is not None
        rep.figure(fig, "waveforms_ue6p9", f"Waveforms at u_e = {fmt(UE69)} overlaid", svg=True,
                   data="waveforms_ue6p9.csv")
        rep.table("waveforms_ue6p9_summary.csv", ["case", "gamma", "Omega_cr", "k_bar", "PSF", "eta"],
                  [(n, g, cp.omega_cr, wf.k_bar, wf.psf, wf.eta) for n, u, g, cp, wf in ue69 if wf is not None])


def animations(wfs, out: Path, frames: int = ANIMATION_FRAMES):
    """(name, list of frame figures) for each animation: the three case-6 points and the u_e = 6.9 overlay."""
    colors = ["#1f77b4", "#ff7f0e", "#2ca02c"]
    anims = []
    tau_frac = np.arange(frames) / frames
    for n, u, g, cp, wf in wfs:
        if n != 6 or wf is None:
            continue
        period = 2 * np.pi / wf.omega.real
        v = wf.displacement(tau_frac * period)
        figs = [_snap_figure([(wf.u, v[k], None, colors[0], "solid")],
                             f"Case 6, u_e = {fmt(u)}, gamma = {fmt(g)}, tau = {k}/{frames} period") for k in range(frames)]
        anims.append((f"animation_case6_ue{u:g}_gamma{g:g}".replace(".", "p"), figs))
    ue69 = [w for w in wfs if w[0] != 6 and w[4] is not None]
    if ue69:
        figs = []
        for k in range(frames):
            curves = [(wf.u, wf.displacement(tau_frac[k] * 2 * np.pi / wf.omega.real)[0], f"case {n}", c, "solid")
                      for (n, u, g, cp, wf), c in zip(ue69, colors)]
            figs.append(_snap_figure(curves, f"u_e = {fmt(UE69)} overlaid, tau = {k}/{frames} period"))
        anims.append(("animation_ue6p9", figs))
    for _, figs in anims:
        for f in figs:
            f.update_layout(width=640, height=400, template="plotly_white", showlegend=len(f.data) > 1)
    return anims


def write_gifs(anims, out: Path) -> str | None:
    import imageio.v3 as iio
    with tempfile.TemporaryDirectory() as tmp:
        figs, paths = [], []
        for name, fr in anims:
            for k, f in enumerate(fr):
                figs.append(f)
                paths.append(Path(tmp) / f"{name}_{k:03d}.png")
        err = export_images(figs, paths)
        if err:
            return err
        for name, fr in anims:
            imgs = [iio.imread(Path(tmp) / f"{name}_{k:03d}.png")[..., :3] for k in range(len(fr))]
            iio.imwrite(out / f"{name}.gif", np.stack(imgs), duration=int(2000 / len(fr)), loop=0)
    return None


def _pearson(x, y):
    return float(np.corrcoef(x, y)[0, 1]) if x.size > 2 and x.std() > 0 and y.std() > 0 else None


def section_beyond(rep: Report, surf: dict):
    from plotly.subplots import make_subplots
    go = _go()
    rep.text("## 10. Beyond the study: efficiency against PSF, and where thrust is positive\n")
    rows = []
    sc = make_subplots(rows=2, cols=3, subplot_titles=[f"case {n}" for n in surf])
    th = make_subplots(rows=2, cols=3, subplot_titles=[f"case {n}" for n in surf])
    for k, (n, r) in enumerate(surf.items()):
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
        rr, cc = k // 3 + 1, k % 3 + 1
        sc.add_trace(go.Scattergl(x=psf, y=eta, mode="markers", marker=dict(size=3), showlegend=False), rr, cc)
        z = np.where(r.kind == "flutter", r.positive_thrust.astype(float), np.nan)
        th.add_trace(go.Heatmap(x=r.u_e, y=r.gamma, z=z, zmin=0, zmax=1, showscale=False,
                                colorscale=[[0, "#d9d9d9"], [1, "#2ca02c"]]), rr, cc)
        sc.layout.annotations[k].text = f"case {n}: r = {fmt(corr, 3)}, r(0<eta<=1) = {fmt(corr_phys, 3)}"
    rep.text("Pearson r over all flutter points is dominated by outliers where the power P is near 0 "
             "(|eta| large); Spearman's rank correlation and Pearson r over the points with 0 < eta <= 1 "
             "are given beside it.\n")
    rep.table("eta_psf_correlation.csv", ["case", "mechanism", "flutter points with eta", "Pearson r(PSF, eta)",
                                          "Spearman rho", "points with 0 < eta <= 1", "Pearson r there",
                                          "points with positive thrust", "fraction of flutter points"], rows,
              csv_header=["case", "mechanism", "points", "pearson_r", "spearman_rho", "physical_points",
                          "pearson_r_physical", "positive_thrust_points", "positive_fraction"])
    sc.update_xaxes(title_text="PSF")
    sc.update_yaxes(title_text="eta", range=[-0.5, 1.5])
    sc.update_layout(title="eta against PSF over each case's domain (flutter points)")
    rep.figure(sc, "eta_vs_psf", "eta against PSF with the correlation coefficient, per case",
               width=1200, height=750)
    rep.text("Data per case (flutter points: gamma, u_e, PSF, eta, positive thrust): "
             + ", ".join(f"[eta_psf_case{n}.csv](eta_psf_case{n}.csv)" for n in surf) + "\n")
    th.update_layout(title="Positive thrust (green) among flutter points (grey: F <= 0; blank: no flutter); "
                           "x: u_e, y: gamma")
    rep.figure(th, "positive_thrust", "Map of positive thrust per case", width=1200, height=750)


# --- entry point -------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def parse(argv):
    p = _Parser(prog="python -m solver reproduce",
                description="Reproduce every table and figure of the study into DIR with REPORT.md.")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--quick", action="store_true", help="reduced version: coarser grids, no animations")
    p.add_argument("--recompute", action="store_true", help="recompute the surfaces instead of the shipped atlas")
    p.add_argument("--beta", type=float, default=solver.BETA_REF,
                   help=f"mass fraction in [{solver.BETA_MIN:g}, 1)")
    p.add_argument("--workers", type=int, default=None, help="processes for --recompute (default: all cores)")
    return p.parse_args(argv)


def main(argv=None) -> int:
    try:
        args = parse(sys.argv[1:] if argv is None else argv)
    except SystemExit as exc:
        return int(exc.code or 0)
    if not solver.BETA_MIN <= args.beta < 1:
        sys.stderr.write(f"error: --beta must be in [{solver.BETA_MIN:g}, 1), got {args.beta}\n")
        return 2
    t0 = time.perf_counter()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rep = Report(out)
    rep.text(f"# Reproduction report\n\nbeam-flutter {solver.__version__}, beta = {fmt(args.beta)}"
             f"{', quick mode (coarser grids, no animations)' if args.quick else ''}.\n")
    natural = section_natural(rep)
    section_flow(rep, args.beta)
    surf, source = surfaces(args)
    section_surfaces(rep, surf, source, natural)
    section_orders(rep, surf)
    section_feedback_argands(rep, args.beta)
    wfs = _waveforms(args.beta)
    section_propulsion(rep, wfs)
    section_phase(rep, args.beta)
    section_waveforms(rep, wfs)

    rep.text("## 9. Animations\n")
    anims = []
    if args.quick:
        rep.text("Skipped in quick mode.\n")
    else:
        anims = animations(wfs, out)
        for name, fr in anims:
            rep.text(f"![{name}]({name}.gif)\n\n*{name.replace('_', ' ')}: {len(fr)} frames over one period* "
                     f"([GIF]({name}.gif))\n")
    section_beyond(rep, surf)
    figs, paths = [], []
    for fig, stem, svg in rep.figures:
        for ext in ("png", "svg") if svg else ("png",):
            figs.append(fig)
            paths.append(out / f"{stem}.{ext}")
    err = export_images(figs, paths)
    if err is None and anims:
        err_anim = write_gifs(anims, out)
        if err_anim:
            print(f"reproduce: animations not written: {err_anim}", file=sys.stderr)
    if err:
        public = re.sub(r"(?:[A-Za-z]:)?[/\\][^\s'\",;()]+", lambda m: re.split(r"[/\\]", m.group(0))[-1], err)
        note = (f"**{EXPORT_FAILED}**: {public}. The data (CSV) and this report were written; the linked "
                "PNG/SVG/GIF files are missing. Install kaleido >= 1 and a Chromium (or set BROWSER_PATH) and "
                "rerun.")
        rep.md.insert(1, note + "\n")
        print(f"reproduce: {EXPORT_FAILED}: {err}\nreproduce: data (CSV) and REPORT.md written to {out}",
              file=sys.stderr)
    rep.text(f"---\nGenerated in {time.perf_counter() - t0:.0f} s.\n")
    rep.write()
    print(f"reproduce: wrote {out / 'REPORT.md'} ({len(rep.files)} CSV, {len(paths) if not err else 0} images"
          f"{f', {len(anims)} animations' if anims and not err else ''}) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
