"""The dashboard's simulate card (app/simulate.py): its URL keys, its data and its views.

The card's data must be solver.simulate and solver.limit_cycle called directly at the same
point (the memo and the codec in between change no number); its figure draws those arrays,
the envelope of the least stable eigenvalue and the harmonic balance's amplitude.
"""
from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest
from dash import no_update
from dash.exceptions import PreventUpdate

import solver
from app import simulate
from app.beam3d import Shape, deflection, wave_from_json, wave_to_json
from app.common import Context
from app.design import BEAM_FIELDS
from app.data import Data, SIM_PERIODS, SIM_POINTS
from app.figures import untyped
from app.query import DEFAULT, C_RATIO_RANGE, LIMIT_RANGE, from_store, parse_query, to_query, with_simulation

CASE3 = solver.CASES[3]
LINK = "?case=3&gamma=0.85&u_e=5&c_ratio=2&limit=0.1"


# --- the URL keys c_ratio and limit ---------------------------------------------------------

def test_query_keys_parse_and_round_trip():
    sel, msgs = parse_query(LINK)
    assert msgs == []
    assert (sel.c_ratio, sel.limit) == (2.0, 0.1)
    assert to_query(sel) == LINK  # canonical: the link is its own query
    assert parse_query(to_query(sel)) == (sel, [])
    assert from_store(sel.to_dict()) == sel  # through the selection store
    lin, msgs = parse_query("?case=3&gamma=0.85&u_e=5&c_ratio=1.25")
    assert msgs == [] and (lin.c_ratio, lin.limit) == (1.25, None)
    assert to_query(lin).endswith("&c_ratio=1.25")  # limit written only when set
    assert "c_ratio" not in to_query(DEFAULT) and "limit" not in to_query(DEFAULT)
    assert parse_query("?case=3&c_ratio=2&limit=none") == (replace(DEFAULT, c_ratio=2.0), [])


@pytest.mark.parametrize("search, c_ratio, limit, match", [
    ("?c_ratio=9", C_RATIO_RANGE[1], None, r"c_ratio must be a number in \[0.5, 3\].*'9'; using the nearest bound 3"),
    ("?c_ratio=0.1&limit=1", C_RATIO_RANGE[0], 1.0, r"c_ratio must be a number in \[0.5, 3\].*nearest bound 0.5"),
    ("?c_ratio=abc", None, None, r"c_ratio must be a number in \[0.5, 3\].*'abc'; no simulation"),
    ("?c_ratio=2&limit=-1", 2.0, None, r"limit must be a number in \[1e-06, 1e\+06\].*'-1'; using none"),
    ("?c_ratio=2&limit=0", 2.0, None, r"limit must be .*'0'; using none \(the linear law\)"),
    ("?c_ratio=2&limit=nan", 2.0, None, r"limit must be .*'nan'"),
    ("?c_ratio=2&limit=1e9", 2.0, LIMIT_RANGE[1], r"limit must be .*'1e9'; using the nearest bound 1e\+06"),
    ("?limit=1", None, None, r"limit without c_ratio ignored"),
])
def test_bad_query_keys_give_a_message_and_a_clamped_value(search, c_ratio, limit, match):
    sel, msgs = parse_query(search)
    assert len(msgs) == 1
    assert re.search(match, msgs[0]), msgs
    assert (sel.c_ratio, sel.limit) == (c_ratio, limit)
    assert parse_query(to_query(sel)) == (sel, [])  # the put-right query is canonical


def test_with_simulation_validates_as_the_url():
    sel, msgs = with_simulation(DEFAULT, 2.0, 0.05)
    assert (sel.c_ratio, sel.limit, msgs) == (2.0, 0.05, [])
    sel, msgs = with_simulation(DEFAULT, True, None)  # a bool is no number
    assert sel.c_ratio is None and "c_ratio must be" in msgs[0]


# --- the card's data: solver.simulate and solver.limit_cycle at the point ----------------------

@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return Data(None, tmp_path_factory.mktemp("simulate-cache"))


@pytest.fixture(scope="module")
def card(data):
    """The card's payload at the link's point (case 3 at (0.85, 5), 2 c_cr, S = 0.1)."""
    sel, _ = parse_query(LINK)
    got = data.compute_simulation(sel.point, sel.c_ratio, sel.limit)
    return sel, got


