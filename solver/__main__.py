"""Command line: python -m solver SUBCOMMAND ... [--json]. Exit 0 ok, 2 bad input, 1 failure."""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from ._interrupt import end_leftovers, interrupt_in
from ._laws import BETA_MIN, C_MAX_ABS, MAX_BRANCHES, U_E_MAX, U_E_MIN
from ._summary import summary
from . import codec
from .codec import number as _num
from . import (BETA_REF, METHODS, Interrupted, __version__, Law, all_mechanisms, dimensional, eigenvalues,
               flow_limit, flow_loci, design, OBJECTIVES, Mechanism, gain_loci, interrupts, mechanism,
               natural_frequencies, truncation_check, waveform)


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
    tc = truncation_check(_mech(a), a.gamma, a.u_e, a.beta, a.branches, a.method)
    return {**codec.encode(tc.critical), "c_cr_k2": _pick(tc.critical_k2, ["c_cr"])["c_cr"],
            "branches_k2": tc.branches_k2, "truncation_sensitive": tc.truncation_sensitive}


#: the waveform metrics the waveform subcommand prints (after the critical point's keys)
WAVE_KEYS = ("thrust", "power", "eta", "k_bar", "psf", "wave_speed", "eta_star", "thrust_te", "power_te",
             "eta_te", "positive_thrust")


def cmd_waveform(a):
    cp, wf = waveform(_mech(a), a.gamma, a.u_e, a.beta, a.branches, a.method)
    return {**codec.encode(cp), **_pick(wf, WAVE_KEYS)}


_DIM_FLAGS = (("length", "L", "beam length (m)"), ("width", "W", "width w (m), I = h w^3 / 12"),
              ("thickness", "H", "thickness h (m)"), ("youngs-modulus", "E", "Young's modulus (Pa)"),
              ("beam-density", "RB", "beam density (kg/m^3)"), ("fluid-density", "RF", "fluid density (kg/m^3)"),
              ("flow-speed", "U", "flow speed U_e (m/s)"))


