"""File formats: sweep results as npz / csv / json, and the shipped atlas (no pickle anywhere).

Atlas format (version ATLAS_VERSION): a folder with `manifest.json` and one
compressed `.npz` per mechanism.  The manifest holds the format name and
version, the solver version, beta, and per mechanism its grid, branches,
file name and SHA-256.  Each npz holds float64 `gamma, u_e, c_cr, omega_cr`,
int8 `kind` (codes in the manifest's `kinds`) and `band`, string `mode`,
float32 `eta, k_bar, psf, wave_speed, eta_star` (NaN where undefined) and
bool `positive_thrust`, all indexed [i, j] for gamma[i], u_e[j].  Version 2
adds float32 `thrust_te, power_te, eta_te` and bool `truncation_sensitive`;
version 1 is still read, these four fields then being None (not computed).
"""
from __future__ import annotations

import csv
import hashlib
import io
import json
import os
from pathlib import Path

import numpy as np

from ._laws import Mechanism
from ._sweep import SweepResult

__all__ = ["KINDS", "SWEEP_FIELDS", "ATLAS_VERSION", "to_npz_bytes", "from_npz_bytes", "write_sweep",
           "save_atlas", "load_atlas", "AtlasError"]

KINDS = ("none", "flutter", "divergence", "unstable_without_feedback", "failed")
ATLAS_VERSION = 2
READS_VERSIONS = (1, 2)  #: atlas versions load_atlas accepts
ATLAS_FORMAT = "beam-flutter-atlas"
_FLOAT32 = ("eta", "k_bar", "psf", "wave_speed", "eta_star")
OPTIONAL = ("thrust_te", "power_te", "eta_te", "truncation_sensitive")  #: None when not computed


class AtlasError(RuntimeError):
    """The atlas is missing, of another version, or fails its checksum."""


def _arrays(r: SweepResult) -> dict:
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


def to_npz_bytes(r: SweepResult) -> bytes:
    buf = io.BytesIO()
    np.savez_compressed(buf, **_arrays(r), meta=np.array(json.dumps(
        {"mechanism": r.mechanism.key, "beta": r.beta, "branches": r.branches,
         "fallbacks": r.fallbacks})))
    return buf.getvalue()


def from_npz_bytes(data: bytes) -> SweepResult:
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        meta = json.loads(str(z["meta"]))
        a, s, g = meta["mechanism"].split("/")
        kind = np.array(KINDS, dtype="<U26")[z["kind"].astype(int)]
        opt = {k: (z[k].astype(bool if k == "truncation_sensitive" else float) if k in z.files else None)
               for k in OPTIONAL}
        return SweepResult(Mechanism(a, s, g), z["gamma"], z["u_e"], float(meta["beta"]),
                           int(meta["branches"]), z["c_cr"], z["omega_cr"], kind,
                           z["band"].astype(int), z["mode"], *(z[k].astype(float) for k in _FLOAT32),
                           z["positive_thrust"], int(meta["fallbacks"]), **opt)


#: the per-point fields of a sweep as the sweep files write them (in this order after
#: actuation, sensing, sign, gamma, u_e in CSV)
SWEEP_FIELDS = ("c_cr", "omega_cr", "kind", "band", "mode", "eta", "k_bar", "psf", "wave_speed",
                "eta_star", "positive_thrust") + OPTIONAL


def _cells(r: SweepResult, name: str) -> list | None:
    """Field `name` as nested lists [i][j] of plain Python values, None where undefined: NaN,
    `band` and `positive_thrust` where the point is not flutter, an empty `mode`; None for a
    field not computed (OPTIONAL)."""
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


def _csv_text(v) -> str:
    return "" if v is None else ("true" if v else "false") if isinstance(v, bool) else str(v)


