"""Sections 7 and 8 of the report: the phase of the onset waveform (the study's Fig. 12) and the waveforms
over one cycle (Fig. 13, staggered snapshots; Fig. 14, one instant of three cases).
"""
from __future__ import annotations

import numpy as np

import solver

from . import study, style
from .document import Report, fmt

UE69 = next(iter(study.TABLE5))[1]                                 # Table 5's common u_e (6.9)
PHASE_POINT = study.FIG12_POINT                                    # case, u_e, gamma
CASE_DASH = {1: ":", 2: "--", 4: "-"}   #: Fig. 14's line styles: case 1 dotted, case 2 dashed, case 4 solid
RE_V = r"$\mathrm{Re}\,v(u, \tau)$" + style.ND + ", max |f| = 1"   #: the axis title of a displacement


def waveforms(beta):
    """(case, u_e, gamma, critical point, waveform) at the operating points of Tables 4 and 5."""
    pts = [*study.TABLE4, *study.TABLE5]                                # (case, u_e, gamma)
    return [(n, u, g, *solver.waveform(solver.CASES[n], g, u, beta)) for n, u, g in pts]


def phase_figure(wf, cp, n, u_e, gamma):
    """phi(u) with the line of slope -k_bar through phi(0) and phi(1), and dphi/du below it."""
    fig = style.figure(6.8, 6.0)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(wf.u, wf.phase, color="black", lw=2, label=r"$\varphi(u)$")
    top.plot(wf.u, wf.phase[0] - wf.k_bar * wf.u, color=style.BRANCH_COLOURS[3], ls="--",
             label=rf"slope $-\bar{{k}}$ = {fmt(-wf.k_bar)}, through $\varphi(0)$ and $\varphi(1)$")
    bottom.plot(wf.u, wf.dphase, color=style.BRANCH_COLOURS[0], label=r"$d\varphi/du = \mathrm{Im}(f'/f)$")
    top.set_ylabel(r"$\varphi(u)$ (rad)")
    bottom.set_ylabel(r"$d\varphi/du$ (rad)")
    bottom.set_xlabel(style.label("u", words=", position along the beam"))
    top.legend(loc="best")
    bottom.legend(loc="best")
    top.set_title(f"Case {n}, {style.SYM['u_e']} = {fmt(u_e)}, {style.SYM['gamma']} = {fmt(gamma)}: "
                  f"{style.SYM['Omega_cr']} = {fmt(cp.omega_cr)}, PSF = {fmt(wf.psf, 3)}", loc="left")
    return fig


def section_phase(rep: Report, beta):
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
    rep.figure(lambda: phase_figure(wf, cp, n, u_e, gamma), "phase",
               "Fig. 12: phase \u03c6(u) with the line of slope \u2212k_bar through \u03c6(0) and \u03c6(1), and "
               "d\u03c6/du", svg=True, data="phase.csv")


def snap_axes(ax, curves, title, width=2.2):
    """Displacements Re v(u) on ax: curves are (u, v, legend label or None, colour, line style)."""
    for x, y, name, color, dash in curves:
        ax.plot(x, y, color=color, ls=dash, lw=width, label=name if name is not None else "_",
                zorder={":": 4, "--": 3}.get(dash, 2))   # dotted over dashed over solid: each one seen
    ax.set_title(title, loc="left")
    ax.set_xlabel(style.label("u", words=", position along the beam"))
    ax.set_ylabel(RE_V)
    ax.set_ylim(-1.05, 1.05)
    ax.set_xlim(0, 1)


def staggered_figure(wf, snaps, title, scale=0.35):
    """Snapshots over one cycle, each drawn at the height of its Omega tau (0, pi/4, ..., 2 pi)."""
    fig = style.figure(4.8, 6.0)
    ax = fig.add_subplot()
    ax.grid(False)
    n = len(snaps)
    for k, v in enumerate(snaps):
        off = 2 * np.pi * k / (n - 1)
        ax.axhline(off, color="#bbbbbb", lw=0.8, ls=":", zorder=1)
        ax.plot(wf.u, off + scale * v, color="black", lw=1.5)
    ax.set_yticks([0, np.pi / 2, np.pi, 1.5 * np.pi, 2 * np.pi], ["0", r"$\pi/2$", r"$\pi$", r"$3\pi/2$", r"$2\pi$"])
    ax.set_ylim(-0.6, 2 * np.pi + 0.6)
    ax.set_xlim(0, 1)
    ax.set_xlabel(style.label("u", words=", position along the beam"))
    ax.set_ylabel(f"{style.SYM['Omega_tau']} (rad): snapshots every " + r"$\pi/4$," + f"\n{style.SYM['Re_v']} "
                  f"scaled by {scale:g} about each")
    ax.set_title(title, loc="left")
    return fig


def section_waveforms(rep: Report, wfs):
    rep.heading("8. Waveforms over one cycle at pi/4 intervals")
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
        panel = "abc"[case6.index((n, u, g, cp, wf))]
        rep.figure(lambda wf=wf, snaps=snaps, panel=panel, u=u, g=g, cp=cp: staggered_figure(
                       wf, np.vstack([snaps, snaps[:1]]),
                       f"({panel}) Case 6, {style.SYM['u_e']} = {fmt(u)}, {style.SYM['gamma']} = {fmt(g)}:\n"
                       f"{style.SYM['Omega_cr']} = {fmt(cp.omega_cr)}"),
                   stem, f"Fig. 13({panel}): case 6 waveform at u_e = {fmt(u)}, gamma = {fmt(g)} over one cycle, "
                   "snapshots every pi/4 staggered by Omega tau", svg=True, data=stem + ".csv")
    curves, rows = [], None
    header = ["u"]
    cols = []
    for k, (n, u, g, cp, wf) in enumerate(ue69):
        if wf is None:
            continue
        snaps = wf.snapshots(8)
        header += [f"case{n}_v_{s}" for s in steps]
        cols.append(snaps)
        curves.append((wf.u, snaps[0], f"case {n}, {style.SYM['gamma']} = {fmt(g)}, {style.SYM['Omega_cr']} = "
                       f"{fmt(cp.omega_cr)}", style.BRANCH_COLOURS[k], CASE_DASH.get(n, "-")))
        rows = wf.u
    if rows is not None:
        allc = np.vstack(cols)
        rep.csv("waveforms_ue6p9.csv", header, [(float(x), *map(float, allc[:, i])) for i, x in enumerate(rows)])
        title = (f"{style.SYM['u_e']} = {fmt(UE69)}, {style.SYM['Omega_tau']} = 0: cases "
                 + ", ".join(str(w[0]) for w in ue69))

        def draw():
            fig = style.figure(6.8, 4.6)
            ax = fig.add_subplot()
            snap_axes(ax, curves, title, width=2.5)
            ax.legend(loc="lower left")
            return fig
        rep.figure(draw, "waveforms_ue6p9", f"Fig. 14: waveforms at u_e = {fmt(UE69)}, one instant (Omega tau = 0): "
                   "case 1 dotted, case 2 dashed, case 4 solid", svg=True, data="waveforms_ue6p9.csv")
        rep.table("waveforms_ue6p9_summary.csv", ["case", "gamma", "Omega_cr", "k_bar", "PSF", "eta"],
                  [(n, g, cp.omega_cr, wf.k_bar, wf.psf, wf.eta) for n, u, g, cp, wf in ue69 if wf is not None])
