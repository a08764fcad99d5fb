"""Readable summaries of the command line's results (what is printed without --json).

Each subcommand's JSON object (the one --json prints, keys as in the README) is rendered by the
formatter registered for it with `@summarises(name)`; a subcommand without one gets `generic`.
Numbers are shown to 5 significant digits; non-dimensional quantities have no unit.
"""
from __future__ import annotations

import math

from ._laws import BETA_MIN, CASES, U_E_MAX, U_E_MIN, check_beta, check_u_e

__all__ = ["summary", "summarises", "num", "cplx"]

_FORMATTERS = {}


def summarises(command: str):
    """Register the formatter of a subcommand's result dict."""
    def register(fn):
        _FORMATTERS[command] = fn
        return fn
    return register


def summary(command: str, out: dict) -> str:
    return _FORMATTERS.get(command, generic)(out)


def num(x, digits: int = 5) -> str:
    """x to `digits` significant digits; 'n/a' for a value that does not exist."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        return str(x)
    return f"{x:.{digits}g}"


def cplx(w) -> str:
    """[re, im] as 're + im i' (5 significant digits)."""
    re, im = w
    if re is None or im is None:
        return "n/a"
    return f"{num(re)} {'-' if im < 0 else '+'} {num(abs(im))}i"


def generic(out: dict) -> str:
    """key: value lines, numbers to 5 significant digits, rows of records one per line."""
    lines = []
    for k, v in out.items():
        if isinstance(v, list) and v and all(isinstance(e, dict) for e in v):
            lines.append(f"{k}:")
            lines += [f"  {n}. " + ", ".join(f"{a} {num(x)}" for a, x in e.items()
                                             if not isinstance(x, (list, dict))) for n, e in enumerate(v, 1)]
        elif isinstance(v, list):
            shown = ", ".join(num(x) for x in v[:12])
            lines.append(f"{k}: {shown}" + (f", ... ({len(v)} values)" if len(v) > 12 else ""))
        else:
            lines.append(f"{k}: {num(v)}")
    return "\n".join(lines)


def _mechanism(d) -> str:
    key = f"{d['actuation']}/{d['sensing']}/{d['sign']}"
    case = next((n for n, m in CASES.items() if m.key == key), None)
    return f"{key}" + (f" (case {case})" if case else "")


def _verdict(d) -> list[str]:
    kind = d["kind"]
    if kind == "flutter":
        v = (f"flutter at c_cr = {num(d['c_cr'])}, Omega_cr = {num(d['omega_cr'])} "
             f"(band {d['band']}, mode {d['mode']})")
    elif kind == "divergence":
        v = f"divergence at c_cr = {num(d['c_cr'])} (Omega_cr = 0, mode {d['mode']})"
    elif kind == "unstable_without_feedback":
        v = (f"unstable without feedback: the flow alone destabilises the beam (c_cr = 0, "
             f"Omega = {num(d['omega_cr'])}, mode {d['mode']})")
    else:
        v = "no instability: no considered branch crosses within the gain bound"
    return [v] + _status(d)


def _status(d) -> list[str]:
    """The line of a point's message: a warning if it failed, a note if it succeeded with one."""
    if not d.get("success", True):
        return [f"warning: {d['message']}"]
    return [f"note: {d['message']}"] if d.get("message") else []


def _end_body(d) -> list[str]:
    """The line naming a non-zero end body: branches and bands are its beam's (docs/model.md section 8)."""
    if not any(d.get(k) for k in ("mu", "j", "phi")):
        return []
    return [f"end body mu = {num(d['mu'])}, j = {num(d['j'])}, phi = {num(d['phi'])}: branches, bands and "
            "natural frequencies of the beam with it"]


def _point(d) -> list[str]:
    return [f"{_mechanism(d)} at gamma = {num(d['gamma'])}, u_e = {num(d['u_e'])}, beta = {num(d['beta'])}",
            f"{d['branches']} branches considered, method {d['method']}"] + _end_body(d)