def write_sweep(results: dict, path, fmt: str = "npz") -> None:
    """Write {key: SweepResult} as npz, csv or json (MODEL names, null / empty where undefined)."""
    path = Path(path)
    rs = list(results.values())
    if fmt == "json":
        per = {k: {"gamma": r.gamma.tolist(), "u_e": r.u_e.tolist(), **{f: _cells(r, f) for f in SWEEP_FIELDS}}
               for k, r in results.items()}
        if len(per) == 1:
            (key, obj), = per.items()
            obj = {**obj, "beta": rs[0].beta, "mechanism": key}
        else:  # one object per 'actuation/sensing/sign'; the grid also on top when they share it
            shared = all(d["gamma"] == rs[0].gamma.tolist() and d["u_e"] == rs[0].u_e.tolist()
                         for d in per.values())
            obj = {**({"gamma": rs[0].gamma.tolist(), "u_e": rs[0].u_e.tolist()} if shared else {}),
                   "beta": rs[0].beta, **per}
        path.write_text(json.dumps(obj))
    elif fmt == "csv":
        with path.open("w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(("actuation", "sensing", "sign", "gamma", "u_e") + SWEEP_FIELDS)
            for r in rs:
                m, cols = r.mechanism, [_cells(r, c) for c in SWEEP_FIELDS]
                for i, g in enumerate(r.gamma.tolist()):
                    for j, u in enumerate(r.u_e.tolist()):
                        w.writerow([m.actuation, m.sensing, m.sign, g, u]
                                   + [_csv_text(col and col[i][j]) for col in cols])
    elif fmt == "npz":
        buf = {}
        for k, r in results.items():
            for name, arr in _arrays(r).items():
                buf[f"{_stem(k)}__{name}"] = arr
        np.savez_compressed(path, **buf, kinds=np.array(KINDS))
    else:
        raise ValueError(f"format must be one of npz, csv, json, got {fmt!r}")


def _sha256(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def _stem(key: str) -> str:
    """'moment/slope/+' -> 'moment_slope_plus' (npz keys and atlas file names)."""
    return key.replace("/", "_").replace("+", "plus").replace("-", "minus")


def _fname(key: str) -> str:
    return _stem(key) + ".npz"


def save_atlas(results: dict, folder, solver_version: str) -> Path:
    """Write the atlas folder: one npz per mechanism and manifest.json with checksums."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    files = {}
    for key, r in results.items():
        p = folder / _fname(key)
        p.write_bytes(to_npz_bytes(r))
        files[key] = {"path": p.name, "sha256": _sha256(p), "branches": r.branches,
                      "gamma": [float(r.gamma[0]), float(r.gamma[-1]), len(r.gamma)],
                      "u_e": [float(r.u_e[0]), float(r.u_e[-1]), len(r.u_e)],
                      "fallbacks": r.fallbacks}
    beta = next(iter(results.values())).beta
    manifest = {"format": ATLAS_FORMAT, "version": ATLAS_VERSION, "solver_version": solver_version,
                "beta": beta, "kinds": list(KINDS), "created_by": "python -m solver atlas",
                "mechanisms": files}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return folder


def load_atlas(folder, keys=None) -> dict:
    """Load and verify the atlas: {key: SweepResult}. Raises AtlasError on any mismatch."""
    if not isinstance(folder, (str, os.PathLike)):
        raise TypeError(f"folder must be a path, got {folder!r}")
    folder = Path(folder)
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except (OSError, ValueError) as exc:
        why = exc.strerror if isinstance(exc, OSError) else f"not JSON ({exc})"
        raise AtlasError(f"cannot read the atlas manifest in {folder.name}: {why}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != ATLAS_FORMAT \
            or manifest.get("version") not in READS_VERSIONS:
        got = manifest if not isinstance(manifest, dict) else \
            f"{manifest.get('format')!r} version {manifest.get('version')!r}"
        raise AtlasError(f"atlas format {got} is not {ATLAS_FORMAT!r} version "
                         f"{' or '.join(map(str, READS_VERSIONS))}")
    out = {}
    try:
        entries = [(str(key), Path(str(e["path"])).name, str(e["sha256"]))
                   for key, e in manifest["mechanisms"].items()]
    except (KeyError, TypeError, AttributeError):
        raise AtlasError("the atlas manifest is malformed (mechanisms, path or sha256 missing)") from None
    for key, name, sha in entries:
        if keys is not None and key not in keys:
            continue
        try:
            data = (folder / name).read_bytes()
        except OSError as exc:
            raise AtlasError(f"atlas file for {key} is missing: {exc.strerror}") from None
        if hashlib.sha256(data).hexdigest() != sha:
            raise AtlasError(f"atlas file for {key} fails its checksum (damaged or edited)")
        try:
            out[key] = from_npz_bytes(data)
        except Exception as exc:  # noqa: BLE001 - a manifest and file edited together
            raise AtlasError(f"atlas file for {key} cannot be read ({type(exc).__name__})") from None
    return out