def test_card_data_equal_the_solver_called_directly(data, card):
    sel, got = card
    assert data.simulation(sel.point, sel.c_ratio, sel.limit) == got  # memoised
    sim, lc = simulate.records(got)
    cp = solver.critical(CASE3, 0.85, 5.0)
    c = 2.0 * cp.c_cr
    direct = solver.simulate(CASE3.law, 0.85, 5.0, c, 0.1, SIM_PERIODS * 2 * math.pi / cp.omega_cr,
                             points=SIM_POINTS)
    for name in ("time", "u", "displacement", "command", "sensed"):
        np.testing.assert_allclose(getattr(sim, name), getattr(direct, name), rtol=1e-12, atol=0, err_msg=name)
    for name in ("c", "limit", "t_end", "growth_rate", "frequency", "tip_amplitude", "amplitude_sensed",
                 "settled", "success", "omega_discrete", "message"):
        assert getattr(sim, name) == getattr(direct, name), name
    assert sim.success and sim.settled  # 2 c_cr with a limit: a limit cycle (docs/model.md section 9)
    dlc = solver.limit_cycle(CASE3, 0.85, 5.0, 0.1, c_ratio=2.0)
    assert lc == dlc
    # the simulated cycle is the harmonic balance's within the tolerance of the checks (5 %;
    # the first-harmonic describing function misses this point's tip amplitude by 20 %)
    assert sim.tip_amplitude == pytest.approx(lc.tip_amplitude, rel=0.05)


def test_below_c_cr_the_card_says_the_motion_decays(data):
    sel, _ = parse_query("?case=3&gamma=0.85&u_e=5&c_ratio=0.5&limit=0.1")
    got = data.compute_simulation(sel.point, sel.c_ratio, sel.limit)
    sim, lc = simulate.records(got)
    assert sim.success and sim.growth_rate < 0
    assert not lc.exists and "decays" in lc.message
    text = str(simulate.status_lines(got, sel))
    assert "decays" in text and "decaying" in text
    fig = simulate.time_figure(sim, lc)
    assert not any("harmonic balance" in t["name"] for t in fig["data"])  # no cycle: no line


def test_figure_draws_the_run_the_envelope_and_the_harmonic_balance(card):
    sel, got = card
    sim, lc = simulate.records(got)
    fig = simulate.time_figure(sim, lc)
    by = {t["name"].split(":")[0]: t for t in fig["data"] if t.get("showlegend", True)}
    tip = untyped(by["v(1, τ)"]["y"])
    np.testing.assert_array_equal(tip, sim.displacement[:, -1])
    np.testing.assert_array_equal(untyped(by["h(τ)"]["y"]), sim.command)
    df = next(t for t in fig["data"] if t["name"].startswith("±limit cycle (harmonic balance)"))
    assert df["y"] == [lc.tip_amplitude, lc.tip_amplitude, None, -lc.tip_amplitude, -lc.tip_amplitude]
    lim = next(t for t in fig["data"] if t["name"].startswith("±S"))
    assert lim["y"][0] == 0.1
    # the envelope: e^{sigma tau}, sigma = -Im of the least stable eigenvalue, through the start
    env = untyped(next(t for t in fig["data"] if t["name"].startswith("±A"))["y"])
    t = sim.time
    env = env[:len(t)]
    sigma = -sim.omega_discrete.imag
    ok = np.isfinite(env)
    assert ok[0] and not ok[-1]  # drawn from the start, cut once off the scale
    np.testing.assert_allclose(env[ok] / env[0], np.exp(sigma * t[ok]), rtol=1e-12)
    early = t <= 2 * math.pi / sim.omega_discrete.real
    assert np.all(np.abs(tip[early]) <= env[early] * (1 + 1e-9))  # the first period's motion under it
    assert env[0] == pytest.approx(np.abs(tip[early] * np.exp(-sigma * t[early])).max(), rel=1e-12)
    lay = fig["layout"]
    assert lay["xaxis"]["title"]["text"].startswith("τ")
    assert "tip displacement" in lay["yaxis"]["title"]["text"] and "command" in lay["yaxis2"]["title"]["text"]


def test_envelope_of_a_single_mode_is_its_amplitude():
    w = complex(3.0, -0.2)  # growing: sigma = 0.2
    t = np.linspace(0, 10, 4001)
    y = (0.7 * np.exp(1j * (w * t + 0.3))).real
    env = simulate.envelope(t, y, w)
    ok = np.isfinite(env)
    np.testing.assert_allclose(env[ok], 0.7 * np.exp(0.2 * t[ok]), rtol=1e-5)  # the grid's sampling


def test_status_of_a_failed_run_shows_its_message_never_its_numbers(card):
    sel, got = card
    sim, lc = simulate.records(got)
    from solver import codec
    failed = {**got, "simulation": codec.encode(replace(sim, success=False, message="Radau failed at tau = 3"))}
    text = str(simulate.status_lines(failed, sel))
    assert "the simulation failed: Radau failed at tau = 3" in text
    assert "σ =" not in text and "Ω =" not in text and fmt_in(sim.tip_amplitude, text) is False
    fig, *_ = simulate.result_view(failed, sel)
    assert not fig["data"] or all(len(t.get("x", [])) == 0 for t in fig["data"])  # a placeholder
    nothing = {"c_cr": None, "simulation": None, "limit_cycle": None, "message": "no critical gain at this point"}
    fig, status, shown, *_ = simulate.result_view(nothing, sel)
    assert shown is None and "no critical gain" in str(status)


