"""One codec for every result record: JSON-able dicts and npz bytes, versioned, never pickle.

    from solver import codec
    d = codec.encode(cp)                  # the record's fields as a JSON-able dict (a payload)
    cp == codec.decode("CriticalPoint", d)
    text = codec.dumps(cp)                # JSON text: {"format", "version", "record", "data"}
    cp == codec.loads(text)               # CodecError for another format, version or record
    cp == codec.from_npz(codec.to_npz(cp))

A payload holds one key per field, named as the field (as the command line's --json
prints it): numbers as numbers, NaN and undefined values as null, complex numbers as
[re, im], arrays as (nested) lists, a mechanism as 'actuation/sensing/sign', a branch
Label as its mode text ('3', '0-1', '3-?').  Three records are written in the shape the
command line documents (README, Command line):

- Locus: {"mode", <parameter>: values, "omega", "on_axis", "end", "message"}, the values
  under the name of the parameter ('c' or 'u_e');
- Crossing: {<parameter>: value, "omega", "mode", "destabilising"};
- SweepResult: the sweep file's fields (README, Critical surfaces): `band` and
  `positive_thrust` null where a point is not flutter, `mode` null where there is none,
  a field that was not computed one null; with mechanism, gamma, u_e, beta, branches and
  fallbacks.

`encode_loci` / `decode_loci` write and read the one loci schema (the command line's
`loci --json`, the dashboard and its caches): {"parameter", "loci", "crossings"}.

npz: arrays stored as arrays (a SweepResult in the atlas' layout, see solver._io), the
rest as the envelope's JSON in the entry `meta`.  VERSION is the codec's format version,
written into every envelope and npz; reading another version raises CodecError naming it.
"""
from __future__ import annotations

import dataclasses
import io
import json
import math
from functools import lru_cache

import numpy as np

__all__ = ["FORMAT", "VERSION", "CodecError", "RECORDS", "encode", "decode", "dumps", "loads",
           "to_npz", "from_npz", "encode_loci", "decode_loci", "number", "SWEEP_FIELDS", "METRICS", "KINDS"]

FORMAT = "beam-flutter"  #: the envelope's format name
VERSION = 1  #: the codec's format version (bump when a payload's meaning changes)
READS = (1,)  #: versions this codec reads

#: kind codes of a sweep's points (npz `kind`, the atlas manifest's `kinds`)
KINDS = ("none", "flutter", "divergence", "unstable_without_feedback", "failed")
#: fields of a sweep computed only on request (None when not computed)
OPTIONAL = ("thrust_te", "power_te", "eta_te", "truncation_sensitive")
#: the onset-waveform metrics of a sweep's point (NaN / false where undefined)
METRICS = ("eta", "k_bar", "psf", "wave_speed", "eta_star", "positive_thrust")
#: the per-point fields of a sweep as the sweep files write them (in this order after
#: actuation, sensing, sign, gamma, u_e in CSV)
SWEEP_FIELDS = ("c_cr", "omega_cr", "kind", "band", "mode") + METRICS + OPTIONAL
_FLOAT32 = METRICS[:-1]  #: sweep metrics stored as float32


class CodecError(ValueError):
    """A payload, envelope or npz of another format, version or record, or malformed."""


# --- field kinds ------------------------------------------------------------------
# f float (NaN and None as null), i int, b bool, s str, z complex ([re, im]), L Label,
# m Mechanism; F/Z/B/I/S arrays of float/complex/bool/int/str; a record name: that record;
# (Name): a tuple of that record.  A trailing '?' allows None.

