"""solver.codec: every record written and read back (JSON payload, JSON envelope, npz), field by
field; versions and records checked on reading; the one loci schema of the CLI, the app and the caches."""
import dataclasses
import io
import json

import numpy as np
import pytest

import solver
from solver import codec
from solver._continuation import Segment
from solver._engine import neutral_near
from solver._spectrum import c0_loci, c0_spectrum


def same(a, b, path="") -> None:
    """a and b equal in every field (arrays: same dtype kind, shape and values, NaN = NaN)."""
    assert type(a) is type(b), (path, type(a), type(b))
    if dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            same(getattr(a, f.name), getattr(b, f.name), f"{path}.{f.name}")
    elif isinstance(a, np.ndarray):
        assert a.dtype.kind == b.dtype.kind and a.shape == b.shape, (path, a.dtype, b.dtype, a.shape, b.shape)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), path
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), path
        for n, (x, y) in enumerate(zip(a, b)):
            same(x, y, f"{path}[{n}]")
    elif isinstance(a, float) and np.isnan(a):
        assert np.isnan(b), path
    else:
        assert a == b, (path, a, b)


def round_trips(obj, npz=True):
    """obj through the payload (as JSON text), the envelope and npz: equal every time."""
    name = type(obj).__name__
    payload = json.loads(json.dumps(codec.encode(obj), allow_nan=False))  # strict JSON: no NaN
    same(obj, codec.decode(name, payload), name)
    same(obj, codec.loads(codec.dumps(obj), name), name)
    if npz:
        data = codec.to_npz(obj)
        with np.load(io.BytesIO(data), allow_pickle=False) as z:  # readable without pickle
            assert "meta" in z.files
        same(obj, codec.from_npz(data, name), name)
    return payload


@pytest.fixture(scope="module")
def point():
    return solver.waveform(solver.CASES[3], 0.85, 5.0)


def test_every_record_is_in_the_codec():
    assert set(codec.RECORDS) >= {"CriticalPoint", "Crossing", "SpectrumEntry", "Label", "Segment", "Locus",
                                  "SweepResult", "Waveform", "Eigenvalues", "FlowLimit", "TruncationCheck",
                                  "Candidate", "Design", "Dimensional", "Mechanism", "Law", "Simulation",
                                  "LimitCycle"}


def test_critical_point_waveform_and_truncation(point):
    cp, wf = point
    d = round_trips(cp)
    assert d == {f.name: getattr(cp, f.name) for f in dataclasses.fields(cp)}  # plain values, same names
    round_trips(wf)
    key = "angle/curvature/+"
    r = solver.load_shipped_atlas([key])[key]
    i, j = np.argwhere(r.kind == "none")[0]
    none = solver.critical(solver.Mechanism.parse(key), float(r.gamma[i]), float(r.u_e[j]))
    assert none.kind == "none" and none.c_cr is None and none.band is None and none.mode is None
    assert codec.encode(none)["c_cr"] is None
    round_trips(none)
    round_trips(solver.truncation_check(solver.CASES[3], 0.85, 5.0))
    round_trips(solver.TruncationCheck(cp, None, None, None))
    assert round_trips(wf)["omega"] == [wf.omega.real, wf.omega.imag]


def test_spectra_labels_segments_and_flow_limit():
    spec = c0_spectrum("pinned", 5.0)
    assert spec and all(isinstance(s.label, solver.Label) for s in spec)
    for s in spec:
        round_trips(s)
        round_trips(s.label)
    for lab in (solver.Label.of(3), solver.Label.of(0, 1), solver.Label(frozenset({2}), True), solver.Label()):
        round_trips(lab)
        assert solver.Label.parse(str(lab)) == lab
    assert str(solver.Label(frozenset({9, 10}), True)) == "9-10-?"
    for bad in ("x", "1--2", "?-?", "-1", "1-x"):
        with pytest.raises(ValueError, match="branch label"):
            solver.Label.parse(bad)
    segs, crossings = c0_loci("cantilever")
    for s in segs[:5]:
        assert isinstance(s, Segment)
        round_trips(s)
    for x in crossings[:5]:
        assert x.parameter == "u_e"
        round_trips(x)
    round_trips(solver.flow_limit("cantilever"))
    round_trips(solver.eigenvalues(solver.Law("moment", "slope"), 0.85, 5.0, 2.0, count=4))
    round_trips(solver.dimensional(length=0.2, width=0.02, thickness=1e-3, youngs_modulus=2e6,
                                   beam_density=1100, fluid_density=1000, flow_speed=0.1))
    round_trips(solver.CASES[3])
    round_trips(solver.CASES[3].law)


