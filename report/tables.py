"""The study's tables: natural frequencies (Table 2, section 1), the orders of magnitude of |c_cr| per
law (Table 3, section 4) and propulsion at the operating points (Tables 4 and 5, section 6).
"""
from __future__ import annotations

import math

import numpy as np

import solver

from . import study, style
from .document import Report, fmt, mode_name

PSF_SAMPLES = 21   #: samples of phi for the finite-difference PSF variant


def section_natural(rep: Report):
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
    rep.figure(lambda: natural_figure(pinned, cant), "natural_frequencies",
               "Natural frequencies of the pinned-free and cantilevered beam", svg=True, data="natural_frequencies.csv")
    return {"pinned": pinned, "cantilever": cant}


def natural_figure(pinned, cant):
    """Omega_n of both beams against n, with Table 2's printed values over them."""
    fig = style.figure(6.4, 4.4)
    ax = fig.add_subplot()
    ax.plot(range(11), pinned, "o-", color=style.BRANCH_COLOURS[0], ms=5,
            label=r"pinned-free ($\Omega_0$-$\Omega_{10}$)")
    ax.plot(range(1, 11), cant, "s-", color=style.BRANCH_COLOURS[1], ms=5,
            label=r"cantilevered ($\Omega_1$-$\Omega_{10}$)")
    ax.plot([*range(11), *range(1, 11)], [float(v) for v in (*study.TABLE2_PINNED, *study.TABLE2_CANTILEVER)],
            "x", color="black", ms=9, mew=1.5, label="Table 2 of the study")
    ax.set_title(r"Natural frequencies $\Omega_n$ (Table 2)", loc="left")
    ax.set_xlabel(r"$n$ (index of the natural frequency)")
    ax.set_ylabel(r"$\Omega_n$" + style.ND)
    ax.set_xticks(range(11))
    ax.legend()
    return fig


def section_orders(rep: Report, surf: dict):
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
    rep.figure(lambda: orders_figure(med), "orders_of_magnitude",
               "Table 3: median abs(c_cr) per law beside the study's order", data="orders_of_magnitude.csv")


def orders_figure(med):
    """log10 of the median |c_cr| per (actuation, sensing), each cell with its median and Table 3's order."""
    acts, sens = solver.ACTUATIONS, solver.SENSINGS
    z = np.array([[math.log10(med[(a, s)][0]) if med[(a, s)][0] else np.nan for s in sens] for a in acts])
    fig = style.figure(6.8, 3.6)
    ax = fig.add_subplot()
    ax.grid(False)
    im = ax.imshow(z, cmap="Blues", aspect="auto")
    lo, hi = np.nanmin(z), np.nanmax(z)
    for i, a in enumerate(acts):
        for j, s in enumerate(sens):
            dark = np.isfinite(z[i, j]) and (z[i, j] - lo) > 0.6 * (hi - lo or 1)
            ax.text(j, i, f"median {fmt(med[(a, s)][0], 3)}\nstudy (Table 3): {study.TABLE3[(a, s)]}",
                    ha="center", va="center", fontsize=9, color="white" if dark else "black")
    ax.set_xticks(range(len(sens)), sens)
    ax.set_yticks(range(len(acts)), acts)
    ax.set_xlabel("sensing")
    ax.set_ylabel("actuation")
    ax.set_title(f"Median {style.SYM['abs_c_cr']} per law beside Table 3's order of magnitude", loc="left")
    fig.colorbar(im, ax=ax, label=r"$\log_{10}$ median " + style.SYM["abs_c_cr"])
    return fig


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
    rep.figure(lambda: propulsion_figure(rows), "propulsion", "Tables 4 and 5: eta, PSF and eta* at the operating "
               "points, ours beside the study's", svg=True, data="propulsion.csv")


def propulsion_figure(rows):
    """eta, PSF and eta* at the operating points, ours (filled) beside the study's (hatched)."""
    printed = {**study.TABLE4, **study.TABLE5}
    col = {q: i for i, q in enumerate(study.TABLE_COLUMNS)}
    fig = style.figure(9.6, 4.6)
    ax = fig.add_subplot()
    ax.grid(axis="x", visible=False)
    x = np.arange(len(rows))
    width = 0.13
    for k, (q, i, sym) in enumerate((("eta", 5, style.SYM["eta"]), ("psf", 7, "PSF"),
                                     ("eta_star", 9, style.SYM["eta_star"]))):
        c = style.BRANCH_COLOURS[k]
        ours = [np.nan if r[i] is None else r[i] for r in rows]
        theirs = [float(printed[r[:3]][col[q]]) if r[:3] in printed else np.nan for r in rows]
        ax.bar(x + (2 * k - 2.5) * width, ours, width, color=c, label=f"{sym}, ours")
        ax.bar(x + (2 * k - 1.5) * width, theirs, width, color="white", edgecolor=c, hatch="///", lw=1.2,
               label=f"{sym}, study")
    ax.set_xticks(x, [f"case {r[0]}\n{style.SYM['u_e']} = {fmt(r[1])}\n{style.SYM['gamma']} = {fmt(r[2])}"
                      for r in rows])
    ax.set_ylabel(f"{style.SYM['eta']}, PSF, {style.SYM['eta_star']}" + style.ND)
    ax.set_title("Propulsion at the operating points of Tables 4 and 5: ours (filled) beside the study (hatched)",
                 loc="left")
    fig.legend(loc="outside right upper")
    return fig
