"""Beyond the study: how large it grows. The limit cycle of a saturated actuator (docs/model.md section 9).

For case 3 at (gamma, u_e) = (0.85, 5) and case 6 at Table 4's point 1, the harmonic balance's limit
cycle (`solver.limit_cycle` with its default harmonics) as a curve over c/c_cr in (1, 3], the time-domain
simulation (`solver.simulate`) as points at a few ratios, a table of the two with the balance's errors,
and one MP4 of case 3's transient from onset to the cycle (not with --quick). Every number is computed
by the run.

The saturated linear beam is homogeneous in the limit S (scaling the state by S scales the command,
the harmonic balance's cycle and the simulation alike), so the section works at one S (LIMIT) and
shows amplitudes per unit S and thrust and power per unit S^2.
"""
from __future__ import annotations

import inspect
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from numpy.polynomial import legendre
from scipy.interpolate import CubicSpline

import solver

from . import study, style
from .document import Report, fmt
from .videos import FFMPEG_TIMEOUT, FPS, encode, write_frames

_T4 = next(iter(study.TABLE4))                          #: Table 4's point 1: (case, u_e, gamma)
POINTS = ((3, 0.85, 5.0), (_T4[0], _T4[2], _T4[1]))     #: (case, gamma, u_e) of the section
LIMIT = 0.01            #: the saturation level S of the runs (results are shown per unit S)
RATIOS = (1.25, 1.5, 2.0, 2.5)   #: c/c_cr of the simulations
QUICK_RATIOS = (2.0,)            #: ... with --quick
CURVE = np.linspace(1.0, 3.0, 81)[1:]   #: c/c_cr of the harmonic balance's curve, in (1, 3]
HARMONICS = inspect.signature(solver.limit_cycle).parameters["harmonics"].default  #: limit_cycle's default
METHOD = f"harmonic balance, odd harmonics 1..{HARMONICS}"  #: the curve's label
SAMPLES = 128           #: samples per period of the simulations (the trailing edge's means from them)
EXTEND = 3              #: a run not settled at the default t_end is run again this many times longer
MEAN_PERIODS = 2        #: the trailing edge's means are over the last this many periods
VIDEO = (3, 2.0)        #: the transient of the video: case, c/c_cr
VIDEO_FRAMES = 240      #: its frames (8 s at FPS)
QUANTITIES = (("omega", "frequency", "Omega"), ("amplitude_sensed", "amplitude_sensed", "X / S"),
              ("tip_amplitude", "tip_amplitude", "|v(1)| / S"), ("thrust_te", "thrust_te", "F_te / S^2"),
              ("power_te", "power_te", "P_te / S^2"))   #: (LimitCycle field, simulated key, shown as)
POWER_SCALED = {"thrust_te", "power_te"}   #: shown per S^2 (the others but omega per S)


def trailing_edge(sim, periods: int = MEAN_PERIODS) -> tuple[float, float]:
    """Mean trailing-edge thrust and power of a simulation over its last `periods` periods,

        thrust_te = (1 - phi) <v_t^2 - U^2 v'^2>(1) / 2,   power_te = (1 - phi) U <v_t (v_t + U v')>(1),

    the time-domain forms of docs/model.md section 6 (for v = Re[f e^{i Omega tau}] they are its
    (1/4) [Omega^2 |f|^2 - U^2 |f'|^2] and (U/2) Re(...) at u = 1).  v'(1) from the Galerkin field on the
    stored grid (a polynomial of degree sim.degree in u, fitted exactly), v_t(1) from a cubic spline in time;
    power_te against sim.power_te (the simulation's own quadrature) checks the two."""
    period = 2 * math.pi / sim.frequency
    t0 = sim.t_end - periods * period
    k = max(0, int(np.searchsorted(sim.time, t0)) - 3)
    t, v = sim.time[k:], sim.displacement[k:]
    x = 2 * sim.u - 1
    coef = legendre.legfit(x, v.T, sim.degree)
    slope = 2 * legendre.legval(1.0, legendre.legder(coef))          # dv/du at u = 1
    tg = t0 + np.arange(periods * 256) * period / 256
    vt, d1 = CubicSpline(t, v[:, -1])(tg, 1), CubicSpline(t, slope)(tg)
    U = sim.u_e / math.sqrt(sim.beta)
    return (float((1 - sim.phi) * 0.5 * np.mean(vt ** 2 - U ** 2 * d1 ** 2)),
            float((1 - sim.phi) * U * np.mean(vt * (vt + U * d1))))


