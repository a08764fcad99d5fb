"""Sections 2 and 5 of the report: Argand diagrams, the loci of Omega in the complex plane.

Section 2: the flow limits at c = 0 and the loci in u_e (the study's Fig. 2); section 5: the loci in
the gain c at the study's points (Figs. 5 and 9), each zoomed on its crossing of the real axis.
"""
from __future__ import annotations

import numpy as np

import solver

from . import study, style
from .document import Report, fmt, mode_name

FLOW_UE_MAX = {"pinned": 15.0, "cantilever": 20.0}
FLOW_BRANCHES_SHOWN = {"pinned": 3, "cantilever": 4}               # loci of branches <= this
FEEDBACK_ARGANDS = (*((2, g, u) for g, u in (*study.FIG5A, *study.FIG5B)),
                    *((n, *study.FIG9_POINT) for n in study.FIG9))  # case, gamma, u_e
#: branches each zoom must show: Fig. 5(a)'s veering pair, Fig. 5(b)'s k = 8 and 9 (the jump of Omega_cr
#: between gamma = 0.69 and 0.70 in the same window), Fig. 9's k = 0 and k = 1
ZOOM_MODES = {(2, 0.2, 8.87): ("1", "3"), (2, 0.2, 8.93): ("1", "3"), (2, 0.69, 10.6): ("8", "9"),
              (2, 0.70, 10.6): ("8", "9"), (3, 0.85, 5.0): ("0", "1"), (5, 0.85, 5.0): ("0", "1")}
PARAM = {"u_e": "u_e", "c": "c"}   #: the parameter along a locus, a key of style.SYM


def band_of(natural: np.ndarray, omega: float) -> int:
    """Frequency band j of omega: Omega_{j-1} < omega <= Omega_j (Pi_1 = (0, Omega_1]); natural is
    Omega_0..Omega_10 (pinned, Omega_0 = 0) or Omega_1..Omega_10 (cantilever)."""
    natural = np.asarray(natural, dtype=float)
    j = int(np.searchsorted(natural, omega, side="left"))
    return j if natural[0] == 0 else j + 1


def _branch_max(mode: str) -> int:
    try:
        return max(int(p) for p in str(mode).split("-"))
    except ValueError:
        return 10 ** 6


def loci_rows(loci):
    """The CSV rows of loci: (segment, mode, parameter value, Re Omega, Im Omega)."""
    rows = []
    for k, lo in enumerate(loci):
        for v, w in zip(lo.values, np.asarray(lo.omega, dtype=complex)):
            rows.append((k, lo.mode, float(v), float(w.real), float(w.imag)))
    return rows


def _starts(lo) -> bool:
    """Whether the locus starts at the parameter's 0 (u_e = 0 or c = 0): at a natural frequency."""
    return len(lo.values) > 0 and abs(float(lo.values[0])) < 1e-12