@summarises("critical")
def _critical(d):
    lines = _point(d) + _verdict(d)
    if "c_cr_k2" in d:
        sens = "truncation-sensitive" if d.get("truncation_sensitive") else "not truncation-sensitive"
        lines.append(f"with {d['branches_k2']} branches: c_cr = {num(d['c_cr_k2'])} ({sens})")
    return "\n".join(lines)


@summarises("waveform")
def _waveform(d):
    lines = _point(d) + _verdict(d)
    if d["kind"] != "flutter":
        return "\n".join(lines + ["no onset waveform (not flutter)"])
    thrust = "positive thrust" if d["positive_thrust"] else "drag (negative thrust)"
    lines += [f"onset waveform, per unit amplitude^2: {thrust}",
              f"  thrust F = {num(d['thrust'])}, power P = {num(d['power'])}, Froude efficiency eta = {num(d['eta'])}"]
    if "eta_te" in d:
        lines.append(f"  trailing edge: F_te = {num(d.get('thrust_te'))}, P_te = {num(d.get('power_te'))}, "
                     f"eta_te = {num(d['eta_te'])}")
    lines += [f"  k_bar = {num(d['k_bar'])}, PSF = {num(d['psf'])}, wave speed Omega/k_bar = "
              f"{num(d['wave_speed'])}, eta_star = {num(d['eta_star'])}"]
    return "\n".join(lines)


@summarises("eigs")
def _eigs(d):
    lines = [f"{len(d['omega'])} eigenfrequencies with Re omega >= 0, by Re omega "
             "(time factor e^(i omega tau): Im omega < 0 grows)",
             f"{'':>4} {'Re omega':>12} {'Im omega':>12}"]
    for n, (re, im) in enumerate(d["omega"], 1):
        state = "grows" if im is not None and im < 0 else "decays" if im is not None and im > 0 else "neutral"
        lines.append(f"{n:>4} {num(re):>12} {num(im):>12}  {state}")
    if not d["success"]:
        lines.append(f"warning: {d['message']}")
    return "\n".join(lines)


_BEAM = {"pinned": "pinned-free beam (moment laws)", "cantilever": "cantilever (angle laws)"}


@summarises("natural")
def _natural(d):
    first = 0 if d["bc"] == "pinned" else 1
    lines = [f"natural frequencies of the {_BEAM[d['bc']]} at u_e = 0, c = 0:"]
    lines += [f"  omega_{n} = {num(w)}" for n, w in enumerate(d["omega"], first)]
    return "\n".join(lines + _end_body(d))


@summarises("flow-limit")
def _flow_limit(d):
    how = f"by {d['kind']}, " if "kind" in d else ""
    return "\n".join([f"{_BEAM[d['bc']]} at beta = {num(d['beta'])}, c = 0: the flow alone destabilises it at "
                      f"u_e = {num(d['u_e_cr'])} ({how}Omega = {num(d['omega_cr'])}, mode {d['mode']})"]
                     + _end_body(d))


@summarises("loci")
def _loci(d):
    p = d["parameter"]
    n = len(d["crossings"])
    lines = [f"Argand diagram over {p}: {len(d['loci'])} loci, {n} crossing{'' if n == 1 else 's'} of Im omega = 0"]
    lines.append("loci:")
    for lo in d["loci"]:
        values = lo[p]
        lines.append(f"  mode {lo['mode']}: {p} {num(values[0])} to {num(values[-1])}, omega "
                     f"{cplx(lo['omega'][0])} to {cplx(lo['omega'][-1])}, ends: {lo['end']}"
                     + (f" ({lo['message']})" if lo.get("message") else ""))
    lines.append("crossings:" if d["crossings"] else "crossings: none")
    for c in d["crossings"]:
        lines.append(f"  {p} = {num(c[p])}: omega = {cplx(c['omega'])}, mode {c['mode']}, "
                     + ("destabilising" if c["destabilising"] else "stabilising"))
    return "\n".join(lines)


