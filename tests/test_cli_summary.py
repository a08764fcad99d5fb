"""The command line for a person (issue 13, item 6): a readable summary per subcommand whose
numbers are the --json values to 5 significant digits, --version, help on every flag with the
limits, no trivial crossings at u_e = 0, and --json keys exactly as docs/cli.md documents.

Runs `solver.__main__.main` in this process (the same code as `python -m solver`)."""
from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import pytest

import solver
from solver import __main__ as cli
from solver._summary import cplx, num

LONG_FLOAT = re.compile(r"\d\.\d{10,}")  #: a raw 16-digit float (5 significant digits need at most 9 decimals)


def run(capsys, *args):
    capsys.readouterr()
    code = cli.main(list(args))
    out, err = capsys.readouterr()
    assert code == 0, err
    return out


def both(capsys, *args):
    """(summary text, JSON dict) of one command."""
    text = run(capsys, *args)
    data = json.loads(run(capsys, *args, "--json"))
    assert not text.lstrip().startswith("{") and not LONG_FLOAT.search(text), text
    return text, data


def readme_keys() -> dict:
    """subcommand -> the keys named in the JSON table of docs/cli.md (first cell's backticked words)."""
    readme = (Path(__file__).resolve().parents[1] / "docs" / "cli.md").read_text()
    table = re.search(r"\| subcommand \| JSON keys \|\n\|---\|---\|\n(.*?)\n\n", readme, re.S)
    out = {}
    for row in table.group(1).splitlines():
        name, keys = re.match(r"\| `([\w-]+)` \| (.*) \|", row).groups()
        out[name] = keys
    return out


def documented(name: str) -> tuple[set, dict]:
    """(base keys, {condition: extra keys}) of a row of docs/cli.md's JSON table written as
    "`keys`; with CONDITION also `keys`; ...": the condition's text without backticks."""
    first, *rest = readme_keys()[name].split("; ")
    extras = {}
    for part in rest:
        cond, keys = re.fullmatch(r"with (.*) also `([^`]*)`", part).groups()
        extras[cond.replace("`", "")] = set(keys.split(", "))
    return set(first.strip("`").split(", ")), extras


BEAM = ["--length", "0.2", "--width", "0.02", "--thickness", "1e-3", "--youngs-modulus", "2e6",
        "--beam-density", "1100", "--fluid-density", "1000", "--flow-speed", "1.627"]  #: u_e = 5.0011


