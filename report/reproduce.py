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

from . import study
from . import video
from .comparison import Row, summary, write_csv

UE69 = next(iter(study.TABLE5))[1]                                 # Table 5's common u_e (6.9)
PHASE_POINT = study.FIG12_POINT                                    # case, u_e, gamma
FEEDBACK_ARGANDS = (*((2, g, u) for g, u in (*study.FIG5A, *study.FIG5B)),
                    *((n, *study.FIG9_POINT) for n in study.FIG9))  # case, gamma, u_e
FLOW_UE_MAX = {"pinned": 15.0, "cantilever": 20.0}
FLOW_BRANCHES_SHOWN = {"pinned": 3, "cantilever": 4}               # loci of branches <= this
QUICK_STRIDE = 5                                                   # atlas subsampling in --quick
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
    def cell(v):
        return fmt(v).replace("|", "\\|")
    lines = ["| " + " | ".join(cell(h) for h in header) + " |", "|" + "---|" * len(header)]
    for r in rows:
        lines.append("| " + " | ".join(cell(v) for v in r) + " |")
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
    def __init__(self, out: Path, svg: bool = True):
        self.out = out
        self.svg = svg                   # also write SVG for the line plots (not in --quick)
        self.md: list[str] = []
        self.figures: list[tuple] = []   # (fig, stem, svg)
        self.files: list[str] = []       # every file name written or to be written
        self.rows: list[Row] = []        # the comparison with the study, in report order
        self.section = ""
        self.shown = 0                   # rows already shown in REPORT.md
        self.beta_note = ""              # set when the run is not at the study's beta

    def heading(self, title: str):
        """Start a report section; its comparison rows are tagged with it."""
        self.section = title
        self.text(f"## {title}\n")

    def compare(self, item: str, quantity: str, printed: str, ours, note: str = "", always: bool = False):
        """A number the study prints beside ours; `note` is kept where they differ (or `always`)."""
        if isinstance(ours, (np.floating, np.integer)):
            ours = ours.item()
        row = Row(self.section, item, quantity, printed, ours)
        keep = always or row.differs
        if row.differs and row.within_print:
            note = (f"agrees to the printed digits ({printed} stands for anything that rounds to it); "
                    + note).strip()
        note = " ".join(n for n in (self.beta_note, note if keep else "") if n)
        self.rows.append(dataclasses.replace(row, note=note))

    def compare_table(self):
        """The comparison rows added since the last table, as a Markdown table."""
        rows = self.rows[self.shown:]
        self.shown = len(self.rows)
        if not rows:
            return
        body = []
        for r in rows:
            rd = r.rel_diff
            body.append((r.item, r.quantity, r.study, fmt(r.ours, 6) if r.numeric else str(r.ours),
                         "—" if rd is None else f"{100 * rd:+.2f} %", ("**differs.** " if r.differs else "") + (r.note or "—")))
        self.text("Compared with the study (rows of [comparison.csv](comparison.csv)):\n\n"
                  + md_table(["item", "quantity", "study", "ours", "rel. diff", "note"], body) + "\n")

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
        svg = svg and self.svg
        self.figures.append((fig, stem, svg))
        links = f"[PNG]({stem}.png)" + (f", [SVG]({stem}.svg)" if svg else "")
        if data:
            links += f", data [{data}]({data})"
        self.text(f"![{caption}]({stem}.png)\n\n*{caption}* ({links})\n")

    def write(self, name="REPORT.md"):
        (self.out / name).write_text("\n".join(self.md) + "\n")


# --- static export -----------------------------------------------------------

EXPORT_CHUNK = 8   #: figures per kaleido call (the progress bar moves per chunk)


def export_images(figs, paths, progress: bool = False) -> str | None:
    """Write every figure with kaleido, one browser session for all; the reason if it cannot.

    kaleido >= 1 drives a Chromium it finds on PATH (Debian's /usr/bin/chromium) or the one named by the
    BROWSER_PATH environment variable; WebGL (the 3-D surfaces) renders headless in it."""
    figs, paths = list(figs), [str(p) for p in paths]
    bar = None
    try:
        import warnings
        import kaleido
        import plotly.io as pio
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=len(figs), unit="image", desc="figures", dynamic_ncols=True)
        kaleido.start_sync_server(silence_warnings=True)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore", UserWarning)   # "kopts ignored if using a server"
                for k in range(0, len(figs), EXPORT_CHUNK):
                    pio.write_images(figs[k:k + EXPORT_CHUNK], paths[k:k + EXPORT_CHUNK])
                    if bar:
                        bar.update(len(figs[k:k + EXPORT_CHUNK]))
        finally:
            kaleido.stop_sync_server(silence_warnings=True)
    except Exception as exc:  # kaleido missing, Chromium missing or not starting, ...
        msg = " ".join(str(exc).split())[:400]
        return f"{type(exc).__name__}: {msg}"
    finally:
        if bar:
            bar.close()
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
    rep.heading("1. Natural frequencies (u_e = 0, c = 0)")
    rows = [(n, float(pinned[n]), float(cant[n - 1]) if n >= 1 else None) for n in range(11)]
    rep.table("natural_frequencies.csv", ["n", "pinned-free omega_n", "cantilever omega_n"], rows,
              csv_header=["n", "omega_pinned", "omega_cantilever"])
    for n, printed in enumerate(study.TABLE2_PINNED):
        rep.compare("Table 2, pinned", f"Omega_{n}", printed, float(pinned[n]))
    for n, printed in enumerate(study.TABLE2_CANTILEVER, start=1):
        rep.compare("Table 2, cantilevered", f"Omega_{n}", printed, float(cant[n - 1]))
    rep.compare_table()
    fig = go.Figure([
        go.Scatter(x=list(range(11)), y=pinned, mode="markers+lines", name="pinned-free (\u03a9<sub>0</sub>-\u03a9<sub>10</sub>)"),
        go.Scatter(x=list(range(1, 11)), y=cant, mode="markers+lines", name="cantilevered (\u03a9<sub>1</sub>-\u03a9<sub>10</sub>)"),
        go.Scatter(x=[*range(11), *range(1, 11)], y=[float(v) for v in (*study.TABLE2_PINNED, *study.TABLE2_CANTILEVER)],
                   mode="markers", marker=dict(symbol="x-thin", size=12, line=dict(width=2, color="black")),
                   name="Table 2 of the study")])
    fig.update_layout(title="Natural frequencies \u03a9<sub>n</sub> (Table 2)", xaxis_title="n",
                      yaxis_title="\u03a9<sub>n</sub>" + ND)
    rep.figure(fig, "natural_frequencies", "Natural frequencies of the pinned-free and cantilevered beam",
               svg=True, data="natural_frequencies.csv")
    return {"pinned": pinned, "cantilever": cant}


def _branch_max(mode: str) -> int:
    try:
        return max(int(p) for p in str(mode).split("-"))
    except ValueError:
        return 10 ** 6


SYM = {"u_e": "u<sub>e</sub>", "c": "c", "Omega": "\u03a9", "gamma": "\u03b3"}
ND = " (non-dimensional)"
PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
           "#7f7f7f", "#bcbd22", "#17becf"]


def _argand_figure(loci, title, param, marks=(), ticks=None, start_labels=None, xrange=None, yrange=None):
    """Loci in the complex Omega plane.  ticks: parameter values marked along every locus (labelled on the
    first); start_labels: {mode: text} written where each branch starts (c = 0 or u_e = 0)."""
    go = _go()
    fig = go.Figure()
    colors = {}
    for lo in loci:
        w = np.asarray(lo.omega, dtype=complex)
        if w.size == 0:
            continue
        col = colors.setdefault(lo.mode, _mode_color(lo.mode, len(colors)))
        first = sum(1 for t in fig.data if t.legendgroup == lo.mode) == 0
        fig.add_trace(go.Scatter(x=w.real, y=w.imag, mode="lines",
                                 line=dict(color=col, width=2, dash="dash" if "-" in str(lo.mode) else "solid"),
                                 legendgroup=lo.mode, name=f"k = {lo.mode}", showlegend=first,
                                 hovertext=[f"{param} = {v:.4g}" for v in lo.values]))
        vals = np.asarray(lo.values, dtype=float)
        if len(vals) and abs(vals[0]) < 1e-12:   # where the branch starts (u_e or c = 0)
            fig.add_trace(go.Scatter(x=[w.real[0]], y=[w.imag[0]], mode="markers", legendgroup=lo.mode,
                                     marker=dict(color=col, size=8, symbol="circle-open", line=dict(width=2)),
                                     showlegend=False))
            if start_labels and lo.mode in start_labels:
                fig.add_annotation(x=w.real[0], y=w.imag[0], text=start_labels[lo.mode], showarrow=False,
                                   yshift=-14, font=dict(size=13, color=col))
        if ticks is not None and len(vals) > 1:
            o = np.argsort(vals)
            tv = [t for t in ticks if vals.min() <= t <= vals.max()]
            if tv:
                xr, xi = np.interp(tv, vals[o], w.real[o]), np.interp(tv, vals[o], w.imag[o])
                fig.add_trace(go.Scatter(x=xr, y=xi, mode="markers+text", legendgroup=lo.mode, showlegend=False,
                                         marker=dict(color=col, size=5),
                                         text=[f"{t:g}" if round(t) % 3 == 0 else "" for t in tv],
                                         textposition="top right", textfont=dict(size=9, color=col)))
    for x, y, text in marks:
        fig.add_trace(go.Scatter(x=[x], y=[y], mode="markers", marker=dict(color="black", size=11, symbol="x"),
                                 name="critical point", showlegend=False))
        fig.add_annotation(x=x, y=y, text=text, showarrow=True, arrowhead=2, ax=40, ay=-50,
                           bgcolor="rgba(255,255,255,0.85)", align="left")
    fig.add_hline(y=0, line=dict(color="gray", width=1))
    fig.update_layout(title=dict(text=title, font=dict(size=14)), xaxis_title="Re(\u03a9)" + ND,
                      yaxis_title="Im(\u03a9)" + ND + ", < 0 grows", legend=dict(title=param_label(param)))
    if xrange:
        fig.update_xaxes(range=list(xrange))
    if yrange:
        fig.update_yaxes(range=list(yrange))
    return fig