def number(x) -> float | None:
    """x as a JSON number: float, or None for None, NaN and infinities."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _z(w):
    w = complex(w)
    return [number(w.real), number(w.imag)]


def _unz(v):
    re, im = v
    return complex(np.nan if re is None else float(re), np.nan if im is None else float(im))


def _enc(kind: str, v):
    if v is None:
        return None
    k = kind.rstrip("?")
    if k == "f":
        return number(v)
    if k == "i":
        return int(v)
    if k == "b":
        return bool(v)
    if k == "s":
        return str(v)
    if k == "z":
        return _z(v)
    if k == "L":
        return str(v)
    if k == "m":
        return v.key
    if k == "F":
        a = np.asarray(v, dtype=float)
        return [_enc("F", row) for row in a] if a.ndim > 1 else [number(x) for x in a.tolist()]
    if k == "Z":
        a = np.asarray(v, dtype=complex)
        return [_enc("Z", row) for row in a] if a.ndim > 1 else [_z(w) for w in a.tolist()]
    if k in ("B", "I", "S"):
        return np.asarray(v).astype({"B": bool, "I": int, "S": str}[k]).tolist()
    if k.startswith("("):
        return [encode(x) for x in v]
    return encode(v)


def _dec(kind: str, v):
    if v is None:
        if kind.endswith("?") or kind.rstrip("?") in "fisbz":
            return None
        raise CodecError(f"a value of kind {kind!r} is null")
    k = kind.rstrip("?")
    if k == "f":
        return float(v)
    if k == "i":
        if isinstance(v, bool) or not isinstance(v, int):
            raise CodecError(f"an int was expected, got {v!r}")
        return v
    if k == "b":
        if not isinstance(v, bool):
            raise CodecError(f"true or false was expected, got {v!r}")
        return v
    if k == "s":
        return str(v)
    if k == "z":
        return _unz(v)
    if k == "L":
        from ._records import Label
        return Label.parse(v)
    if k == "m":
        from ._laws import Mechanism
        return Mechanism.parse(str(v))
    if k == "F":
        return np.array(v, dtype=object).astype(float) if np.size(v) else np.array(v, dtype=float)
    if k == "Z":
        if not len(v):
            return np.zeros(0, complex)
        a = np.array(v, dtype=object).astype(float)
        if a.shape[-1] != 2:
            raise CodecError("complex values are written as [re, im]")
        return a[..., 0] + 1j * a[..., 1]
    if k == "B":
        return np.array(v, dtype=bool)
    if k == "I":
        return np.array(v, dtype=int)
    if k == "S":
        return np.array(v, dtype=str)
    if k.startswith("("):
        return tuple(decode(k[1:-1], x) for x in v)
    return decode(k, v)


@lru_cache(maxsize=1)
def _schemas() -> dict:
    """{record name: (class, {field: kind})} (imported here: the records import the codec's users)."""
    from ._continuation import Segment
    from ._critical import CriticalPoint, Locus
    from ._design import Candidate, Design
    from ._dimensional import Dimensional
    from ._laws import Law, Mechanism
    from ._records import Crossing, Label, SpectrumEntry
    from ._spectrum import Eigenvalues, FlowLimit
    from ._sweep import SweepResult
    from ._truncation import TruncationCheck
    from ._waveform import Waveform
    floats = lambda *names: {n: "f" for n in names}
    kinds = {
        Label: {"branches": "I", "untracked": "b"},
        Law: {"actuation": "s", "sensing": "s"},
        Mechanism: {"actuation": "s", "sensing": "s", "sign": "s"},
        CriticalPoint: {"actuation": "s", "sensing": "s", "sign": "s", **floats("gamma", "u_e", "beta"),
                        "c_cr": "f?", "omega_cr": "f?", "kind": "s", "band": "i?", "mode": "s?",
                        "branches": "i", "method": "s", "success": "b", "message": "s"},
        Crossing: {"value": "f", "omega": "z", "label": "L", "sense": "i", "parameter": "s"},
        SpectrumEntry: {"omega": "z", "label": "L", "converged": "b"},
        Segment: {"label": "L", "p": "F", "omega": "Z", "on_axis": "b", "end": "s", "message": "s"},
        Locus: {"mode": "s", "parameter": "s", "values": "F", "omega": "Z", "on_axis": "b", "end": "s",
                "message": "s"},
        Waveform: {"omega": "z", **floats("c", "u_e", "beta"), **{n: "Z" for n in ("f", "df", "d2f")},
                   **{n: "F" for n in ("u", "phase", "dphase")}, **floats("k_bar", "psf"),
                   "wave_speed": "f?", **floats("thrust", "power"), "eta": "f?", "eta_star": "f?",
                   "positive_thrust": "b", **floats("thrust_te", "power_te"), "eta_te": "f?",
                   "residual": "f"},
        Eigenvalues: {"omega": "Z", "collocation": "Z", "max_rel_change": "f", "success": "b", "message": "s"},
        FlowLimit: {"bc": "s", **floats("beta", "u_e_cr", "omega_cr"), "mode": "s"},
        TruncationCheck: {"critical": "CriticalPoint", "critical_k2": "CriticalPoint?", "branches_k2": "i?",
                          "truncation_sensitive": "b?"},
        Candidate: {"actuation": "s", "sensing": "s", "sign": "s", **floats("gamma", "c_cr", "omega_cr"),
                    "band": "i", "mode": "s", "eta": "f?", "eta_te": "f?", "eta_star": "f?",
                    **floats("psf", "k_bar"), "wave_speed": "f?", "objective_value": "f", "grid": "s",
                    "refined": "b"},
        Design: {**floats("u_e", "beta"), "objective": "s", "candidates": "(Candidate)",
                 "pareto": "(Candidate)", "message": "s"},
        Dimensional: floats("length", "EI", "m_b", "m_e", "beta", "u_e", "time_scale"),
        SweepResult: {"mechanism": "m", "gamma": "F", "u_e": "F", "beta": "f", "branches": "i",
                      "c_cr": "F", "omega_cr": "F", "kind": "S", "band": "I", "mode": "S",
                      **{n: "F" for n in _FLOAT32}, "positive_thrust": "B", "fallbacks": "i",
                      "thrust_te": "F?", "power_te": "F?", "eta_te": "F?", "truncation_sensitive": "B?"},
    }
    for cls, fields in kinds.items():  # the table must name every field of every record
        assert set(fields) == {f.name for f in dataclasses.fields(cls)}, cls
    return {cls.__name__: (cls, fields) for cls, fields in kinds.items()}


def __getattr__(name):
    if name == "RECORDS":  # the names of the records the codec writes
        return tuple(_schemas())
    raise AttributeError(name)


def _schema(name: str):
    try:
        return _schemas()[name]
    except (KeyError, TypeError):
        raise CodecError(f"unknown record {name!r} (known: {', '.join(_schemas())})") from None


def _name(obj) -> str:
    name = type(obj).__name__
    if name not in _schemas() or not isinstance(obj, _schemas()[name][0]):
        raise TypeError(f"the codec writes {', '.join(_schemas())}, not {name}")
    return name


# --- payloads -------------------------------------------------------------------------

def encode(obj) -> dict:
    """The record's payload: a JSON-able dict with one key per field (see the module doc)."""
    name = _name(obj)
    if name in _CUSTOM:
        return _CUSTOM[name][0](obj)
    cls, fields = _schema(name)
    return {f: _enc(k, getattr(obj, f)) for f, k in fields.items()}


def decode(record, payload: dict):
    """The record (a class or its name) from its payload; CodecError if it does not fit."""
    name = record if isinstance(record, str) else getattr(record, "__name__", record)
    cls, fields = _schema(name)
    if not isinstance(payload, dict):
        raise CodecError(f"a {name} payload must be an object, got {type(payload).__name__}")
    try:
        if name in _CUSTOM:
            return _CUSTOM[name][1](payload)
        missing = set(fields) - set(payload)
        if missing:
            raise CodecError(f"a {name} payload lacks {', '.join(sorted(missing))}")
        return cls(**{f: _dec(k, payload[f]) for f, k in fields.items()})
    except CodecError:
        raise
    except (KeyError, TypeError, ValueError, IndexError, AttributeError) as exc:
        raise CodecError(f"a {name} payload is malformed ({type(exc).__name__}: {exc})") from None


def _parameter_of(payload: dict, parameters=("c", "u_e")) -> str:
    got = [p for p in parameters if p in payload]
    if len(got) != 1:
        raise CodecError(f"a locus or crossing names its parameter by one of the keys {parameters}")
    return got[0]


def _encode_locus(lo) -> dict:
    return {"mode": lo.mode, lo.parameter: _enc("F", lo.values), "omega": _enc("Z", lo.omega),
            "on_axis": bool(lo.on_axis), "end": lo.end, "message": lo.message}


def _decode_locus(d: dict):
    from ._critical import Locus
    p = _parameter_of(d)
    return Locus(str(d["mode"]), p, _dec("F", d[p]), _dec("Z", d["omega"]), _dec("b", d["on_axis"]),
                 str(d["end"]), str(d["message"]))


def _encode_crossing(x) -> dict:
    return {x.parameter: number(x.value), "omega": _z(x.omega), "mode": x.mode,
            "destabilising": bool(x.destabilising)}


def _decode_crossing(d: dict):
    from ._records import Crossing
    p = _parameter_of(d)
    return Crossing(float(d[p]), _unz(d["omega"]), str(d["mode"]), -1 if _dec("b", d["destabilising"]) else 1, p)


def _cells(r, name: str):
    """Field `name` of a SweepResult as nested lists [i][j] of plain values, None where
    undefined: NaN, `band` and `positive_thrust` where the point is not flutter, an empty
    `mode`; None for a field not computed (OPTIONAL)."""
    if getattr(r, name) is None:
        return None
    a = np.asarray(getattr(r, name))
    undefined = {"band": r.kind != "flutter", "positive_thrust": r.kind != "flutter",
                 "mode": a == ""}.get(name)
    if undefined is None:
        undefined = ~np.isfinite(a) if a.dtype.kind == "f" else np.zeros(a.shape, bool)
    out = np.array(a.tolist(), dtype=object)
    out[undefined] = None
    return out.tolist()


def _encode_sweep(r) -> dict:
    return {"mechanism": r.mechanism.key, "gamma": r.gamma.tolist(), "u_e": r.u_e.tolist(),
            "beta": float(r.beta), "branches": int(r.branches), "fallbacks": int(r.fallbacks),
            **{f: _cells(r, f) for f in SWEEP_FIELDS}}


def _decode_sweep(d: dict):
    from ._laws import Mechanism
    from ._sweep import SweepResult

    def cells(name, dtype, fill):
        v = d[name]
        if v is None:
            if name in OPTIONAL:
                return None
            raise CodecError(f"the sweep field {name} is null")
        a = np.array(v, dtype=object)
        a[np.equal(a, None)] = fill
        return a.astype(dtype)

    types = {"kind": ("<U26", ""), "mode": ("<U16", ""), "band": (int, 0), "positive_thrust": (bool, False),
             "truncation_sensitive": (bool, False)}
    f = {n: cells(n, *types.get(n, (float, np.nan))) for n in SWEEP_FIELDS}
    return SweepResult(Mechanism.parse(str(d["mechanism"])), np.array(d["gamma"], float),
                       np.array(d["u_e"], float), float(d["beta"]), _dec("i", d["branches"]),
                       fallbacks=_dec("i", d["fallbacks"]), **f)


def _encode_label(lab) -> dict:
    return {"branches": sorted(lab.branches), "untracked": lab.untracked}


def _decode_label(d: dict):
    from ._records import Label
    return Label(frozenset(_dec("i", k) for k in d["branches"]), _dec("b", d["untracked"]))


#: records whose payload is not one value per field (the shapes the command line documents)
_CUSTOM = {"Locus": (_encode_locus, _decode_locus), "Crossing": (_encode_crossing, _decode_crossing),
           "SweepResult": (_encode_sweep, _decode_sweep), "Label": (_encode_label, _decode_label)}


def encode_loci(loci, crossings, parameter: str | None = None) -> dict:
    """The loci schema: {"parameter": 'c' or 'u_e', "loci": [Locus payloads], "crossings":
    [Crossing payloads]} (parameter from the loci when not given)."""
    parameter = parameter or (loci[0].parameter if loci else crossings[0].parameter if crossings else None)
    if parameter not in ("c", "u_e"):
        raise ValueError(f"parameter must be 'c' or 'u_e', got {parameter!r}")
    if any(x.parameter != parameter for x in [*loci, *crossings]):
        raise ValueError(f"every locus and crossing must be over {parameter}")
    return {"parameter": parameter, "loci": [encode(lo) for lo in loci],
            "crossings": [encode(x) for x in crossings]}


def decode_loci(d: dict):
    """(parameter, loci, crossings) of a loci schema dict; CodecError if it does not fit."""
    if not isinstance(d, dict) or d.get("parameter") not in ("c", "u_e") or \
            not isinstance(d.get("loci"), list) or not isinstance(d.get("crossings"), list):
        raise CodecError("a loci object has parameter ('c' or 'u_e'), loci and crossings")
    p = d["parameter"]
    loci = [decode("Locus", lo) for lo in d["loci"]]
    crossings = [decode("Crossing", x) for x in d["crossings"]]
    if any(x.parameter != p for x in [*loci, *crossings]):
        raise CodecError(f"a locus or crossing of a loci object over {p} is over another parameter")
    return p, loci, crossings


# --- envelopes: JSON text and npz --------------------------------------------------------

def _envelope(obj, data) -> dict:
    return {"format": FORMAT, "version": VERSION, "record": _name(obj), "data": data}


def _opened(env, record) -> str:
    """The record name of a checked envelope."""
    if not isinstance(env, dict) or env.get("format") != FORMAT:
        got = env.get("format") if isinstance(env, dict) else type(env).__name__
        raise CodecError(f"not a {FORMAT} record (format {got!r})")
    if env.get("version") not in READS:
        raise CodecError(f"{FORMAT} codec version {env.get('version')!r} cannot be read here "
                         f"(this version reads {', '.join(map(str, READS))})")
    name = env.get("record")
    want = record if record is None or isinstance(record, str) else record.__name__
    if want is not None and name != want:
        raise CodecError(f"a {want} was expected, got a {name!r}")
    _schema(name)
    return name


def dumps(obj) -> str:
    """JSON text of the record in its envelope {"format", "version", "record", "data"}."""
    return json.dumps(_envelope(obj, encode(obj)), allow_nan=False)


def loads(text, record=None):
    """The record of dumps() text; CodecError for another format, version or record (if given)."""
    try:
        env = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise CodecError(f"not JSON ({exc})") from None
    name = _opened(env, record)
    return decode(name, env.get("data"))


_ARRAYS = {"F": float, "Z": complex, "B": bool, "I": int, "S": str}


def to_npz(obj) -> bytes:
    """npz bytes of the record: its arrays as arrays, the rest as JSON in `meta` (a record of
    custom payload, e.g. a Locus, all as JSON; a SweepResult in the atlas' layout)."""
    name = _name(obj)
    if name == "SweepResult":
        arrays, meta = _sweep_arrays(obj), {"mechanism": obj.mechanism.key, "beta": obj.beta,
                                            "branches": obj.branches, "fallbacks": obj.fallbacks}
    elif name in _CUSTOM:
        arrays, meta = {}, encode(obj)
    else:
        _, fields = _schema(name)
        array = lambda f: fields[f].rstrip("?") in _ARRAYS and getattr(obj, f) is not None
        payload = encode(obj)
        arrays = {f: np.asarray(getattr(obj, f), dtype=_ARRAYS[fields[f].rstrip("?")])
                  for f in fields if array(f)}
        arrays = {f: (a.astype("<U") if a.dtype.kind == "U" else a) for f, a in arrays.items()}
        meta = {f: v for f, v in payload.items() if f not in arrays}
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays, meta=np.array(json.dumps(_envelope(obj, meta))))
    return buf.getvalue()