@summarises("sweep")
def _sweep(d):
    mechs = d["mechanisms"]
    which = mechs[0] if len(mechs) == 1 else f"{len(mechs)} mechanisms"
    return (f"wrote {d['out']} ({d['format']}): {which}, {d['points']} points "
            f"({d['fallbacks']} decided by the full tracer)")


@summarises("atlas")
def _atlas(d):
    what = "the loci in u_e at c = 0" if d.get("part") == "flow" else "the atlas"
    return f"wrote {what} to {d['out']}"


def _accepted(check, value) -> bool:
    """Whether the solver's own input check (check_u_e, check_beta) accepts value."""
    try:
        check(value)
    except ValueError:
        return False
    return True


@summarises("dimensional")
def _dimensional(d):
    lines = [f"EI = {num(d['EI'])} N m^2, m_b = {num(d['m_b'])} kg/m, m_e = {num(d['m_e'])} kg/m",
             f"beta = {num(d['beta'])}, u_e = {num(d['u_e'])}, time scale = {num(d['time_scale'])} s"]
    out_of_range = [f"{name} = {num(d[name])} is outside {rng}" for name, check, rng in (
        ("u_e", check_u_e, f"[{U_E_MIN:g}, {U_E_MAX:g}]"), ("beta", check_beta, f"[{BETA_MIN:g}, 1)"))
        if not _accepted(check, d[name])]
    if out_of_range:
        lines.append(f"note: {' and '.join(out_of_range)}, the range the solver computes: "
                     "no critical point for this beam and flow")
    if "fin_added_mass" in d:
        lines += [f"fin: end body mu = {num(d['mu'])}, j = {num(d['j'])}, phi = {num(d['phi'])} "
                  "(docs/model.md section 8)",
                  f"  added mass {num(d['fin_added_mass'])} kg (flat plate, included in mu); rotary inertia "
                  f"{num(d['fin_inertia'])} kg m^2 + added inertia {num(d['fin_added_inertia'])} kg m^2 "
                  "about the beam's end (included in j)"]
    if "limit" in d:
        lines.append(f"actuator limit: S = {num(d['limit'])} (the command's saturation level)")
    if "kind" in d:
        lines += _dimensional_point(d)
    return "\n".join(lines)


def _dimensional_point(d) -> list[str]:
    """The critical point of `dimensional` in SI units, worded by its kind; a value that does not
    exist is said so, not printed as n/a."""
    fin = " with the fin" if "fin_added_mass" in d else ""
    gain = f"c_cr = {num(d['c_cr'])} (C = {num(d['gain'])} {d['gain_unit']})"
    kind = d["kind"]
    if kind == "flutter":
        speed = (f"wave speed {num(d['wave_speed_m_s'])} m/s" if d.get("wave_speed_m_s") is not None
                 else "no wave speed (the onset waveform's average wavenumber k_bar is 0)")
        line = (f"flutter{fin}: {gain}, Omega_cr = {num(d['omega_cr'])} ({num(d['frequency_hz'])} Hz), {speed}")
    elif kind == "divergence":
        line = f"divergence{fin} (a static instability, Omega_cr = 0): {gain}"
    elif kind == "unstable_without_feedback":
        hz = f"Omega = {num(d['omega_cr'])} ({num(d['frequency_hz'])} Hz)" if d.get("omega_cr") else \
            "Omega = 0: it grows without oscillating"
        line = (f"unstable without feedback{fin}: the flow alone destabilises the beam (c_cr = 0, mode "
                f"{d['mode']}, {hz}); no gain is critical and no wave speed is defined")
    else:
        line = f"no instability{fin}: no considered branch crosses within the gain bound"
    return [line] + _status(d)