def simulated(mech, gamma: float, u_e: float, c: float, limit: float = LIMIT, beta: float = solver.BETA_REF):
    """The simulation of the saturated law at c from its least stable mode: at simulate's default t_end,
    and EXTEND times longer if it has not settled by then. Returns (Simulation, thrust_te, power_te) with
    the trailing edge's means of `trailing_edge` (None, None if the run failed)."""
    sim = solver.simulate(mech.law, gamma, u_e, c, limit=limit, beta=beta, samples_per_period=SAMPLES)
    if sim.success and not sim.settled:
        sim = solver.simulate(mech.law, gamma, u_e, c, limit=limit, beta=beta, samples_per_period=SAMPLES,
                              t_end=EXTEND * sim.t_end)
    if sim.frequency is None:
        return sim, None, None
    return (sim, *trailing_edge(sim))


def _rel(pred, ref):
    return None if pred is None or ref is None or ref == 0 else float(pred / ref - 1)


def growth_rows(quick: bool, limit: float = LIMIT, beta: float = solver.BETA_REF):
    """The harmonic balance's curves and the comparison with the simulations.

    Returns (curves, rows, runs): curves {case: list of LimitCycle over CURVE}; rows, one per (case, ratio)
    simulated: a dict of the prediction (hb_), the simulation (sim_) and the balance's relative error
    (prediction / simulation - 1) per quantity; runs {(case, ratio): Simulation}."""
    curves, rows, runs = {}, [], {}
    for n, gamma, u_e in POINTS:
        mech = solver.CASES[n]
        curves[n] = [solver.limit_cycle(mech, gamma, u_e, limit=limit, c_ratio=float(r), beta=beta) for r in CURVE]
        for ratio in QUICK_RATIOS if quick else RATIOS:
            lc = solver.limit_cycle(mech, gamma, u_e, limit=limit, c_ratio=ratio, beta=beta)
            start = time.perf_counter()
            sim, thrust, power = simulated(mech, gamma, u_e, lc.c, limit, beta)
            runs[(n, ratio)] = sim
            got = {"frequency": sim.frequency, "amplitude_sensed": sim.amplitude_sensed,
                   "tip_amplitude": sim.tip_amplitude, "thrust_te": thrust, "power_te": power}
            row = {"case": n, "mechanism": mech.key, "gamma": gamma, "u_e": u_e, "limit": limit, "c_ratio": ratio,
                   "c": lc.c, "c_cr": lc.c_cr, "second_mode": lc.second_mode,
                   "truncation_sensitive": lc.truncation_sensitive, "t_end": sim.t_end, "settled": sim.settled,
                   "success": sim.success, "seconds": time.perf_counter() - start,
                   "simulate_power_te": sim.power_te, "power_actuator": sim.power_actuator}
            for field, key, _ in QUANTITIES:
                pred = getattr(lc, field)
                row[f"hb_{key}"], row[f"sim_{key}"] = pred, got[key]
                row[f"error_{key}"] = _rel(pred, got[key])
            rows.append(row)
    return curves, rows, runs


def _per(key: str, limit: float) -> float:
    return 1.0 if key == "frequency" else (limit ** 2 if key in POWER_SCALED else limit)