def from_npz(data: bytes, record=None):
    """The record of to_npz() bytes; CodecError for another format, version or record."""
    try:
        z = np.load(io.BytesIO(data), allow_pickle=False)
    except Exception as exc:  # noqa: BLE001 - not an npz at all
        raise CodecError(f"not npz data ({type(exc).__name__})") from None
    with z:
        try:
            env = json.loads(str(z["meta"]))
        except (KeyError, ValueError) as exc:
            raise CodecError(f"the npz has no readable meta ({type(exc).__name__})") from None
        if isinstance(env, dict) and "format" not in env and "mechanism" in env:
            env = {"format": FORMAT, "version": 1, "record": "SweepResult", "data": env}  # atlas files
        name = _opened(env, record)
        meta = env.get("data")
        if name == "SweepResult":
            return _sweep_from_arrays(z, meta)
        if name in _CUSTOM:
            return decode(name, meta)
        cls, fields = _schema(name)
        try:
            return cls(**{f: (z[f] if f in z.files else None) if k.rstrip("?") in _ARRAYS
                          else _dec(k, meta[f]) for f, k in fields.items()})
        except CodecError:
            raise
        except (KeyError, TypeError, ValueError) as exc:
            raise CodecError(f"a {name} npz is malformed ({type(exc).__name__}: {exc})") from None