def fmt_in(v, text) -> bool:
    return f"{v:.4g}" in text


def test_linear_law_status_and_no_limit_cycle(data):
    sel, _ = parse_query("?case=3&gamma=0.85&u_e=5&c_ratio=1.5")
    got = data.compute_simulation(sel.point, sel.c_ratio, sel.limit)
    sim, lc = simulate.records(got)
    assert lc is None and sim.limit == math.inf  # the linear law (the codec's null read back as inf)
    w = sim.omega_discrete
    # the linear law's fitted growth rate and frequency are the eigenvalue's (the check)
    assert sim.growth_rate == pytest.approx(-w.imag, rel=1e-3) and sim.frequency == pytest.approx(w.real, rel=1e-3)
    assert "the linear law" in str(simulate.status_lines(got, sel))


# --- the limit field: S, or SI with the units card open ---------------------------------------

BEAM = [v for _, _, v in BEAM_FIELDS]  #: the units card's default beam


def test_limit_field_in_si_uses_the_solvers_conversion():
    from app.design import at_beta
    sel = parse_query(LINK)[0]
    s, why = simulate.limit_of("0.05", True, sel, BEAM)
    dim, _ = at_beta(BEAM, sel.beta)
    assert why == "" and s == dim.torque_limit(0.05)
    angle = replace(sel, actuation="angle")
    s, why = simulate.limit_of("10", True, angle, BEAM)
    assert s == dim.angle_limit(math.radians(10))
    assert simulate.limit_of("0.05", False, sel, BEAM) == (0.05, "")
    assert simulate.limit_of("none", True, sel, BEAM) == (None, "")
    s, why = simulate.limit_of("-1", True, sel, BEAM)
    assert s is None and "torque limit (N m) must be a number > 0" in why
    s, why = simulate.limit_of("x", False, sel, BEAM)
    assert s is None and "must be a number > 0 or none" in why
    shown = simulate.limit_shown(replace(sel, limit=dim.torque_limit(0.05)), True, BEAM)
    assert float(shown) == pytest.approx(0.05, rel=1e-9)


def test_run_puts_c_ratio_and_limit_in_the_selection():
    cur = parse_query("?case=3&gamma=0.85&u_e=5")[0]
    out = simulate.run_view(1, 2.0, "0.1", 0, BEAM, cur.to_dict(), None)
    sel = from_store(out[0])
    assert (sel.c_ratio, sel.limit) == (2.0, 0.1)
    assert out[1]["query"] == LINK  # the view carries the page's new address
    assert out[5]["c_ratio"] == 2.0 and out[5]["limit"] == 0.1 and "t" in out[5]
    bad = simulate.run_view(1, 2.0, "-1", 1, BEAM, cur.to_dict(), None)
    assert bad[0] is no_update and bad[5] is no_update and "must be a number > 0" in str(bad[6])


# --- the card's callbacks: the memoised result at once, else a background run -----------------

class FakeBeams:
    def __init__(self):
        self.calls = []

    def show(self, session, wave, compare=None):
        self.calls.append((session, wave, compare))


def test_card_view_files_a_run_and_shows_a_memoised_result(data, card):
    sel, got = card
    ctx = Context(data, FakeBeams())
    fig, status, shown, top, marks, value, request = simulate.card_view(ctx, sel.to_dict(), None, None)
    assert request is no_update and shown["n"] == len(got["simulation"]["time"]) == top + 1 == value + 1
    other = replace(sel, c_ratio=2.5)
    *_, request = simulate.card_view(ctx, other.to_dict(), None, None)
    assert request["c_ratio"] == 2.5 and request["limit"] == 0.1
    with pytest.raises(PreventUpdate):
        simulate.card_view(ctx, DEFAULT.to_dict(), None, None)  # idle already


def test_frame_view_shows_the_simulated_shape_in_3d(data, card):
    sel, got = card
    ctx = Context(data, FakeBeams())
    shown = simulate.result_view(got, sel)[2]
    session = "0" * 32
    patch, text = simulate.frame_view(ctx, 10, shown, sel.to_dict(), session)
    (s, shape, cmp), = ctx.beams.calls
    sim, _ = simulate.records(got)
    assert s == session and isinstance(shape, Shape) and cmp is None
    np.testing.assert_array_equal(shape.v, sim.displacement[10])
    assert shape.peak == np.abs(sim.displacement).max()
    assert f"τ = {sim.time[10]:.4g}" in text and f"{sim.time[10]:.4g}" in shape.label
    # drawn still at the display amplitude (the run's largest |v| at it), through the bus' JSON
    back = wave_from_json(wave_to_json(shape))
    np.testing.assert_allclose(deflection(back, 1.0, 0.15, shape.u), 0.15 * shape.v / shape.peak)