PANELS = (("amplitude_sensed", "sensed amplitude\n" + r"$X/S$" + style.ND),
          ("tip_amplitude", "tip amplitude\n" + r"$|v(1)|/S$" + style.ND),
          ("thrust_te", "trailing-edge thrust\n" + r"$F_\mathrm{te}/S^2$" + style.ND))


def growth_figure(curves, rows, limit: float = LIMIT):
    """Sensed and tip amplitude and thrust_te per unit S (S^2) against c/c_cr: the harmonic balance as
    a line, the simulations as points; one column per case."""
    fig = style.figure(8.4, 8.0)
    axes = fig.subplots(len(PANELS), len(POINTS), sharex=True, squeeze=False)
    for j, (n, gamma, u_e) in enumerate(POINTS):
        lcs = curves[n]
        sims = [r for r in rows if r["case"] == n]
        for i, (key, title) in enumerate(PANELS):
            ax = axes[i, j]
            per = _per(key, limit)
            ax.plot(CURVE, [getattr(lc, key) / per for lc in lcs], color=style.BRANCH_COLOURS[0],
                    label=METHOD)
            ax.plot([r["c_ratio"] for r in sims], [np.nan if r[f"sim_{key}"] is None else r[f"sim_{key}"] / per
                                                   for r in sims],
                    ls="none", marker="o", color=style.BRANCH_COLOURS[3], label="simulation")
            ax.set_xlim(1.0, 3.0)
            if i == 0:
                ax.set_title(f"Case {n} ({solver.CASES[n].key}), {style.SYM['gamma']} = {fmt(gamma)}, "
                             f"{style.SYM['u_e']} = {fmt(u_e)}", loc="left", fontsize=10)
            if j == 0:
                ax.set_ylabel(title)
            ax.axhline(0.0, **style.AXIS_LINE)
            lo, hi = ax.get_ylim()
            ax.set_ylim(min(lo, 0.0), max(hi, 0.0))   # every panel from 0: the differences at their true size
        axes[-1, j].set_xlabel(r"$c/c_\mathrm{cr}$, gain over the critical gain" + style.ND)
    axes[0, 0].legend(loc="lower right")
    return fig


def _pct(e) -> str:
    """A relative error in per cent: one decimal, two significant digits below 0.1 %."""
    if e is None:
        return "—"
    return f"{100 * e:+.1f} %" if abs(e) >= 1e-3 else f"{100 * e:+.2g} %"


def _cell(row, key: str, limit: float) -> str:
    per = _per(key, limit)
    d, s, e = row[f"hb_{key}"], row[f"sim_{key}"], row[f"error_{key}"]
    return (f"{fmt(None if d is None else d / per)} / {fmt(None if s is None else s / per)} "
            f"({_pct(e)})")


def _span(rows, key: str) -> str:
    errs = [r[f"error_{key}"] for r in rows if r[f"error_{key}"] is not None]
    if not errs:
        return "—"
    return _pct(errs[0]) if len(errs) == 1 else f"{_pct(min(errs))[:-2]} to {_pct(max(errs))}"