def argand_figure(loci, title, param, marks=(), ticks=None, start_labels=None, xrange=None, yrange=None,
                  size=(7.6, 5.2)):
    """Loci in the complex Omega plane.  ticks: parameter values marked along every locus (numbered every
    3rd); start_labels: {mode: text} written under each branch's start (c = 0 or u_e = 0); marks:
    (Re, Im, text) of the critical points, with the text placed on the side of the window with room."""
    fig = style.figure(*size)
    ax = fig.add_subplot()
    seen, labelled = set(), []
    for lo in loci:
        w = np.asarray(lo.omega, dtype=complex)
        if w.size == 0:
            continue
        col = style.branch_colour(lo.mode)
        ax.plot(w.real, w.imag, color=col, ls="--" if "-" in str(lo.mode) else "-",
                label="_" if lo.mode in seen else f"k = {lo.mode}")
        seen.add(lo.mode)
        vals = np.asarray(lo.values, dtype=float)
        if _starts(lo):
            ax.plot(w.real[0], w.imag[0], "o", mfc="white", mec=col, mew=1.6, ms=7, zorder=4)
            if start_labels and lo.mode in start_labels:
                labelled.append((w[0], start_labels[lo.mode], col))
        if ticks is not None and len(vals) > 1:
            o = np.argsort(vals)
            tv = [t for t in ticks if vals.min() <= t <= vals.max()]
            if tv:
                xr, xi = np.interp(tv, vals[o], w.real[o]), np.interp(tv, vals[o], w.imag[o])
                ax.plot(xr, xi, "o", color=col, ms=3, zorder=3)
                for t, x, y in zip(tv, xr, xi):
                    if round(t) % 3 == 0:
                        ax.annotate(f"{t:g}", (x, y), xytext=(3, 3), textcoords="offset points", fontsize=7,
                                    color=col, annotation_clip=True)
    ax.axhline(0, **style.AXIS_LINE)
    if xrange:
        ax.set_xlim(*xrange)
    if yrange:
        ax.set_ylim(*yrange)
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    if labelled and min(w.imag for w, _, _ in labelled) < y0 + 0.06 * (y1 - y0):
        y0 -= 0.06 * (y1 - y0)                   # room under the labels of the branches starting on the axis
        ax.set_ylim(y0, y1)
    for w, text, col in labelled:                # beside the start, on the side of the window with room
        right = w.real < x0 + 0.85 * (x1 - x0)
        ax.annotate(text, (w.real, w.imag), xytext=(6 if right else -6, -6), textcoords="offset points",
                    ha="left" if right else "right", va="top", color=col, fontsize=10, annotation_clip=True,
                    bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.8), zorder=5)
    for x, y, text in marks:
        ax.plot([x], [y], ls="none", **style.CRITICAL)
        left = x > 0.5 * (x0 + x1)                 # the text on the side of the window with room
        ax.annotate(text, (x, y), xytext=(-30 if left else 30, 40 if y < 0.6 * y1 + 0.4 * y0 else -40),
                    textcoords="offset points", ha="right" if left else "left", va="center", fontsize=9,
                    multialignment="left",
                    arrowprops=dict(arrowstyle="->", color="black", lw=0.8),
                    bbox=dict(boxstyle="round,pad=0.3", fc="white", ec="#999999", alpha=0.9), zorder=6)
    ax.set_title(title, loc="left")
    ax.set_xlabel(style.label("Re_Omega"))
    ax.set_ylabel(style.label("Im_Omega", words=", < 0 grows"))
    if seen:
        handles, names = ax.get_legend_handles_labels()
        order = sorted(range(len(names)), key=lambda i: style.branch_rank(names[i][4:]))
        fig.legend([handles[i] for i in order], [names[i] for i in order], loc="outside right upper",
                   title=f"branch (along {style.SYM[PARAM[param]]})")
    return fig


def axis_figure(loci):
    """Branches on the imaginary axis (Re Omega = 0) of the c = 0 loci: Im(Omega) against u_e."""
    fig = style.figure(7.2, 4.4)
    ax = fig.add_subplot()
    seen = set()
    for lo in loci:
        w, v = np.asarray(lo.omega, dtype=complex), np.asarray(lo.values, dtype=float)
        on = np.abs(w.real) < 1e-9
        if lo.on_axis and on.sum() > 1:
            ax.plot(v[on], w.imag[on], lw=2.2, color=style.branch_colour(lo.mode),
                    ls="--" if "-" in str(lo.mode) else "-", label="_" if lo.mode in seen else f"k = {lo.mode}")
            seen.add(lo.mode)
    ax.set_title(r"Pinned beam, $c$ = 0: branches on the imaginary axis", loc="left")
    ax.set_xlabel(style.label("u_e"))
    ax.set_ylabel(style.label("Im_Omega", words=r" at $\mathrm{Re}(\Omega)$ = 0"))
    if seen:
        ax.legend(title="branch")
    return fig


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
        rep.csv(name, ["segment", "mode", "u_e", "omega_re", "omega_im"], loci_rows(loci))
        fl = limits[bc]
        first = 0 if bc == "pinned" else 1
        labels = {str(k): rf"$\Omega_{{{k}}}$" for k in range(first, FLOW_BRANCHES_SHOWN[bc] + 1)}
        w_all = np.concatenate([np.asarray(lo.omega) for lo in shown])
        top = float(natural[bc][FLOW_BRANCHES_SHOWN[bc] - first]) * 1.08
        panel = "a" if bc == "pinned" else "b"

        def draw(shown=shown, fl=fl, bc=bc, labels=labels, top=top, w_all=w_all, panel=panel):
            return argand_figure(
                shown, f"({panel}) {bc} beam without feedback ($c$ = 0), {style.SYM['u_e']} = 0-"
                       f"{fmt(FLOW_UE_MAX[bc])}\ndots every 1 in {style.SYM['u_e']}, numbered every 3",
                "u_e", ticks=np.arange(1, FLOW_UE_MAX[bc] + 0.5, 1.0), start_labels=labels,
                marks=[(fl.omega_cr, 0.0, f"{style.SYM['u_e_cr']} = {fmt(fl.u_e_cr)}\n"
                                          f"{style.SYM['Omega_cr']} = {fmt(fl.omega_cr)}, mode {fl.mode}")],
                xrange=(-0.03 * top, top),
                yrange=(min(-2.0, 1.1 * float(w_all.imag.min())), 1.1 * float(w_all.imag.max())))
        if bc == "pinned":
            rep.figure(lambda shown=shown: axis_figure(shown), "argand_flow_pinned_axis",
                       "Fig. 2(a), the imaginary axis: Im(Omega) against u_e of the branches while they are on the "
                       "axis (Re Omega = 0): branch 0 rises from Omega_0 = 0, falls and rises again, then meets the "
                       "descending branch 1 and leaves the axis as the coupled pair 0-1", svg=True, data=name)
        rep.figure(draw, f"argand_flow_{bc}",
                   f"Fig. 2({panel}): Argand diagram of the {bc} beam without feedback, "
                   f"branches k = {first}-{FLOW_BRANCHES_SHOWN[bc]}, u_e from 0 to {fmt(FLOW_UE_MAX[bc])} (markers "
                   "and numbers: u_e; open circles: the natural frequencies where each branch starts)",
                   svg=True, data=name)
    return limits


