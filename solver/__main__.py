"""Command line: python -m solver SUBCOMMAND ... [--json]. Exit 0 ok, 2 bad input, 1 failure."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from ._interrupt import end_leftovers, end_tracker, interrupt_in
from ._laws import BETA_MIN, C_MAX_ABS, MAX_BRANCHES, U_E_MAX, U_E_MIN
from ._summary import summary
from . import codec
from .codec import number as _num
from ._laws import J_MAX, MU_MAX, PHI_MIN, end_fields
from ._limit_cycle import HARMONICS as LC_HARMONICS
from . import (BETA_REF, METHODS, EndBody, Interrupted, __version__, Law, all_mechanisms, dimensional, eigenvalues,
               flow_limit, flow_loci, design, OBJECTIVES, Mechanism, gain_loci, interrupts, mechanism,
               natural_frequencies, truncation_check, waveform, critical, simulate, limit_cycle)


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        sys.stderr.write(f"error: {message}\n")
        raise SystemExit(2)


def _g(x) -> str:
    return f"{x:g}".replace("e-0", "e-").replace("e+0", "e")


_GAMMA = "sensor position gamma in (0, 1]"
_BETA = f"mass fraction beta = m_e/(m_e + m_b) in [{_g(BETA_MIN)}, 1) (default {BETA_REF})"
_BRANCHES = f"branches considered, 1..{MAX_BRANCHES} (default 11 moment, 10 angle)"
_BC = "pinned (pinned-free: the moment laws at c = 0) or cantilever (the angle laws)"
_PROCESSES = "processes that compute: this one and N - 1 spawned workers (default: all cores)"
_SCHEDULER = "run the chunks on the Dask scheduler at tcp://HOST:PORT (README: On a cluster)"
LIMITS = (f"limits: gamma in (0, 1]; 0 < u_e <= {U_E_MAX:g}; beta in [{_g(BETA_MIN)}, 1); "
          f"branches 1..{MAX_BRANCHES}; |c| <= {_g(C_MAX_ABS)}")


def _selectors(p, sign=True):
    p.add_argument("--case", type=int, help="reference case 1-6 (instead of --actuation, --sensing"
                                            + (", --sign)" if sign else ")"))
    p.add_argument("--actuation", choices=["moment", "angle"], help="what the joint sets: a moment or an angle")
    p.add_argument("--sensing", choices=["curvature", "slope", "displacement"],
                   help="what is fed back from u = gamma")
    if sign:
        p.add_argument("--sign", choices=["+", "-"], help="sign of the gain c")


def _common(p):
    p.add_argument("--gamma", type=float, required=True, help=_GAMMA)
    p.add_argument("--ue", dest="u_e", type=float, required=True,
                   help=f"flow speed u_e, 0 < u_e <= {U_E_MAX:g} (eigs: 0 too)")
    p.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)


def _end_flags(p):
    """--mu, --j, --phi: the end body (docs/model.md section 8; all 0: the study's free end)."""
    p.add_argument("--mu", type=float, default=0.0,
                   help=f"end body's mass M/((m_e + m_b) L), added mass included, in [0, {_g(MU_MAX)}] (default 0)")
    p.add_argument("--j", type=float, default=0.0,
                   help=f"end body's rotary inertia about u = 1, J/((m_e + m_b) L^3), in [0, {_g(J_MAX)}] (default 0)")
    p.add_argument("--phi", type=float, default=0.0,
                   help=f"end-force coefficient 1 - m_TE/m_e in [{_g(PHI_MIN)}, 1] (default 0: the study; "
                        "1: streamlined end; < 0: a fin wider than the beam)")


def _end(a) -> EndBody:
    """The end body of the flags (ValueError naming the flag's parameter and its range)."""
    return EndBody(a.mu, a.j, a.phi)


def _mech(a):
    if a.case is not None and (a.actuation or a.sensing or a.sign):
        raise ValueError("give either --case or --actuation/--sensing/--sign, not both")
    if a.case is None and not (a.actuation and a.sensing and a.sign):
        raise ValueError("give --case N (1-6) or all of --actuation, --sensing and --sign")
    return mechanism(case=a.case) if a.case is not None else mechanism(
        actuation=a.actuation, sensing=a.sensing, sign=a.sign)


def _law(a):
    if a.case is not None:
        if a.actuation or a.sensing:
            raise ValueError("give either --case or --actuation/--sensing, not both")
        return mechanism(case=a.case).law
    if not (a.actuation and a.sensing):
        raise ValueError("give --case N (1-6) or both --actuation and --sensing")
    return Law(a.actuation, a.sensing)


def _pick(record, keys) -> dict:
    """The codec's payload of `record` restricted to `keys` (all None without a record)."""
    d = codec.encode(record) if record is not None else {}
    return {k: d.get(k) for k in keys}


def cmd_critical(a):
    tc = truncation_check(_mech(a), a.gamma, a.u_e, a.beta, a.branches, a.method, _end(a))
    return {**codec.encode(tc.critical), "c_cr_k2": _pick(tc.critical_k2, ["c_cr"])["c_cr"],
            "branches_k2": tc.branches_k2, "truncation_sensitive": tc.truncation_sensitive}


#: the waveform metrics the waveform subcommand prints (after the critical point's keys)
WAVE_KEYS = ("thrust", "power", "eta", "k_bar", "psf", "wave_speed", "eta_star", "thrust_te", "power_te",
             "eta_te", "positive_thrust", "actuator_power", "energy_residual")


def cmd_waveform(a):
    cp, wf = waveform(_mech(a), a.gamma, a.u_e, a.beta, a.branches, a.method, _end(a))
    out = {**codec.encode(cp), **_pick(wf, WAVE_KEYS)}
    if wf is not None and wf.message:
        out["message"] = "; ".join(m for m in (cp.message, wf.message) if m)
    return out


_DIM_FLAGS = (("length", "L", "beam length (m)"), ("width", "W", "width w (m), I = h w^3 / 12"),
              ("thickness", "H", "thickness h (m)"), ("youngs-modulus", "E", "Young's modulus (Pa)"),
              ("beam-density", "RB", "beam density (kg/m^3)"), ("fluid-density", "RF", "fluid density (kg/m^3)"),
              ("flow-speed", "U", "flow speed U_e (m/s)"))


_FIN_FLAGS = (("fin-span", "S", "fin span s_f (m), measured as the width: phi = 1 - s_f^2/(w^2 + h^2)"),
              ("fin-chord", "C", "fin chord c_f (m), along the beam, smaller than L"),
              ("fin-mass", "M", "fin mass m_f (kg), >= 0 (its added mass is added: docs/model.md section 8)"))


def cmd_dimensional(a):
    from ._dimensional import fin_end_body
    d = dimensional(**{f.replace("-", "_"): getattr(a, f.replace("-", "_")) for f, _, _ in _DIM_FLAGS})
    out = _pick(d, ("EI", "m_b", "m_e", "beta", "u_e", "time_scale"))
    fins = [getattr(a, f.replace("-", "_")) for f, _, _ in _FIN_FLAGS]
    end = None
    if any(v is not None for v in fins):
        if any(v is None for v in fins):
            raise ValueError("give all of --fin-span, --fin-chord and --fin-mass for a fin")
        try:
            fin = fin_end_body(d, a.width, a.thickness, a.fluid_density, *fins)
        except ValueError as exc:
            raise ValueError(str(exc).replace("fin_span", "--fin-span").replace("fin_chord", "--fin-chord")
                             .replace("fin_mass", "--fin-mass")) from None
        end = fin.end
        out.update(end.to_dict(), fin_added_mass=fin.added_mass, fin_added_inertia=fin.added_inertia,
                   fin_inertia=fin.inertia)
    out.update(_limits(a, d))
    chosen = a.case is not None or a.actuation or a.sensing or a.sign
    if a.gamma is None and not chosen:
        return out
    if a.gamma is None or not chosen:
        raise ValueError("give --gamma together with a mechanism (--case N or --actuation/--sensing/--sign)")
    mech = _mech(a)
    if not BETA_MIN <= d.beta < 1.0:  # named by the flags that give it, not by beta or u_e alone
        raise ValueError(f"--fluid-density and --beam-density give this beam (--width, --thickness) "
                         f"beta = {d.beta:.4g}; a critical point needs beta in [{BETA_MIN:g}, 1) "
                         f"(beta = m_e / (m_e + m_b))")
    if not U_E_MIN <= d.u_e <= U_E_MAX:
        raise ValueError(f"--flow-speed {a.flow_speed:g} m/s gives this beam (--length, --width, --thickness, "
                         f"--youngs-modulus, --fluid-density) u_e = {d.u_e:.4g}; a critical point needs u_e in "
                         f"[{U_E_MIN:g}, {U_E_MAX:g}] (u_e = U_e L sqrt(m_e / EI))")
    cp, wf = waveform(mech, a.gamma, d.u_e, d.beta, end=end)
    gain, unit = d.gain(mech.law, cp.c_cr) if cp.c_cr is not None else (None, d.gain(mech.law, 0.0)[1])
    out.update(_pick(cp, ("c_cr", "omega_cr", "kind", "mode", "success", "message") + _END_KEYS),
               gain=_num(gain), gain_unit=unit,
               frequency_hz=_num(d.frequency_hz(cp.omega_cr)) if cp.omega_cr is not None else None,
               wave_speed_m_s=_num(d.speed_m_s(wf.wave_speed))
               if wf is not None and wf.wave_speed is not None else None)
    return out


_CAND_KEYS = ("actuation", "sensing", "sign", "gamma", "c_cr", "omega_cr", "band", "mode", "eta", "eta_te",
              "eta_star", "psf", "k_bar", "wave_speed", "objective_value")


def _mechanism_list(text):
    """'all' or a comma list of case numbers 1-6 and keys 'actuation/sensing/sign'."""
    if text.strip() == "all":
        return None
    out = []
    for item in (t.strip() for t in text.split(",")):
        try:
            if item.isascii() and item.isdigit():
                out.append(mechanism(case=int(item)))
                continue
            if item.count("/") == 2:
                out.append(Mechanism.parse(item))
                continue
        except ValueError as exc:
            raise ValueError(f"--mechanisms item {item!r}: {exc}") from None
        raise ValueError(f"--mechanisms must be 'all' or a comma list of case numbers 1-6 and "
                         f"'actuation/sensing/sign' keys (e.g. 1,3,angle/slope/+), got {item!r}")
    return out


_END_KEYS = ("mu", "j", "phi")


def _numbers(text: str, flag: str) -> list:
    """A comma list of numbers ('0,0.05,0.2'); ValueError naming the flag."""
    try:
        out = [float(t) for t in str(text).split(",")]
    except ValueError:
        raise ValueError(f"{flag} must be a comma list of numbers (e.g. 0,0.05,0.2), got {text!r}") from None
    if not out or len(out) > 50:
        raise ValueError(f"{flag} must name 1 to 50 numbers, got {text!r}")
    return out


def cmd_design(a):
    if a.fin_search:
        return _fin_search(a)
    d = design(a.u_e, a.beta, a.objective, _mechanism_list(a.mechanisms), a.top, _end(a))
    cand = lambda c: _pick(c, _CAND_KEYS + _END_KEYS)
    return {"u_e": d.u_e, "beta": d.beta, "objective": d.objective, **_pick(d, _END_KEYS),
            "candidates": [cand(c) for c in d.candidates], "pareto": [cand(c) for c in d.pareto],
            "message": d.message}


def _fin_search(a):
    from ._design import fin_search
    if not _end(a).free:
        raise ValueError("give --fin-search or --mu/--j/--phi, not both (the search sets the end body)")
    mu, phi = _numbers(a.fin_mu, "--fin-mu"), _numbers(a.fin_phi, "--fin-phi")
    try:
        d = fin_search(a.u_e, a.beta, a.objective, _mechanism_list(a.mechanisms), mu, phi, a.fin_chord, a.top)
    except ValueError as exc:  # name the flags
        raise ValueError(str(exc).replace("chord must", "--fin-chord must").replace("mu must", "--fin-mu values must")
                         .replace("phi must", "--fin-phi values must")) from None
    cand = lambda c: _pick(c, _CAND_KEYS + _END_KEYS)
    return {"u_e": d.u_e, "beta": d.beta, "objective": d.objective, "fin_chord": a.fin_chord,
            "fin_mu": mu, "fin_phi": phi, "candidates": [cand(c) for c in d.candidates],
            "pareto": [cand(c) for c in d.pareto], "message": d.message}


def cmd_eigs(a):
    ev = eigenvalues(_law(a), a.gamma, a.u_e, a.gain, a.beta, a.count, end=_end(a))
    return _pick(ev, ("omega", "success", "message") + _END_KEYS)


def cmd_natural(a):
    count = a.count if a.count is not None else (11 if a.bc == "pinned" else 10)
    end = _end(a)
    return {"bc": a.bc, "omega": [float(w) for w in natural_frequencies(a.bc, count, end)], **end.to_dict()}


def cmd_flow_limit(a):
    fl = flow_limit(a.bc, a.beta, _end(a))
    return {"bc": a.bc, "beta": fl.beta, "u_e_cr": fl.u_e_cr, "omega_cr": fl.omega_cr, "mode": fl.mode,
            "kind": fl.kind, **_pick(fl, _END_KEYS)}


def cmd_loci(a):
    if a.over == "u_e":
        if a.bc is None:
            raise ValueError("--bc pinned|cantilever is required with --over u_e")
        loci, crossings = flow_loci(a.bc, a.ue_max, a.beta, end=_end(a))
        param = "u_e"
    else:
        if a.gamma is None or a.u_e is None:
            raise ValueError("--gamma and --ue are required with --over c")
        loci, crossings = gain_loci(_mech(a), a.gamma, a.u_e, a.to, a.beta, end=_end(a))
        param = "c"
    return {**codec.encode_loci(loci, crossings, param), **_end(a).to_dict()}


def _grid(text, name, lo, hi):
    try:
        start, stop, count = text.split(":")
        start, stop, count = float(start), float(stop), int(count)
    except (ValueError, AttributeError):  # argparse hands "--gamma=--" over as a list
        raise ValueError(f"{name} must be START:STOP:COUNT (e.g. 0.1:0.9:81), got {text!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)) or count < 1 or count > 100000:
        raise ValueError(f"{name} must be START:STOP:COUNT with finite ends and 1 <= COUNT <= 100000")
    if not (lo[0] <= start <= hi) or not (lo[0] <= stop <= hi) or (lo[1] and min(start, stop) <= 0):
        raise ValueError(f"{name} values must be in {lo[2]}, got {text!r}")
    return np.round(np.linspace(start, stop, count), 12)


def cmd_sweep(a):
    from ._io import write_sweep
    from ._runner import run_sweep
    if a.all:
        if a.case is not None or a.actuation or a.sensing or a.sign:
            raise ValueError("give --all or one mechanism, not both")
        mechs = all_mechanisms()
    else:
        mechs = [_mech(a)]
    gamma = _grid(a.gamma, "gamma", (0.0, True, "(0, 1]"), 1.0)
    u_e = _grid(a.ue, "u_e", (0.0, True, "(0, 40]"), 40.0)
    if not a.out.parent.is_dir() or a.out.is_dir():  # fail before the sweep, not after it
        raise ValueError(f"--out must name a file in an existing folder, got {str(a.out)!r}")
    end = _end(a)
    if end.free:
        res = run_sweep(mechs, gamma, u_e, a.beta, a.branches, a.workers, a.scheduler,
                        progress=not a.json, truncation=not a.no_truncation)
    else:  # an end body: in this process (the parallel runner computes the study's beam)
        from ._sweep import sweep
        res = sweep(mechs, gamma, u_e, a.beta, a.branches, truncation=not a.no_truncation, end=end)
    write_sweep(res, a.out, a.format)
    return {"out": str(a.out), "format": a.format, "mechanisms": list(res), **end.to_dict(),
            "points": int(len(gamma) * len(u_e) * len(res)),
            "fallbacks": int(sum(r.fallbacks for r in res.values()))}


def cmd_atlas(a):
    from ._atlas import build_atlas, build_flow
    if a.flow:
        return {"out": str(build_flow(a.out, a.beta)), "part": "flow"}
    folder = build_atlas(a.out, a.beta, a.workers, a.scheduler, progress=not a.json)
    return {"out": str(folder), "part": "surfaces"}


def _limits(a, beam=None) -> dict:
    """The saturation level S of --limit, --torque-limit or --angle-limit (at most one; the last
    two need the beam's flags): {} when none is given."""
    given = [f for f in ("limit", "torque_limit", "angle_limit") if getattr(a, f, None) is not None]
    if len(given) > 1:
        raise ValueError("give one of --limit, --torque-limit and --angle-limit")
    if not given:
        return {}
    if given[0] == "limit":
        return {"limit": a.limit}
    if beam is None:
        raise ValueError(f"--{given[0].replace('_', '-')} needs the beam's flags (--length ... --flow-speed)")
    conv = beam.torque_limit if given[0] == "torque_limit" else beam.angle_limit
    return {"limit": conv(getattr(a, given[0]))}


def _beam(a):
    """The Dimensional of the beam flags (all or none of them), or None."""
    vals = {f.replace("-", "_"): getattr(a, f.replace("-", "_"), None) for f, _, _ in _DIM_FLAGS}
    if all(v is None for v in vals.values()):
        return None
    if any(v is None for v in vals.values()):
        raise ValueError("give all of the beam's flags (--length, --width, --thickness, --youngs-modulus, "
                         "--beam-density, --fluid-density, --flow-speed) or none")
    return dimensional(**vals)


def _gain(a, mech):
    """c from --c (the mechanism's sign) or --c-ratio R (c = R c_cr)."""
    if (a.c is None) == (a.c_ratio is None):
        raise ValueError("give either --c or --c-ratio")
    if a.c is not None:
        if a.c != 0 and (a.c > 0) != (mech.s > 0):
            raise ValueError(f"--c must have the mechanism's sign ({mech.sign}), got {_g(a.c)}")
        return a.c
    if not (math.isfinite(a.c_ratio) and a.c_ratio > 0):
        raise ValueError(f"--c-ratio must be a finite number > 0 (c = R c_cr), got {_g(a.c_ratio)}")
    cp = critical(mech, a.gamma, a.u_e, a.beta, end=_end(a))
    if cp.c_cr is None or cp.c_cr == 0:
        raise ValueError(f"--c-ratio needs a critical gain; here the point is {cp.kind} ({cp.message or 'c_cr = 0'})")
    return a.c_ratio * cp.c_cr


#: the keys simulate --json prints: the Simulation's payload without its arrays (those go to --out)
SIM_KEYS = ("actuation", "sensing", "gamma", "u_e", "beta", "c", "limit", "mu", "j", "phi", "degree", "t_end",
            "growth_rate", "frequency", "amplitude_sensed", "tip_amplitude", "settled", "power_actuator",
            "power_te", "omega_discrete", "resolved", "switches", "success", "message")


def _run_simulation(mech, gamma, u_e, beta, c, limit, t_end, degree, show, end=None):
    """simulate() with a tqdm bar on stderr when `show`."""
    bars = []  # made at the first progress call, after the input is checked

    def progress(t, t_end):
        if not bars:
            from tqdm import tqdm
            bars.append(tqdm(total=round(t_end, 6), desc="simulate", file=sys.stderr, disable=not show,
                             bar_format="{l_bar}{bar}| tau {n:.4g} of {total:.4g}"))
        bars[0].n = round(t, 6)
        bars[0].refresh()
    try:
        mu, j, phi = end_fields(end).values()
        return simulate(mech.law, gamma, u_e, c, limit, t_end, beta, mu, j, phi, degree=degree, progress=progress)
    finally:
        for bar in bars:
            bar.close()


def cmd_simulate(a):
    mech = _mech(a)
    c = _gain(a, mech)
    limit = a.limit if a.limit is not None else math.inf
    if a.out is not None and (not a.out.parent.is_dir() or a.out.is_dir()):
        raise ValueError(f"--out must name a file in an existing folder, got {str(a.out)!r}")
    sim = _run_simulation(mech, a.gamma, a.u_e, a.beta, c, limit, a.t_end, a.degree, not a.json, _end(a))
    out = {**_pick(sim, SIM_KEYS), "sign": mech.sign}
    if a.out is not None:
        np.savez(a.out, time=sim.time, u=sim.u, displacement=sim.displacement, command=sim.command,
                 sensed=sim.sensed, meta=np.array(json.dumps(out)))
        out["out"] = str(a.out)
    return out




def cmd_limit_cycle(a):
    mech = _mech(a)
    beam = _beam(a)
    if beam is not None:
        if a.u_e is not None or a.beta is not None:
            raise ValueError("give --ue/--beta or the beam's flags (they give u_e and beta), not both")
        a.u_e, a.beta = beam.u_e, beam.beta
    elif a.u_e is None:
        raise ValueError("give --ue (or the beam's flags)")
    elif a.beta is None:
        a.beta = BETA_REF
    lim = _limits(a, beam)
    if not lim:
        raise ValueError("give --limit S (or --torque-limit / --angle-limit with the beam's flags)")
    if a.torque_limit is not None and mech.actuation != "moment":
        raise ValueError("--torque-limit limits a moment; angle actuation takes --angle-limit")
    if a.angle_limit is not None and mech.actuation != "angle":
        raise ValueError("--angle-limit limits an angle; moment actuation takes --torque-limit")
    if (a.c is None) == (a.c_ratio is None):
        raise ValueError("give either --c or --c-ratio")
    end = _end(a)
    lc = limit_cycle(mech, a.gamma, a.u_e, lim["limit"], c=a.c, c_ratio=a.c_ratio, beta=a.beta, end=end,
                     harmonics=a.harmonics)
    if not lc.success:  # a numerical failure (exit 1), not bad input
        raise RuntimeError(lc.message)
    if not lc.exists:
        raise ValueError(lc.message)
    out = codec.encode(lc)
    if beam is not None:
        out.update(lc.si(beam))
    if a.verify:
        sim = _run_simulation(mech, a.gamma, a.u_e, a.beta, lc.c, lc.limit, a.t_end, a.degree, not a.json, end)
        out.update(simulated_amplitude_sensed=sim.amplitude_sensed, simulated_frequency=sim.frequency,
                   simulated_settled=sim.settled, simulated_message=sim.message)
    return out


def _sim_parser(sub, name, text):
    s = sub.add_parser(name, help=text)
    _selectors(s)
    s.add_argument("--gamma", type=float, required=True, help=_GAMMA)
    s.add_argument("--beta", type=float, default=None if name == "limit-cycle" else BETA_REF, help=_BETA)
    s.add_argument("--c", type=float, help="feedback gain c (the mechanism's sign)")
    s.add_argument("--c-ratio", type=float, help="c / c_cr > 0, instead of --c")
    s.add_argument("--t-end", type=float, help="simulated time tau (default: 20 periods plus the growth "
                                               "to the limit)")
    s.add_argument("--degree", type=int, default=16, help="Galerkin basis size, 8..64 (default 16)")
    _end_flags(s)
    return s


def build_parser():
    p = _Parser(prog="python -m solver", description=__doc__, epilog=LIMITS)
    p.add_argument("--version", action="version", version=f"beam-flutter {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, fn in (("critical", cmd_critical), ("waveform", cmd_waveform)):
        s = sub.add_parser(name, help=f"{name} point of a mechanism")
        _selectors(s)
        _common(s)
        s.add_argument("--branches", type=int, help=_BRANCHES)
        s.add_argument("--method", choices=METHODS, default="neutral",
                       help="neutral (default: real omega with c = D_a/D_b, followed back to c = 0) or "
                            "tracking (the study's: follow the eigenvalues as |c| grows)")
        _end_flags(s)
        s.set_defaults(fn=fn)
    s = sub.add_parser("dimensional", help="non-dimensional groups of a beam in SI units; with a mechanism "
                                           "and --gamma its critical point in SI units")
    for flag, metavar, text in _DIM_FLAGS:
        s.add_argument(f"--{flag}", type=float, required=True, metavar=metavar, help=text)
    for flag, metavar, text in _FIN_FLAGS:
        s.add_argument(f"--{flag}", type=float, metavar=metavar, help=text + " (with the other two --fin- flags)")
    _selectors(s)
    s.add_argument("--gamma", type=float, help=_GAMMA)
    s.set_defaults(fn=cmd_dimensional)
    s.add_argument("--torque-limit", type=float, metavar="T", help="motor torque limit T_max (N m): prints S = T_max L / EI")
    s.add_argument("--angle-limit", type=float, metavar="TH", help="servo angle limit theta_max (rad): prints S")
    s = _sim_parser(sub, "simulate", "time-domain simulation with the command saturated at --limit")
    s.add_argument("--ue", dest="u_e", type=float, required=True, help=f"flow speed u_e, 0 <= u_e <= {U_E_MAX:g}")
    s.add_argument("--limit", type=float, help="saturation level S > 0 of the command (default: none, linear)")
    s.add_argument("--out", type=Path, help="FILE.npz: time, u, displacement, command, sensed (and meta, JSON)")
    s.set_defaults(fn=cmd_simulate)
    s = _sim_parser(sub, "limit-cycle", "limit cycle of the saturated law by harmonic balance")
    s.add_argument("--ue", dest="u_e", type=float, help=f"flow speed u_e, 0 < u_e <= {U_E_MAX:g} (or the beam's flags)")
    s.add_argument("--limit", type=float, help="saturation level S > 0 of the command")
    s.add_argument("--torque-limit", type=float, metavar="T", help="motor torque limit (N m), with the beam's flags")
    s.add_argument("--angle-limit", type=float, metavar="TH", help="servo angle limit (rad), with the beam's flags")
    for flag, metavar, text in _DIM_FLAGS:
        s.add_argument(f"--{flag}", type=float, metavar=metavar, help=text + " (the beam, for SI units)")
    s.add_argument("--harmonics", type=int, default=LC_HARMONICS,
                   help=f"highest odd harmonic of the harmonic balance, 1..63 (default {LC_HARMONICS}; 1: the "
                        "first-harmonic describing function)")
    s.add_argument("--verify", action="store_true", help="also simulate and add the simulated amplitude and frequency")
    s.set_defaults(fn=cmd_limit_cycle)
    s = sub.add_parser("design", help="best mechanisms and sensor positions at a flow speed")
    s.add_argument("--ue", dest="u_e", type=float, required=True, help=f"flow speed u_e, 0 < u_e <= {U_E_MAX:g}")
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    s.add_argument("--objective", choices=OBJECTIVES, default="eta_te", help="what to maximise (default eta_te)")
    s.add_argument("--mechanisms", default="all", help="all, or case numbers and keys: 1,3,angle/slope/+")
    s.add_argument("--top", type=int, default=10, help="candidates kept (1-12; with --fin-search 1-1000)")
    _end_flags(s)
    s.add_argument("--fin-search", action="store_true",
                   help="which fin: search the (mu, phi) grid of --fin-mu x --fin-phi (j from --fin-chord)")
    s.add_argument("--fin-mu", default="0,0.05,0.2", help="end masses mu of the search, comma list (default 0,0.05,0.2)")
    s.add_argument("--fin-phi", default="-3,-1,0,0.5",
                   help="end-force coefficients phi of the search, comma list, given as --fin-phi=-3,-1 "
                        "(default -3,-1,0,0.5)")
    s.add_argument("--fin-chord", type=float, default=0.05,
                   help="the fin's chord over L, in (0, 1): j = mu chord^2 / 3 (default 0.05)")
    s.set_defaults(fn=cmd_design)
    s = sub.add_parser("eigs", help="eigenfrequencies at a gain")
    _selectors(s, sign=False)
    _common(s)
    s.add_argument("--gain", type=float, required=True, help=f"feedback gain c, |c| <= {_g(C_MAX_ABS)}")
    s.add_argument("--count", type=int, default=10, help="how many eigenfrequencies, 1..30 (default 10)")
    _end_flags(s)
    s.set_defaults(fn=cmd_eigs)
    s = sub.add_parser("natural", help="natural frequencies at u_e = 0")
    s.add_argument("--bc", choices=["pinned", "cantilever"], required=True, help=_BC)
    s.add_argument("--count", type=int, help="how many, 1..40 (default 11 pinned, 10 cantilever)")
    _end_flags(s)
    s.set_defaults(fn=cmd_natural)
    s = sub.add_parser("flow-limit", help="critical u_e without feedback")
    s.add_argument("--bc", choices=["pinned", "cantilever"], required=True, help=_BC)
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    _end_flags(s)
    s.set_defaults(fn=cmd_flow_limit)
    s = sub.add_parser("loci", help="Argand diagrams: over the gain c or over u_e at c = 0")
    s.add_argument("--over", choices=["c", "u_e"], default="c",
                   help="c (default): the gain grows at fixed gamma, u_e; u_e: the flow speed grows at c = 0")
    _selectors(s)
    s.add_argument("--gamma", type=float, help=_GAMMA + " (with --over c)")
    s.add_argument("--ue", dest="u_e", type=float, help=f"flow speed, 0 < u_e <= {U_E_MAX:g} (with --over c)")
    s.add_argument("--to", type=float, help="final gain (default 1.2 c_cr; with --over c)")
    s.add_argument("--bc", choices=["pinned", "cantilever"], help=_BC + " (with --over u_e)")
    s.add_argument("--ue-max", type=float, default=20.0,
                   help=f"largest u_e, in (0, {U_E_MAX:g}] (default 20; with --over u_e)")
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    _end_flags(s)
    s.set_defaults(fn=cmd_loci)
    s = sub.add_parser("sweep", help="critical surfaces on a (gamma, u_e) grid")
    _selectors(s)
    s.add_argument("--all", action="store_true", help="all 12 mechanisms")
    s.add_argument("--gamma", required=True, help="START:STOP:COUNT, values in (0, 1] (e.g. 0.1:0.9:81)")
    s.add_argument("--ue", required=True, help=f"START:STOP:COUNT, values in (0, {U_E_MAX:g}]")
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    s.add_argument("--branches", type=int, help=_BRANCHES)
    s.add_argument("--out", required=True, type=Path, help="file to write, in an existing folder")
    s.add_argument("--format", choices=["npz", "csv", "json"], default="npz",
                   help="npz (default), csv or json (fields: README, Critical surfaces)")
    s.add_argument("--workers", type=int, help=_PROCESSES)
    s.add_argument("--scheduler", help=_SCHEDULER)
    s.add_argument("--no-truncation", action="store_true",
                   help="skip the check with two more branches (truncation_sensitive left out; ~2x faster)")
    _end_flags(s)
    s.set_defaults(fn=cmd_sweep)
    sub.add_parser("reproduce", help="regenerate the published study: python -m solver reproduce "
                                     "--out DIR [--quick] [--recompute] (REPORT.md, CSV, PNG)")
    s = sub.add_parser("atlas", help="rebuild the shipped atlas in precomputed/atlas (with --flow: the "
                                     "loci in u_e at c = 0 in precomputed/flow)")
    s.add_argument("--out", type=Path, default=None,
                   help="folder (default: the shipped one, precomputed/atlas, or precomputed/flow with --flow)")
    s.add_argument("--flow", action="store_true",
                   help="write the loci in u_e at c = 0 of both beams (pinned-free, cantilever) instead "
                        "of the surfaces (~15 s, in this process: --workers and --scheduler do not apply)")
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    s.add_argument("--workers", type=int, help=_PROCESSES)
    s.add_argument("--scheduler", help=_SCHEDULER)
    s.set_defaults(fn=cmd_atlas)
    for s in sub.choices.values():
        s.add_argument("--json", action="store_true",
                       help="print one JSON object (keys: README, Command line) instead of the summary")
        s.epilog = LIMITS
    return p


def _failure(exc: Exception) -> int:
    """Exit code of an exception, said in one line: 2 for bad input (ValueError), else 1; an
    exception caused by an interrupt (e.g. a signal inside compiled code) is the interrupt."""
    stop = interrupt_in(exc)
    if stop is not None:
        raise stop if isinstance(stop, Interrupted) else Interrupted() from None
    if isinstance(exc, ValueError):
        sys.stderr.write(f"error: {exc}\n")
        return 2
    sys.stderr.write(f"error: computation failed: {type(exc).__name__}: {exc}\n")  # no traceback
    return 1


def _command(name: str):
    """The `name` command registered by an installed package (entry point group
    beam_flutter.commands), loaded only when asked for; None if none is registered."""
    from importlib.metadata import entry_points
    found = entry_points(group="beam_flutter.commands", name=name)
    return next(iter(found)).load() if found else None


def main(argv=None) -> int:
    """Run one command; SIGINT / SIGTERM stop it with one line and exit 130 / 143, once every
    process it started has ended (its workers are ended, not left to finish)."""
    try:
        with interrupts():
            return _run(sys.argv[1:] if argv is None else list(argv))
    except Interrupted as exc:
        # "\r": the line starts at the left even where a progress bar cut short left no newline
        # (seen once in a fresh-clone run: the bar and the line on one line)
        sys.stderr.write("\r" + exc.line() + "\n")
        exc.__traceback__ = exc.__context__ = exc.__cause__ = None  # the frames that hold the pool go
        if end_leftovers():  # threads of a library (kaleido) would finish their work first
            sys.stdout.flush()
            sys.stderr.flush()
            end_tracker()
            os._exit(exc.exit_code)
        return exc.exit_code


def _run(argv) -> int:
    if argv[:1] == ["reproduce"]:  # the report lives above solver/ (it draws figures)
        reproduce = _command("reproduce")
        if reproduce is None:
            sys.stderr.write("error: the 'reproduce' command is not installed (its entry point "
                             "beam_flutter.commands:reproduce); reinstall: pip install -e .\n")
            return 1
        try:
            return reproduce(argv[1:])
        except Exception as exc:  # e.g. a beta the report accepts and the solver refuses
            return _failure(exc)
    args = build_parser().parse_args(argv)
    try:
        out = args.fn(args)
    except Exception as exc:
        return _failure(exc)
    if args.json:
        sys.stdout.write(json.dumps(out) + "\n")
    else:
        sys.stdout.write(summary(args.command, out) + "\n")
    return 0


if __name__ == "__main__":
    code = main()
    end_tracker()  # the process's last child: multiprocessing's tracker would outlive it
    raise SystemExit(code)