def _verdict(rows, curves) -> str:
    """The section's findings, from its own numbers."""
    out = [f"Errors are the harmonic balance's: prediction / simulation - 1 (so -5 % is a cycle 5 % larger "
           "than predicted). Over the simulated ratios:\n"]
    for n, gamma, u_e in POINTS:
        rs = [r for r in rows if r["case"] == n]
        if not rs:
            continue
        mech = solver.CASES[n]
        line = (f"- **Case {n}** ({mech.actuation} actuation): sensed amplitude {_span(rs, 'amplitude_sensed')}, "
                f"tip amplitude {_span(rs, 'tip_amplitude')}, frequency {_span(rs, 'frequency')}, trailing-edge "
                f"thrust {_span(rs, 'thrust_te')}, power {_span(rs, 'power_te')}.")
        second = [lc.second_mode for lc in curves[n] if lc.second_mode is not None]
        if second:
            line += (f" `limit_cycle` flags a second neutral gain, c = {fmt(min(second, key=abs))} "
                     f"({fmt(min(second, key=abs) / rs[0]['c_cr'], 3)} c_cr): past it a second mode of the linear "
                     "beam is unstable too and could take over.")
            fr = [abs(r["error_frequency"]) for r in rs if r["error_frequency"] is not None]
            if fr and max(fr) < 0.02:
                line += (f" It did not here: the simulated frequency is the balance's within "
                         f"{100 * max(fr):.2g} %.")
            elif fr:
                line += (f" The simulated frequency differs by up to {100 * max(fr):.2g} %: the cycle may be on "
                         "another mode there.")
        opposite = [fmt(r["c_ratio"]) for r in rs if r["error_tip_amplitude"] is not None
                    and r["error_amplitude_sensed"] is not None
                    and r["error_tip_amplitude"] * r["error_amplitude_sensed"] < 0]
        if opposite:
            line += (f" At c/c_cr = {', '.join(opposite)} the tip and sensed amplitudes are off in opposite "
                     "directions: the simulated cycle's shape is not the balance's.")
        th = [r["sim_thrust_te"] for r in rs if r["sim_thrust_te"] is not None]
        if th and max(th) < 0:
            line += (" The trailing-edge thrust is negative at this point in both (the tail's free end pulls "
                     "back; the study's thrust F adds the joint's term).")
        unsettled = [fmt(r["c_ratio"]) for r in rs if not r["settled"]]
        if unsettled:
            line += f" **Not settled** by t_end at c/c_cr = {', '.join(unsettled)}: those amplitudes are at t_end."
        failed = [fmt(r["c_ratio"]) for r in rs if not r["success"]]
        if failed:
            line += f" **The simulation reports a failure** at c/c_cr = {', '.join(failed)} (see growth.csv)."
        out.append(line)
    own = [abs(r["sim_power_te"] / r["simulate_power_te"] - 1) for r in rows if r["sim_power_te"] is not None
           and r["simulate_power_te"]]
    out.append(
        "\nThe harmonic balance keeps the saturated command's odd harmonics up to the default and the beam's "
        "exact linear response to each, and follows one mode. The simulation check of docs/model.md, section 9 "
        "(measured there, not by this run: 12 points of cases 3, 5, 6 at 1.5 and 2 c_cr) found its sensed "
        "amplitude within 0.4 %, its frequency within 1.3 % and its trailing-edge power within 1.2 %; the "
        "first-harmonic describing function (harmonics=1, the onset waveform at Omega_cr) missed the amplitude "
        "by 3-8 %, the frequency by up to 4 % and, for angle actuation, the power by factors up to 2.8 (the "
        "nearly square command carries power in its harmonics). At the two points here the table above gives "
        "the balance's errors. The "
        "simulated thrust and power are means over the last "
        f"{MEAN_PERIODS} periods of the stored field (`report.growth.trailing_edge`); its power agrees with "
        f"the simulation's own quadrature to {fmt(max(own), 2) if own else '—'} (relative, at most).\n")
    return "\n".join(out) + "\n"