def cmd_dimensional(a):
    d = dimensional(**{f.replace("-", "_"): getattr(a, f.replace("-", "_")) for f, _, _ in _DIM_FLAGS})
    out = _pick(d, ("EI", "m_b", "m_e", "beta", "u_e", "time_scale"))
    chosen = a.case is not None or a.actuation or a.sensing or a.sign
    if a.gamma is None and not chosen:
        return out
    if a.gamma is None or not chosen:
        raise ValueError("give --gamma together with a mechanism (--case N or --actuation/--sensing/--sign)")
    mech = _mech(a)
    if not BETA_MIN <= d.beta < 1.0:  # named by the flags that give it, not by beta or u_e alone
        raise ValueError(f"--fluid-density and --beam-density give this beam beta = {d.beta:.4g}; a critical "
                         f"point needs beta in [{BETA_MIN:g}, 1) (beta = m_e / (m_e + m_b))")
    if not U_E_MIN <= d.u_e <= U_E_MAX:
        raise ValueError(f"--flow-speed {a.flow_speed:g} m/s gives this beam u_e = {d.u_e:.4g}; a critical "
                         f"point needs u_e in [{U_E_MIN:g}, {U_E_MAX:g}] (u_e = U_e L sqrt(m_e / EI))")
    cp, wf = waveform(mech, a.gamma, d.u_e, d.beta)
    gain, unit = d.gain(mech.law, cp.c_cr) if cp.c_cr is not None else (None, d.gain(mech.law, 0.0)[1])
    out.update(_pick(cp, ("c_cr", "omega_cr", "kind")), gain=_num(gain), gain_unit=unit,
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


def cmd_design(a):
    d = design(a.u_e, a.beta, a.objective, _mechanism_list(a.mechanisms), a.top)
    cand = lambda c: _pick(c, _CAND_KEYS)
    return {"u_e": d.u_e, "beta": d.beta, "objective": d.objective,
            "candidates": [cand(c) for c in d.candidates], "pareto": [cand(c) for c in d.pareto],
            "message": d.message}


def cmd_eigs(a):
    ev = eigenvalues(_law(a), a.gamma, a.u_e, a.gain, a.beta, a.count)
    return _pick(ev, ("omega", "success", "message"))


def cmd_natural(a):
    count = a.count if a.count is not None else (11 if a.bc == "pinned" else 10)
    return {"bc": a.bc, "omega": [float(w) for w in natural_frequencies(a.bc, count)]}


def cmd_flow_limit(a):
    fl = flow_limit(a.bc, a.beta)
    return {"bc": a.bc, "beta": fl.beta, "u_e_cr": fl.u_e_cr, "omega_cr": fl.omega_cr, "mode": fl.mode}


def cmd_loci(a):
    if a.over == "u_e":
        if a.bc is None:
            raise ValueError("--bc pinned|cantilever is required with --over u_e")
        loci, crossings = flow_loci(a.bc, a.ue_max, a.beta)
        param = "u_e"
    else:
        if a.gamma is None or a.u_e is None:
            raise ValueError("--gamma and --ue are required with --over c")
        loci, crossings = gain_loci(_mech(a), a.gamma, a.u_e, a.to, a.beta)
        param = "c"
    return codec.encode_loci(loci, crossings, param)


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
    res = run_sweep(mechs, gamma, u_e, a.beta, a.branches, a.workers, a.scheduler,
                    progress=not a.json, truncation=not a.no_truncation)
    write_sweep(res, a.out, a.format)
    return {"out": str(a.out), "format": a.format, "mechanisms": list(res),
            "points": int(len(gamma) * len(u_e) * len(res)),
            "fallbacks": int(sum(r.fallbacks for r in res.values()))}


def cmd_atlas(a):
    from ._atlas import build_atlas
    folder = build_atlas(a.out, a.beta, a.workers, a.scheduler, progress=not a.json)
    return {"out": str(folder)}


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
        s.set_defaults(fn=fn)
    s = sub.add_parser("dimensional", help="non-dimensional groups of a beam in SI units; with a mechanism "
                                           "and --gamma its critical point in SI units")
    for flag, metavar, text in _DIM_FLAGS:
        s.add_argument(f"--{flag}", type=float, required=True, metavar=metavar, help=text)
    _selectors(s)
    s.add_argument("--gamma", type=float, help=_GAMMA)
    s.set_defaults(fn=cmd_dimensional)
    s = sub.add_parser("design", help="best mechanisms and sensor positions at a flow speed")
    s.add_argument("--ue", dest="u_e", type=float, required=True, help=f"flow speed u_e, 0 < u_e <= {U_E_MAX:g}")
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
    s.add_argument("--objective", choices=OBJECTIVES, default="eta_te", help="what to maximise (default eta_te)")
    s.add_argument("--mechanisms", default="all", help="all, or case numbers and keys: 1,3,angle/slope/+")
    s.add_argument("--top", type=int, default=10, help="candidates kept (1-12)")
    s.set_defaults(fn=cmd_design)
    s = sub.add_parser("eigs", help="eigenfrequencies at a gain")
    _selectors(s, sign=False)
    _common(s)
    s.add_argument("--gain", type=float, required=True, help=f"feedback gain c, |c| <= {_g(C_MAX_ABS)}")
    s.add_argument("--count", type=int, default=10, help="how many eigenfrequencies, 1..30 (default 10)")
    s.set_defaults(fn=cmd_eigs)
    s = sub.add_parser("natural", help="natural frequencies at u_e = 0")
    s.add_argument("--bc", choices=["pinned", "cantilever"], required=True, help=_BC)
    s.add_argument("--count", type=int, help="how many, 1..40 (default 11 pinned, 10 cantilever)")
    s.set_defaults(fn=cmd_natural)
    s = sub.add_parser("flow-limit", help="critical u_e without feedback")
    s.add_argument("--bc", choices=["pinned", "cantilever"], required=True, help=_BC)
    s.add_argument("--beta", type=float, default=BETA_REF, help=_BETA)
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
    s.set_defaults(fn=cmd_sweep)
    sub.add_parser("reproduce", help="regenerate the published study: python -m solver reproduce "
                                     "--out DIR [--quick] [--recompute] (REPORT.md, CSV, PNG)")
    s = sub.add_parser("atlas", help="rebuild the shipped atlas in solver/precomputed/atlas")
    s.add_argument("--out", type=Path, default=None, help="folder (default: the shipped atlas, solver/precomputed/atlas)")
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
    """Run one command; SIGINT / SIGTERM stop it with one line and exit 130 / 143."""
    try:
        with interrupts():
            return _run(sys.argv[1:] if argv is None else list(argv))
    except Interrupted as exc:
        sys.stderr.write(exc.line() + "\n")
        if end_leftovers():  # threads of a library (kaleido) would finish their work first
            sys.stdout.flush()
            sys.stderr.flush()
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
    raise SystemExit(main())