def test_loci_one_schema(point):
    """The loci schema is the CLI's `loci --json` (README keys), read back to the same records."""
    from solver.__main__ import main
    loci, crossings = solver.gain_loci(solver.CASES[2], 0.2, 8.87)
    for x in [*loci, *crossings]:
        round_trips(x)
    d = codec.encode_loci(loci, crossings)
    assert set(d) == {"parameter", "loci", "crossings"} and d["parameter"] == "c"
    assert set(d["loci"][0]) == {"mode", "c", "omega", "on_axis", "end", "message"}
    assert set(d["crossings"][0]) == {"c", "omega", "mode", "destabilising"}
    p, loci2, crossings2 = codec.decode_loci(json.loads(json.dumps(d)))
    assert p == "c"
    same(list(loci), loci2)
    same(list(crossings), crossings2)
    buf = io.StringIO()
    import contextlib
    with contextlib.redirect_stdout(buf):
        assert main(["loci", "--over", "c", "--case", "2", "--gamma", "0.2", "--ue", "8.87", "--json"]) == 0
    printed = json.loads(buf.getvalue())  # the CLI prints the codec's schema, and the end body beside it
    assert (printed.pop("mu"), printed.pop("j"), printed.pop("phi")) == (0.0, 0.0, 0.0)
    assert printed == json.loads(json.dumps(d))
    loci_u, crossings_u = solver.flow_loci("pinned", 15.0)
    du = codec.encode_loci(loci_u, crossings_u)
    assert du["parameter"] == "u_e" and set(du["crossings"][0]) == {"u_e", "omega", "mode", "destabilising"}
    same(list(crossings_u), codec.decode_loci(du)[2])
    with pytest.raises(ValueError, match="over c"):
        codec.encode_loci(loci, crossings_u, "c")


def test_the_app_memo_holds_the_loci_schema(tmp_path):
    from app.data import Data
    from app.query import Point
    data = Data(tmp_path / "no-atlas", tmp_path / "cache")
    out = data.compute_point(Point(solver.CASES[3], 0.85, 5.0, solver.BETA_REF))
    p, loci, crossings = codec.decode_loci(out)  # the same schema, and the same records as the API
    ref = solver.gain_loci(solver.CASES[3], 0.85, 5.0)
    assert p == "c"
    same(list(ref[0]), loci)
    same(list(ref[1]), crossings)
    cp, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    assert {k: out["critical"][k] for k in codec.encode(cp)} == codec.encode(cp)
    assert out["critical"]["eta"] == wf.eta and out["critical"]["source"] == "solver"
    flow = data.compute_flow(solver.BETA_REF)
    same(list(solver.flow_loci("cantilever", solver.u_e_domain("angle")[1] + 1.0)[1]),
         codec.decode_loci(flow["cantilever"])[2])


def test_sweep_results():
    m = solver.CASES[4]
    r = solver.sweep([m], [0.4, 0.8], [2.0, 6.0], truncation=True)[m.key]
    d = json.loads(json.dumps(codec.encode(r), allow_nan=False))
    same(r, codec.decode("SweepResult", d))
    same(r, codec.loads(codec.dumps(r)))
    back = codec.from_npz(codec.to_npz(r))  # the atlas' layout: metrics as float32
    for f in ("c_cr", "omega_cr", "kind", "mode", "band", "positive_thrust", "truncation_sensitive"):
        same(getattr(r, f), getattr(back, f), f)
    np.testing.assert_allclose(back.eta, r.eta, rtol=1e-6, equal_nan=True)
    key = "angle/curvature/+"
    a = solver.load_shipped_atlas([key])[key]
    a = dataclasses.replace(a, **{f: getattr(a, f)[:5, :7] for f in codec.SWEEP_FIELDS}, gamma=a.gamma[:5],
                            u_e=a.u_e[:7])
    round_trips(a)  # float32-valued metrics: exact through npz too
    old = dataclasses.replace(a, thrust_te=None, power_te=None, eta_te=None, truncation_sensitive=None)
    round_trips(old)  # fields not computed stay None
    assert codec.encode(old)["eta_te"] is None