def transient_frame(sim, lc, k: int, limit: float = LIMIT):
    """One frame of the transient: the beam at sample k over the harmonic balance's tip amplitude, and
    the sensed amplitude |s| / S against time on a log scale with the eigenvalue's growth e^{sigma tau}
    and the balance's X / S."""
    fig = style.figure(7.2, 6.4)
    top, bottom = fig.subplots(2, 1)
    v = sim.displacement / limit
    vmax = 1.1 * max(np.abs(v).max(), lc.tip_amplitude / limit)
    top.plot(sim.u, v[k], color=style.BRANCH_COLOURS[0], lw=3)
    for sgn in (1, -1):
        top.axhline(sgn * lc.tip_amplitude / limit, color="#808080", ls="--", lw=1.2,
                    label="harmonic balance's tip amplitude" if sgn > 0 else None)
    top.set_xlim(0, 1)
    top.set_ylim(-vmax, vmax)
    top.set_xlabel(style.label("u", words=", position along the beam"))
    top.set_ylabel(r"$v(u, \tau)/S$" + style.ND)
    top.legend(loc="upper left")
    t, s = sim.time, np.abs(sim.sensed) / limit
    bottom.semilogy(t, np.maximum(s, 1e-300), color="#d0d0d0", lw=1)
    bottom.semilogy(t[:k + 1], np.maximum(s[:k + 1], 1e-300), color=style.BRANCH_COLOURS[0], lw=1.5)
    sigma = -sim.omega_discrete.imag
    lin = s[0] * np.exp(sigma * t)
    grow = lin <= 2 * lc.amplitude_sensed / limit                      # the linear envelope up to the cycle
    bottom.semilogy(t[grow], lin[grow], color=style.BRANCH_COLOURS[1], ls=":",
                    label=rf"linear growth $e^{{\sigma\tau}}$ of the least stable mode, $\sigma$ = {fmt(sigma, 3)}")
    bottom.axhline(lc.amplitude_sensed / limit, color="#808080", ls="--", lw=1.2,
                   label=r"harmonic balance's amplitude $X/S$")
    bottom.set_ylim(0.5 * s[0], 3 * max(s.max(), lc.amplitude_sensed / limit))
    bottom.set_xlim(t[0], t[-1])
    bottom.set_xlabel(r"$\tau$, time" + style.ND)
    bottom.set_ylabel(r"$|s(\tau)|/S$, sensed" + style.ND)
    bottom.legend(loc="lower right")
    fig.suptitle(f"Case {VIDEO[0]} at {style.SYM['c']} = {fmt(VIDEO[1])} " + r"$c_\mathrm{cr}$"
                 f", saturated: {style.SYM['gamma']} = {fmt(sim.gamma)}, {style.SYM['u_e']} = {fmt(sim.u_e)}, "
                 rf"$\tau$ = {t[k]:5.1f}", x=0.01, ha="left", fontsize=style.RC["axes.titlesize"])
    return fig


def _video(rep: Report, sim, lc, timeout: float) -> int:
    """The transient's MP4 (one pass, not looped); a video that cannot be written is said on REPORT.md
    and stderr. Returns 1 if written."""
    name = "growth_transient_case3"
    idx = np.unique(np.linspace(0, len(sim.time) - 1, VIDEO_FRAMES).round().astype(int))
    with tempfile.TemporaryDirectory() as tmp:
        write_frames([lambda k=k: transient_frame(sim, lc, k) for k in idx], Path(tmp))
        made, why = encode(Path(tmp), rep.out / name, loops=1, timeout=timeout)
    caption = (f"Case {VIDEO[0]}'s transient at c = {fmt(VIDEO[1])} c_cr from its least stable mode to the "
               f"limit cycle, tau = 0-{fmt(sim.t_end, 3)} in {len(idx)} frames")
    if made is not None and made.suffix == ".mp4":
        rep.text(f"*{caption}*: [{name}.mp4]({name}.mp4) (H.264, {FPS} frames a second)\n")
        return 1
    print(f"reproduce: {name}: {why}" + (f"; wrote {made.name} instead" if made else ""), file=sys.stderr)
    rep.text(f"*{caption}*: **{name}.mp4 not written**: {why}"
             + (f"; [{made.name}]({made.name}) written instead." if made else "; no video written.") + "\n")
    return 0