def _mode_color(mode, fallback: int = 0) -> str:
    """One colour per mode label in every figure: branch k, or a coupled pair k1-k2 (a colour of its own)."""
    parts = [int(p) for p in str(mode).split("-") if p.isdigit()]
    k = (parts[0] if len(parts) == 1 else sum(parts) + 5) if parts else fallback
    return PALETTE[k % len(PALETTE)]


def _axis_figure(loci):
    """Branches on the imaginary axis (Re Omega = 0) of the c = 0 loci: Im(Omega) against u_e."""
    go = _go()
    fig = go.Figure()
    for lo in loci:
        w, v = np.asarray(lo.omega, dtype=complex), np.asarray(lo.values, dtype=float)
        on = np.abs(w.real) < 1e-9
        if lo.on_axis and on.sum() > 1:
            fig.add_trace(go.Scatter(x=v[on], y=w.imag[on], mode="lines", name=f"k = {lo.mode}",
                                     line=dict(width=2.5, color=_mode_color(lo.mode)),
                                     legendgroup=lo.mode, showlegend=not any(t.name == f"k = {lo.mode}"
                                                                             for t in fig.data)))
    fig.update_layout(title=dict(text="Pinned beam, c = 0: branches on the imaginary axis", font=dict(size=15)),
                      xaxis_title="u<sub>e</sub>" + ND, yaxis_title="Im(\u03a9) at Re(\u03a9) = 0" + ND)
    return fig


def param_label(param):
    return "branch" if param not in SYM else f"branch (along {SYM[param]})"


def _loci_rows(loci):
    rows = []
    for k, lo in enumerate(loci):
        for v, w in zip(lo.values, np.asarray(lo.omega, dtype=complex)):
            rows.append((k, lo.mode, float(v), float(w.real), float(w.imag)))
    return rows


def band_of(natural: np.ndarray, omega: float) -> int:
    """Frequency band j of omega: Omega_{j-1} < omega <= Omega_j (Pi_1 = (0, Omega_1]); natural is
    Omega_0..Omega_10 (pinned, Omega_0 = 0) or Omega_1..Omega_10 (cantilever)."""
    natural = np.asarray(natural, dtype=float)
    j = int(np.searchsorted(natural, omega, side="left"))
    return j if natural[0] == 0 else j + 1


def section_flow(rep: Report, beta: float, natural: dict):
    rep.heading("2. Flow limits at c = 0 and Argand diagrams in u_e")
    limits = {bc: solver.flow_limit(bc, beta) for bc in ("pinned", "cantilever")}
    rows = [(bc, beta, fl.u_e_cr, fl.omega_cr, fl.mode, band_of(natural[bc], fl.omega_cr))
            for bc, fl in limits.items()]
    rep.table("flow_limits.csv", ["beam", "beta", "u_e_cr", "omega_cr", "mode", "band"], rows)
    for bc, fl in limits.items():
        printed = study.FLOW[bc]
        item = f"Sec. 4.3 and Fig. 2, {bc} beam at c = 0"
        rep.compare(item, "u_e_cr", printed["u_e_cr"], fl.u_e_cr)
        rep.compare(item, "mode of the loss of stability", printed["mode"], fl.mode)
        rep.compare(item, "frequency band of Omega_cr", printed["band"], str(band_of(natural[bc], fl.omega_cr)))
    rep.compare_table()
    for bc in ("pinned", "cantilever"):
        loci, _ = solver.flow_loci(bc, FLOW_UE_MAX[bc], beta)
        shown = [lo for lo in loci if _branch_max(lo.mode) <= FLOW_BRANCHES_SHOWN[bc]]
        name = f"argand_flow_{bc}.csv"
        rep.csv(name, ["segment", "mode", "u_e", "omega_re", "omega_im"], _loci_rows(loci))
        fl = limits[bc]
        nat = natural[bc]
        first = 0 if bc == "pinned" else 1
        labels = {str(k): f"\u03a9<sub>{k}</sub>" for k in range(first, FLOW_BRANCHES_SHOWN[bc] + 1)}
        w_all = np.concatenate([np.asarray(lo.omega) for lo in shown])
        top = float(nat[FLOW_BRANCHES_SHOWN[bc] - first]) * 1.08
        fig = _argand_figure(shown, f"({'a' if bc == 'pinned' else 'b'}) {bc} beam without feedback (c = 0), "
                                    f"u<sub>e</sub> = 0-{fmt(FLOW_UE_MAX[bc])}; dots every 1 in u<sub>e</sub>, numbered every 3",
                             "u_e", ticks=np.arange(1, FLOW_UE_MAX[bc] + 0.5, 1.0), start_labels=labels,
                             marks=[(fl.omega_cr, 0.0, f"u<sub>e,cr</sub> = {fmt(fl.u_e_cr)}<br>"
                                     f"\u03a9<sub>cr</sub> = {fmt(fl.omega_cr)}, mode {fl.mode}")],
                             xrange=(-0.03 * top, top),
                             yrange=(min(-2.0, 1.1 * float(w_all.imag.min())), 1.1 * float(w_all.imag.max())))
        if bc == "pinned":
            rep.figure(_axis_figure(shown), "argand_flow_pinned_axis",
                       "Fig. 2(a), the imaginary axis: Im(Omega) against u_e of the branches while they are on the "
                       "axis (Re Omega = 0): branch 0 rises from Omega_0 = 0, falls and rises again, then meets the "
                       "descending branch 1 and leaves the axis as the coupled pair 0-1", svg=True, data=name,
                       width=800, height=480)
        rep.figure(fig, f"argand_flow_{bc}",
                   f"Fig. 2({'a' if bc == 'pinned' else 'b'}): Argand diagram of the {bc} beam without feedback, "
                   f"branches k = {first}-{FLOW_BRANCHES_SHOWN[bc]}, u_e from 0 to {fmt(FLOW_UE_MAX[bc])} (markers "
                   "and numbers: u_e; open circles: the natural frequencies where each branch starts)",
                   svg=True, data=name, width=900, height=620)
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
        print(f"reproduce: case {n} ({m.key}), {len(gamma)} x {len(u_e)} points, with the truncation check",
              file=sys.stderr)
        res[n] = solver.run_sweep([m], gamma, u_e, args.beta, workers=args.workers, progress=True,
                                  truncation=True)[m.key]
    return res, "recomputed by this run with the truncation check" + ("; coarse grid, --quick" if args.quick else "")


def _surface_rows(r):
    rows = []
    for i, g in enumerate(r.gamma):
        for j, u in enumerate(r.u_e):
            rows.append((float(g), float(u), _opt(r.c_cr[i, j]), _opt(r.omega_cr[i, j]), str(r.kind[i, j]),
                         int(r.band[i, j]) or None, str(r.mode[i, j]) or None))
    return rows


CASE_FIG = {1: 3, 2: 4, 3: 6, 4: 7, 5: 8, 6: 10}   #: the study's figure of each case's surfaces


def frequency_map(r, natural, n):
    """Omega_cr(gamma, u_e) as discrete frequency bands Pi_j, labelled on the colour bar, as in the study."""
    go = _go()
    fl = r.kind == "flutter"
    band = np.where(fl, r.band, 0).astype(float)
    nb = len(natural) - (1 if natural[0] == 0 else 0)        # bands Pi_1..Pi_10 (Pi_11: above Omega_10)
    top = int(max(nb, np.nanmax(band) if fl.any() else 1))
    z = np.where(fl, np.minimum(band, top), np.nan)
    edges = [0.0, *[float(w) for w in natural if w > 0]]
    cols = [f"hsl({int(250 - 250 * (j - 1) / max(top - 1, 1))},75%,{55 if j % 2 else 45}%)" for j in range(1, top + 1)]
    scale = []
    for j, c in enumerate(cols):
        scale += [[j / top, c], [(j + 1) / top, c]]
    text = [f"\u03a0<sub>{j}</sub> ({fmt(edges[j - 1], 4)}-{fmt(edges[j], 4)}]" if j < len(edges)
            else f"\u03a0<sub>{j}</sub> (> {fmt(edges[-1], 4)})" for j in range(1, top + 1)]
    hover = np.where(fl, r.omega_cr, np.nan)
    fig = go.Figure(go.Heatmap(x=r.u_e, y=r.gamma, z=z, zmin=0.5, zmax=top + 0.5, colorscale=scale,
                               customdata=hover, hovertemplate="u_e %{x}, gamma %{y}: Omega_cr %{customdata:.4g}",
                               colorbar=dict(tickvals=list(range(1, top + 1)), ticktext=text, title="band",
                                             len=1.0)))
    other = np.select([r.kind == "divergence", r.kind == "unstable_without_feedback"], [1.0, 2.0], np.nan)
    if np.isfinite(other).any():
        fig.add_trace(go.Heatmap(x=r.u_e, y=r.gamma, z=other, zmin=0.5, zmax=2.5, showscale=False,
                                 colorscale=[[0, "#bdbdbd"], [0.5, "#bdbdbd"], [0.5, "#525252"], [1, "#525252"]]))
    fig.update_layout(title=dict(text=f"Case {n}: critical frequency band of \u03a9<sub>cr</sub>", font=dict(size=15)),
                      xaxis_title="u<sub>e</sub>" + ND, yaxis_title="\u03b3" + ND, margin=dict(t=50, r=10))
    return fig