def zoom(loci, cp, margin=0.6, modes=()):
    """The loci worth seeing around a crossing: the window spans Omega_cr and the start of the crossing branch
    (and of any branch starting inside), with room around; returns (loci inside, x range, y range)."""
    if cp.omega_cr is None:
        return loci, None, None
    starts = {}
    for lo in loci:
        w = np.asarray(lo.omega, dtype=complex)
        if w.size and _starts(lo):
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


def critical_mark(cp, words: str):
    """The mark of a critical point on an Argand diagram in c: (Omega_cr, 0, its c_cr and Omega_cr)."""
    return (cp.omega_cr, 0.0, f"{style.SYM['c_cr']} = {fmt(cp.c_cr)}\n{style.SYM['Omega_cr']} = "
                              f"{fmt(cp.omega_cr)}, {words}")


def section_feedback_argands(rep: Report, beta: float):
    rep.heading("5. Argand diagrams with feedback (c from 0 past c_cr)")
    rows, figs, cps = [], [], {}
    for n, gamma, u_e in FEEDBACK_ARGANDS:
        m = solver.CASES[n]
        cp = cps[(n, gamma, u_e)] = solver.critical(m, gamma, u_e, beta)
        loci, _ = solver.gain_loci(m, gamma, u_e, beta=beta)
        rows.append((n, gamma, u_e, cp.c_cr, cp.omega_cr, cp.kind, cp.band, mode_name(cp), cp.branches))
        stem = f"argand_gain_case{n}_gamma{gamma:g}_ue{u_e:g}".replace(".", "p")
        name = rep.csv(stem + ".csv", ["segment", "mode", "c", "omega_re", "omega_im"], loci_rows(loci))
        marks = [critical_mark(cp, mode_name(cp))] if cp.c_cr is not None and cp.omega_cr is not None else []
        shown, xr, yr = zoom(loci, cp, modes=ZOOM_MODES.get((n, gamma, u_e), ()))

        def draw(shown=shown, marks=marks, xr=xr, yr=yr, n=n, gamma=gamma, u_e=u_e, cp=cp):
            return argand_figure(shown, f"Case {n}, {style.SYM['gamma']} = {fmt(gamma)}, "
                                        rf"$u_\mathrm{{e}}^*$ = {fmt(u_e)}: {mode_name(cp)}"
                                        "\n(zoomed on the crossing)", "c", marks,
                                 start_labels={lo.mode: f"k = {lo.mode}" for lo in shown}, xrange=xr, yrange=yr)
        figs.append((draw, stem, n, gamma, u_e, name))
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
    for draw, stem, n, gamma, u_e, name in figs:
        rep.figure(draw, stem, f"Case {n}, gamma = {fmt(gamma)}, u_e = {fmt(u_e)}", svg=True, data=name)