def _sweep_arrays(r) -> dict:
    """A SweepResult's arrays in the atlas' layout (solver._io): float64 gamma, u_e, c_cr,
    omega_cr; int8 kind (KINDS codes) and band; str mode; float32 metrics; bool positive_thrust."""
    code = {k: i for i, k in enumerate(KINDS)}
    out = {"gamma": r.gamma, "u_e": r.u_e, "c_cr": r.c_cr, "omega_cr": r.omega_cr,
           "kind": np.vectorize(code.__getitem__, otypes=[np.int8])(r.kind),
           "band": r.band.astype(np.int8), "mode": r.mode.astype("<U16"),
           "positive_thrust": r.positive_thrust.astype(bool)}
    for k in _FLOAT32:
        out[k] = getattr(r, k).astype(np.float32)
    for k in OPTIONAL:
        v = getattr(r, k)
        if v is not None:
            out[k] = v.astype(bool if k == "truncation_sensitive" else np.float32)
    return out


def _sweep_from_arrays(z, meta: dict):
    from ._laws import Mechanism
    from ._sweep import SweepResult
    try:
        kind = np.array(KINDS, dtype="<U26")[z["kind"].astype(int)]
        opt = {k: (z[k].astype(bool if k == "truncation_sensitive" else float) if k in z.files else None)
               for k in OPTIONAL}
        return SweepResult(Mechanism.parse(str(meta["mechanism"])), z["gamma"], z["u_e"],
                           float(meta["beta"]), int(meta["branches"]), z["c_cr"], z["omega_cr"], kind,
                           z["band"].astype(int), z["mode"], *(z[k].astype(float) for k in _FLOAT32),
                           z["positive_thrust"], int(meta["fallbacks"]), **opt)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise CodecError(f"a SweepResult npz is malformed ({type(exc).__name__}: {exc})") from None
