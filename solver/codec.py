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
command line documents (docs/cli.md):

- Locus: {"mode", <parameter>: values, "omega", "on_axis", "end", "message"}, the values
  under the name of the parameter ('c' or 'u_e');
- Crossing: {<parameter>: value, "omega", "mode", "destabilising"};
- SweepResult: the sweep file's fields (docs/surfaces.md, Output formats): `band` and
  `positive_thrust` null where a point is not flutter, `mode` null where there is none,
  a field that was not computed one null; with mechanism, gamma, u_e, beta, branches and
  fallbacks.

`encode_loci` / `decode_loci` write and read the one loci schema (the command line's
`loci --json`, the dashboard and its caches): {"parameter", "loci", "crossings"}.

npz: arrays stored as arrays (a SweepResult in the atlas' layout, see solver._io), the
rest as the envelope's JSON in the entry `meta`.  VERSION is the codec's format version,
written into every envelope and npz; reading another version raises CodecError naming it.

Each record declares its own schema, in its own module, with the `record` decorator above
its frozen dataclass (the codec is the one format layer and imports no other module of
solver, so the import graph of solver has no cycle, tests/test_layers.py):

    from . import codec

    @codec.record({"mu": "f", "j": "f", "phi": "f", "label": "L", "omega": "Z?"})
    @dataclass(frozen=True)
    class EndBody:
        ...

one kind per field (the kinds below; `**codec.each("f", "a", "b")` for several fields of one
kind); the decorator checks that the table names every field and no other.  The module is
imported by solver/__init__.py (as every public record's is), so the record is known to
`decode(name, ...)` whenever solver is.  Then its payload, JSON and npz forms follow.
"""
from __future__ import annotations

import dataclasses
import io
import json
import math

import numpy as np

__all__ = ["FORMAT", "VERSION", "CodecError", "RECORDS", "record", "each", "encode", "decode", "dumps", "loads",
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
    """A payload, envelope or npz of another format, version or record, or malformed.

    A subclass of ValueError: what a user or a file hands the codec is input.

    See Also
    --------
    loads, from_npz, decode : raise it.

    Examples
    --------
    >>> from solver import codec
    >>> try:
    ...     codec.loads('{"format": "beam-flutter", "version": 99, "record": "Label", "data": "3"}')
    ... except codec.CodecError as exc:
    ...     print(type(exc).__name__, isinstance(exc, ValueError))
    CodecError True
    """


# --- field kinds ------------------------------------------------------------------
# f float (NaN and None as null), i int, b bool, s str, z complex ([re, im]), L Label,
# x float with null for +inf (a limit not set), m Mechanism; F/Z/B/I/S arrays of float/complex/bool/int/str; a record name: that record;
# (Name): a tuple of that record.  A trailing '?' allows None.

_SCHEMAS: dict = {}  #: {record name: (class, {field: kind})}, filled by `record` as solver imports


def record(fields: dict):
    """Declare a record's schema to the codec: a class decorator, put above ``@dataclass``.

    Parameters
    ----------
    fields : dict of str to str
        ``{field: kind}`` for every field of the record, the kinds of the module docstring
        (``'f'`` float, ``'f?'`` float or None, ``'Z'`` complex array, a record's name, ...).

    Returns
    -------
    callable
        The decorator; it registers the class under its name and returns it unchanged.

    Raises
    ------
    TypeError
        If `fields` does not name exactly the fields of the class.

    Examples
    --------
    >>> import dataclasses
    >>> from solver import codec
    >>> @codec.record({"a": "f", "b": "f?"})
    ... @dataclasses.dataclass(frozen=True)
    ... class Pair:
    ...     a: float
    ...     b: float | None
    >>> codec.encode(Pair(1.0, None))
    {'a': 1.0, 'b': None}
    """
    def declare(cls):
        names = {f.name for f in dataclasses.fields(cls)}
        if set(fields) != names:
            raise TypeError(f"the codec schema of {cls.__name__} must name its fields {sorted(names)}, "
                            f"got {sorted(fields)}")
        _SCHEMAS[cls.__name__] = (cls, dict(fields))
        return cls
    return declare


def each(kind: str, *names: str) -> dict:
    """Give several fields of a schema one kind (a shorthand inside `record`'s table).

    Parameters
    ----------
    kind : str
        The codec kind of every field named (see the module docstring).
    *names : str
        The fields' names.

    Returns
    -------
    dict of str to str
        ``{name: kind}`` for each name.

    Examples
    --------
    >>> from solver import codec
    >>> codec.each("f", "mu", "j", "phi")
    {'mu': 'f', 'j': 'f', 'phi': 'f'}
    """
    return {n: kind for n in names}


def _cls(name: str):
    """The class of a declared record."""
    return _schema(name)[0]

def number(x) -> float | None:
    """Return a value as a JSON number: a float, or None for None, NaN and infinities.

    Parameters
    ----------
    x : float or None
        Any real number, or None.

    Returns
    -------
    float or None
        ``float(x)``, or None where JSON has no number for it.

    Examples
    --------
    >>> from solver import codec
    >>> codec.number(2), codec.number(float("nan")), codec.number(None)
    (2.0, None, None)
    """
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
    if k in ("f", "x"):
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
        if kind == "x":
            return math.inf
        if kind.endswith("?") or kind.rstrip("?") in "fisbz":
            return None
        raise CodecError(f"a value of kind {kind!r} is null")
    k = kind.rstrip("?")
    if k in ("f", "x"):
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
        return _cls("Label").parse(v)
    if k == "m":
        return _cls("Mechanism").parse(str(v))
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


def __getattr__(name):
    if name == "RECORDS":  # the names of the records the codec writes
        return tuple(_SCHEMAS)
    raise AttributeError(name)


def _schema(name: str):
    try:
        return _SCHEMAS[name]
    except (KeyError, TypeError):
        raise CodecError(f"unknown record {name!r} (known: {', '.join(_SCHEMAS)})") from None


def _name(obj) -> str:
    name = type(obj).__name__
    if name not in _SCHEMAS or not isinstance(obj, _SCHEMAS[name][0]):
        raise TypeError(f"the codec writes {', '.join(_SCHEMAS)}, not {name}")
    return name


# --- payloads -------------------------------------------------------------------------

def encode(obj) -> dict:
    """Return a record's payload: a JSON-able dict with one key per field.

    Numbers as numbers, NaN and undefined values as None (null), complex numbers as ``[re, im]``,
    arrays as (nested) lists, a mechanism field as ``'actuation/sensing/sign'``, a `Label` field
    as its mode text; `Locus`, `Crossing` and `SweepResult` in the shapes the command line documents
    (docs/cli.md). It is what ``--json`` prints.

    Parameters
    ----------
    obj : record
        Any result record of solver (``codec.RECORDS`` names them): CriticalPoint, Waveform,
        SweepResult, Locus, Crossing, Design, ...

    Returns
    -------
    dict
        The payload.

    See Also
    --------
    decode : the inverse.
    dumps : the payload in a versioned envelope, as JSON text.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> d = codec.encode(solver.critical(solver.CASES[3], 0.85, 5.0))
    >>> d["kind"], d["mode"], round(d["c_cr"], 4)
    ('flutter', '0', 2.2825)
    """
    name = _name(obj)
    if name in _CUSTOM:
        return _CUSTOM[name][0](obj)
    cls, fields = _schema(name)
    return {f: _enc(k, getattr(obj, f)) for f, k in fields.items()}


def decode(record, payload: dict):
    """Return the record of a payload written by `encode`.

    Parameters
    ----------
    record : str or type
        The record's class or its name, e.g. ``'CriticalPoint'``.
    payload : dict
        The payload.

    Returns
    -------
    record
        The record, equal to the one encoded.

    Raises
    ------
    CodecError
        If the payload does not fit the record (not a dict, a field missing or malformed) or the
        record is unknown.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> codec.decode("CriticalPoint", codec.encode(cp)) == cp
    True
    """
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
    p = _parameter_of(d)
    return _cls("Locus")(str(d["mode"]), p, _dec("F", d[p]), _dec("Z", d["omega"]), _dec("b", d["on_axis"]),
                 str(d["end"]), str(d["message"]))


def _encode_crossing(x) -> dict:
    return {x.parameter: number(x.value), "omega": _z(x.omega), "mode": x.mode,
            "destabilising": bool(x.destabilising)}


def _decode_crossing(d: dict):
    p = _parameter_of(d)
    return _cls("Crossing")(float(d[p]), _unz(d["omega"]), str(d["mode"]), -1 if _dec("b", d["destabilising"]) else 1, p)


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
            **{f: _cells(r, f) for f in SWEEP_FIELDS},
            **{k: float(getattr(r, k)) for k in ("mu", "j", "phi") if getattr(r, k) != 0}}  # an end body


def _decode_sweep(d: dict):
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
    return _cls("SweepResult")(_dec("m", d["mechanism"]), np.array(d["gamma"], float),
                       np.array(d["u_e"], float), float(d["beta"]), _dec("i", d["branches"]),
                       fallbacks=_dec("i", d["fallbacks"]), **f,
                       **{k: _dec("f", d[k]) for k in ("mu", "j", "phi") if k in d})


def _encode_label(lab) -> dict:
    return {"branches": sorted(lab.branches), "untracked": lab.untracked}


def _decode_label(d: dict):
    return _cls("Label")(frozenset(_dec("i", k) for k in d["branches"]), _dec("b", d["untracked"]))


#: records whose payload is not one value per field (the shapes the command line documents)
_CUSTOM = {"Locus": (_encode_locus, _decode_locus), "Crossing": (_encode_crossing, _decode_crossing),
           "SweepResult": (_encode_sweep, _decode_sweep), "Label": (_encode_label, _decode_label)}


def encode_loci(loci, crossings, parameter: str | None = None) -> dict:
    """Return the loci schema of an Argand diagram, as ``loci --json`` prints it.

    ``{"parameter": 'c' or 'u_e', "loci": [Locus payloads], "crossings": [Crossing payloads]}``;
    the schema of the command line, the dashboard and its caches.

    Parameters
    ----------
    loci : list of Locus
        As `gain_loci` or `flow_loci` return them.
    crossings : list of Crossing
        Likewise.
    parameter : {'c', 'u_e'}, optional
        Default: the loci's (or the crossings') parameter.

    Returns
    -------
    dict
        The schema.

    Raises
    ------
    ValueError
        If the parameter is neither, or the loci and crossings are of different parameters.

    See Also
    --------
    decode_loci : the inverse.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> d = codec.encode_loci(*solver.gain_loci(solver.CASES[3], 0.85, 5.0))
    >>> d["parameter"], sorted(d["crossings"][0])
    ('c', ['c', 'destabilising', 'mode', 'omega'])
    """
    parameter = parameter or (loci[0].parameter if loci else crossings[0].parameter if crossings else None)
    if parameter not in ("c", "u_e"):
        raise ValueError(f"parameter must be 'c' or 'u_e', got {parameter!r}")
    if any(x.parameter != parameter for x in [*loci, *crossings]):
        raise ValueError(f"every locus and crossing must be over {parameter}")
    return {"parameter": parameter, "loci": [encode(lo) for lo in loci],
            "crossings": [encode(x) for x in crossings]}


def decode_loci(d: dict):
    """Return (parameter, loci, crossings) of a loci schema dict.

    Parameters
    ----------
    d : dict
        As `encode_loci` writes it.

    Returns
    -------
    parameter : str
        ``'c'`` or ``'u_e'``.
    loci : list of Locus
        The loci.
    crossings : list of Crossing
        The crossings.

    Raises
    ------
    CodecError
        If the dict does not fit the schema.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> loci, crossings = solver.gain_loci(solver.CASES[3], 0.85, 5.0)
    >>> parameter, back, _ = codec.decode_loci(codec.encode_loci(loci, crossings))
    >>> parameter, len(back) == len(loci)
    ('c', True)
    """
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
    """Return a record as JSON text in its versioned envelope.

    Parameters
    ----------
    obj : record
        Any result record (see `encode`).

    Returns
    -------
    str
        ``{"format": "beam-flutter", "version": VERSION, "record": name, "data": payload}``.

    See Also
    --------
    loads : the inverse.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> codec.dumps(solver.Label.of(0, 1))
    '{"format": "beam-flutter", "version": 1, "record": "Label", "data": {"branches": [0, 1], "untracked": false}}'
    """
    return json.dumps(_envelope(obj, encode(obj)), allow_nan=False)


def loads(text, record=None):
    """Return the record of `dumps` text.

    Parameters
    ----------
    text : str
        The JSON text of an envelope.
    record : str or type, optional
        The record expected; default whatever the envelope names.

    Returns
    -------
    record
        The record.

    Raises
    ------
    CodecError
        If the text is not JSON, or is of another format, version or record (if given), or its
        payload is malformed.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> codec.loads(codec.dumps(cp), "CriticalPoint") == cp
    True
    """
    try:
        env = json.loads(text)
    except (TypeError, ValueError) as exc:
        raise CodecError(f"not JSON ({exc})") from None
    name = _opened(env, record)
    return decode(name, env.get("data"))


_ARRAYS = {"F": float, "Z": complex, "B": bool, "I": int, "S": str}


def to_npz(obj) -> bytes:
    """Return a record as npz bytes: its arrays as arrays, the rest as JSON in the entry ``meta``.

    A record of custom payload (e.g. a `Locus`) is stored all as JSON; a `SweepResult` in the
    atlas' layout.

    Parameters
    ----------
    obj : record
        Any result record (see `encode`).

    Returns
    -------
    bytes
        The npz file's content, readable with ``numpy.load(..., allow_pickle=False)``.

    See Also
    --------
    from_npz : the inverse.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> cp, wf = solver.waveform(solver.CASES[3], 0.85, 5.0)
    >>> back = codec.from_npz(codec.to_npz(wf))
    >>> bool((back.f == wf.f).all()), back.k_bar == wf.k_bar
    (True, True)
    """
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
    """Return the record of `to_npz` bytes, read without pickle.

    Parameters
    ----------
    data : bytes
        The npz file's content.
    record : str or type, optional
        The record expected; default whatever the npz names.

    Returns
    -------
    record
        The record.

    Raises
    ------
    CodecError
        If the bytes are not an npz of this codec, or of another version or record.

    Examples
    --------
    >>> import solver
    >>> from solver import codec
    >>> cp = solver.critical(solver.CASES[3], 0.85, 5.0)
    >>> codec.from_npz(codec.to_npz(cp), "CriticalPoint") == cp
    True
    """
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
    try:
        kind = np.array(KINDS, dtype="<U26")[z["kind"].astype(int)]
        opt = {k: (z[k].astype(bool if k == "truncation_sensitive" else float) if k in z.files else None)
               for k in OPTIONAL}
        return _cls("SweepResult")(_dec("m", meta["mechanism"]), z["gamma"], z["u_e"],
                           float(meta["beta"]), int(meta["branches"]), z["c_cr"], z["omega_cr"], kind,
                           z["band"].astype(int), z["mode"], *(z[k].astype(float) for k in _FLOAT32),
                           z["positive_thrust"], int(meta["fallbacks"]), **opt)
    except (KeyError, TypeError, ValueError, IndexError) as exc:
        raise CodecError(f"a SweepResult npz is malformed ({type(exc).__name__}: {exc})") from None