def section_growth(rep: Report, quick: bool, beta: float = solver.BETA_REF, timeout: float = FFMPEG_TIMEOUT) -> int:
    """The section at mass fraction `beta`: curves, table, text, figure and (not with `quick`) the transient's
    MP4. Returns the number of videos written."""
    start = time.perf_counter()
    rep.heading("13. Beyond the study: how large it grows")
    curves, rows, runs = growth_rows(quick, beta=beta)
    rep.text(
        "The study stops at the onset. With an actuator that saturates (a motor's torque, a servo's angle: "
        "the command h = S sat(c s / S) of docs/model.md, section 9), the oscillation past c_cr grows until "
        "the saturated command's effective gain falls back to c_cr and settles on a limit cycle. The "
        f"**harmonic balance** (`solver.limit_cycle`, odd harmonics 1..{HARMONICS}) predicts it: the sensed signal's "
        "harmonics and the frequency at which the beam's exact linear response to the saturated command's "
        "harmonics gives the signal back (harmonics=1 is the first-harmonic describing function, "
        "c N(|c| X / S) = c_cr at Omega_cr). The **simulation** (`solver.simulate`, "
        "the beam in time with the saturated law, from its least stable mode) measures it. Computed at "
        f"S = {fmt(LIMIT)} (a root curvature of {fmt(LIMIT)} / L for moment actuation, an angle of "
        f"{fmt(LIMIT)} rad for angle actuation); the saturated linear beam is homogeneous in S, so amplitudes "
        "are shown per unit S and thrust and power per unit S^2. Points: "
        + ", ".join(f"case {n} ({solver.CASES[n].key}) at gamma = {fmt(g)}, u_e = {fmt(u)}" for n, g, u in POINTS)
        + " (Table 4's point 1). The harmonic balance's curve has "
        f"{len(CURVE)} ratios in (1, 3]; the simulations run at c/c_cr = "
        + ", ".join(fmt(r) for r in (QUICK_RATIOS if quick else RATIOS))
        + (" (quick mode: one ratio)" if quick else "")
        + f", {SAMPLES} samples a period, until settled (simulate's default t_end, {EXTEND} times longer where "
          "not settled by then).\n")
    name = rep.csv("growth_curve.csv", ["case", "c_ratio", "c", "c_cr", "omega", "amplitude_sensed", "tip_amplitude",
                                        "thrust_te", "power_te", "eta_te", "second_mode", "limit"],
                   [(n, float(r), lc.c, lc.c_cr, lc.omega, lc.amplitude_sensed, lc.tip_amplitude, lc.thrust_te,
                     lc.power_te, lc.eta_te, lc.second_mode, lc.limit)
                    for n, lcs in curves.items() for r, lc in zip(CURVE, lcs)])
    rep.figure(lambda: growth_figure(curves, rows), "growth",
               f"The limit cycle against c/c_cr: {METHOD} (line) and simulation (points), per unit "
               "limit S (thrust per S^2)", svg=True, data=name)
    header = ["case", "c/c_cr", "t_end", "settled"] + [f"{show}: HB / sim (HB error)" for _, _, show in QUANTITIES]
    cols = ["case", "mechanism", "gamma", "u_e", "limit", "c_ratio", "c", "c_cr", "second_mode", "truncation_sensitive",
            "t_end", "settled", "success"]
    csv_cols = cols + [f"{p}_{key}" for _, key, _ in QUANTITIES for p in ("hb", "sim", "error")] + \
        ["simulate_power_te", "power_actuator"]
    rep.table("growth.csv", header,
              [(r["case"], r["c_ratio"], r["t_end"], r["settled"], *(_cell(r, key, LIMIT) for _, key, _ in QUANTITIES))
               for r in rows], csv_header=csv_cols, csv_rows=[[r[c] for c in csv_cols] for r in rows])
    rep.text(_verdict(rows, curves))
    made = 0
    if quick:
        rep.text("The transient's video: skipped in quick mode.\n")
    else:
        n, ratio = VIDEO
        gamma, u_e = next((g, u) for m, g, u in POINTS if m == n)
        lc = solver.limit_cycle(solver.CASES[n], gamma, u_e, limit=LIMIT, c_ratio=ratio, beta=beta)
        made = _video(rep, runs[(n, ratio)], lc, timeout)
    rep.text(f"This section took {time.perf_counter() - start:.0f} s.\n")
    return made