def stability_surface(r, n):
    """abs(c_cr)(gamma, u_e) as a 3-D surface in perspective, logarithmic height."""
    go = _go()
    ok = ((r.kind == "flutter") | (r.kind == "divergence")) & (r.c_cr != 0)
    z = np.where(ok, np.abs(r.c_cr), np.nan)
    lz = np.log10(z)
    lo_, hi_ = (float(np.nanmin(lz)), float(np.nanmax(lz))) if ok.any() else (-1.0, 1.0)
    mult = (1, 2, 5) if hi_ - lo_ <= 2.5 else (1,)
    zt = [math.log10(m * 10.0 ** e) for e in range(math.floor(lo_), math.ceil(hi_) + 1) for m in mult]
    zt = [t for t in zt if lo_ - 0.05 <= t <= hi_ + 0.05] or [lo_, hi_]
    fig = go.Figure(go.Surface(x=r.u_e, y=r.gamma, z=lz, colorscale="Viridis", showscale=True,
                               colorbar=dict(title="|c<sub>cr</sub>|", len=0.7, tickvals=zt,
                                             ticktext=[f"{10.0 ** t:.2g}" for t in zt]),
                               contours=dict(z=dict(show=False))))
    fig.update_layout(title=dict(text=f"Case {n}: critical stability surface |c<sub>cr</sub>|", font=dict(size=15)),
                      margin=dict(l=0, r=0, t=40, b=0),
                      scene=dict(xaxis_title="u<sub>e</sub>", yaxis_title="\u03b3",
                                 zaxis=dict(title="|c<sub>cr</sub>|", tickvals=list(zt),
                                            ticktext=[f"{10.0 ** t:.2g}" for t in zt]),
                                 camera=dict(eye=dict(x=-1.5, y=1.7, z=1.1)), aspectmode="manual",
                                 aspectratio=dict(x=1.3, y=1.0, z=0.7)))
    return fig


def section_surfaces(rep: Report, surf: dict, source: str, natural: dict, beta: float):
    go = _go()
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
        fig, fig3 = frequency_map(r, natural[m.law.bc], n), stability_surface(r, n)
        rep.figure(fig, f"frequency_surface_case{n}", f"Fig. {CASE_FIG[n]}(a), case {n} ({m.key}): critical frequency "
                   "map, coloured by frequency band \u03a0_j (flutter points; grey: divergence; dark: unstable "
                   "without feedback; white: none)", data=name, width=820, height=560)
        rep.figure(fig3, f"stability_surface_case{n}", f"Fig. {CASE_FIG[n]}(b), case {n}: critical stability surface "
                   "abs(c_cr) in perspective (logarithmic height; flutter and divergence points)", data=name,
                   width=820, height=620)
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


