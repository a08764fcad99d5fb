"""Section 11 of the report (where we differ from the study, with the evidence), its opening (the agreement
summary, where the numbers come from) and section 14 (the figures beside the study's).
"""
from __future__ import annotations

import math
import re

import numpy as np

import solver

from . import study, style
from .comparison import summary
from .document import Report, fmt
from .loci import argand_figure, critical_mark, loci_rows
from .surfaces import QUICK_STRIDE


def _share(mask, among) -> float | None:
    n = int(among.sum())
    return float((mask & among).sum() / n) if n else None


def section_findings(rep: Report, surf: dict, source: str, beta: float, corr: dict, wfs):
    """Where we differ from the study, with the evidence."""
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
    hi_re = 1.05 * max(w.real for w in starts.values()) if starts else None
    c_end = min(float(lo.values[-1]) for lo in near)

    def draw():
        return argand_figure(near, f"Case {isl['case']}, {style.SYM['gamma']} = {fmt(isl['gamma'])}, "
                                   rf"$u_\mathrm{{e}}^*$ = {fmt(isl['u_e'])}: branches k = 9, 10 as $c$ goes from 0 "
                                   f"to {fmt(c_end)}", "c", [critical_mark(cp, f"k = {cp.mode}")],
                             xrange=(lo_re, hi_re) if lo_re else None)
    name = rep.csv("finding_island_case4_loci.csv", ["segment", "mode", "c", "omega_re", "omega_im"], loci_rows(near))
    rep.figure(draw, "finding_island_case4", f"Case 4 at gamma = {fmt(isl['gamma'])}, u_e = {fmt(isl['u_e'])}: the "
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
- Figs. 3, 4, 6, 7, 8, 10 (a): `frequency_surface_caseN`, discrete bands Pi_j with white lines demarcating them as
  in the study, the band limits on the colour bar, the other kinds (divergence, unstable without feedback, ...) in
  the dashboard's colours; the continuous Omega_cr is in `surface_caseN.csv` (and in the dashboard's map). The
  study's figures are not at hand, so its colours are not copied: the bands take the dashboard's
  frequency colour map (viridis) in equal steps.
- Figs. 3, 4, 6, 7, 8, 10 (b): `stability_surface_caseN`, 3-D perspective views (matplotlib's mplot3d), in the
  dashboard's colour map of abs(c_cr). **Not like the study in one respect:** the height is logarithmic, because
  abs(c_cr) spans three to five decades over a map and a linear height flattens all but the largest peaks; the
  study does not state its scale.
- Fig. 5(a, b) and Fig. 9(a, b): `argand_gain_case...`, zoomed on the crossing (Fig. 5(a): branches 1 and 3, the
  veering visible; Fig. 5(b): branches 8 and 9 in one window for both gamma, the jump of Omega_cr visible; Fig. 9:
  branches 0 and 1, not squashed at the origin). The study draws each pair in one panel, we draw one file per
  point.
- Fig. 12: `phase`, with the line of slope -k_bar through phi(0) and phi(1).
- Fig. 13(a-c): `waveform_case6_...`, snapshots every pi/4 over one cycle, staggered by Omega tau.
- Fig. 14: `waveforms_ue6p9`, one instant, case 1 dotted, case 2 dashed, case 4 solid.
- Video1.mp4, Video2.mp4: `video1_case6.mp4`, `video2_ue6p9.mp4` (not in quick mode).
- Beyond the study: `eta_vs_psf`, `positive_thrust`, `finding_island_case4`, `orders_of_magnitude`, `propulsion`;
  a fin at the free end (section 12): `fin_maps_case3`, `fin_maps_case6` (Omega_cr and abs(c_cr) at phi = 0, 0.5
  and -3) and `fin_best_waveforms`; how large it grows (section 13): `growth` (the harmonic balance against
  simulations) and `growth_transient_case3.mp4` (not in quick mode).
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