@pytest.mark.parametrize("args, conditions", [
    (["simulate", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c-ratio", "2", "--limit", "0.05",
      "--t-end", "12"], []),
    (["simulate", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c", "1", "--t-end", "6", "--out", "{tmp}/s.npz"],
     ["--out"]),
    (["limit-cycle", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c-ratio", "2", "--limit", "0.05"], []),
    (["limit-cycle", "--case", "3", "--gamma", "0.85", "--c-ratio", "2", "--torque-limit", "0.05", *BEAM,
      "--mu", "0.02", "--j", "1e-5", "--phi", "0.3"], ["the beam's flags"]),
    (["limit-cycle", "--case", "5", "--gamma", "1.0", "--ue", "2", "--c-ratio", "1.5", "--limit", "1", "--verify",
      "--t-end", "30"], ["--verify"]),
    (["dimensional", *BEAM], []),
    (["dimensional", *BEAM, "--fin-span", "0.03", "--fin-chord", "0.01", "--fin-mass", "0.005", "--case", "3",
      "--gamma", "0.85", "--torque-limit", "0.05"], ["a fin", "--torque-limit or --angle-limit",
                                                    "a mechanism and --gamma"]),
], ids=lambda a: a[0] if isinstance(a, list) and a and a[0][0] != "-" else "")
def test_json_keys_of_the_rows_with_conditions(capsys, tmp_path, args, conditions):
    """simulate, limit-cycle and dimensional print the base keys of their row and exactly the
    extra keys of the conditions met."""
    d = json.loads(run(capsys, *[a.replace("{tmp}", str(tmp_path)) for a in args], "--json"))
    base, extras = documented(args[0])
    assert set(conditions) <= set(extras), (conditions, extras)
    assert set(d) == base.union(*(extras[c] for c in conditions)), (set(d), base)


def test_simulate_and_limit_cycle_keys_are_the_issues_names():
    """issue 30's names, in the table: simulate's growth_rate, frequency, amplitude_sensed,
    tip_amplitude and settled; limit-cycle's c_cr, omega, amplitude_sensed, tip_amplitude,
    thrust_te, power_te, eta_te, second_mode and, with --verify, the simulated ones."""
    sim, _ = documented("simulate")
    assert {"growth_rate", "frequency", "amplitude_sensed", "tip_amplitude", "settled"} <= sim
    lc, extras = documented("limit-cycle")
    assert {"c_cr", "omega", "amplitude_sensed", "tip_amplitude", "thrust_te", "power_te", "eta_te",
            "second_mode"} <= lc
    assert {"simulated_amplitude_sensed", "simulated_frequency"} <= extras["--verify"]


def test_simulate_and_limit_cycle_summaries(capsys):
    """The summaries give the --json numbers to 5 digits and say what a value's absence means."""
    args = ["--case", "3", "--gamma", "0.85", "--c-ratio", "2", "--torque-limit", "0.001", *BEAM]
    text, d = both(capsys, "limit-cycle", *args)
    assert (f"c_cr = {num(d['c_cr'])}, Omega = {num(d['omega'])}, sensed amplitude {num(d['amplitude_sensed'])}, "
            f"tip amplitude {num(d['tip_amplitude'])} L") in text, text
    assert f"tip amplitude {num(d['tip_amplitude_mm'])} mm, thrust {num(d['thrust_te_n'])} N" in text
    assert d["second_mode"] is None and "no other neutral gain between c_cr and c" in text and "n/a" not in text
    text, d = both(capsys, "simulate", "--case", "3", "--gamma", "0.85", "--ue", "5", "--c", "1", "--t-end", "10")
    assert d["limit"] is None and "no limit (the linear law)" in text, text
    assert f"growth rate sigma = {num(d['growth_rate'])}, frequency Omega = {num(d['frequency'])}" in text
    assert d["growth_rate"] < 0 and ("not settled" in text) == (not d["settled"])


def test_dimensional_summary_of_a_fin_names_its_end_body(capsys):
    """The fin's mu, j, phi, added mass and inertia are in the summary as in the JSON (5 digits);
    a fin that leaves the beam unstable without feedback is said so, with no 'n/a' for the
    numbers that do not exist."""
    text, d = both(capsys, "dimensional", *BEAM, "--fin-span", "0.03", "--fin-chord", "0.01", "--fin-mass",
                   "0.005", "--case", "3", "--gamma", "0.85")
    beam = solver.dimensional(0.2, 0.02, 1e-3, 2e6, 1100, 1000, 1.627)
    m = beam.m_e + beam.m_b
    added = 1000 * 3.141592653589793 * 0.03 ** 2 / 4 * 0.01  # flat plate: rho_f pi s^2 / 4 per unit chord
    assert d["fin_added_mass"] == pytest.approx(added, rel=1e-12)
    assert d["mu"] == pytest.approx((0.005 + added) / (m * 0.2), rel=1e-12)
    assert d["phi"] == pytest.approx(1 - 0.03 ** 2 / (0.02 ** 2 + 1e-3 ** 2), rel=1e-12)
    assert f"mu = {num(d['mu'])}, j = {num(d['j'])}, phi = {num(d['phi'])}" in text, text
    assert f"added mass {num(d['fin_added_mass'])} kg" in text
    assert f"{num(d['fin_inertia'])} kg m^2 + added inertia {num(d['fin_added_inertia'])} kg m^2" in text
    assert "n/a" not in text, text
    verdict = {"flutter": "flutter with the fin: c_cr", "divergence": "divergence with the fin",
               "unstable_without_feedback": "unstable without feedback with the fin",
               "none": "no instability with the fin"}[d["kind"]]
    assert verdict in text, text
    text, d = both(capsys, "dimensional", *BEAM, "--case", "3", "--gamma", "0.85")  # no fin: no fin lines
    assert d["kind"] == "flutter" and "fin" not in text and f"wave speed {num(d['wave_speed_m_s'])} m/s" in text


def test_version(capsys):
    with pytest.raises(SystemExit) as e:
        cli.main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"beam-flutter {solver.__version__}"


def test_every_flag_has_help_and_the_limits_are_shown():
    parser = cli.build_parser()
    subs = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices
    for name, sub in subs.items():
        for action in sub._actions:
            assert action.help and action.help != argparse.SUPPRESS, (name, action.option_strings)
    text = subs["critical"].format_help() + parser.format_help()
    assert "0 < u_e <= 40" in text and "branches 1..14" in text and "1..14" in subs["sweep"].format_help()
    assert str(solver._laws.U_E_MAX).rstrip("0").rstrip(".") == "40" and solver._laws.MAX_BRANCHES == 14


def test_critical_and_waveform_summaries(capsys):
    text, d = both(capsys, "critical", "--case", "3", "--gamma", "0.85", "--ue", "5.0")
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert d["c_cr"] == cp.c_cr and d["kind"] == "flutter"
    assert f"flutter at c_cr = {num(cp.c_cr)}, Omega_cr = {num(cp.omega_cr)} (band {cp.band}, mode {cp.mode})" in text
    assert "moment/slope/+ (case 3) at gamma = 0.85, u_e = 5, beta = 0.9822" in text
    assert f"with {d['branches_k2']} branches: c_cr = {num(d['c_cr_k2'])}" in text
    text, d = both(capsys, "waveform", "--case", "6", "--gamma", "0.9", "--ue", "3.4")
    for key in ("thrust", "power", "eta", "k_bar", "psf", "wave_speed", "eta_star", "eta_te"):
        assert f"= {num(d[key])}" in text, key
    assert ("positive thrust" in text) == d["positive_thrust"]
    text, d = both(capsys, "critical", "--case", "5", "--gamma", "0.5", "--ue", "9.5")  # above 8.99
    assert d["kind"] == "unstable_without_feedback" and "unstable without feedback" in text


def test_spectrum_summaries(capsys):
    text, d = both(capsys, "eigs", "--case", "3", "--gamma", "0.85", "--ue", "5.0", "--gain", "2.0", "--count", "5")
    rows = [ln.split() for ln in text.splitlines()[2:]]
    assert [(r[1], r[2]) for r in rows] == [(num(re), num(im)) for re, im in d["omega"]]
    assert all(r[3] == ("grows" if im < 0 else "decays") for r, (_, im) in zip(rows, d["omega"]))
    text, d = both(capsys, "natural", "--bc", "cantilever")
    assert [f"omega_{n} = {num(w)}" for n, w in enumerate(d["omega"], 1)] == [ln.strip() for ln in text.splitlines()[1:]]
    text, d = both(capsys, "flow-limit", "--bc", "pinned")
    assert f"u_e = {num(d['u_e_cr'])}" in text and f"mode {d['mode']}" in text


def test_loci_list_loci_and_only_real_crossings(capsys):
    text, d = both(capsys, "loci", "--over", "u_e", "--bc", "pinned", "--ue-max", "15")
    assert d["crossings"] and all(c["u_e"] > 1e-3 for c in d["crossings"])  # none at the start, u_e = 0
    limit = solver.flow_limit("pinned")  # independent: the first destabilising crossing is the flow limit
    first = d["crossings"][0]
    assert first["destabilising"] and first["u_e"] == pytest.approx(limit.u_e_cr, rel=1e-6)
    assert not [lo for lo in d["loci"] if lo["end"] == "crossing" and lo["u_e"][-1] < 1e-3]
    assert len([lo for lo in d["loci"] if lo["u_e"][0] == 0.0]) == 11  # one per branch from u_e = 0
    lines = text.splitlines()
    assert lines[0] == f"Argand diagram over u_e: {len(d['loci'])} loci, {len(d['crossings'])} crossings of Im omega = 0"
    listed = lines[lines.index("crossings:") + 1:]
    assert listed == [f"  u_e = {num(c['u_e'])}: omega = {cplx(c['omega'])}, mode {c['mode']}, "
                      + ("destabilising" if c["destabilising"] else "stabilising") for c in d["crossings"]]
    assert sum(ln.startswith("  mode ") for ln in lines) == len(d["loci"])
    text, d = both(capsys, "loci", "--over", "c", "--case", "2", "--gamma", "0.2", "--ue", "8.87")
    assert f"c = {num(d['crossings'][0]['c'])}: omega = {cplx(d['crossings'][0]['omega'])}" in text


def test_sweep_summary(capsys, tmp_path):
    text, d = both(capsys, "sweep", "--case", "6", "--gamma", "0.5:0.9:2", "--ue", "2:4:2", "--workers", "1",
                   "--out", str(tmp_path / "s.npz"), "--no-truncation")
    assert text.strip() == f"wrote {tmp_path / 's.npz'} (npz): angle/displacement/-, 4 points ({d['fallbacks']} " \
                           "decided by the full tracer)"


@pytest.mark.parametrize("args", [
    ["critical", "--case", "3", "--gamma", "0.85", "--ue", "5.0"],
    ["waveform", "--case", "6", "--gamma", "0.9", "--ue", "3.4"],
    ["eigs", "--case", "3", "--gamma", "0.85", "--ue", "5.0", "--gain", "2.0", "--count", "3"],
    ["natural", "--bc", "pinned"],
    ["flow-limit", "--bc", "cantilever"],
    ["loci", "--over", "c", "--case", "2", "--gamma", "0.2", "--ue", "8.87"],
    ["design", "--ue", "5", "--mechanisms", "3", "--top", "1"],
], ids=lambda a: a[0])
def test_json_keys_are_the_documented_ones(capsys, args):
    d = json.loads(run(capsys, *args, "--json"))
    documented = readme_keys()[args[0]]
    if args[0] == "waveform":  # "the keys of critical (without the truncation check) plus ..."
        crit = readme_keys()["critical"].strip("`").split(", ")
        named = {k for k in crit if k not in ("c_cr_k2", "branches_k2", "truncation_sensitive")} | \
            set(documented.split("plus ", 1)[1].strip("`").split(", "))
        assert set(d) == named
    elif args[0] == "loci":
        assert set(d) == {"parameter", "loci", "crossings", "mu", "j", "phi"}
        assert set(d["loci"][0]) == {"mode", "c", "omega", "on_axis", "end", "message"}
        assert set(d["crossings"][0]) == {"c", "omega", "mode", "destabilising"}  # docs/cli.md: "crossings" fields
    elif args[0] == "eigs":
        assert set(d) == {"omega", "success", "message", "mu", "j", "phi"}
    elif args[0] == "design":  # "`keys` (with --fin-search: ...)"
        assert set(d) == set(documented.split(" (with", 1)[0].strip("`").split(", ")), (set(d), documented)
    else:
        assert set(d) == set(documented.strip("`").split(", ")), (set(d), documented)


def test_dimensional_summary_says_when_the_flow_is_outside_the_solver(capsys):
    """A soft beam in a fast flow: u_e = U L sqrt(m_e / EI) far above 40 (hand calculation below);
    the summary says no critical point can be computed; an ordinary beam gets no such note."""
    beam = ["--length", "1", "--width", "0.02", "--thickness", "0.0001", "--youngs-modulus", "2e6",
            "--beam-density", "1200", "--fluid-density", "1000"]
    ei = 2e6 * 1e-4 * 0.02 ** 3 / 12  # I = h w^3 / 12
    m_e = 1000 * 3.141592653589793 * (0.02 ** 2 + 0.0001 ** 2) / 4  # fluid in the circumscribing cylinder
    u_e = 50 * 1 * (m_e / ei) ** 0.5
    text, data = both(capsys, "dimensional", *beam, "--flow-speed", "50")
    assert data["u_e"] == pytest.approx(u_e, rel=1e-12) and u_e > 40
    assert f"note: u_e = {num(u_e)} is outside [1e-06, 40]" in text, text
    text, data = both(capsys, "dimensional", *beam, "--flow-speed", "0.5")
    assert data["u_e"] == pytest.approx(u_e / 100, rel=1e-12) and "note" not in text, text