def test_design_records():
    d = solver.design(5.0, mechanisms=[solver.CASES[3], solver.CASES[5]], top=2)
    assert d.candidates
    round_trips(d)
    for c in d.candidates:
        round_trips(c)


def test_simulations_and_limit_cycles():
    """A saturated simulation (arrays in 1-D and 2-D, a complex eigenvalue) and limit cycles with
    and without one: every field back, the payload what `simulate --json` / `limit-cycle --json`
    print from."""
    sim = solver.simulate(solver.Law("moment", "slope"), 0.85, 5.0, c=4.565, limit=1.0, t_end=20, points=11)
    assert sim.displacement.ndim == 2 and isinstance(sim.omega_discrete, complex)
    d = round_trips(sim)
    assert d["omega_discrete"] == [sim.omega_discrete.real, sim.omega_discrete.imag]
    assert d["displacement"][3] == sim.displacement[3].tolist()
    linear = solver.simulate(solver.Law("moment", "slope"), 0.85, 5.0, c=2.0, t_end=5, points=5)
    assert round_trips(linear)["limit"] is None  # JSON has no infinity: null, decoded back as math.inf
    lc = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=2.0)
    assert lc.exists and round_trips(lc)["amplitude_sensed"] == lc.amplitude_sensed
    none = solver.limit_cycle(solver.CASES[3], 0.85, 5.0, limit=1.0, c_ratio=0.5)
    assert not none.exists and round_trips(none)["tip_amplitude"] is None


def test_versions_and_records_are_checked(point):
    cp, _ = point
    env = json.loads(codec.dumps(cp))
    assert env["format"] == codec.FORMAT and env["version"] == codec.VERSION and env["record"] == "CriticalPoint"
    with pytest.raises(codec.CodecError, match="version 99"):
        codec.loads(json.dumps({**env, "version": 99}))
    with pytest.raises(codec.CodecError, match="not a beam-flutter record"):
        codec.loads(json.dumps({**env, "format": "other"}))
    with pytest.raises(codec.CodecError, match="a Waveform was expected"):
        codec.loads(codec.dumps(cp), "Waveform")
    with pytest.raises(codec.CodecError, match="unknown record 'Nope'"):
        codec.loads(json.dumps({**env, "record": "Nope"}))
    with pytest.raises(codec.CodecError, match="lacks c_cr"):
        codec.decode("CriticalPoint", {k: v for k, v in env["data"].items() if k != "c_cr"})
    with pytest.raises(codec.CodecError, match="not JSON"):
        codec.loads("{")
    meta = json.dumps({**env, "version": 7})
    buf = io.BytesIO()
    np.savez(buf, meta=np.array(meta))
    with pytest.raises(codec.CodecError, match="version 7"):
        codec.from_npz(buf.getvalue())
    buf = io.BytesIO()
    np.save(buf, np.array([{"a": 1}], dtype=object), allow_pickle=True)  # a pickle is never loaded
    with pytest.raises(codec.CodecError):
        codec.from_npz(buf.getvalue())
    with pytest.raises(TypeError, match="the codec writes"):
        codec.encode(object())


def test_neutral_near_is_the_engines_critical_point():
    """The design search's neutral point near a start (the engine's polish) gives the numbers of
    critical() from a start 1 % away (an independent path: the full scan and follow-back)."""
    atlas = solver.load_shipped_atlas([solver.CASES[n].key for n in (2, 5)])
    points = [(solver.CASES[3], 0.85, 5.0), (solver.CASES[6], 0.9, 3.4)]
    for r in atlas.values():  # a flutter cell in the middle of the grid of two more mechanisms
        cells = np.argwhere(r.kind == "flutter")
        i, j = cells[len(cells) // 2]
        points.append((r.mechanism, float(r.gamma[i]), float(r.u_e[j])))
    for m, g, u in points:
        cp = solver.critical(m, g, u)
        assert cp.kind == "flutter", cp
        got = neutral_near(m.law, g, u, cp.beta, 1.01 * cp.omega_cr)
        assert got is not None
        assert got[0] == pytest.approx(cp.omega_cr, rel=1e-11)
        assert got[1] == pytest.approx(cp.c_cr, rel=1e-9)
    cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    assert neutral_near(solver.CASES[3].law, 0.85, 5.0, cp.beta, 1.5 * cp.omega_cr, reach=1e-3) is None