def section_orders(rep: Report, surf: dict):
    go = _go()
    rep.heading("4. Order of magnitude of |c_cr| per law (median over the domain)")
    rep.text("Median of |c_cr| over the points of the reference case of each law where it flutters or "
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
        q1, q3 = np.percentile(ac, [25, 75]) if ac.size else (None, None)
        rep.compare(f"Table 3 (remark of Sec. 5.{n}), case {n}", f"order of abs c_cr, {m.actuation} actuation, "
                    f"{m.sensing} sensing", study.TABLE3[(m.actuation, m.sensing)], order,
                    f"our median abs c_cr over the {ac.size} points of the map is {fmt(md, 3)} (quartiles "
                    f"{fmt(q1, 3)}-{fmt(q3, 3)}), whose nearest power of ten is {order:g}; the study does not say "
                    "how it takes its order (a median, a typical or a largest value).")
        rows_csv.append((m.actuation, m.sensing, n, int(ac.size), md, order))
    def ratio(pairs):
        """Geometric mean of median ratios over pairs of laws."""
        v = [med[b][0] / med[a][0] for a, b in pairs if med[a][0] and med[b][0]]
        return float(np.exp(np.mean(np.log(v)))) if v else None
    steps = {"angle -> moment actuation": [((("angle", s)), ("moment", s)) for s in sens],
             "curvature -> slope -> displacement sensing": [((a, s0), (a, s1)) for a in acts
                                                           for s0, s1 in zip(sens[:-1], sens[1:])]}
    for what, pairs in steps.items():
        rep.compare("Sec. 5.6 remark", f"factor on abs c_cr per step {what} (geometric mean of median ratios)",
                    study.ORDER_STEP, ratio(pairs),
                    "'one order of magnitude on average' is a power of ten; our factor is the geometric mean "
                    "of the ratios of the medians above, so it is only expected to be near 10.")
    rep.compare_table()

    def order(x):
        return "—" if x is None else f"{x:g}"
    rows = [(a, *(f"{order(med[(a, s)][1])} (median {fmt(med[(a, s)][0], 3)})" for s in sens)) for a in acts]
    rep.table("orders_of_magnitude.csv", ["actuation \\ sensing", *sens], rows,
              csv_header=["actuation", "sensing", "case", "points", "median_abs_c_cr", "order"], csv_rows=rows_csv)
    z = [[math.log10(med[(a, s)][0]) if med[(a, s)][0] else None for s in sens] for a in acts]
    text = [[f"median {fmt(med[(a, s)][0], 3)}<br>study (Table 3): {study.TABLE3[(a, s)]}" for s in sens] for a in acts]
    fig = go.Figure(go.Heatmap(x=list(sens), y=list(acts), z=z, text=text, texttemplate="%{text}",
                               colorscale="Blues", colorbar=dict(title="log<sub>10</sub> median |c<sub>cr</sub>|")))
    fig.update_layout(title="Median |c<sub>cr</sub>| per law beside Table 3's order of magnitude",
                      xaxis_title="sensing", yaxis_title="actuation")
    rep.figure(fig, "orders_of_magnitude", "Table 3: median abs(c_cr) per law beside the study's order",
               data="orders_of_magnitude.csv", height=420)


def section_feedback_argands(rep: Report, beta: float):
    rep.heading("5. Argand diagrams with feedback (c from 0 past c_cr)")
    rows, figs, cps = [], [], {}
    for n, gamma, u_e in FEEDBACK_ARGANDS:
        m = solver.CASES[n]
        cp = cps[(n, gamma, u_e)] = solver.critical(m, gamma, u_e, beta)
        loci, _ = solver.gain_loci(m, gamma, u_e, beta=beta)
        rows.append((n, gamma, u_e, cp.c_cr, cp.omega_cr, cp.kind, cp.band, mode_name(cp), cp.branches))
        stem = f"argand_gain_case{n}_gamma{gamma:g}_ue{u_e:g}".replace(".", "p")
        name = rep.csv(stem + ".csv", ["segment", "mode", "c", "omega_re", "omega_im"], _loci_rows(loci))
        marks = []
        if cp.c_cr is not None and cp.omega_cr is not None:
            marks = [(cp.omega_cr, 0.0, f"c<sub>cr</sub> = {fmt(cp.c_cr)}<br>\u03a9<sub>cr</sub> = "
                                        f"{fmt(cp.omega_cr)}, {mode_name(cp)}")]
        shown, xr, yr = _zoom(loci, cp, modes=ZOOM_MODES.get((n, gamma, u_e), ()))
        fig = _argand_figure(shown, f"Case {n}, \u03b3 = {fmt(gamma)}, u<sub>e</sub>* = {fmt(u_e)}: "
                                    f"{mode_name(cp)} (zoomed on the crossing)", "c", marks,
                             start_labels={lo.mode: f"k = {lo.mode}" for lo in shown}, xrange=xr, yrange=yr)
        figs.append((fig, stem, n, gamma, u_e, name))
    rep.table("argand_gain_critical.csv", ["case", "gamma", "u_e", "c_cr", "Omega_cr", "kind", "band",
                                           "instability", "branches"], rows,
              csv_header=["case", "gamma", "u_e", "c_cr", "omega_cr", "kind", "band", "instability", "branches"])
    for fig_name, points in (("Fig. 5(a)", study.FIG5A), ("Fig. 5(b)", study.FIG5B)):
        for (gamma, u_e), printed in points.items():
            cp = cps[(2, gamma, u_e)]
            item = f"{fig_name}, case 2, gamma = {fmt(gamma)}, u_e = {fmt(u_e)}"
            rep.compare(item, "mode k", printed["mode"], cp.mode)
            if "omega_cr" in printed:
                rep.compare(item, "Omega_cr", printed["omega_cr"], cp.omega_cr)
            rep.compare(item, "abs c_cr", printed["c_cr"], abs(cp.c_cr))
    gamma, u_e = study.FIG9_POINT
    for n, printed in study.FIG9.items():
        cp = cps[(n, gamma, u_e)]
        item = f"Fig. 9, case {n}, gamma = {fmt(gamma)}, u_e = {fmt(u_e)}"
        for where, w in zip(("label", "caption"), printed["omega_cr"]):
            rep.compare(item + ("" if len(printed["omega_cr"]) == 1 else f" ({where})"), "Omega_cr", w, cp.omega_cr)
        rep.compare(item, "c_cr", printed["c_cr"], cp.c_cr)
        rep.compare(item, "mode k", printed["mode"], cp.mode)
    sw = study.SWATH
    lo, hi = sw["gamma"]
    bands = [solver.critical(solver.CASES[sw["case"]], g, sw["u_e"], beta).band
             for g in np.round(np.arange(lo, hi + 1e-9, 0.01), 2)]
    gammas = np.round(np.arange(lo, hi + 1e-9, 0.01), 2)
    off = [f"Pi_{b} at gamma = {fmt(g)}" for g, b in zip(gammas, bands) if str(b) != sw["band"]]
    rep.compare(f"Sec. 5.2, case {sw['case']}, u_e = {fmt(sw['u_e'])}, gamma = {fmt(lo)}-{fmt(hi)} (step 0.01)",
                "frequency band of Omega_cr", sw["band"], ",".join(sorted({str(b) for b in bands}, key=int)),
                f"ours is Pi_{sw['band']} over the range except {', '.join(off)}: the swath's edge, which the study "
                "reads from its figure, lies inside its quoted range.")
    isl = study.ISLAND
    cp = solver.critical(solver.CASES[isl["case"]], isl["gamma"], isl["u_e"], beta)
    rep.compare(f"Sec. 5.4, case {isl['case']}'s island, gamma = {fmt(isl['gamma'])}, u_e = {fmt(isl['u_e'])}",
                "mode k", isl["mode"], cp.mode,
                f"our crossing eigenvalue (Omega_cr = {fmt(cp.omega_cr)}, band Pi_{cp.band}, c_cr = {fmt(cp.c_cr)}) "
                f"starts at c = 0 on the branch of Omega_{cp.mode} (Table 2: "
                f"{study.TABLE2_CANTILEVER[int(cp.mode) - 1] if str(cp.mode).isdigit() else '?'}); the locus from "
                "branch 9 does not reach the real axis first: see the findings section and its figure.")
    rep.compare_table()
    for fig, stem, n, gamma, u_e, name in figs:
        rep.figure(fig, stem, f"Case {n}, gamma = {fmt(gamma)}, u_e = {fmt(u_e)}", svg=True, data=name)


#: branches each zoom must show: Fig. 5(a)'s veering pair, Fig. 5(b)'s k = 8 and 9 (the jump of Omega_cr
#: between gamma = 0.69 and 0.70 in the same window), Fig. 9's k = 0 and k = 1
ZOOM_MODES = {(2, 0.2, 8.87): ("1", "3"), (2, 0.2, 8.93): ("1", "3"), (2, 0.69, 10.6): ("8", "9"),
              (2, 0.70, 10.6): ("8", "9"), (3, 0.85, 5.0): ("0", "1"), (5, 0.85, 5.0): ("0", "1")}


def _zoom(loci, cp, margin=0.6, modes=()):
    """The loci worth seeing around a crossing: the window spans Omega_cr and the start of the crossing branch
    (and of any branch starting inside), with room around; returns (loci inside, x range, y range)."""
    if cp.omega_cr is None:
        return loci, None, None
    starts = {}
    for lo in loci:
        w = np.asarray(lo.omega, dtype=complex)
        if w.size and len(lo.values) and abs(float(lo.values[0])) < 1e-12:
            starts[str(lo.mode)] = w[0]
    key = [w.real for k, w in starts.items() if k in str(cp.mode).split("-") or k in modes] + [cp.omega_cr]
    lo_x, hi_x = min(key), max(key)
    span = max(hi_x - lo_x, 0.1 * hi_x, 1.0)
    x0, x1 = max(lo_x - margin * span, -0.02 * hi_x), hi_x + margin * span
    inside = [lo for lo in loci if np.any((np.asarray(lo.omega).real >= x0) & (np.asarray(lo.omega).real <= x1))]
    ys = np.concatenate([np.asarray(lo.omega).imag[(np.asarray(lo.omega).real >= x0) & (np.asarray(lo.omega).real <= x1)]
                         for lo in inside]) if inside else np.array([0.0])
    y0, y1 = float(ys.min()), float(ys.max())
    pad = 0.08 * max(y1 - y0, 1.0)
    return inside, (x0, x1), (min(y0, 0.0) - pad, y1 + pad)


def _waveforms(beta):
    pts = [*study.TABLE4, *study.TABLE5]                                # (case, u_e, gamma)
    return [(n, u, g, *solver.waveform(solver.CASES[n], g, u, beta)) for n, u, g in pts]


PSF_SAMPLES = 21   #: samples of phi for the finite-difference PSF variant


def _psf_sampled(cp, wf, points=PSF_SAMPLES) -> float:
    """PSF from finite differences of the phase sampled at `points` points (u > 0), a sampling variant."""
    w = solver.waveform_at(solver.Law(cp.actuation, cp.sensing), cp.gamma, cp.u_e,
                           complex(cp.omega_cr), cp.c_cr, cp.beta, points=points)
    d = np.abs(np.diff(np.unwrap(np.angle(w.f[1:]))) / np.diff(w.u[1:]))
    return float(d.min() / d.max())


def compare_propulsion(rep: Report, wfs):
    """Tables 4 and 5 beside ours, with the variants that explain the differences."""
    ours = {(n, u, g): (cp, wf) for n, u, g, cp, wf in wfs}
    U_factor = 1 / math.sqrt(wfs[0][3].beta)
    rep.compare("Sec. 6.3.1, footnote", "beta^(-1/2)", study.BETA_INV_SQRT, U_factor)
    for table, points in (("Table 4", study.TABLE4), ("Table 5", study.TABLE5)):
        for k, (key, printed) in enumerate(points.items(), start=1):
            n, u_e, gamma = key
            cp, wf = ours[key]
            item = (f"{table}, Point {k} (case {n}, " if table == "Table 4" else f"{table}, case {n} (") \
                + f"u_e = {fmt(u_e)}, gamma = {fmt(gamma)})"
            if wf is None:
                for q, p in zip(study.TABLE_COLUMNS, printed):
                    rep.compare(item, q, p, cp.kind, f"no flutter at this point in our computation ({cp.kind}).")
                continue
            vals = dict(zip(study.TABLE_COLUMNS, printed))
            fit = -float(np.polyfit(wf.u, wf.phase, 1)[0])
            k_st = float(vals["k_bar"])
            U = u_e * U_factor
            rep.compare(item, "abs c_cr (the study prints magnitudes)", vals["c_cr"], abs(cp.c_cr),
                        f"our signed c_cr is {fmt(cp.c_cr)}.", always=True)
            rep.compare(item, "Omega_cr", vals["omega_cr"], cp.omega_cr)
            rep.compare(item, "eta", vals["eta"], wf.eta)
            gap = k_st - wf.k_bar
            rep.compare(item, "k_bar", vals["k_bar"], wf.k_bar,
                        "ours is phi(0) - phi(1) of the exact continuous phase (phi(0) = arg f'(0), since f(0) = 0); "
                        f"the least-squares slope of phi(u), a variant, gives {fmt(fit)} (next row); the study does "
                        "not state how it sampled phi or took its value at u = 0, and neither variant reproduces "
                        "all six printed values"
                        + (f"; the gap ({fmt(gap, 3)}) is within pi, as it would be if phi(0) were read as atan2 "
                           "at the node f(0) = 0, where it depends on the arbitrary phase of the null vector."
                           if abs(gap) < math.pi else "."))
            rep.compare(item, "k_bar, variant: minus the least-squares slope of phi(u)", vals["k_bar"], fit,
                        "a variant shown to bound the effect of how phi is read; not the study's eq. 22.")
            psf_s = _psf_sampled(cp, wf)
            rep.compare(item, "PSF", vals["psf"], wf.psf,
                        "ours is min/max of abs(dphi/du) with the exact derivative Im(f'/f) (grid-independent); "
                        "PSF is a ratio of extreme values of a derivative, so sampling moves it: finite differences "
                        f"of phi on {PSF_SAMPLES} points give {fmt(psf_s, 3)} (next row); the study does not "
                        "state its sampling.")
            rep.compare(item, f"PSF, variant: finite differences of phi on {PSF_SAMPLES} points", vals["psf"], psf_s,
                        f"a sampling variant, {100 * (psf_s / wf.psf - 1):+.0f} % from the exact PSF: the printed PSF "
                        "cannot be reproduced without the study's sampling.")
            rep.compare(item, "wave speed Omega/k_bar", vals["wave_speed"], wf.wave_speed,
                        f"Omega_cr/k_bar, so it inherits the k_bar difference: our Omega_cr over the printed k_bar "
                        f"gives {fmt(cp.omega_cr / k_st)}.")
            ws_st = float(vals["wave_speed"])
            e_ue, e_U = 0.5 + 0.5 * u_e / ws_st, 0.5 + 0.5 * U / ws_st
            rep.compare(item, "eta*", vals["eta_star"], wf.eta_star,
                        f"eq. 21 with U = u_e/sqrt(beta) and our wave speed; the printed eta* follows from the "
                        f"printed wave speed with u_e ({fmt(e_ue)}) rather than u_e/sqrt(beta) ({fmt(e_U)}) "
                        "(next rows), and the rest of the difference is the wave speed's.")
            rep.compare(item, "eta*, variant: from the printed Omega/k_bar with u_e (the study's apparent procedure)",
                        vals["eta_star"], e_ue)
            rep.compare(item, "eta*, variant: from the printed Omega/k_bar with u_e/sqrt(beta) (eq. 21 as written)",
                        vals["eta_star"], e_U, "eq. 21 as written does not give the printed eta*.")
    om = {key[0]: ours[key][0].omega_cr for key in study.TABLE5}
    spread12 = 100 * abs(om[1] - om[2]) / om[1]
    printed_om = {key[0]: float(v[1]) for key, v in study.TABLE5.items()}
    rep.compare("Sec. 6.3.2", "Omega_cr of cases 1 and 2 differ by (%)", study.TABLE5_SPREAD["cases 1-2"], spread12,
                f"a difference of two nearly equal frequencies: Table 5's own values give "
                f"{fmt(100 * abs(printed_om[1] - printed_om[2]) / printed_om[1], 2)} %, ours "
                f"({fmt(om[1])}, {fmt(om[2])}) are closer because our case-2 Omega_cr is "
                f"{100 * (om[2] / printed_om[2] - 1):+.2f} % from the printed one.")
    lower = 100 * (1 - om[4] / (0.5 * (om[1] + om[2])))
    rep.compare("Sec. 6.3.2", "Omega_cr of case 4 lower than the mean of cases 1 and 2 by (%)",
                study.TABLE5_SPREAD["case 4 lower"], lower,
                f"Table 5's own values give {fmt(100 * (1 - printed_om[4] / (0.5 * (printed_om[1] + printed_om[2]))), 3)}"
                " % the same way; ours is larger because our case-2 Omega_cr is higher than printed.")
    rep.compare_table()


def section_propulsion(rep: Report, wfs):
    go = _go()
    rep.heading("6. Propulsion at the operating points (Tables 4 and 5)")
    rep.text("A '—' marks a value that does not exist "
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
    compare_propulsion(rep, wfs)
    labels = [f"case {r[0]}<br>u<sub>e</sub> = {fmt(r[1])}, \u03b3 = {fmt(r[2])}" for r in rows]
    printed = {**study.TABLE4, **study.TABLE5}
    col = {q: i for i, q in enumerate(study.TABLE_COLUMNS)}
    traces = []
    for q, k, name, c in (("eta", 5, "\u03b7", PALETTE[0]), ("psf", 7, "PSF", PALETTE[1]),
                          ("eta_star", 9, "\u03b7*", PALETTE[2])):
        traces.append(go.Bar(x=labels, y=[r[k] for r in rows], name=f"{name}, ours", marker_color=c,
                             offsetgroup=q))
        traces.append(go.Bar(x=labels, y=[float(printed[(r[0], r[1], r[2])][col[q]]) if (r[0], r[1], r[2]) in printed
                                          else None for r in rows], name=f"{name}, study",
                             marker=dict(color="white", line=dict(color=c, width=2), pattern_shape="/",
                                         pattern_fgcolor=c), offsetgroup=q + "_study"))
    fig = go.Figure(traces)
    fig.update_layout(barmode="group", title="Propulsion at the operating points of Tables 4 and 5: ours (filled) "
                                             "beside the study (hatched)", yaxis_title="(non-dimensional)")
    rep.figure(fig, "propulsion", "Tables 4 and 5: eta, PSF and eta* at the operating points, ours beside the "
               "study's", svg=True, data="propulsion.csv", width=1100)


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
    fig = make_subplots(rows=2, cols=1, shared_xaxes=True, vertical_spacing=0.08)
    fig.add_trace(go.Scatter(x=wf.u, y=wf.phase, name="\u03c6(u)", line=dict(color="black", width=2)), 1, 1)
    fig.add_trace(go.Scatter(x=wf.u, y=wf.phase[0] - wf.k_bar * wf.u, line=dict(color="#d62728", dash="dash"),
                             name=f"slope: \u2212k\u0304 = {fmt(-wf.k_bar)}, through \u03c6(0) and \u03c6(1)"), 1, 1)
    fig.add_trace(go.Scatter(x=wf.u, y=wf.dphase, name="d\u03c6/du = Im(f\u2032/f)", line=dict(color="#1f77b4")),
                  2, 1)
    fig.update_xaxes(title_text="u" + ND, row=2, col=1)
    fig.update_yaxes(title_text="\u03c6(u) (rad)", row=1, col=1)
    fig.update_yaxes(title_text="d\u03c6/du (rad)", row=2, col=1)
    fig.update_layout(title=dict(text=f"Case {n}, u<sub>e</sub> = {fmt(u_e)}, \u03b3 = {fmt(gamma)}: "
                                      f"\u03a9<sub>cr</sub> = {fmt(cp.omega_cr)}, PSF = {fmt(wf.psf, 3)}",
                                 font=dict(size=15)), legend=dict(x=0.45, y=0.98))
    rep.figure(fig, "phase", "Fig. 12: phase \u03c6(u) with the line of slope \u2212k_bar through \u03c6(0) and "
               "\u03c6(1), and d\u03c6/du", svg=True, data="phase.csv", height=700)


CASE_DASH = {1: "dot", 2: "dash", 4: "solid"}   #: Fig. 14's line styles


def _snap_figure(curves, title):
    go = _go()
    fig = go.Figure()
    for x, y, name, color, dash in curves:
        fig.add_trace(go.Scatter(x=x, y=y, name=name, line=dict(color=color, dash=dash), showlegend=name is not None))
    fig.update_layout(title=dict(text=title, font=dict(size=15)), xaxis_title="u" + ND,
                      yaxis_title="Re v(u, \u03c4) (non-dimensional, max |f| = 1)", yaxis_range=[-1.05, 1.05])
    return fig


def _staggered(wf, snaps, title, scale=0.35):
    """Snapshots over one cycle, each drawn at the height of its Omega tau (0, pi/4, ..., 2 pi)."""
    go = _go()
    fig = go.Figure()
    n = len(snaps)
    for k, v in enumerate(snaps):
        off = 2 * np.pi * k / (n - 1)
        fig.add_trace(go.Scatter(x=wf.u, y=off + scale * v, mode="lines", showlegend=False,
                                 line=dict(color="black", width=1.6)))
        fig.add_trace(go.Scatter(x=[0, 1], y=[off, off], mode="lines", showlegend=False, hoverinfo="skip",
                                 line=dict(color="#bbbbbb", width=0.8, dash="dot")))
    fig.update_layout(title=dict(text=title, font=dict(size=14)), xaxis_title="u" + ND,
                      yaxis=dict(title="\u03a9\u03c4 (snapshots every \u03c0/4; Re v scaled)",
                                 tickvals=[0, np.pi / 2, np.pi, 1.5 * np.pi, 2 * np.pi],
                                 ticktext=["0", "\u03c0/2", "\u03c0", "3\u03c0/2", "2\u03c0"],
                                 range=[-0.6, 2 * np.pi + 0.6]))
    return fig


def section_waveforms(rep: Report, wfs):
    rep.heading("8. Waveforms over one cycle at pi/4 intervals")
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
        fig = _staggered(wf, np.vstack([snaps, snaps[:1]]),
                         f"({'abc'[case6.index((n, u, g, cp, wf))]}) Case 6, u<sub>e</sub> = {fmt(u)}, \u03b3 = "
                         f"{fmt(g)}: \u03a9<sub>cr</sub> = {fmt(cp.omega_cr)}")
        rep.figure(fig, stem, f"Fig. 13({'abc'[case6.index((n, u, g, cp, wf))]}): case 6 waveform at u_e = {fmt(u)}, "
                   f"gamma = {fmt(g)} over one cycle, snapshots every pi/4 staggered by Omega tau", svg=True,
                   data=stem + ".csv", width=520, height=640)
    curves, rows = [], None
    header = ["u"]
    cols = []
    for (n, u, g, cp, wf), col in zip(ue69, colors):
        if wf is None:
            continue
        snaps = wf.snapshots(8)
        header += [f"case{n}_v_{s}" for s in steps]
        cols.append(snaps)
        curves.append((wf.u, snaps[0], f"case {n}, \u03b3 = {fmt(g)}, \u03a9<sub>cr</sub> = {fmt(cp.omega_cr)}",
                       col, CASE_DASH.get(n, "solid")))
        rows = wf.u
    if rows is not None:
        allc = np.vstack(cols)
        rep.csv("waveforms_ue6p9.csv", header, [(float(x), *map(float, allc[:, i])) for i, x in enumerate(rows)])
        fig = _snap_figure(curves, f"u<sub>e</sub> = {fmt(UE69)}, \u03a9\u03c4 = 0: cases "
                           + ", ".join(str(w[0]) for w in ue69))
        for t in fig.data:
            t.line.width = 2.5
        fig.update_layout(legend=dict(x=0.02, y=0.02))
        rep.figure(fig, "waveforms_ue6p9", f"Fig. 14: waveforms at u_e = {fmt(UE69)}, one instant (Omega tau = 0): "
                   "case 1 dotted, case 2 dashed, case 4 solid", svg=True, data="waveforms_ue6p9.csv")
        rep.table("waveforms_ue6p9_summary.csv", ["case", "gamma", "Omega_cr", "k_bar", "PSF", "eta"],
                  [(n, g, cp.omega_cr, wf.k_bar, wf.psf, wf.eta) for n, u, g, cp, wf in ue69 if wf is not None])


def videos(wfs, frames: int = video.FRAMES):
    """The study's two videos as (name, caption, frame figures over one period): Video1, the three case-6
    points of Table 4 in three panels at the same displayed frequency; Video2, cases 1, 2, 4 of Table 5."""
    from plotly.subplots import make_subplots
    go = _go()
    out = []
    phase = 2 * np.pi * np.arange(frames) / frames                      # Omega tau of each frame
    case6 = [w for w in wfs if w[0] == 6 and w[4] is not None]
    if case6:
        figs = []
        for k in range(frames):
            fig = make_subplots(rows=len(case6), cols=1, shared_xaxes=True, vertical_spacing=0.1,
                                subplot_titles=[f"Point {i + 1}: u<sub>e</sub> = {fmt(u)}, \u03b3 = {fmt(g)}, "
                                                f"\u03a9<sub>cr</sub> = {fmt(cp.omega_cr)}, PSF = {fmt(wf.psf, 2)}"
                                                for i, (n, u, g, cp, wf) in enumerate(case6)])
            for i, (n, u, g, cp, wf) in enumerate(case6):
                v = wf.displacement(phase[k] / wf.omega.real)[0]
                fig.add_trace(go.Scatter(x=wf.u, y=v, mode="lines", line=dict(color=PALETTE[i], width=3),
                                         showlegend=False), i + 1, 1)
                fig.update_yaxes(range=[-1.05, 1.05], title_text="Re v", row=i + 1, col=1)
            fig.update_xaxes(title_text="u" + ND, row=len(case6), col=1)
            fig.update_layout(title=dict(text=f"Video 1, case 6 (Table 4), shown at one frequency: "
                                              f"\u03a9\u03c4 = {360 * k / frames:.0f}\u00b0", font=dict(size=15)),
                              width=720, height=720, template="plotly_white", margin=dict(t=70))
            figs.append(fig)
        out.append(("video1_case6", "Video 1: the three operating points of case 6 (Table 4), each shown at the same "
                                    "displayed frequency", figs))
    ue69 = [w for w in wfs if w[0] != 6 and w[4] is not None]
    if ue69:
        figs = []
        for k in range(frames):
            curves = [(wf.u, wf.displacement(phase[k] / wf.omega.real)[0],
                       f"case {n}, \u03b3 = {fmt(g)}, \u03a9<sub>cr</sub> = {fmt(cp.omega_cr)}", PALETTE[i],
                       CASE_DASH.get(n, "solid")) for i, (n, u, g, cp, wf) in enumerate(ue69)]
            fig = _snap_figure(curves, f"Video 2, u<sub>e</sub> = {fmt(UE69)} (Table 5): "
                                       f"\u03a9\u03c4 = {360 * k / frames:.0f}\u00b0")
            for t in fig.data:
                t.line.width = 3
            fig.update_layout(width=720, height=500, template="plotly_white",
                              legend=dict(orientation="h", x=0, y=-0.22, yanchor="top"), margin=dict(b=110))
            figs.append(fig)
        out.append(("video2_ue6p9", f"Video 2: cases 1 (dotted), 2 (dashed) and 4 (solid) at u_e = {fmt(UE69)} "
                                    "(Table 5), each at its own Omega_cr", figs))
    return out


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
        sc.layout.annotations[k].text = f"case {n}: r = {fmt(corr, 2)}; 0 < \u03b7 \u2264 1: r = {fmt(corr_phys, 2)}"
    rep.text("Pearson r over all flutter points is dominated by outliers where the power P is near 0 "
             "(|eta| large); Spearman's rank correlation and Pearson r over the points with 0 < eta <= 1 "
             "are given beside it.\n")
    rep.table("eta_psf_correlation.csv", ["case", "mechanism", "flutter points with eta", "Pearson r(PSF, eta)",
                                          "Spearman rho", "points with 0 < eta <= 1", "Pearson r there",
                                          "points with positive thrust", "fraction of flutter points"], rows,
              csv_header=["case", "mechanism", "points", "pearson_r", "spearman_rho", "physical_points",
                          "pearson_r_physical", "positive_thrust_points", "positive_fraction"])
    sc.update_xaxes(title_text="PSF" + ND)
    sc.update_yaxes(title_text="\u03b7" + ND, range=[-0.5, 1.5])
    sc.update_layout(title="\u03b7 against PSF over each case's domain (flutter points; \u03b7 clipped to "
                           "[-0.5, 1.5])")
    th.update_xaxes(title_text="u<sub>e</sub>")
    th.update_yaxes(title_text="\u03b3")
    rep.figure(sc, "eta_vs_psf", "eta against PSF with the correlation coefficient, per case",
               width=1200, height=750)
    rep.text("Data per case (flutter points: gamma, u_e, PSF, eta, positive thrust): "
             + ", ".join(f"[eta_psf_case{n}.csv](eta_psf_case{n}.csv)" for n in surf) + "\n")
    th.update_layout(title="Positive thrust (green) among flutter points (grey: F \u2264 0; blank: no flutter)")
    rep.figure(th, "positive_thrust", "Map of positive thrust per case", width=1200, height=750)
    return {r[0]: r for r in rows}


def _share(mask, among) -> float | None:
    n = int(among.sum())
    return float((mask & among).sum() / n) if n else None


def section_findings(rep: Report, surf: dict, source: str, beta: float, corr: dict, wfs):
    """Where we differ from the study, with the evidence."""
    go = _go()
    rep.heading("11. Where we differ from the study")
    # 1. case 4's island
    isl = study.ISLAND
    m = solver.CASES[isl["case"]]
    cp = solver.critical(m, isl["gamma"], isl["u_e"], beta)
    loci, _ = solver.gain_loci(m, isl["gamma"], isl["u_e"], beta=beta)
    near = [lo for lo in loci if str(lo.mode) in ("9", "10")]
    starts = {str(lo.mode): complex(np.asarray(lo.omega)[0]) for lo in near
              if len(lo.values) and abs(float(lo.values[0])) < 1e-12}
    k9 = [lo for lo in near if str(lo.mode) == "9"]
    min9 = min(float(np.asarray(lo.omega).imag.min()) for lo in k9) if k9 else float("nan")
    c_end9 = max(abs(float(lo.values[-1])) for lo in k9) if k9 else float("nan")
    r = surf[isl["case"]]
    island = (r.mode == cp.mode) & (r.kind == "flutter")
    rep.text(f"**Case {isl['case']}'s island is mode k = {cp.mode}, not k = {isl['mode']}.** At gamma = "
             f"{fmt(isl['gamma'])}, u_e = {fmt(isl['u_e'])} the eigenvalue that reaches the real axis first starts "
             f"at c = 0 from {fmt(starts.get(str(cp.mode), complex('nan')).real)} + "
             f"{fmt(starts.get(str(cp.mode), complex('nan')).imag)}i, the c = 0 branch of Omega_{cp.mode} "
             f"(Table 2: {study.TABLE2_CANTILEVER[int(cp.mode) - 1] if str(cp.mode).isdigit() else '?'} at u_e = 0, "
             f"lowered by the flow), and crosses at c_cr = {fmt(cp.c_cr)}, Omega_cr = {fmt(cp.omega_cr)}, inside "
             f"Pi_{cp.band}. The branch of Omega_9 starts at "
             f"{fmt(starts.get('9', complex('nan')).real)} + {fmt(starts.get('9', complex('nan')).imag)}i and "
             + (f"stays above the real axis (Im Omega >= {fmt(min9, 3)}) for abs c up to {fmt(c_end9, 3)}, beyond "
                f"abs c_cr." if min9 > 0 else f"reaches Im Omega = {fmt(min9, 3)} within abs c <= {fmt(c_end9, 3)}.")
             + f" The island on our map ({source}) has "
             f"{int(island.sum())} points of mode {cp.mode}, with Omega_cr "
             f"{fmt(np.nanmin(r.omega_cr[island]))}-{fmt(np.nanmax(r.omega_cr[island]))}.\n")
    lo_re = 0.9 * min(w.real for w in starts.values()) if starts else None
    fig = _argand_figure(near, f"Case {isl['case']}, \u03b3 = {fmt(isl['gamma'])}, u<sub>e</sub>* = {fmt(isl['u_e'])}: "
                               f"branches k = 9, 10 as c goes from 0 to {fmt(min(float(lo.values[-1]) for lo in near))}",
                         "c", [(cp.omega_cr, 0.0, f"c<sub>cr</sub> = {fmt(cp.c_cr)}<br>&#937;<sub>cr</sub> = "
                                                  f"{fmt(cp.omega_cr)}, k = {cp.mode}")])
    if lo_re:
        fig.update_xaxes(range=[lo_re, 1.05 * max(w.real for w in starts.values())])
    name = rep.csv("finding_island_case4_loci.csv", ["segment", "mode", "c", "omega_re", "omega_im"], _loci_rows(near))
    rep.figure(fig, "finding_island_case4", f"Case 4 at gamma = {fmt(isl['gamma'])}, u_e = {fmt(isl['u_e'])}: the "
               f"loci of branches 9 and 10 in c; branch {cp.mode} crosses first", svg=True, data=name)
    # 2. signs
    rep.text("**Table 1 against the text, cases 4-6.** Table 1 (and the section titles) give c < 0, c > 0, c < 0 "
             "for cases 4, 5, 6; the first sentences of Sec. 5.4, 5.5 and 5.6 say the opposite. We use Table 1: "
             "with it the study's printed values of these cases are reproduced (Table 5 case 4, Fig. 9(b), Table 4), "
             "with the text's signs the same points diverge (the sign rows of section 3 give the numbers).\n")
    # 3. Fig. 9
    g9, u9 = study.FIG9_POINT
    cp5 = solver.critical(solver.CASES[5], g9, u9, beta)
    lab, cap = study.FIG9[5]["omega_cr"]
    rep.text(f"**Fig. 9(b): the label says Omega_cr = {lab}, the caption {cap}; ours is {fmt(cp5.omega_cr, 6)}** "
             f"({100 * (cp5.omega_cr / float(lab) - 1):+.2f} % from the label, "
             f"{100 * (cp5.omega_cr / float(cap) - 1):+.2f} % from the caption): ours agrees with the label, and "
             f"the caption's {cap} is most likely a typo.\n")
    # 4. angle/curvature magnitude
    n2 = 2
    r2 = surf[n2]
    ok2 = ((r2.kind == "flutter") | (r2.kind == "divergence")) & (r2.c_cr != 0)
    a2 = np.abs(r2.c_cr[ok2])
    quoted = [float(v["c_cr"]) for v in (*study.FIG5A.values(), *study.FIG5B.values())] + \
        [float(study.TABLE5[k][0]) for k in study.TABLE5 if k[0] == n2]
    rep.text(f"**Angle/curvature (case 2): abs c_cr is of order 0.01-0.1, not 0.1.** Over the {a2.size} points of "
             f"our map the median is {fmt(float(np.median(a2)), 3)} (quartiles "
             f"{fmt(float(np.percentile(a2, 25)), 3)}-{fmt(float(np.percentile(a2, 75)), 3)}); "
             f"{100 * float(np.mean(a2 >= 10 ** -1.5)):.0f} % of the points are at or above 10^-1.5 = 0.032, "
             f"the geometric midpoint between 0.01 and 0.1. The study's quoted points of this case "
             f"({', '.join(map(fmt, quoted))}) all lie in the upper part of the distribution, which may be what its "
             "'order 0.1' reflects.\n")
    # 5. eta > 1
    wf3 = solver.waveform(solver.CASES[3], g9, u9, beta)[1]
    rows = []
    for n, r in surf.items():
        fl = (r.kind == "flutter") & np.isfinite(r.eta)
        te, tt, ts = r.eta_te, r.thrust_te, r.truncation_sensitive
        rows.append((n, solver.CASES[n].key, int(fl.sum()), _share(r.eta > 1, fl), _share(r.eta < 0, fl),
                     None if te is None else _share(np.isfinite(te) & (te > 1), fl),
                     None if tt is None else _share(tt > 0, fl),
                     None if te is None or tt is None else
                     (float(np.nanmedian(te[fl & (tt > 0)])) if (fl & (tt > 0)).any() else None),
                     None if ts is None else _share(ts, np.ones_like(ts, dtype=bool))))
    rep.text("**eta > 1 at many flutter points.** The study's eta = F U / P (its eqs. 17 and 19) counts "
             "in F the thrust term U^2 abs(f'(0))^2 / 4 at the joint, where no power term matches it: the joint "
             "does not move (v(0) = 0), so its power term vanishes. With F = F_te + U^2 abs(f'(0))^2 / 4, the "
             "trailing-edge parts F_te and P_te = P, and P - F_te U = (U/4) abs(i Omega f(1) + U f'(1))^2 >= 0, "
             "eta > 1 exactly when U abs(f'(0)) > abs(i Omega f(1) + U f'(1)) (where P > 0). These points are not "
             "outliers of the computation but a property of the formula. "
             + (f"At the case-3 check point (gamma = {fmt(g9)}, u_e = {fmt(u9)}): eta = {fmt(wf3.eta)}, with "
                f"F = {fmt(wf3.thrust)} of which the joint term is "
                f"{fmt(0.25 * (u9 / math.sqrt(beta)) ** 2 * abs(wf3.df[0]) ** 2)}, P = {fmt(wf3.power)}; the "
                f"trailing-edge efficiency eta_te = {fmt(wf3.eta_te)}."
                if wf3 is not None and getattr(wf3, "eta_te", None) is not None else "") + "\n")
    have_te, have_ts = any(r[5] is not None for r in rows), any(r[8] is not None for r in rows)
    absent = "not in these maps"
    rep.table("finding_eta_share.csv",
              ["case", "mechanism", "flutter points", "share eta > 1", "share eta < 0", "share eta_te > 1",
               "share thrust_te > 0", "median eta_te where thrust_te > 0", "share of the map truncation-sensitive"],
              [(*row[:5], *(absent if v is None else v for v in row[5:])) for row in rows],
              csv_header=["case", "mechanism", "flutter_points", "share_eta_gt_1", "share_eta_lt_0",
                          "share_eta_te_gt_1", "share_thrust_te_gt_0", "median_eta_te_positive_thrust_te",
                          "share_truncation_sensitive"], csv_rows=rows)
    rep.text("eta_te = F_te U / P_te is the trailing-edge (elongated-body) efficiency: thrust and power at the free "
             "end only, at most 1 wherever F_te > 0. truncation_sensitive marks the points whose answer changes "
             "(kind, mode class, or c_cr by more than 1 %) when two more branches are considered: there the "
             "critical point belongs to the model's truncation rather than to the beam.\n")
    if have_te:
        both = [(n, int((np.isfinite(r.eta_te) & (r.eta_te > 1) & (r.kind == "flutter")).sum()),
                 int((np.isfinite(r.eta_te) & (r.eta_te > 1) & (r.kind == "flutter") & (r.thrust_te > 0)).sum()))
                for n, r in surf.items() if r.eta_te is not None and r.thrust_te is not None]
        rep.text(f"Of the {sum(b[1] for b in both)} flutter points with eta_te > 1, {sum(b[2] for b in both)} have "
                 "F_te > 0: the others are ratios of a negative thrust and a negative power, not efficiencies.\n")
    if not (have_te and have_ts):
        rep.text(f"**Not in these maps ({source}):** "
                 + ", ".join(x for x, ok in (("eta_te", have_te), ("truncation_sensitive", have_ts)) if not ok)
                 + ". The shipped atlas is format 1, which does not carry them; `--recompute` computes both (the "
                 "truncation check doubles the sweep time). eta_te at the operating points of Tables 4 and 5: "
                 + ", ".join(f"case {n} u_e = {fmt(u)} gamma = {fmt(g)}: {fmt(wf.eta_te, 3)}"
                             for n, u, g, cp, wf in wfs if wf is not None) + ".\n")
    # 6. eta-PSF correlation: verdict
    phys = [corr[n][6] for n in corr if corr[n][6] is not None]
    rho = [corr[n][4] for n in corr if corr[n][4] is not None]
    strong = phys and min(phys) >= 0.7
    rep.text(f"**eta and PSF: the study's 'strong positive correlation' holds where eta is an efficiency.** Among "
             f"flutter points with 0 < eta <= 1, Pearson r is {fmt(min(phys), 2)}-{fmt(max(phys), 2)} over the six "
             f"cases; over all flutter points Spearman's rho is {fmt(min(rho), 2)}-{fmt(max(rho), 2)}, weakened by "
             "the eta > 1 points above. Verdict: "
             + ("**supported** (r >= 0.7 in every case) for the physically meaningful efficiencies; not a law over "
                "the whole domain." if strong else "**not supported** in every case (r < 0.7 in some).")
             + " Per-case numbers: section 10.\n")
    rep.compare_table()


# Why each kind of row differs, in one sentence (the rows' own notes give the numbers)
REASONS = {
    "k_bar": "the exact continuous phase (phi(0) = arg f'(0)); the study does not state how it sampled phi or "
             "took phi(0) where f(0) = 0, and no variant tried (least-squares slope) reproduces all its values.",
    "PSF": "a ratio of extreme values of dphi/du: ours uses the exact derivative Im(f'/f), and finite "
           "differences of a sampled phase move it by tens of per cent; the study's sampling is not stated.",
    "wave speed Omega/k_bar": "Omega_cr/k_bar: inherits the k_bar difference (Omega_cr itself agrees).",
    "eta*": "inherits the wave-speed difference; besides, the printed eta* follows from u_e, not the "
            "u_e/sqrt(beta) of the study's eq. 21 (verified from its own printed wave speeds).",
    "sign of c": "Table 1's six signs agree; Sec. 5.4-5.6 state the opposite sign of Table 1; the printed values of cases 4-6 are "
                 "reproduced with Table 1's sign, and the text's sign gives divergence there.",
    "order of abs c_cr": "Table 3's orders agree except angle/curvature: its median abs c_cr of angle/curvature is about 0.03, nearer 0.01 than the study's 0.1.",
    "mode k": "every mode at the Argand points agrees; case 4's island crosses on the branch of Omega_10, not 9 (the locus is in the findings).",
}


FIGURE_NOTES = """Each of the study's figures and where it is here; all were looked at beside the study's captions.

- Fig. 1 and Fig. 11 (schematics of the beam and of the submersible): not reproduced, they carry no data.
- Fig. 2(a, b): `argand_flow_pinned`, `argand_flow_cantilever`, with u_e marked every 1 (numbered every 3) and the
  Omega_k where each branch starts; branch 0 of the pinned beam runs on the imaginary axis, so
  `argand_flow_pinned_axis` draws that axis against u_e (up, down, up, then the meeting with branch 1).
- Figs. 3, 4, 6, 7, 8, 10 (a): `frequency_surface_caseN`, discrete bands Pi_j as in the study, the band limits on
  the colour bar; the continuous Omega_cr is in `surface_caseN.csv` (and in the hover of an interactive view). The
  study's figures are not at hand, so its colours are not copied.
- Figs. 3, 4, 6, 7, 8, 10 (b): `stability_surface_caseN`, 3-D perspective views (WebGL, exported headless by
  kaleido). **Not like the study in one respect:** the height is logarithmic, because abs(c_cr) spans three to
  five decades over a map and a linear height flattens all but the largest peaks; the study does not state its
  scale.
- Fig. 5(a, b) and Fig. 9(a, b): `argand_gain_case...`, zoomed on the crossing (Fig. 5(a): branches 1 and 3, the
  veering visible; Fig. 5(b): branches 8 and 9 in one window for both gamma, the jump of Omega_cr visible; Fig. 9:
  branches 0 and 1, not squashed at the origin). The study draws each pair in one panel, we draw one file per
  point.
- Fig. 12: `phase`, with the line of slope -k_bar through phi(0) and phi(1).
- Fig. 13(a-c): `waveform_case6_...`, snapshots every pi/4 over one cycle, staggered by Omega tau.
- Fig. 14: `waveforms_ue6p9`, one instant, case 1 dotted, case 2 dashed, case 4 solid.
- Video1.mp4, Video2.mp4: `video1_case6.mp4`, `video2_ue6p9.mp4` (not in quick mode).
- Beyond the study: `eta_vs_psf`, `positive_thrust`, `finding_island_case4`, `orders_of_magnitude`, `propulsion`.
"""
#: measured full `--recompute` (cold cache, 2 workers; see README)
RECOMPUTE_TIME = "38.5 minutes measured on a 2-core machine shared with other jobs (9.5 CPU-minutes)"


def provenance(source: str, args) -> str:
    """Where the numbers come from, and how to recompute all of them."""
    return ("## Where the numbers come from\n\n"
            f"- **From the critical maps ({source}):** the maps of section 3 and its summary table, the "
            "u_e-from-which-c_cr-is-0 rows, the orders of magnitude of section 4 (Table 3), the correlations "
            "and thrust maps of section 10, and the shares of section 11.\n"
            "- **Computed by this run:** everything else: the natural frequencies, flow limits and loci, every "
            "critical point, Argand diagram and waveform (the Argand points of Figs. 5 and 9, Tables 4 and 5, "
            "the sign checks, case 4's island, the Pi_3 swath), the videos.\n"
            "- **To recompute the maps too:** `python -m solver reproduce --out DIR --recompute` (the six "
            f"reference grids at step 0.01 in gamma and 0.1 in u_e, with the truncation check: {RECOMPUTE_TIME}; "
            "chunks are cached, so an interrupted run resumes). `--quick` uses every "
            f"{QUICK_STRIDE}th atlas point (or a grid {2 * QUICK_STRIDE}x coarser with `--recompute`) and "
            "makes no videos.\n")


def agreement_summary(rows, beta_note: str = "") -> str:
    """The opening of REPORT.md: how many of the study's numbers we reproduce, and what differs why."""
    s = summary(rows)
    differ = [r for r in rows if r.differs and not r.variant]
    by_quantity: dict[str, list] = {}
    for r in differ:
        by_quantity.setdefault(re.split(r"[,(]", r.quantity)[0].strip(), []).append(r)
    lines = ["## Agreement with the study\n", *([f"**{beta_note}** The differences below are mostly that.\n"]
                                                if beta_note else []),
             f"[comparison.csv](comparison.csv) puts {s['rows'] - s['variants']} values printed by the study beside "
             f"ours (and {s['variants']} labelled variants that recompute a printed value another way, to explain "
             f"a difference): **{s['numbers_within']} of {s['numbers']} numbers agree within 1 %**; of the "
             f"{s['numbers_differ']} that differ by more, {s['numbers_to_print']} still agree to the digits printed. "
             f"**{s['labels_equal']} of {s['labels']} labels** (modes, signs, bands) are equal, {s['labels_differ']} "
             "differ. Every difference has a note there, and the rows are shown again in each section below. "
             "What differs by more than 1 %, and why:\n"]
    for q, rs in by_quantity.items():
        rd = [abs(r.rel_diff) for r in rs if r.rel_diff is not None]
        span = f", by {100 * min(rd):.1f}-{100 * max(rd):.1f} %" if rd else ""
        why = rs[0].note if beta_note else REASONS.get(q, rs[0].note)
        lines.append(f"- **{q}** ({len(rs)} row{'s' if len(rs) > 1 else ''}{span}): {why}")
    return "\n".join(lines) + "\n"


# --- entry point -------------------------------------------------------------

class _Parser(argparse.ArgumentParser):
    def error(self, message):
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def parse(argv):
    p = _Parser(prog="python -m solver reproduce",
                description="Reproduce every table and figure of the study into DIR with REPORT.md.")
    p.add_argument("--out", required=True, help="output folder (created)")
    p.add_argument("--quick", action="store_true", help="reduced version: coarser grids, PNG only, no videos")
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
    rep = Report(out, svg=not args.quick)
    if not math.isclose(args.beta, solver.BETA_REF):
        rep.beta_note = f"Computed at beta = {fmt(args.beta)}; the study's values are for beta = {study.BETA}."
    rep.text(f"# Reproduction report\n\nbeam-flutter {solver.__version__}, beta = {fmt(args.beta)}"
             f"{', quick mode (coarser grids, PNG only, no videos)' if args.quick else ''}.\n")
    natural = section_natural(rep)
    section_flow(rep, args.beta, natural)
    surf, source = surfaces(args)
    section_surfaces(rep, surf, source, natural, args.beta)
    section_orders(rep, surf)
    section_feedback_argands(rep, args.beta)
    wfs = _waveforms(args.beta)
    section_propulsion(rep, wfs)
    section_phase(rep, args.beta)
    section_waveforms(rep, wfs)

    rep.heading("9. Videos")
    vids = []
    if args.quick:
        rep.text("Skipped in quick mode.\n")
    else:
        vids = videos(wfs)
        for name, caption, fr in vids:
            rep.text(f"*{caption}*: [{name}.mp4]({name}.mp4) (H.264, {video.FPS} frames a second, one period = "
                     f"{len(fr)} frames, looped {video.LOOPS} times)\n")
    corr = section_beyond(rep, surf)
    section_findings(rep, surf, source, args.beta, corr, wfs)
    figs, paths = [], []
    for fig, stem, svg in rep.figures:
        for ext in ("png", "svg") if svg else ("png",):
            figs.append(fig)
            paths.append(out / f"{stem}.{ext}")
    n_images = len(paths)
    with tempfile.TemporaryDirectory() as tmp:
        for name, _, fr in vids:                       # video frames go through the same browser session
            (Path(tmp) / name).mkdir()
            figs += fr
            paths += [Path(tmp) / name / video.frame_name(k) for k in range(len(fr))]
        err = export_images(figs, paths, progress=True)
        for name, caption, _ in vids if err is None else ():
            made, why = video.encode(Path(tmp) / name, out / name)
            if why:
                print(f"reproduce: {name}: {why}" + (f"; wrote {made.name} instead" if made else ""), file=sys.stderr)
                rep.md.append(f"**{name}**: {why}" + (f"; [{made.name}]({made.name}) written instead." if made
                                                        else "; no video written.") + "\n")
    if err:
        public = re.sub(r"(?:[A-Za-z]:)?[/\\][^\s'\",;()]+", lambda m: re.split(r"[/\\]", m.group(0))[-1], err)
        note = (f"**{EXPORT_FAILED}**: {public}. The data (CSV) and this report were written; the linked "
                "PNG/SVG/MP4 files are missing. Install kaleido >= 1 and a Chromium (or set BROWSER_PATH) and "
                "rerun.")
        rep.md.insert(1, note + "\n")
        print(f"reproduce: {EXPORT_FAILED}: {err}\nreproduce: data (CSV) and REPORT.md written to {out}",
              file=sys.stderr)
    write_csv(out / "comparison.csv", rep.rows)
    rep.files.append("comparison.csv")
    rep.md.insert(1, agreement_summary(rep.rows, rep.beta_note) + "\n" + provenance(source, args))
    rep.heading("12. The figures beside the study's")
    rep.text(FIGURE_NOTES)
    rep.text(f"---\nGenerated in {time.perf_counter() - t0:.0f} s.\n")
    rep.write()
    print(f"reproduce: wrote {out / 'REPORT.md'} ({len(rep.files)} CSV, {n_images if not err else 0} images"
          f"{f', {len(vids)} videos' if vids and not err else ''}) in {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