@summarises("design")
def _design(d):
    lines = [f"best mechanisms at u_e = {num(d['u_e'])}, beta = {num(d['beta'])}, objective {d['objective']}:"]
    for n, c in enumerate(d["candidates"], 1):
        lines.append(f"  {n}. {_mechanism(c)}: gamma = {num(c['gamma'])}, c_cr = {num(c['c_cr'])}, "
                     f"Omega_cr = {num(c['omega_cr'])}, {d['objective']} = {num(c['objective_value'])}")
    if d.get("pareto"):
        lines.append("not dominated (objective up, Omega_cr down): "
                     + ", ".join(f"{c['actuation']}/{c['sensing']}/{c['sign']} at gamma {num(c['gamma'])}"
                                 for c in d["pareto"]))
    if d.get("message"):
        lines.append(f"note: {d['message']}")
    return "\n".join(lines)


def _run_point(d) -> str:
    return (f"{_mechanism(d)} at gamma = {num(d['gamma'])}, u_e = {num(d['u_e'])}, beta = {num(d['beta'])}, "
            f"c = {num(d['c'])}, " + (f"limit S = {num(d['limit'])}" if d.get("limit") is not None
                                      else "no limit (the linear law)"))


@summarises("simulate")
def _simulate(d):
    lines = [_run_point(d)] + _end_body(d)
    lines.append(f"simulated to tau = {num(d['t_end'])} (degree {d['degree']}, {d['switches']} switches of the "
                 f"command); initial mode omega = {cplx(d['omega_discrete'])}"
                 + ("" if d.get("resolved") else " (not resolved in the degree)"))
    if d.get("growth_rate") is None:
        lines.append("no oscillation to fit")
    else:
        state = "settled" if d["settled"] else "not settled: amplitudes at t_end"
        lines.append(f"growth rate sigma = {num(d['growth_rate'])}, frequency Omega = {num(d['frequency'])}; "
                     f"sensed amplitude {num(d['amplitude_sensed'])}, tip amplitude {num(d['tip_amplitude'])} L "
                     f"({state})")
    if d.get("power_actuator") is not None:
        lines.append(f"mean power over the last period: joint {num(d['power_actuator'])}, trailing edge "
                     f"{num(d['power_te'])}")
    if d.get("out"):
        lines.append(f"wrote {d['out']}")
    if not d.get("success", True):
        lines.append(f"warning: {d['message']}")
    return "\n".join(lines)


@summarises("limit-cycle")
def _limit_cycle(d):
    lines = [_run_point(d)] + _end_body(d)
    method = ("describing function" if d.get("harmonics") == 1 else
              f"harmonic balance, harmonics 1..{d['harmonics']}" if d.get("harmonics") else "describing function")
    lines.append(f"limit cycle ({method}): c_cr = {num(d['c_cr'])}, Omega = {num(d['omega'])}, "
                 f"sensed amplitude {num(d['amplitude_sensed'])}, tip amplitude {num(d['tip_amplitude'])} L")
    lines.append(f"thrust_te = {num(d['thrust_te'])}, power_te = {num(d['power_te'])}, eta_te = {num(d['eta_te'])}")
    if "tip_amplitude_mm" in d:
        lines.append(f"in SI units: tip amplitude {num(d['tip_amplitude_mm'])} mm, thrust {num(d['thrust_te_n'])} N, "
                     f"power {num(d['power_te_w'])} W, {num(d['frequency_hz'])} Hz")
    lines.append("no other neutral gain between c_cr and c" if d.get("second_mode") is None else
                 f"another neutral gain c = {num(d['second_mode'])} lies between c_cr and c: a second mode could "
                 "take over")
    if "simulated_amplitude_sensed" in d:
        state = "settled" if d.get("simulated_settled") else "not settled"
        lines.append(f"simulated: sensed amplitude {num(d['simulated_amplitude_sensed'])}, frequency "
                     f"{num(d['simulated_frequency'])} ({state})")
    if d.get("message"):
        lines.append(f"note: {d['message']}")
    return "\n".join(lines)
